#!/usr/bin/env bash
# Fuzzes the FMI surface with the cargo-fuzz targets of fuzz/ (the harnesses are crates/fmu-fuzz):
#   call_sequence  random fmi2* call sequences with random arguments on up to three instances
#   fmi3_sequence  random fmi3* call sequences on up to two instances, against FMI 3.0's sequence
#   exchange_sequence  random fmi2* calls on a Model Exchange instance, against FMI 2.0's Model
#                  Exchange sequence
#   state_bytes    random bytes as a serialized FMU state (DeSerialize, Set, step, read)
#
# Usage: scripts/fuzz.sh [SECONDS] [TARGET...]
#   SECONDS  per target: the argument, else $FUZZ_SECONDS, else 600 (a long campaign). CI runs a
#            bounded one, e.g. `scripts/fuzz.sh 45`.
#   TARGET   call_sequence, state_bytes, fmi3_sequence and/or exchange_sequence; all four by default.
#   FUZZ_ARGS  extra libFuzzer flags, e.g. FUZZ_ARGS="-fork=1 -ignore_crashes=1" to keep going past
#            findings in a long campaign.
#
# Stable Rust is enough (--sanitizer none); cargo-fuzz 0.13.2 is installed into target/tools on
# first use. Each target starts from fuzz/corpus/<target> and fuzz/seeds/<target>, which it only
# reads; inputs that reach new code go to target/fuzz-corpus/<target>, so running the tests leaves
# the work tree clean. The script exits non-zero at the first finding (a
# panic of the oracle, a crash, a hang over 10 s); libFuzzer writes its input to
# fuzz/artifacts/<target>/. To see what such an input does:
#   FMU_FUZZ_TRACE=1 cargo run -p fmu-fuzz --example replay -- <target> fuzz/artifacts/<target>/<file>
# To commit what a long campaign found, merge it into the committed corpus minimised (the bug-* and
# regress-* reproducers stay), then commit fuzz/corpus/ — `cargo test -p fmu-fuzz` replays it:
#   cd fuzz && cp ../target/fuzz-corpus/<target>/* corpus/<target>/ &&
#   ../target/tools/bin/cargo-fuzz cmin --sanitizer none <target> corpus/<target> -- -max_len=<as below>
set -euo pipefail
cd "$(dirname "$0")/.."

seconds="${1:-${FUZZ_SECONDS:-600}}"
[ $# -gt 0 ] && shift
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(call_sequence state_bytes fmi3_sequence exchange_sequence)

tools="$PWD/target/tools"
cargo_fuzz="$tools/bin/cargo-fuzz"
if ! "$cargo_fuzz" --version 2>/dev/null | grep -q " 0\.13\.2"; then
    cargo install cargo-fuzz --version 0.13.2 --locked --root "$tools"
fi

cd fuzz
# cargo-fuzz has no --locked of its own: check here that fuzz/Cargo.lock is current, so that a stale
# lock fails the run instead of being rewritten by the build below.
cargo metadata --locked --format-version 1 >/dev/null
"$cargo_fuzz" build --sanitizer none
for target in "${targets[@]}"; do
    case "$target" in
        # 64 operations of a few bytes each; a serialized state is about 1.5 kB.
        call_sequence) max_len=512 ;;
        state_bytes) max_len=4096 ;;
        fmi3_sequence) max_len=512 ;;
        exchange_sequence) max_len=512 ;;
        *) echo "unknown target '$target' (call_sequence, state_bytes, fmi3_sequence or exchange_sequence)" >&2; exit 2 ;;
    esac
    found="../target/fuzz-corpus/$target"
    mkdir -p "$found"
    # libFuzzer writes new inputs into its first corpus folder and only reads the others.
    # shellcheck disable=SC2086 # FUZZ_ARGS is a list of flags
    "$cargo_fuzz" run --sanitizer none "$target" "$found" "corpus/$target" "seeds/$target" -- \
        -max_total_time="$seconds" -max_len="$max_len" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 ${FUZZ_ARGS:-}
done
