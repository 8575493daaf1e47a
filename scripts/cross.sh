#!/usr/bin/env bash
# Runs cargo for one of the FMUs' cross platforms, cross-compiling on this x86_64 Linux machine:
#   scripts/cross.sh win64                       # the FMU binary: target/x86_64-pc-windows-gnu/release/fmu_models.dll
#   scripts/cross.sh aarch64-linux               # target/aarch64-unknown-linux-gnu/release/libfmu_models.so
#   scripts/cross.sh darwin64                    # target/universal2-apple-darwin/release/libfmu_models.dylib
#   scripts/cross.sh win64 build -p fmi2-host    # any cargo command; --target and --release are added
#   scripts/cross.sh PLATFORM --check            # only whether the platform's toolchain is there
# - win64: Rust's x86_64-pc-windows-gnu with mingw-w64's gcc as the linker (scripts/link/win64.sh).
#   bindgen (in fmi-sys) parses mingw's headers with libclang, whose builtin headers (mm_malloc.h…)
#   must be on the include path, in a folder named after the installed clang's version.
# - aarch64-linux: Debian's gcc-aarch64-linux-gnu driving LLD (scripts/link/aarch64-linux.sh).
# - darwin64: x86_64 and arm64 macOS with cargo-zigbuild, which compiles the C parts with zig and
#   joins the two libraries into one universal file; each is linked by scripts/link/darwin.sh.
# Exit status 3, with one line on stderr, when the platform's toolchain is not installed
# (scripts/deps.sh installs them all); any other failure is cargo's.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
platform=${1:?usage: scripts/cross.sh win64|aarch64-linux|darwin64 [--check | cargo command]}
shift

unavailable() {
    echo "$platform: cannot cross-build: $1 (scripts/deps.sh installs it)" >&2
    exit 3
}
sysroot=$(rustc --print sysroot)
need_target() {
    local triple
    for triple in "$@"; do
        [ -d "$sysroot/lib/rustlib/$triple/lib" ] || unavailable "the Rust target $triple is not installed"
    done
}

case "$platform" in
    win64)
        triple=x86_64-pc-windows-gnu
        need_target "$triple"
        command -v x86_64-w64-mingw32-gcc >/dev/null || unavailable "the mingw-w64 linker x86_64-w64-mingw32-gcc is missing"
        # The newest libclang resource folder that has the builtin headers.
        include=$(ls -d /usr/lib/llvm-*/lib/clang/*/include 2>/dev/null | sort -V | while read -r d; do
            [ -f "$d/mm_malloc.h" ] && echo "$d"; done | tail -n 1)
        [ -n "$include" ] || unavailable "libclang's builtin headers (libclang-dev) are missing"
        export BINDGEN_EXTRA_CLANG_ARGS_x86_64_pc_windows_gnu="-I$include"
        cargo=cargo
        ;;
    aarch64-linux)
        triple=aarch64-unknown-linux-gnu
        need_target "$triple"
        command -v aarch64-linux-gnu-gcc >/dev/null || unavailable "the cross gcc aarch64-linux-gnu-gcc is missing"
        [ -f /usr/aarch64-linux-gnu/lib/libc.so.6 ] || unavailable "the arm64 C library (libc6-dev-arm64-cross) is missing"
        cargo=cargo
        ;;
    darwin64)
        triple=universal2-apple-darwin
        need_target aarch64-apple-darwin x86_64-apple-darwin
        # Outside the checkout: zig names its headers relative to the working folder when they lie
        # under it, and bindgen reads them from another folder. scripts/deps.sh installs them here.
        tools=${SHUTTER_FMU_TOOLS:-$HOME/.cache/shutter-fmu}
        # zig and cargo-zigbuild from PyPI in a Python environment of their own; zig runs as
        # `python -m ziglang`, the way cargo-zigbuild also finds the C headers it hands to bindgen.
        python=$tools/macos/bin/python
        [ -x "$python" ] && "$python" -c 'import ziglang' 2>/dev/null || unavailable "zig ($tools/macos, PyPI's ziglang) is missing"
        [ -x "$tools/macos/bin/cargo-zigbuild" ] || unavailable "cargo-zigbuild ($tools/macos) is missing"
        export CARGO_ZIGBUILD_PYTHON_PATH=$python
        # The link's SDK: zig's stub of libSystem, which names Apple silicon's entries arm64e.x1 (read
        # by zig's linker as arm64, unknown to LLD), with that name spelled arm64; the SDK's libc
        # and libm are libSystem too. rustc hands SDKROOT to the linker as its -syslibroot.
        sdk=$tools/darwin-sdk
        mkdir -p "$sdk/usr/lib"
        zig_lib="$("$python" -c 'import ziglang, os; print(os.path.dirname(ziglang.__file__))')/lib"
        sed 's/arm64e\.x1-/arm64-/g' "$zig_lib/libc/darwin/libSystem.tbd" >"$sdk/usr/lib/libSystem.tbd.new"
        if cmp -s "$sdk/usr/lib/libSystem.tbd.new" "$sdk/usr/lib/libSystem.tbd"; then
            rm "$sdk/usr/lib/libSystem.tbd.new"
        else
            mv "$sdk/usr/lib/libSystem.tbd.new" "$sdk/usr/lib/libSystem.tbd"
        fi
        ln -sf libSystem.tbd "$sdk/usr/lib/libc.tbd"
        ln -sf libSystem.tbd "$sdk/usr/lib/libm.tbd"
        export SDKROOT=$sdk
        for t in AARCH64_APPLE_DARWIN X86_64_APPLE_DARWIN; do
            # As environment variables: cargo-zigbuild sets its zig linker only where none is set.
            export "CARGO_TARGET_${t}_LINKER=$root/scripts/link/darwin.sh"
            export "CARGO_TARGET_${t}_RUSTFLAGS=-Clinker-flavor=ld64.lld"
        done
        cargo=$tools/macos/bin/cargo-zigbuild
        ;;
    *)
        echo "scripts/cross.sh: unknown platform '$platform': allowed win64, aarch64-linux, darwin64" >&2
        exit 2
        ;;
esac

if [ "${1:-}" = --check ]; then
    exit 0
fi
if [ $# -eq 0 ]; then
    set -- build -p fmu-binary
fi
command=$1
shift
if [ "$platform" = darwin64 ]; then
    [ "$command" = build ] || { echo "scripts/cross.sh darwin64: only 'build' (cargo zigbuild)" >&2; exit 2; }
    command=zigbuild
fi
exec "$cargo" "$command" --release --locked --target "$triple" "$@"
