"""OpenModelica's OMSimulator runs the FMUs and the SSP as packaged: both FMI versions, both
interfaces (OMSimulator picks Model Exchange when an FMU offers both), and ShutterPointing.ssp,
each against fmpy's run of the same. It runs where OMSimulator is built (scripts/omsimulator.sh
puts it in target/tools/omsimulator, or OMSIMULATOR names the executable) and says it was skipped
where it is not, or where the OMSimulator found predates FMI 3.0 (v3.0.0 reads FMI 2.0 only).
Measured with OMSimulator at acb56d9 (2025-11-14), which runs FMI 3.0 in Co-Simulation only."""

import csv
import os
import subprocess
import sys
from pathlib import Path

import fmpy
import numpy as np
import pytest

from conftest import REPO, _run

sys.path.insert(0, str(REPO / "scripts"))
import chain  # noqa: E402

LOADS = ["Fx", "Fy", "Fz", "My", "Mz"]  # Mx jumps at the corners: samples there differ by side
STOP = 2.42


def omsimulator():
    named = os.environ.get("OMSIMULATOR")
    path = Path(named) if named else REPO / "target" / "tools" / "omsimulator" / "bin" / "OMSimulator"
    if not path.is_file():
        pytest.skip(f"OMSimulator is not built ({path}): OMSIMULATOR_SOURCE=<checkout> scripts/omsimulator.sh builds it")
    return path


@pytest.fixture(scope="module")
def packaged(cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("omsimulator")
    _run([cli, "package", "--chain", "--fmi", "2,3", "--out", out], "shutter-fmu package --chain --fmi 2,3")
    return out


class Unsupported(Exception):
    pass


def run(path, tmp_path, *options):
    """OMSimulator on `path` to the stop time at 1 ms; the result file's columns by name."""
    result = tmp_path / "result.csv"
    proc = subprocess.run([str(omsimulator()), f"--stopTime={STOP}", "--stepSize=0.001", f"--resultFile={result}", *options, str(path)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=600)
    log = proc.stdout + proc.stderr
    if "Unsupported FMI version: 3" in log:
        raise Unsupported(log)
    errors = [line for line in log.splitlines() if line.startswith("error:")]
    assert proc.returncode == 0 and not errors, log
    rows = list(csv.reader(result.open()))
    header, values = rows[0], np.array([[float(x) for x in row] for row in rows[1:]])
    return header, values


def column(header, values, name, times):
    """`name` (a variable, or the end of a qualified one) at `times`; at a repeated time (an
    event, or OMSimulator's rows before and after a step) the last row."""
    j = next(i for i, c in enumerate(header) if c == name or c.endswith("." + name))
    t = values[:, 0]
    _, first_of_reversed = np.unique(t[::-1], return_index=True)
    last = len(t) - 1 - first_of_reversed
    return np.interp(times, t[last], values[last, j])


@pytest.mark.parametrize("mode,bound", (("cs", 1e-6), ("me", 2e-5)))
@pytest.mark.parametrize("version", ("fmi2", "fmi3"))
def test_omsimulator_runs_the_shutter_fmu_as_fmpy_does(packaged, tmp_path, version, mode, bound):
    """Co-Simulation: the FMU's own steps, equal to fmpy's but for OMSimulator's time grid
    (t += h). Model Exchange: OMSimulator's CVODE at 1e-8 on the FMU's equations, stopping at the
    stroke's corners (1.4e-5 of the peak at 1e-7). At a corner itself the loads' ramp terms jump,
    and OMSimulator records the value after the event where fmpy's Co-Simulation reads the one
    before: those samples are left out."""
    name = "ShutterMicrovibration" + ("-fmi3" if version == "fmi3" else "") + ".fmu"
    options = [f"--mode={mode}"] + (["--tolerance=1e-8"] if mode == "me" else [])
    try:
        header, values = run(packaged / name, tmp_path, *options)
    except Unsupported:
        pytest.skip(f"this OMSimulator does not run FMI 3.0 in {mode}")
    reference = fmpy.simulate_fmu(str(packaged / name), fmi_type="CoSimulation", output=LOADS, output_interval=1e-3)
    md = fmpy.read_model_description(str(packaged / name))
    drive = {v.name: float(v.start) for v in md.modelVariables if v.name.startswith("drive.") and v.start is not None}
    corners = np.cumsum([drive[f"drive.{k}"] for k in ("start_time", "accel_time", "hold_time", "decel_time")])
    keep = ~np.isin(np.round(reference["time"], 9), np.round(corners, 9))
    peak = max(np.abs(reference[c]).max() for c in LOADS)
    worst = max(np.abs(column(header, values, c, reference["time"]) - reference[c])[keep].max() for c in LOADS) / peak
    assert worst <= bound, f"{name} in {mode}: {worst:.2e} of the peak load"


def test_omsimulator_runs_the_ssp_as_fmpys_chain_does(packaged, tmp_path):
    """ShutterPointing.ssp as packaged (OMSimulator needs its root system's org.openmodelica
    annotation to load it at all), both FMUs in Co-Simulation (OMSimulator would take Model
    Exchange, which both offer): its line of sight is fmpy's chain's at the same 1 ms step."""
    header, values = run(packaged / "ShutterPointing.ssp", tmp_path, "--mode=cs")
    rows = chain.run_fmpy(str(packaged / "ShutterMicrovibration.fmu"), str(packaged / "TelescopePointing.fmu"), 1e-3, STOP)
    times = rows[:, 0]
    for k, axis in enumerate(chain.POINTING[:2]):
        expected = rows[:, 1 + len(chain.LOADS) + k]
        peak = np.abs(expected).max()
        got = column(header, values, "pointing." + axis, times)
        assert peak > 0 and np.abs(got - expected).max() <= 1e-6 * peak, axis


@pytest.mark.parametrize("version", ("fmi2", "fmi3"))
def test_omsimulator_runs_the_pointing_fmu(packaged, tmp_path, version):
    """TelescopePointing alone (no loads connected): it loads and runs in Co-Simulation, the line of
    sight stays at rest and R_EE80 is the optics' own, as in fmpy."""
    name = "TelescopePointing" + ("-fmi3" if version == "fmi3" else "") + ".fmu"
    try:
        header, values = run(packaged / name, tmp_path, "--mode=cs")
    except Unsupported:
        pytest.skip("this OMSimulator does not run FMI 3.0")
    reference = fmpy.simulate_fmu(str(packaged / name), fmi_type="CoSimulation", output=["los.x", "psf.ree80"], output_interval=1e-3)
    assert np.abs(column(header, values, "los.x", reference["time"])).max() == 0.0
    assert np.allclose(column(header, values, "psf.ree80", reference["time"]), reference["psf.ree80"], rtol=1e-12, atol=0)
