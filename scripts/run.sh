#!/usr/bin/env bash
# The main job: installs what is missing, builds, runs the humanoid in the candy scene and says
# where the results are.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_dependencies.sh
bash scripts/build.sh -DBUILD_TESTING=OFF -DBUILD_BENCHMARKS=OFF

out=results/candy
mkdir -p "$out"
humanoid=models/robots/humanoid/humanoid.urdf
scene=models/scenes/candy_table.yaml
build/src/rhomp inspect "$humanoid" --scene "$scene" --pairs | tee "$out/inspect.txt"
build/src/rhomp inspect "$humanoid" --scene "$scene" --json > "$out/inspect.json"
echo
echo "rhomp: results are in $out/ (inspect.txt, inspect.json)"
