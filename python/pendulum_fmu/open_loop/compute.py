"""The open-loop run, its CSV and its summary (no plotting, no command line)."""

from __future__ import annotations

import math

import numpy as np

from pendulum_fmu import experiments
from pendulum_fmu.experiments import INTERVAL, PULSE_WIDTH, applied_force, pulse_input


def simulate(fmu, relative_tolerance=None, params=None, logger=None):
    """The tutorial's run through fmpy.simulate_fmu: the FMU's inputs and outputs.
    params: start values of the FMU's parameters ({name: value}, already checked); logger:
    the FMU's logger (experiments.FmuLog; None: fmpy's, which prints)."""
    return experiments.simulate(
        fmu,
        relative_tolerance=relative_tolerance,
        input=pulse_input(),
        start_values=params,
        logger=logger,
    )


def write_csv(path, res):
    """time, then the recorded variables; F at t is the force applied on [t, t + 1 ms)."""
    t = res["time"]
    columns = ["time", *res.dtype.names[1:]]
    data = np.column_stack([t] + [applied_force(t) if c == "F" else res[c] for c in columns[1:]])
    np.savetxt(path, data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")


def revolutions(res) -> np.ndarray:
    """(theta - theta(0)) / 2 pi: the turns of the pendulum since the start."""
    return (res["theta"] - res["theta"][0]) / (2 * math.pi)


def summary(res):
    t, x, th = res["time"], res["x"], res["theta"]
    i = int(np.argmin(np.abs(t - PULSE_WIDTH)))
    revs = revolutions(res)[-1]
    full = int(np.floor(abs(revs)))
    return "\n".join(
        [
            f"samples: {t.size} (t = {t[0]:g} .. {t[-1]:g} s, every {INTERVAL * 1e3:g} ms)",
            f"just after the pulse (t = {t[i] * 1e3:g} ms): xd = {res['v'][i]:.4f} m/s, "
            f"thd = {res['omega'][i]:.4f} rad/s",
            f"final cart position x({t[-1]:g} s) = {x[-1]:.4f} m",
            f"pendulum revolutions: {revs:.3f} ({full} full turns, theta = {th[-1]:.4f} rad)",
        ]
    )
