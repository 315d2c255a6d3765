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

import re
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
    ("ol-rtol-0", "open-loop --out {out} --relative-tolerance 0", "--relative-tolerance"),
    ("ol-rtol-nan", "open-loop --out {out} --relative-tolerance nan", "--relative-tolerance"),
    ("ol-rtol-2", "open-loop --out {out} --relative-tolerance 2", "--relative-tolerance"),
    ("ol-fmu-readme", f"open-loop --out {{out}} --fmu {README}", "--fmu"),
    ("ol-fmu-missing", "open-loop --out {out} --fmu /nonexistent/x.fmu", "--fmu"),
    ("ol-param-unit", "open-loop --out {out} --param m=0.3kg", "--param"),
    ("ol-param-min", "open-loop --out {out} --param m=-1", "--param"),
    ("ol-param-unknown", "open-loop --out {out} --param N=1", "--param"),
    ("ol-param-refused", "open-loop --out {out} --param M=0", "--param"),
    ("ol-param-enum", "open-loop --out {out} --param solver=2.5", "--param"),
    ("ol-param-syntax", "open-loop --out {out} --param m", "--param"),
    ("ol-out-file", f"open-loop --out {README}/x", "--out"),
    # ---- closed-loop
    ("cl-h-0", "closed-loop --out {out} --h 0", "--h"),
    ("cl-h-nan", "closed-loop --out {out} --h nan", "--h"),
    ("cl-h-neg", "closed-loop --out {out} --h -1", "--h"),
    ("cl-tend-neg", "closed-loop --out {out} --t-end -1", "--t-end"),
    ("cl-tend-lt-h", "closed-loop --out {out} --t-end 1e-4", "--t-end"),
    ("cl-libcosim-fmax", "closed-loop --out {out} --master libcosim --fmax -1", "--fmax"),
    ("cl-ssp-fmax", "closed-loop --out {out} --master ssp --fmax -1", "--fmax"),
    ("cl-all-fmax", "closed-loop --out {out} --master all --fmax -1", "--fmax"),
    ("cl-own-fmax", "closed-loop --out {out} --master own --fmax -1", "--fmax"),
    ("cl-ssp-h", "closed-loop --out {out} --master ssp --h 0.002", "--h"),
    ("cl-param-refused", "closed-loop --out {out} --master libcosim --param l=0", "--param"),
    ("cl-param-type", "closed-loop --out {out} --param Fmax=abc", "--param"),
    ("cl-param-unknown", "closed-loop --out {out} --param K5=1", "--param"),
    ("cl-param-twice", "closed-loop --out {out} --fmax 5 --param Fmax=10", "--fmax"),
    ("cl-master", "closed-loop --out {out} --master nope", "--master"),
    ("cl-phimax", "closed-loop --out {out} --phi-max -0.5", "--phi-max"),
    ("cl-lagged", "closed-loop --out {out} --coupling gauss-seidel --lagged", "--lagged"),
    ("cl-container-int", "closed-loop --out {out} --master container --param solver=1", "--param"),
    ("cl-unknown-arg", "closed-loop --out {out} --frobnicate 1", "--frobnicate"),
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
    ("sw-twice", "sweep run --out {out} --grid phi0=0:0.1:2 --set phi0=0.1", "--grid"),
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
    # ---- issue 29: another FMU than the pendulum ({fmus}: the folder of the built FMUs)
    ("i29-ol-vdp", "open-loop --out {out} --fmu {fmus}/VanDerPol.fmu", "--fmu"),
    ("i29-ol-ctrl", "open-loop --out {out} --fmu {fmus}/StateFeedback.fmu", "--fmu"),
    ("i29-li-vdp", "linearize --out {out} --fmu {fmus}/VanDerPol.fmu", "--fmu"),
    ("i29-li-fmi3", "linearize --out {out} --fmu {fmus}/fmi3/InvertedPendulum.fmu", "--fmu"),
    ("i29-be-vdp", "bench accuracy --fmu {fmus}/VanDerPol.fmu", "--fmu"),
    ("i29-an-ctrl", "animate {csv} --out {out}/a.gif --fmu {fmus}/StateFeedback.fmu", "--fmu"),
    # ---- issue 29: outputs that cannot be files
    ("i29-ol-out-empty", ["open-loop", "--out", ""], "--out"),
    ("i29-rep-out-dir", "report --out {out}/folder.md --only accuracy", "--out"),
    ("i29-sw-resume-dir", "sweep run --plain --out {out} --name d --resume", "--out"),
    ("i29-sw-name-empty", ["sweep", "run", "--out", "{out}", "--name", ""], "--name"),
    ("i29-sw-name-up", "sweep run --out {out} --name ../../x", "--name"),
    # ---- issue 29: CSVs animate cannot draw
    ("i29-an-nan", "animate {nan} --out {out}/a.gif", "csv"),
    ("i29-an-back", "animate {back} --out {out}/a.gif", "csv"),
    ("i29-an-far", "animate {far} --out {out}/a.gif", "csv"),
    ("i29-an-header", "animate {header} --out {out}/a.gif", "csv"),
    ("i29-an-text", "animate {text} --out {out}/a.gif", "csv"),
    # ---- issue 29: unbounded work refused
    ("i29-sw-grid-huge", "sweep run --out {out} --grid m=0:1:1000000000000", "--grid"),
    ("i29-an-strip-1000", "animate {csv} --out {out}/a.gif --strip-frames 1000", "--strip-frames"),
    ("i29-li-duration", "linearize --out {out} --duration 1e4", "--duration"),
    ("i29-cl-tend-huge", "closed-loop --out {out} --t-end 1e5", "--t-end"),
    ("i29-sw-tend-huge", "sweep run --plain --out {out} --set t_end=1e5", "--set"),
    # ---- issue 29: what was silently something else
    ("i29-ol-param-twice", "open-loop --out {out} --param m=0.3 --param m=0.4", "--param"),
    (
        "i29-cl-libcosim-gs",
        "closed-loop --out {out} --master libcosim --coupling gauss-seidel",
        "--coupling",
    ),
    (
        "i29-cl-libcosim-der",
        "closed-loop --out {out} --master libcosim --derivatives",
        "--derivatives",
    ),
    ("i29-sw-plain-workers", "sweep run --out {out} --plain --workers 4", "--workers"),
    (
        "i29-sw-plain-scheduler",
        "sweep run --out {out} --plain --scheduler tcp://h:1",
        "--scheduler",
    ),
    ("i29-an-mp4-twice", "animate {csv} --out {out}/a.gif --mp4 {out}/y.mp4 --no-mp4", "--mp4"),
    ("i29-cl-h-t-end", "closed-loop --out {out} --h 0.003 --t-end 1", "--t-end"),
    # ---- issue 29: misleading messages
    ("i29-cl-h-neg-exp", "closed-loop --out {out} --h -1e-3", "--h"),
    ("i29-sw-grid-unknown", "sweep run --out {out} --grid mass=0.1:0.3:3", "--grid"),
]


def _run(args: list[str], timeout=120) -> tuple[subprocess.CompletedProcess, float]:
    """The finished process (a case that outlives the timeout is killed and fails alone, with
    the return code "timeout": unbounded work is a failure of that case)."""
    t0 = time.monotonic()
    cmd = [sys.executable, "-m", "pendulum_fmu", *args]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as e:
        out, err = (x.decode() if isinstance(x, bytes) else (x or "") for x in (e.stdout, e.stderr))
        p = subprocess.CompletedProcess(cmd, f"timeout after {timeout} s", out, err)
    return p, time.monotonic() - t0


def _csv(path: Path, header: str, rows=None) -> Path:
    if rows is None:
        rows = [(0.1 * k, 0.01 * k, 3.14159 + 0.01 * k) for k in range(5)]
    body = "".join(",".join(map(str, r)) + "\n" for r in rows)
    path.write_text(header + "\n" + body)
    return path


def _files(base: Path) -> dict:
    """The input files of the cases, by their placeholder."""
    ok = [(0.1 * k, 0.01 * k, 3.14159) for k in range(5)]
    return {
        "csv": _csv(base / "good.csv", "time,x,theta"),
        "bad": _csv(base / "bad.csv", "time,pos,angle"),
        "nan": _csv(base / "nan.csv", "time,x,theta", ok[:2] + [(0.2, "nan", 3.1)] + ok[3:]),
        "back": _csv(base / "back.csv", "time,x,theta", [ok[2], ok[1], ok[0]]),
        "far": _csv(base / "far.csv", "time,x,theta", ok[:2] + [(0.2, 1e12, 3.1)]),
        "header": _csv(base / "header.csv", "time,x,theta", []),
        "text": _csv(base / "text.csv", "time,x,theta", ok[:3] + [(0.3, "abc", 3.1)]),
        "fmus": paths.fmu_dir(),
    }


def _names_argument(line: str, argument: str) -> bool:
    """The line names the argument as the argument (`argument --h:`, argparse's
    `unrecognized arguments: --frobnicate`), not merely somewhere (a file name such as
    good.csv holds "csv")."""
    if re.search(rf"\bargument {re.escape(argument)}( \(or [^)]*\))?:", line):
        return True
    extra = line.partition("unrecognized arguments: ")[2]
    return argument in extra.split()


def _snapshot(folder: Path) -> dict:
    """{path: (size, mtime)} of every file under folder."""
    if not folder.is_dir():
        return {}
    return {str(f): (f.stat().st_size, f.stat().st_mtime_ns) for f in folder.rglob("*")}


#: what the cases that write to no --out would write into unseen (bench has no --out)
RESULTS_BEFORE: dict = {}
RESULTS_AFTER: dict = {}


def _prepare(cid: str, out: Path):
    """The case's own set-up of OUT, where it needs one: a folder where a file is to go."""
    if cid == "i29-rep-out-dir":
        (out / "folder.md").mkdir(parents=True)
    elif cid == "i29-sw-resume-dir":
        (out / "d.csv").mkdir(parents=True)


@pytest.fixture(scope="module")
def refused(tmp_path_factory, fmu_file):
    """{case id: (process, its OUT folder, OUT's files before)} of every case, run
    concurrently."""
    base = tmp_path_factory.mktemp("cli_errors")
    files = _files(base)
    RESULTS_BEFORE.update(_snapshot(paths.results_dir()))

    def one(case):
        cid, line, _ = case
        out = base / cid / "out"
        out.parent.mkdir()
        _prepare(cid, out)
        words = line.split() if isinstance(line, str) else line
        args = [a.format(out=out, **files) for a in words]
        return cid, (_run(args)[0], out, _snapshot(out))

    with ThreadPoolExecutor(max_workers=4) as pool:
        done = dict(pool.map(one, CASES))
    RESULTS_AFTER.update(_snapshot(paths.results_dir()))
    return done


@pytest.mark.parametrize("cid, line, argument", CASES, ids=[c[0] for c in CASES])
def test_refused_with_one_line(refused, cid, line, argument):
    p, out, before = refused[cid]
    lines = p.stderr.strip().splitlines()
    where = f"{line}\nstdout: {p.stdout}\nstderr: {p.stderr}"
    assert p.returncode == 2, where
    assert "Traceback" not in p.stderr + p.stdout, where
    assert len(lines) == 1, where
    assert lines[0].startswith("pendulum-fmu"), where
    assert _names_argument(lines[0], argument), where
    if before:  # (a case that made its OUT: a folder where a file is to go)
        assert _snapshot(out) == before, f"{where}\nwrote: {list(out.rglob('*'))}"
    else:
        assert not out.exists(), f"{where}\nwrote: {list(out.rglob('*'))}"


def test_no_case_wrote_into_the_default_results(refused):
    """The bench cases have no --out: what they would write goes to results/ (and a case
    whose --out were ignored would write there too)."""
    assert RESULTS_AFTER == RESULTS_BEFORE, {
        k: v for k, v in RESULTS_AFTER.items() if RESULTS_BEFORE.get(k) != v
    }


def test_the_argument_check_is_not_met_by_a_file_name():
    """(issue 25) `"csv" in line` was met by the echoed file name good.csv."""
    line = "pendulum-fmu animate: argument --out: invalid value '/t/good.csv.gif' (allowed: x)"
    assert not _names_argument(line, "csv")
    assert _names_argument("pendulum-fmu animate: argument csv: invalid value 'x'", "csv")
    assert _names_argument("pendulum-fmu x: unrecognized arguments: --frobnicate 1", "--frobnicate")


def test_there_are_enough_cases_for_every_subcommand():
    two = ("sweep", "bench")  # commands of two words
    lines = [c[1].split() if isinstance(c[1], str) else c[1] for c in CASES]
    words = {" ".join(w[: 2 if w[0] in two else 1]) for w in lines}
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


#: (case id, what its line must say): the misleading lines of issue 29
SAYS = {
    "i29-li-fmi3": "an FMI 2.0 FMU (this one is FMI 3.0",  # not "lacks directional derivatives"
    "i29-cl-h-neg-exp": "invalid value '-1e-3'",  # not argparse's "expected one argument"
    "i29-sw-grid-unknown": "mass is not an input",
    "i29-an-text": "line 5: 'abc' is not a number",  # (the header is line 1; was one off)
    "i29-an-header": "no data rows",
    "i29-ol-vdp": "VanDerPol has no F",
}


@pytest.mark.parametrize("cid", list(SAYS))
def test_the_line_says_what_is_wrong(refused, cid):
    p = refused[cid][0]
    assert SAYS[cid] in p.stderr, p.stderr
    assert "Warning" not in p.stderr, p.stderr
