"""One table of the default path's speed, from one run of `scripts/bench.sh summary`.

Reads what that run measured: the command line end to end (`scripts/bench_defaults.py --json`), and
criterion's medians of `benches/fmi_calls.rs` (the FMU in co-simulation beside the library alone, and
the FMI calls beside the Reference FMUs). Only estimates written after `--since` count, so every
figure and ratio comes from the same run.

The FMU's ratio to the library comes from the benchmark's paired rounds (`cosim-paired:` lines of
its log: one FMU run and one library run back to back, the median of the per-round ratios with its
quartiles), which a shared host's drifting load disturbs far less than two criterion medians taken
minutes apart.

Usage: bench_summary.py --defaults FILE.json --criterion DIR --since STAMP --log BENCH.log [--out FILE.md]
"""

import argparse
import datetime
import json
import os
import platform
import sys

# Criterion ids (folders) of the per-call rows, with what each measures.
CALLS = [
    ("get_real_1", "fmi2GetReal, 1 value"),
    ("get_real_6", "fmi2GetReal, 6 values"),
    ("set_real_1", "fmi2SetReal, 1 input"),
    ("state_get_set", "fmi2GetFMUstate + fmi2SetFMUstate"),
    ("serialize_deserialize", "fmi2SerializedFMUstateSize + Serialize + DeSerialize"),
    ("instantiate_free", "fmi2Instantiate + fmi2FreeInstance"),
]
OURS = ("ShutterMicrovibration", "TelescopePointing")
# The co-simulation rows: communication step, its label in the ids, steps of the 2.42 s stroke.
COSIM = [("1 ms", "1ms", 2420), ("0.1 ms", "0.1ms", 24200)]
STROKE_S = 2.42


def median_ns(criterion, benchmark, since):
    """Criterion's median [ns] of one benchmark of this run, or None."""
    path = os.path.join(criterion, benchmark, "new", "estimates.json")
    if not os.path.isfile(path) or os.path.getmtime(path) < since:
        return None
    with open(path) as f:
        return json.load(f)["median"]["point_estimate"]


def references(criterion, since):
    """The other FMUs measured in this run beside ours."""
    names = []
    for entry in sorted(os.listdir(criterion)) if os.path.isdir(criterion) else []:
        if entry.startswith("fmi_get_real_1_"):
            name = entry[len("fmi_get_real_1_"):]
            if name not in OURS and median_ns(criterion, entry, since) is not None:
                names.append(name)
    return names


def paired(log):
    """{(step label, solver): {field: value}} from the benchmark log's `cosim-paired:` lines."""
    rows = {}
    with open(log) as f:
        for line in f:
            if line.startswith("cosim-paired:"):
                fields = dict(item.split("=", 1) for item in line.split()[1:])
                rows[(fields["step"], fields["solver"])] = fields
    return rows


def table(defaults, criterion, since, pairs):
    out = ["| what | measured | ratio | against |", "|---|---|---|---|"]
    for run in defaults:
        if run["configuration"] == "default":
            out.append(f"| CLI end to end: {run['title']} | {run['real_time_factor']:.0f}× real time | "
                       f"{run['versus_previous']:.2f}× | the previous default (Dormand–Prince, max step 1 ms), "
                       f"error {run['error']:.1e} of peak |")
    for label, key, steps in COSIM:
        fmu = median_ns(criterion, f"cosim/{key}_fmu_automatic", since)
        previous = median_ns(criterion, f"cosim/{key}_fmu", since)
        pair = pairs.get((key, "automatic"))
        if fmu is None or pair is None:
            continue
        vs_previous = f"{previous / fmu:.2f}×" if previous else "–"
        out.append(f"| FMU, default stroke at {label} steps (set ω and dω/dt, fmi2DoStep, get the loads) | "
                   f"{STROKE_S * 1e9 / fmu:.0f}× real time | {vs_previous} | the previous default through the FMU |")
        per_step = (float(pair["fmu_s"]) - float(pair["library_s"])) / steps * 1e9
        out.append(f"| … over the library alone, same steps and step means | | {float(pair['ratio_median']):.3f} "
                   f"({pair['ratio_q1']}–{pair['ratio_q3']}) | median (quartiles) of {pair['rounds']} paired rounds; "
                   f"{per_step:.0f} ns a step more |")
        library = median_ns(criterion, f"cosim/{key}_direct_automatic", since)
        plain = median_ns(criterion, f"cosim/{key}_direct_no_means_automatic", since)
        if library is not None and plain is not None:
            out.append(f"| … the step means' share of the library's time | | {library / plain:.3f} | the library without them |")
    others = references(criterion, since)
    for call, what in CALLS:
        ours = [median_ns(criterion, f"fmi_{call}_{m}", since) for m in OURS]
        if any(v is None for v in ours):
            continue
        theirs = [(median_ns(criterion, f"fmi_{call}_{m}", since), m) for m in others]
        theirs = [(v, m) for v, m in theirs if v is not None]
        measured = " / ".join(f"{v:.1f} ns" for v in ours)
        if theirs:
            best, name = min(theirs)
            ratio = "–".join(f"{v / best:.1f}×" for v in sorted(ours))
            out.append(f"| {what} (shutter / pointing) | {measured} | {ratio} | {name}, the fastest Reference FMU "
                       f"({best:.1f} ns) |")
        else:
            out.append(f"| {what} (shutter / pointing) | {measured} | – | no Reference FMU in this run |")
    return "\n".join(out) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--defaults", required=True)
    parser.add_argument("--criterion", required=True)
    parser.add_argument("--since", required=True, help="a file written when the run started")
    parser.add_argument("--log", required=True, help="the benchmark's output, with its cosim-paired lines")
    parser.add_argument("--out")
    args = parser.parse_args()
    with open(args.defaults) as f:
        defaults = json.load(f)
    since = os.path.getmtime(args.since)
    head = (f"Measured {datetime.date.today()} on {platform.node()} ({platform.machine()}, {os.cpu_count()} cores), "
            f"one run of `scripts/bench.sh summary`; criterion medians, command lines the fastest of their repeats.\n\n")
    text = head + table(defaults, args.criterion, since, paired(args.log))
    print(text, end="")
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
