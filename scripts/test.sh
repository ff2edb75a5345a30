#!/usr/bin/env bash
# Installs what is missing, builds everything (library, command, tests, benchmarks) and runs the
# whole test suite under ctest.
#   --sanitize  instead: AddressSanitizer + UndefinedBehaviorSanitizer (-fno-sanitize-recover=all)
#               in build-sanitize/ (RelWithDebInfo, no benchmarks), the whole suite
#   --tsan      instead: ThreadSanitizer in build-tsan/, the tests of the threads (the receding
#               horizon's worker, interruptions, the scheduler, the controller, rho and wall-clock runs)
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
    cmake --build build-tsan -j2 --target test_receding_horizon test_controller test_closed_loop_run test_reaction_validation test_thread_pool test_eks
    cd build-tsan
    TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" \
      ctest --output-on-failure -j2 --timeout 1800 -R "RecedingHorizon|BlockPlanner|Controller|RhoRun|ReactionValidation|ThreadPool|Eks\\."
    ;;
  *)
    echo "usage: scripts/test.sh [--sanitize | --tsan]" >&2
    exit 2
    ;;
esac
