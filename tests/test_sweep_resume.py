"""A sweep's CSV written as the rows arrive, and `--resume`.

* RowWriter keeps one row per case: a second row of a case (a retried task) is dropped.
* `pendulum-fmu sweep run` stopped part-way (its CSV cut, the last line cut short as a lost
  client leaves it) and run again with --resume runs only the cases not in the CSV; the
  CSV then holds every case once, and each row's numbers are bitwise those of an
  uninterrupted sweep.
* --resume refuses the CSV of another sweep, and leaves it as it was.
* The command prints its progress: runs done of all, runs per second, the time left; a
  single run prints its simulated time.
"""

from __future__ import annotations

import math

import pytest

from pendulum_fmu import sweep as S
from support import command

GRID = ("--grid", "phi0=-0.6:0.6:3", "--grid", "omega0=-2:2:2", "--set", "t_end=1")
VARYING = ("worker", "seconds")  # the columns that differ between two sweeps of one case


def _sweep(out, *extra):
    return command("sweep", "run", *GRID, "--out", out, "--name", "g", *extra, timeout=240)


@pytest.fixture(scope="module")
def full(tmp_path_factory, fmu_file):
    out = tmp_path_factory.mktemp("full")
    p = _sweep(out, "--workers", "2")
    assert p.returncode == 0, p.stderr
    return p, out / "g.csv"


def _same_rows(a, b):
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        assert ra.keys() == rb.keys()
        for k in ra:
            if k in VARYING:
                continue
            va, vb = ra[k], rb[k]
            if isinstance(va, float) and math.isnan(va):
                assert isinstance(vb, float) and math.isnan(vb), k
            else:
                assert va == vb, (int(ra["index"]), k, va, vb)


def test_writer_keeps_one_row_per_case(tmp_path):
    cases = [{"phi0": 0.1}, {"phi0": 0.2}]
    with S.RowWriter(tmp_path / "w.csv", cases) as w:
        assert w.write({**cases[1], "index": 1, "status": "ok", "x_end": 1.5})
        assert w.write({**cases[0], "index": 0, "status": "ok", "x_end": 0.5})
        assert not w.write({**cases[1], "index": 1, "status": "ok", "x_end": 9.9})
    rows = S.read_csv(tmp_path / "w.csv")
    assert [(int(r["index"]), r["x_end"]) for r in rows] == [(0, 0.5), (1, 1.5)]


def test_resume_runs_only_the_missing_cases(full, tmp_path):
    p, full_csv = full
    lines = full_csv.read_text().splitlines(keepends=True)
    n = len(lines) - 1
    assert n == 6
    part = tmp_path / "g.csv"  # as a lost client leaves it: 2 rows, then a line cut short
    part.write_text("".join(lines[:3]) + lines[3][: len(lines[3]) // 2])
    p2 = _sweep(tmp_path, "--resume", "--plain")
    assert p2.returncode == 0, p2.stderr
    assert f"resuming {part}: 2 of 6 runs done" in p2.stderr
    assert "4 runs in" in p2.stdout
    _same_rows(S.read_csv(part), S.read_csv(full_csv))
    # again: nothing left to run
    p3 = _sweep(tmp_path, "--resume", "--plain")
    assert p3.returncode == 0 and "0 runs in" in p3.stdout, p3.stdout + p3.stderr
    _same_rows(S.read_csv(part), S.read_csv(full_csv))


def test_resume_refuses_another_sweeps_csv(full, tmp_path):
    _, full_csv = full
    other = tmp_path / "g.csv"
    other.write_text(full_csv.read_text())
    p = command(
        "sweep", "run", "--grid", "phi0=-0.5:0.5:3", "--grid", "omega0=-2:2:2",
        "--set", "t_end=1", "--out", tmp_path, "--name", "g", "--resume", "--plain",
    )  # fmt: skip
    assert p.returncode == 2
    assert "row 0 is not case 0 of this sweep" in p.stderr
    assert other.read_text() == full_csv.read_text()


def test_progress_lines(full, tmp_path):
    p, _ = full
    lines = [ln for ln in p.stderr.splitlines() if ln.startswith("sweep: ")]
    assert lines and lines[-1].startswith("sweep: 6/6 runs [")
    assert "run/s" in lines[-1] or "s/run" in lines[-1]
    assert "<00:00" in lines[-1]  # nothing left
    one = command("sweep", "run", "--set", "t_end=2", "--out", tmp_path, "--name", "one")
    assert one.returncode == 0, one.stderr
    assert "run: t = 2/2 s [" in one.stderr, one.stderr
