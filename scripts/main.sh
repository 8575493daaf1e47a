#!/usr/bin/env bash
# The main job: build the FMU binary for linux64 and, cross-compiled, for win64, aarch64 Linux
# and macOS; package target/fmu/ShutterMicrovibration.fmu with them all and its embedded default
# parameters (and the pointing FMU and the chain's system files beside it); simulate it with fmpy
# (the built-in stroke of MODEL.md §10) at 0.1 ms communication steps, which show the impacts'
# crests, and plot the plate loads.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
scripts/build.sh
# package takes the cross builds in target/<triple>/release/ by itself when they are there;
# --chain adds TelescopePointing.fmu, ShutterPointing.ssp and OspSystemStructure.xml.
target/release/shutter-fmu package --chain --out target/fmu
scripts/venv.sh
mkdir -p out
.venv/bin/python scripts/run_fmu.py target/fmu/ShutterMicrovibration.fmu --step 1e-4 --out out/fmu_stroke.csv
target/release/shutter-fmu plot --in out/fmu_stroke.csv --out out/fmu_stroke.png \
    --title "ShutterMicrovibration.fmu, default stroke (fmpy, 0.1 ms steps)"
