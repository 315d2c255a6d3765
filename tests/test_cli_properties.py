"""The bad-input contract of `pendulum-fmu`, as a property (issue 29): for argument values
and input files that hypothesis generates, every subcommand ends with exit code 0, 1 or 2;
never a traceback; a refusal (2) is one line on stderr that starts with the command's name and
leaves no file behind; a run that failed (1) says so on stderr; no temporary file is left;
each call ends in bounded time.

The calls are in-process (pendulum_fmu.cli.main with stdout and stderr captured, warnings
printed as Python prints them), a few hundred in all.  The generated values mix the plain
mistakes (nan, inf, negative, huge, text, empty, a file of another kind, another FMU) with
values that run; the runs are kept cheap (short --t-end, few frames, small grids), so a value
that would run long is among the huge ones, which must be refused.
"""

from __future__ import annotations

import contextlib
import io
import shutil
import tempfile
import time
import warnings
import zipfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from pendulum_fmu import paths
from pendulum_fmu.cli import main

SECONDS = 60  # the most one call may take on a loaded machine
SETTINGS = dict(
    deadline=None,
    database=None,
    derandomize=True,  # the same cases on every run: a failure in CI is found again
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

NUMBERS = ["0", "-1", "1", "0.5", "2", "1e-3", "-1e-3", "nan", "inf", "-inf", "1e300", "1e9"]
NUMBERS += ["abc", "", "3.0", "0x10", "1,2", "1e-320", " 1"]


def numbers(*extra):
    return st.sampled_from(NUMBERS + list(extra))


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Input files of every kind, made once: result CSVs good and bad, FMUs and not."""
    base = tmp_path_factory.mktemp("prop_files")
    (base / "notes.txt").write_text("not a table\n")
    (base / "empty.fmu").write_bytes(b"")
    with zipfile.ZipFile(base / "nomd.fmu", "w") as z:
        z.writestr("x.txt", "no model description")
    (base / "folder.fmu").mkdir()
    (base / "folder.csv").mkdir()
    fmus = paths.fmu_dir()
    return {
        "base": base,
        "fmu": [
            str(fmus / "InvertedPendulum.fmu"),
            str(fmus / "fmi3" / "InvertedPendulum.fmu"),
            str(fmus / "VanDerPol.fmu"),
            str(fmus / "StateFeedback.fmu"),
            str(base / "empty.fmu"),
            str(base / "nomd.fmu"),
            str(base / "folder.fmu"),
            str(base / "notes.txt"),
            str(base / "missing.fmu"),
            "",
        ],
    }


def _snapshot(folder: Path) -> dict:
    return {str(f): f.stat().st_mtime_ns for f in folder.rglob("*")} if folder.exists() else {}


def check_contract(argv: list[str], out: Path, inputs: Path):
    """Run main(argv) in this process and hold it to the contract."""
    before = _snapshot(inputs)
    so, se = io.StringIO(), io.StringIO()

    def show(message, category, filename, lineno, file=None, line=None):
        se.write(warnings.formatwarning(message, category, filename, lineno, line))

    t0 = time.monotonic()
    with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            warnings.showwarning = show
            try:
                rc = main(argv)
            except SystemExit as e:  # argparse's own exits (--help: 0, an error: 2)
                rc = e.code
    seconds = time.monotonic() - t0
    event(f"exit {rc}")  # (--hypothesis-show-statistics: how many ran, failed, were refused)
    err = se.getvalue()
    lines = [line for line in err.splitlines() if line.strip()]
    where = f"{argv}\nrc {rc}, {seconds:.1f} s\nstdout: {so.getvalue()[-1500:]}\nstderr: {err}"
    assert rc in (0, 1, 2), where
    assert "Traceback" not in err + so.getvalue(), where
    assert seconds < SECONDS, where
    if rc == 2:
        assert len(lines) == 1 and lines[0].startswith("pendulum-fmu"), where
        assert not out.exists() or not any(out.rglob("*")), f"{where}\nwrote {list(out.rglob('*'))}"
    if rc == 1:
        assert lines, where
    assert _snapshot(inputs) == before, f"{where}\nchanged an input"
    left = [f for f in out.rglob(".*")] if out.exists() else []
    assert not left, f"{where}\ntemporary files left: {left}"


@contextlib.contextmanager
def scratch():
    d = Path(tempfile.mkdtemp(prefix="prop-"))
    try:
        yield d
    finally:
        shutil.rmtree(d, ignore_errors=True)


def options(pool: dict):
    """A list of (option, value) pairs drawn from pool {option: strategy of its values, or
    None for a flag}; each option at most once, some left out."""
    return st.lists(st.sampled_from(sorted(pool)), unique=True, max_size=4).flatmap(
        lambda names: st.tuples(
            *[
                pool[n].map(lambda v, n=n: (n, v)) if pool[n] is not None else st.just((n, None))
                for n in names
            ]
        )
    )


def argv_of(words, pairs) -> list[str]:
    argv = list(words)
    for name, value in pairs:
        argv += [name] if value is None else [name, value]
    return argv


def params(names):
    """NAME=VALUE items of these names (and some that are no parameter, or no assignment)."""
    item = st.tuples(st.sampled_from([*names, "mass", "N", ""]), numbers("RK4", "Automatic", "5"))
    text = item.map(lambda p: f"{p[0]}={p[1]}") | st.sampled_from(["m", "=1", "m=", "m=1=2"])
    return st.lists(text, max_size=3)


PENDULUM = ["M", "m", "b", "l", "I", "g", "solver", "fixedStep", "phiMax"]
CONTROLLER = ["K1", "K2", "K3", "K4", "Nbar", "Fmax"]


def _with_params(argv, items):
    for it in items:
        argv += ["--param", it]
    return argv


# ---- open-loop ------------------------------------------------------------------------------


@settings(max_examples=25, **SETTINGS)
@given(data=st.data())
def test_open_loop(files, data):
    pool = {
        "--fmu": st.sampled_from(files["fmu"]),
        "--relative-tolerance": numbers("1e-6", "0.999"),
    }
    pairs = data.draw(options(pool))
    items = data.draw(params(PENDULUM))
    with scratch() as d:
        out = d / "out"
        argv = _with_params(argv_of(["open-loop", "--out", str(out)], pairs), items)
        if not any(it.startswith("phiMax=") for it in items):
            argv += ["--param", "phiMax=0.05"]  # (a valid run falls at once: cheap, exit 1)
        check_contract(argv, out, files["base"])


# ---- closed-loop ----------------------------------------------------------------------------


@settings(max_examples=40, **SETTINGS)
@given(data=st.data())
def test_closed_loop(files, data):
    pool = {
        "--h": numbers("0.005", "0.003", "0.01"),
        "--master": st.sampled_from(["own", "nope", ""]),
        "--fmax": numbers("5", "20"),
        "--phi-max": numbers("0.3", "1.2"),
        "--coupling": st.sampled_from(["jacobi", "gauss-seidel", "x"]),
        "--derivatives": None,
        "--lagged": None,
    }
    pairs = data.draw(options(pool))
    t_end = data.draw(st.sampled_from(["0.03", "0.02", "0", "-1", "nan", "1e9", "0.0105", "x"]))
    items = data.draw(params(PENDULUM + CONTROLLER))
    with scratch() as d:
        out = d / "out"
        argv = argv_of(["closed-loop", "--out", str(out), "--t-end", t_end], pairs)
        check_contract(_with_params(argv, items), out, files["base"])


# ---- animate --------------------------------------------------------------------------------

COLUMNS = ["time", "x", "theta", "phi", "F", "pos", ""]
CELLS = ["0", "0.1", "-0.2", "3.14", "nan", "inf", "1e12", "abc", "", "1e-300"]
CLEAN = ["0", "0.1", "-0.2", "3.14", "1e-300", "-1e5"]


@st.composite
def result_csv(draw):
    if draw(st.booleans()):  # a file the command takes (numbers, time increasing), mostly
        header, n, times, cells_of = ["time", "x", "theta"], draw(st.integers(1, 6)), "", CLEAN
    else:
        header = draw(st.lists(st.sampled_from(COLUMNS), min_size=0, max_size=5))
        if draw(st.booleans()):
            header = ["time", "x", "theta", *header]
        n = draw(st.integers(0, 6))
        times = draw(st.sampled_from(["increasing", "decreasing", "equal", "cells", "wide"]))
        cells_of = CELLS
    rows = []
    for k in range(n):
        cells = [draw(st.sampled_from(cells_of)) for _ in header]
        if header and header[0] == "time" and times != "cells":
            t = {"decreasing": 1 - 0.05 * k, "equal": 0.0, "wide": 1e8 * k}.get(times, 0.05 * k)
            cells[0] = repr(t)
        rows.append(",".join(cells))
    if cells_of is CELLS and draw(st.booleans()) and rows:
        rows[-1] += ",extra"
    return ",".join(header) + "\n" + "".join(r + "\n" for r in rows)


@settings(max_examples=40, **SETTINGS)
@given(data=st.data(), text=result_csv())
def test_animate(files, data, text):
    pool = {
        "--l": numbers("0.3"),
        "--fps": numbers("25", "1e6"),
        "--speed": numbers("1e-9", "1e9"),
        "--dpi": st.sampled_from(["10", "20", "9", "100000", "x"]),
        "--view": st.sampled_from(["auto", "follow", "fixed", "x"]),
        "--width": numbers(),
        "--strip-frames": st.sampled_from(["1", "2", "0", "1000", "x"]),
        "--fmu": st.sampled_from(files["fmu"]),
        "--no-gif": None,
    }
    pairs = data.draw(options(pool))
    with scratch() as d:
        csv = d / "in.csv"
        csv.write_text(text)
        out = d / "out"
        suffix = data.draw(st.sampled_from([".gif", ".gif", ".png", ""]))
        argv = argv_of(["animate", str(csv), "--out", str(out / f"a{suffix}")], pairs)
        argv += ["--max-frames", data.draw(st.sampled_from(["2", "3", "0", "100000"]))]
        if "--dpi" not in argv:
            argv += ["--dpi", "20"]
        mp4 = data.draw(st.sampled_from(["--no-mp4", "--no-mp4", "both"]))
        argv += ["--no-mp4"] + (["--mp4", str(out / "a.mp4")] if mp4 == "both" else [])
        snapshot = files["base"]
        check_contract(argv, out, snapshot)


# ---- linearize ------------------------------------------------------------------------------


@settings(max_examples=20, **SETTINGS)
@given(data=st.data())
def test_linearize(files, data):
    pool = {
        "--fmu": st.sampled_from(files["fmu"]),
        "--operating-point": st.sampled_from(["upright", "hanging", "sideways"]),
        "--force": numbers(),
        "--guess": st.sampled_from(["0,0,3.14159,0", "0,0,1.5,0", "1,2,3", "0,0,nan,0", "a,b,c,d"]),
        "--impulse": numbers(),
    }
    pairs = data.draw(options(pool))
    duration = data.draw(st.sampled_from(["0.005", "0.01", "0.001", "1e4", "nan", "x"]))
    items = data.draw(params(PENDULUM))
    with scratch() as d:
        out = d / "out"
        argv = argv_of(["linearize", "--out", str(out), "--duration", duration], pairs)
        check_contract(_with_params(argv, items), out, files["base"])


# ---- sweep ----------------------------------------------------------------------------------

SWEEP_INPUTS = ["phi0", "m", "l", "Fmax", "solver", "h", "t_end", "mode", "guard", "mass"]


def grid_axis():
    spec = st.sampled_from(
        ["0:0.1:2", "0.1,0.2", "0:1:1", "0:1:0", "0:1:2.5", "0:1:1000000000000", "a:b:3", "1"]
    )
    return st.tuples(st.sampled_from(SWEEP_INPUTS), spec).map(lambda p: f"{p[0]}={p[1]}")


@settings(max_examples=40, **SETTINGS)
@given(data=st.data())
def test_sweep_run(files, data):
    pool = {
        "--grid": grid_axis(),
        "--range": st.sampled_from(["phi0=-0.1:0.1", "phi0=1:-1", "mode=0:1", "m=a:b"]),
        "--sample": st.sampled_from(["2", "0", "-1", "1000000000000", "x"]),
        "--set": st.sampled_from(["h=0.005", "h=0", "solver=RK4", "mode=open", "guard=2", "x=1"]),
        "--name": st.sampled_from(["s", "", "../x", ".hidden", "a/b", "folder"]),
        "--workers": st.sampled_from(["1", "0", "x"]),
        "--scheduler": st.sampled_from(["nonsense", "tcp://127.0.0.1:1"]),
        "--mode": st.sampled_from(["open", "closed", "half"]),
        "--resume": None,
        "--traces": None,
        "--no-guard": None,
    }
    pairs = data.draw(options(pool))
    with scratch() as d:
        out = d / "out"
        argv = argv_of(["sweep", "run", "--plain", "--out", str(out)], pairs)
        if not any(p[0] == "--set" and p[1].startswith(("t_end", "h=")) for p in pairs):
            argv += ["--set", "t_end=0.02"]
        check_contract(argv, out, files["base"])


@settings(max_examples=12, **SETTINGS)
@given(data=st.data())
def test_sweep_studies(files, data):
    study = data.draw(st.sampled_from(["roa", "robustness"]))
    axes = {"roa": ("--phi0", "--omega0"), "robustness": ("--m", "--l")}[study]
    pool = {
        axes[0]: st.sampled_from(["-0.1:0.1", "0.1:-0.1", "a:b", "0.2:0.3"]),
        axes[1]: st.sampled_from(["0.2:0.3", "-1:0.5", "1"]),
        "--n": st.sampled_from(["2", "1", "1000000", "x"]),
        "--phi-max": numbers("1.2"),
    }
    pairs = data.draw(options(pool))
    with scratch() as d:
        out = d / "out"
        argv = argv_of(["sweep", study, "--plain", "--out", str(out), "--t-end", "0.02"], pairs)
        if "--n" not in argv:
            argv += ["--n", "2"]
        check_contract(argv, out, files["base"])


# ---- bench and report: one argument at least is refused (a valid run takes minutes) -------

BENCH_BAD = {
    "accuracy": [("--fmu", "{fmu}")],
    "fmpy": [("--repeat", "0"), ("--repeat", "x"), ("--solver", "3"), ("--fmu", "{fmu}")],
    "stiff": [("--repeat", "0"), ("--repeat", "1000"), ("--repeat", "-1")],
    "coupling": [("--steps", "0,1"), ("--steps", "x"), ("--steps", "2"), ("--steps", "")],
    "sweep": [("--n", "1"), ("--n", "1000"), ("--repeat", "0"), ("--study", "x")],
}


@settings(max_examples=20, **SETTINGS)
@given(data=st.data())
def test_bench_and_report(files, data):
    command = data.draw(st.sampled_from([*BENCH_BAD, "report"]))
    with scratch() as d:
        out = d / "out"
        if command == "report":
            bad = data.draw(
                st.sampled_from(
                    [str(out / "f.txt"), str(files["base"] / "folder.csv"), "", str(d / "x.md/y")]
                )
            )
            argv = ["report", "--out", bad, "--only", "accuracy"]
        else:
            name, value = data.draw(st.sampled_from(BENCH_BAD[command]))
            if value == "{fmu}":  # another FMU, or no FMU (the pendulum runs for minutes)
                value = data.draw(st.sampled_from(files["fmu"][2:]))
            argv = ["bench", command, name, value]
        check_contract(argv, out, files["base"])
