#!/usr/bin/env bash
# Builds everything the FMUs are packaged from: the workspace for this machine (the CLI and
# libfmu_models.so) and the FMU binary of every cross platform whose toolchain is installed
# (scripts/cross.sh: win64, aarch64-linux, darwin64), which `shutter-fmu package` then takes by itself.
#   scripts/build.sh            # a platform without its toolchain: one line saying so, and the FMUs go without it
#   scripts/build.sh --require  # that line, and a failure (test.sh: a release without one of them is a failed release)
# Extra cargo arguments follow `--`, for the platforms whose binaries the tests run (win64 under Wine,
# aarch64-linux under QEMU), e.g. `-- -p fmi2-host --lib --bin fmu-run`; the macOS build is the library only.
set -euo pipefail
cd "$(dirname "$0")/.."
require=
if [ "${1:-}" = --require ]; then
    require=1
    shift
fi
[ "${1:-}" = -- ] && shift
cargo build --release --locked --workspace
missing=0
for platform in win64 aarch64-linux darwin64; do
    if reason=$(scripts/cross.sh "$platform" --check 2>&1); then
        if [ "$platform" = darwin64 ]; then
            scripts/cross.sh "$platform" build -p fmu-binary
        else
            scripts/cross.sh "$platform" build -p fmu-binary "$@"
        fi
    elif [ -n "$require" ]; then
        echo "$reason" >&2
        missing=1
    else
        echo "$reason; the FMUs go without $platform" >&2
    fi
done
[ "$missing" = 0 ] || exit 3
