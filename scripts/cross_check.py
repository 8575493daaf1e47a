#!/usr/bin/env python3
"""Writes an FMI Cross-Check entry for the ShutterMicrovibration FMU and validates it with fmpy.

Layout (https://github.com/modelica/fmi-cross-check, README "Add FMUs"):

    <out>/fmus/2.0/cs/<platform>/<tool>/<version>/ShutterMicrovibration/
        ShutterMicrovibration.fmu       the FMU under test
        ShutterMicrovibration_ref.csv   reference result: `shutter-fmu simulate`, the library's own run
        ShutterMicrovibration_ref.opt   StepSize, StartTime, StopTime, RelTol (the FMU's default experiment)
        ShutterMicrovibration_in.csv    the input omega: the built-in stroke as a time table
        README.md

The reference is the FMU's default experiment: drive.source = 1 (the built-in trapezoid stroke), so an
importer that feeds the _in.csv as is gets the same result whatever it does with the input. With
drive.source = 0 and input derivatives (canInterpolateInputs) the _in.csv reproduces the same stroke.

Validation: fmpy.cross_check.validate_vendor_repo.validate_repo (file sizes, the FMU and its XML, the
.opt, the CSVs' columns and time), then the FMU is replayed as an importer would, with fmpy and the
entry's files, and compared with the reference, once with the built-in stroke and once driven by the
_in.csv through the input.

Usage: .venv/bin/python scripts/cross_check.py [--out DIR] [--fmu FILE] [--cli FILE]
(build first: cargo build --release --locked --workspace && target/release/shutter-fmu package).
Exit status 0 when no problem was found, 1 otherwise.
"""

import argparse
import shutil
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import fmpy
import numpy as np
from fmpy.cross_check.validate_vendor_repo import validate_repo
from fmpy.util import read_csv, read_ref_opt_file

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "scripts"))
from shutter_fmpy import fmpy_input_derivatives  # noqa: E402  (fmpy 0.3.32's input-derivative buffer)

TOOL_ID = "shutter-fmu"
# Agreement of the replays with the reference, relative to each channel's peak. The FMU lands on
# every communication point while `simulate` samples the adaptive solver's dense output, so the two
# differ at the solver tolerance (1e-8 on the states; up to ~1e-6 on Fx, a small difference of
# large ball loads).
REPLAY_TOLERANCE = 1e-5


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", type=Path, default=REPO / "target" / "cross-check",
                   help="root of the cross-check tree (default target/cross-check)")
    p.add_argument("--fmu", type=Path, default=REPO / "target" / "fmu" / "ShutterMicrovibration.fmu",
                   help="the FMU (default target/fmu/ShutterMicrovibration.fmu)")
    p.add_argument("--cli", type=Path, default=REPO / "target" / "release" / "shutter-fmu",
                   help="the shutter-fmu executable for the reference (default target/release/shutter-fmu)")
    p.add_argument("--tool", default=TOOL_ID, help=f"tool ID of the exporting tool (default {TOOL_ID})")
    return p.parse_args(argv)


def start_value(md, name):
    for v in md.modelVariables:
        if v.name == name:
            return float(v.start)
    raise KeyError(f"{name} is not a variable of {md.modelName}")


def write_csv(path, names, columns, digits=12):
    """A cross-check CSV: a header of names, then one row per sample (`digits` significant digits;
    None: the shortest text that reads back exactly)."""
    fmt = repr if digits is None else (lambda v: f"{v:.{digits}g}")
    with open(path, "w", newline="\n") as f:
        f.write(",".join(names) + "\n")
        for row in zip(*columns):
            f.write(",".join(fmt(float(v)) for v in row) + "\n")


def stroke_table(md, start, stop):
    """The built-in stroke (drive.* start values) as (time, omega) rows. Every corner is written twice:
    the speed is continuous there, its slope is not, and an importer that interpolates (fmpy) takes
    a repeated time as an event and gives the next step the slope of the segment after the corner."""
    w = start_value(md, "drive.speed")
    t0 = start_value(md, "drive.start_time")
    t1 = t0 + start_value(md, "drive.accel_time")
    t2 = t1 + start_value(md, "drive.hold_time")
    t3 = t2 + start_value(md, "drive.decel_time")
    if not start < t0:
        raise SystemExit(f"the stroke must start after StartTime = {start} s (drive.start_time = {t0} s)")
    rows = [(start, 0.0)]
    for t, speed in [(t0, 0.0), (t1, w), (t2, w), (t3, 0.0)]:
        if t < stop:
            rows += [(t, speed), (t, speed)]
    rows.append((stop, float(np.interp(stop, [t0, t1, t2, t3], [0.0, w, w, 0.0]))))
    return np.array(rows)


def reference(cli, md, start, stop, step, work):
    """`shutter-fmu simulate` of the default experiment: every output at every StepSize."""
    if start != 0.0:
        raise SystemExit(f"StartTime = {start}: `shutter-fmu simulate` starts at 0")
    out = work / "simulate.csv"
    cmd = [str(cli), "simulate", "--profile", "trapezoid", "--step-means", "--dt", repr(step), "--duration", repr(stop - start),
           "--out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed: {proc.stderr.strip()}")
    data = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    missing = [n for n in outputs if n not in data.dtype.names]
    if missing:
        raise SystemExit(f"`simulate` wrote no column for the FMU outputs {missing}")
    return cmd, ["time"] + outputs, [data["time"]] + [data[n] for n in outputs]


def readme(md, cmd, opt, tool):
    return textwrap.dedent(f"""\
        # {md.modelName} ({tool} {md.version})

        {md.description}

        FMI 2.0 Co-Simulation, GUID {md.guid}, generated by {md.generationTool}.

        ## Reference result

        `{md.modelName}_ref.csv` is the library's own simulation of the FMU's default experiment
        (StartTime {opt['StartTime']:g} s, StopTime {opt['StopTime']:g} s, StepSize {opt['StepSize']:g} s), every
        output at every StepSize, written by

            {' '.join(['shutter-fmu'] + cmd[1:-2] + ['--out', 'simulate.csv'])}

        All parameters keep their start values. `drive.source` = 1: the built-in trapezoid stroke drives
        the shaft and the input `omega` is not used, so the result does not depend on how an importer
        feeds `{md.modelName}_in.csv`.

        ## Input

        `{md.modelName}_in.csv` holds the same stroke as the input `omega` [rad/s]: linear between the rows,
        every corner written twice (the speed is continuous, its slope jumps). With `drive.source` = 0 and
        the input's derivative set over each step (`fmi2SetRealInputDerivatives`, canInterpolateInputs)
        it reproduces the reference; an input held constant over each step does not (no acceleration
        during the ramps).

        ## Agreement

        The FMU lands on every communication point, `simulate` samples its adaptive solver's dense
        output: the two agree to the solver tolerance (`solver.tolerance` = RelTol on the states), and
        to about 1e-6 of its peak on `Fx`, a small difference of large ball loads. `Mx` = −I_p ω̇ jumps at
        the stroke's corners; at a corner instant the reference holds the value of the interval that
        ends there, the FMU reports the one of the interval that starts there.
        """)


# Mx = −I_p ω̇ jumps at the stroke's corners. At a corner instant the FMU reports the value of the
# interval that starts there, `simulate` the value of the interval that ends there: both are limits
# of the same signal, so Mx is not compared at those instants.
JUMPING_AT_CORNERS = {"Mx"}


def replay(model_dir, model_name):
    """Simulate the entry as an importer would and compare it with its reference (everywhere, except
    the channels that jump at the stroke's corners at those instants)."""
    problems = []
    fmu = model_dir / f"{model_name}.fmu"
    opt = read_ref_opt_file(str(model_dir / f"{model_name}_ref.opt"))
    ref = read_csv(str(model_dir / f"{model_name}_ref.csv"))
    signal = read_csv(str(model_dir / f"{model_name}_in.csv"))
    names = list(ref.dtype.names[1:])
    t_in = signal["time"]
    corners = np.unique(t_in[1:][np.diff(t_in) == 0])
    at_corner = np.isin(np.round(ref["time"] / opt["StepSize"]), np.round(corners / opt["StepSize"]))
    common = dict(start_time=opt["StartTime"], stop_time=opt["StopTime"], output_interval=opt["StepSize"],
                  relative_tolerance=opt["RelTol"], input=signal, output=names)
    runs = {"built-in stroke, input as given": dict(common)}
    runs["drive.source = 0, input interpolated"] = dict(common, start_values={"drive.source": 0}, set_input_derivatives=True)
    report = {}
    for label, kwargs in runs.items():
        try:
            with fmpy_input_derivatives():
                result = fmpy.simulate_fmu(str(fmu), **kwargs)
        except Exception as e:  # a failing FMU is a finding, not a crash of the script
            problems.append(f"{fmu}: {label}: simulate_fmu failed: {e}")
            continue
        if len(result) != len(ref) or np.max(np.abs(result["time"] - ref["time"])) > 1e-9 * opt["StopTime"]:
            problems.append(f"{fmu}: {label}: {len(result)} samples on a different time grid than the reference's {len(ref)}")
            continue
        worst = 0.0
        for n in names:
            keep = ~at_corner if n in JUMPING_AT_CORNERS else np.ones(len(ref), dtype=bool)
            peak = np.max(np.abs(ref[n]))
            deviation = np.max(np.abs(result[n][keep] - ref[n][keep])) / (peak if peak > 0 else 1.0)
            worst = max(worst, deviation)
            if not deviation <= REPLAY_TOLERANCE:
                problems.append(f"{fmu}: {label}: {n} deviates from the reference by {deviation:.2e} of its peak "
                                f"(allowed {REPLAY_TOLERANCE:g})")
        report[label] = worst
    return problems, report


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    for path, hint in [(args.fmu, "target/release/shutter-fmu package"), (args.cli, "cargo build --release --locked --workspace")]:
        if not path.is_file():
            print(f"{path} not found: run `{hint}` first (or pass --fmu / --cli)", file=sys.stderr)
            return 2
    md = fmpy.read_model_description(str(args.fmu))
    if md.coSimulation is None:
        print(f"{args.fmu} is not a Co-Simulation FMU", file=sys.stderr)
        return 2
    model_name = md.coSimulation.modelIdentifier
    experiment = md.defaultExperiment
    start = float(experiment.startTime or 0.0)
    stop = float(experiment.stopTime)
    step = float(experiment.stepSize)
    rel_tol = start_value(md, "solver.tolerance")

    model_dir = args.out / "fmus" / md.fmiVersion / "cs" / fmpy.platform / args.tool / md.version / model_name
    if model_dir.exists():
        shutil.rmtree(model_dir)
    model_dir.mkdir(parents=True)

    with tempfile.TemporaryDirectory() as work:
        cmd, names, columns = reference(args.cli, md, start, stop, step, Path(work))
    write_csv(model_dir / f"{model_name}_ref.csv", names, columns)
    table = stroke_table(md, start, stop)
    write_csv(model_dir / f"{model_name}_in.csv", ["time", "omega"], [table[:, 0], table[:, 1]], digits=None)
    opt = {"StepSize": step, "StartTime": start, "StopTime": stop, "RelTol": rel_tol}
    (model_dir / f"{model_name}_ref.opt").write_text("".join(f"{k},{v!r}\n" for k, v in opt.items()))
    shutil.copyfile(args.fmu, model_dir / f"{model_name}.fmu")
    (model_dir / "README.md").write_text(readme(md, cmd, opt, args.tool))

    fmu_count, result_count, problems = validate_repo(str(args.out))
    replay_problems, report = replay(model_dir, model_name)
    problems += replay_problems

    print(f"wrote {model_dir}")
    for label, worst in report.items():
        print(f"replay ({label}): largest deviation from the reference {worst:.2e} of a channel's peak")
    print(f"{len(problems)} problems found in {args.out} (validated {fmu_count} FMUs and {result_count} results)")
    for problem in problems:
        print(f"  {problem}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
