#!/usr/bin/env bash
# Screenshot of the replay page (view.html) for the README: a short rho run of a scenario shown
# in headless Chromium, saved as an 800x500 PNG. Needs a build (scripts/build.sh) and chromium,
# chromium-driver, python3-selenium (scripts/install_dependencies.sh).
#   scripts/screenshot.sh [PNG (default src/view/replay.png)] [BUILD_DIR (default build)]
#                         [SCENARIO (default models/scenarios/candy.yaml)] [DURATION (default 6)]
# The README's second picture: scripts/screenshot.sh src/view/replay-ur10.png build models/scenarios/reach-avoid-ur10.yaml 5
set -euo pipefail
cd "$(dirname "$0")/.."
png="${1:-src/view/replay.png}"
build="${2:-build}"
scenario="${3:-models/scenarios/candy.yaml}"
duration="${4:-6}"
[ -x "$build/src/rhomp" ] || { echo "no $build/src/rhomp: run scripts/build.sh" >&2; exit 2; }
/usr/bin/python3 tests/view/test_replay_page.py --rhomp "$build/src/rhomp" --out "$build/screenshot" \
  --scenario "$scenario" --duration "$duration" --frame 0.55 --size 800x500 --screenshot "$png"
