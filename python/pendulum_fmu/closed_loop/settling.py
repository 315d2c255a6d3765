"""The settling figures of a closed-loop run (the metric the command prints)."""

from __future__ import annotations

import math

import numpy as np

from pendulum_fmu.experiments import R_STEP, R_STEP_TIME
from pendulum_fmu.master import Result


def settling(res: Result, band=0.02, r_step_time=R_STEP_TIME):
    """2 % settling time of x after the r step (the last time |x - 0.2| > 2 % of 0.2, minus
    the step time), overshoot in %, final x, max |phi| after t = 4 s."""
    after = res.t >= r_step_time
    out_of_band = after & (np.abs(res.x - R_STEP) > band * R_STEP)
    t_last = res.t[out_of_band].max() if out_of_band.any() else r_step_time
    late = res.t >= 4.0
    return {
        "settling_time": float(t_last - r_step_time),
        "overshoot_pct": float(100 * (res.x[after].max() - R_STEP) / R_STEP),
        "x_final": float(res.x[-1]),
        "max_abs_phi_after_4s": float(np.abs(res.phi[late]).max()) if late.any() else math.nan,
        "max_abs_x_error_after_4s": float(np.abs(res.x[late] - R_STEP).max())
        if late.any()
        else math.nan,
    }
