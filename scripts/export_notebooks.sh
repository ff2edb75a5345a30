#!/usr/bin/env bash
# Executes the notebooks of notebooks_export/ on the project's outputs and exports them as HTML, with their
# PNG figures beside them, into RESULTS_DIR/notebooks/.
#
#   scripts/export_notebooks.sh [--fresh] [RESULTS_DIR]        (default RESULTS_DIR: results/)
#
# Missing outputs are produced first with rhomp itself (--fresh: all of them again):
#   RESULTS_DIR/candy-rho         rhomp run SCENARIO --mode rho
#   RESULTS_DIR/candy-reactive    rhomp run SCENARIO --mode reactive
#   RESULTS_DIR/candy/eks-ipopt   rhomp validate eks-ipopt SCENARIO $RHOMP_EKS_ARGS
#   RESULTS_DIR/candy/stiffness   rhomp validate stiffness SCENARIO --grid $RHOMP_STIFFNESS_GRID
# Environment: RHOMP_BIN (default build/src/rhomp), RHOMP_SCENARIO (default models/scenarios/candy.yaml),
# RHOMP_EKS_ARGS (default "--cases 2 --ipopt-max-iterations 30 --hard-max-iterations 30"),
# RHOMP_STIFFNESS_GRID (small or full; default small), RHOMP_STIFFNESS_ARGS (more options, e.g. --threads 1).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
FRESH=0
if [[ "${1:-}" == "--fresh" ]]; then FRESH=1; shift; fi
RESULTS="$(realpath -m "${1:-$ROOT/results}")"
RHOMP="$(realpath -m "${RHOMP_BIN:-$ROOT/build/src/rhomp}")"
SCENARIO="$(realpath -m "${RHOMP_SCENARIO:-$ROOT/models/scenarios/candy.yaml}")"
EKS_ARGS="${RHOMP_EKS_ARGS:---cases 2 --ipopt-max-iterations 30 --hard-max-iterations 30}"
STIFFNESS_GRID="${RHOMP_STIFFNESS_GRID:-small}"
STIFFNESS_ARGS="${RHOMP_STIFFNESS_ARGS:-}"
PYTHON=/usr/bin/python3   # Debian's, with numpy, matplotlib and nbconvert (not the PATH's pyenv one)

[[ -x "$RHOMP" ]] || { echo "export_notebooks: no rhomp at $RHOMP (build it, or set RHOMP_BIN)" >&2; exit 1; }
[[ -f "$SCENARIO" ]] || { echo "export_notebooks: no scenario $SCENARIO" >&2; exit 1; }
mkdir -p "$RESULTS"

# produce OUTDIR FILE COMMAND...: runs COMMAND unless OUTDIR/FILE exists (or --fresh).
produce() {
  local out="$1" file="$2"; shift 2
  if [[ $FRESH == 1 || ! -f "$out/$file" ]]; then
    echo "export_notebooks: $*" >&2
    local start=$SECONDS
    "$@" > "$RESULTS/$(basename "$out").log" 2>&1 || { cat "$RESULTS/$(basename "$out").log" >&2; exit 1; }
    echo "export_notebooks:   $((SECONDS - start)) s -> $out" >&2
  else
    echo "export_notebooks: $out/$file exists (--fresh to redo it)" >&2
  fi
}
produce "$RESULTS/candy-rho" summary.json "$RHOMP" run "$SCENARIO" --mode rho --out "$RESULTS/candy-rho"
produce "$RESULTS/candy-reactive" summary.json "$RHOMP" run "$SCENARIO" --mode reactive --out "$RESULTS/candy-reactive"
# shellcheck disable=SC2086  # the argument lists are meant to split
produce "$RESULTS/candy/eks-ipopt" cases.csv "$RHOMP" validate eks-ipopt "$SCENARIO" $EKS_ARGS --out "$RESULTS/candy/eks-ipopt"
# shellcheck disable=SC2086
produce "$RESULTS/candy/stiffness" cells.csv "$RHOMP" validate stiffness "$SCENARIO" --grid "$STIFFNESS_GRID" $STIFFNESS_ARGS \
  --out "$RESULTS/candy/stiffness"

# The kernel nbconvert starts must be /usr/bin/python3: a kernelspec of our own first in JUPYTER_PATH,
# and /usr/bin first in PATH.
KERNELS="$(mktemp -d)"
trap 'rm -rf "$KERNELS"' EXIT
mkdir -p "$KERNELS/kernels/python3"
# A sanitizer build's module needs its runtimes preloaded into the kernel (RHOMP_PYTHON_PRELOAD).
KERNEL_ENV=""
[[ -n "${RHOMP_PYTHON_PRELOAD:-}" ]] && KERNEL_ENV=", \"env\": {\"LD_PRELOAD\": \"$RHOMP_PYTHON_PRELOAD\", \"ASAN_OPTIONS\": \"detect_leaks=0\"}"
cat > "$KERNELS/kernels/python3/kernel.json" <<JSON
{"argv": ["$PYTHON", "-m", "ipykernel_launcher", "-f", "{connection_file}"],
 "display_name": "Python 3 (Debian)", "language": "python"$KERNEL_ENV}
JSON
export JUPYTER_PATH="$KERNELS${JUPYTER_PATH:+:$JUPYTER_PATH}"
export PATH="/usr/bin:$PATH"
export PYDEVD_DISABLE_FILE_VALIDATION=1
export RHOMP_RESULTS="$RESULTS" RHOMP_FIGURES="$RESULTS/notebooks" RHOMP_BIN="$RHOMP" RHOMP_SCENARIO="$SCENARIO"
mkdir -p "$RESULTS/notebooks"

status=0
for notebook in "$ROOT"/notebooks_export/*.ipynb; do
  name="$(basename "${notebook%.ipynb}")"
  log="$RESULTS/notebooks/$name.log"
  rm -f "$RESULTS/notebooks/$name.html"
  start=$SECONDS
  if "$PYTHON" -m nbconvert --to html --execute --ExecutePreprocessor.timeout=600 \
       --ExecutePreprocessor.kernel_name=python3 --output-dir "$RESULTS/notebooks" "$notebook" > "$log" 2>&1; then
    echo "export_notebooks: $name $((SECONDS - start)) s -> $RESULTS/notebooks/$name.html" >&2
  else
    grep -v -e "Debugger warning" -e "frozen modules" -e "Xfrozen_modules" -e "PYDEVD_DISABLE" "$log" >&2 || true
    echo "export_notebooks: $name FAILED (log: $log)" >&2
    status=1
  fi
done
[[ $status == 0 ]] || exit 1
echo "export_notebooks: HTML and PNG figures in $RESULTS/notebooks/"
