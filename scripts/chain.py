"""Runs the shutter → telescope-pointing chain with real co-simulation engines and plots it.

Usage: chain.py [--dir target/chain] [--step 0.001] [--out out/chain]

Expects `shutter-fmu package --chain --out DIR` to have written ShutterMicrovibration.fmu,
TelescopePointing.fmu, ShutterPointing.ssp and OspSystemStructure.xml into DIR. Runs the default
shutter stroke three ways: libcosim on the SSP (libcosimpy; the step size is passed explicitly,
libcosim needs it for SSP), libcosim on the OSP system structure, and a plain fmpy FMU2Slave loop.
Writes one CSV per engine and chain.png (plate loads above, line of sight below, the exposure window
shaded), and prints the PSF figures against their budgets.
"""
import argparse
import csv
import os
import sys

import numpy as np

LOADS = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
POINTING = ["los.x", "los.y", "jitter.rms_x", "jitter.rms_y", "psf.ree80", "psf.ellipticity"]
VERDICTS = ["psf.ree80_ok", "psf.ellipticity_ok"]


def references(fmu_path):
    from fmpy import read_model_description

    md = read_model_description(fmu_path)
    return md, {v.name: v.valueReference for v in md.modelVariables}


def md_variable(md, name):
    for v in md.modelVariables:
        if v.name == name:
            return v
    raise KeyError(f"{md.modelName} has no variable {name}")


def experiment(pointing_md):
    stop = float(pointing_md.defaultExperiment.stopTime)
    names = {v.name: v for v in pointing_md.modelVariables}
    start = float(names["exposure.start"].start)
    duration = float(names["exposure.duration"].start)
    return stop, (start, start + duration)


class FmpySlave:
    """One FMU through fmpy's low-level API, FMI 2.0 or 3.0 alike: instantiated, given `parameters`
    ({name: value}) before initialisation, and initialised for [0, stop]."""

    def __init__(self, path, name, stop, parameters):
        from fmpy import extract

        md, self.vr = references(path)
        self.fmi3 = md.fmiVersion.startswith("3")
        common = dict(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
        if self.fmi3:
            from fmpy.fmi3 import FMU3Slave
            self.slave = FMU3Slave(**common)
        else:
            from fmpy.fmi2 import FMU2Slave
            self.slave = FMU2Slave(**common)
        self.slave.instantiate()
        for variable, value in parameters.items():
            self.set(md_variable(md, variable), value)
        if self.fmi3:
            self.slave.enterInitializationMode(startTime=0.0, stopTime=stop)
        else:
            self.slave.setupExperiment(startTime=0.0, stopTime=stop)
            self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()

    def set(self, v, value):
        s = self.slave
        if v.type in ("Real", "Float64"):
            put = s.setFloat64 if self.fmi3 else s.setReal
        elif v.type == "Boolean":
            put = s.setBoolean
        elif self.fmi3:
            # FMI 3.0 reads and writes Enumerations as Int64.
            put = s.setInt64 if v.type == "Enumeration" else s.setInt32
        else:
            put = s.setInteger
        put([v.valueReference], [value])

    def get_reals(self, names):
        get = self.slave.getFloat64 if self.fmi3 else self.slave.getReal
        return get([self.vr[c] for c in names])

    def set_reals(self, names, values):
        put = self.slave.setFloat64 if self.fmi3 else self.slave.setReal
        put([self.vr[c] for c in names], values)

    def set_slopes(self, names, values):
        """First time derivatives of Real inputs, held until set again."""
        if self.fmi3:
            raise ValueError("FMI 3.0 co-simulation has no input derivatives: lines need the FMI 2.0 FMUs")
        vrs = [self.vr[c] for c in names]
        self.slave.setRealInputDerivatives(vrs, [1] * len(vrs), values)

    def get_booleans(self, names):
        return self.slave.getBoolean([self.vr[c] for c in names])

    def do_step(self, t, h):
        self.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()


MEANS = [f"{load}_mean" for load in LOADS]


def run_fmpy(shutter_fmu, pointing_fmu, step, stop, parameters=None, loads="point", order="jacobi", lines=False):
    """A fixed-step master. `order="jacobi"`: both FMUs step [t, t + h] from the outputs at t (a
    one-step lag). `order="gauss-seidel"`: the shutter steps first, and its outputs at t + h drive the
    pointing model over [t, t + h]. `loads="point"` passes the loads Fx … Mz, which stand for the
    instant they are read at; `loads="mean"` their means over the shutter's last step Fx_mean …
    Mz_mean, which stand for its midpoint and carry its impulse. Without `lines` each value is held
    over the pointing model's step; with `lines` the pointing model gets the straight line through
    the last two values at their instants (fmi2SetRealInputDerivatives), which it integrates
    exactly: with Gauss–Seidel and point samples the loads' linear interpolation, as the library's
    chain does. `parameters` maps "shutter" or "pointing" to {name: value}, set before
    initialisation. The FMUs may be FMI 2.0 or FMI 3.0 ones. Each row: t, the loads last passed to
    the pointing model (their value at the start of its step), its outputs at t."""
    if loads not in ("point", "mean") or order not in ("jacobi", "gauss-seidel"):
        raise ValueError(f"loads={loads!r}, order={order!r}: allowed 'point' or 'mean', 'jacobi' or 'gauss-seidel'")
    sent = LOADS if loads == "point" else MEANS
    shutter, pointing = (FmpySlave(path, name, stop, (parameters or {}).get(name, {}))
                         for name, path in (("shutter", shutter_fmu), ("pointing", pointing_fmu)))
    # How far the instant a value stands for lies after the start of the step it drives.
    late = (step if order == "gauss-seidel" else 0.0) - (step / 2 if loads == "mean" else 0.0)
    previous = None

    def feed():
        nonlocal previous
        value = np.array(shutter.get_reals(sent))
        # The first value has no predecessor: held, as without lines.
        slope = (value - previous) / step if lines and previous is not None else np.zeros(len(LOADS))
        previous = value
        start = value - slope * late
        pointing.set_reals(LOADS, list(start))
        if lines:
            pointing.set_slopes(LOADS, list(slope))
        return start

    rows = []
    n = int(round(stop / step))
    held = feed()
    for k in range(n + 1):
        t = k * step
        if order == "jacobi" and k > 0:
            held = feed()
        values = pointing.get_reals(POINTING)
        verdicts = pointing.get_booleans(VERDICTS)
        rows.append([t] + list(held) + list(values) + [float(v) for v in verdicts])
        if k == n:
            break
        shutter.do_step(t, step)
        if order == "gauss-seidel":
            held = feed()
        pointing.do_step(t, step)
    shutter.close()
    pointing.close()
    return np.array(rows)


def run_libcosim(execution, shutter_fmu, pointing_fmu, step, stop):
    from libcosimpy.CosimObserver import CosimObserver

    _, svr = references(shutter_fmu)
    _, pvr = references(pointing_fmu)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    s = execution.slave_index_from_instance_name("shutter")
    p = execution.slave_index_from_instance_name("pointing")
    rows = []
    n = int(round(stop / step))
    for k in range(n + 1):
        if k > 0 and not execution.step():
            raise RuntimeError(f"libcosim failed at step {k}")
        t = execution.status().current_time * 1e-9
        loads = observer.last_real_values(s, [svr[c] for c in LOADS])
        values = observer.last_real_values(p, [pvr[c] for c in POINTING])
        verdicts = observer.last_boolean_values(p, [pvr[c] for c in VERDICTS])
        rows.append([t] + list(loads) + list(values) + [float(v) for v in verdicts])
    return np.array(rows)


def quiet_libcosim():
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.WARNING)


def run_ssp(directory, step, stop):
    from libcosimpy.CosimExecution import CosimExecution

    quiet_libcosim()
    # libcosim needs the step size for SSP: without it the execution crashes.
    execution = CosimExecution.from_ssp_file(ssp_path=os.path.join(directory, "ShutterPointing.ssp"), step_size=int(round(step * 1e9)))
    return run_libcosim(execution, *fmus(directory), step, stop)


def run_osp(directory, step, stop):
    """libcosim on OspSystemStructure.xml, whose BaseStepSize fixes the step: `step` must match it."""
    from libcosimpy.CosimExecution import CosimExecution

    quiet_libcosim()
    execution = CosimExecution.from_osp_config_file(osp_path=os.path.join(directory, "OspSystemStructure.xml"))
    return run_libcosim(execution, *fmus(directory), step, stop)


def fmus(directory):
    return os.path.join(directory, "ShutterMicrovibration.fmu"), os.path.join(directory, "TelescopePointing.fmu")


def write_csv(path, rows):
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["time"] + LOADS + POINTING + VERDICTS)
        for row in rows:
            writer.writerow([repr(float(x)) for x in row])


def plot(path, rows, window, title):
    import matplotlib

    matplotlib.use("Agg")  # headless; matplotlib ships its own DejaVu fonts
    import matplotlib.pyplot as plt

    t = rows[:, 0]
    fig, axes = plt.subplots(3, 1, figsize=(12, 9), sharex=True, constrained_layout=True)
    for i, name in enumerate(LOADS[:3]):
        axes[0].plot(t, rows[:, 1 + i], label=name, lw=0.9)
    axes[0].set_ylabel("force [N]")
    for i, name in enumerate(LOADS[3:]):
        axes[1].plot(t, rows[:, 4 + i], label=name, lw=0.9)
    axes[1].set_ylabel("moment [N·m]")
    axes[2].plot(t, rows[:, 7] * 1e3, label="LOS x", lw=0.9)
    axes[2].plot(t, rows[:, 8] * 1e3, label="LOS y", lw=0.9)
    axes[2].set_ylabel("line of sight [mas]")
    axes[2].set_xlabel("time t [s]")
    for ax in axes:
        ax.axvspan(*window, color="0.9", zorder=0, label="exposure" if ax is axes[2] else None)
        ax.grid(True, lw=0.3)
        ax.legend(loc="upper right", ncol=4, fontsize=8)
    fig.suptitle(title)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def summary(name, rows, budgets):
    last = rows[-1]
    ree80, ellipticity = last[11], last[12]
    return (f"{name}: jitter RMS x {last[9] * 1e3:.3f} mas, y {last[10] * 1e3:.3f} mas; "
            f"PSF R_EE80 {ree80:.4f}\" (budget {budgets[0]}\": {'pass' if last[13] else 'FAIL'}), "
            f"ellipticity {ellipticity:.4f} (budget {budgets[1]}: {'pass' if last[14] else 'FAIL'})")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dir", default="target/chain")
    parser.add_argument("--step", type=float, default=1e-3)
    parser.add_argument("--out", default="out/chain")
    args = parser.parse_args()

    shutter_fmu, pointing_fmu = fmus(args.dir)
    pointing_md, _ = references(pointing_fmu)
    stop, window = experiment(pointing_md)
    names = {v.name: v for v in pointing_md.modelVariables}
    budgets = (float(names["budget.ree80"].start), float(names["budget.ellipticity"].start))
    os.makedirs(args.out, exist_ok=True)

    results = {
        "libcosim-ssp": run_ssp(args.dir, args.step, stop),
        "libcosim-osp": run_osp(args.dir, args.step, stop),
        "fmpy": run_fmpy(shutter_fmu, pointing_fmu, args.step, stop),
    }
    for name, rows in results.items():
        write_csv(os.path.join(args.out, f"chain_{name}.csv"), rows)
        print(summary(name, rows, budgets))
    plot(os.path.join(args.out, "chain.png"), results["libcosim-ssp"], window,
         f"Shutter stroke → telescope line of sight (libcosim, SSP, step {args.step * 1e3:g} ms)")
    print(f"wrote {args.out}/chain_*.csv and {args.out}/chain.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
