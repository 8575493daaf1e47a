"""The README's fmpy quick start, as a user runs it: a speed ramp of one's own through
scripts/shutter_fmpy.py, and what plain fmpy 0.3.32 does with the same ramp (issue 26, item 3).

The profile is the quick start's: ω 0 → 0.75 rad/s linearly over 0.2 s, then held to 3 s, with
bearing.preload = 80 N. The drive's reaction is Mx = −I_p ω̇ at O (docs/model.md §7; the plate's
reference point is O by default), computed by the FMU from the slope it was given, with no solver
error in it: on the ramp it must be −I_p · 0.75/0.2 to rounding. 1e-12 N·m is 1.5e-11 of the
expected −0.0686 N·m, a few ulps of the product, and 10¹⁰ times smaller than the difference
between a run with the slope and one without it.
"""

import sys
from pathlib import Path

import fmpy
import fmpy.simulation
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
import shutter_fmpy  # noqa: E402
from shutter_fmpy import check_input, fmpy_input_derivatives, simulate_speed_profile, speed_input  # noqa: E402

RAMP_END, SET_SPEED, STOP = 0.2, 0.75, 3.0  # [s], [rad/s], [s]
PROFILE = ([0.0, RAMP_END, STOP], [0.0, SET_SPEED, SET_SPEED])
START_VALUES = {"bearing.preload": 80.0}
DT = 1e-3  # output interval = communication step [s]
MX_TOLERANCE = 1e-12  # [N·m], see the module's docstring


def start_value(model_description, name):
    (variable,) = [v for v in model_description.modelVariables if v.name == name]
    return float(variable.start)


def polar_inertia(model_description):
    """I_p = I_sp + J_bx + m_p r² from the start values."""
    v = lambda name: start_value(model_description, name)
    return v("shaft.inertia_polar") + v("blade.inertia_axial") + v("blade.mass") * v("blade.radius") ** 2


def readme_ramp():
    """The quick start's table as a user writes it for plain fmpy."""
    return np.array([(0.0, 0.0), (RAMP_END, SET_SPEED), (STOP, SET_SPEED)], dtype=[("time", float), ("omega", float)])


@pytest.fixture(scope="module")
def expected_mx(model_description):
    """−I_p ω̇ on the ramp, I_p composed from the FMU's own start values of its parts (docs/model.md §3)."""
    return -polar_inertia(model_description) * SET_SPEED / RAMP_END


@pytest.fixture(scope="module")
def helper_run(fmu):
    return simulate_speed_profile(fmu, *PROFILE, start_values=START_VALUES)


@pytest.fixture(scope="module")
def held_run(fmu):
    """Plain fmpy without input derivatives: the README's call with set_input_derivatives=False."""
    return fmpy.simulate_fmu(str(fmu), start_values={"drive.source": 0, **START_VALUES}, input=readme_ramp(),
                             stop_time=STOP, output_interval=DT, set_input_derivatives=False)


def on_ramp(t):
    """Samples read at the end of a step that lies on the ramp: 0 < t ≤ 0.2 s."""
    return (t > DT / 2) & (t < RAMP_END + DT / 2)


def after_ramp(t):
    return t > RAMP_END + DT / 2


# --- (a), (b): the helper -------------------------------------------------------------------------

def test_helper_gives_the_drive_reaction_on_the_ramp(helper_run, expected_mx):
    r = helper_run
    t = r["time"]
    assert len(t) == round(STOP / DT) + 1 and np.allclose(np.diff(t), DT)
    assert expected_mx == pytest.approx(-0.068625, rel=1e-12)  # the quick start's number, I_p = 0.0183 kg m²
    assert np.max(np.abs(r["Mx"][on_ramp(t)] - expected_mx)) < MX_TOLERANCE
    assert np.max(np.abs(r["Mx"][after_ramp(t)])) < MX_TOLERANCE


def test_helper_speed_follows_the_profile(helper_run):
    r = helper_run
    t = r["time"]
    # drive.ripple_amplitude = 0: the shaft turns at ω_nom. The first step ramps (fmpy alone gives it
    # slope 0) and the step after the corner holds (fmpy alone keeps the ramp's slope for it).
    np.testing.assert_allclose(r["shaft.speed"], np.interp(t, *PROFILE), rtol=0, atol=1e-12)


def test_helper_takes_an_off_grid_corner(fmu, model_description):
    """A corner between two output points: fmpy cuts the step there, adding one row at the corner."""
    corner = 0.1005
    r = simulate_speed_profile(fmu, [0.0, corner, 0.3], [0.0, SET_SPEED, SET_SPEED], output_interval=DT)
    t = r["time"]
    assert len(t) == round(0.3 / DT) + 2 and np.any(np.isclose(t, corner, rtol=0, atol=1e-12))
    np.testing.assert_allclose(r["shaft.speed"], np.interp(t, [0.0, corner, 0.3], [0.0, SET_SPEED, SET_SPEED]), rtol=0, atol=1e-12)
    mx = -polar_inertia(model_description) * SET_SPEED / corner
    inside = (t > DT / 2) & (t < corner + 1e-9)
    assert np.max(np.abs(r["Mx"][inside] - mx)) < MX_TOLERANCE
    assert np.max(np.abs(r["Mx"][t > corner + 1e-9])) < MX_TOLERANCE


# --- (c): what plain fmpy does --------------------------------------------------------------------

def test_readme_call_fails_in_fmpy_not_in_the_fmu(fmu_dir):
    """fmpy 0.3.32's Input allocates 9 derivative slots for our 1 input (fmpy/simulation.py:291)."""
    with pytest.raises(ValueError, match="Can only assign sequence of same size"):
        fmpy.simulate_fmu(str(fmu_dir), start_values={"drive.source": 0, **START_VALUES}, input=readme_ramp(),
                          stop_time=STOP, output_interval=DT, set_input_derivatives=True)
    # The same call inside the context manager runs: the FMU takes the derivative.
    with fmpy_input_derivatives():
        r = fmpy.simulate_fmu(str(fmu_dir), start_values={"drive.source": 0, **START_VALUES}, input=readme_ramp(),
                              stop_time=0.01, output_interval=DT, set_input_derivatives=True)
    assert np.any(r["Mx"] != 0)


def test_without_input_derivatives_the_ramp_has_no_drive_reaction(held_run, helper_run):
    """The failure mode the helper exists for: with the input held over each step the FMU sees ω̇ = 0,
    so Mx reads 0 on the ramp instead of −0.0686 N·m, the blade's tangential load m_p r ω̇ is missing
    from the plate forces, and the speed lags the profile by one step."""
    h, g = held_run, helper_run
    t = h["time"]
    assert np.array_equal(t, g["time"])
    assert np.max(np.abs(h["Mx"][on_ramp(t)])) < MX_TOLERANCE
    assert np.max(np.abs(g["Mx"][on_ramp(t)])) > 0.06
    for channel in ("Fy", "Fz"):
        error = np.max(np.abs(h[channel][on_ramp(t)] - g[channel][on_ramp(t)]))
        peak = np.max(np.abs(g[channel][on_ramp(t)]))
        assert error > 0.25 * peak, f"{channel}: held input off by {error:.3g} N of {peak:.3g} N"
    np.testing.assert_allclose(h["shaft.speed"][1:], np.interp(t[:-1], *PROFILE), rtol=0, atol=1e-12)


def test_plain_table_with_derivatives_misses_the_first_step_and_overshoots_the_corner(fmu_dir, expected_mx):
    """fmpy's Input.interpolate on the README's table: slope 0 at the first row, and at the corner the
    slope of the segment that ends there. speed_input() writes the table so that neither happens."""
    with fmpy_input_derivatives():
        r = fmpy.simulate_fmu(str(fmu_dir), start_values={"drive.source": 0, **START_VALUES}, input=readme_ramp(),
                              stop_time=0.25, output_interval=DT, set_input_derivatives=True)
    t = r["time"]
    first, after_corner = 1, int(np.flatnonzero(np.isclose(t, RAMP_END + DT))[0])
    assert r["Mx"][first] == 0.0 and r["shaft.speed"][first] == 0.0
    assert r["Mx"][after_corner] == pytest.approx(expected_mx, abs=MX_TOLERANCE)
    assert r["shaft.speed"][after_corner] == pytest.approx(SET_SPEED + SET_SPEED / RAMP_END * DT, abs=1e-12)


# --- (d): what is refused -------------------------------------------------------------------------

def test_misnamed_column_is_refused(fmu_dir):
    wrong = np.array([(0.0, 0.0), (RAMP_END, SET_SPEED)], dtype=[("time", float), ("speed", float)])
    with pytest.raises(ValueError, match=r"\('time', 'speed'\).*the FMU's input is 'omega'.*no input is called 'speed'"):
        check_input(wrong)
    with pytest.raises(ValueError, match="structured numpy array"):
        check_input(np.array([[0.0, 0.0], [RAMP_END, SET_SPEED]]))
    check_input(readme_ramp())
    check_input(speed_input(*PROFILE))
    # What fmpy itself does with the wrong name: a printed warning, and the shaft never turns.
    r = fmpy.simulate_fmu(str(fmu_dir), start_values={"drive.source": 0}, input=wrong, stop_time=0.05, output_interval=DT)
    assert np.all(r["shaft.speed"] == 0.0)


@pytest.mark.parametrize(
    "time_s, omega_rad_s, message",
    [
        ([0.0, 0.2, 0.2], [0.0, 0.75, 0.75], r"time_s must increase strictly: time_s\[2\] = 0\.2 s follows time_s\[1\] = 0\.2 s"),
        ([0.0, 0.3, 0.2], [0.0, 0.75, 0.75], r"time_s\[2\] = 0\.2 s follows time_s\[1\] = 0\.3 s"),
        ([0.0, np.nan, 0.3], [0.0, 0.75, 0.75], r"time_s\[1\] = nan is not finite"),
        ([0.0, 0.2, 0.3], [0.0, np.nan, 0.75], r"omega_rad_s\[1\] = nan \(at t = 0\.2 s\) is not finite"),
        ([0.0, 0.2, 0.3], [0.0, 60.0, 0.75], r"omega_rad_s\[1\] = 60\.0 rad/s \(at t = 0\.2 s\) is outside the input's range \[-50, 50\] rad/s"),
        ([0.0, 0.2, 0.3], [0.0, -50.5, 0.75], r"omega_rad_s\[1\] = -50\.5 rad/s .*\[-50, 50\]"),
        ([0.0, 0.2], [0.0, 0.75, 0.75], r"time_s has 2 values but omega_rad_s has 3"),
        ([0.0], [0.0], r"at least 2 rows"),
        ([0.0, 1.0, 1.0 + 1e-12], [0.0, 0.75, 0.75], r"one instant for fmpy"),
    ],
    ids=["repeated-time", "decreasing-time", "nan-time", "nan-speed", "too-fast", "too-fast-backwards", "lengths", "one-row", "isclose"],
)
def test_bad_profile_is_refused_by_name(fmu_dir, time_s, omega_rad_s, message):
    with pytest.raises(ValueError, match=message):
        simulate_speed_profile(fmu_dir, time_s, omega_rad_s)


def test_the_range_is_the_fmus_declared_one(model_description):
    assert shutter_fmpy.omega_range(model_description) == (-50.0, 50.0)


def test_a_contradicting_drive_source_and_a_second_input_are_refused(fmu_dir):
    with pytest.raises(ValueError, match=r"drive.source = 1.*needs drive.source = 0"):
        simulate_speed_profile(fmu_dir, *PROFILE, start_values={"drive.source": 1})
    with pytest.raises(TypeError, match="sets 'input' itself"):
        simulate_speed_profile(fmu_dir, *PROFILE, input=readme_ramp())


# --- (e): the context manager ---------------------------------------------------------------------

def test_context_manager_restores_fmpy_after_an_exception():
    original = fmpy.simulation.Input.__init__
    assert shutter_fmpy._input_buffer_is_mis_sized(), "fmpy's buffer is sized right now: drop the work-around"
    with pytest.raises(RuntimeError, match="inside"):
        with fmpy_input_derivatives():
            assert fmpy.simulation.Input.__init__ is not original
            assert not shutter_fmpy._input_buffer_is_mis_sized()
            raise RuntimeError("inside")
    assert fmpy.simulation.Input.__init__ is original


def test_context_manager_restores_fmpy_after_a_failing_simulation(fmu_dir):
    original = fmpy.simulation.Input.__init__
    with pytest.raises(Exception):
        with fmpy_input_derivatives():
            fmpy.simulate_fmu(str(fmu_dir), start_values={"drive.source": 0, "bearing.balls": 1}, input=readme_ramp(),
                              stop_time=0.01, output_interval=DT, set_input_derivatives=True)
    assert fmpy.simulation.Input.__init__ is original
    # Nested blocks: the inner one finds the buffer sized already and patches nothing more.
    with fmpy_input_derivatives():
        patched = fmpy.simulation.Input.__init__
        with fmpy_input_derivatives():
            assert fmpy.simulation.Input.__init__ is patched
    assert fmpy.simulation.Input.__init__ is original


def test_context_manager_leaves_a_fixed_fmpy_alone(monkeypatch):
    """Once fmpy sizes the buffer itself, the context manager patches nothing."""
    buggy = fmpy.simulation.Input

    class FixedInput(buggy):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            if getattr(self, "t", None) is not None:
                self.continuous = [c._replace(derivatives=(type(c.values)._type_ * len(c.vrs))()) for c in self.continuous]

    monkeypatch.setattr(fmpy.simulation, "Input", FixedInput)
    fixed_init = FixedInput.__init__
    with fmpy_input_derivatives():
        assert fmpy.simulation.Input.__init__ is fixed_init
    assert fmpy.simulation.Input.__init__ is fixed_init
