"""The container master: ClosedLoopContainer.fmu (pendulum_fmu.closed_loop.container_build)
simulated with fmpy.simulate_fmu."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np

from pendulum_fmu.closed_loop.container_build import build_container
from pendulum_fmu.closed_loop.experiment import Experiment
from pendulum_fmu.experiments import R_STEP, R_STEP_TIME, step_input
from pendulum_fmu.master import Result


def _part_that_ran(recorder):
    """(t, x, phi, F) of the steps fmpy's recorder kept before the step that failed (empty
    arrays when none did): the CSV of the part that ran, as --help promises."""
    if recorder is None or not recorder.rows:
        empty = np.array([])
        return empty, empty, empty, empty
    names = [c[0] for c in recorder.cols]
    data = np.array([tuple(r) for r in recorder.rows], dtype=float)
    return tuple(data[:, names.index(n)] for n in ("time", "x", "phi", "F"))


def run_container(exp: Experiment, fmu=None) -> Result:
    """Simulate the container FMU with fmpy.simulate_fmu (output interval h).  A failing
    inner step makes fmpy raise (FMICallException); it is returned as status "error" or
    "discard" with fmpy's message."""
    import fmpy
    from fmpy.fmi1 import FMICallException

    own = fmu is None
    if own:
        tmp = Path(tempfile.mkdtemp(prefix="closed_loop_container_"))
        fmu = build_container(tmp / "ClosedLoopContainer.fmu", exp)
    reached, kept = [0.0], []

    def step_finished(time, recorder):
        reached[0] = time
        if not kept:
            kept.append(recorder)
        return True

    try:
        res = fmpy.simulate_fmu(
            str(fmu),
            stop_time=exp.t_end,
            step_size=exp.h,
            output_interval=exp.h,
            input=step_input("r", R_STEP_TIME, R_STEP, exp.t_end),
            output=["x", "phi", "F"],
            step_finished=step_finished,
        )
    except FMICallException as e:
        t, x, phi, F = _part_that_ran(kept[0] if kept else None)
        nan = np.full(t.size, np.nan)
        return Result(
            t=t,
            x=x,
            v=nan,
            theta=nan,
            omega=nan,
            phi=phi,
            F=F,
            status="discard" if e.status == 2 else "error",
            message=str(e),
            failed_at=reached[0],
            info={"status_code": e.status},
        )
    finally:
        if own:
            shutil.rmtree(tmp, ignore_errors=True)
    nan = np.full(res["time"].size, np.nan)
    return Result(
        t=res["time"], x=res["x"], v=nan, theta=nan, omega=nan, phi=res["phi"], F=res["F"]
    )
