#!/usr/bin/env bash
# Runs cargo for the Windows target x86_64-pc-windows-gnu, cross-compiling on this Linux machine:
#   scripts/cross-win64.sh                      # the FMU binary: target/x86_64-pc-windows-gnu/release/fmu_models.dll
#   scripts/cross-win64.sh build -p fmi2-host   # any cargo command; --target and --release are added
#   scripts/cross-win64.sh --check              # only whether the cross toolchain is there
# The linker (mingw-w64's gcc, through scripts/mingw-link.sh) is set in .cargo/config.toml. What this
# adds is the one setting a config file cannot hold: bindgen (in fmi-sys) parses mingw's headers with
# libclang, whose own builtin headers (mm_malloc.h…) must be on the include path, in a folder named
# after the installed clang's version.
# Exit status 3, with one line on stderr, when the cross toolchain is not installed (scripts/deps.sh
# installs it); any other failure is cargo's.
set -euo pipefail
cd "$(dirname "$0")/.."
triple=x86_64-pc-windows-gnu

unavailable() {
    echo "win64: cannot cross-build the Windows binary: $1 (scripts/deps.sh installs it)" >&2
    exit 3
}
sysroot=$(rustc --print sysroot)
[ -d "$sysroot/lib/rustlib/$triple/lib" ] || unavailable "the Rust target $triple is not installed"
command -v x86_64-w64-mingw32-gcc >/dev/null || unavailable "the mingw-w64 linker x86_64-w64-mingw32-gcc is missing"
# The newest libclang resource folder that has the builtin headers.
include=$(ls -d /usr/lib/llvm-*/lib/clang/*/include 2>/dev/null | sort -V | while read -r d; do
    [ -f "$d/mm_malloc.h" ] && echo "$d"; done | tail -n 1)
[ -n "$include" ] || unavailable "libclang's builtin headers (libclang-dev) are missing"
export BINDGEN_EXTRA_CLANG_ARGS_x86_64_pc_windows_gnu="-I$include"

if [ "${1:-}" = --check ]; then
    exit 0
fi
if [ $# -eq 0 ]; then
    set -- build -p fmu-binary
fi
command=$1
shift
exec cargo "$command" --release --locked --target "$triple" "$@"
