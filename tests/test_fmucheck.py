"""Both FMUs through the FMU Compliance Checker (Modelica Association tools; FMI Library
2.0.3), built from tests/importers/thirdparty/ by scripts/importers-toolchain.sh:

    fmuCheck.linux64 -k cs -h 1e-3 -s 10 -n 0 -l 3 -i in.csv -o out.csv -e log.txt X.fmu

The checker exits 0 even when it finds errors, so every run reads the summary at the end of
its log: "FMU reported: N warning(s) and error(s)", "Checker reported: N Warning(s),
N Error(s)"; each must be 0 (log level 3, so warnings are counted).  -k cs and -k me each
include the XML check.

How the checker runs (src/FMI2/fmi2_cs_sim.c, fmi2_me_sim.c, fmi2_input_reader.c), and so
how the input is written: the inputs are interpolated linearly at the start of each step;
at a time that appears twice the Co-Simulation loop takes the first row, so the pulse's edge
is a 1 µs ramp (support.importers), as for fmi-sim.  Model Exchange is explicit
Euler with step -h, the inputs set at each step's start.

- test_checker_cs_pendulum: InvertedPendulum.fmu, the tutorial (10 s at 1 ms, the pulse from
  the input file): 0 errors, 0 warnings; x, theta against the scipy reference
  (pendulum_fmu.reference) < 1e-8, issue 10's bound (measured about 7e-9: the FMU integrates
  itself at its default tolerance 1e-9, stepping across communication points).
- test_checker_me_pendulum: Model Exchange over the first 1 s at h = 1e-4 and h/2, as in
  tests/test_fmi_sim.py: 0 errors, 0 warnings; first-order convergence to the reference
  (ratio 1.8 to 2.2, Richardson 10 times smaller), error at h/2 below 2e-3.
- test_checker_cs_controller: StateFeedback.fmu (Co-Simulation only: it declares no Model
  Exchange) with an input file driving all five inputs (smooth x, v, phi, omega; r pulsed
  0 -> 0.2 -> 0): 0 errors, 0 warnings; F after each step equals the control law
  Nbar r - K (x, v, phi, omega) computed here with numpy from the inputs the checker set at
  that step's start (the CTMS gains of pendulum_fmu.reference), to 1e-9 N.
- test_checker_cs_holds_the_first_of_two_rows_at_one_time: the pulse written as two rows at
  1 ms lasts 2 ms under the checker too (the README's quirk).

The checker missing skips with a loud reason; FMU_REQUIRE_FMUCHECK=1 turns the skip into a
failure.
"""

from __future__ import annotations

import re
import subprocess
import time
from pathlib import Path

import numpy as np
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
SUMMARY = re.compile(
    r"FMU reported:\s*(\d+) warning\(s\) and error\(s\)\s*Checker reported:\s*"
    r"(\d+) Warning\(s\)\s*(\d+) Error\(s\)"
)


@pytest.fixture(scope="module")
def fmucheck():
    return tools.fmucheck()


def check(exe, tmp_path, fmu: Path, kind, h, stop, inputs: np.ndarray, name):
    """One checker run with `inputs` (a structured array, time first) as its input file;
    (FMU messages, checker warnings, checker errors), the output columns by name, the log
    text and the seconds it took."""
    problem = paths.missing(fmu)
    if problem:
        pytest.fail(problem, pytrace=False)
    inp = tmp_path / f"{name}_in.csv"
    write_csv(inp, inputs)
    out, log = tmp_path / f"{name}_out.csv", tmp_path / f"{name}_log.txt"
    unzip = tmp_path / f"{name}_unzip"
    unzip.mkdir()
    cmd = [exe, "-k", kind, "-h", repr(h), "-s", repr(stop), "-n", "0", "-l", "3"]
    cmd += ["-i", str(inp), "-o", str(out), "-e", str(log), "-z", str(unzip), str(fmu)]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    secs = time.perf_counter() - t0
    text = log.read_text() if log.is_file() else ""
    assert r.returncode == 0, (
        f"{' '.join(cmd)} exited {r.returncode}:\n{text[-3000:]}\n{r.stderr[-2000:]}"
    )
    m = SUMMARY.search(text)
    assert m, f"no summary in the checker's log:\n{text[-3000:]}"
    counts = tuple(int(g) for g in m.groups())
    return counts, read_csv(out), text, secs


def _assert_clean(counts, text, what):
    flagged = [
        ln
        for ln in text.splitlines()
        if any(tag in ln for tag in ("[WARNING]", "[ERROR]", "[FATAL]", "[FMU]"))
    ]
    assert counts == (0, 0, 0), (
        f"{what}: FMU reported {counts[0]}, checker {counts[1]} warning(s) "
        f"and {counts[2]} error(s):\n" + "\n".join(flagged)
    )


def _on_grid(res, h):
    """The checker adds up h (tcur += h), so its last Model Exchange step is a sliver of
    ~1e-13 s to land on the stop time: drop the row before the sliver."""
    t = res["time"]
    if t.size > 1 and t[-1] - t[-2] < h / 2:
        return np.delete(res, -2)
    return res


def test_checker_cs_pendulum(fmucheck, tmp_path, figures):
    stop = R.TUTORIAL_STOP
    inputs = pulse_input(stop, edge=importers.FIRST_ROW_EDGE)
    counts, res, text, secs = check(
        fmucheck, tmp_path, paths.pendulum_fmu(), "cs", 1e-3, stop, inputs, "cs"
    )
    _assert_clean(counts, text, "InvertedPendulum.fmu -k cs")
    assert res["time"].size == 10001 and res["time"][-1] == pytest.approx(stop)
    err = importers.tutorial_run_error(res)
    figures("fmuCheck CS tutorial vs scipy reference: max |dx|, |dtheta|", err)
    figures("time: fmuCheck -k cs InvertedPendulum (10 s at 1 ms)", f"{secs:.2f} s")
    assert err < EXACT


def test_checker_me_pendulum(fmucheck, tmp_path, figures):
    inputs = pulse_input(EULER_STOP, edge=importers.FIRST_ROW_EDGE)
    runs = {}
    for h in (EULER_H, EULER_H / 2):
        counts, res, text, secs = check(
            fmucheck, tmp_path, paths.pendulum_fmu(), "me", h, EULER_STOP, inputs, f"me_{h:g}"
        )
        runs[h] = _on_grid(res, h)
        _assert_clean(counts, text, f"InvertedPendulum.fmu -k me -h {h:g}")
        figures(f"time: fmuCheck -k me h = {h:g} s over {EULER_STOP:g} s", f"{secs:.2f} s")
    n = int(round(EULER_STOP / EULER_H))
    assert runs[EULER_H]["time"].size == n + 1 and runs[EULER_H / 2]["time"].size == 2 * n + 1
    assert np.allclose(runs[EULER_H]["time"], np.arange(n + 1) * EULER_H, rtol=0, atol=1e-12)
    ok, text, e_h2 = importers.euler_against_reference(runs[EULER_H], runs[EULER_H / 2])
    figures("fmuCheck ME Euler vs scipy reference (x, theta over 1 s)", text)
    assert ok, text
    assert e_h2 < EULER_BOUND


CONTROLLER_INPUTS = ("x", "v", "phi", "omega", "r")


def _controller_inputs(stop=1.0) -> np.ndarray:
    """Smooth measurements x, v, phi, omega; r pulsed 0 -> 0.2 on [0.3, 0.6)."""
    edge = importers.FIRST_ROW_EDGE
    t = np.unique(np.concatenate([np.linspace(0.0, stop, 21), [0.3 - edge, 0.3, 0.6 - edge, 0.6]]))
    x = 0.1 * np.sin(2 * np.pi * t)
    v = 0.2 * np.pi * np.cos(2 * np.pi * t)
    phi = 0.05 * np.cos(3 * t)
    omega = -0.15 * np.sin(3 * t)
    r = np.where((t >= 0.3) & (t < 0.6 - edge / 2), 0.2, 0.0)
    return np.rec.fromarrays([t, x, v, phi, omega, r], names=("time", *CONTROLLER_INPUTS))


def test_checker_cs_controller(fmucheck, tmp_path, figures):
    stop = 1.0
    inputs = _controller_inputs(stop)
    counts, res, text, secs = check(
        fmucheck, tmp_path, paths.controller_fmu(), "cs", 1e-3, stop, inputs, "controller"
    )
    _assert_clean(counts, text, "StateFeedback.fmu -k cs")
    t = res["time"]
    assert t.size == 1001
    # F in row k (k >= 1) comes from the inputs set at the start of that step, t[k - 1]
    t_set = np.concatenate([[t[0]], t[:-1]])
    x, v, phi, omega, r = (np.interp(t_set, inputs["time"], inputs[n]) for n in CONTROLLER_INPUTS)
    K = R.K_DEFAULT
    F = R.NBAR_DEFAULT * r - (K[0] * x + K[1] * v + K[2] * phi + K[3] * omega)
    err = float(np.abs(res["F"] - F).max())
    figures("fmuCheck CS StateFeedback: max |F - numpy law| [N]", err)
    figures("time: fmuCheck -k cs StateFeedback (1 s at 1 ms)", f"{secs:.2f} s")
    assert err < 1e-9
    assert np.ptp(res["F"]) > 10  # the pulse in r shows: Nbar * 0.2 = -14 N


def test_checker_cs_holds_the_first_of_two_rows_at_one_time(fmucheck, tmp_path, figures):
    stop = 0.1
    counts, res, text, _ = check(
        fmucheck, tmp_path, paths.pendulum_fmu(), "cs", 1e-3, stop, pulse_input(stop), "two_rows"
    )
    _assert_clean(counts, text, "InvertedPendulum.fmu -k cs (two rows at 1 ms)")
    e2, e1 = importers.first_row_errors(res)
    figures(
        "fmuCheck CS, pulse as two rows at 1 ms: vs 2 ms pulse, vs 1 ms pulse",
        f"{e2:.1e}, {e1:.1e}",
    )
    assert e2 < EXACT < 1e-3 < e1
