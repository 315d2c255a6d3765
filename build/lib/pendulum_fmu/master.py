"""A small fixed-step co-simulation master: the closed loop of InvertedPendulum.fmu and
StateFeedback.fmu on fmpy's FMU2Slave (pendulum_fmu.fmu.Instance).

    pendulum (x, v, phi, omega) --> controller (x, v, phi, omega);  r(t) --> controller
    controller F                --> pendulum F

Both FMUs advance by the same communication step h (the experiment: see
pendulum_fmu.experiments).

Coupling
  jacobi        (default) at each communication point t the outputs are brought up to
                date in dependency order: the pendulum's outputs y(t) (they do not depend
                on F) go to the controller, then the controller's F(t) (direct
                feedthrough: it follows its inputs at once) goes to the pendulum; then both
                FMUs step from t.  F is thus held at law(y(t)) over [t, t + h]: exactly a
                zero-order hold of the control law.
  gauss-seidel  the pendulum steps first with F(t), then the controller gets y(t + h) and
                steps.  For this stateless controller it gives the same numbers as
                jacobi (a stateful controller would differ).
  lagged=True   (jacobi) every output is sampled right after the steps, before any input is
                set, as libcosim's fixed-step algorithm does: the controller's F then
                follows the pendulum one step late (F on [t, t + h] from y(t - h)).
  init_propagation=False leaves the pendulum's F at its start value 0 during the first
                step (the controller's inputs are still set from y(0)).

derivatives=True: at each communication point the pendulum's output derivatives (orders 1
and 2, fmi2GetRealOutputDerivatives) become the controller's input derivatives
(fmi2SetRealInputDerivatives), and the controller's dF/dt and d2F/dt2 become the
pendulum's input derivatives, so the pendulum extrapolates F quadratically over the step
instead of holding it.  Order matters: the pendulum's dv/dt = a depends on F and d2v/dt2 on
dF/dt, so the exchange goes F(t), then order 1 both ways, then order 2.  (The r step sets no
derivative: r is piecewise constant.)

A step that fails (fmi2Discard, e.g. the pendulum's |phi| bound phiMax) ends the run with
status "discard", the failed step's start time, fmi2LastSuccessfulTime and
fmi2Terminated of the failing FMU; fmi2Error/fmi2Fatal end it with status "error".
Never an exception.

guard(t, values): called at every communication point t with the values recorded there
(COLUMNS: x v theta omega phi and the F the pendulum gets for the next step); a message
(str) ends the run before the next step with status "diverged", the message and failed_at
= t (the point itself is recorded).  The sweeps' divergence guard (|x| > 100 m, ...) uses
it, so that a run that runs away costs nothing more once it is plainly lost.
progress(t, t_end): called every 1 % of the run's steps and at its end (a progress bar).

Reusing instances (for sweeps, pendulum_fmu.sweep): make the two instances once, from
already extracted FMUs, and hand them to every run; each run then starts with fmi2Reset
instead of extracting and instantiating, and leaves them instantiated:

    pend = Model(None, unzipdir=d1).instance(name="pendulum")
    ctrl = Model(None, unzipdir=d2).instance(name="controller")
    res = run(h=5e-3, t_end=5.0, instances=(pend, ctrl))     # as often as needed
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated

from pendulum_fmu import paths
from pendulum_fmu.experiments import R_STEP, R_STEP_TIME, THETA0
from pendulum_fmu.fmu import STATUS_NAMES, Model

MEASURED = ("x", "v", "phi", "omega")  # pendulum outputs = controller inputs (same names)
RECORD = ("x", "v", "theta", "omega", "phi")
COLUMNS = (*RECORD, "F")  # what a guard gets at each communication point


class _Diverged(Exception):
    """A guard's message: the run ends as "diverged"."""


@dataclass
class Result:
    """A closed-loop run on the communication grid.  F[k] is the force the pendulum got for
    the step [t_k, t_k+1] (its input F read back)."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    phi: np.ndarray
    F: np.ndarray
    status: str = "ok"  # ok | discard | error | diverged
    message: str = ""
    failed_at: float | None = None  # start of the step that failed
    last_successful_time: float | None = None
    terminated: bool | None = None
    info: dict = field(default_factory=dict)

    def write_csv(self, path):
        cols = np.column_stack([self.t, self.x, self.phi, self.F])
        np.savetxt(path, cols, delimiter=",", header="time,x,phi,F", comments="", fmt="%.17g")


def run(
    h=1e-3,
    t_end=10.0,
    coupling="jacobi",
    derivatives=False,
    lagged=False,
    init_propagation=True,
    theta0=THETA0,
    r_step_time=R_STEP_TIME,
    r_step=R_STEP,
    pendulum_params=None,
    controller_params=None,
    tolerance=None,
    pendulum_fmu=None,
    controller_fmu=None,
    instances=None,
    guard=None,
    progress=None,
) -> Result:
    """Run the closed loop; see the module docstring.  An FMU's non-OK status ends the run
    with a status, it does not raise.

    instances: None (extract and instantiate both FMUs for this run, free them after;
    pendulum_fmu and controller_fmu default to the built ones), or (pendulum, controller),
    instantiated Instances that the run resets with fmi2Reset first and leaves instantiated.
    guard, progress: see the module docstring."""
    if coupling not in ("jacobi", "gauss-seidel"):
        raise ValueError(f"coupling {coupling!r}")
    if lagged and coupling != "jacobi":
        raise ValueError("lagged is a variant of jacobi")
    n = int(round(t_end / h))
    k_step = int(round(r_step_time / h))
    reuse = instances is not None
    if reuse:
        pend, ctrl = instances
    else:
        models = (
            Model(pendulum_fmu or paths.pendulum_fmu()),
            Model(controller_fmu or paths.controller_fmu()),
        )
        pend, ctrl = (
            m.instance(name=name, instantiate=False)
            for m, name in zip(models, ("pendulum", "controller"), strict=True)
        )
    rows = np.full((n + 1, len(COLUMNS)), np.nan)
    every = max(1, n // 100)  # progress: every 1 % of the steps
    where, t = "instantiate", 0.0
    res = {}

    def sample(inst, names):  # values, and with derivatives orders 1 and 2
        vals = inst.get(*names)
        if not derivatives:
            return vals, None
        return vals, (inst.get_output_derivatives(names, 1), inst.get_output_derivatives(names, 2))

    def put(inst, names, sampled):
        vals, ders = sampled
        inst.set_many(names, vals)
        if ders is not None:
            inst.set_input_derivatives(names, 1, ders[0])
            inst.set_input_derivatives(names, 2, ders[1])

    def derivatives_in_order():
        """Orders 1, 2 in dependency order: the pendulum's y^(n) depends on F^(n-1) (v' = a
        depends on F, v'' on dF/dt), the controller's F^(n) on y^(n)."""
        for order in (1, 2):
            ctrl.set_input_derivatives(
                MEASURED, order, pend.get_output_derivatives(MEASURED, order)
            )
            pend.set_input_derivatives(["F"], order, ctrl.get_output_derivatives(["F"], order))

    def exchange(k):
        """Communication point t_k: bring the inputs of both FMUs up to date."""
        if lagged:  # every output sampled before any input is set
            yF = sample(ctrl, ["F"])
            y = sample(pend, MEASURED)
            if k == k_step:
                ctrl.set(r=r_step)
            put(ctrl, MEASURED, y)
            if k > 0 or init_propagation:
                put(pend, ["F"], yF)
        else:  # dependency order: y(t) -> controller -> F(t) -> ...
            if k == k_step:
                ctrl.set(r=r_step)
            if coupling == "jacobi":  # (gauss-seidel: set after the pendulum's step)
                ctrl.set_many(MEASURED, pend.get(*MEASURED))
            if k > 0 or init_propagation:
                pend.set(F=ctrl.get("F")[0])
                if derivatives:
                    derivatives_in_order()
        rows[k] = values = pend.get(*COLUMNS)
        if guard is not None:
            message = guard(k * h, values)
            if message:
                raise _Diverged(message)
        if progress is not None and (k % every == 0 or k == n):
            progress(k * h, t_end)

    try:
        for s in (pend, ctrl):
            if reuse:
                s.fmu.reset()
            else:
                s.instantiate()
            s.fmu.setupExperiment(
                tolerance=tolerance if s is pend else None, startTime=0.0, stopTime=t_end
            )
        pend.set(theta=theta0)
        pend.set(**(pendulum_params or {}))
        ctrl.set(**(controller_params or {}))
        ctrl.set(r=r_step if k_step <= 0 else 0.0)
        where = "initialization"
        for s in (pend, ctrl):
            s.fmu.enterInitializationMode()
        ctrl.set_many(MEASURED, pend.get(*MEASURED))  # initial propagation, dependency order
        if init_propagation:
            pend.set(F=ctrl.get("F")[0])
        for s in (pend, ctrl):
            s.fmu.exitInitializationMode()
        where = "step"
        if derivatives and lagged:  # (output derivatives: from stepComplete on)
            derivatives_in_order()  # initial propagation of the derivatives
        no_slope = ([0.0] * len(MEASURED), [0.0] * len(MEASURED)) if derivatives else None
        for k in range(n):
            t = k * h
            exchange(k)
            pend.fmu.doStep(t, h)  # jacobi: both step from the values at t
            if coupling == "gauss-seidel":  # the controller sees y(t + h) as constant values
                put(ctrl, MEASURED, (pend.get(*MEASURED), no_slope))  # over its step
            ctrl.fmu.doStep(t, h)
        t = n * h
        exchange(n)
        res = dict(status="ok")
    except _Diverged as e:
        res = dict(status="diverged", message=str(e), failed_at=t)
    except FMICallException as e:
        res = dict(
            status="discard" if e.status == 2 else "error",
            message=f"{where}: {e}",
            failed_at=t if where == "step" else None,
            info={
                "status_code": e.status,
                "status_name": STATUS_NAMES.get(e.status, str(e.status)),
            },
        )
        if e.status == 2:
            for s in (pend, ctrl):  # the FMU that discarded says where it stopped
                try:
                    if s.fmu.getBooleanStatus(fmi2Terminated):
                        res.update(
                            last_successful_time=s.fmu.getRealStatus(fmi2LastSuccessfulTime),
                            terminated=True,
                            message=f"{s.name}: {res['message']}",
                        )
                        break
                except FMICallException:
                    pass
    finally:
        if not reuse:  # fmi2Terminate only where the state allows it: after initialization,
            #             and not after fmi2Error/fmi2Fatal (state error/fatal)
            failed = res.get("info", {}).get("status_code", 0) >= 3
            initialized = where == "step" and not failed
            for s in (pend, ctrl):
                s.close(terminate=initialized)
                s.model.cleanup()
    ok = ~np.isnan(rows[:, 0])
    tt = np.arange(n + 1) * h
    cols = {k: rows[ok, i] for i, k in enumerate(COLUMNS)}
    return Result(t=tt[ok], **cols, **res)
