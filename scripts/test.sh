#!/usr/bin/env bash
# Installs what is missing, builds and runs the whole test suite, in four stages:
#   1. the normal build (build/: Release, tests and benchmarks), its ctest suite;
#   2. the sanitized build (build-sanitize/: clang, AddressSanitizer + UndefinedBehaviorSanitizer
#      with -fno-sanitize-recover=all, libFuzzer's coverage, no benchmarks), the same ctest suite;
#   3. the fuzz targets of tests/fuzz from that build, each FUZZ_SECONDS (default 60) from its
#      corpus (a finding is written to build-sanitize/findings/ and fails the run);
#   4. ThreadSanitizer (build-tsan/): the tests of the threads (the receding horizon's worker,
#      interruptions, the scheduler, the controller, faults, rho and wall-clock runs, the pool).
# One stage alone: --quick (1), --sanitize (2), --fuzz [SECONDS] (3, building what it needs), --tsan (4).
set -euo pipefail
cd "$(dirname "$0")/.."
mode="${1:-}"
fuzz_seconds="${FUZZ_SECONDS:-60}"
# Line tables are enough for the sanitizers' stack traces, and build far faster than full -g.
# AddressSanitizer with clang (its libFuzzer serves the same build), ThreadSanitizer with GCC.
sanitizer_flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DBUILD_TESTING=ON -DBUILD_BENCHMARKS=OFF)
clang_flags=(-DCMAKE_CXX_COMPILER=clang++ "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -gline-tables-only -DNDEBUG")
gcc_flags=("-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG")
export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizers/lsan.supp" UBSAN_OPTIONS=print_stacktrace=1

stage() { echo "rhomp test: $1 ($(date -u +%H:%M:%S))"; }

normal() {
  stage "the normal build and its suite"
  bash scripts/build.sh -DBUILD_TESTING=ON -DBUILD_BENCHMARKS=ON
  (cd build && ctest --output-on-failure -j2)
}

configure_sanitized() {
  cmake -S . -B build-sanitize "${sanitizer_flags[@]}" "${clang_flags[@]}" -DRHOMP_FUZZ=ON > /dev/null
}

sanitized() {
  stage "AddressSanitizer + UndefinedBehaviorSanitizer: the whole suite"
  configure_sanitized
  cmake --build build-sanitize -j2
  (cd build-sanitize && ctest --output-on-failure -j2 --timeout 1800)
}

fuzz() {
  local seconds="$1" targets=(urdf scenario scene cli)
  stage "the fuzz targets, $seconds s each"
  configure_sanitized
  cmake --build build-sanitize -j2 --target "${targets[@]/#/fuzz_}"
  mkdir -p build-sanitize/findings
  for target in "${targets[@]}"; do
    local work="build-sanitize/corpus/$target"  # what the fuzzer adds; the checked-in corpus stays as it is
    mkdir -p "$work"
    echo "fuzz_$target: $seconds s"
    "build-sanitize/tests/fuzz/fuzz_$target" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="build-sanitize/findings/$target-" "$work" "tests/fuzz/corpus/$target" 2>&1 | grep -v "^#[0-9]" || true
    if compgen -G "build-sanitize/findings/$target-*" > /dev/null; then
      echo "fuzz_$target: findings in build-sanitize/findings/ (replay one: build-sanitize/tests/fuzz/fuzz_$target FILE)" >&2
      exit 1
    fi
  done
}

tsan() {
  stage "ThreadSanitizer: the tests of the threads"
  cmake -S . -B build-tsan "${sanitizer_flags[@]}" "${gcc_flags[@]}" -DRHOMP_SANITIZE=thread > /dev/null
  cmake --build build-tsan -j2 --target test_receding_horizon test_controller test_faults test_closed_loop_run \
    test_reaction_validation test_thread_pool test_eks
  (cd build-tsan && TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" \
    ctest --output-on-failure -j2 --timeout 1800 -R "RecedingHorizon|BlockPlanner|Controller|Faults|RhoRun|ReactionValidation|ThreadPool|Eks\\.")
}

bash scripts/install_dependencies.sh
case "$mode" in
  "") normal; sanitized; fuzz "$fuzz_seconds"; tsan; stage "all stages passed" ;;
  --quick) normal ;;
  --sanitize) sanitized ;;
  --fuzz) fuzz "${2:-$fuzz_seconds}" ;;
  --tsan) tsan ;;
  *)
    echo "usage: scripts/test.sh [--quick | --sanitize | --fuzz [SECONDS] | --tsan]" >&2
    exit 2
    ;;
esac
