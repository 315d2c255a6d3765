"""pendulum_fmu.sweep: parameter sweeps on a 2-worker Dask LocalCluster.

* the sweep gives bitwise the same numbers as the same runs done one by one in a plain loop
  (each run extracting and instantiating the FMUs, master.run's own way), although on the
  workers every run after the first reuses the instances through fmi2Reset;
* a run with a non-physical parameter (M = -1) and a run with a bad input are rows with status
  "failed" and the FMU's message / the exception text; the other runs complete;
* both workers did runs (the worker address is recorded per run), each extracted the FMUs once
  and instantiated one pendulum and one controller for all its runs;
* the CSV keeps every number exactly; a 2-D grid gives a heat map; the command works.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from distributed import Client

from pendulum_fmu import paths
from pendulum_fmu import sweep as S
from support import command

METRIC_KEYS = sorted(set(S.METRICS["closed"]) | set(S.METRICS["open"]))


def _cases():
    grid = S.grid_cases(
        {"phi0": [-0.6, 0.1, 0.7], "omega0": [-2.0, 0.5, 3.0]},
        {"Fmax": 20.0, "phiMax": 1.2, "r": 0.0, "r_time": 0.0, "t_end": 3.0},
    )
    extra = [
        {
            "m": 0.35,
            "l": 0.25,
            "r": 0.2,
            "r_time": 0.5,
            "phi0": 0.0,
            "t_end": 3.0,
        },  # a robustness cell
        {"M": -1.0, "t_end": 3.0},  # refused by the FMU's fmi2SetReal
        {"bogus": 1.0},  # refused by sweep.resolve: an exception
        {"mode": "open"},  # the tutorial's pulse run, 10 s at 1 ms
        {"mode": "open", "pulse": 0.0, "phi0": 0.2, "omega0": -1.0, "t_end": 2.0, "h": 0.01},
    ]
    return grid[:4] + extra[:2] + grid[4:7] + extra[2:] + grid[7:]


@pytest.fixture(scope="module")
def client(fmu_file):
    problem = paths.missing(paths.pendulum_fmu(), paths.controller_fmu())
    if problem:
        pytest.fail(problem, pytrace=False)
    cluster = S.local_cluster(workers=2)
    c = Client(cluster)
    c.wait_for_workers(2, timeout=60)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def swept(client):
    cases = _cases()
    return cases, S.run_sweep(cases, client=client)


@pytest.fixture(scope="module")
def plain():
    return S.run_plain(_cases())


def _by_case(rows):
    return {int(r["index"]): r for r in rows}


def test_sweep_equals_plain_loop_bitwise(swept, plain):
    cases, rows = swept
    assert len(rows) == len(cases) == len(plain)
    d, p = _by_case(rows), _by_case(plain)
    n_compared = 0
    for i, case in enumerate(cases):
        a, b = d[i], p[i]
        assert a["status"] == b["status"], (case, a["message"], b["message"])
        for k in METRIC_KEYS:
            if k in b:
                va, vb = a[k], b[k]
                if isinstance(vb, float) and math.isnan(vb):
                    assert math.isnan(va), (case, k)
                else:
                    assert va == vb, (case, k, va, vb)  # bitwise: no tolerance at all
                n_compared += 1
    assert n_compared > 60
    statuses = [d[i]["status"] for i in range(len(cases))]
    assert statuses.count("ok") >= 6 and statuses.count("discard") >= 1  # some starts fall
    assert statuses.count("failed") == 2


def test_tutorial_run_in_the_sweep(swept):
    cases, rows = swept
    tut = next(r for r in rows if r.get("mode") == "open" and "pulse" not in cases[int(r["index"])])
    assert tut["status"] == "ok"
    assert tut["t_reached"] == 10.0
    assert tut["x_end"] == pytest.approx(7.6, abs=0.05)  # model.md: x ~ 7.6 m
    assert 9.5 < tut["revolutions"] < 10.5  # about ten revolutions


def test_failed_runs_carry_the_message_and_the_sweep_goes_on(swept):
    cases, rows = swept
    bad = [r for r in rows if r["status"] == "failed"]
    assert len(bad) == 2
    neg = next(r for r in bad if r.get("M") == -1.0)
    assert "fmi2SetReal" in neg["message"]
    assert "cart mass M = -1 must be > 0" in neg["message"], neg["message"]  # the FMU's log line
    assert math.isnan(neg.get("x_end", math.nan))
    exc = next(r for r in bad if "bogus" in r)
    assert exc["message"].startswith("ValueError: unknown case keys ['bogus']")
    # runs after the failed ones, on the same workers and instances, completed normally
    later = [r for r in rows if int(r["index"]) > cases.index({"bogus": 1.0})]
    assert later and all(r["status"] in ("ok", "discard") for r in later)
    assert sum(r["status"] == "ok" for r in rows) >= 7


def test_both_workers_ran_and_reused_their_instances(swept, client):
    cases, rows = swept
    workers = {r["worker"] for r in rows}
    assert len(workers) == 2, workers
    assert workers <= set(client.scheduler_info()["workers"])
    name = S.FMUCache().name

    def stats(dask_worker):
        c = dask_worker.plugins[name]
        return c.extractions, c.instantiations, c.runs

    per_worker = client.run(stats)
    assert set(per_worker) == workers
    for addr, (extractions, instantiations, runs) in per_worker.items():
        assert extractions == 2  # the two FMUs, once per worker
        assert instantiations == 2  # one pendulum + one controller for all runs
        assert runs == sum(r["worker"] == addr for r in rows) >= 2


def test_csv_round_trip_and_heat_map(swept, tmp_path):
    cases, rows = swept
    path = S.write_csv(rows, tmp_path / "s.csv")
    back = S.read_csv(path)
    assert len(back) == len(rows)
    for a, b in zip(sorted(rows, key=lambda r: r["index"]), back):
        for k in ("x_end", "phi_end", "max_abs_F", "settling_time", "x0", "phi0", "omega0"):
            if k in a and isinstance(a[k], float):
                assert (math.isnan(a[k]) and math.isnan(b[k])) or a[k] == b[k], k
        assert b["status"] == a["status"] and b["message"] == a["message"]
    grid = [r for r in rows if r.get("Fmax") == 20.0]
    png = S.heatmap(
        grid,
        "phi0",
        "omega0",
        [("caught", "caught", ["#d73027", "#1a9850"], 0, 1)],
        tmp_path / "s.png",
    )
    assert png.stat().st_size > 5000
    xs, ys, Z = S.grid_values(grid, "phi0", "omega0", "caught")
    assert Z.shape == (3, 3)
    assert Z[np.searchsorted(ys, 0.5), np.searchsorted(xs, 0.1)] == 1.0  # near upright: caught


def test_random_sample_is_seeded():
    a = S.random_cases({"m": (0.1, 0.5), "l": (0.2, 0.4)}, 5, seed=3, fixed={"t_end": 1.0})
    b = S.random_cases({"m": (0.1, 0.5), "l": (0.2, 0.4)}, 5, seed=3, fixed={"t_end": 1.0})
    assert a == b and len(a) == 5
    assert all(0.1 <= c["m"] <= 0.5 and c["t_end"] == 1.0 for c in a)
    assert a != S.random_cases({"m": (0.1, 0.5), "l": (0.2, 0.4)}, 5, seed=4)


def test_command_roa_small(tmp_path):
    p = command("sweep", "roa", "--n", "3", "--t-end", "1", "--out", tmp_path, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "9 runs in" in p.stdout
    rows = S.read_csv(tmp_path / "roa.csv")
    assert len(rows) == 9 and (tmp_path / "roa.png").is_file()
    assert {r["status"] for r in rows} <= {"ok", "discard"}
