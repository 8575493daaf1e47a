"""The shutter → telescope-pointing chain through real co-simulation engines (issue 4).

The engines couple with a one-step lag (the shutter's loads at t drive the pointing model over
[t, t + h], held constant), so they differ from the library reference (`shutter-fmu chain`, loads as
fine straight lines) by O(h): shrinking the communication step must shrink the difference.
"""

import importlib.util
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from conftest import REPO, _run, load_script

SCHEMA = Path(importlib.util.find_spec("fmpy").origin).parent / "ssp" / "schema" / "SystemStructureDescription.xsd"


@pytest.fixture(scope="session")
def chain_dir(cli, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("chain")
    _run([cli, "package", "--chain", "--out", out], "shutter-fmu package --chain")
    for name in ("ShutterMicrovibration.fmu", "TelescopePointing.fmu", "ShutterPointing.ssp", "OspSystemStructure.xml"):
        assert (out / name).is_file(), f"package --chain did not write {name}"
    return out


@pytest.fixture(scope="session")
def reference(cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("reference") / "chain.csv"
    _run([cli, "chain", "--dt", "2.5e-4", "--inner-dt", "1e-5", "--out", out], "shutter-fmu chain")
    return np.genfromtxt(out, delimiter=",", names=True)


def deviation(rows, reference, step):
    """Largest LOS difference from the reference on the engine's grid, relative to the LOS peak."""
    every = int(round(step / 2.5e-4))
    ref = np.column_stack([reference["losx"], reference["losy"]])[::every]
    n = min(len(ref), len(rows))
    diff = np.abs(rows[:n, 7:9] - ref[:n]).max()
    return diff / np.abs(ref).max()


def test_ssd_validates_against_the_ssp_schema(chain_dir, tmp_path):
    assert SCHEMA.is_file(), f"fmpy ships no SSD schema at {SCHEMA}"
    with zipfile.ZipFile(chain_dir / "ShutterPointing.ssp") as z:
        names = set(z.namelist())
        # The default SSD, its variant with system connectors (tests/python/test_ssp_nesting.py), the
        # FMUs and their parameter sets.
        assert names == {"SystemStructure.ssd", "Subsystem.ssd", "resources/ShutterMicrovibration.fmu",
                         "resources/TelescopePointing.fmu", "resources/shutter.ssv", "resources/pointing.ssv"}
        z.extractall(tmp_path, members=["SystemStructure.ssd", "resources/shutter.ssv", "resources/pointing.ssv"])
    proc = subprocess.run(["xmllint", "--noout", "--schema", str(SCHEMA), str(tmp_path / "SystemStructure.ssd")],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    # The parameter sets, against the SSP 1.0 parameter-values schema.
    ssv_schema = SCHEMA.parent / "SystemStructureParameterValues.xsd"
    for ssv in ("shutter.ssv", "pointing.ssv"):
        proc = subprocess.run(["xmllint", "--noout", "--schema", str(ssv_schema), str(tmp_path / "resources" / ssv)],
                              capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr


def test_libcosim_runs_the_parameter_set_the_system_carries(cli, chain_dir, tmp_path):
    """`package --chain --set blade.mass=2`: libcosim reads the value from the SSP's parameter set (and
    the OSP file's initial values) and runs what fmpy runs with the value set by hand; the jitter
    changes as the library's chain predicts."""
    heavy = tmp_path / "heavy"
    _run([cli, "package", "--chain", "--host-only", "--out", heavy, "--set", "blade.mass=2"], "package --chain --set")
    chain = load_script("chain")
    step, stop = 1e-3, 2.42
    ssp = chain.run_ssp(str(heavy), step, stop)
    osp = chain.run_osp(str(heavy), step, stop)
    loop = chain.run_fmpy(*chain.fmus(str(heavy)), step, stop, parameters={"shutter": {"blade.mass": 2.0}})
    # The same Jacobi scheme in both engines: agreement to 1e-5 (test above), here on the jitter.
    for engine in (ssp, osp):
        assert np.allclose(engine[-1, 9:11], loop[-1, 9:11], rtol=1e-5, atol=0), (engine[-1, 9:11], loop[-1, 9:11])
    default = chain.run_ssp(str(chain_dir), step, stop)
    assert not np.allclose(default[-1, 9:11], ssp[-1, 9:11], rtol=0.1), "the parameter set changed nothing"
    # The library's chain (10 µs coupling) with and without the heavier blade predicts the change;
    # the 1 ms lag of the engines moves each jitter by ~0.1–0.5 %, the ratio by less.
    native = {}
    for mass in (1, 2):
        out = tmp_path / f"native{mass}.csv"
        _run([cli, "chain", "--set", f"blade.mass={mass}", "--out", out], "shutter-fmu chain")
        native[mass] = np.genfromtxt(out, delimiter=",", names=True)[-1]
    for k, column in ((9, "jitterrms_x"), (10, "jitterrms_y")):
        predicted = native[2][column] / native[1][column]
        measured = ssp[-1, k] / default[-1, k]
        print(f"{column}: libcosim ratio {measured:.6f}, library {predicted:.6f}")
        assert abs(measured / predicted - 1) < 5e-3, (column, measured, predicted)


def test_engines_agree_with_the_reference_within_the_coupling_lag(chain_dir, reference):
    chain = load_script("chain")
    stop = 0.5  # the start impact and its ring-down: where the lag matters most
    errors = {}
    for step in (2e-3, 1e-3, 5e-4):
        ssp = chain.run_ssp(str(chain_dir), step, stop)
        # The OSP file fixes its step (the FMUs' default 1 ms); the SSP run takes it as an argument.
        osp = chain.run_osp(str(chain_dir), step, stop) if step == 1e-3 else ssp
        loop = chain.run_fmpy(*chain.fmus(str(chain_dir)), step, stop)
        # The three engines run the same Jacobi scheme. libcosim counts time in integer nanoseconds,
        # so its communication points differ from k·h by ulps, and the shutter's adaptive solver
        # answers such differences at its tolerance (1e-9 on states): agreement to 1e-5 of each
        # channel's peak. (libcosim's last-value observer has no values before the first step.)
        for engine in (ssp, osp):
            peak = np.abs(loop[1:, 1:13]).max(axis=0)
            worst = (np.abs(engine[1:, 1:13] - loop[1:, 1:13]).max(axis=0) / np.where(peak > 0, peak, 1.0)).max()
            assert worst < 1e-5, worst
        errors[step] = deviation(loop, reference, step)
    # A one-step lag: the difference shrinks with the step, roughly in proportion.
    assert errors[2e-3] > errors[1e-3] > errors[5e-4], errors
    assert errors[1e-3] / errors[5e-4] > 1.5, errors
    assert errors[5e-4] < 0.1, errors


def test_chain_script_runs_and_writes_its_results(chain_dir, tmp_path):
    out = tmp_path / "out"
    proc = subprocess.run([str(REPO / ".venv" / "bin" / "python"), str(REPO / "scripts" / "chain.py"), "--dir", str(chain_dir),
                           "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    for name in ("chain_libcosim-ssp.csv", "chain_libcosim-osp.csv", "chain_fmpy.csv", "chain.png"):
        assert (out / name).stat().st_size > 0, name
    assert "R_EE80" in proc.stdout and "budget" in proc.stdout
    assert (out / "chain.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_pointing_fmu_is_valid(chain_dir, tmp_path):
    from fmpy.validation import validate_fmu

    fmu = chain_dir / "TelescopePointing.fmu"
    assert validate_fmu(str(fmu)) == []
    with zipfile.ZipFile(fmu) as z:
        z.extract("modelDescription.xml", tmp_path)
        assert "binaries/linux64/TelescopePointing.so" in z.namelist()
        assert "documentation/index.html" in z.namelist()
    schema = SCHEMA.parent.parent.parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"
    proc = subprocess.run(["xmllint", "--noout", "--schema", str(schema), str(tmp_path / "modelDescription.xml")],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def pointing_slave(chain_dir, name="pointing"):
    import fmpy
    from fmpy.fmi2 import FMU2Slave

    path = str(chain_dir / "TelescopePointing.fmu")
    md = fmpy.read_model_description(path)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(path), modelIdentifier="TelescopePointing", instanceName=name)
    return slave, {v.name: v.valueReference for v in md.modelVariables}


def test_pointing_fmu_states_restore_bit_identically(chain_dir):
    slave, vr = pointing_slave(chain_dir)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    outputs = [vr[n] for n in ("los.x", "los.y", "jitter.rms_x", "psf.ree80")]

    def run(t0, steps):
        rows = []
        for k in range(steps):
            t = t0 + k * 1e-3
            slave.setReal([vr["My"], vr["Fz"]], [np.sin(2 * np.pi * 120 * t), 3.0])
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=1e-3)
            rows.append(slave.getReal(outputs))
        return rows

    run(0.0, 50)
    state = slave.getFMUstate()
    first = run(0.05, 40)
    slave.setFMUstate(state)
    again = run(0.05, 40)
    assert first == again  # bit-identical, not approximately
    serialized = slave.serializeFMUstate(state)
    other, _ = pointing_slave(chain_dir, "pointing-copy")
    other.instantiate()
    restored = other.deSerializeFMUstate(serialized)
    other.setFMUstate(restored)
    # Both back at t = 0.05 s from the same bytes: one more identical step gives identical outputs.
    slave.setFMUstate(state)
    for s in (slave, other):
        s.setReal([vr["My"]], [0.5])
        s.doStep(currentCommunicationPoint=0.05, communicationStepSize=1e-3)
    assert other.getReal(outputs) == slave.getReal(outputs)
    for s in (slave, other):
        s.terminate()
        s.freeInstance()


def test_pointing_fmu_rejects_a_bad_parameter(chain_dir):
    from fmpy.fmi1 import FMICallException

    slave, vr = pointing_slave(chain_dir, "pointing-bad")
    slave.instantiate(loggingOn=False)
    slave.setupExperiment(startTime=0.0)
    with pytest.raises(FMICallException):
        slave.setReal([vr["mode[2].damping_ratio"]], [1.5])
    slave.freeInstance()
