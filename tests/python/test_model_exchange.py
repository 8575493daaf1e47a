"""Model Exchange beside Co-Simulation, through fmpy's CVODE: the host's solver integrates the shutter
and gets the Co-Simulation run's plate loads, in FMI 2.0 and 3.0, with the built-in stroke (its
corners are time events) and with the same stroke given as a table of omega and omega_dot; and the
state nominals are what makes fmpy's default tolerance accurate."""

import subprocess

import fmpy
import fmpy.fmi2
import numpy as np
import pytest
from fmpy.validation import validate_fmu

from conftest import REPO, _run, load_script

LOADS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
NAMES = {"fmi2": "ShutterMicrovibration.fmu", "fmi3": "ShutterMicrovibration-fmi3.fmu"}
# CVODE's tolerance for the comparisons: tight enough that its own error is far below the bound.
TIGHT = 1e-9


@pytest.fixture(scope="module")
def packaged(cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("model-exchange")
    _run([cli, "package", "--chain", "--fmi", "2,3", "--out", out], "shutter-fmu package --chain --fmi 2,3")
    return out


def loads_at(result, times):
    """The loads of a run at `times`. At an event fmpy records two rows at the same time, before and
    after it; the loads are continuous there, and the row after is taken."""
    reversed_times = result["time"][::-1]
    _, first_of_reversed = np.unique(reversed_times, return_index=True)
    after = len(result) - 1 - first_of_reversed
    return {c: np.interp(times, result["time"][after], result[c][after]) for c in LOADS}


def error_of_peak(result, reference, skip=()):
    """The largest difference of any load from the reference run, over the reference's peak load;
    at the times `skip` (where a load jumps) not compared."""
    keep = ~np.isin(np.round(reference["time"], 9), np.round(np.asarray(skip, dtype=float), 9))
    got = loads_at(result, reference["time"])
    peak = max(np.abs(reference[c]).max() for c in LOADS)
    return max(np.abs(got[c] - reference[c])[keep].max() for c in LOADS) / peak


def co_simulation(path, **options):
    return fmpy.simulate_fmu(str(path), fmi_type="CoSimulation", output=LOADS, output_interval=1e-3, **options)


def model_exchange(path, **options):
    return fmpy.simulate_fmu(str(path), fmi_type="ModelExchange", output=LOADS, output_interval=1e-3, **options)


@pytest.mark.parametrize("model,states", (("ShutterMicrovibration", 11), ("TelescopePointing", 2 * 4 + 5)))
@pytest.mark.parametrize("version", NAMES)
def test_fmpy_validates_the_archives_with_both_interfaces(packaged, version, model, states):
    path = packaged / (model + ("-fmi3" if version == "fmi3" else "") + ".fmu")
    assert validate_fmu(str(path)) == []
    md = fmpy.read_model_description(str(path))
    assert md.modelExchange is not None and md.coSimulation is not None
    assert len(md.derivatives) == states


@pytest.mark.parametrize("model", ("ShutterMicrovibration", "TelescopePointing"))
@pytest.mark.parametrize("version", NAMES)
def test_fmutools_checker_accepts_the_archives_with_both_interfaces(packaged, version, model):
    """fmu-manipulation-toolbox's `fmutool -check`: the FMI XSD of the version and its semantic
    checks (variabilities, initial and start values, ModelStructure's outputs and derivatives)."""
    name = model + ("-fmi3" if version == "fmi3" else "") + ".fmu"
    check = subprocess.run([str(REPO / ".venv" / "bin" / "fmutool"), "-input", str(packaged / name), "-check"],
                           capture_output=True, text=True)
    log = check.stdout + check.stderr
    assert check.returncode == 0, log
    number = "2.0" if version == "fmi2" else "3.0"
    assert f"compliant with FMI-{number}" in log and f"No semantic error against the FMI-{number[0]} standard" in log, log


@pytest.mark.parametrize("version", NAMES)
def test_cvode_integrates_the_default_stroke_to_the_co_simulation_run(packaged, version):
    path = packaged / NAMES[version]
    md = fmpy.read_model_description(str(path))
    start = {v.name: float(v.start) for v in md.modelVariables if v.name.startswith("drive.") and v.start is not None}
    me = model_exchange(path, relative_tolerance=TIGHT)
    assert error_of_peak(me, co_simulation(path)) <= 1e-5
    # The stroke's corners are time events: the host stopped at each and recorded it twice.
    corners = np.cumsum([start["drive.start_time"], start["drive.accel_time"], start["drive.hold_time"], start["drive.decel_time"]])
    for corner in corners:
        assert np.count_nonzero(np.isclose(me["time"], corner, rtol=0, atol=1e-12)) == 2, f"no event at {corner} s"


def stroke_table(md):
    """The built-in trapezoid as an input table of omega and omega_dot, each corner twice (a step of
    omega_dot there)."""
    start = {v.name: float(v.start) for v in md.modelVariables if v.name.startswith("drive.") and v.start is not None}
    speed = start["drive.speed"]
    t0, ta, th, td = (start[f"drive.{k}"] for k in ("start_time", "accel_time", "hold_time", "decel_time"))
    t1, t2, t3 = t0 + ta, t0 + ta + th, t0 + ta + th + td
    rows = [
        (0.0, 0.0, 0.0),
        (t0, 0.0, 0.0),
        (t0, 0.0, speed / ta),
        (t1, speed, speed / ta),
        (t1, speed, 0.0),
        (t2, speed, 0.0),
        (t2, speed, -speed / td),
        (t3, 0.0, -speed / td),
        (t3, 0.0, 0.0),
        (md.defaultExperiment.stopTime, 0.0, 0.0),
    ]
    return np.array(rows, dtype=[("time", np.float64), ("omega", np.float64), ("omega_dot", np.float64)])


@pytest.mark.parametrize("version", NAMES)
def test_cvode_follows_the_stroke_given_as_omega_and_omega_dot(packaged, version):
    """drive.source = 0 and the stroke as a table: fmpy sets the inputs only at its communication
    points, and the model carries omega along its line in between, so the run equals the built-in
    stroke's in Co-Simulation."""
    path = packaged / NAMES[version]
    table = stroke_table(fmpy.read_model_description(str(path)))
    me = model_exchange(path, relative_tolerance=TIGHT, input=table, start_values={"drive.source": 0})
    assert error_of_peak(me, co_simulation(path)) <= 1e-5


@pytest.mark.parametrize("version", NAMES)
def test_co_simulation_takes_omega_dot_as_the_slope_over_each_step(packaged, version):
    """The same table in Co-Simulation, with no input derivatives: fmpy sets omega and omega_dot at
    each step's start, the FMU runs the line they make (the corners are on the 1 ms grid), and the
    run is the built-in stroke's; without omega_dot it is not (omega is held over every step). At a
    corner itself Mx jumps: the FMU read there, before fmpy sets the next line, gives its value on the
    line that led there, the built-in stroke the one after; those samples are left out."""
    path = packaged / NAMES[version]
    table = stroke_table(fmpy.read_model_description(str(path)))
    reference = co_simulation(path)
    with_slope = co_simulation(path, input=table, start_values={"drive.source": 0})
    corners = np.unique(table["time"][1:-1])
    assert error_of_peak(with_slope, reference, skip=corners) <= 1e-6
    held = co_simulation(path, input=table[["time", "omega"]], start_values={"drive.source": 0})
    assert error_of_peak(held, reference, skip=corners) >= 1e-3


@pytest.mark.parametrize("version", NAMES)
def test_cvode_integrates_the_pointing_model_to_its_exact_stepping(packaged, version):
    """TelescopePointing in Model Exchange under held loads (a step of Fy, My and Mz at t = 0, every
    mode rung): CVODE at 1e-9 gives the LOS, the jitter and R_EE80 of the exact Co-Simulation
    stepping over the whole exposure to 1e-6 of each figure's peak; the exposure's end is a time event."""
    name = "TelescopePointing" + ("-fmi3" if version == "fmi3" else "") + ".fmu"
    path = str(packaged / name)
    figures = ["los.x", "los.y", "jitter.rms_x", "jitter.rms_y", "psf.ree80"]
    loads = {"Fy": 0.5, "My": 0.2, "Mz": -0.1}
    options = dict(output=figures, output_interval=1e-3, start_values=loads)
    stepped = fmpy.simulate_fmu(path, fmi_type="CoSimulation", **options)
    integrated = fmpy.simulate_fmu(path, fmi_type="ModelExchange", relative_tolerance=TIGHT, **options)
    _, after = np.unique(integrated["time"][::-1], return_index=True)
    after = len(integrated) - 1 - after
    for figure in figures:
        peak = np.abs(stepped[figure]).max()
        got = np.interp(stepped["time"], integrated["time"][after], integrated[figure][after])
        assert peak > 0 and np.abs(got - stepped[figure]).max() <= 1e-6 * peak, figure


def test_cvode_takes_its_jacobian_from_the_directional_derivatives(packaged):
    """scripts/bench_model_exchange.py hands CVODE the FMU's directional derivatives as its
    Jacobian: CVODE then differences nothing (no right-hand side spent on Jacobians, where fmpy's own
    run spends hundreds), and the two runs of the stroke's first 0.3 s agree within their tolerance."""
    bench = load_script("bench_model_exchange")
    path = str(packaged / NAMES["fmi2"])
    differenced, _, by_differences = bench.run(path, jacobian=False, stop_time=0.3)
    exact, _, by_directional = bench.run(path, jacobian=True, stop_time=0.3)
    assert by_differences["rhs_for_jacobians"] > 0 and by_differences["jacobians"] > 0, by_differences
    assert by_directional["rhs_for_jacobians"] == 0 and by_directional["jacobians"] > 0, by_directional
    assert bench.largest_difference_of_peak(exact, differenced) <= 1e-4


def test_the_nominals_make_fmpys_default_tolerance_accurate(packaged, monkeypatch):
    """fmpy's CVODE takes its absolute tolerances as the relative one (1e-5 by default) times the
    state nominals. With the model's (micrometres, their natural velocities) the default run is
    within 2e-3 of the peak load; with nominals of 1 (a metre of slack on a micrometre motion) it is
    ten times as far off."""
    path = packaged / NAMES["fmi2"]
    reference = co_simulation(path)
    with_nominals = error_of_peak(model_exchange(path), reference)
    assert with_nominals <= 2e-3

    def unit_nominals(self, x, nx):
        for i in range(nx):
            x[i] = 1.0

    monkeypatch.setattr(fmpy.fmi2.FMU2Model, "getNominalsOfContinuousStates", unit_nominals)
    without = error_of_peak(model_exchange(path), reference)
    assert without >= 10 * with_nominals, f"with the nominals {with_nominals:.2e} of peak, without {without:.2e}"
