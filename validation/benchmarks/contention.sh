#!/usr/bin/env bash
# The EKS benchmarks beside a competing busy process (one core's worth of a shell loop), as on a
# robot computer where other processes share the cores. Usage:
#   validation/benchmarks/contention.sh [BENCH_OPTIMIZER] [extra benchmark arguments]
# Default filter: the T_h = 80 solves on 1 and 2 threads. Compare with the same run without it.
set -euo pipefail
bench=${1:-build/validation/benchmarks/bench_optimizer}
shift || true
(while :; do :; done) &
busy=$!
trap 'kill $busy 2>/dev/null' EXIT
"$bench" --benchmark_filter='BM_Eks/T80' "$@"
