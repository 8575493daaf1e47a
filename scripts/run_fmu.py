"""Simulates an FMU with fmpy over its default experiment and writes every output as CSV.

Usage: run_fmu.py FMU --out FILE.csv [--step H] [--start NAME=VALUE ...]
Prints the peak plate loads so the run can be judged at a glance. The communication step is the
FMU's DefaultExperiment stepSize unless --step gives one: at the default 1 ms the axial force's
crest reads 30 % low (docs/step-sizes.md), so the main job asks for 0.1 ms.
"""
import argparse
import csv
import sys

import numpy as np
from fmpy import read_model_description, simulate_fmu


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fmu")
    parser.add_argument("--out", required=True)
    parser.add_argument("--start", action="append", default=[], metavar="NAME=VALUE")
    parser.add_argument("--step", type=float, help="communication and output step [s] (default: the FMU's DefaultExperiment)")
    args = parser.parse_args()

    md = read_model_description(args.fmu)
    start_values = {}
    for item in args.start:
        name, _, value = item.partition("=")
        start_values[name] = float(value)
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    step = args.step if args.step is not None else float(md.defaultExperiment.stepSize)
    if not (step > 0 and step < float("inf")):
        parser.error(f"--step {args.step}: must be a positive number of seconds")
    result = simulate_fmu(args.fmu, start_values=start_values, output=outputs, output_interval=step, step_size=step)

    with open(args.out, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["time"] + outputs)
        for row in result:
            writer.writerow([repr(float(x)) for x in row])

    force = np.sqrt(sum(result[c] ** 2 for c in ("Fx", "Fy", "Fz")))
    moment = np.sqrt(result["My"] ** 2 + result["Mz"] ** 2)
    print(
        f"{md.modelName} {md.version}: simulated {result['time'][-1]:.3f} s in {len(result)} samples; "
        f"peak |F| = {force.max():.4g} N, peak |(My, Mz)| = {moment.max():.4g} N·m; wrote {args.out}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
