#!/usr/bin/env bash
# The C++ programs build without GoogleTest: configures the tree with -DAUVSIM_BUILD_TESTS=OFF in a
# scratch build folder (under $TMPDIR, removed at the end) with GoogleTest hidden from CMake
# (CMAKE_DISABLE_FIND_PACKAGE_GTest), builds it, and checks that the plant and the bus logger were
# built and no unit test was. Needs the project's .venv (the pinned lcm wheel holds LCM's CMake
# config); run from anywhere: scripts/check_build_without_tests.sh
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
vpy="$repo/.venv/bin/python"
[ -x "$vpy" ] || { echo "check_build_without_tests: no .venv (run make setup first)" >&2; exit 2; }
lcm_cmake_dir="$("$vpy" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/lib/lcm/cmake"
scratch="$(mktemp -d "${TMPDIR:-/tmp}/auvsim-notests-XXXXXX")"
trap 'rm -rf "$scratch"' EXIT

generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
cmake -S "$repo" -B "$scratch" "${generator[@]}" -DAUVSIM_BUILD_TESTS=OFF -DCMAKE_DISABLE_FIND_PACKAGE_GTest=ON \
  -DLCM_CMAKE_DIR="$lcm_cmake_dir" >"$scratch/configure.log" 2>&1 ||
  { cat "$scratch/configure.log" >&2; echo "check_build_without_tests: configure failed" >&2; exit 1; }
cmake --build "$scratch" -j "${JOBS:-2}" >"$scratch/build.log" 2>&1 ||
  { tail -n 40 "$scratch/build.log" >&2; echo "check_build_without_tests: build failed" >&2; exit 1; }

status=0
for program in plant_mujoco/plant_mujoco bus_logger/bus_logger; do
  if [ ! -x "$scratch/$program" ]; then
    echo "check_build_without_tests: $program was not built" >&2
    status=1
  fi
done
if "$scratch/plant_mujoco/plant_mujoco" --help >/dev/null 2>&1; then :; else
  echo "check_build_without_tests: plant_mujoco --help failed" >&2
  status=1
fi
tests_built="$(find "$scratch" -name '*_tests' -type f -perm -u+x)"
if [ -n "$tests_built" ]; then
  echo "check_build_without_tests: unit tests were built with AUVSIM_BUILD_TESTS=OFF: $tests_built" >&2
  status=1
fi
[ "$status" -eq 0 ] && echo "check_build_without_tests: plant_mujoco and bus_logger built without GoogleTest"
exit "$status"
