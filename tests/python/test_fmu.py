"""The packaged FMU `ShutterMicrovibration` seen from an importer (fmpy 0.3.32).

Checks: the FMU and its XML are valid; a co-simulation with an input equals the library's own
simulation (the CLI); docs/model.md §11.2 (quasi-static imbalance) and §11.8 (start impact) hold through
the FMU; the calculated parameters follow docs/model.md §8; bad start values are refused with a log line
that names the parameter and its allowed range; FMU states roll back bit-identically; an output with
a declared direct dependency on the input follows it at once.
"""

import math
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

# docs/model.md §10, the embedded defaults.
BLADE_MASS = 1.0  # m_p [kg]
BLADE_RADIUS = 0.117  # r [m]
BLADE_OFFSET = 0.170  # d [m]
SET_SPEED = 0.75  # ω_set [rad/s]
STROKE_START = 0.1  # t₀ [s]
ACCEL_TIME = 0.01  # t_acc [s]
POLAR_INERTIA = 0.0183  # I_p [kg m²]

PLATE = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
FMI2_ERROR = 3


def cli_simulate(cli, tmp_path, *, profile, dt, duration, start_values, name="cli.csv"):
    """`shutter-fmu simulate` with the FMU's start values as --set (drive.source is the FMU's own),
    landing on every dt as a master steps the FMU, with the loads' step means beside the channels."""
    sets = []
    for key, value in start_values.items():
        if key != "drive.source":
            sets += ["--set", f"{key}={value!r}"]
    out = tmp_path / name
    cmd = [str(cli), "simulate", "--profile", profile, "--step-means", "--dt", repr(dt), "--duration", repr(duration), "--out",
           str(out), *sets]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, f"{' '.join(cmd)} failed: {proc.stderr}"
    return np.genfromtxt(out, delimiter=",", names=True, deletechars="")


def relative_deviation(result, reference, names):
    """Per channel: max |result − reference| over the peak |reference| of that channel."""
    out = {}
    for n in names:
        peak = np.max(np.abs(reference[n]))
        diff = np.max(np.abs(result[n] - reference[n]))
        out[n] = diff / peak if peak > 0 else diff
    return out


def output_names(model_description):
    return [v.name for v in model_description.modelVariables if v.causality == "output"]


# --- 1, 2: the FMU and its model description ----------------------------------------------------

def test_validate_fmu_reports_no_problems(fmu):
    assert validate_fmu(str(fmu)) == []


def test_model_description_validates_against_fmi2_xsd(fmu, tmp_path):
    xmllint = shutil.which("xmllint")
    if xmllint is None:
        pytest.fail("xmllint not found on PATH: install Debian's libxml2-utils (apt-get install libxml2-utils); "
                    "CI installs it, so this check must not be skipped", pytrace=False)
    xsd = Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"
    assert xsd.is_file(), f"fmpy's FMI 2.0 schema not found at {xsd}"
    with zipfile.ZipFile(fmu) as z:
        xml = tmp_path / "modelDescription.xml"
        xml.write_bytes(z.read("modelDescription.xml"))
    proc = subprocess.run([xmllint, "--noout", "--schema", str(xsd), str(xml)], capture_output=True, text=True)
    assert proc.returncode == 0, f"xmllint rejects modelDescription.xml:\n{proc.stderr}"


def test_interface(model_description):
    md = model_description
    assert md.fmiVersion == "2.0"
    cs = md.coSimulation
    assert cs is not None and cs.modelIdentifier == "ShutterMicrovibration"
    assert cs.canInterpolateInputs and cs.canHandleVariableCommunicationStepSize
    by_name = {v.name: v for v in md.modelVariables}
    inputs = [v for v in md.modelVariables if v.causality == "input"]
    assert [v.name for v in inputs] == ["omega", "omega_dot"]
    assert inputs[0].type == "Real" and inputs[0].unit == "rad/s"
    assert inputs[1].type == "Real" and inputs[1].unit == "rad/s2"
    assert output_names(md)[:6] == PLATE
    source = by_name["drive.source"]
    assert (source.type, source.causality, source.start) == ("Integer", "parameter", "1")
    assert by_name["bearing.preload"].causality == "parameter"
    for k in range(1, 6):
        assert by_name[f"derived.natural_frequency[{k}]"].causality == "calculatedParameter"


# --- 3: co-simulation with an input equals the library's own simulation -----------------------------

RAMP_TIME = 0.2


def ramp_input(dt, stop):
    """ω_nom: 0 → 0.75 rad/s linearly over 0.2 s, then held, as fmpy's input table.

    fmpy 0.3.32 (Input.interpolate) gives each step the value and the slope it finds at the step's
    start time; two of its rules matter here:
    * at or before the first row it holds the first value with slope 0, so the table starts one
      interval before t = 0 on the ramp's line (the first step gets the ramp's slope);
    * at a time equal to an ordinary row it returns the slope of the segment *before* that row, so
      the corner at 0.2 s is written twice: fmpy treats a repeated time as an event and takes the
      segment after it. The corner lies on the communication grid (0.2 / dt steps).
    """
    assert abs(RAMP_TIME / dt - round(RAMP_TIME / dt)) < 1e-9
    slope = SET_SPEED / RAMP_TIME
    rows = [(-dt, -slope * dt), (RAMP_TIME, SET_SPEED), (RAMP_TIME, SET_SPEED), (stop, SET_SPEED)]
    return np.array(rows, dtype=[("time", np.float64), ("omega", np.float64)])


@pytest.mark.parametrize(
    "solver, tolerance",
    [
        # Fixed-step RK4: the FMU and the CLI take the same steps (each output interval cut into
        # equal steps ≤ solver.max_step), so they agree to rounding.
        # RK4 needs a step below the radial modes' stability limit (~2.9e-4 s).
        ({"solver.method": 1, "solver.max_step": 1e-4}, 1e-9),
        # Adaptive Dormand–Prince: the FMU must land on every communication point, the CLI samples
        # its dense output, so the step sequences differ and the results agree to the solver
        # tolerance (1e-9 on states; Fx, a small difference of 20 N ball loads, shows ~6e-7 of its
        # 0.8 mN peak).
        ({"solver.method": 0, "solver.max_step": 1e-3}, 1e-5),
        # The default, automatic: as adaptive, and the two runs may also hand over to RODAS4 and
        # back at other instants, since the FMU's steps end on every communication point (the CLI run
        # alone is within 9.4e-6 of Fx's peak of a Dormand–Prince run at tolerance 1e-12).
        ({}, 1e-5),
    ],
    ids=["rk4", "adaptive", "automatic"],
)
def test_input_ramp_matches_library(fmu, cli, tmp_path, model_description, fmpy_input_derivatives, solver, tolerance):
    dt, stop = 1e-3, 0.5
    start_values = {"drive.source": 0, "bearing.preload": 60.0, **solver}
    result = fmpy.simulate_fmu(
        str(fmu),
        start_time=0.0,
        stop_time=stop,
        output_interval=dt,
        input=ramp_input(dt, stop),
        start_values=start_values,
        set_input_derivatives=True,
    )
    table = tmp_path / "ramp.csv"
    table.write_text(f"time,speed\n0,0\n{RAMP_TIME!r},{SET_SPEED!r}\n{stop!r},{SET_SPEED!r}\n")
    reference = cli_simulate(cli, tmp_path, profile=f"table:{table}", dt=dt, duration=stop, start_values=start_values)

    assert len(result) == len(reference) == round(stop / dt) + 1
    np.testing.assert_allclose(result["time"], reference["time"], rtol=0, atol=1e-12)
    # The input reached the model: the speed is the ramp, and the drive torque −I_p ω̇ is on during it.
    t = result["time"]
    np.testing.assert_allclose(result["shaft.speed"], np.minimum(t / RAMP_TIME, 1.0) * SET_SPEED, rtol=0, atol=1e-12)
    assert np.all(np.abs(result["Mx"][(t > 0) & (t < RAMP_TIME)] + POLAR_INERTIA * SET_SPEED / RAMP_TIME) < 1e-12)

    # Mx = −I_p ω̇ jumps at the ramp's end. `simulate` gives a sample on a corner the interval that
    # starts there; an input-driven FMU reports the line it was last given, and fmpy reads the outputs
    # at t = 0.2 s before it sets the next interval's slope. Both sides of the jump are right; Mx is
    # compared everywhere else.
    names = output_names(model_description)
    deviation = relative_deviation(result, reference, [n for n in names if n != "Mx"])
    off_corner = np.abs(t - RAMP_TIME) > dt / 2
    deviation["Mx"] = relative_deviation(result[off_corner], reference[off_corner], ["Mx"])["Mx"]
    bad = {n: f"{d:.2e}" for n, d in deviation.items() if not d <= tolerance}
    assert not bad, f"FMU differs from `shutter-fmu simulate` by more than {tolerance:g} of the channel peak: {bad}"


def test_trapezoid_matches_library(fmu, cli, tmp_path, model_description):
    """The built-in stroke (drive.source = 1) through the FMU equals `simulate --profile trapezoid`."""
    dt, stop = 1e-3, 0.4
    start_values = {"solver.method": 1, "solver.max_step": 1e-4}
    result = fmpy.simulate_fmu(str(fmu), start_time=0.0, stop_time=stop, output_interval=dt, start_values=start_values)
    reference = cli_simulate(cli, tmp_path, profile="trapezoid", dt=dt, duration=stop, start_values=start_values)
    t = result["time"]
    np.testing.assert_allclose(t, reference["time"], rtol=0, atol=1e-12)

    # Mx = −I_p ω̇ jumps at the stroke's corners. At a corner instant both the FMU and `simulate`
    # report the interval that starts there (right-continuous ω̇, as SpeedProfile::nominal): pin it.
    corners = {STROKE_START: -POLAR_INERTIA * SET_SPEED / ACCEL_TIME, STROKE_START + ACCEL_TIME: 0.0}
    at_corner = np.zeros(len(t), dtype=bool)
    for corner, right_limit in corners.items():
        k = np.flatnonzero(np.abs(t - corner) < dt / 2)
        assert len(k) == 1
        at_corner[k] = True
        assert result["Mx"][k[0]] == pytest.approx(right_limit, abs=1e-12), f"Mx at the corner {corner} s"

    assert at_corner.sum() == len(corners)
    names = output_names(model_description)
    deviation = relative_deviation(result, reference, names)
    bad = {n: f"{d:.2e}" for n, d in deviation.items() if not d <= 1e-9}
    assert not bad, f"FMU trapezoid differs from `shutter-fmu simulate --profile trapezoid`: {bad}"


# --- 4: docs/model.md §11.2, quasi-static imbalance ------------------------------------------------------

def test_quasi_static_imbalance(fmu):
    w = SET_SPEED
    stop = 3.0
    signal = np.array([(0.0, w), (stop, w)], dtype=[("time", np.float64), ("omega", np.float64)])
    r = fmpy.simulate_fmu(str(fmu), start_time=0.0, stop_time=stop, output_interval=1e-3, input=signal,
                          start_values={"drive.source": 0})
    settled = r[r["time"] >= 1.0]
    force = BLADE_MASS * BLADE_RADIUS * w**2  # m_p r ω² = 65.8 mN
    moment = force * BLADE_OFFSET  # m_p r d ω² = 11.2 mN m

    np.testing.assert_allclose(settled["shaft.speed"], w, rtol=1e-15)
    radial = np.hypot(settled["Fy"], settled["Fz"])
    tilt = np.hypot(settled["My"], settled["Mz"])
    assert np.max(np.abs(radial / force - 1)) < 1e-4, (radial.min(), radial.max(), force)
    assert np.max(np.abs(tilt / moment - 1)) < 1e-4, (tilt.min(), tilt.max(), moment)
    assert np.max(np.abs(settled["Fx"])) < 1e-4 * force
    assert np.max(np.abs(settled["Mx"])) < 1e-4 * moment
    # Direction (docs/model.md §4): the force points along the blade, e(α) = (cos α, sin α) in (y, z), and
    # the moment is (My, Mz) = (−d Fz, d Fy).
    alpha = settled["shaft.angle"]
    assert np.max(np.abs(settled["Fy"] - force * np.cos(alpha))) < 1e-4 * force
    assert np.max(np.abs(settled["Fz"] - force * np.sin(alpha))) < 1e-4 * force
    assert np.max(np.abs(settled["My"] + BLADE_OFFSET * settled["Fz"])) < 1e-4 * moment
    assert np.max(np.abs(settled["Mz"] - BLADE_OFFSET * settled["Fy"])) < 1e-4 * moment


# --- 5: docs/model.md §11.8, the start impact of the built-in stroke ------------------------------------

def test_start_impact_of_trapezoid(fmu):
    dt = 1e-4
    r = fmpy.simulate_fmu(str(fmu), start_time=0.0, stop_time=0.45, output_interval=dt,
                          output=PLATE + ["shaft.speed", "derived.natural_frequency[1]", "derived.natural_frequency[2]"])
    t = r["time"]
    ramp_end = STROKE_START + ACCEL_TIME

    # At rest before the stroke the preload state is an equilibrium (§11.1).
    before = t < STROKE_START
    assert max(np.max(np.abs(r[n][before])) for n in PLATE) < 1e-9

    # The tangential impulse: F_z ≈ −m_p r ω̇ during the ramp (the blade is near α = 0, t(0) = +z).
    during = (t >= STROKE_START + 0.003) & (t <= ramp_end)
    expected = -BLADE_MASS * BLADE_RADIUS * SET_SPEED / ACCEL_TIME  # −8.775 N
    assert abs(np.mean(r["Fz"][during]) / expected - 1) < 0.02, (np.mean(r["Fz"][during]), expected)
    # The drive reaction −I_p ω̇ is exact on the open ramp and zero on the hold.
    inside = (t > STROKE_START + dt / 2) & (t < ramp_end - dt / 2)
    np.testing.assert_allclose(r["Mx"][inside], -POLAR_INERTIA * SET_SPEED / ACCEL_TIME, rtol=1e-12)
    hold = t > ramp_end + dt / 2
    assert np.max(np.abs(r["Mx"][hold])) < 1e-12
    np.testing.assert_allclose(r["shaft.speed"][hold], SET_SPEED, rtol=1e-15)

    # The moment rings after the ramp, far above the quasi-static imbalance moment.
    quasi_static = BLADE_MASS * BLADE_RADIUS * BLADE_OFFSET * SET_SPEED**2
    ring = r["My"][hold]
    assert np.max(np.abs(ring)) > 10 * quasi_static, (np.max(np.abs(ring)), quasi_static)
    # ... at a rocking mode: the impulse is a moment about y with the blade along y, whose tilt
    # inertia is I₁, so My rings at √(k_tilt/I₁)/2π = natural_frequency[2] (≈ 120 Hz).
    record = ring[: round(0.3 / dt)]
    spectrum = np.abs(np.fft.rfft((record - record.mean()) * np.hanning(len(record))))
    frequency = np.fft.rfftfreq(len(record), dt)
    f_peak = frequency[np.argmax(spectrum)]
    f_rock = r["derived.natural_frequency[2]"][0]
    assert abs(f_peak - f_rock) <= frequency[1], (f_peak, f_rock, frequency[1])


# --- 6: start values and calculated parameters (docs/model.md §2, §8) -----------------------------------

def read_after_init(fmu_dir, model_description, reals=None, integers=None):
    """Instantiate, set start values, initialise; every Real and Integer variable's value read in
    initialisation mode and after it."""
    md = model_description
    vr = {v.name: v.valueReference for v in md.modelVariables}
    real_names = [v.name for v in md.modelVariables if v.type == "Real" and v.causality != "output"]
    int_names = [v.name for v in md.modelVariables if v.type == "Integer"]
    slave = FMU2Slave(guid=md.guid, unzipDirectory=str(fmu_dir), modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="derived")
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        for name, value in (reals or {}).items():
            slave.setReal([vr[name]], [value])
        for name, value in (integers or {}).items():
            slave.setInteger([vr[name]], [value])
        slave.enterInitializationMode()
        during = dict(zip(real_names, slave.getReal([vr[n] for n in real_names])))
        slave.exitInitializationMode()
        after = dict(zip(real_names, slave.getReal([vr[n] for n in real_names])))
        after.update(zip(int_names, slave.getInteger([vr[n] for n in int_names])))
        slave.terminate()
    finally:
        slave.freeInstance()
    return during, after


@pytest.mark.parametrize(
    "reals, integers",
    [
        ({}, {}),
        ({"bearing.preload": 80.0}, {}),
        ({}, {"bearing.arrangement": 1}),  # DF
        ({"bearing.hertz_constant": 5e9, "bearing.span": 0.03, "bearing.contact_angle": math.radians(25)}, {"bearing.balls": 8}),
    ],
    ids=["defaults", "preload80", "DF", "given-Kb"],
)
def test_calculated_parameters(fmu_dir, model_description, reals, integers):
    during, p = read_after_init(fmu_dir, model_description, reals, integers)
    for name, value in {**reals, **integers}.items():
        assert p[name] == value, f"start value of {name} not kept"
    derived = [n for n in p if n.startswith("derived.")]
    assert {n: during[n] for n in derived} == {n: p[n] for n in derived}, "derived values change at exitInitializationMode"

    Z = p["bearing.balls"]
    alpha = p["bearing.contact_angle"]
    rho = p["bearing.pitch_diameter"] / 2
    L = p["bearing.span"]
    K_b = p["derived.hertz_constant"]
    if p["bearing.hertz_constant"] > 0:
        assert K_b == p["bearing.hertz_constant"]
    Q0 = p["bearing.preload"] / (Z * math.sin(alpha))
    assert p["derived.preload_ball_load"] == pytest.approx(Q0, rel=1e-12)
    assert p["derived.preload_deflection"] == pytest.approx((Q0 / K_b) ** (2 / 3), rel=1e-12)
    k_b = p["derived.ball_stiffness"]
    assert k_b == pytest.approx(1.5 * K_b ** (2 / 3) * Q0 ** (1 / 3), rel=1e-12)
    gamma = p["bearing.ball_diameter"] / p["bearing.pitch_diameter"] * math.cos(alpha)
    assert p["derived.cage_ratio"] == pytest.approx(0.5 * (1 - gamma), rel=1e-12)

    # §8: the pair's stiffness is diagonal (the pair is symmetric); the rotor's mass matrix is not.
    if p["bearing.arrangement"] == 0:  # DB
        lam = rho * math.sin(alpha) + L / 2 * math.cos(alpha)
    else:  # DF: λ_n = s_n ρ sin α_c − a_n cos α_c with s_n = +sign(a_n)
        lam = abs(L / 2 * math.cos(alpha) - rho * math.sin(alpha))
    k_tilt = Z * k_b * lam**2
    k_axial = 2 * Z * k_b * math.sin(alpha) ** 2
    k_radial = Z * k_b * math.cos(alpha) ** 2
    # The rotor composed from its parts (docs/model.md §3), by hand, against the FMU's derived values.
    ms, xs, mp, r, d = p["shaft.mass"], p["shaft.center_x"], p["blade.mass"], p["blade.radius"], p["blade.axial_offset"]
    m = ms + mp
    sx, u = ms * xs + mp * d, mp * r
    i1 = p["shaft.inertia_transverse"] + ms * xs**2 + p["blade.inertia_radial"] + mp * d**2
    i2 = p["shaft.inertia_transverse"] + ms * xs**2 + p["blade.inertia_normal"] + mp * (d**2 + r**2)
    ip = p["shaft.inertia_polar"] + p["blade.inertia_axial"] + mp * r**2
    for name, value in [("rotor_mass", m), ("first_moment_x", sx), ("first_moment_radial", u),
                        ("inertia_radial", i1), ("inertia_normal", i2), ("inertia_polar", ip)]:
        assert p[f"derived.{name}"] == pytest.approx(value, rel=1e-12), name
    # M(α) = [[m I, C], [Cᵀ, J]], C = [[S_z, −S_y], [0, S_x], [−S_x, 0]], on the pair's diagonal K.
    a = p["initial.angle"]
    ca, sa = math.cos(a), math.sin(a)
    sy, sz = u * ca, u * sa
    jyy, jyz, jzz = i1 * ca**2 + i2 * sa**2, (i1 - i2) * ca * sa, i1 * sa**2 + i2 * ca**2
    M = np.array([[m, 0, 0, sz, -sy], [0, m, 0, 0, sx], [0, 0, m, -sx, 0], [sz, 0, -sx, jyy, jyz], [-sy, sx, 0, jyz, jzz]])
    K = np.diag([k_axial, k_radial, k_radial, k_tilt, k_tilt])
    expected = sorted(math.sqrt(abs(lam.real)) / (2 * math.pi) for lam in np.linalg.eigvals(np.linalg.solve(M, K)))
    actual = [p[f"derived.natural_frequency[{k}]"] for k in range(1, 6)]
    assert actual == pytest.approx(expected, rel=1e-9)

    if not reals and not integers:
        # The numbers docs/model.md §10 quotes for the reference set.
        assert K_b == pytest.approx(6.78e9, rel=1e-3)
        assert Q0 == pytest.approx(19.3, rel=2e-3)
        assert p["derived.preload_deflection"] == pytest.approx(2.01e-6, rel=2e-3)
        assert k_b == pytest.approx(1.44e7, rel=2e-3)
        assert actual == pytest.approx([97.637, 119.714, 622.83, 1999.2, 2197.0], rel=1e-4)
        assert p["drive.source"] == 1


# --- 7: invalid start values ------------------------------------------------------------------------

@pytest.mark.parametrize(
    "start_values, name, allowed",
    [
        ({"bearing.preload": -1.0}, "bearing.preload", r"allowed 0 < value ≤ 1000000"),
        ({"bearing.preload": 0.0}, "bearing.preload", r"allowed 0 < value ≤ 1000000"),
        ({"bearing.balls": 2}, "bearing.balls", r"allowed 3 ≤ integer value ≤ 200"),
        ({"drive.source": 2}, "drive.source", r"allowed 0 \(input\) or 1 \(trapezoid\)"),
        # In range on its own, inconsistent with the geometry: refused when initialisation ends.
        ({"bearing.balls": 12}, "bearing.balls", r"bearing\.ball_diameter.*bearing\.pitch_diameter.*Z·D_b < π·D_m"),
    ],
    ids=["preload-negative", "preload-zero", "balls-too-few", "source-unknown", "balls-do-not-fit"],
)
def test_invalid_start_value_is_refused_and_logged(fmu_dir, fmu_log, start_values, name, allowed):
    with pytest.raises(FMICallException) as raised:
        fmpy.simulate_fmu(str(fmu_dir), stop_time=0.01, start_values=start_values, logger=fmu_log)
    assert raised.value.status == FMI2_ERROR
    errors = [(c, m) for s, c, m in fmu_log.records if s == FMI2_ERROR]
    assert errors, f"no error was logged; log: {fmu_log.records}"
    lines = [m for _, m in errors if name in m and re.search(allowed, m)]
    assert lines, f"no error line names {name} with its allowed range /{allowed}/; errors logged: {errors}"
    assert all(c == "logStatusError" for c, _ in errors)


# --- beyond the brief: FMI features the model description advertises --------------------------------

def new_slave(fmu_dir, model_description, name, source, omega=SET_SPEED):
    md = model_description
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=str(fmu_dir), modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.setInteger([vr["drive.source"]], [source])
    slave.enterInitializationMode()
    slave.setReal([vr["omega"]], [omega])
    slave.exitInitializationMode()
    return slave, vr


def run_steps(slave, vrs, t, n, h):
    rows = []
    for k in range(n):
        slave.doStep(t + k * h, h)
        rows.append(slave.getReal(vrs))
    return np.array(rows)


@pytest.mark.parametrize("source", [0, 1], ids=["input", "trapezoid"])
def test_fmu_state_rollback(fmu_dir, model_description, source):
    """canGetAndSetFMUstate / canSerializeFMUstate: a run rolled back to a saved state (in the same
    instance, and deserialised into another) continues bit-identically, as crates/shutter-model/src/numerics/solver.rs
    ControllerState promises. (Both once failed: with drive.source = 0 the saved input line ended at
    +inf, which JSON cannot hold, so fmi2SetFMUstate refused every state; and serde_json's default
    float parser read some state values back one ulp off.)"""
    h = 1e-3
    outputs = output_names(model_description)
    slave, vr = new_slave(fmu_dir, model_description, "first", source)
    other, _ = new_slave(fmu_dir, model_description, "second", source)
    try:
        vrs = [vr[n] for n in outputs]
        run_steps(slave, vrs, 0.0, 120, h)  # through the stroke's ramp (trapezoid) into the ringing
        state = slave.getFMUstate()
        blob = slave.serializeFMUstate(state)
        first = run_steps(slave, vrs, 0.12, 50, h)
        slave.setFMUstate(state)
        again = run_steps(slave, vrs, 0.12, 50, h)
        copy = other.deSerializeFMUstate(blob)
        other.setFMUstate(copy)
        other.freeFMUstate(copy)
        elsewhere = run_steps(other, vrs, 0.12, 50, h)
        slave.freeFMUstate(state)
    finally:
        for s in (slave, other):
            s.terminate()
            s.freeInstance()
    assert np.array_equal(again, first), f"rolled back: largest difference {np.max(np.abs(again - first)):.3e}"
    assert np.array_equal(elsewhere, first), f"deserialised: largest difference {np.max(np.abs(elsewhere - first)):.3e}"


def test_direct_feedthrough_of_shaft_speed(fmu_dir, model_description):
    """shaft.speed declares a direct dependency on omega (ModelStructure; beside the continuous
    states, the knowns of Model Exchange): fmi2GetReal must show a new input at once, not only after
    the next fmi2DoStep (it once did)."""
    inputs = {o.variable.name: [d.name for d in (o.dependencies or []) if d.causality == "input"] for o in model_description.outputs}
    assert inputs["shaft.speed"] == ["omega"] and inputs["Mx"] == ["omega", "omega_dot"] and inputs["Fy"] == []
    states = {d.variable.derivative.name for d in model_description.derivatives}
    speed = next(o for o in model_description.outputs if o.variable.name == "shaft.speed")
    assert states <= {d.name for d in speed.dependencies}
    slave, vr = new_slave(fmu_dir, model_description, "feedthrough", 0)
    try:
        slave.doStep(0.0, 1e-3)
        slave.setReal([vr["omega"]], [0.25])
        speed = slave.getReal([vr["shaft.speed"]])[0]
        slave.setRealInputDerivatives([vr["omega"]], [1], [2.0])
        torque = slave.getReal([vr["Mx"]])[0]
        slave.doStep(1e-3, 1e-3)
        speed_after = slave.getReal([vr["shaft.speed"]])[0]
    finally:
        slave.terminate()
        slave.freeInstance()
    assert speed == 0.25
    # Mx = −I_p ω̇ follows the input's derivative at once too.
    assert torque == pytest.approx(-POLAR_INERTIA * 2.0, rel=1e-12)
    assert speed_after == pytest.approx(0.25 + 2.0 * 1e-3, rel=1e-12)
