#!/usr/bin/env bash
# Benchmarks with a summary table. Two suites:
#   scripts/bench.sh [solvers] [criterion options]   the solvers (below)
#   scripts/bench.sh fmi [criterion options]         the FMI layer per call and the co-simulation
#       throughput, through the packaged FMU (benches/fmi_calls.rs); REFERENCE_FMUS=<folder of .fmu>
#       adds the Reference FMUs to the same run and the summary gives our figures as ratios to them.
#
# Solver benchmark: 1 s simulated at a constant 0.75 rad/s with the default parameters, adaptive
# Dormand–Prince (tolerance 1e-8 and 1e-9, max_step 1e-3) and RK4 (h = 2e-4, 1e-4), plus one
# right-hand-side evaluation. Runs `cargo bench --bench solvers` (criterion) and prints a summary:
# wall time per simulated second (criterion's median), real-time factor, plate-force error against a
# fine RK4 reference relative to F_b = m_p r w^2, and ratios against the RK4 h = 1e-4 baseline.
#
# Usage: scripts/bench.sh [fmi|solvers] [criterion options, e.g. --sample-size 30 or a benchmark filter]
# Environment: BENCH_CPU=1 pins the benchmark to that CPU with taskset (recommended on a busy
# machine); CARGO_TARGET_DIR / CRITERION_HOME are honoured.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

if ! command -v cargo >/dev/null 2>&1; then
    echo "bench.sh: cargo not found; install Rust (https://rustup.rs) first" >&2
    exit 1
fi

log="$(mktemp "${TMPDIR:-/tmp}/shutter-bench.XXXXXX")"
stamp="$(mktemp "${TMPDIR:-/tmp}/shutter-bench-stamp.XXXXXX")"
trap 'rm -f "$log" "$stamp"' EXIT

suite=solvers
case "${1:-}" in
    fmi | solvers)
        suite="$1"
        shift
        ;;
esac
bench=solvers
[[ "$suite" == fmi ]] && bench=fmi_calls

# Build first (not timed, output kept out of the summary), then run the benchmark binary.
cargo bench --bench "$bench" --no-run

pin=()
if [[ -n "${BENCH_CPU:-}" ]]; then
    if command -v taskset >/dev/null 2>&1; then
        pin=(taskset -c "$BENCH_CPU")
    else
        echo "bench.sh: taskset not found, BENCH_CPU ignored" >&2
    fi
fi
touch "$stamp"
${pin[@]+"${pin[@]}"} cargo bench --bench "$bench" -- "$@" | tee "$log"

# Where criterion wrote its estimates.
target_dir="${CARGO_TARGET_DIR:-}"
if [[ -z "$target_dir" ]]; then
    target_dir="$(cargo metadata --format-version 1 --no-deps 2>/dev/null \
        | sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p')"
fi
target_dir="${target_dir:-target}"
criterion_dir="${CRITERION_HOME:-$target_dir/criterion}"

# Median point estimate [ns] of one benchmark, or "-" when it did not run in this invocation.
median_ns() {
    local file="$criterion_dir/$1/new/estimates.json"
    if [[ -f "$file" && "$file" -nt "$stamp" ]]; then
        sed -E 's/.*"median":\{"confidence_interval":\{[^}]*\},"point_estimate":([^,}]*).*/\1/' "$file"
    else
        echo "-"
    fi
}

if [[ "$suite" == fmi ]]; then
    echo
    echo "== summary: ns per call (criterion medians); ratio = ours / the fastest Reference FMU of the same run =="
    models=(ShutterMicrovibration TelescopePointing)
    references=()
    for dir in "$criterion_dir"/fmi_get_real_1_*; do
        name="${dir##*/fmi_get_real_1_}"
        [[ " ${models[*]} " == *" $name "* ]] && continue
        [[ "$(median_ns "fmi_get_real_1_$name")" != "-" ]] && references+=("$name")
    done
    printf "%-22s" "call"
    for m in "${models[@]}" ${references[@]+"${references[@]}"}; do printf " %22s" "$m"; done
    [[ ${#references[@]} -gt 0 ]] && printf " %14s" "ratio"
    echo
    for call in get_real_1 get_real_6 set_real_1 state_get_set serialize_deserialize instantiate_free; do
        printf "%-22s" "$call"
        values=()
        for m in "${models[@]}" ${references[@]+"${references[@]}"}; do
            v="$(median_ns "fmi_${call}_$m")"
            values+=("$v")
            if [[ "$v" == "-" ]]; then printf " %22s" "-"; else printf " %19.1f ns" "$v"; fi
        done
        if [[ ${#references[@]} -gt 0 ]]; then
            echo "${values[*]}" | awk -v n="${#models[@]}" '{
                best = ""; for (i = n + 1; i <= NF; i++) if ($i != "-" && (best == "" || $i + 0 < best)) best = $i + 0
                lo = ""; hi = ""; for (i = 1; i <= n; i++) if ($i != "-") { if (lo == "" || $i + 0 < lo) lo = $i + 0; if (hi == "" || $i + 0 > hi) hi = $i + 0 }
                if (best == "" || lo == "") printf " %14s", "-"; else printf " %6.1f-%.1fx", lo / best, hi / best }'
        fi
        echo
    done
    echo
    echo "== co-simulation: the default stroke, set ω and dω/dt, fmi2DoStep, get the six loads; beside the library alone =="
    printf "%-8s %12s %12s %10s %10s %12s %16s\n" "step" "FMU" "direct" "RTF FMU" "RTF dir." "FMU/direct" "per step"
    grep '^cosim: ' "$log" | while read -r _ step sim; do
        step="${step#step=}"
        sim="${sim#sim_s=}"
        fmu="$(median_ns "cosim/${step}_fmu")"
        direct="$(median_ns "cosim/${step}_direct")"
        [[ "$fmu" == "-" || "$direct" == "-" ]] && continue
        awk -v step="$step" -v sim="$sim" -v fmu="$fmu" -v dir="$direct" 'BEGIN {
            h = (step == "1ms") ? 1e-3 : 1e-4; n = sim / h
            printf "%-8s %9.2f ms %9.2f ms %9.0fx %9.0fx %11.3f %13.0f ns\n", step, fmu / 1e6, dir / 1e6, sim * 1e9 / fmu, sim * 1e9 / dir, fmu / dir, (fmu - dir) / n }'
    done
    echo "(per step = (FMU − direct) / steps: what the FMI calls of one communication step add to the physics.)"
    exit 0
fi

echo
echo "== summary (criterion medians; error from the accuracy pass above; baseline rk4_h1e-4) =="
{
    grep '^accuracy: .*err_rel=' "$log" | while read -r _ id rest; do
        err="${rest#err_rel=}"
        err="${err%% *}"
        quick="${rest#*quick_wall_s=}"
        quick="${quick%% *}"
        echo "$id $err $(median_ns "simulate_1s/$id") $quick"
    done
} | awk -v base="rk4_h1e-4" '
    { id[NR] = $1; err[NR] = $2; ns[NR] = $3; quick[NR] = $4; if ($1 == base) { bns = $3; berr = $2 } }
    END {
        printf "%-18s %14s %10s %12s %10s %14s %12s\n", "configuration", "wall/sim-s", "RTF", "(quick RTF)", "err/F_b", "speed vs base", "err vs base"
        for (i = 1; i <= NR; i++) {
            qrtf = (quick[i] > 0) ? sprintf("%.0fx", 1 / quick[i]) : "-"
            if (ns[i] == "-") {
                printf "%-18s %14s %10s %12s %10.2e %14s %12s\n", id[i], "not run", "-", qrtf, err[i], "-", "-"
                continue
            }
            speed = (bns != "" && bns != "-") ? sprintf("%.2fx", bns / ns[i]) : "-"
            ratio = (berr != "" && err[i] > 0) ? sprintf("%.3g", err[i] / berr) : "-"
            printf "%-18s %11.3f ms %9.0fx %12s %10.2e %14s %12s\n", id[i], ns[i] / 1e6, 1e9 / ns[i], qrtf, err[i], speed, ratio
        }
    }'
deriv="$(median_ns derivative/single)"
if [[ "$deriv" != "-" ]]; then
    awk -v ns="$deriv" 'BEGIN { printf "derivative (one right-hand-side evaluation): %.1f ns\n", ns }'
fi
echo "(RTF = simulated s per wall s from criterion's median; quick RTF = from the accuracy pass's median"
echo " of repeated runs, less sensitive to other load; speed vs base = baseline wall / wall; err vs base ="
echo " error / baseline error. On a shared machine set BENCH_CPU=<cpu> and rerun to confirm.)"
