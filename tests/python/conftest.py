"""Shared fixtures of the FMU tests: the FMU is built and packaged once per session.

Run with `scripts/venv.sh && .venv/bin/python -m pytest tests/python -q`.
"""

import ctypes
import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

import fmpy
import fmpy.fmi2
import fmpy.logging
import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "scripts"))
import shutter_fmpy  # noqa: E402  (scripts/shutter_fmpy.py, the fmpy work-arounds users import too)

MODEL_IDENTIFIER = "ShutterMicrovibration"


def _target_dir() -> Path:
    target = os.environ.get("CARGO_TARGET_DIR")
    return Path(target) if target else REPO / "target"


def load_script(name):
    """scripts/<name>.py as a module, so a test calls the functions a user's command runs."""
    spec = importlib.util.spec_from_file_location(name, REPO / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _run(cmd, what):
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.fail(
            f"{what} failed (exit {proc.returncode}): {' '.join(map(str, cmd))}\n"
            f"--- stdout ---\n{proc.stdout[-4000:]}\n--- stderr ---\n{proc.stderr[-4000:]}",
            pytrace=False,
        )
    return proc


@pytest.fixture(scope="session")
def cli() -> Path:
    """The release `shutter-fmu` binary, built (with the FMU library) once per session."""
    if shutil.which("cargo") is None:
        pytest.fail("cargo is not on PATH: the FMU tests build the FMU themselves", pytrace=False)
    _run(["cargo", "build", "--release", "--locked", "--workspace"], "cargo build")
    exe = _target_dir() / "release" / "shutter-fmu"
    assert exe.is_file(), f"{exe} missing after cargo build"
    return exe


@pytest.fixture(scope="session")
def fmu(cli, tmp_path_factory) -> Path:
    """target/release/shutter-fmu package --out <session tmp dir>: the .fmu under test."""
    out = tmp_path_factory.mktemp("fmu")
    _run([cli, "package", "--out", out], "shutter-fmu package")
    path = out / f"{MODEL_IDENTIFIER}.fmu"
    assert path.is_file(), f"package did not write {path}"
    return path


@pytest.fixture(scope="session")
def fmu_dir(fmu) -> Path:
    """The FMU extracted once. simulate_fmu() on a directory does not leave a temporary copy behind
    when it raises (fmpy 0.3.32 does not clean up on exceptions)."""
    return Path(fmpy.extract(str(fmu)))


@pytest.fixture(scope="session")
def model_description(fmu):
    return fmpy.read_model_description(str(fmu))


# --- fmpy 0.3.32 work-arounds ----------------------------------------------------------------------

@pytest.fixture
def fmpy_input_derivatives():
    """simulate_fmu(..., set_input_derivatives=True) working with our single input during the test:
    fmpy 0.3.32 sizes the input-derivative buffer for 9 inputs (scripts/shutter_fmpy.py says where),
    and shutter_fmpy.fmpy_input_derivatives() sizes it to the inputs while it is active. Per test,
    so that tests of fmpy's own behaviour (test_fmpy_quickstart.py) see it unpatched."""
    with shutter_fmpy.fmpy_input_derivatives():
        yield


# fmpy routes every FMU log message through one native proxy (fmpy/logging, `static fmi2CallbackLogger
# s_logger`): simulate_fmu(logger=f) makes f's ctypes thunk the process-wide logger, and once that
# thunk is garbage-collected (right after simulate_fmu returns or raises) the next FMU message logged
# through fmpy's default callbacks calls freed memory and crashes the interpreter. Re-register a
# thunk of fmpy's own printLogMessage that lives for the whole session after every custom logger.
_DEFAULT_THUNK = fmpy.fmi2.fmi2CallbackLoggerTYPE(fmpy.fmi2.printLogMessage)
_DEFAULT_CALLBACKS = fmpy.fmi2.fmi2CallbackFunctions()


def restore_fmpy_logger():
    # addLoggerProxy replaces .logger by the proxy and ignores a struct that already holds it, so
    # hand it the Python thunk again every time.
    _DEFAULT_CALLBACKS.logger = _DEFAULT_THUNK
    fmpy.logging.addLoggerProxy(ctypes.byref(_DEFAULT_CALLBACKS))


@pytest.fixture
def fmu_log():
    """A logger callback for simulate_fmu that records (status, category, message) of every FMU log
    call; fmpy's default logger is restored afterwards."""
    records = []

    def logger(_env, _instance, status, category, message):
        records.append((status, (category or b"").decode("utf-8", "replace"), (message or b"").decode("utf-8", "replace")))

    logger.records = records
    try:
        yield logger
    finally:
        restore_fmpy_logger()
