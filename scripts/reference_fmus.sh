#!/usr/bin/env bash
# Builds the Reference FMUs that the FMI benchmark measures beside ours (scripts/bench.sh fmi and
# scripts/bench.sh summary): Dahlquist, Feedthrough and VanDerPol of modelica/Reference-FMUs
# (BSD-2-Clause; not part of this repository), as FMI 2.0 Co-Simulation FMUs for this machine,
# compiled as their CMake build compiles them (FMI_VERSION=2, DISABLE_PREFIX) with gcc -O3.
#
# Usage: scripts/reference_fmus.sh [OUT]      (default target/reference-fmus; prints OUT)
# Environment: REFERENCE_FMUS_SOURCE=<checkout> builds from a local checkout instead of cloning the
# pinned commit from GitHub.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

# The commit the book's figures were measured with (docs/fmi-speed.md).
commit=1258711a41e28b1c25e058abd04f6214beefa3cb
models=(Dahlquist Feedthrough VanDerPol)
out="${1:-target/reference-fmus}"

for tool in gcc git python3; do
    command -v "$tool" >/dev/null 2>&1 || { echo "reference_fmus.sh: $tool not found" >&2; exit 1; }
done

mkdir -p "$out"
out="$(cd "$out" && pwd)"
source_dir="${REFERENCE_FMUS_SOURCE:-}"
if [[ -z "$source_dir" ]]; then
    source_dir="$out/source"
    if [[ ! -d "$source_dir/.git" ]]; then
        git clone --quiet https://github.com/modelica/Reference-FMUs.git "$source_dir"
    fi
    git -C "$source_dir" checkout --quiet "$commit"
fi
[[ -f "$source_dir/src/fmi2Functions.c" ]] || { echo "reference_fmus.sh: no Reference-FMUs sources in $source_dir" >&2; exit 1; }

case "$(uname -m)" in
    x86_64) platform=linux64 ;;
    *) platform="$(uname -m)-linux" ;;
esac

work="$(mktemp -d "${TMPDIR:-/tmp}/reference-fmus.XXXXXX")"
trap 'rm -rf "$work"' EXIT
for model in "${models[@]}"; do
    staging="$work/$model"
    mkdir -p "$staging/binaries/$platform"
    gcc -O3 -shared -fPIC -DFMI_VERSION=2 -DDISABLE_PREFIX -I"$source_dir/include" -I"$source_dir/$model" \
        "$source_dir/$model/model.c" "$source_dir/src/fmi2Functions.c" "$source_dir/src/cosimulation.c" \
        -static-libgcc -lm -o "$staging/binaries/$platform/$model.so"
    cp "$source_dir/$model/FMI2.xml" "$staging/modelDescription.xml"
    # Written whole, then moved into place: an interrupted build leaves no half an FMU.
    (cd "$staging" && python3 -m zipfile -c "$work/$model.fmu" modelDescription.xml binaries)
    mv "$work/$model.fmu" "$out/$model.fmu"
done
echo "$out"
