"""The package and the FMI interface: validation, the model description against
the contract and against the binary, status queries, reset, discard."""

from __future__ import annotations

import math
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from pendulum_fmu import reference as R
from pendulum_fmu.angles import phi_of
from pendulum_fmu.experiments import grid, tutorial_F
from pendulum_fmu.fmu import DISCARD, ERROR, LOGBOOK, OK, STATUS_NAMES, WARNING
from support.probes import set_status

# ---- the package ------------------------------------------------------------


def test_validate_fmu_reports_no_problems(fmu_file):
    problems = validate_fmu(str(fmu_file))
    assert problems == [], "validate_fmu problems:\n" + "\n".join(problems)


def test_archive_layout(fmu_file):
    with zipfile.ZipFile(fmu_file) as z:
        names = z.namelist()
        assert z.testzip() is None
        infos = z.infolist()
    assert "modelDescription.xml" in names
    assert "binaries/linux64/InvertedPendulum.so" in names
    assert "documentation/index.html" in names
    assert not [n for n in names if "\\" in n]
    assert all(i.compress_type in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED) for i in infos)


def test_simulate_fmu_runs_with_defaults(fmu_file):
    r = fmpy.simulate_fmu(str(fmu_file))  # fmpy's defaults, validate=True
    assert r["time"][0] == 0.0
    assert r["time"][-1] == pytest.approx(10.0)
    for n in ("x", "v", "theta", "omega", "phi"):
        assert np.all(np.isfinite(r[n]))
    # no input: the upright pendulum starts at rest
    assert r["theta"][0] == math.pi and r["x"][0] == 0.0


def test_model_description_contract(model):
    md = model.md
    assert md.fmiVersion == "2.0"
    cs = md.coSimulation
    assert cs.modelIdentifier == "InvertedPendulum"
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.providesDirectionalDerivative
    # input derivatives (fmi2SetRealInputDerivatives) and output derivatives up to order 2
    assert cs.canInterpolateInputs
    assert cs.maxOutputDerivativeOrder == 2
    assert not getattr(cs, "canRunAsynchronuously", False)
    # one binary, both interfaces
    me = md.modelExchange
    assert me is not None and me.modelIdentifier == "InvertedPendulum"
    assert me.providesDirectionalDerivative
    assert me.canGetAndSetFMUstate and me.canSerializeFMUstate
    ex = md.defaultExperiment
    assert float(ex.startTime) == 0.0 and float(ex.stopTime) == 10.0
    assert float(ex.stepSize) == 0.001
    assert 0 < float(ex.tolerance) <= 1e-8
    v = model.vars
    expect = {  # name: (causality, variability, initial)
        "time": ("independent", "continuous", None),
        "F": ("input", "continuous", None),
        "x": ("output", "continuous", "exact"),
        "v": ("output", "continuous", "exact"),
        "theta": ("output", "continuous", "exact"),
        "omega": ("output", "continuous", "exact"),
        "phi": ("output", "continuous", "calculated"),
        "a": ("local", "continuous", "calculated"),
        "alpha": ("local", "continuous", "calculated"),
        "N": ("local", "continuous", "calculated"),
        "P": ("local", "continuous", "calculated"),
    }
    for p in ("M", "m", "b", "l", "I", "g", "solver", "fixedStep"):
        expect[p] = ("parameter", "fixed", "exact")
    for name, (caus, var, init) in expect.items():
        assert name in v, f"variable {name} missing"
        sv = v[name]
        assert sv.causality == caus, f"{name}: causality {sv.causality}"
        assert sv.variability == var, f"{name}: variability {sv.variability}"
        if init is not None:
            assert sv.initial == init, f"{name}: initial {sv.initial}"
    # start values of model.md
    starts = {
        "F": 0.0,
        "x": 0.0,
        "v": 0.0,
        "theta": math.pi,
        "omega": 0.0,
        "M": 0.5,
        "m": 0.2,
        "b": 0.1,
        "l": 0.3,
        "I": 0.006,
        "g": 9.8,
        "fixedStep": 0.001,
    }
    for name, val in starts.items():
        assert float(v[name].start) == val, f"{name} start {v[name].start}"
    assert v["solver"].type == "Enumeration" and int(v["solver"].start) == 5
    solver_t = v["solver"].declaredType
    assert solver_t.name == "Solver"
    items = {int(i.value): i.name for i in solver_t.items}
    assert items == {
        1: "DormandPrince45",
        2: "RK4",
        3: "Rosenbrock23",
        4: "DOP853",
        5: "Automatic",
    }
    units = {"F": "N", "x": "m", "v": "m/s", "theta": "rad", "omega": "rad/s", "N": "N", "P": "N"}
    for name, u in units.items():
        unit = v[name].unit or getattr(v[name].declaredType, "unit", None)
        assert unit == u, f"{name}: unit {unit}"
    # value references unique per type
    seen = {}
    for sv in md.modelVariables:
        t = "Integer" if sv.type == "Enumeration" else sv.type
        key = (t, sv.valueReference)
        assert key not in seen, f"{sv.name} and {seen.get(key)} share value reference {key}"
        seen[key] = sv.name


# ---- XML and binary agree ------------------------------------------------------


def test_guid_checked_by_binary(model, sim_factory):
    s = sim_factory()
    s.init(stop=1.0)  # the XML's GUID works
    g = model.guid
    i = next(i for i, ch in enumerate(g) if ch.isalnum())
    bad = g[:i] + ("1" if g[i] != "1" else "2") + g[i + 1 :]
    with pytest.raises(Exception, match="Failed to instantiate"):
        sim_factory(guid=bad)


def test_start_values_reported_by_binary(model, sim_factory):
    s = sim_factory()
    s.setup(stop=10.0)
    s.fmu.enterInitializationMode()
    mismatches = []
    checked = 0
    for sv in model.md.modelVariables:
        if sv.start is None or sv.type == "String":
            continue
        got = s.get(sv.name)[0]
        want = model.start(sv.name)
        checked += 1
        if got != want:
            mismatches.append(f"{sv.name}: binary {got!r}, XML {sv.start!r}")
    assert checked >= 13
    assert not mismatches, "start values differ:\n" + "\n".join(mismatches)


def _allowed(sv, state):
    """May sv be set in state (FMI 2.0 CS state table)?  None: not asserted."""
    if sv.causality == "independent" or sv.variability == "constant":
        return False
    if state == "instantiated":
        if sv.causality == "input":
            return None  # formally not allowed since 2.0.1, commonly accepted
        return sv.initial in ("exact", "approx")
    if state == "init":
        return sv.causality == "input" or sv.initial == "exact"
    return sv.causality == "input" or (sv.causality == "parameter" and sv.variability == "tunable")


@pytest.mark.parametrize("state", ["instantiated", "init", "stepComplete"])
def test_set_permissions_follow_the_xml(model, sim_factory, state):
    s = sim_factory()
    if state != "instantiated":
        s.setup(stop=10.0)
        s.fmu.enterInitializationMode()
        if state == "stepComplete":
            s.exit_init()
    wrong = []
    for sv in model.md.modelVariables:
        if sv.type == "String":
            continue
        allowed = _allowed(sv, state)
        if allowed is None:
            continue
        value = model.start(sv.name) if sv.start is not None else 0.0
        if sv.type in ("Integer", "Enumeration", "Boolean"):
            value = int(value)
        mark = LOGBOOK.mark()
        st = set_status(s, sv.name, value)
        if allowed and st != OK:
            wrong.append(
                f"{sv.name} ({sv.causality}/{sv.variability}/{sv.initial}): "
                f"refused with {STATUS_NAMES.get(st)}"
            )
        if not allowed:
            if st != ERROR:
                wrong.append(
                    f"{sv.name} ({sv.causality}/{sv.variability}/{sv.initial}): "
                    f"accepted ({STATUS_NAMES.get(st)})"
                )
            elif not LOGBOOK.since(mark, s.name):
                wrong.append(f"{sv.name}: refused without a log message")
    assert not wrong, f"in {state}:\n" + "\n".join(wrong)
    # the instance is still good: finish and compare a short run with the reference
    if state == "instantiated":
        s.setup(stop=10.0)
        s.fmu.enterInitializationMode()
    if state != "stepComplete":
        s.exit_init()
    g = grid(1e-3, 0.5)
    y = s.run(g, F=tutorial_F)
    assert np.abs(y - R.tutorial(g)).max() < 1e-7


# ---- status queries ---------------------------------------------------------------


def test_last_successful_time_and_terminated(sim_factory):
    s = sim_factory()
    s.init(stop=10.0)
    t = 0.0
    for h in [1e-3] * 5 + [0.1, 0.25, 0.013, 1e-6, 0.5] + [1e-3] * 3:
        s.step(t, h)
        expected = t + h
        t = expected
        lst = s.fmu.getRealStatus(2)  # fmi2LastSuccessfulTime
        assert abs(lst - expected) <= 2 * np.spacing(expected), (lst, expected)
        assert s.fmu.getBooleanStatus(3) is False  # fmi2Terminated


def test_stop_time_reached_with_rounding(sim_factory):
    """Steps of 0.1 accumulate to 0.30000000000000004 > 0.3: that is rounding,
    not a step past the stop time."""
    s = sim_factory()
    s.init(stop=0.3)
    t = 0.0
    for _ in range(3):
        s.step(t, 0.1)
        t += 0.1
    assert t > 0.3
    with pytest.raises(FMICallException) as e:
        s.step(t, 0.1)
    assert e.value.status == ERROR
    assert s.fmu.getRealStatus(2) == pytest.approx(0.3, abs=1e-15)


def test_reset_gives_a_fresh_instance(model, sim_factory):
    g = grid(1e-3, 1.0)
    fresh = sim_factory()
    fresh.init(stop=1.0)
    want = fresh.run(g, F=tutorial_F)
    s = sim_factory()
    s.init(stop=1.0, theta=2.0, M=1.0)
    s.run(grid(1e-3, 0.3), F=lambda k, t: 3.0)
    s.fmu.reset()
    s.init(stop=1.0)
    assert np.array_equal(s.run(g, F=tutorial_F), want)
    # reset after an error
    st = s.raw("fmi2DoStep", s.c, 1.0, -1.0, 1)
    assert st == ERROR
    s.fmu.reset()
    s.init(stop=1.0)
    assert np.array_equal(s.run(g, F=tutorial_F), want)


@pytest.mark.parametrize("solver", [1, 2])
def test_non_finite_state_gives_discard(model, sim_factory, solver):
    """An enormous (finite) force overflows the state inside doStep: fmi2Discard,
    and fmi2LastSuccessfulTime tells where the FMU stopped."""
    s = sim_factory()
    s.init(stop=10.0, solver=solver)
    g = grid(1e-3, 0.1)
    s.run(g, F=tutorial_F)
    t, h = g[-1], 1e-3
    s.set(F=1e300)
    mark = LOGBOOK.mark()
    st = s.raw("fmi2DoStep", s.c, t, h, 1)
    assert st == DISCARD, f"doStep returned {STATUS_NAMES.get(st, st)}"
    msgs = [e for e in LOGBOOK.since(mark, s.name) if e[1] == DISCARD]
    assert msgs, f"no discard message logged: {LOGBOOK.since(mark)}"
    lst = s.fmu.getRealStatus(2)
    assert t <= lst < t + h, (t, lst)
    s.fmu.getBooleanStatus(3)  # answers (OK status), value up to the FMU
    # the instance can be reset and used again
    s.fmu.reset()
    s.init(stop=1.0)
    g1 = grid(1e-3, 1.0)
    y = s.run(g1, F=tutorial_F)
    assert np.abs(y - R.tutorial(g1)).max() < 1e-7


def test_types_platform_and_version(sim_factory):
    s = sim_factory()
    assert s.fmu.getTypesPlatform() == "default"
    assert s.fmu.getVersion() == "2.0"


def test_debug_logging_switch(sim_factory):
    s = sim_factory()
    s.fmu.setDebugLogging(True, [])
    s.fmu.setDebugLogging(False, [])
    cats = [
        c[0] if isinstance(c, tuple) else getattr(c, "name", c)
        for c in (s.model.md.logCategories or [])
    ]
    if cats:
        s.fmu.setDebugLogging(True, cats)
    st = s.raw("fmi2SetDebugLogging", s.c, 1, 1, (fmpy.fmi2.fmi2String * 1)(b"noSuchCategory"))
    assert st in (OK, WARNING, ERROR)
    s.init(stop=1.0)
    s.step(0.0, 1e-3)


# ---- more of the experiment set-up ---------------------------------------------------


def test_phi_wrapping_at_the_seam(sim_factory):
    """phi = theta - pi wrapped to [-pi, pi), also right at and next to the seam,
    read in initialization mode (outputs may be read there)."""
    two_pi = 2 * math.pi
    thetas = [0.0, math.pi, -math.pi, two_pi, 3 * math.pi, -3 * math.pi, 100.0, -100.0, 1e3]
    for k in (0, 1, 2, 5, -1, -3):
        seam = math.pi + math.pi + two_pi * k  # theta - pi = pi + 2 k pi
        thetas += [seam, math.nextafter(seam, -math.inf), math.nextafter(seam, math.inf)]
    bad = []
    for th in thetas:
        s = sim_factory()
        s.setup(stop=10.0)
        s.set(theta=th)
        s.fmu.enterInitializationMode()
        phi = s.get("phi")[0]
        want = float(phi_of(th))
        d = abs(phi - want)
        d = min(d, two_pi - d)
        if not (-math.pi <= phi < math.pi) or d > 1e-12 * max(1.0, abs(th)):
            bad.append(f"theta={th!r}: phi={phi!r}, expected {want!r}")
        s.free()
    assert not bad, "\n".join(bad)


def test_undefined_tolerance_means_default_experiment_tolerance(model, sim_factory):
    g = grid(0.1, 10.0)
    runs = []
    for tol in (None, model.default_tolerance):
        s = sim_factory()
        s.init(tolerance=tol, stop=10.0, theta=2.5, v=0.2)
        runs.append(s.run(g))
    assert np.array_equal(runs[0], runs[1])


def test_nonzero_start_time(sim_factory):
    """The system is autonomous: starting at t = 5 s is the same motion shifted."""
    s = sim_factory()
    s.init(start=5.0, stop=7.0, theta=2.5)
    g = 5.0 + np.arange(2001) * 1e-3
    y = s.run(g, F=tutorial_F)
    ref = R.simulate((0.0, 0.0, 2.5, 0.0), ((0.0, 1e-3, 1000.0), (1e-3, 2.0, 0.0)), g - 5.0)
    assert np.abs(y - ref).max() < 1e-7
    assert s.fmu.getRealStatus(2) == pytest.approx(7.0, abs=1e-12)


def test_without_stop_time_runs_past_default_stop(sim_factory):
    s = sim_factory()
    s.init(stop=None, theta=2.5)
    g = grid(0.5, 12.0)
    y = s.run(g)
    ref = R.simulate((0.0, 0.0, 2.5, 0.0), ((0.0, 12.0, 0.0),), g)
    assert np.abs(y - ref).max() < 1e-6


def test_piecewise_input_and_uneven_steps_match_reference(sim_factory, figures):
    """A seeded random force, constant over random communication steps.  The
    violently forced swing amplifies local errors: at the default tolerance
    1e-9 scipy's own RK45 ends up ~5e-6 off on this run, so the bound is 1e-5
    (the FMU's error shrinks in proportion to the tolerance)."""
    rng = np.random.default_rng(2024)
    h = rng.uniform(1e-3, 0.08, 200)
    g = np.concatenate([[0.0], np.cumsum(h)])
    Fs = rng.uniform(-20, 20, h.size)
    s = sim_factory()
    s.init(stop=float(g[-1]) + 1.0, theta=2.0, omega=-1.0)
    y = s.run(g, F=lambda k, t: float(Fs[k]))
    segs = tuple((float(g[k]), float(g[k + 1]), float(Fs[k])) for k in range(h.size))
    ref = R.simulate((0.0, 0.0, 2.0, -1.0), segs, g)
    e = np.abs(y - ref).max()
    figures(f"random F, uneven steps (200 steps to {g[-1]:.1f} s): max error", e)
    assert e < 1e-5


def test_rk4_step_not_dividing_the_communication_step(sim_factory):
    """fixedStep 1 ms with 1.5 ms communication steps: RK4 still lands on the
    communication points and stays accurate."""
    s = sim_factory()
    s.init(stop=10.0, solver=2, fixedStep=1e-3, theta=0.5)
    g = np.arange(2001) * 1.5e-3
    y = s.run(g)
    assert s.fmu.getRealStatus(2) == g[-1]
    ref = R.simulate((0.0, 0.0, 0.5, 0.0), ((0.0, float(g[-1]), 0.0),), g)
    assert np.abs(y - ref).max() < 1e-6


def test_fmu_state_carries_parameters_and_solver(model, sim_factory):
    a = sim_factory()
    a.init(stop=10.0, M=1.0, l=0.5, solver=2, fixedStep=5e-4, theta=2.0)
    g = grid(1e-3, 2.0)
    a.run(g[:1001], F=lambda k, t: 2.0)
    st = a.get_state()
    blob = a.serialize(st)
    a.free_state(st)
    want = a.run(g, F=None, start_index=1000)
    b = sim_factory()
    b.init(stop=10.0)  # default parameters and solver
    st = b.deserialize(blob)
    b.set_state(st)
    b.free_state(st)
    assert b.get("M", "l", "fixedStep", "F") == [1.0, 0.5, 5e-4, 2.0]
    assert b.get("solver") == [2]
    got = b.run(g, F=None, start_index=1000)
    assert np.array_equal(got, want)


def test_simulate_fmu_ends_at_a_discard(fmu_file, tmp_path):
    """fmpy retries a discarded step forever unless fmi2Terminated is true: the
    FMU must let simulate_fmu end (run in a subprocess with a time limit)."""
    import subprocess
    import sys

    code = f"""
from pendulum_fmu.experiments import input_table, simulate
sig = input_table("F", [(0.0, 0.0), (0.5, 0.0), (0.5, 1e300), (10.0, 1e300)])
try:
    r = simulate({str(fmu_file)!r}, input=sig, output=["x", "theta"])
    print("END", repr(float(r["time"][-1])))
except Exception as e:
    print("RAISED", type(e).__name__, e)
"""
    try:
        r = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, timeout=120
        )
    except subprocess.TimeoutExpired:
        pytest.fail(
            "simulate_fmu did not return after the FMU discarded a step (fmpy retries "
            "forever when fmi2Terminated is false)"
        )
    assert r.returncode == 0, r.stdout + r.stderr
    line = [ln for ln in r.stdout.splitlines() if ln.startswith(("END", "RAISED"))]
    assert line and line[-1].startswith("END"), r.stdout + r.stderr
    assert float(line[-1].split()[1]) == pytest.approx(0.5, abs=2e-3)


def test_log_events_as_the_xml_describes(model, sim_factory):
    """The XML's LogCategories promise logEvents messages for instantiation,
    initialization, termination, reset and FMU-state events: with debug logging
    on, each of these calls must produce a logEvents message."""
    cats = {c.name: (c.description or "") for c in model.md.logCategories}
    assert "logEvents" in cats
    s = sim_factory(logging_on=True)
    events = {}

    def count(label, fn):
        mark = LOGBOOK.mark()
        fn()
        events[label] = [e for e in LOGBOOK.since(mark, s.name) if e[2] == "logEvents"]

    count("setup+initialization", lambda: s.init(stop=1.0))
    s.step(0.0, 1e-3)
    holder = {}
    count("fmi2GetFMUstate", lambda: holder.setdefault("st", s.get_state()))
    count("fmi2SetFMUstate", lambda: s.set_state(holder["st"]))
    count("fmi2SerializeFMUstate", lambda: holder.setdefault("b", s.serialize(holder["st"])))
    count("fmi2DeSerializeFMUstate", lambda: holder.setdefault("st2", s.deserialize(holder["b"])))
    s.free_state(holder["st"])
    s.free_state(holder["st2"])
    count("fmi2Terminate", s.fmu.terminate)
    count("fmi2Reset", s.fmu.reset)
    desc = cats["logEvents"].lower()
    wanted = ["setup+initialization"]
    if "termination" in desc or "terminat" in desc:
        wanted.append("fmi2Terminate")
    if "reset" in desc:
        wanted.append("fmi2Reset")
    if "state" in desc:
        wanted += [
            "fmi2GetFMUstate",
            "fmi2SetFMUstate",
            "fmi2SerializeFMUstate",
            "fmi2DeSerializeFMUstate",
        ]
    silent = [w for w in wanted if not events[w]]
    assert not silent, (
        f"logEvents is described as {cats['logEvents']!r}, but these calls logged "
        f"nothing under it: {silent}"
    )


def test_tiny_fixed_step_does_not_hang(fmu_file, model):
    """RK4 with fixedStep 1e-15 over a 1 s communication step would need 1e15
    internal steps: the FMU must give up (Discard or Error, with the last
    successful time) instead of hanging.  Subprocess with a time limit."""
    import subprocess
    import sys

    code = f"""
from pendulum_fmu.fmu import Model
m = Model(None, unzipdir={str(model.unzipdir)!r})
s = m.instance()
s.init(stop=10.0, solver=2, fixedStep=1e-15)
st = s.raw("fmi2DoStep", s.c, 0.0, 1.0, 1)
print("STATUS", st, repr(s.fmu.getRealStatus(2)) if st == 2 else "")
"""
    try:
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail("doStep with fixedStep = 1e-15 did not return within 60 s")
    assert r.returncode == 0, r.stdout + r.stderr
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("STATUS")][-1].split()
    assert int(line[1]) in (DISCARD, ERROR), r.stdout
    if int(line[1]) == DISCARD:
        assert 0.0 <= float(line[2]) < 1.0
