#!/usr/bin/env bash
# Screenshot of the replay page (view.html) for the README: a short rho run of candy.yaml shown
# in headless Chromium, saved as an 800x500 PNG. Needs a build (scripts/build.sh) and chromium,
# chromium-driver, python3-selenium (scripts/install_dependencies.sh).
#   scripts/screenshot.sh [PNG (default src/view/replay.png)] [BUILD_DIR (default build)]
set -euo pipefail
cd "$(dirname "$0")/.."
png="${1:-src/view/replay.png}"
build="${2:-build}"
[ -x "$build/src/rhomp" ] || { echo "no $build/src/rhomp: run scripts/build.sh" >&2; exit 2; }
/usr/bin/python3 tests/view/test_replay_page.py --rhomp "$build/src/rhomp" --out "$build/screenshot" \
  --duration 6 --frame 0.55 --size 800x500 --screenshot "$png"
