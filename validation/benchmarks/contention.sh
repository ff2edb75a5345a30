#!/usr/bin/env bash
# The EKS T_h = 80 solve (cold and warm) on 1 and 2 threads, run in turn (1 2 1 2 ...) so that the
# 2-thread / 1-thread ratio is taken pair by pair, beside a competitor as on a robot computer
# where other processes share the cores. Usage:
#   validation/benchmarks/contention.sh [busy|rho|none] [RUNS]      (default: busy 5)
# busy: one core's worth of a shell loop; rho: `rhomp run models/scenarios/candy.yaml --mode rho`
# over and over (itself multi-threaded); none: the quiet machine for comparison.
# Environment: BENCH_OPTIMIZER (default build/validation/benchmarks/bench_optimizer), RHOMP_BIN.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bench=${BENCH_OPTIMIZER:-$root/build/validation/benchmarks/bench_optimizer}
rhomp=${RHOMP_BIN:-$root/build/src/rhomp}
competitor=${1:-busy}
runs=${2:-5}
# The competitor runs in a process group of its own (setsid), which the exit trap ends whole.
case "$competitor" in
  busy) setsid bash -c 'while :; do :; done' & ;;
  rho) setsid bash -c 'while :; do "$0" run "$1" --mode rho --out "$(mktemp -d)" >/dev/null 2>&1; done' \
         "$rhomp" "$root/models/scenarios/candy.yaml" & ;;
  none) ;;
  *) echo "contention.sh: competitor must be busy, rho or none (got '$competitor')" >&2; exit 2 ;;
esac
if [[ "$competitor" != none ]]; then
  competitor_pid=$!
  trap 'kill -- -$competitor_pid 2>/dev/null || true' EXIT  # (set -e: a failing command would end the trap early)
  sleep 2
fi
# real_time [ms] of one benchmark
solve_ms() { "$bench" --benchmark_filter="$1" --benchmark_format=csv 2>/dev/null | tail -1 | cut -d, -f3; }
for ((k = 0; k < runs; ++k)); do
  for start in warm cold; do
    echo "$start $(solve_ms "BM_Eks/T80_$start/threads:1") $(solve_ms "BM_Eks/T80_$start/threads:2")"
  done
done | python3 -c "
import statistics as st, sys
pairs = {}
for line in sys.stdin:
    start, one, two = line.split()
    pairs.setdefault(start, []).append((float(one), float(two)))
for start, v in pairs.items():
    ratios = [b / a for a, b in v]
    print(f'T80 {start} beside {sys.argv[1]}: 1 thread median {st.median(a for a, _ in v):.0f} ms, 2 threads median '
          f'{st.median(b for _, b in v):.0f} ms, 2/1 pairwise median {st.median(ratios):.2f} ({min(ratios):.2f} .. {max(ratios):.2f}, {len(v)} pairs)')
" "$competitor"
