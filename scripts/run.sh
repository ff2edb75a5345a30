#!/usr/bin/env bash
# The main job: installs what is missing, builds, runs the "don't steal my candy" scenario with
# the full system (the interruptible receding horizon on the Simbody dynamics plant) and says
# where the results are.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_dependencies.sh
bash scripts/build.sh -DBUILD_TESTING=OFF -DBUILD_BENCHMARKS=OFF
build/src/rhomp run models/scenarios/candy.yaml --mode rho --out results/candy
