"""The bad-input contract of `pendulum-fmu` (issue 19), for every subcommand: an invalid
argument ends with one line on stderr that names the argument, the value given and what is
allowed, exit code 2, no traceback, and no output file written.

Each case runs `python -m pendulum_fmu ...` in a process of its own (all cases at once, a few
at a time), with its output folder OUT not made beforehand: after the refusal it must still
not exist.  The independent judge is the contract itself: the exit code, the line count of
stderr, the argument's name in it, the file system.

Also here: what the issue found silently wrong and must now be a defined result (sweep
grid x sample, a:b:1, typed --set, exit code 1 of a sweep whose runs all fail), and the
masters that used to abort (libcosim, SSP with --fmax -1).
"""

from __future__ import annotations

import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from pendulum_fmu import paths

README = str(paths.REPO / "README.md")

#: (id, the arguments ({out}: the output folder, {csv}: a valid result CSV, {bad}: a CSV
#: without the columns), the argument the line must name)
CASES = [
    # ---- open-loop
    ("ol-rtol-0", "open-loop --relative-tolerance 0", "--relative-tolerance"),
    ("ol-rtol-nan", "open-loop --relative-tolerance nan", "--relative-tolerance"),
    ("ol-rtol-2", "open-loop --relative-tolerance 2", "--relative-tolerance"),
    ("ol-fmu-readme", f"open-loop --fmu {README}", "--fmu"),
    ("ol-fmu-missing", "open-loop --fmu /nonexistent/x.fmu", "--fmu"),
    ("ol-param-unit", "open-loop --param m=0.3kg", "--param"),
    ("ol-param-min", "open-loop --param m=-1", "--param"),
    ("ol-param-unknown", "open-loop --param N=1", "--param"),
    ("ol-param-refused", "open-loop --param M=0", "--param"),
    ("ol-param-enum", "open-loop --param solver=2.5", "--param"),
    ("ol-param-syntax", "open-loop --param m", "--param"),
    ("ol-out-file", f"open-loop --out {README}/x", "--out"),
    # ---- closed-loop
    ("cl-h-0", "closed-loop --h 0", "--h"),
    ("cl-h-nan", "closed-loop --h nan", "--h"),
    ("cl-h-neg", "closed-loop --h -1", "--h"),
    ("cl-tend-neg", "closed-loop --t-end -1", "--t-end"),
    ("cl-tend-lt-h", "closed-loop --t-end 1e-4", "--t-end"),
    ("cl-libcosim-fmax", "closed-loop --master libcosim --fmax -1", "--fmax"),
    ("cl-ssp-fmax", "closed-loop --master ssp --fmax -1", "--fmax"),
    ("cl-all-fmax", "closed-loop --master all --fmax -1", "--fmax"),
    ("cl-own-fmax", "closed-loop --master own --fmax -1", "--fmax"),
    ("cl-ssp-h", "closed-loop --master ssp --h 0.002", "--h"),
    ("cl-param-refused", "closed-loop --master libcosim --param l=0", "--param"),
    ("cl-param-type", "closed-loop --param Fmax=abc", "--param"),
    ("cl-param-unknown", "closed-loop --param K5=1", "--param"),
    ("cl-param-twice", "closed-loop --fmax 5 --param Fmax=10", "--fmax"),
    ("cl-master", "closed-loop --master nope", "--master"),
    ("cl-phimax", "closed-loop --phi-max -0.5", "--phi-max"),
    ("cl-lagged", "closed-loop --coupling gauss-seidel --lagged", "--lagged"),
    ("cl-container-int", "closed-loop --master container --param solver=1", "--param"),
    ("cl-unknown-arg", "closed-loop --frobnicate 1", "--frobnicate"),
    # ---- animate
    ("an-fps-0", "animate {csv} --out {out}/a.gif --fps 0", "--fps"),
    ("an-fps-nan", "animate {csv} --out {out}/a.gif --fps nan", "--fps"),
    ("an-speed", "animate {csv} --out {out}/a.gif --speed -2", "--speed"),
    ("an-dpi", "animate {csv} --out {out}/a.gif --dpi 0", "--dpi"),
    ("an-l", "animate {csv} --out {out}/a.gif --l 0", "--l"),
    ("an-frames", "animate {csv} --out {out}/a.gif --max-frames 0", "--max-frames"),
    ("an-strip", "animate {csv} --out {out}/a.gif --strip-frames 0", "--strip-frames"),
    ("an-csv-missing", "animate {out}/none.csv --out {out}/a.gif", "csv"),
    ("an-csv-columns", "animate {bad} --out {out}/a.gif", "csv"),
    ("an-csv-readme", f"animate {README} --out {{out}}/a.gif", "csv"),
    ("an-out-suffix", "animate {csv} --out {out}/a", "--out"),
    ("an-strip-suffix", "animate {csv} --out {out}/a.gif --strip {out}/s.gif", "--strip"),
    # ---- linearize
    ("li-param-unit", "linearize --out {out} --param m=0.3kg", "--param"),
    ("li-param-refused", "linearize --out {out} --param M=0", "--param"),
    ("li-param-unknown", "linearize --out {out} --param N=1", "--param"),
    ("li-guess", "linearize --out {out} --guess 1,2,3", "--guess"),
    ("li-guess-nan", "linearize --out {out} --guess 0,0,nan,0", "--guess"),
    ("li-duration", "linearize --out {out} --duration 0.001", "--duration"),
    ("li-impulse", "linearize --out {out} --impulse 0", "--impulse"),
    ("li-force", "linearize --out {out} --force inf", "--force"),
    ("li-fmu", f"linearize --out {{out}} --fmu {README}", "--fmu"),
    ("li-op", "linearize --out {out} --operating-point sideways", "--operating-point"),
    # ---- sweep run
    ("sw-sample-grid", "sweep run --out {out} --sample 3 --grid m=0.1:0.5:3", "--sample"),
    ("sw-range-alone", "sweep run --out {out} --range phi0=-1:1", "--range"),
    ("sw-grid-ab", "sweep run --out {out} --grid m=0.1:0.5", "--grid"),
    ("sw-grid-n0", "sweep run --out {out} --grid m=0.1:0.5:0", "--grid"),
    ("sw-grid-n-frac", "sweep run --out {out} --grid m=0.1:0.5:2.5", "--grid"),
    ("sw-grid-min", "sweep run --out {out} --grid m=-1:0.5:3", "--grid"),
    ("sw-set-enum", "sweep run --out {out} --set solver=2.5", "--set"),
    ("sw-set-h0", "sweep run --out {out} --set h=0", "--set"),
    ("sw-tend-neg", "sweep run --out {out} --t-end -1", "--t-end"),
    ("sw-tend-lt-h", "sweep run --out {out} --set t_end=1e-3", "--set"),
    ("sw-set-mode", "sweep run --out {out} --set mode=half", "--set"),
    ("sw-mode-twice", "sweep run --out {out} --set mode=open --mode closed", "--mode"),
    ("sw-open-ctrl", "sweep run --out {out} --mode open --set Fmax=10", "--set"),
    ("sw-sample-neg", "sweep run --out {out} --sample -3 --range phi0=-1:1", "--sample"),
    ("sw-workers-0", "sweep run --out {out} --workers 0 --grid phi0=0:0.1:2", "--workers"),
    ("sw-set-abc", "sweep run --out {out} --set phi0=abc", "--set"),
    ("sw-set-unknown", "sweep run --out {out} --set nope=1", "--set"),
    ("sw-set-guard", "sweep run --out {out} --set guard=2", "--set"),
    ("sw-twice", "sweep run --out {out} --grid phi0=0:0.1:2 --set phi0=0.1", "--set"),
    ("sw-range-ab", "sweep run --out {out} --sample 2 --range phi0=1:-1", "--range"),
    ("sw-scheduler-bad", "sweep run --out {out} --scheduler nonsense", "--scheduler"),
    # ---- sweep roa / robustness
    ("roa-n", "sweep roa --out {out} --n 1", "--n"),
    ("roa-fmax", "sweep roa --out {out} --fmax -1", "--fmax"),
    ("roa-phi0", "sweep roa --out {out} --phi0 a:b", "--phi0"),
    ("rob-m", "sweep robustness --out {out} --m=-1:0.5", "--m"),
    ("rob-l", "sweep robustness --out {out} --l 0.5:0.1", "--l"),
    # ---- bench
    ("be-fmpy-repeat", "bench fmpy --repeat 0", "--repeat"),
    ("be-coupling-steps", "bench coupling --steps 0,1", "--steps"),
    ("be-accuracy-fmu", f"bench accuracy --fmu {README}", "--fmu"),
    ("be-sweep-n", "bench sweep --n 1", "--n"),
    ("be-stiff-repeat", "bench stiff --repeat -1", "--repeat"),
]


def _run(args: list[str], timeout=120) -> tuple[subprocess.CompletedProcess, float]:
    t0 = time.monotonic()
    p = subprocess.run(
        [sys.executable, "-m", "pendulum_fmu", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    return p, time.monotonic() - t0


def _csv(path: Path, header: str) -> Path:
    rows = "\n".join(f"{0.1 * k:g},{0.01 * k:g},{3.14159 + 0.01 * k:g}" for k in range(5))
    path.write_text(header + "\n" + rows + "\n")
    return path


@pytest.fixture(scope="module")
def refused(tmp_path_factory, fmu_file):
    """{case id: (process, its OUT folder)} of every case, run concurrently."""
    base = tmp_path_factory.mktemp("cli_errors")
    csv = _csv(base / "good.csv", "time,x,theta")
    bad = _csv(base / "bad.csv", "time,pos,angle")

    def one(case):
        cid, line, _ = case
        out = base / cid / "out"
        out.parent.mkdir()
        args = [a.format(out=out, csv=csv, bad=bad) for a in line.split()]
        return cid, (_run(args)[0], out)

    with ThreadPoolExecutor(max_workers=4) as pool:
        return dict(pool.map(one, CASES))


@pytest.mark.parametrize("cid, line, argument", CASES, ids=[c[0] for c in CASES])
def test_refused_with_one_line(refused, cid, line, argument):
    p, out = refused[cid]
    lines = p.stderr.strip().splitlines()
    where = f"{line}\nstdout: {p.stdout}\nstderr: {p.stderr}"
    assert p.returncode == 2, where
    assert "Traceback" not in p.stderr + p.stdout, where
    assert len(lines) == 1, where
    assert lines[0].startswith("pendulum-fmu"), where
    assert argument in lines[0], where
    assert not out.exists(), f"{where}\nwrote: {list(out.rglob('*'))}"


def test_there_are_enough_cases_for_every_subcommand():
    two = ("sweep", "bench")  # commands of two words
    words = {" ".join(c[1].split()[: 2 if c[1].startswith(two) else 1]) for c in CASES}
    assert len(CASES) >= 40
    for command in ("open-loop", "closed-loop", "animate", "linearize"):
        assert command in words
    for command in ("sweep run", "sweep roa", "sweep robustness"):
        assert command in words
    for command in ("bench fmpy", "bench coupling", "bench accuracy", "bench sweep", "bench stiff"):
        assert command in words


def test_the_line_names_the_value_and_what_is_allowed(refused):
    """The line says the value given and what is allowed (the min from the model
    description, the FMU's own message for what only the FMU knows)."""
    line = refused["cl-libcosim-fmax"][0].stderr
    assert "'-1'" in line and ">= 0" in line, line
    line = refused["ol-param-refused"][0].stderr
    assert "'M=0'" in line and "M = 0 must be > 0" in line, line
    line = refused["sw-set-enum"][0].stderr
    assert "solver=2.5" in line and "Enumeration" in line, line
    line = refused["sw-grid-n-frac"][0].stderr
    assert "n an integer >= 2, or 1 meaning a" in line, line


def test_an_unreachable_scheduler_is_one_line_in_seconds(tmp_path, fmu_file):
    out = tmp_path / "out"
    p, seconds = _run(
        ["sweep", "run", "--out", str(out), "--scheduler", "tcp://127.0.0.1:1"]
        + ["--grid", "phi0=0:0.1:2", "--set", "t_end=0.1"],
        timeout=60,
    )
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "--scheduler" in lines[0] and "tcp://127.0.0.1:1" in lines[0]
    assert "Traceback" not in p.stderr
    assert not out.exists()
    assert seconds < 15  # 5 s connect timeout + the start of Python and Dask (~10 s idle)


def test_a_sweep_whose_runs_all_fail_exits_1(tmp_path, fmu_file):
    """M = 0 passes the model description (M declares no min) and every run's FMU refuses
    it at initialization: every row `failed`, exit 1, the summary and the first failure's
    message on stderr."""
    out = tmp_path / "out"
    p, _ = _run(
        ["sweep", "run", "--plain", "--out", str(out), "--name", "f"]
        + ["--set", "M=0", "--grid", "phi0=0:0.1:2", "--set", "t_end=0.05"]
    )
    assert p.returncode == 1, p.stdout + p.stderr
    assert "Traceback" not in p.stderr
    assert "2 of 2 runs failed" in p.stderr, p.stderr
    assert "M = 0 must be > 0" in p.stderr, p.stderr
    assert (out / "f.csv").is_file()


def _describe(*argv):
    from pendulum_fmu.cli import parser
    from pendulum_fmu.sweep.study import describe

    argv = ["sweep", *argv]
    return describe(parser(argv).parse_args(argv))


def test_sweep_grid_times_sample_is_their_product(fmu_file):
    st = _describe(
        "run", "--grid", "m=0.1:0.3:3", "--sample", "4", "--range", "phi0=-0.5:0.5", "--seed", "7"
    )
    assert len(st.cases) == 12
    assert [round(c["m"], 12) for c in st.cases] == [0.1] * 4 + [0.2] * 4 + [0.3] * 4
    draws = [c["phi0"] for c in st.cases[:4]]
    assert [c["phi0"] for c in st.cases[4:8]] == draws  # the same draws at every grid point
    assert len(set(draws)) == 4 and all(-0.5 <= d <= 0.5 for d in draws)
    assert st.figure is None


def test_sweep_n_1_means_a_and_set_is_typed(fmu_file):
    st = _describe("run", "--grid", "m=0.1:0.5:1", "--set", "solver=1", "--set", "mode=open")
    assert [c["m"] for c in st.cases] == [0.1]
    assert st.cases[0]["solver"] == 1 and isinstance(st.cases[0]["solver"], int)
    assert st.cases[0]["mode"] == "open"
    st = _describe("run", "--grid", "solver=1:2:2", "--grid", "phi0=0,0.1")
    assert [c["solver"] for c in st.cases] == [1, 1, 2, 2]
    assert st.figure is not None and st.figure.axes == ("solver", "phi0")


def test_set_mode_open_runs(tmp_path, fmu_file):
    """`--set mode=open` (a traceback before): an open-loop run."""
    p, _ = _run(
        ["sweep", "run", "--out", str(tmp_path), "--name", "o"]
        + ["--set", "mode=open", "--set", "t_end=0.05"]
    )
    assert p.returncode == 0, p.stderr
    assert "status: ok 1" in p.stdout, p.stdout


@pytest.mark.parametrize("master", ["libcosim", "ssp"])
def test_libcosim_masters_refuse_fmax_minus_1_without_abort(master, tmp_path, fmu_file):
    """They aborted the process (exit 134, 'terminate called after throwing ...')."""
    p, _ = _run(["closed-loop", "--master", master, "--fmax", "-1", "--out", str(tmp_path / "o")])
    assert p.returncode == 2, p.stderr
    assert "terminate called" not in p.stderr and "Traceback" not in p.stderr
    assert "--fmax" in p.stderr and "Fmax" in p.stderr
    assert not (tmp_path / "o").exists()


def test_open_loop_and_closed_loop_take_params(tmp_path, fmu_file):
    """--param on open-loop (pendulum) and closed-loop (pendulum and controller): the values
    reach the FMUs (the CSV differs from the default run's; Fmax limits F)."""
    p, _ = _run(
        ["closed-loop", "--out", str(tmp_path), "--t-end", "2"]
        + ["--param", "m=0.25", "--param", "Fmax=5"]
    )
    assert p.returncode == 0, p.stdout + p.stderr
    import numpy as np

    d = np.genfromtxt(tmp_path / "closed_loop_own.csv", delimiter=",", names=True)
    assert np.abs(d["F"]).max() <= 5 + 1e-12
    assert np.abs(d["F"]).max() > 4.9  # it saturates: 0.1 rad needs more than 5 N at first
    assert "fmi2Terminate" not in p.stdout + p.stderr


def test_own_master_terminates_only_where_allowed(tmp_path, fmu_file):
    """A run whose pendulum falls past phiMax (fmi2Discard): no '[ERROR] fmi2Terminate: not
    allowed' afterwards."""
    p, _ = _run(
        ["closed-loop", "--out", str(tmp_path), "--t-end", "3"]
        + ["--fmax", "1", "--phi-max", "0.5"]
    )
    assert p.returncode == 1, p.stdout + p.stderr
    assert "discard" in p.stdout
    assert "not allowed" not in p.stdout + p.stderr, p.stdout + p.stderr
