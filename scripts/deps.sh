#!/usr/bin/env bash
# Installs the Debian packages the build and the tests need, where they are missing:
# libclang-dev (bindgen in fmi-sys), libxml2-utils (xmllint for the XSD check), python3-venv,
# valgrind (memcheck over the FMU's instantiate/step/free cycles).
set -euo pipefail
missing=()
for pkg in libclang-dev libxml2-utils python3-venv valgrind; do
    dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "installing ${missing[*]}" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq "${missing[@]}" >/dev/null
fi
