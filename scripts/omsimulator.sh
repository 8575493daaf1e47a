#!/usr/bin/env bash
# Builds OpenModelica's OMSimulator from a source checkout into target/tools/omsimulator, where
# tests/python/test_omsimulator.py finds it (the test says it was skipped where it is not built).
#
#   OMSIMULATOR_SOURCE=<checkout> scripts/omsimulator.sh
#
# The checkout is github.com/OpenModelica/OMSimulator with its 3rdParty submodule at the commit it
# names (git clone --recurse-submodules; FMI 3.0 FMUs need a version after v3.0.0, which reads FMI
# 2.0 only: the tests ran at acb56d9, 2025-11-14, with 3rdParty at 1168b8e). Nothing is downloaded
# during the build; CMake 3 comes from PyPI into target/tools/cmake (OMSimulator's third-party
# projects do not configure with CMake 4). About 6 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
source_dir="${OMSIMULATOR_SOURCE:?set OMSIMULATOR_SOURCE to an OMSimulator checkout with its 3rdParty submodule}"
if [ ! -f "$source_dir/CMakeLists.txt" ] || [ ! -f "$source_dir/3rdParty/CMakeLists.txt" ]; then
    echo "$source_dir: not an OMSimulator checkout with its 3rdParty submodule (git submodule update --init)" >&2
    exit 2
fi
tools="$PWD/target/tools"
if [ ! -x "$tools/cmake/bin/cmake" ]; then
    python3 -m venv "$tools/cmake"
    "$tools/cmake/bin/pip" install --quiet --disable-pip-version-check "cmake==3.31.10"
fi
build="$tools/omsimulator-build"
"$tools/cmake/bin/cmake" -S "$source_dir" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$tools/omsimulator" >/dev/null
"$tools/cmake/bin/cmake" --build "$build" --target install -j "$(nproc)" >/dev/null
"$tools/omsimulator/bin/OMSimulator" --version
