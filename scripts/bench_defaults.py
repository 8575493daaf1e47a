"""The speed and accuracy a user gets by default, command line end to end (`scripts/bench.sh defaults`).

Runs `shutter-fmu simulate` as a user does, CSV every 10 ms, on the runs where the default solver
matters most: the long stroke (a 20 s hold) and 60 s at constant speed, plus the default stroke at its
default 0.1 ms output. Each with the default settings, with the previous default (Dormand–Prince at
`solver.max_step` = 1 ms) and with the reference (Dormand–Prince at tolerance 1e-12, steps ≤ 0.1 ms).
Times are the fastest of REPEATS whole processes; ratios are against the previous default of the
same run. The error is the largest plate-load error against the reference at the output samples,
relative to each channel's peak on strokes and to the imbalance force m_p r ω² at constant speed;
beside it, the same error relative to the largest peak of the three forces or of the three moments
(a channel whose peak is a small share of the others', as Fx is, carries the solver's error at the
others' scale).
"""

import argparse
import json
import os
import subprocess
import tempfile
import time

import numpy as np

BINARY = "target/release/shutter-fmu"
REPEATS = int(os.environ.get("DEFAULTS_BENCH_REPEATS", "5"))
CHANNELS = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]

# Each run: key, title, arguments, simulated time [s], what the error is relative to.
RUNS = [
    ("long", "long stroke (20 s hold), 20.42 s, CSV every 10 ms", ["--set", "drive.hold_time=20", "--duration", "20.42", "--dt", "0.01"],
     20.42, "peak"),
    ("constant", "constant 0.75 rad/s, 60 s, CSV every 10 ms", ["--profile", "constant", "--duration", "60", "--dt", "0.01"], 60.0,
     "imbalance"),
    ("stroke", "default stroke, 2.42 s, CSV every 0.1 ms", [], 2.42, "peak"),
    ("stroke-10ms", "default stroke, 2.42 s, CSV every 10 ms", ["--dt", "0.01"], 2.42, "peak"),
    # Edges of the parameter space: the balls losing contact at 10 rad/s; contacts stiffened 100×.
    ("contact-loss", "stroke at 10 rad/s (contact loss), CSV every 1 ms", ["--speed", "10", "--dt", "0.001"], 2.42, "peak"),
    ("preload", "stroke at preload 5000 N, CSV every 1 ms", ["--set", "bearing.preload=5000", "--dt", "0.001"], 2.42, "peak"),
]
# The cost of a CSV row: the default stroke's two output intervals ("stroke", "stroke-10ms"), the
# difference of their times over the difference of their rows (24 201 against 243): each row is one
# sample of the solver's dense output, its plate loads and 16 numbers written.
CONFIGS = [
    ("default", []),
    ("previous default (adaptive, max_step 1 ms)", ["--set", "solver.method=adaptive", "--set", "solver.max_step=0.001"]),
]
REFERENCE = ["--set", "solver.method=adaptive", "--set", "solver.tolerance=1e-12", "--set", "solver.max_step=1e-4"]


def parameters(*names):
    """Parameters' defaults, from one `shutter-fmu params` (its third column)."""
    out = subprocess.run([BINARY, "params"], check=True, capture_output=True, text=True).stdout
    defaults = {fields[0]: fields[2] for fields in map(str.split, out.splitlines()) if len(fields) > 2}
    missing = [n for n in names if n not in defaults]
    if missing:
        raise SystemExit(f"bench_defaults: no parameter {', '.join(missing)} in `shutter-fmu params`")
    return [float(defaults[n]) for n in names]


def simulate(args, out):
    start = time.perf_counter()
    subprocess.run([BINARY, "simulate", *args, "--out", out], check=True, capture_output=True)
    return time.perf_counter() - start


def loads(path):
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {c: data[c] for c in CHANNELS}


def main():
    global BINARY
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("binary", nargs="?", default=BINARY)
    parser.add_argument("--runs", default=",".join(r[0] for r in RUNS),
                        help=f"comma-separated keys of the runs to make (default all: {', '.join(r[0] for r in RUNS)})")
    parser.add_argument("--json", help="also write the figures to this file")
    args = parser.parse_args()
    BINARY = args.binary
    wanted = args.runs.split(",")
    unknown = [k for k in wanted if k not in {r[0] for r in RUNS}]
    if unknown:
        raise SystemExit(f"bench_defaults: unknown run {', '.join(unknown)}: allowed {', '.join(r[0] for r in RUNS)}")
    mass, radius, speed = parameters("blade.mass", "blade.radius", "drive.speed")
    imbalance = mass * radius * speed**2
    print(f"Defaults end to end: fastest of {REPEATS} processes, ratios to the previous default of this run")
    print(f"{'run':<52} {'configuration':<44} {'wall ms':>8} {'× real':>7} {'÷ previous':>10} {'error':>9} {'of F, M':>9}")
    default_walls, figures = {}, []
    with tempfile.TemporaryDirectory() as folder:
        for key, title, run_args, duration, scale in (r for r in RUNS if r[0] in wanted):
            reference_csv = os.path.join(folder, "reference.csv")
            simulate(run_args + REFERENCE, reference_csv)
            reference = loads(reference_csv)
            rows = []
            for name, config in CONFIGS:
                csv = os.path.join(folder, "run.csv")
                wall = min(simulate(run_args + config, csv) for _ in range(REPEATS))
                run = loads(csv)
                norms = {c: imbalance if scale == "imbalance" else np.abs(reference[c]).max() for c in CHANNELS}
                error = max(np.abs(run[c] - reference[c]).max() / norms[c] for c in CHANNELS if norms[c] > 0)
                group_peak = {c: max(norms[d] for d in CHANNELS if d[0] == c[0]) for c in CHANNELS}
                group_error = max(np.abs(run[c] - reference[c]).max() / group_peak[c] for c in CHANNELS if group_peak[c] > 0)
                rows.append((name, wall, error, group_error))
            previous = rows[1][1]
            default_walls[key] = rows[0][1]
            for name, wall, error, group_error in rows:
                print(f"{title:<52} {name:<44} {wall * 1e3:8.1f} {duration / wall:7.0f} {previous / wall:10.2f} {error:9.1e} {group_error:9.1e}")
                figures.append(dict(run=key, title=title or figures[-1]["title"], configuration=name, wall_s=wall,
                                    real_time_factor=duration / wall, versus_previous=previous / wall, error=error,
                                    error_of_group=group_error))
                title = ""
    if "stroke" in default_walls and "stroke-10ms" in default_walls:
        row_count = (round(2.42 / 1e-4) + 1) - (round(2.42 / 1e-2) + 1)
        print(f"a CSV row (sample, plate loads, 16 numbers), default settings: "
              f"{(default_walls['stroke'] - default_walls['stroke-10ms']) / row_count * 1e9:.0f} ns")
    print(f"error: of the peak of each channel on strokes, of m_p r ω² = {imbalance:.4g} N at constant speed;")
    print("of F, M: of the largest peak of the forces (moments) on strokes")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(figures, f, indent=1)


if __name__ == "__main__":
    main()
