#!/usr/bin/env bash
# Installs the Debian packages rhomp needs that are not installed yet (apt-get; sudo when not root).
set -euo pipefail

packages=(
  cmake g++ make pkg-config ccache
  libeigen3-dev libsimbody-dev libsundials-dev coinor-libipopt-dev liburdfdom-dev libfcl-dev
  libtinyxml2-dev libassimp-dev libqhull-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libbenchmark-dev
  # The replay page (three.js from the npm registry, pinned in src/view/web/package-lock.json) and its
  # test in headless Chromium; the notebooks (Debian's python3, /usr/bin/python3).
  nodejs chromium chromium-driver python3-selenium
  python3-numpy python3-matplotlib python3-nbformat python3-nbconvert python3-ipykernel
  # The Python module (src/python) and its tests.
  pybind11-dev python3-pybind11 python3-dev python3-pytest
  # The sanitized build and the fuzz targets of scripts/test.sh: clang with libFuzzer.
  clang libclang-rt-dev
  # Studies over MPI ranks (mpirun -np N rhomp validate ...); optional for the build.
  libopenmpi-dev openmpi-bin
)

# npm installs three.js into the build tree (src/CMakeLists.txt): a package of its own beside
# Debian's nodejs, part of NodeSource's.
command -v npm >/dev/null 2>&1 || packages+=(npm)

missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "rhomp: all ${#packages[@]} Debian packages are installed"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  if ! command -v sudo >/dev/null 2>&1; then
    echo "rhomp: these Debian packages are missing: ${missing[*]}" >&2
    echo "rhomp: run this script as root, or install sudo, to install them" >&2
    exit 1
  fi
  sudo="sudo"
fi
echo "rhomp: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
