"""The four masters of the closed loop (no plotting, no command line); see
pendulum_fmu.closed_loop."""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import sys
import tempfile
import uuid
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pendulum_fmu import master, paths
from pendulum_fmu.experiments import R_STEP, R_STEP_TIME, THETA0, step_input
from pendulum_fmu.master import Result

NS = 1_000_000_000
MASTERS = ("own", "libcosim", "container", "ssp")


# ---- own master -------------------------------------------------------------------------


@dataclass(frozen=True)
class Experiment:
    """The closed-loop experiment that every master runs: communication step h (s), stop
    time t_end (s), the controller's force bound fmax (N, parameter Fmax) and the pendulum's
    bound phi_max (rad, parameter phiMax) where given, and the start values of further
    parameters of the pendulum and the controller, by name."""

    h: float = 1e-3
    t_end: float = 10.0
    fmax: float | None = None
    phi_max: float | None = None
    pendulum_params: Mapping[str, object] | None = None
    controller_params: Mapping[str, object] | None = None

    def parameters(self) -> tuple[dict, dict]:
        """(pendulum's, controller's) parameters: the mappings given, with phiMax = phi_max
        and Fmax = fmax where those are given."""
        pp, cp = dict(self.pendulum_params or {}), dict(self.controller_params or {})
        if self.phi_max is not None:
            pp["phiMax"] = float(self.phi_max)
        if self.fmax is not None:
            cp["Fmax"] = float(self.fmax)
        return pp, cp


def run_own(exp: Experiment, **kw) -> Result:
    """The own master (pendulum_fmu.master.run); kw: its further options."""
    pp, cp = exp.parameters()
    return master.run(h=exp.h, t_end=exp.t_end, pendulum_params=pp, controller_params=cp, **kw)


# ---- libcosim -----------------------------------------------------------------------------


def _initial(ex, slave, ref, value):
    """A start value by its Python type (float: Real, bool: Boolean, int: Integer)."""
    if isinstance(value, bool):
        return ex.boolean_initial_value(slave, ref, value)
    if isinstance(value, int):
        return ex.integer_initial_value(slave, ref, value)
    return ex.real_initial_value(slave, ref, float(value))


def _libcosim(ex, pend, ctrl, h, t_end, pp, cp, set_theta=True, r_step_time=R_STEP_TIME):
    """Set start values, run with the r step; -> Result.  The values must be those the FMUs
    accept (pendulum_fmu.admission): libcosim aborts the process on an FMU's refusal."""
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimEnums import CosimExecutionState, CosimVariableType
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver

    P, C = _references(ex, pend), _references(ex, ctrl)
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


def _references(ex, slave) -> dict:
    """{variable name: value reference} of one slave of a libcosim execution."""
    return {v.name.decode(): v.reference for v in ex.slave_variables(slave)}


def _quiet():
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.ERROR)  # the default is TRACE/DEBUG


#: what libcosim logs in every run that is no fault: its FMI Library asks for a start value
#: on the independent variable `time`, which FMI 2.0 forbids (fmpy's validator agrees)
KNOWN_NOISE = "[FMI Library: FMI2XML] Start attribute is required"
NOISE_NOTE = (
    "libcosim's FMI Library logged '" + KNOWN_NOISE + "' {n} time(s), hidden: a false alarm "
    "about the variable time, on which FMI 2.0 forbids a start value"
)


@contextlib.contextmanager
def known_noise_hidden(info: dict):
    """Run a block with file descriptors 1 and 2 (where libcosim's C++ logs: its console
    sink writes to stdout) captured; afterwards every captured line goes back to its stream
    but KNOWN_NOISE, whose count goes to info["noise"]."""
    streams = ((1, sys.stdout), (2, sys.stderr))
    for _, stream in streams:
        stream.flush()
    saved = [(fd, stream, os.dup(fd), tempfile.TemporaryFile()) for fd, stream in streams]
    for fd, _, _, tmp in saved:
        os.dup2(tmp.fileno(), fd)
    try:
        yield
    finally:
        n = 0
        for fd, stream, copy, tmp in saved:
            os.dup2(copy, fd)
            os.close(copy)
            tmp.seek(0)
            for line in tmp.read().decode("utf-8", "replace").splitlines(keepends=True):
                if KNOWN_NOISE in line:
                    n += 1
                else:
                    stream.write(line)
            stream.flush()
            tmp.close()
        info["noise"] = info.get("noise", 0) + n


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

    _quiet()
    ex = CosimExecution.from_step_size(step_size=int(round(h * NS)))
    pend = ex.add_local_slave(
        CosimLocalSlave(fmu_path=str(paths.pendulum_fmu()), instance_name="pendulum")
    )
    ctrl = ex.add_local_slave(
        CosimLocalSlave(fmu_path=str(paths.controller_fmu()), instance_name="controller")
    )
    P, C = _references(ex, pend), _references(ex, ctrl)
    for name in master.MEASURED:
        assert ex.connect_real_variables(pend, P[name], ctrl, C[name]) == 0
    assert ex.connect_real_variables(ctrl, C["F"], pend, P["F"]) == 0
    return _libcosim(ex, pend, ctrl, h, t_end, pp, cp)


SSP_STEP = 1e-3  # s: the SSD's FixedStepAlgorithm baseStepSize


def run_ssp(exp: Experiment, ssp_file=None, set_theta=True) -> Result:
    """libcosim on the SSP: components, connections, parameter sets and the algorithm
    (FixedStepAlgorithm, baseStepSize 1 ms) from the .ssd.  h must equal the SSD's step.
    As run_libcosim: check the values first; the known noise is hidden."""
    from libcosimpy.CosimExecution import CosimExecution

    if abs(exp.h - SSP_STEP) > 1e-15:
        raise ValueError("the SSD's FixedStepAlgorithm has baseStepSize 1 ms")
    pp, cp = exp.parameters()
    info = {}
    with known_noise_hidden(info):
        _quiet()
        ex = CosimExecution.from_ssp_file(ssp_path=str(ssp_file or paths.ssp_file()))
        pend = ex.slave_index_from_instance_name("pendulum")
        ctrl = ex.slave_index_from_instance_name("controller")
        res = _libcosim(ex, pend, ctrl, exp.h, exp.t_end, pp, cp, set_theta=set_theta)
    res.info.update(info)
    return res


# ---- fmpy container FMU ---------------------------------------------------------------------


def build_container(out: Path, exp: Experiment) -> Path:
    """ClosedLoopContainer.fmu from the two FMUs with fmpy.container_fmu (fmpy 0.3.32).

    Outer interface: input r, parameter theta0 (-> pendulum.theta), outputs x, phi, F;
    the fixed internal step is exp.h.  fmax/phi_max and the (Real) parameters given become
    outer parameters of the same names, mapped to the inner FMUs'.  Two workarounds for
    fmpy 0.3.32: the connections' variables are typed "Float64" (fmpy copies "Real" into
    container.json, which the container binary refuses at instantiation), and the outer
    model description lists Outputs and InitialUnknowns (validate_fmu needs them).  And keep
    variableMappings in the order of modelVariables (see below)."""
    from fmpy import read_model_description
    from fmpy.container_fmu.cli import create_container_fmu
    from fmpy.container_fmu.config import Component, Configuration, Connection
    from fmpy.model_description import (
        CoSimulation,
        DefaultExperiment,
        ModelDescription,
        ModelVariable,
        Unknown,
    )

    pendulum_fmu, controller_fmu = paths.pendulum_fmu(), paths.controller_fmu()
    md_p, md_c = (
        read_model_description(str(pendulum_fmu)),
        read_model_description(str(controller_fmu)),
    )
    P = {v.name: v for v in md_p.modelVariables}
    C = {v.name: v for v in md_c.modelVariables}
    pend = Component(name="pendulum", filename=pendulum_fmu, modelDescription=md_p)
    ctrl = Component(name="controller", filename=controller_fmu, modelDescription=md_c)

    def outer(name, causality, start=None, variability="continuous", initial=None):
        return ModelVariable(
            name=name,
            type="Real",
            causality=causality,
            variability=variability,
            initial=initial,
            start=None if start is None else repr(float(start)),
        )

    time = outer("time", "independent")
    r = outer("r", "input", 0.0)
    params = {"theta0": (outer("theta0", "parameter", THETA0, "fixed", "exact"), pend, P["theta"])}
    h = exp.h
    pp, cp = exp.parameters()
    for comp, inner, values in ((pend, P, pp), (ctrl, C, cp)):
        for name, value in values.items():
            if inner[name].type != "Real":
                raise ValueError(f"{name}: the container takes Real parameters only")
            params[name] = (outer(name, "parameter", value, "fixed", "exact"), comp, inner[name])
    outs = {n: outer(n, "output", initial="calculated") for n in ("x", "phi", "F")}
    md = ModelDescription(
        fmiVersion="2.0",
        modelName="ClosedLoop",
        instantiationToken=f"{{{uuid.uuid4()}}}",
        description="InvertedPendulum + StateFeedback (fmpy container)",
        coSimulation=CoSimulation(modelIdentifier="container_fmu", fixedInternalStepSize=h),
        defaultExperiment=DefaultExperiment(startTime="0", stopTime="10", stepSize=repr(h)),
        modelVariables=[time, r, *(p[0] for p in params.values()), *outs.values()],
        outputs=[Unknown(variable=v) for v in outs.values()],
        initialUnknowns=[Unknown(variable=v) for v in outs.values()],
    )

    def conn_var(v):  # the "Float64" workaround
        return ModelVariable(
            name=v.name,
            valueReference=v.valueReference,
            type="Float64",
            causality=v.causality,
            variability=v.variability,
        )

    conns = [Connection(pend, [conn_var(P[n])], ctrl, [conn_var(C[n])]) for n in master.MEASURED]
    conns.append(Connection(ctrl, [conn_var(C["F"])], pend, [conn_var(P["F"])]))
    # fmpy 0.3.32 writes container.json's variables in the order of this dict but numbers
    # the outer value references in the order of modelVariables: keep the two orders equal
    # (otherwise e.g. the output F reads the pendulum's theta).
    mappings = {r: [(ctrl, C["r"])]}
    for var, comp, inner in params.values():
        mappings[var] = [(comp, inner)]
    mappings.update(
        {outs["x"]: [(pend, P["x"])], outs["phi"]: [(pend, P["phi"])], outs["F"]: [(ctrl, C["F"])]}
    )
    assert list(mappings) == md.modelVariables[1:]
    cfg = Configuration(
        parallelDoStep=False,
        modelDescription=md,
        components=[pend, ctrl],
        connections=conns,
        variableMappings=mappings,
    )
    out = Path(out)
    work = Path(tempfile.mkdtemp(prefix="container_build_"))  # create_container_fmu rmtree()s it
    try:
        create_container_fmu(cfg, work, out)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return out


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
    reached = [0.0]

    def step_finished(time, recorder):
        reached[0] = time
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
        nan = np.array([])
        return Result(
            t=nan,
            x=nan,
            v=nan,
            theta=nan,
            omega=nan,
            phi=nan,
            F=nan,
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


RUNNERS = {"own": run_own, "libcosim": run_libcosim, "container": run_container, "ssp": run_ssp}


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


def monolithic(h=1e-3, t_end=10.0, pendulum_params=None, controller_params=None) -> Result:
    """The monolithic reference of the closed loop: the same plant and the controller's law
    held over each communication step (zero-order hold), integrated as one system by scipy
    (pendulum_fmu.reference.zoh, rtol = atol = 1e-12), with the parameters given (those the
    reference knows: M m b l I g, K1..K4 Nbar Fmax)."""
    from dataclasses import fields

    from pendulum_fmu import reference as R
    from pendulum_fmu.angles import phi_of

    pp, cp = dict(pendulum_params or {}), dict(controller_params or {})
    p = R.Params(**{f.name: float(pp[f.name]) for f in fields(R.Params) if f.name in pp})
    K = tuple(float(cp.get(f"K{i + 1}", R.K_DEFAULT[i])) for i in range(4))
    Y, Fs = R.zoh(
        h,
        t_end,
        p=p,
        K=K,
        Nbar=float(cp.get("Nbar", R.NBAR_DEFAULT)),
        Fmax=float(cp.get("Fmax", 0.0)),
    )
    t = np.arange(Y.shape[0]) * h
    F = np.append(Fs, np.nan)  # F[k]: the force on [t_k, t_k+1] (none after the last point)
    x, v, theta, omega = Y.T
    return Result(t=t, x=x, v=v, theta=theta, omega=omega, phi=phi_of(theta), F=F)
