"""Model Exchange: the same .fmu imported as an ME FMU.

fmpy's own ME drivers (CVode, Euler) reproduce the tutorial's experiment and agree
with the Co-Simulation run and pendulum_fmu.reference; the ME queries answer what a model
without events must answer.  The misuse of the ME calling sequence, and the hand-driven ME
run it is checked against, are in test_misuse.py.
"""

from __future__ import annotations

import math
from ctypes import byref, c_double, c_int

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from pendulum_fmu import reference as R
from pendulum_fmu.angles import phi_of
from pendulum_fmu.experiments import grid, pulse_input, simulate
from pendulum_fmu.fmu import MODEL_EXCHANGE, OK, Instance
from pendulum_fmu.reference import STATES


def _states(res, rows=slice(None)):
    return np.column_stack([res[n][rows] for n in STATES])


def _unique_times(res):
    """fmpy records an event twice (before/after); keep the first row of each time."""
    t = res["time"]
    return np.concatenate([[True], np.diff(t) != 0])


# ---- fmpy's ME driver, CVode -------------------------------------------------------------------

ME_RTOL = 1e-10


@pytest.fixture(scope="module")
def me_cvode(fmu_file):
    return simulate(
        fmu_file,
        fmi_type="ModelExchange",
        solver="CVode",
        relative_tolerance=ME_RTOL,
        input=pulse_input(),
    )


@pytest.fixture(scope="module")
def cs_run(fmu_file):
    return simulate(fmu_file, fmi_type="CoSimulation", input=pulse_input())


@pytest.fixture(scope="module")
def ref10():
    g = grid(1e-3, 10.0)
    return g, R.tutorial(g)


def test_me_pulse_edge_is_an_input_event(me_cvode):
    """fmpy's Input turns the repeated time stamp 1 ms into an input event: CVode
    integrates [0, 1 ms] with F = 1000 (the value before the event), fmpy samples,
    calls fmi2EnterEventMode, sets F = 0 (the value after the event),
    fmi2NewDiscreteStates, fmi2EnterContinuousTimeMode and samples again.  So
    t = 1 ms appears twice, with F = 1000 then 0, and the states are continuous."""
    t, F = me_cvode["time"], me_cvode["F"]
    at = np.flatnonzero(np.abs(t - 1e-3) < 1e-15)
    assert at.tolist() == [1, 2], f"rows at t = 1 ms: {at.tolist()}"
    assert F[0] == 1000.0 and F[1] == 1000.0 and F[2] == 0.0 and np.all(F[3:] == 0.0)
    assert np.array_equal(_states(me_cvode, 1), _states(me_cvode, 2))
    assert np.count_nonzero(np.diff(t) == 0) == 1, "only the pulse edge is an event"


def test_me_after_pulse_velocities(me_cvode, ref10, figures):
    """model.md: after the pulse xd = 1.8180 m/s, thd = 4.5451 rad/s; the pulse is
    applied exactly on [0, 1 ms): a pulse of 1.001 ms or 0.999 ms changes xd by 1.8e-3."""
    xd, thd = me_cvode["v"][1], me_cvode["omega"][1]
    figures("ME CVode xd after pulse [m/s]", xd, "{:.6f}")
    figures("ME CVode thd after pulse [rad/s]", thd, "{:.6f}")
    assert abs(xd - 1.8180) <= 5e-5 and abs(thd - 4.5451) <= 5e-5
    _, ref = ref10
    assert abs(xd - ref[1, 1]) < 1e-8 and abs(thd - ref[1, 3]) < 1e-8


#: CVode (BDF, rtol 1e-10, atol 1e-10 * nominal) controls the local error; over the
#: 10 s of about ten revolutions, through the unstable upright passages, the global
#: error measured on this FMU grows to ~1.2e-5 rad (theta), ~3e-5 rad/s (omega),
#: 1.5e-6 m (x), and stays below 5e-7 over the first second.  Bounds: 1e-4 over 10 s,
#: 2e-6 over the first second.  A wrong pulse (2 ms) is off by 1e-2 already.
ME_BOUND_10S, ME_BOUND_1S = 1e-4, 2e-6


def test_me_cvode_matches_cs_and_reference(me_cvode, cs_run, ref10, figures):
    g, ref = ref10
    keep = _unique_times(me_cvode)
    t = me_cvode["time"][keep]
    assert t.size == g.size and np.max(np.abs(t - g)) < 1e-12
    me = _states(me_cvode, keep)
    cs = _states(cs_run)
    e_ref = np.abs(me - ref).max(axis=0)
    e_cs = np.abs(me - cs).max(axis=0)
    e_1s = np.abs(me[:1001] - ref[:1001]).max()
    for n, a, b in zip(STATES, e_ref, e_cs):
        figures(f"ME CVode(rtol 1e-10) max |{n} - ref| over 10 s", a)
        figures(f"ME CVode(rtol 1e-10) max |{n} - CS| over 10 s", b)
    figures("ME CVode max state error vs ref over 1 s", e_1s)
    assert e_ref.max() < ME_BOUND_10S and e_cs.max() < ME_BOUND_10S
    assert e_1s < ME_BOUND_1S
    # the outputs of the two interfaces agree as well (phi: wrapped, compare on the circle)
    d = np.abs(me_cvode["phi"][keep] - cs_run["phi"])
    assert np.minimum(d, 2 * math.pi - d).max() < ME_BOUND_10S
    # and the run is the tutorial's: ~10 revolutions, x ~ 7.6 m
    assert 9.5 < (me[-1, 2] - math.pi) / (2 * math.pi) < 10.5 and abs(me[-1, 0] - 7.6) < 0.05


def test_me_euler_converges_first_order(fmu_file, figures):
    """fmpy's forward Euler as a second ME importer path.  In fmpy 0.3.32 its step
    goes from one output point to the next (step_size only has to divide
    output_interval), so output_interval = step_size.  Halving h halves the error
    at the 1 ms points over 1 s (order 1), and Richardson extrapolation 2 y(h/2) - y(h)
    is far closer to the reference than either run."""
    stop = 1.0
    g = grid(1e-3, stop)
    ref = R.simulate_cached((0.0, 0.0, math.pi, 0.0), R.tutorial_segments(stop), g)
    runs, errs = {}, {}
    for h in (1e-4, 5e-5, 2.5e-5):
        r = simulate(
            fmu_file,
            stop=stop,
            fmi_type="ModelExchange",
            solver="Euler",
            step_size=h,
            output_interval=h,
            input=pulse_input(stop),
        )
        keep = _unique_times(r)
        n = int(round(1e-3 / h))
        t = r["time"][keep][::n]
        assert t.size == g.size and np.max(np.abs(t - g)) < 1e-12
        runs[h] = _states(r, keep)[::n]
        errs[h] = float(np.abs(runs[h] - ref).max())
        figures(f"ME Euler h={h:g} max state error vs ref over 1 s", errs[h])
    r1, r2 = errs[1e-4] / errs[5e-5], errs[5e-5] / errs[2.5e-5]
    figures("ME Euler error ratios (h/2)", f"{r1:.3f}, {r2:.3f}")
    assert 1.8 < r1 < 2.2 and 1.8 < r2 < 2.2
    assert errs[2.5e-5] < 5e-3
    rich = np.abs(2 * runs[2.5e-5] - runs[5e-5] - ref).max()
    figures("ME Euler Richardson (2.5e-5, 5e-5) error", rich)
    assert rich < errs[2.5e-5] / 20


def test_validate_fmu_with_both_interfaces(fmu_file, model):
    problems = validate_fmu(str(fmu_file))
    assert problems == [], "validate_fmu problems:\n" + "\n".join(problems)
    md = model.md
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier
    assert md.numberOfEventIndicators == 0
    assert md.numberOfContinuousStates == 4
    assert [u.variable.derivative.name for u in md.derivatives] == list(STATES)
    assert [u.variable.name for u in md.derivatives] == ["der(x)", "a", "der(theta)", "alpha"]
    assert md.modelExchange.providesDirectionalDerivative


# ---- in-process ME queries ---------------------------------------------------------------


@pytest.fixture
def me_sim(model):
    s = Instance(model, interface=MODEL_EXCHANGE)
    yield s
    s.free()


def _to_ct(s, F=0.0):
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.set(F=F)
    s.fmu.exitInitializationMode()
    flags = s.event_iteration()
    s.fmu.enterContinuousTimeMode()
    return flags


def test_me_queries_of_a_model_without_events(me_sim):
    s = me_sim
    nom = (c_double * 4)()
    assert s.raw("fmi2GetNominalsOfContinuousStates", s.c, nom, 4) == OK
    assert all(math.isfinite(v) and v > 0 for v in nom), list(nom)
    flags = _to_ct(s)
    # newDiscreteStatesNeeded, terminate, nominalsChanged, valuesChanged, nextEventTimeDefined
    assert flags[:5] == (False, False, False, False, False), flags
    assert s.raw("fmi2GetNominalsOfContinuousStates", s.c, nom, 4) == OK
    assert all(math.isfinite(v) and v > 0 for v in nom), list(nom)
    assert s.raw("fmi2GetEventIndicators", s.c, None, 0) == OK
    assert s.continuous_states().tolist() == [0.0, 0.0, math.pi, 0.0]
    s.derivatives(0.01, [0.0, 0.0, math.pi, 0.0])
    enter, term = c_int(7), c_int(7)
    assert s.raw("fmi2CompletedIntegratorStep", s.c, 1, byref(enter), byref(term)) == OK
    assert (enter.value, term.value) == (0, 0)
    # an event in the middle of the run: still nothing to do
    s.fmu.enterEventMode()
    s.set(F=3.0)
    flags = s.event_iteration()
    assert flags[:5] == (False, False, False, False, False), flags
    s.fmu.enterContinuousTimeMode()
    assert s.fmu.terminate() == OK


def test_me_derivatives_match_reference_at_arbitrary_states(me_sim):
    s = me_sim
    _to_ct(s)
    rng = np.random.default_rng(7)
    for _ in range(20):
        x = rng.uniform([-2, -3, -7, -9], [2, 3, 7, 9])
        F = float(rng.uniform(-20, 20))
        s.set(F=F)
        dx = s.derivatives(float(rng.uniform(0, 5)), x)
        xdd, thdd = R.accelerations(*x, F)
        want = np.array([x[1], xdd, x[3], thdd])
        assert np.allclose(dx, want, rtol=1e-13, atol=1e-13), (x, F, dx, want)
        # outputs and locals follow the states set by fmi2SetContinuousStates
        got = s.get("x", "v", "theta", "omega", "phi", "a", "alpha")
        assert got[:4] == list(x)
        assert (
            abs(got[4] - phi_of(x[2])) < 1e-15
            or abs(abs(got[4] - phi_of(x[2])) - 2 * math.pi) < 1e-12
        )
        assert got[5:] == [dx[1], dx[3]]


def test_me_directional_derivatives_equal_cs_and_own_finite_differences(me_sim, sim_factory):
    """The ME instance's Jacobian (continuous-time mode) equals the CS instance's
    (initialization mode) and central differences of the ME instance's own
    fmi2GetDerivatives."""
    s = me_sim
    _to_ct(s)
    x0, F0 = np.array([0.4, -0.8, 2.2, 1.7]), 3.5
    ders, knowns = ["v", "a", "omega", "alpha"], list(STATES) + ["F"]
    vu = [s.model.vr(n) for n in ders]
    vk = [s.model.vr(n) for n in knowns]
    s.set(F=F0)
    s.derivatives(0.3, x0)
    J_me = np.array([s.fmu.getDirectionalDerivative(vu, vk, list(e)) for e in np.eye(5)]).T
    cs = sim_factory()
    cs.setup()
    cs.fmu.enterInitializationMode()
    cs.set(**dict(zip(STATES, x0)), F=F0)
    J_cs = np.array([cs.fmu.getDirectionalDerivative(vu, vk, list(e)) for e in np.eye(5)]).T
    assert np.allclose(J_me, J_cs, rtol=1e-14, atol=1e-14)
    fd = np.empty((4, 5))
    for j in range(5):
        h = 1e-6 * max(1.0, abs(np.append(x0, F0)[j]))
        cols = []
        for sgn in (1, -1):
            z = np.append(x0, F0)
            z[j] += sgn * h
            s.set(F=float(z[4]))
            cols.append(s.derivatives(0.3, z[:4]))
        fd[:, j] = (cols[0] - cols[1]) / (2 * h)
    s.set(F=F0)
    assert np.allclose(J_me, fd, rtol=1e-6, atol=1e-8), (J_me, fd)
