#!/usr/bin/env bash
# Installs what is missing, builds everything (library, command, tests, benchmarks) and runs the
# whole test suite under ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_dependencies.sh
bash scripts/build.sh -DBUILD_TESTING=ON -DBUILD_BENCHMARKS=ON
cd build
ctest --output-on-failure -j2
