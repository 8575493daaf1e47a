"""fmpy's CVODE on an FMU's Model Exchange interface, with and without the FMU's directional
derivatives as CVODE's Jacobian.

fmpy's CVODE (BDF, dense linear solver) forms its Jacobian by difference quotients of
fmi2GetDerivatives. With `--jacobian`, this script hands CVODE a Jacobian function instead, built
column by column from fmi2GetDirectionalDerivative (the derivatives with respect to each state),
which is what an implicit host solver does with an FMU that provides them. Both runs are otherwise
fmpy's own `simulate_fmu(..., fmi_type="ModelExchange")`.

    .venv/bin/python scripts/bench_model_exchange.py target/fmu/ShutterMicrovibration.fmu

prints, for each way, the fastest of `--repeats` runs, CVODE's steps, its right-hand sides (the
solver's and those of its difference Jacobians) and its Jacobians, and the largest load difference
between the two ways over the peak load.
"""

import argparse
import ctypes
import sys
import time

import fmpy
import fmpy.sundials as sundials
import numpy as np
from fmpy.sundials.libraries import sundials_cvode, sundials_sunmatrixdense

LOADS = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]

# CVLsJacFn(t, y, fy, Jac, user_data, tmp1, tmp2, tmp3), with y an N_Vector as fmpy types it.
_CVLsJacFn = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_double, sundials.N_Vector, ctypes.c_void_p, ctypes.c_void_p,
                              ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p)
_set_jacobian = sundials_cvode.CVodeSetJacFn
_set_jacobian.argtypes = [ctypes.c_void_p, _CVLsJacFn]
_set_jacobian.restype = ctypes.c_int
_matrix_data = sundials_sunmatrixdense.SUNDenseMatrix_Data
_matrix_data.argtypes = [ctypes.c_void_p]
_matrix_data.restype = ctypes.POINTER(ctypes.c_double)


def _counter(name):
    function = getattr(sundials_cvode, name)
    function.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_long)]
    function.restype = ctypes.c_int
    return function


_COUNTERS = {key: _counter(name) for key, name in [
    ("steps", "CVodeGetNumSteps"),
    ("rhs", "CVodeGetNumRhsEvals"),
    ("rhs_for_jacobians", "CVodeGetNumLinRhsEvals"),
    ("jacobians", "CVodeGetNumJacEvals"),
]}


def run(path, jacobian, relative_tolerance=1e-7, stop_time=None):
    """One Model Exchange run of fmpy with CVODE; with `jacobian`, CVODE's Jacobian comes from
    fmi2GetDirectionalDerivative. Returns (result, seconds, CVODE's counters)."""
    md = fmpy.read_model_description(path)
    states = [d.variable.derivative.valueReference for d in md.derivatives]
    derivatives = [d.variable.valueReference for d in md.derivatives]
    n = len(states)
    solvers = []
    original_init = sundials.CVodeSolver.__init__

    def init(self, *args, **kwargs):
        original_init(self, *args, **kwargs)
        solvers.append(self)
        if not jacobian:
            return
        fmu = self.set_time.__self__

        def jac(t, y, fy, matrix, user_data, tmp1, tmp2, tmp3):
            try:
                fmu.setTime(t)
                self.set_x(sundials.NV_DATA_S(y), n)
                data = _matrix_data(matrix)
                for j, known in enumerate(states):
                    column = fmu.getDirectionalDerivative(derivatives, [known], [1.0])
                    for i in range(n):
                        data[j * n + i] = column[i]  # column-major
                return 0
            except Exception as e:  # a failure must reach CVODE as one, not as a zero matrix
                print(f"Jacobian: {e}", file=sys.stderr)
                return -1

        self.jac_ = _CVLsJacFn(jac)  # kept alive with the solver
        if _set_jacobian(self.cvode_mem, self.jac_) != 0:
            raise RuntimeError("CVodeSetJacFn failed")

    sundials.CVodeSolver.__init__ = init
    try:
        started = time.perf_counter()
        result = fmpy.simulate_fmu(path, fmi_type="ModelExchange", relative_tolerance=relative_tolerance,
                                   output=LOADS, output_interval=1e-3, stop_time=stop_time)
        seconds = time.perf_counter() - started
    finally:
        sundials.CVodeSolver.__init__ = original_init
    counters = {}
    for key, function in _COUNTERS.items():
        value = ctypes.c_long(0)
        function(solvers[-1].cvode_mem, ctypes.byref(value))
        counters[key] = value.value
    return result, seconds, counters


def largest_difference_of_peak(a, b):
    peak = max(np.abs(a[c]).max() for c in LOADS)
    return max(np.abs(a[c] - b[c]).max() for c in LOADS) / peak


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("fmu")
    parser.add_argument("--rtol", type=float, default=1e-7)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    runs = {}
    for jacobian in (False, True):
        best = None
        for _ in range(args.repeats):
            result, seconds, counters = run(args.fmu, jacobian, args.rtol)
            if best is None or seconds < best[1]:
                best = (result, seconds, counters)
        runs[jacobian] = best
    print("| CVODE's Jacobian | seconds (fastest of %d) | steps | right-hand sides | of them for Jacobians | Jacobians |" % args.repeats)
    print("|---|---|---|---|---|---|")
    for jacobian, label in ((False, "difference quotients (fmpy)"), (True, "fmi2GetDirectionalDerivative")):
        _, seconds, c = runs[jacobian]
        print(f"| {label} | {seconds:.3f} | {c['steps']} | {c['rhs'] + c['rhs_for_jacobians']} | {c['rhs_for_jacobians']} | {c['jacobians']} |")
    ratio = runs[True][1] / runs[False][1]
    print(f"time with directional derivatives / without: {ratio:.2f}; "
          f"largest load difference between the two: {largest_difference_of_peak(runs[True][0], runs[False][0]):.1e} of the peak")
    return 0


if __name__ == "__main__":
    sys.exit(main())
