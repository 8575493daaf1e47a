#!/usr/bin/env bash
# Runs every test of the project on a fresh machine: what it needs is installed here, not by hand.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/deps.sh
# The formatting (rustfmt.toml) and every lint, before the long builds: quick, and a failure here
# names the line.
cargo fmt --all --check
cargo clippy --locked --workspace --all-targets -- -D warnings
# The FMU's shared libraries and the CLI first: the importer and Python tests load what this builds,
# and every FMU they package carries the win64 DLL (a release without it is a failed release, so a
# missing cross toolchain stops here with the line saying what is missing).
scripts/build.sh --require-win64 -- -p fmi2-host -p fmu-faults --lib --bin fmu-run --bin panic-sites
cargo test --release --locked --workspace
scripts/venv.sh
.venv/bin/python -m pytest -q tests/python
# A bounded fuzzing campaign of the FMI surface (45 s per target); scripts/fuzz.sh alone runs long ones.
scripts/fuzz.sh 45
