"""A checked Study (pendulum_fmu.sweep.study) run into its CSV, summarised, drawn.  Takes
only the Study: the command line was parsed and checked before."""

from __future__ import annotations

import math
import sys
import time

from pendulum_fmu.argtypes import Interrupted, UsageError
from pendulum_fmu.progress import Progress
from pendulum_fmu.sweep.cases import resolve
from pendulum_fmu.sweep.cluster import Unreachable, connect, run_plain, run_sweep
from pendulum_fmu.sweep.figure import heatmap
from pendulum_fmu.sweep.results import RowWriter, read_csv, write_traces
from pendulum_fmu.sweep.runs import STATUSES
from pendulum_fmu.sweep.study import Study

#: the statuses that are results of the study (a run that fell or ran away is a finding);
#: `failed` is not: the sweep then exits 1
RESULTS = ("ok", "discard", "diverged")


def execute(study: Study) -> tuple[list[dict], int]:
    """Run the study's cases into its CSV, row by row as they arrive (resume: keep the rows
    there and run only the other cases), print the summary, draw the heat map.  Returns (the
    rows, the exit code: 0 when every run ended ok, discard or diverged, 1 when any failed
    or was not done; the summary and the first failure then also go to stderr)."""
    cases, out, ex = study.cases, study.output, study.execution
    client = None
    if not ex.plain and not (len(cases) == 1 and not out.resume) and ex.scheduler:
        try:  # before any file is written: an address that does not answer is refused
            client = connect(ex.scheduler)
        except Unreachable as e:
            raise UsageError("--scheduler", ex.scheduler, str(e)) from None
    try:
        writer = RowWriter(out.csv, cases, resume=out.resume)
    except ValueError as e:
        if client is not None:
            client.close()
        raise UsageError("--resume", out.csv, str(e)) from None
    skip = set(writer.done)
    if skip:
        print(f"resuming {out.csv}: {len(skip)} of {len(cases)} runs done", file=sys.stderr)

    def on_row(row):
        writer.write(row)
        if out.traces:
            write_traces([row], out.traces_folder)

    t0 = time.perf_counter()
    try:
        with writer:
            # In this process: one instance reused, its log captured.
            plain = dict(reuse=True, keep_trace=out.traces, capture_log=True, on_row=on_row)
            if len(cases) == 1 and not skip:  # one run: in this process, its simulated time
                with Progress(resolve(cases[0])["t_end"], kind="time", desc="run") as clock:
                    run_plain(cases, **plain, run_progress=lambda t, t_end: clock.update(t))
            elif ex.plain:
                with Progress(len(cases), initial=len(skip)) as progress:
                    run_plain(cases, **plain, skip=skip, progress=progress)
            else:
                with Progress(len(cases), initial=len(skip)) as progress:
                    run_sweep(
                        cases,
                        client=client,
                        workers=ex.workers,
                        keep_trace=out.traces,
                        on_row=on_row,
                        skip=skip,
                        progress=progress,
                    )
    except KeyboardInterrupt:
        raise Interrupted(
            f"{out.csv} keeps the finished runs: the same command with --resume continues"
        ) from None
    finally:
        if client is not None:
            client.close()
    return _report(study, skip, time.perf_counter() - t0)


def _report(study: Study, skip: set, wall: float) -> tuple[list[dict], int]:
    """The rows of the CSV (every run: those of this call and those resumed), the summary on
    stdout, the heat map, the failures on stderr; (rows, exit code)."""
    cases, out = study.cases, study.output
    rows = read_csv(out.csv)
    missing = len(cases) - len(rows)
    done = len(cases) - len(skip) - missing
    print(
        f"{done} runs in {wall:.1f} s ({done / wall:.1f} runs/s) on "
        f"{len({r.get('worker') for r in rows if int(r['index']) not in skip})} worker(s)"
    )
    counts = {s: sum(r["status"] == s for r in rows) for s in STATUSES}
    status_line = "status: " + ", ".join(f"{k} {v}" for k, v in counts.items())
    print(status_line)
    failed = [r for r in rows if r["status"] == "failed"]
    if failed:
        print(f"  failed run {int(failed[0]['index'])}: {failed[0]['message']}")
    for r in rows:
        if r["status"] == "diverged":
            print(f"  diverged run {int(r['index'])}: {r['message']}")
            break
    print("wrote", out.csv)
    if missing:
        print(f"sweep: {missing} runs were not done; run the same command with --resume")
    if out.traces:
        print("wrote", out.traces_folder)
    if study.figure is not None:
        f = study.figure
        print("wrote", heatmap(rows, f.axes[0], f.axes[1], f.panels, out.png, f.title))
    if failed:
        print(
            f"sweep: {len(failed)} of {len(cases)} runs failed ({status_line}); the first, run "
            f"{int(failed[0]['index'])}: {failed[0]['message']}",
            file=sys.stderr,
        )
    elif missing:
        print(f"sweep: {missing} of {len(cases)} runs were not done", file=sys.stderr)
    return rows, (1 if failed or missing else 0)


def summary(study: Study, rows) -> None:
    """The study's own line: the starts caught (roa), the settling times (robustness)."""
    if study.kind == "roa":
        caught = sum(bool(r.get("caught")) for r in rows)
        print(f"caught {caught} of {len(rows)} starts")
    elif study.kind == "robustness":
        st = [
            r["settling_time"]
            for r in rows
            if isinstance(r.get("settling_time"), float) and not math.isnan(r["settling_time"])
        ]
        if st:
            print(f"settled in {len(st)} of {len(rows)}: {min(st):.3f} .. {max(st):.3f} s")
