"""Run the ShutterMicrovibration FMU from fmpy with a speed profile of your own.

    import sys; sys.path.insert(0, "scripts")        # or PYTHONPATH=scripts
    from shutter_fmpy import simulate_speed_profile
    run = simulate_speed_profile("target/fmu/ShutterMicrovibration.fmu",
                                 time_s=[0.0, 0.2, 3.0], omega_rad_s=[0.0, 0.75, 0.75])
    run["Mx"]                                         # −I_p ω̇ = −0.0686 N·m during the ramp

The FMU takes the shaft speed on its input `omega` (with `drive.source = 0`) and, through
fmi2SetRealInputDerivatives, its slope: the drive reaction Mx = −I_p ω̇ and the blade's tangential
load exist only while the FMU knows ω̇. Three things of fmpy 0.3.32 stand between a user's table and
that slope, and this module handles them:

1. `simulate_fmu(..., set_input_derivatives=True)` fails with "ValueError: Can only assign sequence
   of same size" for any FMU without exactly 9 continuous inputs: `Input.__init__` allocates
   `derivatives=(value_type * 9)()` (fmpy/simulation.py, line 291) and `Input.apply` copies the
   slopes into it with `derivatives[:] = d` (line 337). `fmpy_input_derivatives()` sizes the buffer
   to the inputs for the duration of a `with` block, and does nothing where fmpy is already right.
2. fmpy's `Input.interpolate` gives a communication step the slope it finds at the step's start:
   slope 0 at the table's first row ("hold first value"), and at an ordinary row the slope of the
   segment that *ends* there. Fed a plain table, the FMU gets no acceleration on the first step and
   the old slope for one step after each corner. `speed_input()` writes the table so that fmpy
   hands over the slope of the segment that starts at each row (each row twice, a repeated time
   being an event for fmpy, plus a constant row before the first and after the last).
3. fmpy matches input columns to variables by name and, for a wrong name, only prints
   "Warning: missing input" and runs at omega = 0. `check_input()` refuses such an array.

`simulate_speed_profile()` does all three around one `simulate_fmu` call and returns fmpy's
result array. With an off-grid corner (not a multiple of the output interval from the start) fmpy
cuts the communication step there, and the result has one more row at that instant.
"""

import contextlib
import math
from collections.abc import Mapping

import fmpy
import fmpy.simulation
import numpy as np

OMEGA = "omega"  # the FMU's one input: nominal shaft speed ω_nom [rad/s]
DRIVE_SOURCE = "drive.source"  # 0 = the input omega, 1 = the built-in trapezoid stroke


# --- 1. fmpy's input-derivative buffer -------------------------------------------------------------

class _AnySetter:
    """Stands for an FMU instance in `_input_buffer_is_mis_sized`: every setter attribute exists."""

    def __getattr__(self, name):
        return None


class _ProbeVariable:
    name, valueReference, type, causality, variability = "u", 0, "Float64", "input", "continuous"


class _ProbeModelDescription:
    modelVariables = [_ProbeVariable()]


def _input_buffer_is_mis_sized():
    """Whether fmpy's Input gives one continuous input a derivative buffer of another size (fmpy
    0.3.32: always 9). Asked of the Input class in place, so it also sees a patch already active."""
    signals = np.array([(0.0, 0.0), (1.0, 1.0)], dtype=[("time", np.float64), ("u", np.float64)])
    try:
        probe = fmpy.simulation.Input(_AnySetter(), _ProbeModelDescription(), signals, set_input_derivatives=True)
        (info,) = probe.continuous
        return len(info.derivatives) != len(info.vrs)
    except Exception:  # Input's internals changed: not the 0.3.32 layout this patch is for
        return False


@contextlib.contextmanager
def fmpy_input_derivatives():
    """Size fmpy's input-derivative buffer to the number of continuous inputs while the block runs.

    fmpy 0.3.32 allocates it with 9 entries (`derivatives=(value_type * 9)()`, fmpy/simulation.py
    line 291, in Input.__init__), so `simulate_fmu(..., set_input_derivatives=True)` with the FMU's
    single input fails in Input.apply (`derivatives[:] = d`, line 337) with "ValueError: Can only
    assign sequence of same size". Inside the block, each Input built by simulate_fmu gets a
    buffer of one entry per input; nothing else of fmpy changes. fmpy.simulation.Input.__init__ is
    patched only when the buffer is mis-sized (so this is a no-op once fmpy is fixed) and restored
    on leaving the block, also when it raises. The patch is process-wide while it lasts: do not run
    other fmpy simulations in other threads meanwhile.
    """
    if not _input_buffer_is_mis_sized():
        yield
        return
    original = fmpy.simulation.Input.__init__

    def init(self, *args, **kwargs):
        original(self, *args, **kwargs)
        if getattr(self, "t", None) is None:  # no input signals: no buffers
            return
        self.continuous = [
            info._replace(derivatives=(type(info.values)._type_ * len(info.vrs))())
            if len(info.derivatives) != len(info.vrs) else info
            for info in self.continuous
        ]

    fmpy.simulation.Input.__init__ = init
    try:
        yield
    finally:
        fmpy.simulation.Input.__init__ = original


# --- 2. the input table fmpy interpolates as meant -------------------------------------------------

def omega_range(model_description):
    """(min, max) of the input omega declared in the model description [rad/s]."""
    variable = _variable(model_description, OMEGA)
    low = -math.inf if variable.min is None else float(variable.min)
    high = math.inf if variable.max is None else float(variable.max)
    return low, high


def _variable(model_description, name):
    for variable in model_description.modelVariables:
        if variable.name == name:
            return variable
    raise ValueError(f"the FMU {model_description.modelName!r} has no variable {name!r}")


def validate_profile(time_s, omega_rad_s, model_description=None):
    """The profile as two float arrays, or ValueError naming the offending value.

    A profile is at least 2 rows of strictly increasing finite times [s] and finite speeds [rad/s],
    within the input's declared min/max when a model description is given. Two times so close that
    fmpy's math.isclose (relative 1e-9) takes them for one instant are refused too: fmpy would read
    them as a jump.
    """
    t = np.asarray(time_s, dtype=np.float64)
    w = np.asarray(omega_rad_s, dtype=np.float64)
    if t.ndim != 1 or w.ndim != 1:
        raise ValueError(f"time_s and omega_rad_s must be 1-D sequences, got shapes {t.shape} and {w.shape}")
    if len(t) != len(w):
        raise ValueError(f"time_s has {len(t)} values but omega_rad_s has {len(w)}: they must be the same length")
    if len(t) < 2:
        raise ValueError(f"a speed profile needs at least 2 rows (time, speed), got {len(t)}")
    ts, ws = t.tolist(), w.tolist()  # Python floats: messages read 0.2, not np.float64(0.2)
    for i, value in enumerate(ts):
        if not math.isfinite(value):
            raise ValueError(f"time_s[{i}] = {value!r} is not finite")
    for i in range(1, len(ts)):
        if not ts[i] > ts[i - 1]:
            raise ValueError(f"time_s must increase strictly: time_s[{i}] = {ts[i]!r} s follows time_s[{i - 1}] = {ts[i - 1]!r} s")
        if math.isclose(ts[i], ts[i - 1]):
            raise ValueError(f"time_s[{i - 1}] = {ts[i - 1]!r} s and time_s[{i}] = {ts[i]!r} s are one instant for fmpy (relative 1e-9)")
    low, high = omega_range(model_description) if model_description is not None else (-math.inf, math.inf)
    for i, value in enumerate(ws):
        if not math.isfinite(value):
            raise ValueError(f"omega_rad_s[{i}] = {value!r} (at t = {ts[i]!r} s) is not finite")
        if not low <= value <= high:
            raise ValueError(f"omega_rad_s[{i}] = {value!r} rad/s (at t = {ts[i]!r} s) is outside the input's range [{low:g}, {high:g}] rad/s")
    return t, w


def speed_input(time_s, omega_rad_s, model_description=None):
    """fmpy's structured input array (columns `time`, `omega`) for a piecewise-linear speed profile,
    written so that fmpy sets, at every communication point, the slope of the segment that starts
    there (see the module's note 2). Validated by `validate_profile`. Before the first row and after
    the last, the speed is held (slope 0)."""
    t, w = validate_profile(time_s, omega_rad_s, model_description)
    lead, tail = t[1] - t[0], t[-1] - t[-2]
    times = np.concatenate(([t[0] - lead], np.repeat(t, 2), [t[-1] + tail]))
    speeds = np.concatenate(([w[0]], np.repeat(w, 2), [w[-1]]))
    signals = np.empty(len(times), dtype=[("time", np.float64), (OMEGA, np.float64)])
    signals["time"], signals[OMEGA] = times, speeds
    return signals


# --- 3. the input array names the FMU's input ------------------------------------------------------

def check_input(signals, expected=(OMEGA,)):
    """Refuse an input array that fmpy would not apply to the FMU's input: not a structured array,
    or its columns after the first (fmpy takes the first for the time, whatever its name) are not
    exactly the FMU's inputs. fmpy itself prints "Warning: missing input" and runs at omega = 0."""
    names = getattr(getattr(signals, "dtype", None), "names", None)
    if not names:
        raise ValueError(f"the input must be a structured numpy array with the columns ('time', {', '.join(map(repr, expected))}), got {type(signals).__name__}")
    data = names[1:]
    missing = [n for n in expected if n not in data]
    unknown = [n for n in data if n not in expected]
    if missing or unknown:
        raise ValueError(
            f"the input array has the columns {names}: fmpy takes {names[0]!r} for the time and applies a column "
            f"only to the input of the same name; the FMU's input is {', '.join(map(repr, expected))}"
            + (f", not found among {data}" if missing else "")
            + (f"; no input is called {', '.join(map(repr, unknown))}" if unknown else "")
        )


# --- all three around one simulate_fmu ------------------------------------------------------------

def simulate_speed_profile(fmu, time_s, omega_rad_s, stop_time=None, output_interval=1e-3, start_values=None,
                           **simulate_kwargs):
    """Simulate the FMI 2.0 FMU `fmu` (a .fmu file or an extracted directory) driven by the speed
    profile (time_s [s], omega_rad_s [rad/s]), linear between its rows and held outside them.

    Sets drive.source = 0 (the input drives the shaft) on top of `start_values`, feeds the profile
    as `speed_input()` writes it with set_input_derivatives=True inside `fmpy_input_derivatives()`,
    and returns fmpy's result array (columns `time` and every output). `stop_time` defaults to the
    profile's last time; other keyword arguments go to fmpy.simulate_fmu as they are.
    """
    for reserved in ("input", "set_input_derivatives"):
        if reserved in simulate_kwargs:
            raise TypeError(f"simulate_speed_profile sets {reserved!r} itself; call fmpy.simulate_fmu for another input")
    model_description = simulate_kwargs.pop("model_description", None) or fmpy.read_model_description(str(fmu))
    if not model_description.fmiVersion.startswith("2."):
        raise ValueError(
            f"{fmu} is an FMI {model_description.fmiVersion} FMU: FMI 3.0 has no input derivatives, so the FMU "
            "would hold omega over each step; use the FMI 2.0 FMU (ShutterMicrovibration.fmu)")
    if not isinstance(start_values or {}, Mapping):
        raise TypeError(f"start_values must be a mapping of variable names to values, got {type(start_values).__name__}")
    values = dict(start_values or {})
    if values.get(DRIVE_SOURCE, 0) != 0:
        raise ValueError(f"start_values sets {DRIVE_SOURCE} = {values[DRIVE_SOURCE]!r}, but a speed profile needs {DRIVE_SOURCE} = 0 (the input)")
    values[DRIVE_SOURCE] = 0
    signals = speed_input(time_s, omega_rad_s, model_description)
    check_input(signals)
    if stop_time is None:
        stop_time = float(np.asarray(time_s, dtype=np.float64)[-1])
    with fmpy_input_derivatives():
        return fmpy.simulate_fmu(str(fmu), model_description=model_description, start_values=values, input=signals,
                                 stop_time=stop_time, output_interval=output_interval, set_input_derivatives=True,
                                 **simulate_kwargs)
