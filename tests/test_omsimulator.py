"""The FMUs and ClosedLoop.ssp under OMSimulator 3.0.0-111 (OpenModelica's co-simulation
engine), through its command line (bin/OMSimulator running a Lua script, an .fmu or an .ssp)
and its Python package (OMSimulator: Capi, SSP).

scripts/importers-toolchain.sh builds it from ../shared/thirdparty (build-omsimulator.sh) into
~/.cache/inverted-pendulum-fmu/omsimulator-3.0.0-111-<key>/; the Python package lives in that
install's lib/x86_64-linux-gnu/OMSimulator/ and is imported here from that path (importlib),
with no sys.path edit.

How OMSimulator runs (its src/OMSimulatorLib/SystemWC.cpp, SystemSC.cpp, read for these tests;
docs/platforms.md has the quirks): a "wc" system steps its Co-Simulation FMUs by the fixed step,
time += step, and stepUntil(t) steps while the time is below t (so the tests step to the same
sums: one step per call), then copies every connection in the order of its dependency graph:
the controller's F follows the pendulum's outputs at once, F on [t_k, t_k+1] = law(y(t_k)),
the zero-order hold of pendulum_fmu.reference.zoh (no delay), as the project's own master.  It
passes its tolerance (default 1e-4) to an FMI 2.0 FMU's fmi2SetupExperiment, so the tests set
the pendulum's 1e-9.  An "sc" system integrates Model Exchange FMUs with SUNDIALS CVODE (BDF),
created once at initialization and re-initialized only at an event the FMU reports.

- test_omsimulator_cs_tutorial_matches_reference: the tutorial (F = 1000 N on the first 1 ms
  step, then 0, 10 s) through the command line, FMI 2.0 and 3.0, against the scipy reference:
  max |dx|, |dtheta| < 1e-8 (measured 3.7e-10); the Python API's run is bit-identical; without
  a tolerance set the FMI 2.0 run is off by about 1e-3 (OMSimulator's 1e-4 reached the FMU).
- test_omsimulator_me_free_motion_matches_reference: Model Exchange, FMI 2.0, CVODE: free
  motion from theta = 2.5 rad against the reference, converging with CVODE's tolerance.
- test_omsimulator_refuses_fmi3_model_exchange: "Unsupported FMI version: 3" in an sc system.
- The pulse in Model Exchange (issue 30's investigation): test_omsimulator_me_derivatives_
  follow_the_input: the FMU's der(v) and der(omega), read through OMSimulator right after F is
  set, are the reference's accelerations at the new force; test_omsimulator_me_pulse_in_one_
  run_overruns_the_edge: F set and cleared between stepUntil calls of one run lasts until the
  end of CVODE's step across 1 ms (x(10) and theta(10) between the references of 1 ms and
  1 ms + the maximum step); test_omsimulator_me_pulse_restarted_at_the_edge_matches_reference:
  the right way, two runs with a fresh CVODE at the edge, agrees to CVODE's error.
- test_omsimulator_ssp_matches_the_reference_of_its_coupling: ClosedLoop.ssp imported as it
  is (SSP(path).instantiate(): its parameter set applied, theta(0) = pi + 0.1), r = 0.2 from
  1 s: caught and settled; the zero-order-hold reference to 1e-8 and the one-step-delay one
  off by O(h); the own master to the FMU's error at 1 ms and bit for bit at 1/1024 s.
- test_omsimulator_algebraic_loop_is_the_initial_unknowns: the loop of size 2 it reports is in
  its initialization graph only, from phi's InitialUnknown without dependencies (FMI 2.0: then
  it depends on every known, F included); with the dependency given the loop is gone and the
  run is bit-identical.
- test_omsimulator_logs_the_fmu_and_survives_a_refused_parameter: the FMU's refusal of M = -1
  arrives in OMSimulator's log as an error in the FMU's words; the process goes on.
- test_omsimulator_checks_of_the_fmus_are_clean (the four FMUs, command line) and
  test_omsimulator_check_of_the_ssp_is_clean (the SSD against the SSP schema, Python package,
  with a broken SSD as negative control); test_omsimulator_command_line_cannot_import_the_ssp
  pins that the command line's importer refuses an SSD without OMSimulator's annotation.

OMSimulator missing skips with a loud reason; FMU_REQUIRE_OMSIMULATOR=1 turns the skip into a
failure.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import re
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from pendulum_fmu import closed_loop as CL
from pendulum_fmu import paths
from pendulum_fmu import reference as R
from pendulum_fmu.angles import phi_of
from pendulum_fmu.experiments import PULSE_AMPLITUDE, PULSE_WIDTH, R_STEP, R_STEP_TIME, THETA0
from support import importers, tools

FLAG = "FMU_REQUIRE_OMSIMULATOR"
VERSION = "3.0.0-111"  # as pinned in scripts/importers-toolchain.sh
H = 1e-3
T_END = R.TUTORIAL_STOP
EXACT = 1e-8  # issue 10: a run against the reference (of its own coupling)
PENDULUMS = {"2.0": paths.pendulum_fmu, "3.0": paths.pendulum_fmu3}
#: the packaged FMUs by model and FMI version
BUILT = {
    "InvertedPendulum": PENDULUMS,
    "StateFeedback": {"2.0": paths.controller_fmu, "3.0": paths.controller_fmu3},
}
STATES = ("x", "v", "theta", "omega")
#: the pendulum's DefaultExperiment tolerance.  A wc system passes its own tolerance to every
#: FMU's fmi2SetupExperiment (default 1e-4, OMSimulator's --tolerance), so it is set.
TOLERANCE = 1e-9


# ---- where OMSimulator is ----------------------------------------------------------------


def install_key() -> str | None:
    """The cache key of scripts/importers-toolchain.sh: the hash of the source tarball and
    then build-omsimulator.sh (shared/thirdparty); None without them."""
    src = tools.shared_thirdparty()
    files = [src / f"OMSimulator-{VERSION}-src.tar.gz", src / "build-omsimulator.sh"]
    if not all(f.is_file() for f in files):
        return None
    return hashlib.sha256(b"".join(f.read_bytes() for f in files)).hexdigest()[:16]


def install_dir() -> Path:
    """$OMSIMULATOR, or the cached build when it is complete (its stamp .complete)."""
    key = install_key()
    cached = tools.cache_dir() / f"omsimulator-{VERSION}-{key}" if key else None
    given = os.environ.get("OMSIMULATOR")
    if given and tools.executable(Path(given) / "bin" / "OMSimulator"):
        return Path(given)
    if (
        cached
        and (cached / ".complete").is_file()
        and tools.executable(cached / "bin" / "OMSimulator")
    ):
        return cached
    where = cached or f"no sources in {tools.shared_thirdparty()}"
    tools.missing(
        FLAG,
        f"OMSIMULATOR {VERSION}",
        f"not found: $OMSIMULATOR, {where} (complete with .complete); "
        "run scripts/importers-toolchain.sh",
    )


@pytest.fixture(scope="module")
def oms_dir() -> Path:
    d = install_dir()
    r = subprocess.run([d / "bin" / "OMSimulator", "--version"], capture_output=True, text=True)
    assert f"OMSimulator v{VERSION}-" in r.stdout, f"{d} is not OMSimulator {VERSION}: {r.stdout}"
    return d


@pytest.fixture(scope="module")
def oms(oms_dir):
    """OMSimulator's Python package, imported from the install (lib/<multiarch>/OMSimulator)."""
    init = next(oms_dir.glob("lib/*/OMSimulator/__init__.py"), None)
    if init is None:
        tools.missing(FLAG, "OMSIMULATOR'S PYTHON PACKAGE", f"no lib/*/OMSimulator in {oms_dir}")
    if "OMSimulator" not in sys.modules:
        spec = importlib.util.spec_from_file_location(
            "OMSimulator", init, submodule_search_locations=[str(init.parent)]
        )
        module = importlib.util.module_from_spec(spec)
        sys.modules["OMSimulator"] = module  # its own modules import OMSimulator.<name>
        spec.loader.exec_module(module)
    return sys.modules["OMSimulator"]


def fmu_of(what) -> str:
    problem = paths.missing(what())
    if problem:
        pytest.fail(problem, pytrace=False)
    return str(what())


# ---- the command line: a Lua script run by bin/OMSimulator ------------------------------


def run_cli(oms_dir, tmp_path, *args, script=None, name="run"):
    """bin/OMSimulator ARGS (and the Lua `script`, written to a file) in tmp_path: the finished
    process, its command line and the seconds it took."""
    cmd = [str(oms_dir / "bin" / "OMSimulator"), *map(str, args)]
    if script is not None:
        (tmp_path / f"{name}.lua").write_text(script)
        cmd.append(str(tmp_path / f"{name}.lua"))
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=tmp_path)
    return r, cmd, time.perf_counter() - t0


def rows(stdout: str) -> np.ndarray:
    """The script's "ROW t x theta" lines, as columns time, x, theta."""
    data = [ln.split()[1:] for ln in stdout.splitlines() if ln.startswith("ROW ")]
    return np.rec.fromarrays(np.array(data, dtype=float).T, names="time,x,theta")


def lua_cs_pulse(fmu: str, tmp_path, stop=T_END, h=H) -> str:
    """The tutorial in a wc system: F = 1000 N set before the first step, 0 after it; a
    ROW line at t = 0 and after each step (t summed as OMSimulator sums it)."""
    n = int(round(stop / h))
    return f"""
oms_setTempDirectory("{tmp_path}")
oms_newModel("m")
oms_addSystem("m.root", oms_system_wc)
oms_addSubModel("m.root.pendulum", "{fmu}")
oms_setResultFile("m", "")
oms_setStopTime("m", {stop!r})
oms_setFixedStepSize("m.root", {h!r})
oms_setTolerance("m.root", {TOLERANCE!r})
oms_instantiate("m")
oms_setReal("m.root.pendulum.F", {PULSE_AMPLITUDE!r})
oms_initialize("m")
local t = 0.0
local function row()
  local x = oms_getReal("m.root.pendulum.x")
  local theta = oms_getReal("m.root.pendulum.theta")
  print(string.format("ROW %.17g %.17g %.17g", t, x, theta))
end
row()
for k = 1, {n} do
  t = t + {h!r}
  oms_stepUntil("m", t)
  if k == 1 then oms_setReal("m.root.pendulum.F", 0.0) end
  row()
end
oms_terminate("m")
oms_delete("m")
"""


# ---- the Python API ----------------------------------------------------------------------


def ok(status, what=""):
    """A Capi call's status (OMSimulator.capi.Status) is ok."""
    assert status.name == "ok", f"OMSimulator {what}: {status}"


def get(oms, cref: str) -> float:
    value, status = oms.Capi.getReal(cref)
    ok(status, f"getReal({cref})")
    return value


def advanced(time: float, target: float, step: float, stop: float) -> float:
    """OMSimulator's time after stepUntil(target) from `time` (Model::stepUntil, SystemWC and
    SystemSC::doStep): steps of min(time + step, stop time) while time < target, the stop
    time first raised to target; so a run can end past target, when the steps do not add up
    to it."""
    stop = max(stop, target)
    while time < target:
        time = min(time + step, stop)
    return time


def new_model(oms, tmp_path, name, system, fmu, start=0.0, stop=T_END, **solver):
    """A model `name` with one system root ("wc" or "sc") holding the FMU as `pendulum`, no
    result file; solver: tolerance, step (the wc step, or CVODE's maximum step)."""
    c = oms.Capi
    ok(c.setTempDirectory(str(tmp_path)), "setTempDirectory")
    ok(c.newModel(name), "newModel")
    ok(c.addSystem(f"{name}.root", {"wc": 1, "sc": 2}[system]), "addSystem")
    ok(c.addSubModel(f"{name}.root.pendulum", fmu), "addSubModel")
    ok(c.setResultFile(name, ""), "setResultFile")
    ok(c.setStartTime(name, start), "setStartTime")
    ok(c.setStopTime(name, stop), "setStopTime")
    if "tolerance" in solver:
        ok(c.setTolerance(f"{name}.root", solver["tolerance"]), "setTolerance")
    if system == "sc" and "step" in solver:
        ok(
            c.setVariableStepSize(f"{name}.root", 1e-6, 1e-12, solver["step"]),
            "setVariableStepSize",
        )
    elif "step" in solver:
        ok(c.setFixedStepSize(f"{name}.root", solver["step"]), "setFixedStepSize")
    ok(c.instantiate(name), "instantiate")


def record(oms, name, names, targets, step, stop, before_step=None, start=0.0):
    """Run model `name` (initialized here) through stepUntil(target) for each target: the
    times OMSimulator reached (advanced()) and the values of `names` (crefs), at the start
    and after each call; before_step(k) runs before the k-th call."""
    ok(oms.Capi.initialize(name), "initialize")
    t, times = start, [start]
    out = [[get(oms, c) for c in names]]
    for k, target in enumerate(targets):
        if before_step:
            before_step(k)
        ok(oms.Capi.stepUntil(name, target), f"stepUntil({target})")
        stop = max(stop, target)  # stepUntil raises the model's stop time to its target
        t = advanced(t, target, step, stop)
        times.append(t)
        out.append([get(oms, c) for c in names])
    return np.array(times), np.array(out)


def summed(start: float, h: float, n: int) -> list[float]:
    """start + h + h + ...: the communication points as OMSimulator's time reaches them."""
    out, t = [], start
    for _ in range(n):
        t += h
        out.append(t)
    return out


def close(oms, name):
    oms.Capi.terminate(name)
    oms.Capi.delete(name)


# ---- the tutorial in Co-Simulation --------------------------------------------------------


def capi_cs_pulse(oms, tmp_path, fmu, **tolerance) -> np.ndarray:
    """lua_cs_pulse through the Python API (tolerance: OMSimulator's default unless given):
    columns time, x, theta."""
    n = int(round(T_END / H))
    new_model(oms, tmp_path, "cs", "wc", fmu, step=H, **tolerance)
    ok(oms.Capi.setReal("cs.root.pendulum.F", PULSE_AMPLITUDE), "setReal(F)")

    def clear(k):
        if k == 1:
            ok(oms.Capi.setReal("cs.root.pendulum.F", 0.0), "setReal(F)")

    try:
        names = ["cs.root.pendulum.x", "cs.root.pendulum.theta"]
        t, rec = record(oms, "cs", names, summed(0.0, H, n), H, T_END, clear)
    finally:
        close(oms, "cs")
    return np.rec.fromarrays([t, rec[:, 0], rec[:, 1]], names="time,x,theta")


@pytest.mark.parametrize("fmi", list(PENDULUMS))
def test_omsimulator_cs_tutorial_matches_reference(oms_dir, oms, tmp_path, figures, fmi):
    fmu = fmu_of(PENDULUMS[fmi])
    r, cmd, secs = run_cli(oms_dir, tmp_path, script=lua_cs_pulse(fmu, tmp_path))
    importers.assert_ran(cmd, r)
    res = rows(r.stdout)
    # one step per stepUntil: t is the sum of the steps, which drifts from k h by up to 1e-12
    assert np.array_equal(res.time, [0.0, *summed(0.0, H, int(round(T_END / H)))])
    err = importers.cs_tutorial_error(res, secs, figures, f"OMSimulator FMI {fmi}")
    assert err < EXACT
    api = capi_cs_pulse(oms, tmp_path, fmu, tolerance=TOLERANCE)
    assert np.array_equal(api.x, res.x) and np.array_equal(api.theta, res.theta)
    # Without a tolerance set: FMI 2.0 gets OMSimulator's own, 1e-4 (fmi2SetupExperiment with
    # toleranceDefined); FMI 3.0 gets none (fmi3EnterInitializationMode, toleranceDefined
    # false) and integrates at its default 1e-9 whatever the system's tolerance is.
    default = capi_cs_pulse(oms, tmp_path, fmu)
    loose = importers.tutorial_run_error(default)
    figures(
        f"OMSimulator FMI {fmi} CS tutorial, OMSimulator's default tolerance, vs reference", loose
    )
    if fmi == "2.0":
        assert loose > 1e-6
    else:
        assert np.array_equal(default.x, res.x) and np.array_equal(default.theta, res.theta)


# ---- Model Exchange: CVODE ------------------------------------------------------------------


class LogFile:
    """OMSimulator's log sent to a file while the block runs (then to stdout again); .text is
    what it wrote."""

    def __init__(self, oms, path: Path, level: int = 0):
        self.oms, self.path, self.level, self.text = oms, path, level, ""

    def __enter__(self):
        ok(self.oms.Capi.setLogFile(str(self.path)), "setLogFile")
        ok(self.oms.Capi.setLoggingLevel(self.level), "setLoggingLevel")
        return self

    def __exit__(self, *exc):
        self.oms.Capi.setLoggingLevel(0)
        self.oms.Capi.setLogFile("")
        self.text = self.path.read_text(errors="replace") if self.path.exists() else ""


def me_run(oms, tmp_path, tolerance, step, targets, start=0.0, values=None, before_step=None):
    """The FMI 2.0 pendulum in an sc system (CVODE at rtol = atol = tolerance, maximum step
    `step`) from `start`, with the start values `values`: times and states (x, v, theta,
    omega) at the start and after each stepUntil(target)."""
    stop = max(targets)
    new_model(
        oms,
        tmp_path,
        "me",
        "sc",
        fmu_of(paths.pendulum_fmu),
        start,
        stop,
        tolerance=tolerance,
        step=step,
    )
    try:
        for name, value in (values or {}).items():
            ok(oms.Capi.setReal(f"me.root.pendulum.{name}", value), f"setReal({name})")
        names = [f"me.root.pendulum.{s}" for s in STATES]
        return record(oms, "me", names, targets, step, stop, before_step, start)
    finally:
        close(oms, "me")


def me_error(Y, ref) -> float:
    """tutorial_error of ME states Y (x, v, theta, omega) against reference states."""
    return importers.tutorial_error({"x": Y[:, 0], "theta": Y[:, 2]}, ref)


#: CVODE at the pendulum's DefaultExperiment tolerance, and 100 times tighter
ME_TOLERANCE, ME_TOLERANCE_FINE = 1e-9, 1e-11
#: CVODE's error at rtol 1e-9 over the 10 s (measured 4.4e-6 for the pulse, 4.6e-6 for the free
#: motion), and how much it must fall at the fine tolerance
ME_BOUND, ME_CONVERGENCE = 2e-5, 20.0
#: the pulse's (restarted) run converges unevenly: 4.4e-6, 1.7e-6, 1.7e-6, 1.2e-7 at rtol
#: 1e-9 to 1e-12 (the upright passes amplify CVODE's local errors), so its fine run is at 1e-12
PULSE_TOLERANCE_FINE = 1e-12
FREE_THETA0 = 2.5  # rad: free motion, F = 0


def test_omsimulator_me_free_motion_matches_reference(oms, tmp_path, figures):
    targets = summed(0.0, H, int(round(T_END / H)))
    errors = {}
    for tol in (ME_TOLERANCE, ME_TOLERANCE_FINE):
        t0 = time.perf_counter()
        t, Y = me_run(oms, tmp_path, tol, H, targets, values={"theta": FREE_THETA0})
        secs = time.perf_counter() - t0
        ref = R.simulate((0.0, 0.0, FREE_THETA0, 0.0), ((0.0, float(t[-1]), 0.0),), t)
        errors[tol] = me_error(Y, ref)
        figures(f"OMSimulator ME CVODE rtol {tol:g} free motion vs scipy reference", errors[tol])
        figures(f"time: OMSimulator ME CVODE rtol {tol:g} free motion (10 s)", f"{secs:.2f} s")
    assert errors[ME_TOLERANCE] < ME_BOUND
    assert errors[ME_TOLERANCE_FINE] < errors[ME_TOLERANCE] / ME_CONVERGENCE


def test_omsimulator_refuses_fmi3_model_exchange(oms, tmp_path):
    """This version's sc system takes FMI 2.0 Model Exchange only; if this fails, it takes
    FMI 3.0 now: test it as the FMI 2.0 pendulum is tested above."""
    with LogFile(oms, tmp_path / "log.txt") as log:
        ok(oms.Capi.newModel("me3"), "newModel")
        ok(oms.Capi.addSystem("me3.root", 2), "addSystem")
        status = oms.Capi.addSubModel("me3.root.pendulum", fmu_of(paths.pendulum_fmu3))
        oms.Capi.delete("me3")
    assert status.name == "error" and "Unsupported FMI version: 3" in log.text, log.text


# ---- Model Exchange: the pulse ------------------------------------------------------------


def me_pulse_in_one_run(oms, tmp_path, tolerance, step):
    """The pulse as a user first writes it: F = 1000 N set before stepUntil(1 ms), 0 after
    it, one run; times and states."""
    assert abs(advanced(0.0, PULSE_WIDTH, step, T_END) - PULSE_WIDTH) < 1e-15  # ends at the edge

    def clear(k):
        if k == 1:
            ok(oms.Capi.setReal("me.root.pendulum.F", 0.0), "setReal(F)")

    targets = summed(0.0, H, int(round(T_END / H)))
    return me_run(
        oms, tmp_path, tolerance, step, targets, values={"F": PULSE_AMPLITUDE}, before_step=clear
    )


def me_pulse_restarted(oms, tmp_path, tolerance, step):
    """The pulse in two runs: [0, 1 ms] with F = 1000 N (the model's stop time is the edge, so
    CVODE's last step ends on it), then a new model from the state reached, at t = 1 ms with
    F = 0 (a fresh CVODE, as at an event); times and states."""
    t1, Y1 = me_run(oms, tmp_path, tolerance, step, [PULSE_WIDTH], values={"F": PULSE_AMPLITUDE})
    assert t1[-1] == PULSE_WIDTH
    targets = summed(PULSE_WIDTH, H, int(round(T_END / H)) - 1)
    start = dict(zip(STATES, map(float, Y1[-1]), strict=True))
    t2, Y2 = me_run(oms, tmp_path, tolerance, step, targets, start=PULSE_WIDTH, values=start)
    assert np.array_equal(Y2[0], Y1[-1])
    return np.concatenate([t1, t2[1:]]), np.concatenate([Y1, Y2[1:]])


def test_omsimulator_me_derivatives_follow_the_input(oms, tmp_path):
    """At the pulse's edge, through OMSimulator: the FMU's a = der(v) and alpha = der(omega)
    are the reference's accelerations at the force just set, 1000 N and then 0: the FMU
    answers the input change at once, its derivatives are not what goes wrong below."""
    new_model(oms, tmp_path, "me", "sc", fmu_of(paths.pendulum_fmu), tolerance=ME_TOLERANCE, step=H)
    try:
        ok(oms.Capi.setReal("me.root.pendulum.F", PULSE_AMPLITUDE), "setReal(F)")
        ok(oms.Capi.initialize("me"), "initialize")
        ok(oms.Capi.stepUntil("me", PULSE_WIDTH), "stepUntil")
        for force in (PULSE_AMPLITUDE, 0.0):
            ok(oms.Capi.setReal("me.root.pendulum.F", force), "setReal(F)")
            y = [get(oms, f"me.root.pendulum.{s}") for s in STATES]
            expected = R.accelerations(*y, force)
            got = (get(oms, "me.root.pendulum.a"), get(oms, "me.root.pendulum.alpha"))
            assert got == pytest.approx(expected, rel=1e-12, abs=1e-12), (force, got, expected)
    finally:
        close(oms, "me")


#: maximum steps of CVODE for the pulse in one run
ONE_RUN_STEPS = (1e-3, 1e-4, 2e-5)


def pulse_end(width: float) -> np.ndarray:
    """The reference's x, v, theta, omega at 10 s after a pulse of 1000 N lasting `width`."""
    segments = ((0.0, width, PULSE_AMPLITUDE), (width, T_END, 0.0))
    return R.simulate((0.0, 0.0, np.pi, 0.0), segments, np.array([0.0, T_END]))[-1]


def test_omsimulator_me_pulse_in_one_run_overruns_the_edge(oms, tmp_path, figures, me_restarted):
    """The pulse set before stepUntil(1 ms) and cleared after it, in one run: OMSimulator's
    CVODE (SystemSC::doStepCVODE: CV_NORMAL, no CVodeSetStopTime) steps past the edge with
    F = 1000 N still set and interpolates back to 1 ms; the input cleared then is no event to
    it, so CVODE is not re-initialized and goes on from its own step beyond the edge, which
    was integrated with the pulse.  So the run is the reference of a pulse longer by less
    than one step of CVODE, which the maximum step bounds: x(10) and theta(10) lie between
    the reference's for 1 ms and for 1 ms + the maximum step, far from CVODE's own error.
    If this fails, OMSimulator restarts CVODE at an input change now: test the one run as the
    restarted one below."""
    t, Y, _ = me_restarted[ME_TOLERANCE]
    restarted = me_error(Y, R.tutorial(t))
    exact = pulse_end(PULSE_WIDTH)
    figures("reference of the tutorial: x(10), theta(10)", f"{exact[0]:.4f} m, {exact[2]:.4f} rad")
    for step in ONE_RUN_STEPS:
        t, Y = me_pulse_in_one_run(oms, tmp_path, ME_TOLERANCE, step)
        error = me_error(Y, R.tutorial(t))
        figures(
            f"OMSimulator ME CVODE pulse in one run, max step {step:g}: max |dx|, |dtheta|; "
            "x(10), theta(10)",
            f"{error:.3e}; {Y[-1, 0]:.4f} m, {Y[-1, 2]:.4f} rad",
        )
        assert error > 100 * restarted, (step, error, restarted)
        longer = pulse_end(PULSE_WIDTH + step)
        for i in (0, 2):  # x, theta: both grow with the pulse's width here
            assert exact[i] < Y[-1, i] <= longer[i], (step, i, exact[i], Y[-1, i], longer[i])


@pytest.fixture(scope="module")
def me_restarted(oms, tmp_path_factory):
    """{tolerance: (times, states, seconds)} of me_pulse_restarted at the maximum step 1 ms."""
    runs = {}
    for tol in (ME_TOLERANCE, PULSE_TOLERANCE_FINE):
        t0 = time.perf_counter()
        t, Y = me_pulse_restarted(oms, tmp_path_factory.mktemp("me"), tol, H)
        runs[tol] = (t, Y, time.perf_counter() - t0)
    return runs


def test_omsimulator_me_pulse_restarted_at_the_edge_matches_reference(me_restarted, figures):
    errors = {}
    for tol, (t, Y, secs) in me_restarted.items():
        errors[tol] = importers.tutorial_run_error({"x": Y[:, 0], "theta": Y[:, 2], "time": t})
        figures(
            f"OMSimulator ME CVODE rtol {tol:g} pulse, restarted at 1 ms, vs scipy reference",
            errors[tol],
        )
        figures(
            f"time: OMSimulator ME CVODE rtol {tol:g} tutorial (10 s, two runs)", f"{secs:.2f} s"
        )
    assert errors[ME_TOLERANCE] < ME_BOUND
    assert errors[PULSE_TOLERANCE_FINE] < errors[ME_TOLERANCE] / ME_CONVERGENCE


# ---- ClosedLoop.ssp ----------------------------------------------------------------------


def run_ssp(oms, ssp: Path, t_end=T_END, tolerance=None, h=None):
    """The SSP as an OMSimulator user runs it (SSP(path).instantiate(): its components,
    connections, parameter set and DefaultExperiment; OMSimulator's default 1 ms step and
    tolerance unless h, tolerance are given), r stepped to 0.2 at 1 s; the times and x, v,
    theta, omega, phi, F after each step."""
    project = oms.SSP(str(ssp))  # kept to the end: its folder holds the extracted FMUs
    model = project.instantiate()  # the model "model", system "root"
    ok(oms.Capi.setResultFile("model", ""), "setResultFile")  # else model_res.mat in the cwd
    if tolerance is not None:
        model.setTolerance(tolerance)
    if h is not None:
        model.setFixedStepSize(h)
    h = h or H
    names = [f"model.root.pendulum.{v}" for v in (*STATES, "phi")] + ["model.root.controller.F"]
    n, k_step = int(round(t_end / h)), int(round(R_STEP_TIME / h))

    def r_step(k):
        if k == k_step:
            ok(oms.Capi.setReal("model.root.controller.r", R_STEP), "setReal(r)")

    try:
        return record(oms, "model", names, summed(0.0, h, n), h, T_END, r_step)
    finally:
        close(oms, "model")


#: a step exact in binary, so that OMSimulator's sums t + h are the grid k h
EXACT_H = 1 / 1024


def test_omsimulator_ssp_matches_the_reference_of_its_coupling(oms, tmp_path, figures):
    ssp = Path(fmu_of(paths.ssp_file))
    t0 = time.perf_counter()
    t, rec = run_ssp(oms, ssp)
    figures("time: OMSimulator ClosedLoop.ssp (10 s at 1 ms)", f"{time.perf_counter() - t0:.2f} s")
    x, phi = rec[:, 0], rec[:, 4]
    assert rec[0, 2] == THETA0  # the SSD's parameter set: theta = pi + 0.1
    late = t >= 4.0
    assert np.abs(phi).max() < 0.2 and np.abs(x[late] - R_STEP).max() < 0.02 * R_STEP
    assert abs(x[-1] - R_STEP) < 1e-6 and abs(phi[-1]) < 1e-6
    # the coupling: the zero-order hold, not libcosim's and Ecos's one-step delay
    errors = {}
    for delay in (0, 1):
        Y = R.zoh(H, T_END, delay=delay)[0]
        errors[delay] = (
            float(np.abs(x - Y[:, 0]).max()),
            float(np.abs(phi - phi_of(Y[:, 2])).max()),
        )
        figures(
            f"[omsimulator ssp] vs zoh reference (delay {delay}): max |dx| [m], max |dphi| [rad]",
            "{:.2e}, {:.2e}".format(*errors[delay]),
        )
    assert max(errors[0]) < EXACT
    assert 1e-5 < errors[1][0] < 2e-3 and 1e-5 < errors[1][1] < 3e-3
    # like with like: the own master couples the same way.  At 1 ms they differ at the FMU's
    # own error (OMSimulator's steps t + h - t differ from h in the last bits, so the FMU's
    # integrator takes other steps); on a grid exact in binary they agree to the bit.
    own = CL.run_own(CL.Experiment(h=H, t_end=T_END))
    dx, dphi = float(np.abs(x - own.x).max()), float(np.abs(phi - own.phi).max())
    figures("[omsimulator ssp] vs [own master] at 1 ms: max |dx|, |dphi|", f"{dx:.1e}, {dphi:.1e}")
    assert dx < EXACT and dphi < EXACT
    _, exact = run_ssp(oms, ssp, t_end=2.0, tolerance=TOLERANCE, h=EXACT_H)
    own = CL.run_own(CL.Experiment(h=EXACT_H, t_end=2.0))
    assert np.array_equal(exact[:, 0], own.x) and np.array_equal(exact[:, 4], own.phi)


# ---- the algebraic loop ------------------------------------------------------------------


def rezipped(src: Path, dst: Path, edit) -> Path:
    """A copy of the zip archive `src` (an FMU or an SSP) in which edit(name, data) gives each
    member's new content."""
    with zipfile.ZipFile(src) as z_in, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as z_out:
        for info in z_in.infolist():
            z_out.writestr(info, edit(info.filename, z_in.read(info)))
    return dst


def index_of(md: bytes, name: str) -> int:
    """The 1-based index of the ScalarVariable `name` of an FMI 2.0 model description."""
    names = re.findall(rb'<ScalarVariable name="([^"]*)"', md)
    return names.index(name.encode()) + 1


def dependency_edges(oms, tmp_path, ssp: Path) -> dict[str, set[tuple[str, str]]]:
    """OMSimulator's three dependency graphs of the imported and initialized SSP
    (oms_exportDependencyGraphs, not wrapped by its Python package: called through its
    library), as sets of edges."""
    import ctypes

    project = oms.SSP(str(ssp))
    project.instantiate()
    try:
        ok(oms.Capi.setResultFile("model", ""), "setResultFile")
        ok(oms.Capi.initialize("model"), "initialize")  # where the graphs are sorted
        lib = oms.Capi.obj
        lib.oms_exportDependencyGraphs.argtypes = [ctypes.c_char_p] * 4
        files = {g: tmp_path / f"{g}.dot" for g in ("initialization", "event", "simulation")}
        status = lib.oms_exportDependencyGraphs(
            b"model.root", *(str(f).encode() for f in files.values())
        )
        assert status == 0, status
    finally:
        close(oms, "model")
    graphs = {}
    for g, f in files.items():
        text = f.read_text()
        labels = dict(re.findall(r'^\s*(\d+) \[label="([^"]*)"', text, re.M))
        edges = re.findall(r"^\s*(\d+) -> (\d+)", text, re.M)
        graphs[g] = {(labels[a], labels[b]) for a, b in edges}
    return graphs


def with_phi_dependencies(fmu: Path, dst: Path) -> Path:
    """The FMI 2.0 pendulum whose InitialUnknown phi lists its one known, theta's start value
    (phi = theta - pi wrapped), instead of no dependencies attribute."""

    def edit(name, data):
        if name != "modelDescription.xml":
            return data
        phi, theta = index_of(data, "phi"), index_of(data, "theta")
        initial = data.index(b"<InitialUnknowns>")
        old = f'<Unknown index="{phi}"/>'.encode()
        assert data.count(old, initial) == 1, "phi's InitialUnknown has dependencies already"
        new = f'<Unknown index="{phi}" dependencies="{theta}"/>'.encode()
        return data[:initial] + data[initial:].replace(old, new)

    return rezipped(fmu, dst, edit)


def test_omsimulator_algebraic_loop_is_the_initial_unknowns(oms, tmp_path, figures):
    ssp = Path(fmu_of(paths.ssp_file))
    # What the pendulum declares: phi's output depends on theta only; its InitialUnknown lists
    # no dependencies, which FMI 2.0 (2.2.8) reads as "depends on every known", F included.
    md = zipfile.ZipFile(paths.pendulum_fmu()).read("modelDescription.xml")
    phi, theta = index_of(md, "phi"), index_of(md, "theta")
    outputs = md[md.index(b"<Outputs>") : md.index(b"</Outputs>")]
    assert f'<Unknown index="{phi}" dependencies="{theta}"/>'.encode() in outputs
    initial = md[md.index(b"<InitialUnknowns>") : md.index(b"</InitialUnknowns>")]
    assert f'<Unknown index="{phi}"/>'.encode() in initial
    # OMSimulator reports the loop on import (Alg. loop, size 2: the connections F and phi) ...
    with LogFile(oms, tmp_path / "log.txt") as log:
        graphs = dependency_edges(oms, tmp_path, ssp)
    assert re.search(r"Alg\. loop \(size 2/\d+\)", log.text), log.text
    # ... in its initialization graph only, where the pendulum's phi depends on its F
    loop_edge = ("pendulum.F", "pendulum.phi")
    assert loop_edge in graphs["initialization"], graphs["initialization"]
    assert not any(a == "pendulum.F" for a, _ in graphs["simulation"] | graphs["event"])
    # With phi's InitialUnknown given its dependency the loop is gone, and the run is the same
    # to the bit: the loop cost KINSOL an iteration at initialization, it changed no value.
    fixed_fmu = with_phi_dependencies(paths.pendulum_fmu(), tmp_path / "InvertedPendulum.fmu")
    fixed = rezipped(
        ssp,
        tmp_path / "ClosedLoop.ssp",
        lambda n, d: fixed_fmu.read_bytes() if n == "resources/InvertedPendulum.fmu" else d,
    )
    with LogFile(oms, tmp_path / "log_fixed.txt") as log_fixed:
        fixed_graphs = dependency_edges(oms, tmp_path, fixed)
    assert "Alg. loop" not in log_fixed.text, log_fixed.text
    assert loop_edge not in fixed_graphs["initialization"]
    t, original = run_ssp(oms, ssp, t_end=2.0)
    _, without_loop = run_ssp(oms, fixed, t_end=2.0)
    assert np.array_equal(original, without_loop)


# ---- logging, a refused parameter ----------------------------------------------------------


def lua_refused_parameter(fmu: str, tmp_path) -> str:
    """M = -1 (the cart's mass must be > 0) set on the pendulum, then, in the same process, a
    second model that runs; prints the statuses and ALIVE with the second model's x."""
    return f"""
oms_setTempDirectory("{tmp_path}")
oms_newModel("bad")
oms_addSystem("bad.root", oms_system_wc)
oms_addSubModel("bad.root.pendulum", "{fmu}")
oms_setResultFile("bad", "")
oms_setReal("bad.root.pendulum.M", -1.0)
local s1 = oms_instantiate("bad")
local s2 = oms_initialize("bad")
print(string.format("STATUS instantiate %d initialize %d M %.17g", s1, s2,
                    (oms_getReal("bad.root.pendulum.M"))))
oms_terminate("bad")
oms_delete("bad")
oms_newModel("good")
oms_addSystem("good.root", oms_system_wc)
oms_addSubModel("good.root.pendulum", "{fmu}")
oms_setResultFile("good", "")
oms_setReal("good.root.pendulum.F", 1.0)
oms_instantiate("good")
oms_initialize("good")
local s3 = oms_stepUntil("good", 0.1)
print(string.format("ALIVE %d %.17g", s3, (oms_getReal("good.root.pendulum.x"))))
oms_terminate("good")
oms_delete("good")
"""


def test_omsimulator_logs_the_fmu_and_survives_a_refused_parameter(oms_dir, tmp_path):
    """The FMU's refusal of M = -1 (fmi2SetReal returns fmi2Error and logs why) arrives in
    OMSimulator's log as an error, in the FMU's words; OMSimulator then goes on: instantiate
    and initialize report ok (it does not pass the start value's failure on), the pendulum
    keeps its M = 0.5, and a second model in the same process runs."""
    script = lua_refused_parameter(fmu_of(paths.pendulum_fmu), tmp_path)
    r, cmd, _ = run_cli(oms_dir, tmp_path, script=script)
    importers.assert_ran(cmd, r)  # the process ran to its end
    out = r.stdout + r.stderr
    refusal = (
        r"^error: +\[fmi2logger\] \[fmi2Error\] pendulum/logStatusError: "
        r"fmi2SetReal: cart mass M = -1"
    )
    assert re.search(refusal, out, re.M), out
    assert re.search(r"^error: .*Failed to set start value for M$", out, re.M), out
    status = re.search(r"^STATUS instantiate (\d) initialize (\d) M (\S+)", out, re.M)
    assert status and status.groups() == ("0", "0", "0.5"), out
    alive = re.search(r"^ALIVE (\d) (\S+)", out, re.M)
    assert alive and alive.group(1) == "0" and float(alive.group(2)) > 0.0, out


# ---- OMSimulator's checks ----------------------------------------------------------------

WARNING_OR_ERROR = re.compile(r"^(?:.*\| )?(warning|error):", re.M)


@pytest.mark.parametrize("fmi", ["2.0", "3.0"])
@pytest.mark.parametrize("model", list(BUILT))
def test_omsimulator_checks_of_the_fmus_are_clean(oms_dir, tmp_path, model, fmi):
    """bin/OMSimulator X.fmu: its import (the model description, the model structure's
    outputs, derivatives and initial unknowns against the variables, the start values), then
    its DefaultExperiment for 0.01 s in Co-Simulation: no warning, no error."""
    args = (fmu_of(BUILT[model][fmi]), "--mode=cs", "--stopTime=0.01", "--resultFile=check.csv")
    r, cmd, _ = run_cli(oms_dir, tmp_path, *args)
    importers.assert_ran(cmd, r)
    out = r.stdout + r.stderr
    assert not WARNING_OR_ERROR.search(out), out


def broken_ssd(ssp: Path, dst: Path) -> Path:
    """ClosedLoop.ssp whose System has an attribute "sideways" (not in the SSP 1.0 schema)."""

    def edit(name, data):
        if name != "SystemStructure.ssd":
            return data
        return data.replace(
            b'<ssd:System name="ClosedLoop">', b'<ssd:System name="ClosedLoop" sideways="1">', 1
        )

    return rezipped(ssp, dst, edit)


def test_omsimulator_check_of_the_ssp_is_clean(oms, tmp_path):
    """The Python package's import of ClosedLoop.ssp checks each SSD against the SSP 1.0
    schema (lxml) and warns (UserWarning) where it fails: no warning; the same SSD with an
    attribute the schema does not allow is reported (the negative control)."""
    import warnings

    ssp = Path(fmu_of(paths.ssp_file))
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        oms.SSP(str(ssp))
    assert not [w for w in seen if issubclass(w.category, UserWarning)], [
        str(w.message) for w in seen
    ]
    with pytest.warns(UserWarning, match=r"SystemStructureDescription\.xsd(.|\n)*sideways"):
        oms.SSP(str(broken_ssd(ssp, tmp_path / "Broken.ssp")))


def test_omsimulator_command_line_cannot_import_the_ssp(oms_dir, tmp_path):
    """bin/OMSimulator ClosedLoop.ssp: this version's C importer (oms_importFile) needs the
    system's type from OMSimulator's own SSD annotation; without it the import fails
    ("Unable to add System") and the process aborts on the model it did not get.  The Python
    package's SSP() imports the same file (a wc system), as the tests above do.  If this
    fails, the command line imports it now: run it there too."""
    r, _, _ = run_cli(oms_dir, tmp_path, fmu_of(paths.ssp_file), "--stopTime=0.01")
    out = r.stdout + r.stderr
    assert r.returncode != 0 and 'Unable to add System "ClosedLoop"' in out, out
