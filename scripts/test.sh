#!/usr/bin/env bash
# Runs every test of the project on a fresh machine: what it needs is installed here, not by hand.
set -euo pipefail
cd "$(dirname "$0")/.."
# The tracked files as they are before the run (a commit object of the work tree, made without
# touching it; none when it is clean), so the end can check that the run changed none of them.
tracked_before=
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
    tracked_before="$(git stash create)"
    tracked_before="${tracked_before:-$(git rev-parse HEAD)}"
fi

scripts/deps.sh
# The formatting (rustfmt.toml) and every lint, before the long builds: quick, and a failure here
# names the line. In the release profile, as the builds below: the build scripts and proc macros it
# compiles (at the release profile's opt-level 0 for them, not the dev profile's 2 for
# dependencies) are the ones the release build then reuses, 3 minutes less on 2 cores (measured
# 76 + 141 s against 229 + 185 s). No code here depends on debug_assertions, so the lints are the same.
cargo fmt --all --check
cargo clippy --release --locked --workspace --all-targets -- -D warnings
# The FMU's shared libraries and the CLI first: the importer and Python tests load what this builds,
# and every FMU they package carries the win64, aarch64-linux and darwin64 binaries (a release
# without one is a failed release, so a missing cross toolchain stops here with the line saying
# what is missing). The Windows and aarch64 builds carry the importer and the panic-site runner
# the Wine and QEMU tests run.
scripts/build.sh --require -- -p fmi2-host -p fmu-faults --lib --bin fmu-run --bin panic-sites
cargo test --release --locked --workspace
scripts/venv.sh
# The slowest tests are listed, so a run that grows past the CI budget says where.
.venv/bin/python -m pytest -q --durations=15 tests/python
# A bounded fuzzing campaign of the FMI surface (45 s per target); scripts/fuzz.sh alone runs long ones.
scripts/fuzz.sh 45

# A test run leaves the checkout as it found it: no tracked file (a lock file, a committed
# modelDescription, a corpus) may be rewritten by a build or a test.
if [ -n "$tracked_before" ]; then
    changed="$(git diff --name-only "$tracked_before" --)"
    if [ -n "$changed" ]; then
        echo "test.sh: the run changed tracked files (a stale lock file or a generated file not committed?):" >&2
        echo "$changed" | sed 's/^/  /' >&2
        git diff --stat "$tracked_before" -- >&2
        exit 1
    fi
fi
