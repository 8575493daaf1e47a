#!/usr/bin/env bash
# The linker of the aarch64-unknown-linux-gnu target (.cargo/config.toml): Debian's cross gcc as the
# driver (its crt files and the arm64 glibc), with LLVM's linker under it, the rust-lld that ships
# with the Rust toolchain. The FMU binary's build script adds a version script beside rustc's own
# (crates/fmu-binary/build.rs); GNU ld refuses a second anonymous version script, LLD takes both,
# and it is the linker rustc uses on x86_64 Linux, so both Linux libraries are linked alike.
set -euo pipefail
host=$(rustc -vV | sed -n 's/^host: //p')
exec "${AARCH64_GCC:-aarch64-linux-gnu-gcc}" -fuse-ld=lld -B"$(rustc --print sysroot)/lib/rustlib/$host/bin/gcc-ld" "$@"
