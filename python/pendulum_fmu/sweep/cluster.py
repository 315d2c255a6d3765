"""The runs on a Dask cluster (a LocalCluster or a running scheduler), or one by one in
this process."""

from __future__ import annotations

import queue
import sys
import time

from pendulum_fmu.fmu import LOGBOOK
from pendulum_fmu.sweep.runs import FMUCache, failed_row, run_batch, run_case


def prepare_client(client, pendulum_fmu=None, controller_fmu=None) -> str:
    """Register the FMU cache plugin on the client's workers; returns the plugin name (it
    names the FMUs' content, so a rebuilt FMU gets a new cache; registering the same again
    changes nothing).  The scheduler keeps it and hands it to every worker that registers
    later, a new one or one its nanny restarted; the workers import pendulum_fmu.sweep from
    the installed package before they unpickle it."""
    plugin = FMUCache(pendulum_fmu, controller_fmu)
    client.register_plugin(plugin, name=plugin.name)
    return plugin.name


class Unreachable(Exception):
    """No scheduler answers at the address given."""


CONNECT_TIMEOUT = 5.0  # s: with the start of Python and Dask, the answer comes within 10 s


def connect(address: str, timeout: float = CONNECT_TIMEOUT):
    """A distributed.Client of the running scheduler at address; Unreachable (one line, no
    traceback of distributed's) when none answers within timeout seconds."""
    import logging

    from distributed import Client

    log = logging.getLogger("distributed")
    level = log.level
    log.setLevel(logging.CRITICAL)  # its retries would each log an error
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError) as e:
        raise Unreachable(
            f"the address of a running scheduler; none answered within {timeout:g} s "
            f"({type(e).__name__})"
        ) from None
    finally:
        log.setLevel(level)


def local_cluster(workers=2):
    """A LocalCluster of `workers` single-threaded worker processes that ignore Ctrl-C.

    A terminal's Ctrl-C goes to every process of the foreground group, the workers and
    their nannies too, and each printed its KeyboardInterrupt traceback.  A process started
    while SIGINT is ignored keeps ignoring it (Python and asyncio install their handler only
    where SIGINT has its default), so the cluster is started with SIGINT ignored: Ctrl-C
    reaches the command alone, which stops and closes the cluster.  (A Ctrl-C during those
    seconds of start-up is lost.)"""
    import logging
    import signal
    import threading

    from distributed import LocalCluster

    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        return LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.WARNING,
        )
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)


def run_sweep(
    cases,
    client=None,
    scheduler=None,
    workers=2,
    keep_trace=False,
    pendulum_fmu=None,
    controller_fmu=None,
    progress=None,
    batch=None,
    on_row=None,
    skip=(),
    retries=2,
    idle_warning=60.0,
) -> list[dict]:
    """Run every case on Dask (but those whose index is in `skip`) and return their rows in
    case order, exactly one per case.  client: a distributed.Client to use; else scheduler:
    the address of a running scheduler; else a LocalCluster of `workers` single-threaded
    worker processes, closed at the end.  batch: runs per Dask task (None: about 8 tasks per
    worker thread, at most 16 runs each; a short run costs less than a task's round trip).

    Workers may come and go: the scheduler runs a lost worker's tasks again elsewhere, and a
    worker that joins gets the FMU cache plugin when it registers.  Each row goes to
    on_row(row) as it arrives, once per case (a second row of a case is dropped).  A task
    that fails as a whole (e.g. distributed's KilledWorker: workers died under it too often)
    gives failed rows; a task cancelled (the client lost its scheduler) is submitted again up
    to `retries` times, then its cases are left out of the result (run them with --resume).
    progress: a pendulum_fmu.progress.Progress (runs done, the live workers); it also gets a
    note when no worker has been connected for idle_warning seconds."""
    client, own = _client_for(client, scheduler, workers)
    try:
        name = prepare_client(client, pendulum_fmu, controller_fmu)
        skip = set(skip)
        todo = [i for i in range(len(cases)) if i not in skip]
        if batch is None:
            threads = sum(client.nthreads().values())
            batch = max(1, min(16, len(todo) // (8 * max(1, threads))))
        finished = queue.Queue()
        pending = {}  # future -> (its chunk of case indices, times submitted again)

        def submit(chunk, tries=0):
            fut = client.submit(
                run_batch, chunk, [cases[i] for i in chunk], name, keep_trace, pure=False
            )
            pending[fut] = (chunk, tries)
            fut.add_done_callback(finished.put)

        for k in range(0, len(todo), batch):
            submit(todo[k : k + batch])
        if progress is not None:
            progress.start()
        rows = {}
        idle_since = None
        n_workers = None
        while pending:
            try:
                fut = finished.get(timeout=2.0)
            except queue.Empty:
                fut = None
            if fut is not None:
                chunk, tries = pending.pop(fut)
                if fut.cancelled():
                    if tries < retries and client.status == "running":
                        submit(chunk, tries + 1)
                    continue
                _collect(fut, chunk, cases, rows, on_row)
            if fut is None or progress is not None:
                n_workers, idle_since = _workers_now(
                    client, idle_since, idle_warning, len(pending), progress
                )
            if progress is not None:
                progress.update(len(cases) - len(todo) + len(rows), f"{n_workers} workers")
        return [rows[i] for i in sorted(rows)]
    except KeyboardInterrupt:
        _errors_only_on(client)  # (the workers' warnings as they shut down: after our line)
        raise
    finally:
        for o in own:
            o.close()


def _errors_only():
    """(on a worker) Log only errors from now on: its shutdown's warnings are no news."""
    import logging

    for name in ("distributed", "pendulum_fmu"):
        logging.getLogger(name).setLevel(logging.ERROR)


def _errors_only_on(client):
    try:
        client.run(_errors_only)
    except Exception:  # a worker already gone: nothing of it to quiet
        pass


def _client_for(client, scheduler, workers):
    """(the client to use, what run_sweep made and closes): the client given; else one of
    the running scheduler at `scheduler`; else one of a new LocalCluster."""
    from distributed import Client

    own = []
    if client is None:
        if scheduler:
            client = connect(scheduler)
        else:
            cluster = local_cluster(workers)
            own.append(cluster)
            client = Client(cluster)
        own.insert(0, client)
    return client, own


def _collect(fut, chunk, cases, rows: dict, on_row):
    """The rows of a finished task into rows {case index: row}, each case once; a task that
    failed as a whole (KilledWorker, ...) gives failed rows."""
    try:
        got = fut.result()
    except Exception as e:
        got = [failed_row(cases[i], f"task: {type(e).__name__}: {e}") for i in chunk]
    for i, row in zip(chunk, got, strict=True):
        row["index"] = i
        if i not in rows:  # exactly one row per case
            rows[i] = row
            if on_row is not None:
                on_row(row)


def _workers_now(client, idle_since, idle_warning, waiting, progress):
    """(workers connected, since when none is): a note when none has been for idle_warning
    seconds."""
    try:
        n_workers = len(client.nthreads())
    except Exception:  # the scheduler is gone: the futures will be cancelled
        n_workers = 0
    now = time.monotonic()
    idle_since = None if n_workers else (idle_since or now)
    if idle_since is not None and now - idle_since >= idle_warning:
        note = (
            f"no worker connected for {now - idle_since:.0f} s; {waiting} "
            "task(s) wait (start a worker; or stop, and later --resume)"
        )
        if progress is not None:
            progress.note(note)
        else:
            print(note, file=sys.stderr)
        idle_since = now
    return n_workers, idle_since


def run_plain(
    cases,
    reuse=False,
    keep_trace=False,
    capture_log=False,
    on_row=None,
    skip=(),
    progress=None,
    run_progress=None,
) -> list[dict]:
    """The same runs one by one in this process, no Dask.  reuse=False: each run extracts and
    instantiates the FMUs (master.run's own way); reuse=True: one FMUCache, reset between
    runs.  capture_log: take over this process's FMU logger (LOGBOOK), as the workers do; off
    by default, to leave the logger of the caller alone.  on_row, skip, progress: as for
    run_sweep; run_progress(t, t_end): the simulated time of each run (master.run)."""
    if capture_log:
        LOGBOOK.install()
    cache = FMUCache(capture_log=capture_log).setup() if reuse else None
    skip = set(skip)
    if progress is not None:
        progress.start()
    try:
        rows = []
        for i, case in enumerate(cases):
            if i in skip:
                continue
            rows.append({**run_case(case, cache, keep_trace, run_progress), "index": i})
            if on_row is not None:
                on_row(rows[-1])
            if progress is not None:
                progress.update(len(skip) + len(rows))
        return rows
    finally:
        if cache is not None:
            cache.teardown()
