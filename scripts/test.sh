#!/usr/bin/env bash
# Installs what is missing, builds everything (library, command, tests, benchmarks) and runs the
# whole test suite under ctest.
#   --sanitize  instead: AddressSanitizer + UndefinedBehaviorSanitizer (-fno-sanitize-recover=all)
#               in build-sanitize/ (RelWithDebInfo, no benchmarks), the whole suite
#   --tsan      instead: ThreadSanitizer in build-tsan/, the tests of the threads (the receding
#               horizon's worker, interruptions, the scheduler, the controller, faults, rho and wall-clock runs)
#   --fuzz [S]  instead: the libFuzzer targets of tests/fuzz (clang, ASan + UBSan) in build-fuzz/,
#               each S seconds (default 60) from its corpus; a finding is written to
#               build-fuzz/findings/ and fails the run
set -euo pipefail
cd "$(dirname "$0")/.."
mode="${1:-}"
bash scripts/install_dependencies.sh
case "$mode" in
  "")
    bash scripts/build.sh -DBUILD_TESTING=ON -DBUILD_BENCHMARKS=ON
    cd build
    ctest --output-on-failure -j2
    ;;
  --sanitize)
    cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRHOMP_SANITIZE=address,undefined -DBUILD_TESTING=ON -DBUILD_BENCHMARKS=OFF
    cmake --build build-sanitize -j2
    cd build-sanitize
    LSAN_OPTIONS="suppressions=$PWD/../tests/sanitizers/lsan.supp" UBSAN_OPTIONS=print_stacktrace=1 \
      ctest --output-on-failure -j2 --timeout 1800
    ;;
  --tsan)
    cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRHOMP_SANITIZE=thread -DBUILD_TESTING=ON -DBUILD_BENCHMARKS=OFF
    cmake --build build-tsan -j2 --target test_receding_horizon test_controller test_faults test_closed_loop_run test_reaction_validation test_thread_pool test_eks
    cd build-tsan
    TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" \
      ctest --output-on-failure -j2 --timeout 1800 -R "RecedingHorizon|BlockPlanner|Controller|Faults|RhoRun|ReactionValidation|ThreadPool|Eks\\."
    ;;
  --fuzz)
    seconds="${2:-60}"
    targets=(urdf scenario scene cli)
    cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
      -DRHOMP_FUZZ=ON -DBUILD_TESTING=OFF -DBUILD_BENCHMARKS=OFF
    cmake --build build-fuzz -j2 --target "${targets[@]/#/fuzz_}"
    mkdir -p build-fuzz/findings
    for target in "${targets[@]}"; do
      work="build-fuzz/corpus/$target"  # what the fuzzer adds; the checked-in corpus stays as it is
      mkdir -p "$work"
      echo "fuzz_$target: $seconds s"
      LSAN_OPTIONS="suppressions=$PWD/tests/sanitizers/lsan.supp" UBSAN_OPTIONS=print_stacktrace=1 \
        "build-fuzz/tests/fuzz/fuzz_$target" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 -print_final_stats=1 \
        -artifact_prefix="build-fuzz/findings/$target-" "$work" "tests/fuzz/corpus/$target" 2>&1 | grep -v "^#[0-9]" || true
      if compgen -G "build-fuzz/findings/$target-*" > /dev/null; then
        echo "fuzz_$target: findings in build-fuzz/findings/ (replay one: build-fuzz/tests/fuzz/fuzz_$target FILE)" >&2
        exit 1
      fi
    done
    ;;
  *)
    echo "usage: scripts/test.sh [--sanitize | --tsan | --fuzz [SECONDS]]" >&2
    exit 2
    ;;
esac
