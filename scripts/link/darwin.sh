#!/usr/bin/env bash
# The linker of the macOS targets (scripts/cross.sh sets it, with rustc's linker flavor ld64.lld):
# LLVM's Mach-O linker, the rust-lld that ships with the Rust toolchain. zig's own Mach-O linker,
# which cargo-zigbuild would use, ignores -exported_symbols_list and so exports every Rust symbol
# (3,590 of them); zig still compiles the C parts and gives the link its libSystem stub. Here:
# - rustc's exported-symbols list is cut down to the fmi2* and fmi3* functions: rustc lists every
#   #[no_mangle] item of every crate (fmi-sys brings `callback_log`, an importer-side helper);
# - the install name is @rpath/ and the file's name, never the build folder's absolute path: dyld
#   takes a second library of the same absolute install name for the first one already loaded;
# - the library is signed ad hoc on both machines (LLD signs arm64 output by itself, and macOS on
#   Apple silicon loads no unsigned code).
set -euo pipefail
output=
dylib=
expect_list=
expect_output=
for arg in "$@"; do
    if [ -n "$expect_list" ]; then
        # One symbol a line, C names with Mach-O's leading underscore.
        filtered=$(grep -E '^_fmi[23]' "$arg" || true)
        printf '%s\n' "$filtered" >"$arg"
        expect_list=
    elif [ -n "$expect_output" ]; then
        output=$arg
        expect_output=
    fi
    case "$arg" in
        -exported_symbols_list) expect_list=1 ;;
        -o) expect_output=1 ;;
        -dylib) dylib=1 ;;
    esac
done
extra=(-adhoc_codesign)
if [ -n "$dylib" ]; then
    [ -n "$output" ] || { echo "link/darwin.sh: a dylib without -o among the arguments" >&2; exit 2; }
    extra+=(-install_name "@rpath/$(basename "$output")")
fi
host=$(rustc -vV | sed -n 's/^host: //p')
exec "$(rustc --print sysroot)/lib/rustlib/$host/bin/rust-lld" "$@" "${extra[@]}"
