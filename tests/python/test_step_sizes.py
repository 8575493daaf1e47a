"""What the communication step costs a master (docs/step-sizes.md): the FMU lands exactly on each
communication point, so the values there do not depend on the step; a coarse step loses what lies
between the points. The default stroke's start impact rings the axial mode (623 Hz) above the
Nyquist frequency of a 1 ms sample, and its crest in Fx falls between the points; the radial
forces' crest is the rocking line S_x θ̈ at 120 Hz (docs/model.md §11.9), which 1 ms resolves.

Through the packaged FMU with fmpy, like scripts/step_sizes.py (whose functions these are): four
runs of the 2.42 s stroke and two of the chain with TelescopePointing, a few seconds in all.
"""

import json
import subprocess

import numpy as np
import pytest

from conftest import _run, load_script

STOP = 2.42
# Start values of both runs (the FMU's defaults: the built-in stroke, the adaptive solver).
PARAMETERS = {}


@pytest.fixture(scope="module")
def script():
    return load_script("step_sizes")


@pytest.fixture(scope="module")
def runs(script, fmu):
    return {h: script.run_fmu(str(fmu), h, STOP, PARAMETERS) for h in (1e-4, 1e-3)}


def corners():
    """The drive's corners (docs/model.md §5 with the §10 defaults): Mx = −I_p ω̇ jumps there."""
    return np.cumsum([0.1, 0.01, 2.0, 0.01])


def test_values_at_the_communication_points_do_not_depend_on_the_step(script, runs):
    """The 1 ms run's values are the 0.1 ms run's at the same instants, to the solver's tolerance
    (measured about 1e-7 of the peak), not to the step's truncation: the FMU integrates adaptively
    inside each step and lands on its end."""
    (t_fine, fine, _), (t, coarse, _) = runs[1e-4], runs[1e-3]
    same = fine[::10]
    assert np.abs(t_fine[::10] - t).max() < 1e-12
    away = np.all(np.abs(t[:, None] - corners()[None, :]) > 1e-9, axis=1)
    peak = np.abs(fine).max(axis=0)
    error = np.abs(coarse - same)[away].max(axis=0) / peak
    print("largest difference at the communication points / peak:", dict(zip(script.LOADS, error)))
    assert error.max() <= 1e-6, dict(zip(script.LOADS, error))


def test_a_1_ms_sample_misses_the_axial_crest_and_keeps_the_radial_one(script, runs):
    """The start impact rings the axial mode (623 Hz, about 612 Hz damped) in Fx: a 1 ms sample
    (Nyquist 500 Hz) reads its crest more than 10 % short of what a 0.1 ms sample reads (measured
    0.70). The radial crest is the blade's first moment carrying the 120 Hz rocking, S_x θ̈: 1 ms
    reads |Fz| within 1 % (measured 0.998); with the centre of mass taken at O it rode on the
    1.5 kHz radial modes and read 0.78. Mx = −I_p ω̇, constant over each ramp, is read exactly by
    both."""
    fx, fz, mx = (script.LOADS.index(name) for name in ("Fx", "Fz", "Mx"))
    peak = {h: np.abs(x).max(axis=0) for h, (_, x, _) in runs.items()}
    ratio = {c: peak[1e-3][c] / peak[1e-4][c] for c in (fx, fz, mx)}
    print(f"peak ratios 1 ms / 0.1 ms: Fx {ratio[fx]:.3f}, Fz {ratio[fz]:.3f} ({peak[1e-4][fz]:.4g} N)")
    assert ratio[fx] < 0.9, ratio
    assert ratio[fz] > 0.99, ratio
    assert abs(ratio[mx] - 1) < 1e-6


def test_a_1_ms_sample_reads_the_120_hz_rocking_line(script, runs, cli):
    """The line the start impact rings in My (120 Hz, I₁ mode) lies below 500 Hz: its fitted
    amplitude over the ring is the same at 1 ms as at 0.1 ms within 0.5 % (measured 0.03 %)."""
    proc = subprocess.run([cli, "modes", "--speed", "0.75", "--json"], capture_output=True, text=True, check=True)
    modes = [(m["frequency_hz"], m["damping_ratio"], m["damped_frequency_hz"])
             for m in sorted(json.loads(proc.stdout)["modes"], key=lambda m: m["frequency_hz"])[:2]]
    my = script.LOADS.index("My")
    amplitude = {h: script.line_amplitudes(t, x[:, my], modes, 0.75)[1] for h, (t, x, _) in runs.items()}
    assert amplitude[1e-4] > 0.5, amplitude  # the ring is there: 1.48 N·m at 0.11 s
    assert abs(amplitude[1e-3] / amplitude[1e-4] - 1) < 5e-3, amplitude


def test_a_1_ms_coupling_gives_the_jitter_of_a_0_1_ms_one(script, cli, tmp_path_factory):
    """Coupled to TelescopePointing (whose modes lie at 2–300 Hz) with the one-step lag of
    scripts/chain.py, the jitter RMS over the exposure moves by less than 0.2 % from 0.1 ms to 1 ms
    (measured 0.08 %), and by more at 4 ms (measured 0.27 %): the coupling error grows with the step."""
    out = tmp_path_factory.mktemp("step-sizes-chain")
    _run([cli, "package", "--chain", "--host-only", "--out", out], "shutter-fmu package --chain")
    shutter, pointing = str(out / "ShutterMicrovibration.fmu"), str(out / "TelescopePointing.fmu")
    jitter = {h: np.array(script.run_chain(shutter, pointing, h, STOP)[:2]) for h in (1e-4, 1e-3, 4e-3)}
    error = {h: np.abs(jitter[h] / jitter[1e-4] - 1).max() for h in (1e-3, 4e-3)}
    print("jitter [mas]:", {h: jitter[h] * 1e3 for h in jitter}, "relative change:", error)
    assert error[1e-3] < 2e-3, error
    assert error[4e-3] > 2 * error[1e-3], error


def test_step_means_with_a_gauss_seidel_master_pass_the_shutter_s_impulse_on(script, cli, tmp_path_factory):
    """The chain at a 1 ms coupling against the 10 µs reference (table (f) of docs/step-sizes.md).
    Step means carry each step's impulse: with a Gauss–Seidel master (the shutter steps first) they
    cut the LOS error of the point samples that a Jacobi master holds over the step by more than 5×
    (measured 9×), and as lines through the last two means by more than 10× (measured 23×). With a
    Jacobi master they come a step late and do worse than point samples (measured 2×)."""
    out = tmp_path_factory.mktemp("step-means-chain")
    _run([cli, "package", "--chain", "--host-only", "--out", out], "shutter-fmu package --chain")
    shutter, pointing = str(out / "ShutterMicrovibration.fmu"), str(out / "TelescopePointing.fmu")
    errors = script.coupling_errors(cli, shutter, pointing, STOP, steps=[1e-3])
    los = {key[1:]: value[0] for key, value in errors.items()}
    print("LOS error / peak at 1 ms:", los)
    baseline = los[("point", "jacobi", False)]
    assert baseline > 0.05, "the 1 ms Jacobi coupling's error is there to cut"
    assert los[("mean", "gauss-seidel", False)] < baseline / 5
    assert los[("mean", "gauss-seidel", True)] < baseline / 10
    assert los[("mean", "jacobi", False)] > baseline
