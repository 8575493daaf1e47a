#!/usr/bin/env bash
# Builds everything the FMUs are packaged from: the workspace for this machine (the CLI and
# libfmu_models.so) and the FMU binary cross-compiled for Windows (fmu_models.dll), which
# `shutter-fmu package` then takes by itself.
#   scripts/build.sh                  # without the Windows toolchain: one line saying so, linux64 only
#   scripts/build.sh --require-win64  # without it: that line, and a failure (test.sh: a release
#                                     # without win64 is a failed release)
# Extra cargo arguments for the Windows build follow `--`, e.g. `-- -p fmi2-host --lib --bin fmu-run`.
set -euo pipefail
cd "$(dirname "$0")/.."
require=
if [ "${1:-}" = --require-win64 ]; then
    require=1
    shift
fi
[ "${1:-}" = -- ] && shift
cargo build --release --locked --workspace
if reason=$(scripts/cross-win64.sh --check 2>&1); then
    scripts/cross-win64.sh build -p fmu-binary "$@"
elif [ -n "$require" ]; then
    echo "$reason" >&2
    exit 3
else
    echo "$reason; the FMUs carry linux64 only" >&2
fi
