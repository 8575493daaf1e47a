#!/usr/bin/env bash
# Benchmarks with a summary table. Four suites:
#   scripts/bench.sh [solvers] [criterion options]   the solvers (below)
#   scripts/bench.sh defaults                         the default settings end to end through the
#       command line, against the previous default and a 1e-12 reference (scripts/bench_defaults.py)
#   scripts/bench.sh sweep                            a 1000-sample parameter study (benches/sweep.rs):
#       per-sample cost and accuracy against the 10 µs reference chain, and the whole study's wall
#       time on every core (it prints its own table; BENCH_CPU does not apply: it uses all cores)
#   scripts/bench.sh fmi [criterion options]         the FMI layer per call and the co-simulation
#       throughput, through the packaged FMU (benches/fmi_calls.rs); REFERENCE_FMUS=<folder of .fmu>
#       adds the Reference FMUs to the same run and the summary gives our figures as ratios to them.
#   scripts/bench.sh summary [criterion options]     the default path in one run and one table
#       (scripts/bench_summary.py): the command line's real-time factors end to end, the FMU's in
#       co-simulation and its ratio to the library, and the FMI calls beside the Reference FMUs
#       (built by scripts/reference_fmus.sh unless REFERENCE_FMUS is set); BENCH_SUMMARY_OUT=FILE.md
#       also writes the table to a file.
#
# Solver benchmark (benches/solvers.rs): four scenarios (10 s at constant speed, the default stroke,
# the paper's eight-speed waterfall, the stroke stepped at 1 ms as a co-simulation master steps the
# FMU) with adaptive Dormand–Prince, the Rosenbrock method RODAS4 and RK4, plus the pieces of a
# Rosenbrock step. Prints per scenario: steps, wall time per simulated second (criterion's median),
# real-time factor, plate-force error against a fine reference, and the speed ratio against today's
# default measured in the same run. SOLVER_BENCH_CONFIGS=method:tolerance:max_step,... and
# SOLVER_BENCH_SCENARIOS=id,... narrow the run.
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
    fmi | solvers | summary)
        suite="$1"
        shift
        ;;
    sweep)
        cargo bench --locked --bench sweep
        exit 0
        ;;
    defaults)
        cargo build --release --locked --bin shutter-fmu
        [[ -x .venv/bin/python ]] || scripts/venv.sh
        .venv/bin/python scripts/bench_defaults.py target/release/shutter-fmu
        exit 0
        ;;
esac
bench=solvers
[[ "$suite" == fmi || "$suite" == summary ]] && bench=fmi_calls
if [[ "$suite" == summary ]]; then
    cargo build --release --locked --bin shutter-fmu
    [[ -x .venv/bin/python ]] || scripts/venv.sh
    if [[ -z "${REFERENCE_FMUS:-}" ]]; then
        if REFERENCE_FMUS="$(scripts/reference_fmus.sh)"; then
            export REFERENCE_FMUS
        else
            echo "bench.sh: the Reference FMUs could not be built; the table goes without them" >&2
        fi
    fi
fi

# Build first (not timed, output kept out of the summary), then run the benchmark binary.
cargo bench --locked --bench "$bench" --no-run

pin=()
if [[ -n "${BENCH_CPU:-}" ]]; then
    if command -v taskset >/dev/null 2>&1; then
        pin=(taskset -c "$BENCH_CPU")
    else
        echo "bench.sh: taskset not found, BENCH_CPU ignored" >&2
    fi
fi
touch "$stamp"
${pin[@]+"${pin[@]}"} cargo bench --locked --bench "$bench" -- "$@" | tee "$log"

# Where criterion wrote its estimates.
target_dir="${CARGO_TARGET_DIR:-}"
if [[ -z "$target_dir" ]]; then
    target_dir="$(cargo metadata --locked --format-version 1 --no-deps 2>/dev/null \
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

if [[ "$suite" == summary ]]; then
    defaults="$(mktemp "${TMPDIR:-/tmp}/shutter-bench-defaults.XXXXXX")"
    ${pin[@]+"${pin[@]}"} .venv/bin/python scripts/bench_defaults.py target/release/shutter-fmu --runs long,constant --json "$defaults"
    echo
    echo "== the default path, one run =="
    .venv/bin/python scripts/bench_summary.py --defaults "$defaults" --criterion "$criterion_dir" --since "$stamp" --log "$log" \
        ${BENCH_SUMMARY_OUT:+--out "$BENCH_SUMMARY_OUT"}
    rm -f "$defaults"
    exit 0
fi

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
    printf "%-8s %-11s %12s %12s %10s %10s %12s %16s %12s\n" "step" "solver" "FMU" "direct" "RTF FMU" "RTF dir." "FMU/direct" "per step" "means cost"
    grep '^cosim: ' "$log" | while read -r _ step solver sim; do
        step="${step#step=}"
        solver="${solver#solver=}"
        sim="${sim#sim_s=}"
        suffix=""
        [[ "$solver" != adaptive ]] && suffix="_$solver"
        fmu="$(median_ns "cosim/${step}_fmu${suffix}")"
        direct="$(median_ns "cosim/${step}_direct${suffix}")"
        pointwise="$(median_ns "cosim/${step}_direct_no_means${suffix}")"
        [[ "$fmu" == "-" || "$direct" == "-" ]] && continue
        awk -v step="$step" -v solver="$solver" -v sim="$sim" -v fmu="$fmu" -v dir="$direct" -v pw="$pointwise" 'BEGIN {
            h = (step == "1ms") ? 1e-3 : 1e-4; n = sim / h
            means = (pw == "-") ? "-" : sprintf("%.3f", dir / pw)
            printf "%-8s %-11s %9.2f ms %9.2f ms %9.0fx %9.0fx %11.3f %13.0f ns %12s\n", step, solver, fmu / 1e6, dir / 1e6, sim * 1e9 / fmu, sim * 1e9 / dir, fmu / dir, (fmu - dir) / n, means }'
    done
    echo "(direct: the library with the loads' step means, the FMU's work; per step = (FMU − direct) / steps: what the FMI"
    echo " calls of one communication step add to the physics; means cost = direct / the library without the step means.)"
    echo "FMU/library in paired rounds (one FMU run and one library run back to back; median and quartiles of the ratios):"
    grep '^cosim-paired: ' "$log" | sed 's/^cosim-paired: /  /' || true
    exit 0
fi

echo
echo "== summary per scenario (criterion medians; error and work from the accuracy pass above; baseline adaptive_tol1e-9_h1e-3, the previous default) =="
{
    grep '^scenario: ' "$log" | while read -r _ scenario sim; do echo "S $scenario ${sim#sim_s=}"; done
    grep '^accuracy: .*err_rel=' "$log" | while read -r _ scenario id rest; do
        err="${rest#err_rel=}"
        err="${err%% *}"
        steps="${rest#*steps=}"
        steps="${steps%% *}"
        echo "A $scenario $id $err $steps $(median_ns "$scenario/$id")"
    done
} | awk -v base="adaptive_tol1e-9_h1e-3" '
    $1 == "S" { sim[$2] = $3; order[++n] = $2; next }
    { k = $2 SUBSEP $3; rows[$2] = rows[$2] " " $3; err[k] = $4; steps[k] = $5; ns[k] = $6 }
    END {
        for (s = 1; s <= n; s++) {
            sc = order[s]
            printf "-- %s (%s simulated s)\n", sc, sim[sc]
            printf "%-28s %8s %14s %10s %11s %10s\n", "configuration", "steps", "wall/sim-s", "RTF", "error", "vs previous"
            b = ns[sc, base]
            m = split(rows[sc], ids, " ")
            for (i = 1; i <= m; i++) {
                k = sc SUBSEP ids[i]
                if (ns[k] == "-") { printf "%-28s %8s %14s %10s %11.2e %10s\n", ids[i], steps[k], "not run", "-", err[k], "-"; continue }
                ratio = (b != "" && b != "-") ? sprintf("%.2fx", b / ns[k]) : "-"
                printf "%-28s %8s %11.3f ms %9.0fx %11.2e %10s\n", ids[i], steps[k], ns[k] / 1e6 / sim[sc], sim[sc] * 1e9 / ns[k], err[k], ratio
            }
        }
    }'
for part in single linearize factor solve; do
    v="$(median_ns "derivative/$part")"
    [[ "$v" != "-" ]] && awk -v part="$part" -v ns="$v" 'BEGIN { printf "derivative/%-10s %8.1f ns\n", part, ns }'
done
echo "(single: one right-hand-side evaluation; linearize: f, its Jacobian and df/dt; factor: c·I − J for one"
echo " Rosenbrock step; solve: one of its six stage solves. RTF = simulated s per wall s; vs previous = wall"
echo " of the previous default (adaptive_tol1e-9_h1e-3) / wall. Errors: the largest plate-force error on a 1 ms grid against Dormand-Prince"
echo " at tolerance 1e-12, relative to m_p r w^2 at constant speed and to the peak force on strokes."
echo " On a shared machine set BENCH_CPU=<cpu> and rerun to confirm.)"
