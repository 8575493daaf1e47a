#!/usr/bin/env bash
# Installs what the build and the tests need, where it is missing (idempotent):
# - from Debian: libclang-dev (bindgen in fmi-sys), libxml2-utils (xmllint for the XSD check),
#   python3-venv, valgrind (memcheck over the FMU's instantiate/step/free cycles);
# - rustfmt and clippy (test.sh checks the formatting and the lints), with rustup;
# - for the Windows binary: the Rust target x86_64-pc-windows-gnu (rustup), mingw-w64's C toolchain
#   (the linker) and wine64 (the tests run the win64 binary under it), from Debian;
# - for the aarch64 Linux binary: the Rust target, Debian's cross gcc and arm64 C library, and
#   qemu-user (the tests run the binary and its importer under qemu-aarch64);
# - for the macOS binaries: the Rust targets of both Mac machines, and zig and cargo-zigbuild from
#   PyPI in ~/.cache/shutter-fmu/macos (scripts/cross.sh says why not in target/).
# The cross parts are not fatal here: main.sh then packages the platforms it can build and says in
# one line which it skips, and test.sh fails on it (scripts/cross.sh PLATFORM --check tells which
# piece is missing).
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
updated=
apt_install() {
    [ -n "$updated" ] || { apt-get update -qq && updated=1; }
    apt-get install -y -qq "$@" >/dev/null
}
missing() {
    local pkg
    for pkg in "$@"; do dpkg -s "$pkg" >/dev/null 2>&1 || echo "$pkg"; done
}

core=($(missing libclang-dev libxml2-utils python3-venv valgrind))
if [ ${#core[@]} -gt 0 ]; then
    echo "installing ${core[*]}" >&2
    apt_install "${core[@]}"
fi

windows=($(missing gcc-mingw-w64-x86-64 wine64))
if [ ${#windows[@]} -gt 0 ]; then
    echo "installing ${windows[*]} (the Windows cross build and its Wine tests)" >&2
    # Without recommends: wine64's pull in fonts and desktop integration the tests do not use.
    apt_install --no-install-recommends "${windows[@]}" || echo "deps: could not install ${windows[*]} from Debian" >&2
fi
arm=($(missing gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user))
if [ ${#arm[@]} -gt 0 ]; then
    echo "installing ${arm[*]} (the aarch64 Linux cross build and its QEMU tests)" >&2
    apt_install --no-install-recommends "${arm[@]}" || echo "deps: could not install ${arm[*]} from Debian" >&2
fi
for triple in x86_64-pc-windows-gnu aarch64-unknown-linux-gnu aarch64-apple-darwin x86_64-apple-darwin; do
    if [ ! -d "$(rustc --print sysroot)/lib/rustlib/$triple/lib" ]; then
        echo "installing the Rust target $triple" >&2
        rustup target add "$triple" >/dev/null || echo "deps: could not install the Rust target $triple" >&2
    fi
done
# The macOS build's zig and cargo-zigbuild, from PyPI; the stamp holds the pins, so a change reinstalls.
macos=${SHUTTER_FMU_TOOLS:-$HOME/.cache/shutter-fmu}/macos
if ! cmp -s scripts/requirements-macos.txt "$macos/.requirements" 2>/dev/null; then
    echo "installing zig and cargo-zigbuild (scripts/requirements-macos.txt) into $macos" >&2
    if python3 -m venv "$macos" &&
        "$macos/bin/python" -m pip install --quiet --disable-pip-version-check -r scripts/requirements-macos.txt; then
        cp scripts/requirements-macos.txt "$macos/.requirements"
    else
        echo "deps: could not install zig and cargo-zigbuild from PyPI" >&2
    fi
fi
for component in rustfmt clippy; do
    if ! cargo "${component/rustfmt/fmt}" --version >/dev/null 2>&1; then
        echo "installing the Rust component $component" >&2
        rustup component add "$component" >/dev/null
    fi
done
