"""The FMI 3.0 FMUs (`package --fmi 2,3`): fmpy and the FMI 3.0 schema accept them, they give the FMI
2.0 FMUs' outputs at every output point, and the chain runs on them through fmpy."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.validation import validate_fmu

from conftest import REPO, _run

sys.path.insert(0, str(REPO / "scripts"))
import chain  # noqa: E402

MODELS = ("ShutterMicrovibration", "TelescopePointing")


@pytest.fixture(scope="module")
def both(cli, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("fmi3")
    _run([cli, "package", "--chain", "--fmi", "2,3", "--out", out], "shutter-fmu package --fmi 2,3")
    return out


@pytest.mark.parametrize("model", MODELS)
def test_fmpy_validates_the_fmi3_fmu(both, model):
    path = both / f"{model}-fmi3.fmu"
    assert validate_fmu(str(path)) == []
    md = fmpy.read_model_description(str(path))
    assert md.fmiVersion == "3.0"
    assert md.guid == fmpy.read_model_description(str(both / f"{model}.fmu")).guid, "the token is the FMI 2.0 GUID"
    with zipfile.ZipFile(path) as z:
        assert f"binaries/x86_64-linux/{model}.so" in z.namelist()


@pytest.mark.parametrize("model", MODELS)
def test_the_fmi3_schema_accepts_the_model_description(both, model, tmp_path):
    xmllint = shutil.which("xmllint")
    assert xmllint, "xmllint not found: install libxml2-utils (CI does)"
    xsd = Path(fmpy.__file__).parent / "schema" / "fmi3" / "fmi3ModelDescription.xsd"
    with zipfile.ZipFile(both / f"{model}-fmi3.fmu") as z:
        (tmp_path / "modelDescription.xml").write_bytes(z.read("modelDescription.xml"))
    proc = subprocess.run([xmllint, "--noout", "--schema", str(xsd), str(tmp_path / "modelDescription.xml")],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_choices_are_enumerations_set_as_int64(both):
    md = fmpy.read_model_description(str(both / "ShutterMicrovibration-fmi3.fmu"))
    method = next(v for v in md.modelVariables if v.name == "solver.method")
    assert method.type == "Enumeration"
    assert [i.name for i in method.declaredType.items] == ["adaptive", "rk4", "rosenbrock", "automatic"]
    time = [v for v in md.modelVariables if v.causality == "independent"]
    assert [(v.name, v.type) for v in time] == [("time", "Float64")]


# Each case runs both versions with the same inputs and start values: the same binary and layer
# answer both, so the outputs must agree to 1e-12 of each channel's peak (they are in fact equal).
CASES = {
    "stroke, default solver": dict(stop_time=0.45, output_interval=1e-3),
    "stroke, rk4 chosen by its enumeration": dict(stop_time=0.3, output_interval=5e-4,
                                                  start_values={"solver.method": 1, "solver.max_step": 1e-4}),
    "speed from the input": dict(stop_time=0.2, output_interval=1e-3, start_values={"drive.source": 0},
                                 input=np.array([(0.0, 0.0), (0.2, 1.5)], dtype=[("time", float), ("omega", float)])),
}


@pytest.mark.parametrize("case", CASES)
def test_fmi3_outputs_equal_fmi2_outputs_at_every_point(both, case):
    options = CASES[case]
    r2 = fmpy.simulate_fmu(str(both / "ShutterMicrovibration.fmu"), **options)
    r3 = fmpy.simulate_fmu(str(both / "ShutterMicrovibration-fmi3.fmu"), **options)
    assert r2.dtype.names == r3.dtype.names
    assert len(r2) == len(r3) > 100
    for name in r2.dtype.names:
        peak = max(np.max(np.abs(r2[name])), 1e-300)
        assert np.max(np.abs(r2[name] - r3[name])) <= 1e-12 * peak, name


def test_the_chain_runs_on_the_fmi3_fmus_through_fmpy(both):
    step, stop = 1e-4, 0.3
    parameters = {"shutter": {"blade.mass": 2.0, "solver.method": 1}}
    v2 = chain.run_fmpy(str(both / "ShutterMicrovibration.fmu"), str(both / "TelescopePointing.fmu"), step, stop, parameters)
    v3 = chain.run_fmpy(str(both / "ShutterMicrovibration-fmi3.fmu"), str(both / "TelescopePointing-fmi3.fmu"), step, stop,
                        parameters)
    assert v2.shape == v3.shape == (3001, 15)
    np.testing.assert_allclose(v3, v2, rtol=1e-12, atol=0)
    assert np.max(np.abs(v3[:, 1:7])) > 0.1, "the loads reach the pointing model"


LOADS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")


@pytest.mark.parametrize("version", ("fmi2", "fmi3"))
def test_step_means_integrate_the_loads_over_each_step(both, version):
    """`Fx_mean … Mz_mean` at 2 ms steps, against Simpson's rule on the loads read every 10 µs from the
    FMI 2.0 FMU: over the ring after the start impact (0.12–0.2 s, past the stroke's corners, where
    the loads do not jump), the mean of each step is the loads' integral over it divided by it."""
    name = "ShutterMicrovibration" + ("-fmi3" if version == "fmi3" else "")
    coarse, fine, start, stop = 2e-3, 1e-5, 0.12, 0.2
    means = fmpy.simulate_fmu(str(both / f"{name}.fmu"), stop_time=stop, output_interval=coarse,
                              output=[f"{load}_mean" for load in LOADS] + list(LOADS))
    points = fmpy.simulate_fmu(str(both / "ShutterMicrovibration.fmu"), stop_time=stop, output_interval=fine,
                               output=list(LOADS))
    per_step = int(round(coarse / fine))
    simpson = np.ones(per_step + 1)
    simpson[1:-1:2], simpson[2:-1:2] = 4.0, 2.0
    first = int(round(start / coarse))
    for load in LOADS:
        x = points[load]
        peak = np.max(np.abs(x))
        for k in range(first, int(round(stop / coarse))):
            window = x[k * per_step:(k + 1) * per_step + 1]
            expected = np.dot(simpson, window) * fine / 3 / coarse
            # The row at the step's end holds the mean over the step.
            got = means[f"{load}_mean"][k + 1]
            assert abs(got - expected) <= 1e-7 * peak, f"{version} {load}_mean over step {k}: {got} against {expected}"
    # Before the first step the means read the loads themselves.
    for load in LOADS:
        assert means[f"{load}_mean"][0] == means[load][0]
    assert np.max(np.abs(means["Fz_mean"][first:])) > 1.0, "the rocking ring is there to average"
