"""One run of a case, and everything a Dask worker needs to run them: the worker plugin
FMUCache (the FMUs, extracted once, and reused instances) and the task run_batch.  A worker
imports them from the installed package."""

from __future__ import annotations

import contextlib
import hashlib
import logging
import math
import os
import shutil
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from pendulum_fmu import master, paths
from pendulum_fmu.experiments import pulse_input
from pendulum_fmu.fmu import LOGBOOK, Model
from pendulum_fmu.sweep.cases import inputs, resolve

try:  # the plugin base class; the module imports without Dask too
    from distributed.diagnostics.plugin import WorkerPlugin
except ImportError:  # pragma: no cover
    WorkerPlugin = object


class Abandoned(Exception):
    """The FMU cache was torn down (its worker is closing) before this run could start."""


class _Pair:
    """One thread's pendulum + controller; busy while a run uses them."""

    __slots__ = ("instances", "busy", "freed")

    def __init__(self, instances):
        self.instances, self.busy, self.freed = instances, False, False


class FMUCache(WorkerPlugin):
    """The FMUs, extracted once per worker, and one instantiated pendulum + controller per
    worker thread, reused by every run on that thread (master.run resets them with
    fmi2Reset).  As a Dask WorkerPlugin it carries the FMU files' bytes, so workers on other
    hosts need no copy of the repository; locally, FMUCache(...).setup() gives the same.

    A run holds its thread's instances through lease().  teardown() (a worker closing, or
    the plugin removed) frees only the instances no run holds; a run in progress keeps its
    own and frees them when it ends, and no run starts after teardown (lease raises
    Abandoned).  Dask calls teardown while task threads still run: freeing an instance under
    a running fmi2DoStep is what crashed a stopped worker with SIGSEGV.  Nothing here
    unloads an FMU's shared library (fmpy's freeInstance would): the process keeps it until
    it exits."""

    idempotent = True  # registered again under its name (the FMUs' content): nothing changes

    def __init__(self, pendulum_fmu=None, controller_fmu=None, capture_log=True):
        self.blobs = {
            "pendulum": Path(pendulum_fmu or paths.pendulum_fmu()).read_bytes(),
            "controller": Path(controller_fmu or paths.controller_fmu()).read_bytes(),
        }
        self.capture_log = capture_log
        self.name = "fmu-cache-" + hashlib.sha1(b"".join(self.blobs.values())).hexdigest()[:12]

    def setup(self, worker=None):
        from fmpy import extract

        base = getattr(worker, "local_directory", None) or tempfile.gettempdir()
        self.dir = Path(tempfile.mkdtemp(prefix="fmu-cache-", dir=base))
        self.files, self.models = {}, {}
        for key, blob in self.blobs.items():
            f = self.files[key] = self.dir / f"{key}.fmu"
            f.write_bytes(blob)
            unzipped = extract(str(f), unzipdir=str(self.dir / key))
            self.models[key] = Model(f, unzipdir=unzipped)
        self.inputs = inputs(self.files["pendulum"], self.files["controller"])
        self.address = getattr(worker, "address", None) or f"local-{os.getpid()}"
        self._tls = threading.local()
        self._pairs: list[_Pair] = []
        self._lock = threading.Lock()
        self.closed = False
        self.extractions = len(self.blobs)
        self.instantiations = 0
        self.runs = 0
        self.frees = 0
        return self

    @contextlib.contextmanager
    def lease(self):
        """(pendulum, controller) of this thread for one run, instantiated on first use; held
        until the run ends.  Raises Abandoned once the cache is torn down."""
        with self._lock:
            if self.closed:
                raise Abandoned(f"{self.name} on {self.address} is closed")
            pair = getattr(self._tls, "pair", None)
            if pair is None:
                tag = f"{os.getpid()}-{len(self._pairs)}"
                callbacks = LOGBOOK.install() if self.capture_log else None
                pair = _Pair(
                    tuple(
                        self.models[key].instance(name=f"{key}-{tag}", callbacks=callbacks)
                        for key in ("pendulum", "controller")
                    )
                )
                self._pairs.append(pair)
                self.instantiations += 2
                self._tls.pair = pair
            pair.busy = True
        try:
            yield pair.instances
        finally:
            with self._lock:
                pair.busy = False
                if self.closed:  # torn down during this run: the run frees its own
                    self._free(pair)

    def instance_names(self) -> set[str]:
        return {s.name for pair in self._pairs for s in pair.instances}

    def _free(self, pair):
        """(under the lock) fmi2FreeInstance of an idle pair; the folder goes with the last."""
        if not pair.freed:
            for inst in pair.instances:  # without fmi2Terminate (the state may not allow it)
                inst.free()
                self.frees += 1
            pair.freed = True
        if all(p.freed for p in self._pairs):
            shutil.rmtree(getattr(self, "dir", ""), ignore_errors=True)

    def teardown(self, worker=None):
        if not hasattr(self, "_lock"):
            return  # never set up
        with self._lock:
            self.closed = True
            busy = sum(pair.busy for pair in self._pairs)
            for pair in self._pairs:
                if not pair.busy:
                    self._free(pair)
            if not self._pairs:
                shutil.rmtree(self.dir, ignore_errors=True)
        if busy:
            logging.getLogger(__name__).warning(
                "%s torn down with %d run(s) in progress on %s: each frees its instances "
                "when it ends; the runs not started go to other workers",
                self.name,
                busy,
                self.address,
            )


def _digest(*arrays) -> str:
    h = hashlib.sha1()
    for a in arrays:
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


def closed_metrics(res: master.Result, c: dict) -> dict:
    t, x, phi, F = res.t, res.x, res.phi, res.F
    if t.size == 0:
        return {"t_reached": math.nan}
    r = c["r"]
    r_end = r if t[-1] >= c["r_time"] - 1e-12 else 0.0
    settling = math.nan
    if res.status == "ok":
        band = 0.02 * abs(r) if r else 0.02 * c["x_tol"]
        after = t >= c["r_time"] - 1e-12
        out = after & (np.abs(x - r) > band)
        if not out[-1]:
            settling = float(t[out].max() - c["r_time"]) if out.any() else 0.0
    return {
        "t_reached": float(t[-1]),
        "x_end": float(x[-1]),
        "phi_end": float(phi[-1]),
        "F_end": float(F[-1]),
        "max_abs_phi": float(np.abs(phi).max()),
        "max_abs_F": float(np.abs(F).max()),
        # the control effort: F is held over each step [t_k, t_k + h] (the last F is the
        # force of a step not taken)
        "effort": float(np.sum(F[:-1] ** 2) * c["h"]),
        "settling_time": settling,
        "caught": bool(
            res.status == "ok" and abs(phi[-1]) < c["phi_tol"] and abs(x[-1] - r_end) < c["x_tol"]
        ),
        "digest": _digest(x, phi, F),
    }


def open_metrics(res, c: dict) -> dict:
    t, x, th = res["time"], res["x"], res["theta"]
    return {
        "t_reached": float(t[-1]),
        "x_end": float(x[-1]),
        "theta_end": float(th[-1]),
        "phi_end": float(res["phi"][-1]),
        "revolutions": float((th[-1] - th[0]) / (2 * math.pi)),
        "max_abs_x": float(np.abs(x).max()),
        "digest": _digest(x, th),
    }


def divergence_guard(c: dict):
    """The guard of a resolved case for master.run (t, values) -> message | None, or None
    when the case switches it off (guard = 0).  |x| > guard_x, |F| > guard_F (guard_F = 0:
    the controller's Fmax when the case sets one), or a value that is not finite."""
    if not c["guard"]:
        return None
    x_max = c["guard_x"]
    F_max = c["guard_F"] or c.get("Fmax", 0.0)
    ix, iF = master.COLUMNS.index("x"), master.COLUMNS.index("F")

    def guard(t, values):
        x, F = values[ix], values[iF]
        if -x_max <= x <= x_max and (not F_max or -F_max <= F <= F_max):
            return None  # (every step: one comparison chain; NaN fails it)
        if abs(x) > x_max:
            return f"diverged at t = {t:.6g} s: |x| = {abs(x):.4g} m > guard_x = {x_max:g} m"
        if F_max and abs(F) > F_max:
            return f"diverged at t = {t:.6g} s: |F| = {abs(F):.4g} N > guard_F = {F_max:g} N"
        return f"diverged at t = {t:.6g} s: x = {x!r}, F = {F!r}"

    return guard


STATUSES = ("ok", "discard", "diverged", "failed")  # a row's status
STATUS = {"ok": "ok", "discard": "discard", "diverged": "diverged"}  # master's -> the row's


def _run_closed(c, instances, known, progress=None):
    pp = {"x": c["x0"], "v": c["v0"], "omega": c["omega0"]}
    pp.update({k: c[k] for k in known.pendulum if k in c})
    cp = {k: c[k] for k in known.controller if k in c}
    res = master.run(
        h=c["h"],
        t_end=c["t_end"],
        theta0=math.pi + c["phi0"],
        r_step_time=c["r_time"],
        r_step=c["r"],
        pendulum_params=pp,
        controller_params=cp,
        tolerance=c["tolerance"],
        instances=instances,
        guard=divergence_guard(c),
        progress=progress,
    )
    trace = {
        "time": res.t,
        "x": res.x,
        "v": res.v,
        "theta": res.theta,
        "omega": res.omega,
        "phi": res.phi,
        "F": res.F,
    }
    return STATUS.get(res.status, "failed"), res.message, closed_metrics(res, c), trace


def _run_open(c, instances, known, progress=None):
    import fmpy
    from fmpy.fmi1 import FMICallException

    start = {"x": c["x0"], "v": c["v0"], "theta": math.pi + c["phi0"], "omega": c["omega0"]}
    start.update({k: c[k] for k in known.pendulum if k in c})
    force = None
    if c["pulse"] != 0.0:
        force = pulse_input(c["t_end"], c["pulse"], c["pulse_width"])
    guard = divergence_guard({**c, "Fmax": 0.0})  # no controller: F is the given pulse
    diverged, where = [], []

    def step_finished(t, recorder):  # fmpy's hook after each step: False ends the run
        if guard is not None:
            if not where:  # the recorder's columns of master.COLUMNS
                names = [col[0] for col in recorder.cols]
                where.extend(names.index(k) for k in master.COLUMNS)
            row = recorder.rows[-1]
            message = guard(t, [row[i] for i in where])
            if message:
                diverged.append(message)
                return False
        if progress is not None:
            progress(t, c["t_end"])
        return True

    kw = dict(
        start_time=0.0,
        stop_time=c["t_end"],
        output_interval=c["h"],
        relative_tolerance=c["tolerance"],
        input=force,
        start_values=start,
        output=list(known.outputs),
        step_finished=step_finished if guard or progress else None,
    )
    try:
        if instances is not None:
            pend = instances[0]
            pend.reset()
            res = fmpy.simulate_fmu(
                str(pend.model.unzipdir),
                model_description=pend.model.md,
                fmu_instance=pend.fmu,
                **kw,
            )
        else:
            res = fmpy.simulate_fmu(str(paths.pendulum_fmu()), **kw)
    except FMICallException as e:
        return ("discard" if e.status == 2 else "failed"), str(e), {}, None
    trace = {k: res[k] for k in ("time", *known.outputs)}
    status, message = ("diverged", diverged[0]) if diverged else ("ok", "")
    return status, message, open_metrics(res, c), trace


def run_case(
    case: dict, cache: FMUCache | None = None, keep_trace: bool = False, progress=None
) -> dict:
    """One run -> its row (never raises, but Abandoned: the cache was torn down before the
    run started).  cache: the FMU cache to reuse instances from; None runs it the plain way
    (master.run / fmpy.simulate_fmu extracting and instantiating the FMU for this run only).
    progress(t, t_end): see master.run."""
    t0 = time.perf_counter()
    row = dict(case)
    mark = LOGBOOK.mark()
    trace = None
    lease = cache.lease() if cache is not None else contextlib.nullcontext()
    with lease as instances:  # (Abandoned is raised here, before the run)
        try:
            known = cache.inputs if cache is not None else inputs()
            c = resolve(case, known)
            runner = _run_closed if c["mode"] == "closed" else _run_open
            status, message, metrics, trace = runner(c, instances, known, progress)
            row.update(metrics)
        except Exception as e:  # anything at all: a failed row, the sweep goes on
            status, message = "failed", f"{type(e).__name__}: {e}"
    if cache is not None:
        cache.runs += 1
        log = LOGBOOK.messages(mark, cache.instance_names())
        if log and status not in ("ok", "diverged"):
            message = f"{message} | FMU log: " + " / ".join(log[-3:])
    row.update(
        status=status,
        message=message,
        worker=cache.address if cache else "plain",
        seconds=time.perf_counter() - t0,
    )
    if keep_trace:
        row["_trace"] = trace
    return row


def failed_row(case, message, worker=""):
    """The row of a run whose task failed as a whole (no metrics)."""
    return {**case, "status": "failed", "message": message, "worker": worker, "seconds": math.nan}


def run_batch(indices, cases, plugin_name: str, keep_trace: bool) -> list[dict]:
    """The Dask task: a batch of runs on one worker, on its cached instances (the worker
    plugin `plugin_name`, an FMUCache).  When the worker closes during the batch, the run in
    progress finishes, and the task asks the scheduler to run the whole batch again elsewhere
    (distributed.Reschedule): the rows it had are dropped, the client keeps one per case."""
    from distributed import Reschedule, get_worker

    worker = get_worker()
    cache = worker.plugins[plugin_name]
    rows = []
    for index, case in zip(indices, cases, strict=True):
        try:
            row = run_case(case, cache, keep_trace)
        except Abandoned:
            raise Reschedule() from None
        row["index"] = index
        row["worker"] = worker.address
        rows.append(row)
    return rows
