"""The four FMUs under fmusim 0.8.0, the Modelica Association's FMU simulator and validator
(modelica/fmusim with CATIA-Systems/fmi-rs), as a user runs it:

    fmusim validate InvertedPendulum.fmu
    fmusim simulate InvertedPendulum.fmu --interface-type cs --input-file in.csv \\
        --output-file out.csv --output-interval 1e-3 --stop-time 10
    fmusim simulate ... --interface-type me --solver cvode ...
    fmusim simulate ... --stop-time 5 --final-fmu-state-file state.bin
    fmusim simulate ... --start-time 5 --stop-time 10 --initial-fmu-state-file state.bin

How fmusim runs (fmi-rs/src/sim/fmi2/cs.rs, me.rs, input.rs; fmi3 alike), and so how the
input is written: the pulse is two rows at 1 ms (pendulum_fmu.experiments.pulse_input):
fmusim takes an equal time twice as an input event, ends a communication step there and sets
the later row, so the pulse lasts exactly 1 ms (unlike fmi-sim and the Compliance Checker,
which take the first row).  Co-Simulation steps by --output-interval, with the FMU's own
integrator and the DefaultExperiment's tolerance (1e-9; fmusim sets one only with
--set-tolerance).  Model Exchange integrates with SUNDIALS CVODE at that relative tolerance
and records each input event twice (before and after; the same outputs, as none depends on
F directly): simulate() drops a row that repeats the one before it.  A resumed run is
instantiated and given the saved state (fmi2SetFMUstate / fmi3SetFMUState) instead of being
initialized.  A quirk of fmusim 0.8.0: after an input event off the output grid it skips the
next grid point (it counts the event's step as a regular one), so on the grid k / 1024 s the
run has t = 0.9765625 ms, 1 ms (the pulse's end), then 2.9296875 ms; the tests compare rows at
the same times and use the 1 ms grid, where the event falls on a grid point, against the
reference.

- test_fmusim_validate_is_clean: `fmusim validate` exits 0 and reports no error for each of
  the four FMUs (InvertedPendulum and StateFeedback, FMI 2.0 and 3.0).  Before issue 18 it
  refused both pendulums: fmi-rs counts every state derivative among the initial unknowns,
  and v and omega, states with initial="exact", were also the derivatives of x and theta
  (now der(x) and der(theta) are variables of their own).  Its error lines are checked too,
  since it exits 0 after XSD errors.  test_fmusim_validate_catches_a_missing_initial_unknown
  is its negative control.
- test_fmusim_cs_tutorial_matches_reference: 10 s at 1 ms against the scipy reference
  (pendulum_fmu.reference): max |dx|, |dtheta| < 1e-8, issue 10's bound, as fmi-sim's.
- test_fmusim_me_cvode_converges_to_reference: the same run through Model Exchange and CVODE
  (BDF, rtol = atol = --tolerance): at the DefaultExperiment's 1e-9 below ME_BOUND (measured
  1.0e-4: the unstable upright passes amplify CVODE's local errors about 1,700 times, as they
  amplify the FMU's own in Co-Simulation), and at 1e-11 at least ME_CONVERGENCE times
  smaller: the error is CVODE's, shrinking with its tolerance towards the reference, not the
  FMU's (wrong derivatives or a wrong pulse would not converge).
- test_fmusim_resumed_run_equals_the_uninterrupted_run: Co-Simulation, saved at 5 s and
  resumed: the second half equals the uninterrupted run's bit for bit (the FMU state holds
  the integrator's memory; the grid is k / 1024 s, exact in binary, so both runs step
  between the same communication points).  Model Exchange (FMI 2.0) restarts CVODE at the
  resumed state: there the resumed run starts from the saved values exactly and then differs
  from the whole run by less than the whole run's own error against the reference.  fmusim
  0.8.0's FMI 3.0 Model Exchange writes and reads no FMU state
  (test_fmusim_fmi3_model_exchange_keeps_no_fmu_state).

Each test runs once per FMI version.  fmusim missing skips with a loud reason
(scripts/importers-toolchain.sh builds it from ../shared/thirdparty); FMU_REQUIRE_FMUSIM=1
turns the skip into a failure.
"""

from __future__ import annotations

import re
import subprocess
import time
import zipfile

import numpy as np
import pytest
from fmpy.util import read_csv, write_csv

from pendulum_fmu import paths
from pendulum_fmu import reference as R
from pendulum_fmu.experiments import pulse_input
from support import importers, tools

EXACT = 1e-8  # issue 10: the tutorial against the independent reference
#: CVODE at the DefaultExperiment's tolerance over the tutorial's 10 s (m, rad; measured 1.0e-4)
ME_TOLERANCE, ME_BOUND = 1e-9, 3e-4
#: ... and 100 times tighter: the error must fall at least 20 times (measured 59 times)
ME_TOLERANCE_FINE, ME_CONVERGENCE = 1e-11, 20.0
RESUME_AT = 5.0
RESUME_H = 1 / 1024  # exact in binary: both runs meet the same communication points


@pytest.fixture(scope="module")
def fmusim():
    exe = tools.fmusim()
    r = subprocess.run([exe, "--version"], capture_output=True, text=True, timeout=60)
    assert tools.FMUSIM_VERSION in r.stdout + r.stderr, (
        f"{exe} is not fmusim {tools.FMUSIM_VERSION}: {r.stdout + r.stderr!r}"
    )
    return exe


PENDULUMS = {"2.0": paths.pendulum_fmu, "3.0": paths.pendulum_fmu3}
ALL_FMUS = {
    "InvertedPendulum 2.0": paths.pendulum_fmu,
    "InvertedPendulum 3.0": paths.pendulum_fmu3,
    "StateFeedback 2.0": paths.controller_fmu,
    "StateFeedback 3.0": paths.controller_fmu3,
}
versions = pytest.mark.parametrize("fmi", list(PENDULUMS))
ANSI = re.compile(r"\x1b\[[0-9;]*m")


def run(cmd: list[str]) -> tuple[subprocess.CompletedProcess, float]:
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    return r, time.perf_counter() - t0


def fmu_of(what) -> str:
    fmu = what()
    problem = paths.missing(fmu)
    if problem:
        pytest.fail(problem, pytrace=False)
    return str(fmu)


def simulate(exe, tmp_path, fmi, interface, stop, interval, name="run", extra=()):
    """One fmusim run of the tutorial's pulse up to `stop` with the FMI `fmi` pendulum; the
    output columns by name (repeated rows dropped), and the seconds it took."""
    inp = tmp_path / f"{name}_in.csv"
    write_csv(inp, pulse_input(R.TUTORIAL_STOP))
    out = tmp_path / f"{name}_out.csv"
    cmd = [exe, "simulate", fmu_of(PENDULUMS[fmi]), "--interface-type", interface]
    cmd += ["--input-file", str(inp), "--output-file", str(out)]
    cmd += ["--output-interval", repr(interval), "--stop-time", repr(stop), *extra]
    r, secs = run(cmd)
    importers.assert_ran(cmd, r)
    return importers.repeated_rows_dropped(read_csv(out)), secs


@pytest.mark.parametrize("name", list(ALL_FMUS))
def test_fmusim_validate_is_clean(fmusim, name):
    r, _ = run([fmusim, "validate", fmu_of(ALL_FMUS[name])])
    out = ANSI.sub("", r.stdout + r.stderr)
    errors = [line for line in out.splitlines() if line.lstrip().startswith("error")]
    assert r.returncode == 0 and not errors, f"fmusim validate ({r.returncode}):\n{out}"


def test_fmusim_validate_catches_a_missing_initial_unknown(fmusim, tmp_path):
    """Negative control: the FMI 2.0 pendulum with its first initial unknown (der(x)) left
    out of InitialUnknowns, the kind of set issue 18 found, is refused."""
    broken = tmp_path / "Broken.fmu"
    with (
        zipfile.ZipFile(fmu_of(paths.pendulum_fmu)) as src,
        zipfile.ZipFile(broken, "w", zipfile.ZIP_DEFLATED) as dst,
    ):
        for i in src.infolist():
            data = src.read(i)
            if i.filename == "modelDescription.xml":
                data, n = re.subn(rb"(<InitialUnknowns>\s*)<Unknown [^>]*/>", rb"\1", data)
                assert n == 1
            dst.writestr(i, data)
    r, _ = run([fmusim, "validate", str(broken)])
    out = ANSI.sub("", r.stdout + r.stderr)
    assert "The initial unknowns do not match the expected set of variables" in out, out


@versions
def test_fmusim_cs_tutorial_matches_reference(fmusim, tmp_path, figures, fmi):
    res, secs = simulate(fmusim, tmp_path, fmi, "cs", R.TUTORIAL_STOP, 1e-3)
    importers.on_grid(res, 0.0, R.TUTORIAL_STOP, 1e-3)
    err = importers.cs_tutorial_error(res, secs, figures, f"fmusim FMI {fmi}")
    assert err < EXACT


@versions
def test_fmusim_me_cvode_converges_to_reference(fmusim, tmp_path, figures, fmi):
    errors = {}
    for tol in (ME_TOLERANCE, ME_TOLERANCE_FINE):
        extra = ["--solver", "cvode", "--tolerance", repr(tol)]
        res, secs = simulate(
            fmusim, tmp_path, fmi, "me", R.TUTORIAL_STOP, 1e-3, f"me_{tol:g}", extra
        )
        importers.on_grid(res, 0.0, R.TUTORIAL_STOP, 1e-3)
        errors[tol] = importers.tutorial_run_error(res)
        figures(
            f"fmusim FMI {fmi} ME CVODE rtol {tol:g} tutorial vs scipy reference: max |dx|, |dth|",
            errors[tol],
        )
        figures(f"time: fmusim FMI {fmi} ME CVODE rtol {tol:g} tutorial (10 s)", f"{secs:.2f} s")
    assert errors[ME_TOLERANCE] < ME_BOUND
    assert errors[ME_TOLERANCE_FINE] < errors[ME_TOLERANCE] / ME_CONVERGENCE


@pytest.mark.parametrize(("fmi", "interface"), [("2.0", "cs"), ("3.0", "cs"), ("2.0", "me")])
def test_fmusim_resumed_run_equals_the_uninterrupted_run(fmusim, tmp_path, figures, fmi, interface):
    stop, h = R.TUTORIAL_STOP, RESUME_H
    whole, _ = simulate(fmusim, tmp_path, fmi, interface, stop, h, name="whole")
    state = tmp_path / "state.bin"
    save = ["--final-fmu-state-file", str(state)]
    first, _ = simulate(fmusim, tmp_path, fmi, interface, RESUME_AT, h, "first", save)
    assert state.stat().st_size > 0
    extra = ["--start-time", repr(RESUME_AT), "--initial-fmu-state-file", str(state)]
    second, _ = simulate(fmusim, tmp_path, fmi, interface, stop, h, "second", extra)
    # The same communication points (fmusim's own grid, see the module's docstring).
    k = first["time"].size - 1  # the row of RESUME_AT in the whole run
    assert np.array_equal(first["time"], whole["time"][: k + 1])
    assert np.array_equal(second["time"], whole["time"][k:])
    assert second["time"][0] == RESUME_AT and second["time"][-1] == stop
    names = [n for n in whole.dtype.names if n != "time"]
    first_diff = max(float(np.abs(first[n] - whole[n][: k + 1]).max()) for n in names)
    # The resumed run starts from the saved values exactly.
    assert all(second[n][0] == first[n][-1] for n in names)
    diff = max(float(np.abs(second[n] - whole[n][k:]).max()) for n in names)
    figures(
        f"fmusim FMI {fmi} {interface.upper()} resumed at {RESUME_AT:g} s vs whole run: max diff",
        diff,
    )
    assert first_diff == 0.0, first_diff
    if interface == "cs":
        assert diff == 0.0, diff
    else:
        # CVODE restarts at the resumed state: a new sequence of local errors, which the
        # pendulum amplifies as it does the whole run's.  Resuming must cost less than
        # CVODE's own error against the reference.
        own = importers.tutorial_error(whole, R.tutorial(whole["time"]))
        figures(f"fmusim FMI {fmi} ME CVODE whole run (grid 1/1024 s) vs scipy reference", own)
        assert diff < own, (diff, own)


def test_fmusim_fmi3_model_exchange_keeps_no_fmu_state(fmusim, tmp_path):
    """fmusim 0.8.0's FMI 3.0 Model Exchange loop (fmi-rs/src/sim/fmi3/me.rs) reads neither
    --final-fmu-state-file nor --initial-fmu-state-file (its Co-Simulation loop and FMI 2.0's
    both do), so that combination cannot be resumed there.  If this fails, fmusim writes the
    state now: add ("3.0", "me") to the resume test above."""
    state = tmp_path / "state.bin"
    save = ["--final-fmu-state-file", str(state)]
    simulate(fmusim, tmp_path, "3.0", "me", RESUME_AT, RESUME_H, "first", save)
    assert not state.exists()
