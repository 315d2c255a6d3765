"""The explicit pair against the L-stable Rosenbrock on stiff settings: wall time and
accuracy (against scipy's Radau at rtol 1e-11) of a 2 s run from x=0, v=1, theta=2.5,
omega=0.5 with 10 ms and 0.5 s communication steps, through fmpy's FMU2Slave.  Prints a
table; asserts nothing.
"""

from __future__ import annotations

import time
from dataclasses import asdict

import numpy as np
from fmpy.fmi1 import FMICallException

from pendulum_fmu import argtypes, paths
from pendulum_fmu import reference as ref
from pendulum_fmu.experiments import free_motion
from pendulum_fmu.fmu import Model


def configure(ap):
    ap.add_argument(
        "--repeat",
        type=argtypes.count(1, 100),
        default=3,
        help="best of N runs, 1 to 100 (default 3)",
    )


def _best_run(repeat, model, y0, h, t_end, params, solver):
    """The best wall time of `repeat` runs, and the last run's result."""
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        got = free_motion(model, y0, h, t_end, params, solver)
        best = min(best, time.perf_counter() - start)
    return best, got


def command(a) -> int:
    argtypes.require(paths.pendulum_fmu())
    model = Model(paths.pendulum_fmu())
    solvers = {int(i.value): i.name for i in model.vars["solver"].declaredType.items}
    y0, t_end = (0.0, 1.0, 2.5, 0.5), 2.0
    print("| b [N.s/m] | comm step | solver | wall time [ms] | max error |")
    print("|---:|---:|---|---:|---:|")
    try:
        for b in (10.0, 1e3, 1e4, 1e5):
            p = ref.DEFAULT.with_(b=b)
            for h in (0.01, 0.5):
                n = int(round(t_end / h))
                expect = ref.radau(y0, t_end, p, t_eval=h * np.arange(1, n + 1))
                for solver in (1, 3):
                    row = f"| {b:g} | {h * 1000:g} ms | {solvers[solver]} |"
                    try:
                        best, got = _best_run(a.repeat, model, y0, h, t_end, asdict(p), solver)
                    except FMICallException:
                        # The step budget refuses the step (the FMU logs why).
                        print(f"{row} fmi2Discard | |")
                        continue
                    err = np.max(np.abs(got - expect))
                    print(f"{row} {best * 1000:.1f} | {err:.1e} |")
    finally:
        model.cleanup()
    return 0
