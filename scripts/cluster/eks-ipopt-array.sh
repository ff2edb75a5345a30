#!/usr/bin/env bash
# One shard of a `rhomp validate eks-ipopt` study per task of a job array. With Slurm:
#   sbatch --array=0-31 scripts/cluster/eks-ipopt-array.sh STUDY_DIR SCENARIO [eks-ipopt options]
# (the same options in every task: --cases, --seed, ...). Task K writes STUDY_DIR/shard-K; a task
# that died is submitted again (sbatch --array=K ...) and resumes its folder. When all are done:
#   rhomp validate merge STUDY_DIR/shard-* --out STUDY_DIR/merged
# Outside Slurm set the variables by hand (e.g. SLURM_ARRAY_TASK_ID=K SLURM_ARRAY_TASK_COUNT=N in
# a loop, or with GNU parallel); RHOMP names the executable (default: rhomp on the PATH).
#SBATCH --job-name=rhomp-eks-ipopt
#SBATCH --cpus-per-task=2
#SBATCH --time=04:00:00
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: sbatch --array=0-N-1 $0 STUDY_DIR SCENARIO [rhomp validate eks-ipopt options]" >&2
  exit 2
fi
study="$1" scenario="$2"
shift 2
task="${SLURM_ARRAY_TASK_ID:?is set by sbatch --array (by hand: SLURM_ARRAY_TASK_ID=K SLURM_ARRAY_TASK_COUNT=N)}"
tasks="${SLURM_ARRAY_TASK_COUNT:?is set by sbatch --array (by hand: SLURM_ARRAY_TASK_ID=K SLURM_ARRAY_TASK_COUNT=N)}"
folder="$study/shard-$task"
# A shard's threads are the cores Slurm gave its task (0: all of the node's).
arguments=(validate eks-ipopt "$scenario" "$@" --shard "$task/$tasks" --threads "${SLURM_CPUS_PER_TASK:-0}")
if [ -f "$folder/study.json" ]; then
  arguments+=(--resume "$folder")
else
  arguments+=(--out "$folder")
fi
exec "${RHOMP:-rhomp}" "${arguments[@]}"
