"""The command's contract beyond a refused argument (issue 29): a run that failed exits 1 with
one line on stderr; Ctrl-C ends every command with one line and exit 130, keeping what a
resume needs; files get the user's umask; an installed package (no repository) finds the FMUs
in the current folder and writes there; the work a command takes is bounded.

The judge is the contract itself (exit codes, stderr's lines, the file system, the clock),
and, where a result is checked, something the code under test does not make: the FMU's own
message, the model's equilibria (theta = pi is upright), a file's mode by the umask's rule.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import stat
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from pendulum_fmu import paths
from pendulum_fmu.cli import main


def _run(args, cwd=None, env=None, timeout=300, umask=None):
    def preexec():
        if umask is not None:
            os.umask(umask)

    return subprocess.run(
        [sys.executable, "-m", "pendulum_fmu", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
        env=env,
        preexec_fn=preexec,
    )


def _lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.strip()]


def _csv(path: Path, rows, header="time,x,theta") -> Path:
    path.write_text(header + "\n" + "".join(",".join(map(str, r)) + "\n" for r in rows))
    return path


# ---- a run that failed: exit 1, one line, its FMU's message -------------------------------

FAILED_RUNS = {
    # the pendulum falls past phiMax = 0.5 rad at 0.107 s (fmi2Discard)
    "phiMax": (["--param", "phiMax=0.5"], "phiMax"),
    # RK4 with 1e-9 s internal steps: 1e6 per communication step, over the FMU's budget
    "budget": (["--param", "solver=RK4", "--param", "fixedStep=1e-9"], "step"),
    "heavy": (["--param", "m=1e300"], ""),
    # the FMI 3.0 file: its parameters are typed Float64 (they were taken for strings and the
    # figure's title raised), and the set-up check of FMI 2.0 is not made on it (a traceback)
    "fmi3": (
        ["--fmu", paths.fmu_dir() / "fmi3" / "InvertedPendulum.fmu", "--param", "phiMax=0.5"],
        "0.107",
    ),
}


@pytest.fixture(scope="module")
def failed_runs(tmp_path_factory, fmu_file):
    base = tmp_path_factory.mktemp("failed")

    def one(item):
        key, (args, _) = item
        out = base / key
        return key, (_run(["open-loop", "--out", out, *args], timeout=120), out)

    with ThreadPoolExecutor(max_workers=3) as pool:
        return dict(pool.map(one, FAILED_RUNS.items()))


@pytest.mark.parametrize("key", list(FAILED_RUNS))
def test_an_open_loop_run_that_failed_exits_1(failed_runs, key):
    """Exit 0 before, the FMU's message on stdout only and a summary that read like success
    ("final x(0 s)" of a 2-row CSV)."""
    p, out = failed_runs[key]
    where = f"stdout: {p.stdout}\nstderr: {p.stderr}"
    assert p.returncode == 1, where
    assert "Traceback" not in p.stdout + p.stderr, where
    lines = _lines(p.stderr)
    assert len(lines) == 1 and lines[0].startswith("pendulum-fmu open-loop: "), where
    assert FAILED_RUNS[key][1] in lines[0], where
    assert not [f for f in out.glob(".*")], "a temporary file left behind"


# ---- umask ---------------------------------------------------------------------------------


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_replacing_gives_the_umask_mode(tmp_path, mask):
    """The mode open() gives a new file: 0666 without the umask's bits (mkstemp: 0600)."""
    old = os.umask(mask)
    try:
        with paths.replacing(tmp_path / "f.csv") as tmp:
            tmp.write_text("x\n")
        plain = tmp_path / "plain.csv"
        plain.write_text("x\n")
    finally:
        os.umask(old)
    mode = stat.S_IMODE((tmp_path / "f.csv").stat().st_mode)
    assert mode == 0o666 & ~mask
    assert mode == stat.S_IMODE(plain.stat().st_mode)


def test_a_command_writes_with_the_umask(tmp_path, fmu_file):
    csv = _csv(tmp_path / "r.csv", [(0.1 * k, 0.01 * k, 3.1) for k in range(4)])
    out = tmp_path / "o"
    p = _run(
        ["animate", csv, "--out", out / "a.gif", "--no-mp4", "--max-frames", "2", "--dpi", "20"],
        umask=0o022,
    )
    assert p.returncode == 0, p.stderr
    for f in ("a.gif", "a_strip.png"):
        assert stat.S_IMODE((out / f).stat().st_mode) == 0o644, f


# ---- no repository: the current folder ---------------------------------------------------


def test_without_a_repository_the_current_folder(tmp_path, monkeypatch, capsys):
    """Installed (no REPO/Cargo.toml), the FMUs are looked for in ./target/fmu and the
    outputs go to ./results; --help says so; a missing FMU says where it was looked for."""
    monkeypatch.setattr(paths, "REPO", tmp_path / "site-packages")
    monkeypatch.delenv("PENDULUM_FMU_DIR", raising=False)
    monkeypatch.delenv("INVERTED_PENDULUM_FMU", raising=False)
    monkeypatch.chdir(tmp_path)
    assert paths.fmu_dir() == tmp_path / "target" / "fmu"
    assert paths.results_dir() == tmp_path / "results"
    with pytest.raises(SystemExit):
        main(["open-loop", "--help"])
    help_text = capsys.readouterr().out
    assert "the current folder" in help_text and "PENDULUM_FMU_DIR" in help_text
    assert main(["open-loop"]) == 2
    err = _lines(capsys.readouterr().err)
    assert len(err) == 1 and str(tmp_path / "target" / "fmu") in err[0], err
    assert not (tmp_path / "results").exists()


def test_pip_install_finds_the_fmus_in_the_current_folder(tmp_path, fmu_file):
    """`pip install .` (not editable) into a folder of its own: the installed command,
    run from a folder whose target/fmu holds the FMUs, finds them and writes ./results."""
    site, src = tmp_path / "site", tmp_path / "src"
    src.mkdir()  # a copy of the sources: the build leaves build/ and *.egg-info beside them
    shutil.copy(paths.REPO / "pyproject.toml", src)
    shutil.copytree(
        paths.REPO / "python", src / "python", ignore=shutil.ignore_patterns("*.egg-info")
    )
    build = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation"]
        + ["--target", str(site), str(src)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert build.returncode == 0, build.stderr
    work = tmp_path / "work"
    (work / "target").mkdir(parents=True)
    (work / "target" / "fmu").symlink_to(paths.fmu_dir())
    deps = [p for p in sys.path if p.endswith("site-packages")]
    env = {k: v for k, v in os.environ.items() if k not in ("PENDULUM_FMU_DIR", "PYTHONPATH")}
    env.pop("INVERTED_PENDULUM_FMU", None)
    env["PYTHONPATH"] = os.pathsep.join([str(site), *deps])
    probe = subprocess.run(
        [
            sys.executable,
            "-c",
            "import pendulum_fmu.paths as p; print(p.__file__, p.in_checkout())",
        ],
        capture_output=True,
        text=True,
        cwd=work,
        env=env,
    )
    assert probe.stdout.startswith(str(site)) and probe.stdout.split()[-1] == "False", probe
    p = _run(["open-loop"], cwd=work, env=env, umask=0o022)
    assert p.returncode == 0, p.stdout + p.stderr
    csv = work / "results" / "open_loop.csv"
    assert csv.is_file() and stat.S_IMODE(csv.stat().st_mode) == 0o644


# ---- Ctrl-C --------------------------------------------------------------------------------


def _long_csv(path: Path) -> Path:
    return _csv(path, [(0.01 * k, 0.001 * k, 3.1 + 0.001 * k) for k in range(20000)])


#: commands that run long enough to be interrupted (after the start of Python, ~3-5 s here)
LONG = {
    "open-loop": ["open-loop", "--param", "solver=RK4", "--param", "fixedStep=2e-7"],
    "closed-loop": ["closed-loop", "--t-end", "1000"],
    "linearize": ["linearize", "--duration", "60"],
    "animate": ["animate", "{csv}", "--out", "{out}/a.gif", "--max-frames", "5000", "--no-mp4"],
    "sweep-plain": ["sweep", "run", "--plain", "--name", "s", "--grid", "phi0=-0.2:0.2:400"],
    "sweep-dask": ["sweep", "run", "--workers", "1", "--name", "s", "--grid", "phi0=-0.2:0.2:400"],
}


#: a progress line of pendulum_fmu.progress: "sweep: 48/400 runs [00:04<00:29, ...]"
PROGRESS = re.compile(r"^\w+: .*\[\d+:\d\d<")


def _interrupt(args, out: Path, delay: float):
    """Run, SIGINT the process group after delay (as a terminal's Ctrl-C does: the command
    and every process it started), wait."""
    args = [str(a).format(out=out, csv=out.parent / "long.csv") for a in args]
    if "--out" not in args:
        args += ["--out", str(out)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "pendulum_fmu", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    time.sleep(delay)
    still_running = proc.poll() is None
    os.killpg(proc.pid, signal.SIGINT)
    t0 = time.monotonic()
    try:
        stdout, stderr = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        stdout, stderr = proc.communicate()
    return still_running, proc.returncode, stdout, stderr, time.monotonic() - t0


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory, fmu_file):
    base = tmp_path_factory.mktemp("ctrl_c")

    def one(item):
        key, args = item
        (base / key).mkdir()
        _long_csv(base / key / "long.csv")
        out = base / key / "out"
        delay = 12.0 if key == "sweep-dask" else 6.0  # (a LocalCluster starts first)
        return key, (_interrupt(args, out, delay), out)

    with ThreadPoolExecutor(max_workers=3) as pool:
        return dict(pool.map(one, LONG.items()))


@pytest.mark.parametrize("key", list(LONG))
def test_ctrl_c_is_one_line_and_exit_130(interrupted, key):
    (running, rc, stdout, stderr, seconds), out = interrupted[key]
    where = f"stdout: {stdout[-2000:]}\nstderr: {stderr[-3000:]}"
    assert running, f"it ended before Ctrl-C: {where}"
    assert rc == 130, where
    assert "Traceback" not in stderr + stdout, where
    lines = [x for x in _lines(stderr) if not PROGRESS.match(x)]  # (the sweep's progress)
    assert len(lines) == 1 and "interrupted (Ctrl-C)" in lines[0], where
    assert "interrupted" in _lines(stderr)[-1], where
    assert seconds < 30, f"{seconds:.0f} s to stop"
    left = [f.name for f in out.rglob(".*")] if out.exists() else []
    assert not left, f"temporary files left: {left}"


@pytest.mark.parametrize("key", ["sweep-plain", "sweep-dask"])
def test_ctrl_c_keeps_what_resume_needs(interrupted, key):
    """The sweep's CSV keeps the finished runs, whole rows that --resume takes."""
    from pendulum_fmu.cli import parser
    from pendulum_fmu.sweep.results import RowWriter
    from pendulum_fmu.sweep.study import describe

    _, out = interrupted[key]
    lines = interrupted[key][0][3]
    assert "--resume" in lines
    argv = [a for a in LONG[key]] + ["--out", str(out)]
    study = describe(parser(argv).parse_args(argv))
    with RowWriter(out / "s.csv", study.cases, resume=True) as w:
        assert len(w.done) < len(study.cases)


# ---- bounded work ------------------------------------------------------------------------


def test_two_rows_a_billion_seconds_apart_draw_two_frames(tmp_path, fmu_file, capsys):
    """600 identical frames in 64 s before."""
    csv = _csv(tmp_path / "r.csv", [(0.0, 0.0, 3.1), (1e9, 0.5, 3.2)])
    t0 = time.monotonic()
    rc = main(["animate", str(csv), "--out", str(tmp_path / "a.gif"), "--no-mp4"])
    assert rc == 0, capsys.readouterr()
    assert "(2 frames" in capsys.readouterr().out
    assert time.monotonic() - t0 < 30


def test_a_text_cell_is_reported_on_its_line(tmp_path, capsys):
    """The header is line 1: the fourth data row is line 5 (it was reported one row off)."""
    rows = [(0.0, 0.0, 3.1), (0.1, 0.0, 3.1), (0.2, 0.0, 3.1), (0.3, "abc", 3.1)]
    csv = _csv(tmp_path / "r.csv", rows)
    assert main(["animate", str(csv), "--out", str(tmp_path / "a.gif"), "--l", "0.3"]) == 2
    err = _lines(capsys.readouterr().err)
    assert len(err) == 1 and "line 5" in err[0] and "'abc'" in err[0], err


def test_linearize_names_the_point_it_trimmed_to(tmp_path, fmu_file, capsys):
    """--operating-point hanging with a guess at theta = 3.14159 trims to the upright point
    (theta = pi): the report says upright, not hanging."""
    import json

    rc = main(
        ["linearize", "--out", str(tmp_path), "--operating-point", "hanging"]
        + ["--guess", "0,0,3.14159,0", "--duration", "0.01"]
    )
    assert rc == 0, capsys.readouterr()
    result = json.loads((tmp_path / "linear_model.json").read_text())
    assert abs(result["operating_point"]["theta"] - 3.141592653589793) < 1e-9
    assert result["operating_point"]["name"] == "upright"
    assert "about the upright equilibrium" in (tmp_path / "linear_model.txt").read_text()
    assert "not the hanging one" in capsys.readouterr().out


def test_resume_refuses_a_row_it_did_not_write(tmp_path, fmu_file, capsys):
    """`abc` in a metric cell: the row counted as done and abc was carried on."""
    argv = ["sweep", "run", "--plain", "--out", str(tmp_path), "--name", "s"]
    argv += ["--grid", "phi0=0,0.1", "--set", "t_end=0.02"]
    assert main(argv) == 0, capsys.readouterr()
    csv = tmp_path / "s.csv"
    head, *rows = csv.read_text().splitlines()
    cols = head.split(",")
    cells = rows[0].split(",")
    cells[cols.index("x_end")] = "abc"
    csv.write_text("\n".join([head, ",".join(cells), *rows[1:]]) + "\n")
    before = csv.read_text()
    capsys.readouterr()
    assert main([*argv, "--resume"]) == 2
    err = _lines(capsys.readouterr().err)
    assert len(err) == 1 and "--resume" in err[0] and "'abc'" in err[0], err
    assert csv.read_text() == before


def test_help_says_where_fmus_and_outputs_are(capsys):
    for command in (["open-loop"], ["sweep", "run"], ["animate"]):
        with pytest.raises(SystemExit):
            main([*command, "--help"])
        text = capsys.readouterr().out
        assert "FMUs: " in text and "Outputs: " in text, command


def test_a_closed_loop_that_runs_away_is_one_line_in_bounded_time(tmp_path, fmu_file):
    """m = 0.1 kg (half the design's): the loop runs away (x to -7e5 m) and the FMU ends
    it; before, scipy's reference integrated the runaway for minutes and its RuntimeWarning
    and "larger nsteps" came after the line."""
    t0 = time.monotonic()
    p = _run(["closed-loop", "--param", "m=0.1", "--out", tmp_path], timeout=240)
    seconds = time.monotonic() - t0
    assert p.returncode == 1, p.stdout + p.stderr
    lines = _lines(p.stderr)
    assert len(lines) == 1 and lines[0].startswith("pendulum-fmu closed-loop: master own"), lines
    assert seconds < 120
    assert (tmp_path / "closed_loop_own.csv").is_file() and (tmp_path / "closed_loop.png").is_file()


def test_the_container_master_keeps_the_part_that_ran(tmp_path, fmu_file):
    """--h 0.5: the pendulum refuses a step at t = 1 s (its step budget); --help promises the
    CSV of the part that ran, and there was none."""
    p = _run(["closed-loop", "--master", "container", "--h", "0.5", "--out", tmp_path])
    assert p.returncode == 1, p.stdout + p.stderr
    assert "Traceback" not in p.stderr
    import numpy as np

    d = np.genfromtxt(tmp_path / "closed_loop_container.csv", delimiter=",", names=True)
    assert d["time"].tolist() == [0.0, 0.5, 1.0]  # the steps before the one refused


def test_robustness_help_says_control_effort(capsys):
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    text = capsys.readouterr().out
    assert "control effort" in text and "peak force" not in text
