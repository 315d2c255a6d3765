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
    loop = _Loop(
        h=h,
        t_end=t_end,
        coupling=coupling,
        derivatives=derivatives,
        lagged=lagged,
        init_propagation=init_propagation,
        r_step_time=r_step_time,
        r_step=r_step,
        guard=guard,
        progress=progress,
    )
    reuse = instances is not None
    loop.pend, loop.ctrl = instances if reuse else _fresh_instances(pendulum_fmu, controller_fmu)
    res = {}
    try:
        loop.start(reuse, tolerance, theta0, pendulum_params or {}, controller_params or {})
        loop.advance()
        res = dict(status="ok")
    except _Diverged as e:
        res = dict(status="diverged", message=str(e), failed_at=loop.t)
    except FMICallException as e:
        res = loop.failure(e)
    finally:
        if not reuse:
            loop.release(failed=res.get("info", {}).get("status_code", 0) >= 3)
    return loop.result(res)


def _fresh_instances(pendulum_fmu, controller_fmu):
    """The two FMUs extracted (the built ones by default), their instances not instantiated."""
    models = (
        Model(pendulum_fmu or paths.pendulum_fmu()),
        Model(controller_fmu or paths.controller_fmu()),
    )
    return tuple(
        m.instance(name=name, instantiate=False)
        for m, name in zip(models, ("pendulum", "controller"), strict=True)
    )


class _Loop:
    """One run of the closed loop on two instances: started (start), stepped to t_end
    (advance), its failure read (failure), the instances released (release) and the rows
    recorded at the communication points made a Result (result).  `where` names the phase
    (instantiate, initialization, step) and `t` the start of the step under way."""

    def __init__(
        self,
        *,
        h,
        t_end,
        coupling,
        derivatives,
        lagged,
        init_propagation,
        r_step_time,
        r_step,
        guard,
        progress,
    ):
        self.pend = self.ctrl = None  # the two Instances, set before start()
        self.h, self.t_end = h, t_end
        self.coupling, self.derivatives, self.lagged = coupling, derivatives, lagged
        self.init_propagation = init_propagation
        self.r_step = r_step
        self.guard, self.progress = guard, progress
        self.n = int(round(t_end / h))
        self.k_step = int(round(r_step_time / h))
        self.rows = np.full((self.n + 1, len(COLUMNS)), np.nan)
        self.every = max(1, self.n // 100)  # progress: every 1 % of the steps
        self.where, self.t = "instantiate", 0.0

    # ---- start and steps ----------------------------------------------------------------
    def start(self, reuse, tolerance, theta0, pendulum_params, controller_params):
        """Instantiate (or fmi2Reset), set up, set the start values and initialize both FMUs,
        with the initial propagation of the outputs in dependency order."""
        pend, ctrl = self.pend, self.ctrl
        for s in (pend, ctrl):
            if reuse:
                s.reset()
            else:
                s.instantiate()
            s.setup(tolerance=tolerance if s is pend else None, start=0.0, stop=self.t_end)
        pend.set(theta=theta0)
        pend.set(**pendulum_params)
        ctrl.set(**controller_params)
        ctrl.set(r=self.r_step if self.k_step <= 0 else 0.0)
        self.where = "initialization"
        for s in (pend, ctrl):
            s.enter_init()
        ctrl.set_many(MEASURED, pend.get(*MEASURED))  # initial propagation, dependency order
        if self.init_propagation:
            pend.set(F=ctrl.get("F")[0])
        for s in (pend, ctrl):
            s.exit_init()
        self.where = "step"
        if self.derivatives and self.lagged:  # (output derivatives: from stepComplete on)
            self.derivatives_in_order()  # initial propagation of the derivatives

    def advance(self):
        """Every communication step: the exchange at t_k, then both FMUs step from t_k; and
        the exchange at t_end."""
        pend, ctrl, h = self.pend, self.ctrl, self.h
        zeros = [0.0] * len(MEASURED)
        no_slope = (zeros, zeros) if self.derivatives else None
        for k in range(self.n):
            self.t = t = k * h
            self.exchange(k)
            pend.step(t, h)  # jacobi: both step from the values at t
            if self.coupling == "gauss-seidel":  # the controller sees y(t + h) as constant
                self.put(ctrl, MEASURED, (pend.get(*MEASURED), no_slope))  # over its step
            ctrl.step(t, h)
        self.t = self.n * h
        self.exchange(self.n)

    # ---- the exchange at a communication point ------------------------------------------
    def sample(self, inst, names):
        """Values, and with derivatives orders 1 and 2."""
        vals = inst.get(*names)
        if not self.derivatives:
            return vals, None
        return vals, (inst.get_output_derivatives(names, 1), inst.get_output_derivatives(names, 2))

    def put(self, inst, names, sampled):
        vals, ders = sampled
        inst.set_many(names, vals)
        if ders is not None:
            inst.set_input_derivatives(names, 1, ders[0])
            inst.set_input_derivatives(names, 2, ders[1])

    def derivatives_in_order(self):
        """Orders 1, 2 in dependency order: the pendulum's y^(n) depends on F^(n-1) (v' = a
        depends on F, v'' on dF/dt), the controller's F^(n) on y^(n)."""
        pend, ctrl = self.pend, self.ctrl
        for order in (1, 2):
            ctrl.set_input_derivatives(
                MEASURED, order, pend.get_output_derivatives(MEASURED, order)
            )
            pend.set_input_derivatives(["F"], order, ctrl.get_output_derivatives(["F"], order))

    def exchange(self, k):
        """Communication point t_k: bring the inputs of both FMUs up to date, record the
        values, ask the guard, report progress."""
        pend, ctrl = self.pend, self.ctrl
        if self.lagged:  # every output sampled before any input is set
            yF = self.sample(ctrl, ["F"])
            y = self.sample(pend, MEASURED)
            if k == self.k_step:
                ctrl.set(r=self.r_step)
            self.put(ctrl, MEASURED, y)
            if k > 0 or self.init_propagation:
                self.put(pend, ["F"], yF)
        else:  # dependency order: y(t) -> controller -> F(t) -> ...
            if k == self.k_step:
                ctrl.set(r=self.r_step)
            if self.coupling == "jacobi":  # (gauss-seidel: set after the pendulum's step)
                ctrl.set_many(MEASURED, pend.get(*MEASURED))
            if k > 0 or self.init_propagation:
                pend.set(F=ctrl.get("F")[0])
                if self.derivatives:
                    self.derivatives_in_order()
        self.rows[k] = values = pend.get(*COLUMNS)
        if self.guard is not None:
            message = self.guard(k * self.h, values)
            if message:
                raise _Diverged(message)
        if self.progress is not None and (k % self.every == 0 or k == self.n):
            self.progress(k * self.h, self.t_end)

    # ---- the end ----------------------------------------------------------------------------
    def failure(self, e: FMICallException) -> dict:
        """The Result fields of a failed FMI call: discard or error, where and when; on a
        discard, the last successful time of the FMU that says it terminated."""
        res = dict(
            status="discard" if e.status == 2 else "error",
            message=f"{self.where}: {e}",
            failed_at=self.t if self.where == "step" else None,
            info={
                "status_code": e.status,
                "status_name": STATUS_NAMES.get(e.status, str(e.status)),
            },
        )
        if e.status == 2:
            for s in (self.pend, self.ctrl):  # the FMU that discarded says where it stopped
                try:
                    if s.terminated():
                        res.update(
                            last_successful_time=s.last_successful_time(),
                            terminated=True,
                            message=f"{s.name}: {res['message']}",
                        )
                        break
                except FMICallException:
                    pass
        return res

    def release(self, failed: bool):
        """Free both instances and their extracted FMUs: fmi2Terminate only where the state
        allows it, after initialization, and not after fmi2Error/fmi2Fatal (state
        error/fatal)."""
        initialized = self.where == "step" and not failed
        for s in (self.pend, self.ctrl):
            s.close(terminate=initialized)
            s.model.cleanup()

    def result(self, res: dict) -> Result:
        ok = ~np.isnan(self.rows[:, 0])
        tt = np.arange(self.n + 1) * self.h
        cols = {k: self.rows[ok, i] for i, k in enumerate(COLUMNS)}
        return Result(t=tt[ok], **cols, **res)
