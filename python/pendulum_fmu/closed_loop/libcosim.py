"""The libcosim master: OSP libcosim (libcosimpy) with both FMUs as local slaves, and
run_execution, which runs any libcosim execution of the closed loop (also the SSP's,
pendulum_fmu.closed_loop.ssp) with the r step into a Result."""

from __future__ import annotations

import numpy as np

from pendulum_fmu import master, paths
from pendulum_fmu.closed_loop.experiment import Experiment
from pendulum_fmu.closed_loop.noise import known_noise_hidden
from pendulum_fmu.experiments import R_STEP, R_STEP_TIME, THETA0
from pendulum_fmu.master import Result

NS = 1_000_000_000  # libcosim's time unit: ns per s


def _initial(ex, slave, ref, value):
    """A start value by its Python type (float: Real, bool: Boolean, int: Integer)."""
    if isinstance(value, bool):
        return ex.boolean_initial_value(slave, ref, value)
    if isinstance(value, int):
        return ex.integer_initial_value(slave, ref, value)
    return ex.real_initial_value(slave, ref, float(value))


def run_execution(ex, pend, ctrl, h, t_end, pp, cp, set_theta=True, r_step_time=R_STEP_TIME):
    """Set start values, run with the r step; -> Result.  The values must be those the FMUs
    accept (pendulum_fmu.admission): libcosim aborts the process on an FMU's refusal."""
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimEnums import CosimExecutionState, CosimVariableType
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver

    P, C = references(ex, pend), references(ex, ctrl)
    if set_theta:
        assert ex.real_initial_value(pend, P["theta"], THETA0), get_last_error_message()
    for slave, refs, values in ((pend, P, pp), (ctrl, C, cp)):
        for name, value in values.items():
            assert _initial(ex, slave, refs[name], value), get_last_error_message()
    n = int(round(t_end / h))
    ts = CosimObserver.create_time_series(buffer_size=n + 10)
    assert ex.add_observer(ts)
    series = [(pend, P[v]) for v in ("x", "v", "theta", "omega", "phi")] + [(ctrl, C["F"])]
    for s, r in series:
        assert ts.start_time_series(s, r, CosimVariableType.REAL)
    ovr = CosimManipulator.create_override()
    assert ex.add_manipulator(ovr)
    k_step = int(round(r_step_time / h))
    ok = ex.simulate_until(k_step * int(round(h * NS)))
    if ok:
        assert ovr.slave_real_values(ctrl, [C["r"]], [R_STEP])
        ok = ex.simulate_until(n * int(round(h * NS)))
    st = ex.status()
    t_now = st.current_time / NS
    msg = "" if ok else get_last_error_message().strip()
    # libcosimpy drops the last sample when step 0 is in the requested range (it trims its
    # buffers by counting zero step numbers): ask for steps 0.. and 1.. and merge by step.
    steps_done = int(round(t_now / h))
    cols = np.full((steps_done + 1, len(series)), np.nan)
    for j, (s, r) in enumerate(series):
        for first in (0, 1):
            _, step, val = ts.time_series_real_samples(
                s, r, from_step=first, sample_count=steps_done + 1
            )
            idx = np.asarray(step, dtype=int)
            keep = (idx >= 0) & (idx <= steps_done)
            cols[idx[keep], j] = np.asarray(val)[keep]
    good = ~np.isnan(cols[:, 0])
    t = np.arange(steps_done + 1) * h
    res = dict(status="ok")
    if not ok:
        res = dict(
            status="error",
            message=msg,
            failed_at=t_now,
            info={"state": CosimExecutionState(st.state).name},
        )
    return Result(
        t=t[good],
        x=cols[good, 0],
        v=cols[good, 1],
        theta=cols[good, 2],
        omega=cols[good, 3],
        phi=cols[good, 4],
        F=cols[good, 5],
        **res,
    )


def references(ex, slave) -> dict:
    """{variable name: value reference} of one slave of a libcosim execution."""
    return {v.name.decode(): v.reference for v in ex.slave_variables(slave)}


def quiet():
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.ERROR)  # the default is TRACE/DEBUG


def run_libcosim(exp: Experiment) -> Result:
    """libcosim's fixed-step algorithm, execution built by hand.  Note: libcosim aborts the
    whole process when an FMU returns fmi2Error during initialization: check the values
    first (pendulum_fmu.admission), as `pendulum-fmu closed-loop` does, or run such cases in
    a subprocess.  Its known noise is hidden; Result.info["noise"] counts it."""
    pp, cp = exp.parameters()
    info = {}
    with known_noise_hidden(info):
        res = _run_libcosim(exp.h, exp.t_end, pp, cp)
    res.info.update(info)
    return res


def _run_libcosim(h, t_end, pp, cp) -> Result:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimSlave import CosimLocalSlave

    quiet()
    ex = CosimExecution.from_step_size(step_size=int(round(h * NS)))
    pend = ex.add_local_slave(
        CosimLocalSlave(fmu_path=str(paths.pendulum_fmu()), instance_name="pendulum")
    )
    ctrl = ex.add_local_slave(
        CosimLocalSlave(fmu_path=str(paths.controller_fmu()), instance_name="controller")
    )
    P, C = references(ex, pend), references(ex, ctrl)
    for name in master.MEASURED:
        assert ex.connect_real_variables(pend, P[name], ctrl, C[name]) == 0
    assert ex.connect_real_variables(ctrl, C["F"], pend, P["F"]) == 0
    return run_execution(ex, pend, ctrl, h, t_end, pp, cp)
