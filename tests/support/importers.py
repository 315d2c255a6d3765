"""The importer tests' checks of a run against the independent reference
(pendulum_fmu.reference): the tutorial's run, explicit Euler's convergence, and the edge of
the tutorial's pulse as the tools that read an input file need it
(pendulum_fmu.experiments.pulse_input(edge=FIRST_ROW_EDGE); fmi-sim, the FMU Compliance
Checker).

Nothing here computes an expected value from the FMU; the references are passed in or are
pendulum_fmu.reference's.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from pendulum_fmu import reference as R
from pendulum_fmu.experiments import PULSE_AMPLITUDE, PULSE_WIDTH

#: The pulse's falling edge as those tools need it: a 1 µs ramp rather than two rows at
#: 1 ms.  At a time that appears twice in the input, fmi-sim's and the Compliance Checker's
#: Co-Simulation loops take the first row (1000 N), so the pulse would last one step longer.
#: With the ramp, every sample before 1 ms - 1 µs reads 1000 N and every sample from 1 ms on
#: reads 0: the same pulse for any step of 2 µs and more.
FIRST_ROW_EDGE = 1e-6


def assert_ran(cmd: list[str], r) -> None:
    """An importer's run `r` (subprocess.CompletedProcess of `cmd`) ended with status 0; else
    the command and the ends of its output."""
    assert r.returncode == 0, (
        f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stdout[-2000:]}\n{r.stderr[-3000:]}"
    )


def repeated_rows_dropped(res):
    """`res` without a row that repeats the one before it (time and every value); a row at a
    time already written with other values fails."""
    names = res.dtype.names
    same_time = np.flatnonzero(np.diff(res["time"]) == 0) + 1
    for i in same_time:
        assert all(res[c][i] == res[c][i - 1] for c in names), (
            f"two rows at t = {res['time'][i]} with different values"
        )
    return np.delete(res, same_time)


def on_grid(res, start, stop, h):
    """The run's rows are the grid start + k h up to stop."""
    n = int(round((stop - start) / h))
    assert res["time"].size == n + 1, f"{res['time'].size} rows, expected {n + 1}"
    assert np.allclose(res["time"], start + np.arange(n + 1) * h, rtol=0, atol=1e-12)


def tutorial_error(res, ref: np.ndarray) -> float:
    """max |dx|, |dtheta| of a run (columns by name) against reference states
    (x, v, theta, omega) on the same grid."""
    return max(
        float(np.abs(res["x"] - ref[:, 0]).max()), float(np.abs(res["theta"] - ref[:, 2]).max())
    )


def tutorial_run_error(res) -> float:
    """tutorial_error of a run of the tutorial's experiment (columns time, x, theta) against
    the reference; the run must also show the tutorial's result: the cart ends between 7
    and 8.5 m and the pendulum has turned over more than eight times."""
    x, theta = res["x"][-1], res["theta"][-1]
    assert 7.0 < x < 8.5 and abs(theta - np.pi) > 2 * np.pi * 8, (x, theta)
    return tutorial_error(res, R.tutorial(res["time"]))


def cs_tutorial_error(res, secs: float, figures, tool: str) -> float:
    """tutorial_run_error of `tool`'s Co-Simulation run of the tutorial (10 s at 1 ms, which
    took `secs`), written with its time into the figures (the `figures` fixture)."""
    err = tutorial_run_error(res)
    figures(f"{tool} CS tutorial vs scipy reference: max |dx|, |dtheta|", err)
    figures(f"time: {tool} CS tutorial (10 s at 1 ms)", f"{secs:.2f} s")
    return err


def first_row_errors(res) -> tuple[float, float]:
    """The errors (tutorial_error) of a run given the pulse as two rows at 1 ms, against
    the reference of a 2 ms pulse (what a tool that takes the first row runs) and against
    the tutorial's 1 ms pulse."""
    t = res["time"]
    width = 2 * PULSE_WIDTH
    segments = ((0.0, width, PULSE_AMPLITUDE), (width, float(np.max(t)), 0.0))
    two_ms = R.simulate((0.0, 0.0, np.pi, 0.0), segments, t)
    return tutorial_error(res, two_ms), tutorial_error(res, R.tutorial(t))


def euler_against_reference(
    coarse, fine, reference: Callable[[np.ndarray], np.ndarray] = R.tutorial
) -> tuple[bool, str, float]:
    """Is the error that of a first-order method?  coarse and fine: runs (columns by name)
    at steps h and h/2 on the same interval; reference(t) gives the reference states.
    First order: the errors e_h and e_h2 have the ratio 1.8 to 2.2, and the Richardson
    extrapolation 2 y(h/2) - y(h) removes the leading term (at least 10 times below e_h2).
    Returns (ok, a line with the figures, e_h2)."""
    fine = fine[::2]
    assert np.allclose(fine["time"], coarse["time"], rtol=0, atol=1e-12), "the two grids differ"
    ref = reference(coarse["time"])
    e_h, e_h2 = tutorial_error(coarse, ref), tutorial_error(fine, ref)
    e_rich = tutorial_error({k: 2 * fine[k] - coarse[k] for k in ("x", "theta")}, ref)
    ratio = e_h / e_h2
    ok = 1.8 <= ratio <= 2.2 and e_rich < e_h2 / 10
    text = (
        f"error {e_h:.3e} at h, {e_h2:.3e} at h/2 (ratio {ratio:.3f}), "
        f"{e_rich:.3e} after Richardson extrapolation"
    )
    return ok, text, e_h2
