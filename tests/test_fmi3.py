"""The FMI 3.0 FMUs (target/fmu/fmi3/, pendulum_fmu.paths) through fmpy 0.3.32's FMI 3.0
support, the way a user imports them.

* fmpy.validation.validate_fmu finds nothing in either archive, and `fmutool -check` says it
  is compliant; the binaries are in the folders of FMI 3.0's platform tuples.
* Co-Simulation (fmpy.simulate_fmu, no event mode, no early return): the tutorial's run
  follows the independent reference (pendulum_fmu.reference, DOP853 at 1e-13) to 1e-8 in x
  and theta, and is the FMI 2.0 FMU's run to 1e-12 (the same binary and integrator).
* Model Exchange under fmpy's CVode: the reference and the FMI 2.0 ME run within the 10 s
  bound of test_model_exchange.py (CVode's steps differ: the FMI 3.0 FMU declares
  phiMargin as its event indicator, so CVode also looks for its roots); with that
  indicator hidden from fmpy, the FMI 2.0 ME run to 1e-12.
* Intermediate update through fmpy's FMU3Slave: one callback per accepted internal step,
  as many as the FMU logs at termination; an early return the callback asks for is
  honoured.
* Early return: with phiMax = 0.5 and the tutorial's pulse, fmi3DoStep returns early with
  lastSuccessfulTime within 1e-9 s of the crossing scipy's solve_ivp finds with an event
  function, and |phi| = phiMax there to 1e-9.
* The closed loop of both FMI 3.0 FMUs (the Jacobi coupling of pendulum_fmu.master, written
  out below on FMU3Slave) is the FMI 2.0 closed loop of pendulum_fmu.master to 1e-12.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from pendulum_fmu import master, paths
from pendulum_fmu import reference as R
from pendulum_fmu.experiments import R_STEP, R_STEP_TIME, THETA0, grid, pulse_input, simulate
from pendulum_fmu.reference import STATES

FMUS = {"InvertedPendulum": paths.pendulum_fmu3, "StateFeedback": paths.controller_fmu3}
H = 1e-3
EXACT = 1e-8  # the tutorial against the reference (x, theta)
LIKE = 1e-12  # the FMI 3.0 FMU against the FMI 2.0 FMU, same integrator
#: as test_model_exchange.py: CVode (rtol 1e-10) controls the local error only
ME_RTOL, ME_BOUND_10S, ME_BOUND_1S = 1e-10, 1e-4, 2e-6


def _need(*files):
    problem = paths.missing(*files)
    if problem:
        pytest.fail(problem, pytrace=False)


def _states(res, rows=slice(None)):
    return np.column_stack([res[n][rows] for n in STATES])


@pytest.fixture(scope="module")
def pendulum3():
    _need(paths.pendulum_fmu3(), paths.pendulum_fmu())
    return paths.pendulum_fmu3()


@pytest.fixture(scope="module")
def ref10():
    g = grid(H, 10.0)
    return g, R.tutorial(g)


# ---- the archives ----------------------------------------------------------------------


@pytest.mark.parametrize("model", list(FMUS))
def test_validate_fmu_finds_nothing(model):
    fmu = FMUS[model]()
    _need(fmu)
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    assert md.fmiVersion == "3.0" and md.coSimulation is not None
    with zipfile.ZipFile(fmu) as z:
        binaries = [n for n in z.namelist() if n.startswith("binaries/")]
    folders = {n.split("/")[1] for n in binaries}
    assert "x86_64-linux" in folders, binaries
    assert folders <= {
        "x86_64-linux",
        "x86_64-windows",
        "aarch64-linux",
        "x86_64-darwin",
        "aarch64-darwin",
    }, binaries
    assert all(re.fullmatch(rf"binaries/[^/]+/{model}\.(so|dll|dylib)", n) for n in binaries)


@pytest.mark.parametrize("model", list(FMUS))
def test_fmutool_finds_the_archive_compliant(model):
    """fmu_manipulation_toolbox 2.0 (`fmutool -check`) on the packaged archive (its negative
    control is in test_fmi3_model_description.py)."""
    fmu = FMUS[model]()
    _need(fmu)
    run = subprocess.run(
        [sys.executable, "-m", "fmu_manipulation_toolbox", "-input", str(fmu), "-check"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    out = run.stdout + run.stderr
    assert run.returncode == 0, out
    assert "This FMU seems to be compliant with FMI-3.0." in out, out
    assert "No semantic error against the FMI-3 standard." in out, out


@pytest.mark.parametrize("model", list(FMUS))
def test_the_fmi2_fmu_keeps_its_guid(model):
    """Both archives carry the same binary; the FMI 2.0 GUID and the FMI 3.0 token differ,
    and the FMI 2.0 archive still has FMI 2.0's folders only."""
    fmu2 = paths.fmu_dir() / f"{model}.fmu"
    _need(fmu2, FMUS[model]())
    md2, md3 = read_model_description(str(fmu2)), read_model_description(str(FMUS[model]()))
    assert (md2.fmiVersion, md3.fmiVersion) == ("2.0", "3.0")
    assert md2.guid != md3.guid
    with zipfile.ZipFile(fmu2) as z:
        folders = {n.split("/")[1] for n in z.namelist() if n.startswith("binaries/")}
    assert folders <= {"linux64", "win64", "aarch64-linux", "darwin64"}, folders


# ---- Co-Simulation ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def tutorial3(pendulum3):
    return simulate(pendulum3, input=pulse_input())


def test_tutorial_matches_the_reference(tutorial3, ref10, figures):
    g, ref = ref10
    assert tutorial3["time"].size == g.size and np.abs(tutorial3["time"] - g).max() < 1e-12
    err = np.abs(_states(tutorial3) - ref).max(axis=0)
    for name, e in zip(STATES, err):
        figures(f"FMI 3.0 CS tutorial max |{name} - ref| over 10 s", e)
    assert err[0] < EXACT and err[2] < EXACT, err
    # model.md: after the pulse xd = 1.8180 m/s, thd = 4.5451 rad/s
    assert abs(tutorial3["v"][1] - 1.8180) <= 5e-5
    assert abs(tutorial3["omega"][1] - 4.5451) <= 5e-5


def test_tutorial_is_the_fmi2_run(tutorial3, figures):
    run2 = simulate(paths.pendulum_fmu(), input=pulse_input())
    for name in (*STATES, "phi", "F", "time"):
        d = np.abs(tutorial3[name] - run2[name]).max()
        figures(f"FMI 3.0 vs FMI 2.0 CS tutorial max |{name}|", d)
        assert d <= LIKE, name


# ---- Model Exchange --------------------------------------------------------------------


def _me(fmu, model_description=None):
    return simulate(
        fmu,
        fmi_type="ModelExchange",
        solver="CVode",
        relative_tolerance=ME_RTOL,
        input=pulse_input(),
        model_description=model_description,
    )


@pytest.fixture(scope="module")
def me2():
    return _me(paths.pendulum_fmu())


def test_model_exchange_under_cvode(pendulum3, me2, ref10, figures):
    """With the event indicator fmpy's CVode also looks for roots of phiMargin (constant 1
    while phiMax = pi), which changes its internal steps: the run is the reference and the
    FMI 2.0 run within the 10 s bound of test_model_exchange.py, not bit for bit."""
    g, ref = ref10
    me3 = _me(pendulum3)
    keep = np.concatenate([[True], np.diff(me3["time"]) != 0])  # events are recorded twice
    assert np.abs(me3["time"][keep] - g).max() < 1e-12
    states = _states(me3, keep)
    e_ref = np.abs(states - ref).max()
    assert np.array_equal(me3["time"], me2["time"])
    e_fmi2 = np.abs(_states(me3) - _states(me2)).max()
    figures("FMI 3.0 ME CVode max state error vs ref over 10 s", e_ref)
    figures("FMI 3.0 ME CVode max state error vs ref over 1 s", np.abs(states - ref)[:1001].max())
    figures("FMI 3.0 ME CVode max |state - FMI 2.0 ME| over 10 s", e_fmi2)
    assert e_ref < ME_BOUND_10S and e_fmi2 < ME_BOUND_10S
    assert 9.5 < (states[-1, 2] - np.pi) / (2 * np.pi) < 10.5  # the tutorial's ten turns


def test_model_exchange_without_root_finding_is_the_fmi2_run(pendulum3, me2, ref10):
    """The same run with the event indicator hidden from fmpy (numberOfEventIndicators = 0,
    as in FMI 2.0): CVode takes the FMI 2.0 run's steps, and the FMU's equations give the
    same numbers; the reference within test_model_exchange.py's bounds."""
    g, ref = ref10
    md = read_model_description(str(pendulum3))
    md.numberOfEventIndicators = 0
    me3 = _me(pendulum3, model_description=md)
    assert np.array_equal(me3["time"], me2["time"])
    assert np.abs(_states(me3) - _states(me2)).max() <= LIKE
    keep = np.concatenate([[True], np.diff(me3["time"]) != 0])
    err = np.abs(_states(me3, keep) - ref)
    assert err.max() < ME_BOUND_10S and err[:1001].max() < ME_BOUND_1S


# ---- intermediate update through fmpy ----------------------------------------------------


class Updates:
    """fmpy's intermediate-update callback: records the times, asks for an early return
    at the update number `stop_at` (from 0) of every step."""

    def __init__(self, stop_at=None):
        self.times, self.stop_at, self.in_step = [], stop_at, 0

    def __call__(self, env, t, set_requested, get_allowed, finished, can_return, early, at):
        self.times.append(t)
        if self.stop_at is not None and self.in_step == self.stop_at and can_return:
            early[0], at[0] = True, t
        self.in_step += 1


class Log:
    def __init__(self):
        self.messages = []

    def __call__(self, env, status, category, message):
        self.messages.append(message.decode())


def _slave(fmu, name, early_return=False, updates=None, log=None, unzipdir=None):
    md = read_model_description(str(fmu))
    s = FMU3Slave(
        guid=md.guid,
        unzipDirectory=unzipdir or extract(str(fmu)),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    s.instantiate(
        loggingOn=log is not None,
        earlyReturnAllowed=early_return,
        logMessage=log,
        intermediateUpdate=updates,
    )
    return s, {v.name: v.valueReference for v in md.modelVariables}


def _work(messages):
    """(internal steps, rejected) from the work the FMU logs at termination."""
    line = next(m for m in reversed(messages) if "the integrator's work: " in m)
    steps = int(re.search(r"(\d+) internal steps", line).group(1))
    rejected = int(re.search(r"(\d+) of the internal steps rejected", line).group(1))
    return steps, rejected


def test_one_intermediate_update_per_accepted_internal_step(pendulum3, figures):
    updates, log = Updates(), Log()
    s, vr = _slave(pendulum3, "updates", updates=updates, log=log)
    try:
        s.enterInitializationMode(startTime=0.0)
        s.exitInitializationMode()
        counts = []
        for k in range(1000):
            s.setFloat64([vr["F"]], [1000.0 if k == 0 else 0.0])
            before = len(updates.times)
            _, _, early, last = s.doStep(k * H, H)
            assert not early and last == pytest.approx((k + 1) * H, abs=1e-15)
            inside = updates.times[before:]
            assert inside and np.all(np.diff([k * H, *inside]) > 0), k
            assert inside[-1] == pytest.approx((k + 1) * H, abs=1e-15)
            counts.append(len(inside))
        s.terminate()
        steps, rejected = _work(log.messages)
    finally:
        s.freeInstance()
        shutil.rmtree(s.unzipDirectory, ignore_errors=True)
    figures("FMI 3.0 intermediate updates over 1 s", sum(counts), "{}")
    assert sum(counts) == steps - rejected, (sum(counts), steps, rejected)


def test_an_early_return_asked_in_the_callback_is_honoured(pendulum3):
    updates = Updates(stop_at=2)
    s, vr = _slave(pendulum3, "early", early_return=True, updates=updates)
    try:
        s.enterInitializationMode(startTime=0.0)
        s.exitInitializationMode()
        s.setFloat64([vr["F"]], [1000.0])
        _, terminate, early, last = s.doStep(0.0, H)
        assert early and not terminate
        assert len(updates.times) == 3 and last == updates.times[2] < H
        assert s.getFloat64([vr["time"]]) == [last]
    finally:
        s.terminate()
        s.freeInstance()
        shutil.rmtree(s.unzipDirectory, ignore_errors=True)


# ---- early return at the bound -----------------------------------------------------------

PHI_MAX = 0.5  # rad


def _crossing_by_scipy():
    """Where |phi| first reaches PHI_MAX after the tutorial's pulse: scipy's solve_ivp
    (DOP853, 1e-13) with an event function on the reference's equations."""
    pulse = R.simulate((0.0, 0.0, np.pi, 0.0), ((0.0, H, 1000.0),), np.array([H]))
    y1 = np.asarray(pulse)[-1]

    def free(t, y):  # F = 0 after the pulse
        xdd, thdd = R.accelerations(*y, 0.0)
        return (y[1], xdd, y[3], thdd)

    def bound(t, y):  # theta - pi stays in (-pi, pi) until the crossing
        return PHI_MAX - abs(y[2] - np.pi)

    bound.terminal = True
    sol = solve_ivp(free, (H, 5.0), y1, "DOP853", events=bound, rtol=1e-13, atol=1e-13)
    (t_event,) = sol.t_events[0]
    return t_event


def test_early_return_at_the_bound_is_where_scipy_finds_it(pendulum3, figures):
    s, vr = _slave(pendulum3, "bound", early_return=True)
    try:
        s.setFloat64([vr["phiMax"]], [PHI_MAX])
        s.enterInitializationMode(startTime=0.0)
        s.exitInitializationMode()
        s.setFloat64([vr["F"]], [1000.0])
        assert s.doStep(0.0, H)[2] is False
        s.setFloat64([vr["F"]], [0.0])
        t = H
        for _ in range(50):
            _, terminate, early, last = s.doStep(t, 0.1)
            if early:
                break
            t += 0.1
        assert early and terminate, "no early return at the bound"
        phi = s.getFloat64([vr["phi"]])[0]
    finally:
        s.terminate()
        s.freeInstance()
        shutil.rmtree(s.unzipDirectory, ignore_errors=True)
    crossing = _crossing_by_scipy()
    figures("FMI 3.0 early return |lastSuccessfulTime - solve_ivp event| [s]", abs(last - crossing))
    figures("FMI 3.0 early return ||phi| - phiMax| [rad]", abs(abs(phi) - PHI_MAX))
    assert t < last < t + 0.1
    assert abs(last - crossing) < 1e-9
    assert abs(abs(phi) - PHI_MAX) < 1e-9


# ---- the closed loop -------------------------------------------------------------------

MEASURED, RECORD = master.MEASURED, master.RECORD


def closed_loop3(h=H, t_end=10.0):
    """pendulum_fmu.master.run's default experiment (Jacobi coupling in dependency order,
    initial propagation, theta(0) = THETA0, the r step) on FMU3Slave: rows (t, *RECORD, F)."""
    pend, pv = _slave(paths.pendulum_fmu3(), "pendulum")
    ctrl, cv = _slave(paths.controller_fmu3(), "controller")
    get = lambda s, v, names: s.getFloat64([v[n] for n in names])  # noqa: E731
    n, k_step = int(round(t_end / h)), int(round(R_STEP_TIME / h))
    rows = np.full((n + 1, len(RECORD) + 1), np.nan)
    try:
        pend.setFloat64([pv["theta"]], [THETA0])
        ctrl.setFloat64([cv["r"]], [R_STEP if k_step <= 0 else 0.0])
        for s in (pend, ctrl):
            s.enterInitializationMode(startTime=0.0, stopTime=t_end)
        ctrl.setFloat64([cv[m] for m in MEASURED], get(pend, pv, MEASURED))
        pend.setFloat64([pv["F"]], get(ctrl, cv, ["F"]))
        for s in (pend, ctrl):
            s.exitInitializationMode()
        for k in range(n + 1):
            if k == k_step:
                ctrl.setFloat64([cv["r"]], [R_STEP])
            ctrl.setFloat64([cv[m] for m in MEASURED], get(pend, pv, MEASURED))
            pend.setFloat64([pv["F"]], get(ctrl, cv, ["F"]))
            rows[k] = get(pend, pv, [*RECORD, "F"])
            if k < n:
                for s in (pend, ctrl):
                    s.doStep(k * h, h)
    finally:
        for s in (pend, ctrl):
            s.terminate()
            s.freeInstance()
            shutil.rmtree(s.unzipDirectory, ignore_errors=True)
    return rows


def test_closed_loop_is_the_fmi2_closed_loop(figures):
    _need(paths.pendulum_fmu3(), paths.controller_fmu3(), paths.controller_fmu())
    rows3 = closed_loop3()
    run2 = master.run(h=H, t_end=10.0)
    assert run2.status == "ok", run2.message
    worst = 0.0
    for i, name in enumerate((*RECORD, "F")):
        d = np.abs(rows3[:, i] - getattr(run2, name)).max()
        worst = max(worst, d)
        assert d <= LIKE, (name, d)
    figures("FMI 3.0 vs FMI 2.0 closed loop (own master) max difference", worst)
    # and it is the closed loop: x settles at the reference r = 0.2 m
    assert abs(rows3[-1, 0] - R_STEP) < 2e-2


def test_closed_loop_helper_can_fail():
    """Negative control: without the initial propagation of F the runs differ."""
    run2 = master.run(h=H, t_end=0.2, init_propagation=False)
    rows3 = closed_loop3(t_end=0.2)
    assert np.abs(rows3[:, 0] - run2.x).max() > LIKE
