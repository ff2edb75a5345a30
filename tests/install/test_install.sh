#!/usr/bin/env bash
# The installed package, as another project and a user would meet it: installs the build tree
# into a temporary prefix, builds tests/install/outside against it with find_package(rhomp),
# runs that program and the installed `rhomp run` from an empty folder, and checks that the
# installed command names no path of the source or build tree. Nothing outside the temporary
# folder is written. Usage: test_install.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
source=$(cd "$2" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
echo "installed: $(du -sh "$work/prefix" | cut -f1) in $work/prefix"
# (Debug information names the sources by design: the check reads the binary without it. A
# sanitizer build's instrumentation names them too: RHOMP_SANITIZED says so.)
if [ -z "${RHOMP_SANITIZED:-}" ]; then
  objcopy --strip-debug "$work/prefix/bin/rhomp" "$work/rhomp-stripped"
  if grep -q -e "$source" -e "$build" "$work/rhomp-stripped"; then
    echo "error: the installed rhomp names a path of the source or build tree" >&2
    exit 1
  fi
else
  echo "a sanitizer build: its instrumentation names the sources, the path check does not apply"
fi

# The outside projects use the build's compiler: rhomp::abi hands them its flags (a sanitizer's too).
compiler=$(sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$build/CMakeCache.txt")
cmake -S "$source/tests/install/outside" -B "$work/outside" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_COMPILER="$compiler" > "$work/configure.log"
cmake --build "$work/outside" -j2 > "$work/build.log"

# The README's C++ block ("Install, and use it from C++"), as a project of its own.
mkdir "$work/readme"
awk '/^```cpp/{code=1; next} /^```/{if (code) exit} code' "$source/README.md" > "$work/readme/readme_controller.cpp"
cat > "$work/readme/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.22)
project(rhomp_readme LANGUAGES CXX)
find_package(rhomp 0.1 CONFIG REQUIRED)
add_executable(readme_controller readme_controller.cpp)
target_link_libraries(readme_controller PRIVATE rhomp::rhomp)
CMAKE
cmake -S "$work/readme" -B "$work/readme/build" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_COMPILER="$compiler" > "$work/configure-readme.log"
cmake --build "$work/readme/build" -j2 > "$work/build-readme.log"

mkdir "$work/elsewhere"
cd "$work/elsewhere"
"$work/outside/outside" "$work/prefix/share/rhomp"
"$work/readme/build/readme_controller" "$work/prefix/share/rhomp/models/scenarios/candy.yaml"
env -u RHOMP_DATA_DIR "$work/prefix/bin/rhomp" run "$work/prefix/share/rhomp/models/scenarios/candy.yaml" --mode reactive --plant kinematic
for file in run.csv summary.json view.html; do
  test -s "results/candy/$file" || { echo "error: the installed rhomp wrote no results/candy/$file" >&2; exit 1; }
done
# The Python module of the prefix, its data found from where it is installed.
if [ -d "$work/prefix/lib/python3/dist-packages" ]; then
  # (A sanitizer build: the instrumented module needs its runtimes preloaded, RHOMP_PYTHON_PRELOAD.)
  env -u RHOMP_DATA_DIR PYTHONPATH="$work/prefix/lib/python3/dist-packages" \
    ${RHOMP_PYTHON_PRELOAD:+LD_PRELOAD="$RHOMP_PYTHON_PRELOAD" ASAN_OPTIONS=detect_leaks=0} /usr/bin/python3 - "$work/prefix" <<'PY'
import os, sys
import rhomp
prefix = sys.argv[1]
scenario = rhomp.load_scenario(os.path.join(prefix, "share/rhomp/models/scenarios/candy.yaml"))
summary, columns = rhomp.run(scenario, mode="reactive", plant="kinematic", out="python-run")
assert summary["steps"] == len(columns["t"]) and os.path.getsize("python-run/view.html") > 0
print(f"python: rhomp {rhomp.__version__} from {os.path.dirname(rhomp.__file__)} ran {summary['steps']} steps")
PY
fi
echo "the installed package works from $work/elsewhere"
