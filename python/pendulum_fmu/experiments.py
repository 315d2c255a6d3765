"""The experiments: the tutorial's open-loop pulse and the closed loop's set-up.

Open loop (the CTMS tutorial "Inverted Pendulum: Simulink Modeling"): an impulse on the cart
approximated by a pulse, F = 1000 N for t in [0, 1 ms) and 0 afterwards (area 1 N s), for
10 s, the pendulum upright (theta = pi) at rest, 1 ms communication steps.

Closed loop: the pendulum starts 0.1 rad off upright (theta = pi + 0.1) at rest, the
reference r of the cart position steps from 0 to 0.2 m at t = 1 s.
"""

from __future__ import annotations

import math

import numpy as np

PULSE_AMPLITUDE = 1000.0  # N
PULSE_WIDTH = 1e-3  # s
STOP_TIME = 10.0  # s
INTERVAL = 1e-3  # s, the communication step and output interval

#: communication steps of one run at most: the masters keep every step's values (1e6
#: steps: about 50 MB; --t-end 1e5 at 1 ms allocated 4.7 GB up front)
MAX_STEPS = 1_000_000

THETA0 = math.pi + 0.1  # rad, the closed loop's initial angle
R_STEP_TIME, R_STEP = 1.0, 0.2  # s, m: the reference step


def input_table(name: str, rows) -> np.ndarray:
    """An fmpy input table of one variable from (time, value) rows.  A repeated time stamp
    is a step at that communication point: fmpy applies the later value from it on."""
    return np.array(list(rows), dtype=[("time", np.float64), (name, np.float64)])


def pulse_input(
    stop=STOP_TIME, amplitude=PULSE_AMPLITUDE, width=PULSE_WIDTH, base=0.0, name="F", edge=0.0
):
    """base + amplitude on [0, width), base afterwards, up to stop.  The falling edge: two
    rows at t = width (edge = 0), or a ramp from width - edge to width, for the importers
    that take the first of two rows at one time (tests/support/importers.py)."""
    top = base + amplitude
    return input_table(name, [(0.0, top), (width - edge, top), (width, base), (stop, base)])


def step_input(name, t_step, value, stop, before=0.0):
    """before until t_step, value from t_step on, up to stop."""
    return input_table(name, [(0.0, before), (t_step, before), (t_step, value), (stop, value)])


def applied_force(t):
    """The pulse's force on [t, t + interval) for communication points t."""
    return np.where(np.asarray(t) < PULSE_WIDTH * (1 - 1e-9), PULSE_AMPLITUDE, 0.0)


def tutorial_F(k, t):
    """The pulse on the 1 ms communication grid: the force on step k = [t_k, t_k+1)."""
    return PULSE_AMPLITUDE if k == 0 else 0.0


def grid(h: float, stop: float, start: float = 0.0) -> np.ndarray:
    """The communication grid start + k h, k = 0..n."""
    n = int(round((stop - start) / h))
    return start + np.arange(n + 1) * h


def simulate(
    fmu,
    stop=STOP_TIME,
    output_interval=INTERVAL,
    relative_tolerance=None,
    input=None,
    start_values=None,
    output=None,
    **kw,
):
    """fmpy.simulate_fmu from t = 0 with an explicit output interval (fmpy would otherwise
    stretch the DefaultExperiment's 1 ms step to keep at most 1000 samples).  output: the
    variables to record (default: the FMU's inputs and outputs).  With a `logger`, fmpy's
    logger proxy is pointed back at a lasting target afterwards (Logbook.repoint_proxy)."""
    import fmpy

    from pendulum_fmu.fmu import LOGBOOK

    if output is None:
        output = recorded(fmu)

    try:
        return fmpy.simulate_fmu(
            str(fmu),
            start_time=0.0,
            stop_time=stop,
            output_interval=output_interval,
            relative_tolerance=relative_tolerance,
            input=input,
            start_values=dict(start_values or {}),
            output=list(output),
            **kw,
        )
    finally:
        if kw.get("logger") is not None:
            LOGBOOK.repoint_proxy()


class FmuLog:
    """A logger for fmpy.simulate_fmu(logger=...) that keeps the FMU's messages instead of
    printing them: (status, text) in `messages`.  The FMU passes each message as a printf
    format that prints it verbatim ('%' doubled).  FMI 2.0 calls it with (environment,
    instance, status, category, message), FMI 3.0 with (environment, status, category,
    message)."""

    WARNING = 1

    def __init__(self):
        self.messages: list[tuple[int, str]] = []

    def __call__(self, *args):
        status, message = args[-3], args[-1]
        text = message.decode("utf-8", "replace") if isinstance(message, bytes) else message
        self.messages.append((int(status), str(text or "").replace("%%", "%")))

    def last(self, min_status: int = WARNING) -> str:
        """The last message at min_status or worse ("" when there is none)."""
        said = [m for s, m in self.messages if s >= min_status]
        return said[-1] if said else ""


def recorded(fmu) -> list[str]:
    """The inputs and outputs of an FMU file, in the order of its model description."""
    from pendulum_fmu.fmu import Model

    md = Model(fmu, extract_archive=False)
    return md.names("input") + md.names("output")


def free_motion(model, y0, h, t_end, params=None, solver=None, tolerance=1e-8):
    """The pendulum from the state y0 = (x, v, theta, omega) with F = 0, parameters `params`
    and the FMU's solver `solver` (None: its default), over t_end / h communication steps
    of an instance of `model` (a pendulum_fmu.fmu.Model).  Returns the states after each
    step, shape (n, 4)."""
    s = model.instance()
    try:
        s.setup(tolerance=tolerance, stop=None)
        s.enter_init(**dict(zip(model.state_names, y0)), **(params or {}))
        if solver is not None:
            s.set(solver=solver)
        s.exit_init()
        out, t = [], 0.0
        for k in range(int(round(t_end / h))):
            s.step(t, h)
            t = (k + 1) * h
            out.append(s.states())
    finally:
        s.free()
    return np.array(out)
