"""Hard regimes: stiff friction, tiny inertia, violent inputs and huge
communication steps. Each run either completes with accuracy (against scipy's
Radau, an independent implicit integrator, at rtol 1e-11) or returns
fmi2Discard with an honest last successful time; never a hang, never fmi2OK
with garbage."""

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from pendulum_fmu import reference as ref
from pendulum_fmu.experiments import free_motion
from pendulum_fmu.fmu import Instance

DP, RK4, ROSENBROCK = 1, 2, 3


radau = ref.radau


def run(model, solver, p, y0, h, t_end, tolerance=1e-8):
    """The stiff experiment: y0, the parameters p and the solver, F = 0."""
    params = dict(M=p.M, m=p.m, b=p.b, l=p.l, I=p.I)
    return free_motion(model, y0, h, t_end, params, solver, tolerance)


@pytest.mark.parametrize("b", [10.0, 1e3, 1e5])
@pytest.mark.parametrize("solver", [DP, ROSENBROCK])
def test_stiff_friction_completes_with_accuracy(model, solver, b):
    p = ref.DEFAULT.with_(b=b)
    y0 = (0.0, 1.0, 2.5, 0.5)
    h, t_end = 0.05, 2.0
    got = run(model, solver, p, y0, h, t_end)
    expect = radau(y0, t_end, p, t_eval=h * np.arange(1, int(round(t_end / h)) + 1))
    err = np.max(np.abs(got - expect))
    # Rosenbrock is second order: a looser, tolerance-proportional bound.
    assert err < (1e-6 if solver == DP else 1e-4), (solver, b, err)


def test_tiny_inertia_and_mass(model):
    p = ref.DEFAULT.with_(I=1e-10, m=1e-6)
    y0 = (0.0, 0.2, 2.0, 1.0)
    got = run(model, DP, p, y0, 0.1, 2.0)
    expect = radau(y0, 2.0, p, t_eval=0.1 * np.arange(1, 21))
    assert np.max(np.abs(got - expect)) < 1e-5


def test_violent_impulse_then_large_steps(model):
    """1e6 N for 1 us (1 N s), then 0.5 s steps: the tutorial's motion."""
    s = Instance(model)
    s.setup(tolerance=1e-9, stop=None)
    s.enter_init()
    s.exit_init()
    s.set(F=1e6)
    s.step(0.0, 1e-6)
    s.set(F=0.0)
    t = 1e-6
    for _ in range(20):
        s.step(t, 0.5)
        t += 0.5
    got = np.array(s.get("x", "v", "theta", "omega"))
    s.free()
    y_pulse = ref.simulate((0.0, 0.0, math.pi, 0.0), ((0.0, 1e-6, 1e6), (1e-6, t, 0.0)), [t])[0]
    assert np.max(np.abs(got - y_pulse)) < 1e-5, (got, y_pulse)


@pytest.mark.parametrize("solver", [DP, RK4])
def test_unreachable_step_is_a_bounded_discard(model, solver):
    """A communication step that would need more than the internal-step bound:
    fmi2Discard with the time reached, in bounded time."""
    p = ref.DEFAULT.with_(b=1e5)
    s = Instance(model)
    s.setup(tolerance=1e-8, stop=None)
    s.enter_init(b=p.b, v=1.0, fixedStep=1e-6)
    s.fmu.setInteger([model.vr("solver")], [solver])
    s.exit_init()
    with pytest.raises(FMICallException) as e:
        s.step(0.0, 1e4)
    assert e.value.status == 2  # fmi2Discard
    from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated

    last = s.fmu.getRealStatus(fmi2LastSuccessfulTime)
    if solver == RK4:  # a fixed step makes the forecast exact: refused before any step
        assert last == 0.0
    else:  # the error-controlled pair learns its step size first
        assert 0.0 < last < 1e4
    assert s.fmu.getBooleanStatus(fmi2Terminated)
    assert all(np.isfinite(s.get("x", "v", "theta", "omega")))
    s.free()


def test_rosenbrock_takes_a_huge_step(model):
    """One 5 s step on the stiffest setting, which the explicit pair needs
    ~300,000 internal steps for: the L-stable method takes it, at tolerance 1e-8 within
    the step budget of 10^4 internal steps per call (its second-order steps at 1e-9 need
    more). The cart stops at once; the pendulum then swings about its (all but fixed)
    pivot."""
    p = ref.DEFAULT.with_(b=1e5)
    got = run(model, ROSENBROCK, p, (0.0, 1.0, 2.5, 0.0), 5.0, 5.0, tolerance=1e-8)
    expect = radau((0.0, 1.0, 2.5, 0.0), 5.0, p, t_eval=[5.0])
    assert np.max(np.abs(got - expect)) < 1e-4, (got, expect)
