"""What the communication step costs a master that reads ShutterMicrovibration.fmu: measured.

Usage: step_sizes.py [--fmu target/fmu/ShutterMicrovibration.fmu] [--pointing target/fmu/TelescopePointing.fmu]
                     [--cli target/release/shutter-fmu] [--quick] [--out FILE.md]

Runs the packaged FMU through fmpy (FMU2Slave, FMI 2.0) over its default experiment (the built-in
stroke, drive.source = 1, 0 to 2.42 s) at each communication step, reads Fx … Mz at every
communication point, and compares with the run at the finest step (1e-5 s):

  (a) peak |Fx| … |Mz| of the sampled record;
  (b) RMS of each channel over the stroke and the ring-down (0.1 s to the end);
  (c) the 98 Hz and 120 Hz rocking lines over the ring after the start impact (0.11 s to 2.1 s,
      before the stop) in My, Mz and in the radial forces Fy, Fz, which carry them as S_x θ̈ (the
      blade's first moment, docs/model.md §3): amplitude at 0.11 s of a least-squares fit of damped
      sinusoids at the damped frequencies and decay rates of `shutter-fmu modes --json`, with the
      quasi-static load rotating at the shaft's speed (a constant, cos and sin of ω_set t) as the
      other basis functions; the forces fitted from 0.12 s on, once the radial rings (time
      constants 0.13 and 0.11 ms) and the axial one (1.4 ms) have died out;
  (d) the values at the communication points against the reference at the same instants: the
      largest difference, relative to the channel's reference peak;
  (e) the chain: shutter and TelescopePointing coupled by a fixed-step Jacobi master (loads at t
      drive the pointing model over [t, t + h], the loop of scripts/chain.py), jitter RMS x and y
      at the end of the exposure, against the coupling at 1e-5 s;
  (f) the chain at 1, 2 and 4 ms coupled eight ways (point samples or step means, held or as lines,
      Jacobi or Gauss–Seidel master), against the CLI's chain at 10 µs without FMI: the largest LOS
      difference and the jitter RMS error.

(b) also gives, from the reference's Fourier transform (uniform window over the same part), the
share of each channel's RMS above each step's Nyquist frequency: what that step cannot represent.
(d) leaves out the drive's corners (start and end of each ramp): there Mx = −I_p ω̇ jumps, and
which side of the jump a sample shows depends on the last bit of k·h.

It also checks that the CLI's samples (`simulate --dt 1e-4`, from the solver's dense output) agree
with the FMU's at 1e-4 s, and gives the CLI's chain (`chain --inner-dt 1e-5`, no coupling lag) beside
the fmpy couplings. Everything goes through fmpy as a user's master would: simulate_fmu for the loads
(2.4 s for the 242 000 steps at 1e-5 s here) and scripts/chain.py's FMU2Slave loop for the chain
(about 8 s at 1e-5 s). Prints Markdown tables; --out writes them to a file too.
--quick runs the steps 1e-4, 1e-3 and 4e-3 s against 1e-4 s, without the chain (a few seconds).
"""
import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import chain  # noqa: E402  scripts/chain.py: FmpySlave, the experiment of the pointing model

LOADS = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
STEPS = [1e-5, 2e-5, 5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2e-3, 4e-3]
QUICK_STEPS = [1e-4, 1e-3, 4e-3]
RMS_FROM = 0.1                # the stroke starts at drive.start_time
RING = (0.11, 2.1)            # after the start ramp's end, before the stop ramp (2.11 s)
# The rocking modes ring in the moments and, through the blade's first moment (S_x θ̈, docs/model.md
# §3, §11.9), in the radial forces.
LINE_CHANNELS = ["My", "Mz", "Fy", "Fz"]
# Start of each channel's fit window (default RING[0]). Fy and Fz also hold the fast rings the ramp's
# end at 0.11 s sets off: the radial modes (time constants 0.13 and 0.11 ms) and the axial one (1.4 ms,
# coupled with the tilt about t, whose S_x θ̈z reaches Fy). 10 ms on, 7 axial time constants, they are
# gone; fitted from 0.11 s, the 1 ms run's 97.6 Hz line in Fz read 5.3 times the reference's.
FIT_FROM = {"Fy": 0.12, "Fz": 0.12}


def grid(step, stop):
    n = int(round(stop / step))
    if abs(n * step - stop) > 1e-9 * stop:
        raise ValueError(f"step {step} s does not divide the stop time {stop} s")
    return n


def run_fmu(path, step, stop, parameters=None):
    """The shutter FMU through fmpy's simulate_fmu (FMI 2.0 co-simulation), stepped from 0 to `stop`
    by `step`, read at every communication point; returns (t, loads[n + 1, 6], wall seconds)."""
    from fmpy import simulate_fmu

    grid(step, stop)
    started = time.perf_counter()
    result = simulate_fmu(path, stop_time=stop, step_size=step, output_interval=step, output=LOADS,
                          start_values={"drive.source": 1, **(parameters or {})})
    wall = time.perf_counter() - started
    return result["time"].copy(), np.column_stack([result[c] for c in LOADS]), wall


def run_chain(shutter_path, pointing_path, step, stop):
    """scripts/chain.py's fmpy master (one-step lag: the loads at t drive the pointing model over
    [t, t + h]); returns (jitter RMS x, y at the end [arcsec], wall seconds)."""
    grid(step, stop)
    started = time.perf_counter()
    rows = chain.run_fmpy(shutter_path, pointing_path, step, stop)
    wall = time.perf_counter() - started
    column = 1 + len(chain.LOADS)
    jx = rows[-1][column + chain.POINTING.index("jitter.rms_x")]
    jy = rows[-1][column + chain.POINTING.index("jitter.rms_y")]
    return float(jx), float(jy), wall


def rocking_modes(cli):
    """(frequency, damping ratio, damped frequency) of the two rocking modes at the set speed, from
    `shutter-fmu modes --speed 0.75 --json`."""
    proc = subprocess.run([cli, "modes", "--speed", "0.75", "--json"], capture_output=True, text=True, check=True)
    modes = json.loads(proc.stdout)["modes"]
    rocking = sorted(modes, key=lambda m: m["frequency_hz"])[:2]
    return [(m["frequency_hz"], m["damping_ratio"], m.get("damped_frequency_hz", m["frequency_hz"])) for m in rocking]


def line_amplitudes(t, x, modes, omega, start=None):
    """Amplitudes at RING[0] of damped sinusoids at the rocking modes, fitted by least squares
    together with the quasi-static load turning with the shaft over the window from `start`
    (RING[0] unless given) to RING[1]; a later start is extrapolated back to RING[0] along each
    mode's decay."""
    start = RING[0] if start is None else start
    inside = (t >= start - 1e-12) & (t <= RING[1] + 1e-12)
    tau, y = t[inside] - RING[0], x[inside]
    columns = [np.ones_like(tau), np.cos(omega * t[inside]), np.sin(omega * t[inside])]
    for _, zeta, fd in modes:
        # λ = −σ ± iω_d with ζ = σ/|λ|: σ = ζ ω_d / √(1 − ζ²).
        decay = np.exp(-zeta / np.sqrt(1 - zeta**2) * 2 * np.pi * fd * tau)
        columns += [decay * np.cos(2 * np.pi * fd * tau), decay * np.sin(2 * np.pi * fd * tau)]
    coef, *_ = np.linalg.lstsq(np.column_stack(columns), y, rcond=None)
    return [float(np.hypot(coef[3 + 2 * i], coef[4 + 2 * i])) for i in range(len(modes))]


def measure(t, x, modes, omega):
    rms_part = t >= RMS_FROM - 1e-12
    return {
        "peak": np.abs(x).max(axis=0),
        "rms": np.sqrt((x[rms_part] ** 2).mean(axis=0)),
        "lines": {c: line_amplitudes(t, x[:, LOADS.index(c)], modes, omega, FIT_FROM.get(c))
                  for c in LINE_CHANNELS},
    }


def cli_check(cli, t, x, step):
    """The CLI's dense-output samples at `step` against the FMU's communication points."""
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "s.csv")
        started = time.perf_counter()
        subprocess.run([cli, "simulate", "--dt", repr(step), "--out", path], capture_output=True, check=True)
        wall = time.perf_counter() - started
        data = np.genfromtxt(path, delimiter=",", names=True)
    y = np.column_stack([data[c] for c in LOADS])
    n = min(len(y), len(x))
    error = (np.abs(y[:n] - x[:n]).max(axis=0) / np.abs(x).max(axis=0)).max()
    return error, wall, np.abs(data["time"][:n] - t[:n]).max()


COUPLING_STEPS = [1e-3, 2e-3, 4e-3]
# (loads passed, master's order): point samples or step means, Jacobi or Gauss–Seidel (scripts/chain.py).
COUPLINGS = [(loads, order, lines) for order in ("jacobi", "gauss-seidel") for lines in (False, True)
             for loads in ("point", "mean")]


def cli_chain(cli):
    """`shutter-fmu chain --dt 1e-3 --inner-dt 1e-5`: the chain without FMI and without a lag, the
    loads as straight lines between 10 µs points. Returns (t, LOS x and y [arcsec], jitter RMS x, y)."""
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "chain.csv")
        subprocess.run([cli, "chain", "--dt", "1e-3", "--inner-dt", "1e-5", "--out", path], capture_output=True, check=True)
        rows = np.genfromtxt(path, delimiter=",", names=True)
    return rows["time"], np.column_stack([rows["losx"], rows["losy"]]), (float(rows["jitterrms_x"][-1]),
                                                                         float(rows["jitterrms_y"][-1]))


def coupling_errors(cli, shutter_path, pointing_path, stop, steps=COUPLING_STEPS):
    """The chain's error against the 10 µs reference for each coupling step and each way of coupling
    (COUPLINGS): the largest LOS difference on the step's grid relative to the LOS peak, and the
    relative error of the jitter RMS x and y. Returns {(step, loads, order): (los, jitter x, jitter y)}."""
    t_ref, los_ref, jitter_ref = cli_chain(cli)
    peak = np.abs(los_ref).max()
    column = 1 + len(chain.LOADS)
    errors = {}
    for h in steps:
        every = int(round(h / 1e-3))
        for loads, order, lines in COUPLINGS:
            rows = chain.run_fmpy(shutter_path, pointing_path, h, stop, loads=loads, order=order, lines=lines)
            assert np.abs(rows[:, 0] - t_ref[::every][: len(rows)]).max() < 1e-9, "the grids line up"
            los = rows[:, column:column + 2]
            deviation = np.abs(los - los_ref[::every][: len(rows)]).max() / peak
            jx, jy = (rows[-1][column + chain.POINTING.index(name)] for name in ("jitter.rms_x", "jitter.rms_y"))
            errors[(h, loads, order, lines)] = (deviation, jx / jitter_ref[0] - 1, jy / jitter_ref[1] - 1)
    return errors


def coupling_table(errors, steps=COUPLING_STEPS):
    out = ["**(f) The chain's error against the 10 µs reference, by coupling** (`chain --inner-dt 1e-5`, no lag): the "
           "largest LOS difference on the coupling grid relative to the LOS peak, and the jitter RMS error; point "
           "samples `Fx … Mz` or step means `Fx_mean … Mz_mean`, with a Jacobi master (the loads at t held over "
           "[t, t + h]) or a Gauss–Seidel one (the shutter steps first, its outputs at t + h held over [t, t + h])", ""]
    out.append("| step | master | loads | over the step | LOS error / peak | jitter RMS x error | jitter RMS y error |")
    out.append("|---|---|---|---|---|---|---|")
    for h in steps:
        for key in COUPLINGS:
            loads, order, lines = key
            los, jx, jy = errors[(h, *key)]
            name = "point samples" if loads == "point" else "step means"
            out.append(f"| {h * 1e3:g} ms | {order} | {name} | {'lines' if lines else 'held'} | {los:.2e} | {jx:+.1e} | {jy:+.1e} |")
    return "\n".join(out) + "\n"


def cli_chain_jitter(cli):
    """Jitter RMS x, y at the end of `shutter-fmu chain --dt 1e-3 --inner-dt 1e-5` [arcsec]."""
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "chain.csv")
        subprocess.run([cli, "chain", "--dt", "1e-3", "--inner-dt", "1e-5", "--out", path], capture_output=True, check=True)
        with open(path) as f:
            header = f.readline().strip().split(",")
            last = f.readlines()[-1].strip().split(",")
    return float(last[header.index("jitter.rms_x")]), float(last[header.index("jitter.rms_y")])


def fmpy_version():
    import fmpy

    return fmpy.__version__


def g(v, digits=4):
    return f"{v:.{digits}g}"


def tables(steps, runs, ref_step, modes, omega, chains, cli_line, quick, corners, cli_chain=None, inertia=None):
    ref_t, ref_x, _ = runs[ref_step]
    ref = measure(ref_t, ref_x, modes, omega)
    meas = {h: measure(*runs[h][:2], modes, omega) for h in steps}
    ms = lambda h: f"{h * 1e3:g} ms"
    out = []
    out.append(f"Measured {datetime.date.today().isoformat()} on {platform.node()} ({platform.machine()}, "
               f"{os.cpu_count()} cores, Python {platform.python_version()}, fmpy {fmpy_version()}); "
               f"reference: communication step {ms(ref_step)}{' (--quick)' if quick else ''}.")
    out.append("")
    out.append(cli_line)
    out.append("")
    out.append("**(a) Peak of the sampled record, ratio to the reference** (reference peaks: "
               + ", ".join(f"{c} {g(ref['peak'][i])} {'N' if c[0] == 'F' else 'N·m'}" for i, c in enumerate(LOADS)) + ")")
    out.append("")
    out.append("| step | Nyquist | steps | simulate_fmu [s] | " + " | ".join(f"peak \\|{c}\\|" for c in LOADS) + " |")
    out.append("|---|---|---|---|" + "---|" * len(LOADS))
    for h in steps:
        out.append(f"| {ms(h)} | {0.5 / h:g} Hz | {len(runs[h][0]) - 1} | {runs[h][2]:.2f} | "
                   + " | ".join(f"{meas[h]['peak'][i] / ref['peak'][i]:.3f}" for i in range(6)) + " |")
    out.append("")
    out.append(f"**(b) RMS from {RMS_FROM} s to the end (stroke and ring-down), ratio to the reference** "
               "(reference: " + ", ".join(f"{c} {g(ref['rms'][i], 3)}" for i, c in enumerate(LOADS)) + ")")
    out.append("")
    out.append("| step | " + " | ".join(f"RMS {c}" for c in LOADS) + " |")
    out.append("|---|" + "---|" * len(LOADS))
    for h in steps:
        out.append(f"| {ms(h)} | " + " | ".join(f"{meas[h]['rms'][i] / ref['rms'][i]:.3f}" for i in range(6)) + " |")
    out.append("")
    part = ref_t >= RMS_FROM - 1e-12
    spectrum = np.abs(np.fft.rfft(ref_x[part], axis=0)) ** 2
    spectrum[1:] *= 2
    freq = np.fft.rfftfreq(int(part.sum()), ref_step)
    out.append(f"**(b′)** The reference's RMS above each step's Nyquist frequency, relative to its total RMS (Fourier transform "
               f"of the {ms(ref_step)} record from {RMS_FROM} s to the end, uniform window): the content the step "
               "cannot represent, lost or aliased below Nyquist")
    out.append("")
    out.append("| step | Nyquist | " + " | ".join(LOADS) + " |")
    out.append("|---|---|" + "---|" * len(LOADS))
    for h in steps[1:]:
        above = np.sqrt(spectrum[freq > 0.5 / h].sum(axis=0) / spectrum.sum(axis=0))
        out.append(f"| {ms(h)} | {0.5 / h:g} Hz | " + " | ".join(f"{a:.1e}" for a in above) + " |")
    out.append("")
    names = [f"{f:.1f} Hz" for f, _, _ in modes]
    heads = [f"{c} {n}" for c in LINE_CHANNELS for n in names]
    out.append(f"**(c) Rocking lines over {RING[0]}–{RING[1]} s: amplitude at {RING[0]} s of the fitted damped sinusoid, "
               "ratio to the reference** (reference: "
               + ", ".join(f"{c} {n} {g(ref['lines'][c][j], 3)} {'N' if c[0] == 'F' else 'N·m'}"
                           for c in LINE_CHANNELS for j, n in enumerate(names)) + ")")
    out.append("")
    late = sorted(set(FIT_FROM.values()))
    text = (f"Fy and Fz carry the lines as S_x θ̈ (the blade's first moment, docs/model.md §3): they are fitted from "
            f"{', '.join(f'{v:g}' for v in late)} s on, once the fast rings the ramp's end sets off (radial, time "
            "constants about 0.1 ms; axial, 1.4 ms) have died out, and their amplitudes extrapolated back to "
            f"{RING[0]} s along each mode's decay")
    if 1e-3 in meas:
        fz = LOADS.index("Fz")
        early = [line_amplitudes(runs[h][0], runs[h][1][:, fz], modes, omega) for h in (ref_step, 1e-3)]
        text += (f"; fitted from {RING[0]} s, the 1 ms run's {names[0]} line in Fz reads {early[1][0] / early[0][0]:.2f} "
                 "times the reference's: its first samples hold the fast rings, which the fit's basis does not")
    if inertia:
        sx, i1 = inertia
        my = ref["lines"]["My"][1]
        text += (f". The {names[1]} line in Fz is S_x/I₁ times My's: {ref['lines']['Fz'][1]:.2f} N against "
                 f"{g(sx, 3)} kg·m × {my:.3f} N·m / {g(i1, 3)} kg·m² = {sx * my / i1:.2f} N")
    out.append(text + ".")
    out.append("")
    out.append("| step | " + " | ".join(heads) + " |")
    out.append("|---|" + "---|" * len(heads))
    for h in steps:
        cells = []
        for c in LINE_CHANNELS:
            for j in range(len(modes)):
                cells.append(f"{meas[h]['lines'][c][j] / ref['lines'][c][j]:.4f}")
        out.append(f"| {ms(h)} | " + " | ".join(cells) + " |")
    out.append("")
    out.append("**(d) Values at the communication points against the reference at the same instants**: "
               "largest difference over the record, relative to the channel's reference peak; the instants of the "
               "drive's corners (" + ", ".join(f"{c:g}" for c in corners) + " s) left out, where Mx = −I_p ω̇ jumps and "
               "k·h lands on either side of the jump by the last bit")
    out.append("")
    out.append("| step | " + " | ".join(LOADS) + " |")
    out.append("|---|" + "---|" * len(LOADS))
    for h in steps:
        t, x, _ = runs[h]
        every = int(round(h / ref_step))
        away = np.all(np.abs(t[:, None] - np.asarray(corners)[None, :]) > 1e-9, axis=1)
        diff = np.abs(x - ref_x[::every][: len(x)])[away].max(axis=0) / ref["peak"]
        out.append(f"| {ms(h)} | " + " | ".join(f"{d:.1e}" for d in diff) + " |")
    if chains:
        cref = chains[ref_step]
        out.append("")
        out.append(f"**(e) The chain with TelescopePointing, coupled at each step**: jitter RMS over the exposure "
                   f"(reference coupling {ms(ref_step)}: x {cref[0] * 1e3:.5f} mas, y {cref[1] * 1e3:.5f} mas)")
        out.append("")
        out.append("| step | jitter RMS x [mas] | rel. error x | jitter RMS y [mas] | rel. error y | wall [s] |")
        out.append("|---|---|---|---|---|---|")
        for h in steps:
            jx, jy, wall = chains[h]
            out.append(f"| {ms(h)} | {jx * 1e3:.5f} | {jx / cref[0] - 1:+.1e} | {jy * 1e3:.5f} | {jy / cref[1] - 1:+.1e} | {wall:.2f} |")
        if cli_chain:
            jx, jy = cli_chain
            out.append("")
            out.append(f"The CLI's chain without FMI and without the lag (`chain --dt 1e-3 --inner-dt 1e-5`, loads as straight "
                       f"lines between 1e-5 s points): x {jx * 1e3:.5f} mas ({jx / cref[0] - 1:+.1e}), "
                       f"y {jy * 1e3:.5f} mas ({jy / cref[1] - 1:+.1e}) against the {ms(ref_step)} coupling.")
    return "\n".join(out) + "\n", ref, meas


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", default="target/fmu/ShutterMicrovibration.fmu")
    parser.add_argument("--pointing", default="target/fmu/TelescopePointing.fmu")
    parser.add_argument("--cli", default="target/release/shutter-fmu")
    parser.add_argument("--quick", action="store_true", help="steps 1e-4, 1e-3, 4e-3 s against 1e-4 s, no chain")
    parser.add_argument("--out", help="also write the tables to this Markdown file")
    args = parser.parse_args()

    from fmpy import read_model_description

    md = read_model_description(args.fmu)
    stop = float(md.defaultExperiment.stopTime)
    omega = float(next(v.start for v in md.modelVariables if v.name == "drive.speed"))
    steps = QUICK_STEPS if args.quick else STEPS
    ref_step = steps[0]
    modes = rocking_modes(args.cli)
    from fmpy import simulate_fmu

    derived = simulate_fmu(args.fmu, stop_time=1e-3, step_size=1e-3,
                           output=["derived.first_moment_x", "derived.inertia_radial"])
    inertia = (float(derived["derived.first_moment_x"][0]), float(derived["derived.inertia_radial"][0]))

    runs = {}
    for h in steps:
        runs[h] = run_fmu(args.fmu, h, stop)
        print(f"FMU at {h:g} s: {len(runs[h][0]) - 1} steps in {runs[h][2]:.2f} s", file=sys.stderr)
    check = 1e-4
    error, wall, dt_error = cli_check(args.cli, *runs[check][:2], check)
    cli_line = (f"The CLI's samples (`simulate --dt 1e-4`, dense output, {wall:.2f} s) against the FMU's communication "
                f"points at 1e-4 s: largest difference {error:.1e} of the channel's peak.")

    chains, cli_chain = {}, None
    if not args.quick:
        cli_chain = cli_chain_jitter(args.cli)
        for h in steps:
            chains[h] = run_chain(args.fmu, args.pointing, h, stop)
            print(f"chain at {h:g} s: {chains[h][2]:.2f} s", file=sys.stderr)

    start = lambda name: float(next(v.start for v in md.modelVariables if v.name == name))
    corners = np.cumsum([start("drive.start_time"), start("drive.accel_time"), start("drive.hold_time"),
                         start("drive.decel_time")])
    text, _, _ = tables(steps, runs, ref_step, modes, omega, chains, cli_line, args.quick, list(corners), cli_chain, inertia)
    if not args.quick:
        text += "\n" + coupling_table(coupling_errors(args.cli, args.fmu, args.pointing, stop))
    print(text, end="")
    if args.out:
        os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        with open(args.out, "w") as f:
            f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
