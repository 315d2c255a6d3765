"""Shared fixtures of the FMU acceptance suite.

The FMU under test is target/fmu/InvertedPendulum.fmu (build it with
`cargo run --release -p build-fmu`), or the file named by the environment variable
INVERTED_PENDULUM_FMU (pendulum_fmu.paths).  Every FMU instance of the test process logs
to pendulum_fmu.fmu.LOGBOOK, so that a test can read what the FMU said.  Measured figures
(errors, drifts) are collected with the `figures` fixture and printed in the terminal
summary.  With RUN_REPORT set (scripts/test), the outcomes per test file are written to
$RUN_REPORT/pytest.tsv for the table of what ran.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from pendulum_fmu import paths
from pendulum_fmu.fmu import LOGBOOK, Instance, Model
from support import command

LOGBOOK.install()

_FIGURES: list[tuple[str, str]] = []


@pytest.fixture(scope="session")
def fmu_file():
    path = paths.pendulum_fmu()
    if not path.is_file():
        pytest.fail(f"FMU not found: {path} ({paths.BUILD_HINT})", pytrace=False)
    return path


@pytest.fixture(scope="session")
def model(fmu_file):
    m = Model(fmu_file)
    yield m
    m.cleanup()


@pytest.fixture(scope="session")
def open_loop_run(fmu_file, tmp_path_factory):
    """`pendulum-fmu open-loop` into a temporary folder: (the finished process, the folder)."""
    out = tmp_path_factory.mktemp("open_loop")
    return command("open-loop", "--fmu", fmu_file, "--out", out), out


@pytest.fixture
def sim_factory(model):
    """Create instances that are freed at the end of the test."""
    made = []

    def make(**kw):
        s = Instance(model, **kw)
        made.append(s)
        return s

    yield make
    for s in made:
        s.free()


class Figures:
    def __init__(self, nodeid):
        self.nodeid = nodeid

    def __call__(self, name: str, value, fmt: str = "{:.3e}"):
        text = fmt.format(value) if isinstance(value, int | float) else str(value)
        _FIGURES.append((name, text))
        print(f"{name}: {text}")


@pytest.fixture
def figures(request):
    return Figures(request.node.nodeid)


def _write_outcomes(stats, path: Path):
    """Per test file: passed, failed, skipped, errors, and the first skip's reason (for the
    table of what ran that scripts/test prints at its end)."""
    files: dict[str, dict] = {}
    for outcome in ("passed", "failed", "skipped", "error"):
        for r in stats.get(outcome, []):
            nodeid = getattr(r, "nodeid", "") or ""
            f = files.setdefault(nodeid.split("::")[0] or "(collection)", dict.fromkeys(_KINDS, 0))
            f[outcome] += 1
            if outcome == "skipped" and "reason" not in f:
                lr = r.longrepr
                f["reason"] = lr[2] if isinstance(lr, tuple) else str(lr)
    with path.open("w") as out:
        for name, f in sorted(files.items()):
            reason = " ".join(f.get("reason", "").split()).removeprefix("Skipped: ")
            counts = "\t".join(str(f[k]) for k in _KINDS)
            out.write(f"{name}\t{counts}\t{reason}\n")


_KINDS = ("passed", "failed", "skipped", "error")


def pytest_terminal_summary(terminalreporter):
    report_dir = os.environ.get("RUN_REPORT")
    if report_dir and Path(report_dir).is_dir():
        _write_outcomes(terminalreporter.stats, Path(report_dir) / "pytest.tsv")
    if not _FIGURES:
        return
    terminalreporter.section("measured figures")
    width = max(len(n) for n, _ in _FIGURES)
    for name, text in _FIGURES:
        terminalreporter.write_line(f"{name:<{width}}  {text}")
