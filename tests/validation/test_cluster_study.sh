#!/usr/bin/env bash
# A study on a cluster against the same study on one process (README "Running studies on a
# cluster"): the rows of cases.csv, all columns but the times and the rank, must be identical for
#  - three tasks of scripts/cluster/eks-ipopt-array.sh (a job array in its plain form) merged;
#  - two tasks, the first killed (SIGKILL) after its first row and run again (it resumes);
#  - mpirun -np 2, where MPIEXEC (the third argument) is given;
# and for the small stiffness grid its cells.csv (but time_ms and rank), boundaries.csv and
# spectra, for three shards merged and under mpirun -np 2; and the claims of two scenarios
# (tables and runs) and the soaks of two seeds (figures and reaches), for two shards merged and
# under mpirun -np 2.
# usage: test_cluster_study.sh RHOMP SOURCE_DIR [MPIEXEC]
set -euo pipefail
rhomp="$1" source_dir="$2" mpiexec="${3:-}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
study=("$source_dir/models/scenarios/candy-undisturbed.yaml" --cases 4 --horizon-steps 10 --hard-max-iterations 0)
array() { SLURM_ARRAY_TASK_ID="$1" SLURM_ARRAY_TASK_COUNT="$2" SLURM_CPUS_PER_TASK=1 RHOMP="$rhomp" \
  bash "$source_dir/scripts/cluster/eks-ipopt-array.sh" "$3" "${study[@]}" 2>> "$work/log" > /dev/null; }
same_rows() {  # the rows of $1/cases.csv and $2/cases.csv without time_* and rank
  /usr/bin/python3 - "$1/cases.csv" "$2/cases.csv" <<'PY'
import csv, sys
def rows(path):
    table = list(csv.reader(open(path)))
    keep = [k for k, name in enumerate(table[0]) if not name.startswith("time_") and name != "rank"]
    return [[row[k] for k in keep] for row in table]
a, b = rows(sys.argv[1]), rows(sys.argv[2])
if a != b or len(a) != 5:
    sys.exit(f"{sys.argv[1]} and {sys.argv[2]} differ ({len(a)} and {len(b)} lines)")
PY
}

"$rhomp" validate eks-ipopt "${study[@]}" --threads 1 --out "$work/one" 2> "$work/log" > /dev/null

for task in 0 1 2; do array "$task" 3 "$work/array3"; done
"$rhomp" validate merge "$work"/array3/shard-* --out "$work/merged3" 2>> "$work/log" > /dev/null
same_rows "$work/one" "$work/merged3"
echo "three array tasks merged: the single-process rows"

SLURM_ARRAY_TASK_ID=0 SLURM_ARRAY_TASK_COUNT=2 SLURM_CPUS_PER_TASK=1 RHOMP="$rhomp" \
  bash "$source_dir/scripts/cluster/eks-ipopt-array.sh" "$work/array2" "${study[@]}" 2>> "$work/log" > /dev/null &
task_pid=$!
until [ "$(cat "$work/array2/shard-0/cases.csv" 2> /dev/null | wc -l)" -ge 2 ]; do
  kill -0 "$task_pid" 2> /dev/null || { echo "the task ended before its first row was written" >&2; exit 1; }
  sleep 0.05
done
kill -KILL "$task_pid"
wait "$task_pid" || true
[ ! -e "$work/array2/shard-0/summary.json" ] || { echo "the killed task had already finished" >&2; exit 1; }
if "$rhomp" validate merge "$work"/array2/shard-* --out "$work/bad" 2> "$work/merge.err"; then
  echo "merging an unfinished shard did not fail" >&2
  exit 1
fi
grep -q "rerun it with --resume $work/array2/shard-0" "$work/merge.err" || { cat "$work/merge.err" >&2; exit 1; }
array 0 2 "$work/array2"
grep -q "resuming $work/array2/shard-0 with 1 case(s)" "$work/log" || { echo "the task did not resume" >&2; exit 1; }
array 1 2 "$work/array2"
"$rhomp" validate merge "$work"/array2/shard-* --out "$work/merged2" 2>> "$work/log" > /dev/null
same_rows "$work/one" "$work/merged2"
echo "a killed task resumed, merged: the single-process rows"

stiffness=(validate stiffness "$source_dir/models/scenarios/candy.yaml" --grid small --duration 3 --systems network,hierarchy)
same_stiffness() {  # the study of folder $1 against that of $2
  /usr/bin/python3 - "$1" "$2" <<'PY'
import csv, sys
def rows(path):
    table = list(csv.reader(open(path)))
    keep = [k for k, name in enumerate(table[0]) if name not in ("time_ms", "rank")]
    return [[row[k] for k in keep] for row in table]
for name in ("cells.csv", "boundaries.csv", "spectrum.csv", "spectrum_grid.csv"):
    one, other = rows(f"{sys.argv[1]}/{name}"), rows(f"{sys.argv[2]}/{name}")
    if one != other or len(one) < 2:
        sys.exit(f"stiffness {name}: {sys.argv[2]} differs from {sys.argv[1]} ({len(one)} and {len(other)} lines)")
PY
}
"$rhomp" "${stiffness[@]}" --out "$work/stiffness-one" 2>> "$work/log" > /dev/null
for task in 0 1 2; do "$rhomp" "${stiffness[@]}" --shard "$task/3" --out "$work/stiffness-shard-$task" 2>> "$work/log" > /dev/null; done
"$rhomp" validate merge "$work"/stiffness-shard-* --out "$work/stiffness-merged" 2>> "$work/log" > /dev/null
same_stiffness "$work/stiffness-one" "$work/stiffness-merged"
echo "small stiffness grid, three shards merged: the single-process cells, boundaries and spectra"

# Claims over two scenarios and soaks of two seeds (a comparison or a seed per unit): their
# tables, runs and reaches, all but the measured times and the ranks.
claims=(validate claims "$source_dir/models/scenarios/candy-obstacle.yaml" "$source_dir/models/scenarios/candy.yaml" --duration 1.5)
soak=(validate soak "$source_dir/models/scenarios/candy.yaml" --seeds 2 --duration 4)
same_folder_studies() {  # claims $1 against $2, soak $3 against $4
  /usr/bin/python3 - "$@" <<'PY'
import filecmp, json, sys
claims_one, claims_other, soak_one, soak_other = sys.argv[1:5]
def same_file(a, b):
    if not filecmp.cmp(a, b, shallow=False):
        sys.exit(f"{b} differs from {a}")
def without(record, varying):  # a JSON object without its measured (wall-clock, memory) and rank keys
    return {k: v for k, v in record.items() if k not in varying}
one, other = (json.load(open(f"{folder}/claims.json")) for folder in (claims_one, claims_other))
varying = {"rank", "wall_s"}
if [without(c, varying) for c in one["comparison_list"]] != [without(c, varying) for c in other["comparison_list"]]:
    sys.exit(f"claims: {claims_other} has another overview than {claims_one}")
for c in one["comparison_list"]:
    a, b = (json.load(open(f"{folder}/{c['folder']}/claims.json")) for folder in (claims_one, claims_other))
    rows = lambda table: [r for r in table["rows"] if not r["quantity"].startswith("disturbance ")]  # computation times
    if rows(a) != rows(b):
        sys.exit(f"claims {c['folder']}: other rows in {claims_other}")
    for mode in ("reactive", "rho"):
        same_file(f"{claims_one}/{c['folder']}/{mode}/run.csv", f"{claims_other}/{c['folder']}/{mode}/run.csv")
one, other = (json.load(open(f"{folder}/summary.json")) for folder in (soak_one, soak_other))
varying = {"rank", "wall_s", "rss_growth_mb", "block_time_ms"}
if [without(s, varying) for s in one["soak_list"]] != [without(s, varying) for s in other["soak_list"]] or one["totals"] != other["totals"]:
    sys.exit(f"soak: {soak_other} has another overview than {soak_one}")
for seed in one["seeds"]:
    same_file(f"{soak_one}/seed-{seed}/reaches.csv", f"{soak_other}/seed-{seed}/reaches.csv")
PY
}
"$rhomp" "${claims[@]}" --out "$work/claims-one" 2>> "$work/log" > /dev/null
"$rhomp" "${soak[@]}" --out "$work/soak-one" 2>> "$work/log" > /dev/null
for task in 0 1; do
  "$rhomp" "${claims[@]}" --shard "$task/2" --out "$work/claims-shard-$task" 2>> "$work/log" > /dev/null
  "$rhomp" "${soak[@]}" --shard "$task/2" --out "$work/soak-shard-$task" 2>> "$work/log" > /dev/null
done
"$rhomp" validate merge "$work"/claims-shard-* --out "$work/claims-merged" 2>> "$work/log" > /dev/null
"$rhomp" validate merge "$work"/soak-shard-* --out "$work/soak-merged" 2>> "$work/log" > /dev/null
same_folder_studies "$work/claims-one" "$work/claims-merged" "$work/soak-one" "$work/soak-merged"
echo "claims of two scenarios and soaks of two seeds, two shards merged: the single-process tables, runs and reaches"

if [ -n "$mpiexec" ]; then
  if [ "$(id -u)" -eq 0 ]; then export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1; fi
  # No single-copy transfers (containers forbid the ptrace they need); the rows are small. A rank
  # waiting for ever (a stub MPI, a lost message) fails the test after 5 min.
  export OMPI_MCA_btl_vader_single_copy_mechanism=none
  timeout 300 "$mpiexec" -np 2 --oversubscribe "$rhomp" validate eks-ipopt "${study[@]}" --out "$work/mpi" 2>> "$work/log" > "$work/mpi.json"
  same_rows "$work/one" "$work/mpi"
  /usr/bin/python3 - "$work/mpi/summary.json" "$work/mpi/cases.csv" <<'PY'
import csv, json, sys
summary = json.load(open(sys.argv[1]))
ranks = sorted({row["rank"] for row in csv.DictReader(open(sys.argv[2]))})
if summary["ranks"] != 2 or sum(summary["rank_cases"]) != 4 or ranks != ["0", "1"]:
    sys.exit(f"mpirun -np 2: ranks {summary['ranks']}, cases per rank {summary['rank_cases']}, rank column {ranks}")
PY
  echo "mpirun -np 2: the single-process rows, both ranks solved cases"
  timeout 300 "$mpiexec" -np 2 --oversubscribe "$rhomp" "${stiffness[@]}" --out "$work/stiffness-mpi" 2>> "$work/log" > /dev/null
  same_stiffness "$work/stiffness-one" "$work/stiffness-mpi"
  /usr/bin/python3 - "$work/stiffness-mpi/cells.csv" <<'PY'
import csv, sys
ranks = {row["rank"] for row in csv.DictReader(open(sys.argv[1]))}
if ranks != {"0", "1"}:
    sys.exit(f"stiffness under mpirun -np 2: cells of ranks {sorted(ranks)}")
PY
  echo "mpirun -np 2, small stiffness grid: the single-process cells, boundaries and spectra"

  timeout 300 "$mpiexec" -np 2 --oversubscribe "$rhomp" "${claims[@]}" --out "$work/claims-mpi" 2>> "$work/log" > /dev/null
  timeout 300 "$mpiexec" -np 2 --oversubscribe "$rhomp" "${soak[@]}" --out "$work/soak-mpi" 2>> "$work/log" > /dev/null
  same_folder_studies "$work/claims-one" "$work/claims-mpi" "$work/soak-one" "$work/soak-mpi"
  /usr/bin/python3 - "$work" <<'PY'
import json, sys
claims = json.load(open(f"{sys.argv[1]}/claims-mpi/claims.json"))
soak = json.load(open(f"{sys.argv[1]}/soak-mpi/summary.json"))
if claims["ranks"] != 2 or sorted(c["rank"] for c in claims["comparison_list"]) != [0, 1]:
    sys.exit(f"claims under mpirun -np 2: ranks {claims['ranks']}, comparisons of ranks {[c['rank'] for c in claims['comparison_list']]}")
if soak["ranks"] != 2 or sorted(s["rank"] for s in soak["soak_list"]) != [0, 1]:
    sys.exit("soak under mpirun -np 2: not a seed per rank")
PY
  echo "mpirun -np 2, claims of two scenarios and soaks of two seeds: the single-process tables, runs and reaches"
else
  echo "mpirun: not tested (rhomp built without MPI)"
fi
