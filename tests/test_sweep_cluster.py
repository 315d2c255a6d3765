"""Sweeps on a cluster that changes under them: a real `dask scheduler` and `dask worker`
processes (each worker with its nanny, as a user starts them), not a LocalCluster.

* In the middle of a sweep one worker is stopped with SIGTERM (its nanny closes it: Dask
  tears the worker plugins down while the task thread is still inside the FMU) and another
  worker's process is killed with SIGKILL (its nanny starts a new one); then a new worker is
  started.  The sweep finishes; its CSV holds every case exactly once; every row is bitwise
  the plain loop's (status, metrics, trajectory digest); the workers that joined after the
  kills ran cases (they load the FMU cache plugin from the installed package when they
  register); no worker log shows a signal 11 or a worker that failed to start.
* The FMU cache torn down under a running run: the run's instances are not freed until it
  ends, the run's row is the plain loop's, and no run starts after the teardown.
"""

from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from distributed import Client

from pendulum_fmu import paths
from pendulum_fmu import sweep as S

BIN = Path(sys.executable).parent
METRIC_KEYS = sorted(set(S.METRICS["closed"]))
GRID = {"phi0": (-1.0, 1.0, 12), "omega0": (-3.0, 3.0, 12)}  # no phiMax: some diverge
FIXED = {"t_end": 2.0}
BAD_LOG = re.compile(
    r"signal 11|Segmentation fault|SIGSEGV|failure-to-start|ModuleNotFoundError|"
    r"Fatal Python error|failed to start"
)


def poll(what, check, timeout, every=0.1):
    """check() until it returns something true; its value.  Fails after timeout s."""
    deadline = time.monotonic() + timeout
    while True:
        got = check()
        if got:
            return got
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout} s waiting for {what}")
        time.sleep(every)


class Processes:
    """Processes started for a test, each in a session of its own (so that its whole
    process group, nanny and worker, can be killed), with its output in a log file."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.procs: dict[str, subprocess.Popen] = {}
        self.logs: dict[str, Path] = {}

    def start(self, name, *cmd) -> subprocess.Popen:
        log = self.logs[name] = self.folder / f"{name}.log"
        with open(log, "wb") as out:
            self.procs[name] = subprocess.Popen(
                [str(c) for c in cmd],
                stdout=out,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                start_new_session=True,
            )
        return self.procs[name]

    def log(self, name) -> str:
        return self.logs[name].read_text(errors="replace")

    def stop_all(self):
        for p in self.procs.values():
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
        for p in self.procs.values():
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                pass
        for p in self.procs.values():  # the worker processes a nanny left, if any
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass


@pytest.fixture
def processes(tmp_path):
    procs = Processes(tmp_path)
    yield procs
    procs.stop_all()


def _worker(processes, name, address):
    scratch = processes.folder / f"{name}-scratch"
    scratch.mkdir(exist_ok=True)
    return processes.start(
        name,
        BIN / "dask",
        "worker",
        address,
        "--name",
        name,
        "--nthreads",
        "1",
        "--nworkers",
        "1",
        "--host",
        "127.0.0.1",
        "--no-dashboard",
        "--death-timeout",
        "120",
        "--local-directory",
        scratch,
    )


def _names(client) -> dict[str, str]:
    """{worker name: address} of the workers the scheduler has now."""
    info = client.scheduler_info(n_workers=-1)["workers"]
    return {str(w["name"]): addr for addr, w in info.items()}


def _compare_bitwise(rows, plain):
    assert [int(r["index"]) for r in rows] == [int(r["index"]) for r in plain]
    n_compared = 0
    for a, b in zip(rows, plain):
        assert a["status"] == b["status"], (int(a["index"]), a["message"], b["message"])
        for k in METRIC_KEYS:
            if k not in b:
                continue
            va, vb = a[k], b[k]
            if isinstance(vb, float) and math.isnan(vb):
                assert isinstance(va, float) and math.isnan(va), (int(a["index"]), k)
            else:
                assert va == vb, (int(a["index"]), k, va, vb)  # bitwise: no tolerance
            n_compared += 1
    return n_compared


def _start_scheduler(processes, sched_file) -> str:
    """A `dask scheduler` on a free port of 127.0.0.1; its address."""
    processes.start(
        "scheduler",
        BIN / "dask",
        "scheduler",
        "--host",
        "127.0.0.1",
        "--port",
        "0",
        "--no-dashboard",
        "--scheduler-file",
        sched_file,
    )
    poll("the scheduler file", lambda: sched_file.is_file() and sched_file.stat().st_size, 60)
    return json.loads(sched_file.read_text())["address"]


def _start_sweep(processes, address, out) -> subprocess.Popen:
    """`pendulum-fmu sweep run` of GRID and FIXED on the scheduler, into out/lost.csv."""
    axes = [f"{k}={lo}:{hi}:{n}" for k, (lo, hi, n) in GRID.items()]
    return processes.start(
        "sweep",
        sys.executable,
        "-m",
        "pendulum_fmu",
        "sweep",
        "run",
        "--scheduler",
        address,
        *(a for ax in axes for a in ("--grid", ax)),
        *(a for k, v in FIXED.items() for a in ("--set", f"{k}={v}")),
        "--out",
        out,
        "--name",
        "lost",
    )


def _lose_and_add_workers(processes, client, original, address, csv, n_cases, name) -> int:
    """Mid-sweep, with both workers inside tasks: B's worker process killed (its nanny
    restarts it), A closed gracefully, C started; waits until C and the restarted B have
    the FMU cache plugin `name`.  The number of rows written before the kills."""

    def rows_written():
        if not csv.is_file():
            return 0
        return max(0, len(csv.read_text().splitlines()) - 1)

    # mid-sweep: some rows are in, and both workers are inside tasks
    poll("the first rows", lambda: rows_written() >= n_cases // 10, 180)
    poll(
        "both workers inside tasks",
        lambda: all(client.processing()[original[n]] for n in ("A", "B")),
        30,
        every=0.02,
    )
    done_before = rows_written()
    pids = client.run(os.getpid)
    os.kill(pids[original["B"]], signal.SIGKILL)  # B's worker process: its nanny restarts it
    os.kill(processes.procs["A"].pid, signal.SIGTERM)  # A's nanny: a graceful close
    _worker(processes, "C", address)  # a new worker

    def joined_with_the_cache(worker):
        address = _names(client).get(worker)
        if address is None or address in original.values():
            return False
        has = client.run(lambda dask_worker: name in dask_worker.plugins, workers=[address])
        return has.get(address, False)

    poll("worker C with the FMU cache", lambda: joined_with_the_cache("C"), 180, every=0.5)
    poll("B restarted with the FMU cache", lambda: joined_with_the_cache("B"), 180, every=0.5)
    return done_before


def _assert_rows_are_the_plain_loops(csv, n_cases, newcomers) -> set:
    """Every case once, in order, bitwise the plain loop's, some run by the newcomers; the
    workers that wrote rows."""
    rows = S.read_csv(csv)
    indices = [int(r["index"]) for r in rows]
    assert indices == list(range(n_cases))  # every case, once, in case order
    cases = S.grid_cases(
        {k: np.linspace(lo, hi, n).tolist() for k, (lo, hi, n) in GRID.items()},
        {**FIXED, "mode": "closed"},
    )
    plain = S.run_plain(cases, reuse=True)  # (bitwise the same as fresh instances: test_sweep)
    assert _compare_bitwise(rows, plain) > 5 * n_cases
    statuses = {r["status"] for r in rows}
    assert {"ok", "diverged"} <= statuses and "failed" not in statuses, statuses
    by = {r["worker"] for r in rows}
    assert by & newcomers, (by, newcomers)  # workers that joined after the kills did runs
    return by


def _assert_worker_logs(processes, name) -> dict[str, str]:
    """No crash or failed start in any log; B killed and restarted, A torn down, both with
    the FMU cache plugin `name`.  The logs."""
    logs = {n: processes.log(n) for n in ("scheduler", "A", "B", "C")}
    for n, text in logs.items():
        bad = BAD_LOG.findall(text)
        assert not bad, f"{n}.log: {bad}\n{text[-4000:]}"
    assert "Worker process" in logs["B"] and "was killed by signal 9" in logs["B"]
    assert logs["B"].count(f"Starting Worker plugin {name}") == 2  # B, and B restarted
    assert f"Removing Worker plugin {name}" in logs["A"]  # A's teardown ran
    return logs


def test_sweep_survives_lost_and_added_workers(processes, tmp_path, figures):
    problem = paths.missing(paths.pendulum_fmu(), paths.controller_fmu())
    if problem:
        pytest.fail(problem, pytrace=False)

    address = _start_scheduler(processes, tmp_path / "scheduler.json")
    for worker in ("A", "B"):
        _worker(processes, worker, address)
    n_cases = math.prod(n for _, _, n in GRID.values())
    out = tmp_path / "out"
    csv = out / "lost.csv"
    name = S.FMUCache().name
    client = Client(address, timeout=60)
    try:
        client.wait_for_workers(2, timeout=120)
        original = _names(client)
        sweep = _start_sweep(processes, address, out)
        done_before = _lose_and_add_workers(
            processes, client, original, address, csv, n_cases, name
        )
        rc = sweep.wait(timeout=300)
        assert rc == 0, processes.log("sweep")[-3000:]
        assert processes.procs["A"].wait(timeout=60) == 0, processes.log("A")[-3000:]
        newcomers = set(_names(client).values()) - set(original.values())
    finally:
        client.close()

    by = _assert_rows_are_the_plain_loops(csv, n_cases, newcomers)
    assert done_before < n_cases

    logs = _assert_worker_logs(processes, name)
    in_progress = re.findall(r"torn down with (\d+) run", logs["A"])
    figures("sweep: rows in when the workers were killed", f"{done_before} of {n_cases}")
    figures("sweep: runs in progress at A's teardown", in_progress[0] if in_progress else "0")
    figures("sweep: workers that did runs", len(by), "{}")


def test_teardown_under_a_running_run_waits_for_it():
    """FMUCache.teardown while a run is inside master.run on another thread."""
    cache = S.FMUCache().setup()
    case = {"phi0": 0.2, "t_end": 3.0, "h": 1e-3}
    at_half, torn_down = threading.Event(), threading.Event()

    def progress(t, t_end):
        if t >= t_end / 2 and not at_half.is_set():
            at_half.set()
            assert torn_down.wait(60)

    got = {}
    runner = threading.Thread(
        target=lambda: got.update(row=S.run_case(case, cache, progress=progress))
    )
    runner.start()
    assert at_half.wait(60)
    pend, ctrl = cache._pairs[0].instances
    cache.teardown()  # (Dask's plugin teardown, from the event loop's thread)
    assert pend.fmu.component is not None and ctrl.fmu.component is not None
    assert cache.frees == 0 and cache.dir.is_dir()
    torn_down.set()
    runner.join(60)
    assert not runner.is_alive()
    assert pend.fmu.component is None and ctrl.fmu.component is None  # freed by the run
    assert cache.frees == 2 and not cache.dir.exists()
    row = got["row"]
    plain = S.run_plain([case])[0]
    assert row["status"] == plain["status"] == "ok"
    assert row["digest"] == plain["digest"] and row["x_end"] == plain["x_end"]
    with pytest.raises(S.Abandoned):  # no run starts on a torn-down cache
        S.run_case(case, cache)
