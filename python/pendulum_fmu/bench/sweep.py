"""Runs per second of one sweep (pendulum_fmu.sweep), done

  plain, fresh    one process, the runs one by one, each extracting and instantiating both
                  FMUs (master.run without instances)
  plain, reuse    one process, one pendulum + controller, fmi2Reset between runs
  dask, 1 worker  LocalCluster, 1 worker process (1 thread), instances reused per worker
  dask, 2 workers LocalCluster, 2 worker processes
  ... no guard    the same without the divergence guard (guard = 0)

--diverging: instead, the grid of issue 12 that diverges over most of its area: phi0 in
[-1, 1] x omega0 in [-3, 3] (--n 40: 1600 runs), the closed loop of 5 s at 5 ms without
phiMax and without Fmax, on 2 workers, with the divergence guard and without it (then each
runaway ends only when the FMU's own fail-fast returns fmi2Discard).  It prints the wall
time, the runs' statuses, their summed CPU time (the runs' own seconds) and the longest run.

The variants run interleaved, round by round (--repeat rounds), and the best round of each
counts.  The Dask figures count the sweep call on a started cluster: plugin registration,
the workers' one-time FMU extraction and instantiation, scheduling and gathering; the
clusters' start-up is printed apart.  A benchmark, not a test: it prints, it asserts nothing
except that every variant gives the same rows (bitwise digests; with --diverging, the rows
that stay bounded).
"""

from __future__ import annotations

import os
import time

import numpy as np

from pendulum_fmu import argtypes, paths
from pendulum_fmu import sweep as S
from pendulum_fmu.fmu import LOGBOOK


def digests(rows, bounded_only=False):
    rows = sorted(rows, key=lambda r: r["index"])
    if bounded_only:
        return [(r["index"], r.get("digest")) for r in rows if r["status"] == "ok"]
    return [(r["status"], r.get("digest")) for r in rows]


def configure(ap):
    ap.add_argument("--study", choices=tuple(S.STUDIES), default="roa")
    ap.add_argument(
        "--n",
        type=argtypes.count(2, 100),
        default=12,
        help="grid points per axis, 2 to 100 (default 12)",
    )
    ap.add_argument(
        "--repeat",
        type=argtypes.count(1, 100),
        default=1,
        help="rounds, 1 to 100; the best of each variant",
    )
    ap.add_argument(
        "--diverging",
        action="store_true",
        help="issue 12's grid without phiMax (use --n 40): guard on / off on 2 workers",
    )


def _clusters(sizes):
    from distributed import Client

    made = {}
    for n in sizes:
        t0 = time.perf_counter()
        cluster = S.local_cluster(n)
        client = Client(cluster, set_as_default=False)
        client.wait_for_workers(n)
        print(f"  (LocalCluster with {n} worker(s) started in {time.perf_counter() - t0:.2f} s)")
        made[n] = (cluster, client)
    return made


def _cpu(client):
    """The CPU seconds the workers' processes have used (0 without a client)."""
    return sum(client.run(time.process_time).values()) if client is not None else 0.0


def _interleaved(variants, rounds, client=None):
    """{name: (best seconds, rows, workers' CPU seconds) of the best round}, the variants run
    round by round."""
    best = {}
    for k in range(rounds):
        for name, fn in variants:
            cpu = _cpu(client)
            t0 = time.perf_counter()
            rows = fn()
            dt = time.perf_counter() - t0
            cpu = _cpu(client) - cpu
            if name not in best or dt < best[name][0]:
                best[name] = (dt, rows, cpu)
            print(f"  round {k + 1}: {name:<24} {dt:7.2f} s", flush=True)
    return best


def command(a) -> int:
    argtypes.require(paths.pendulum_fmu(), paths.controller_fmu())
    LOGBOOK.install()  # this process's FMU log goes to the logbook, not stdout
    if a.diverging:
        return _diverging(a)
    cases = S.study_cases(a.study, a.n)
    print(
        f"{a.study}: {len(cases)} runs (5 s at 5 ms each, up to 1000 steps), "
        f"{os.cpu_count()} CPU(s)"
    )
    unguarded = [{**c, "guard": 0.0} for c in cases]
    clusters = _clusters((1, 2))
    try:
        c1, c2 = clusters[1][1], clusters[2][1]
        variants = [
            ("plain, fresh", lambda: S.run_plain(cases, reuse=False)),
            ("plain, reuse", lambda: S.run_plain(cases, reuse=True, capture_log=True)),
            ("plain, reuse, no guard", lambda: S.run_plain(unguarded, reuse=True)),
            ("dask, 1 worker", lambda: S.run_sweep(cases, client=c1)),
            ("dask, 1w, 1/task", lambda: S.run_sweep(cases, client=c1, batch=1)),
            ("dask, 2 workers", lambda: S.run_sweep(cases, client=c2)),
            ("dask, 2w, no guard", lambda: S.run_sweep(unguarded, client=c2)),
            ("dask, 2w, 1/task", lambda: S.run_sweep(cases, client=c2, batch=1)),
        ]
        best = _interleaved(variants, a.repeat)
    finally:
        for cluster, client in clusters.values():
            client.close()
            cluster.close()
    first = digests(next(iter(best.values()))[1])
    base = len(cases) / best["plain, fresh"][0]
    same_all = True
    print("\nvariant                    runs/s   x plain-fresh  same rows")
    for name, (dt, rows, _) in best.items():
        same = digests(rows) == first
        same_all &= same
        steps = sum(
            round(r["t_reached"] / 5e-3) for r in rows if r.get("t_reached") == r.get("t_reached")
        )
        print(
            f"  {name:<24} {len(rows) / dt:7.1f}   {len(rows) / dt / base:5.2f}"
            f"   {same}   ({steps / dt / 1e3:.1f} k steps/s)"
        )
    return 0 if same_all else 1


def _diverging(a) -> int:
    axes = {"phi0": np.linspace(-1.0, 1.0, a.n), "omega0": np.linspace(-3.0, 3.0, a.n)}
    guarded = S.grid_cases(axes)
    free = S.grid_cases(axes, {"guard": 0.0})
    print(
        f"issue 12's grid: phi0 in [-1, 1] x omega0 in [-3, 3], {len(guarded)} runs of 5 s at "
        f"5 ms, no phiMax, no Fmax; 2 workers; {os.cpu_count()} CPU(s)"
    )
    clusters = _clusters((2,))
    try:
        c2 = clusters[2][1]
        best = _interleaved(
            [
                ("guard on", lambda: S.run_sweep(guarded, client=c2)),
                ("guard off (FMU fail-fast)", lambda: S.run_sweep(free, client=c2)),
            ],
            a.repeat,
            client=c2,
        )
    finally:
        for cluster, client in clusters.values():
            client.close()
            cluster.close()
    print(
        "\nvariant                     wall [s]  runs/s   ok  diverged  discard  failed"
        "  workers' CPU [s]  longest run [s]"
    )
    for name, (dt, rows, cpu) in best.items():
        count = {s: sum(r["status"] == s for r in rows) for s in S.STATUSES}
        print(
            f"  {name:<25} {dt:8.1f}  {len(rows) / dt:6.1f}  {count['ok']:4d}  "
            f"{count['diverged']:8d}  {count['discard']:7d}  {count['failed']:6d}  "
            f"{cpu:16.1f}  {max(r['seconds'] for r in rows):15.3f}"
        )
    (on, _, cpu_on), (off, _, cpu_off) = (
        (digests(rows, bounded_only=True), dt, cpu) for dt, rows, cpu in best.values()
    )
    print(
        f"workers' CPU, guard off / on: {cpu_off / cpu_on:.2f}; the runs that stay bounded "
        f"give bitwise the same rows with and without the guard: {on == off}"
    )
    return 0 if on == off else 1
