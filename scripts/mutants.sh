#!/usr/bin/env bash
# Mutation testing of the model, numerics, analysis and FMU adapters with cargo-mutants (from
# crates.io, installed into target/tools). What it covers, the tests each mutant runs and the build
# profile are in .cargo/mutants.toml; every other argument goes to cargo-mutants:
#   scripts/mutants.sh                               # the whole campaign (~2,700 mutants: many hours)
#   scripts/mutants.sh -f crates/shutter-model/src/rotor/bearing.rs   # one file
#   scripts/mutants.sh --iterate -f solver.rs        # again, skipping what was caught before
#   git diff origin/main | scripts/mutants.sh --in-diff -   # only the code a change touches
#   scripts/mutants.sh --list                        # the mutants, without running them
#   scripts/mutants.sh --layer                       # the FMI layer (crates/fmi-slave), against its
#                                                    # toy-model tests and the in-process FMI tests
#                                                    # of the adapters, matrix and fuzz corpus
#   scripts/mutants.sh --study                       # the parameter-study code of the command
#                                                    # (src/study/), against tests/study.rs and
#                                                    # tests/sweep.rs
#   scripts/mutants.sh --tests lib,pointing,chain,adapters \
#       -f 'crates/shutter-model/src/pointing/*.rs'
#                                                    # only the suites that reach the files: each
#                                                    # mutant then links 5 test binaries, not 12
# Results go to target/mutants/mutants.out/: caught.txt, missed.txt, timeout.txt, unviable.txt and
# outcomes.json. A missed mutant is a change to the code that no test notices: kill it with a test,
# or add it with its reason to the table of equivalent mutants in docs/mutation-testing.md.
set -euo pipefail
cd "$(dirname "$0")/.."
version=27.1.0
tools=target/tools
if ! "$tools/bin/cargo-mutants" mutants --version 2>/dev/null | grep -q " $version\$"; then
    cargo install cargo-mutants --version "$version" --locked --root "$tools"
fi
mkdir -p target/mutants
# Reads a diff from stdin when asked to (`--in-diff -`): cargo-mutants wants a file.
args=()
while [ $# -gt 0 ]; do
    if [ "$1" = --in-diff ] && [ "${2:-}" = - ]; then
        cat >target/mutants/change.diff
        args+=(--in-diff target/mutants/change.diff)
        shift 2
    elif [ "$1" = --layer ]; then
        # The layer's own crate is outside the configuration (its dlopen-based hardening tests build
        # release binaries per run); these in-process suites cover both versions' entry points. The
        # baseline is skipped: cargo-mutants runs it with the mutated package's tests only, which
        # have none of these targets (each mutant runs them all).
        exec "$tools/bin/cargo-mutants" mutants --no-config --workspace -f 'crates/fmi-slave/src/**/*.rs' \
            --test-package fmi-slave --test-package shutter-fmi --test-package fmu-faults --test-package fmu-fuzz \
            --profile mutants --baseline skip --timeout 60 --build-timeout 600 --output target/mutants/layer "${@:2}" \
            -- --test toy_model --test toy_panic --test fmi3 --test model_description --test fmi3_matrix --test adapters --test corpus
    elif [ "$1" = --study ]; then
        # The study code lives in the root crate, which the configuration leaves out; its tests run
        # sweeps through the release binary, so each mutant takes about 10 s. Pictures and
        # descriptions are read by no test (they are looked at), so their mutants are not tried.
        exec "$tools/bin/cargo-mutants" mutants --no-config -f 'src/study/*.rs' \
            --exclude-re 'draw_pictures|describe|to_json|fmt' --test-package shutter-fmu \
            --profile mutants --timeout-multiplier 3 --output target/mutants/study "${@:2}" \
            -- --test study --test sweep
    elif [ "$1" = --tests ]; then
        # The same configuration with a narrower test selection ("lib" is the unit tests).
        python3 - "${2:?--tests wants a comma-separated list of suites}" >target/mutants/narrow.toml <<'PY'
import sys
suites = [s for s in sys.argv[1].split(",") if s]
selection = [a for s in suites for a in (["--lib"] if s == "lib" else ["--test", s])]
print(open(".cargo/mutants.toml").read())
print("additional_cargo_args = [" + ", ".join(f'"{a}"' for a in selection) + "]")
PY
        args+=(--config target/mutants/narrow.toml)
        shift 2
    else
        args+=("$1")
        shift
    fi
done
# The tests take about a second: a mutant that makes a loop endless is a timeout after 10 s, not
# after the multiple of a baseline run (unless the caller says otherwise).
case " ${args[*]} " in
    *" --timeout "*) ;;
    *) args+=(--timeout 10) ;;
esac
# The mutated code is in the workspace's crates (.cargo/mutants.toml's examine_globs say which), not
# in the root package cargo-mutants would pick by default.
exec "$tools/bin/cargo-mutants" mutants --workspace --output target/mutants "${args[@]}"
