"""InvertedPendulum.fmu under fmi-sim 0.7.0 (rust-fmi's simulator), Co-Simulation and Model
Exchange, FMI 2.0 (target/fmu) and FMI 3.0 (target/fmu/fmi3, paths.pendulum_fmu3()) alike,
driven from an input CSV as a user runs it:

    fmi-sim --model InvertedPendulum.fmu -i in.csv -o out.csv \\
        co-simulation --output-interval 1e-3
    fmi-sim --model InvertedPendulum.fmu -i in.csv -o out.csv \\
        model-exchange --output-interval 1e-4 -f 1

How fmi-sim 0.7.0 runs (fmi-sim/src/sim/fmi2/cs.rs, me.rs, io.rs), and so how the input is
written: the step is --output-interval (the DefaultExperiment's 1 ms without it; --step is
accepted and ignored).  Co-Simulation records the outputs at t_k, sets the inputs
interpolated linearly at t_k, then steps; at a time that appears twice in the input it takes
the first row.  So the pulse's edge is a 1 µs ramp (support.importers), not two
rows at 1 ms.  Model Exchange is explicit Euler with step --output-interval, the inputs set
at each step's start.

- test_fmi_sim_cs_tutorial_matches_reference: 10 s at 1 ms against the scipy reference
  (pendulum_fmu.reference): max |dx|, |dtheta| < 1e-8, issue 10's bound (the FMU integrates
  itself at its default tolerance 1e-9, stepping across communication points; measured about
  7e-9).
- test_fmi_sim_me_euler_converges_to_reference: explicit Euler is first order, so the run is
  compared with the reference at two steps, h = 1e-4 and h/2, over the first 1 s (the pulse
  and half a swing; longer, the unstable dynamics amplify the Euler error).  It must show
  the error of a first-order method: halving h halves it (ratio 1.8 to 2.2), the Richardson
  extrapolation 2 y(h/2) - y(h) removes it (10 times smaller at least), and at h/2 it stays
  below 2e-3 (m, rad; observed 1.3e-3 at h/2, 2.7e-3 at h).
- test_fmi_sim_cs_two_rows_at_one_time: the quirk itself.  FMI 2.0: the pulse written as
  two rows at 1 ms lasts 2 ms under fmi-sim (it takes the first row): the run matches the
  reference of a 2 ms pulse.  FMI 3.0 (fmi-sim/src/sim/fmi3) takes the last row: the run
  matches the 1 ms pulse.  If this fails, fmi-sim changed and the README's quirk can change.

fmi-sim 0.7.0's FMI 3.0 Model Exchange writes the first step's row twice (t = h, the same
values; observed at no other time); simulate() drops a repeated row only if all its values
are the earlier row's, and counts the rows after that.

Each test runs once per FMI version.  fmi-sim 0.7.0 reads the FMI 3.0 units only from type
definitions (a `unit` on `<Float64>` is refused, "unknown field"); the FMI 3.0 writer puts
them on `<Float64Type>`s, which the standard equally allows.

fmi-sim missing skips with a loud reason (scripts/importers-toolchain.sh builds it);
FMU_REQUIRE_FMI_SIM=1 turns the skip into a failure.
"""

from __future__ import annotations

import subprocess
import time

import pytest
from fmpy.util import read_csv, write_csv

from pendulum_fmu import paths
from pendulum_fmu import reference as R
from pendulum_fmu.experiments import pulse_input
from support import importers, tools

EXACT = 1e-8  # issue 10: the tutorial against the independent reference
EULER_H = 1e-4
EULER_STOP = 1.0
EULER_BOUND = 2e-3


@pytest.fixture(scope="module")
def fmi_sim():
    exe = tools.fmi_sim()
    r = subprocess.run([exe, "--version"], capture_output=True, text=True, timeout=60)
    out = r.stdout + r.stderr  # 0.7.0 prints its version as an error (exit status 1)
    assert f"fmi-sim {tools.FMI_SIM_VERSION}" in out, (
        f"{exe} is not fmi-sim {tools.FMI_SIM_VERSION}: {out!r}"
    )
    return exe


FMUS = {"2.0": paths.pendulum_fmu, "3.0": paths.pendulum_fmu3}
versions = pytest.mark.parametrize("fmi", list(FMUS))


def label(fmi: str) -> str:
    """The figures' tool name: "fmi-sim" for FMI 2.0 (as before FMI 3.0), else with the version."""
    return "fmi-sim" if fmi == "2.0" else f"fmi-sim FMI {fmi}"


def simulate(
    exe, tmp_path, fmi, interface, stop, interval, edge=importers.FIRST_ROW_EDGE, name="run"
):
    """One fmi-sim run of the tutorial's pulse up to `stop` with the FMI `fmi` archive; the
    output columns by name."""
    fmu = FMUS[fmi]()
    problem = paths.missing(fmu)
    if problem:
        pytest.fail(problem, pytrace=False)
    inp = tmp_path / f"{name}_in.csv"
    write_csv(inp, pulse_input(stop, edge=edge))
    out = tmp_path / f"{name}_out.csv"
    cmd = [exe, "--model", str(fmu), "-i", str(inp), "-o", str(out), interface]
    cmd += ["--output-interval", repr(interval), "-s", "0", "-f", repr(stop)]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    secs = time.perf_counter() - t0
    importers.assert_ran(cmd, r)
    res = importers.repeated_rows_dropped(read_csv(out))
    importers.on_grid(res, 0.0, stop, interval)
    return res, secs


@versions
def test_fmi_sim_cs_tutorial_matches_reference(fmi_sim, tmp_path, figures, fmi):
    res, secs = simulate(fmi_sim, tmp_path, fmi, "co-simulation", R.TUTORIAL_STOP, 1e-3)
    err = importers.cs_tutorial_error(res, secs, figures, label(fmi))
    assert err < EXACT


@versions
def test_fmi_sim_me_euler_converges_to_reference(fmi_sim, tmp_path, figures, fmi):
    runs = {}
    for h in (EULER_H, EULER_H / 2):
        runs[h], secs = simulate(
            fmi_sim, tmp_path, fmi, "model-exchange", EULER_STOP, h, name=f"me_{h:g}"
        )
        figures(f"time: {label(fmi)} ME Euler h = {h:g} s over {EULER_STOP:g} s", f"{secs:.2f} s")
    ok, text, e_h2 = importers.euler_against_reference(runs[EULER_H], runs[EULER_H / 2])
    figures(f"{label(fmi)} ME Euler vs scipy reference (x, theta over 1 s)", text)
    assert ok, text
    assert e_h2 < EULER_BOUND


@versions
def test_fmi_sim_cs_two_rows_at_one_time(fmi_sim, tmp_path, figures, fmi):
    stop = 0.1
    res, _ = simulate(
        fmi_sim, tmp_path, fmi, "co-simulation", stop, 1e-3, edge=0.0, name="two_rows"
    )
    e2, e1 = importers.first_row_errors(res)
    figures(
        f"{label(fmi)} CS, pulse as two rows at 1 ms: vs 2 ms pulse, vs 1 ms pulse",
        f"{e2:.1e}, {e1:.1e}",
    )
    if fmi == "2.0":  # the first row: a 2 ms pulse
        assert e2 < EXACT < 1e-3 < e1
    else:  # the last row: the 1 ms pulse
        assert e1 < EXACT < 1e-3 < e2
