#!/usr/bin/env bash
# Installs what the build and the tests need, where it is missing (idempotent):
# - from Debian: libclang-dev (bindgen in fmi-sys), libxml2-utils (xmllint for the XSD check),
#   python3-venv, valgrind (memcheck over the FMU's instantiate/step/free cycles);
# - rustfmt and clippy (test.sh checks the formatting and the lints), with rustup;
# - for the Windows binary: the Rust target x86_64-pc-windows-gnu (rustup), mingw-w64's C toolchain
#   (the linker) and wine64 (the tests run the win64 binary under it), from Debian.
# The Windows part is not fatal here: main.sh then packages linux64 only and says so, and test.sh
# fails on it (scripts/cross-win64.sh --check tells which piece is missing).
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
triple=x86_64-pc-windows-gnu
if [ ! -d "$(rustc --print sysroot)/lib/rustlib/$triple/lib" ]; then
    echo "installing the Rust target $triple" >&2
    rustup target add "$triple" >/dev/null || echo "deps: could not install the Rust target $triple" >&2
fi
for component in rustfmt clippy; do
    if ! cargo "${component/rustfmt/fmt}" --version >/dev/null 2>&1; then
        echo "installing the Rust component $component" >&2
        rustup component add "$component" >/dev/null
    fi
done
