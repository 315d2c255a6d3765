"""The sweep's rows as a CSV table (every number exactly), written as the rows arrive and
read back to resume a sweep; the runs' trajectories.  (The heat maps: sweep.figure.)"""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

from pendulum_fmu.sweep.cases import METRICS, Inputs, inputs

TEXT = ("mode", "status", "message", "worker", "digest")  # columns read back as text


def columns(rows, known: Inputs | None = None) -> list[str]:
    """The CSV's columns: index, the inputs the rows (or their cases) set, status, message,
    worker, seconds, and the metrics of the modes present.  The cases give the same columns
    as their rows."""
    known = (known or inputs()).known
    lead = ["index"]
    given = ["mode"] if any("mode" in r for r in rows) else []
    for r in rows:
        for k in r:
            if k in known and k not in given:
                given.append(k)
    modes = {r.get("mode", "closed") for r in rows}
    metrics = [m for mode in ("closed", "open") if mode in modes for m in METRICS[mode]]
    metrics = list(dict.fromkeys(metrics))
    return lead + given + ["status", "message", "worker", "seconds"] + metrics


def _fmt(v):
    if isinstance(v, float):
        return repr(v)  # round-trips exactly
    if v is None:
        return ""
    return " ".join(str(v).splitlines())  # one line per record: a cut line is found


def write_csv(rows, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = columns(rows)
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(cols)
        for r in rows:
            w.writerow([_fmt(r.get(c, "")) for c in cols])
    return path


def read_csv(path) -> list[dict]:
    """Rows back from write_csv or RowWriter: numbers as float (exactly), True/False as
    bool, the text columns (TEXT) and anything else as text."""

    def conv(k, s):
        if k in TEXT:
            return s
        if s in ("True", "False"):
            return s == "True"
        try:
            return float(s)
        except ValueError:
            return s

    with open(path, newline="", encoding="utf-8") as f:
        return [{k: conv(k, v) for k, v in r.items()} for r in csv.DictReader(f)]


class RowWriter:
    """The rows of a sweep into its CSV as they arrive: each row appended and flushed at
    once, so a client that is lost leaves every row it had received; and each case (its
    index, the position in `cases`) written at most once, so a run done twice (a retried
    task) still gives one row.

    resume=False starts the file anew.  resume=True keeps the rows already in the file: they
    must be of these cases (the same columns, and each row's inputs those of the case of its
    index; otherwise ValueError, and the file is left alone), a line cut short by a lost
    client is dropped, and `done` holds their indices (the cases not to run again).
    close() rewrites the file in case order (atomically)."""

    def __init__(self, path, cases, resume: bool = False, known: Inputs | None = None):
        self.path = Path(path)
        self.cases = cases
        self.cols = columns(cases, known)
        self.done: set[int] = set()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if resume and self.path.is_file() and self.path.stat().st_size:
            self._check_existing()
            self.f = open(self.path, "a", newline="", encoding="utf-8")
        else:
            self.f = open(self.path, "w", newline="", encoding="utf-8")
            csv.writer(self.f, lineterminator="\n").writerow(self.cols)
            self.f.flush()
        self.w = csv.writer(self.f, lineterminator="\n")

    def _check_existing(self):
        with open(self.path, newline="", encoding="utf-8") as f:
            text = f.read()
        cut = text.rfind("\n") + 1  # after the last whole line (a record is one line)
        lines = [next(csv.reader([line])) for line in text[:cut].splitlines()]
        if not lines or lines[0] != self.cols:
            raise ValueError(
                f"{self.path}: its columns are not this sweep's; start anew without --resume"
            )
        given = self.cols[1 : self.cols.index("status")]
        for number, line in enumerate(lines[1:], start=2):
            if len(line) != len(self.cols):
                raise ValueError(f"{self.path}: a line of {len(line)} fields, not a sweep's")
            problem = self._cell_problem(line)
            if problem:
                raise ValueError(
                    f"{self.path}: line {number}: {problem}; not a row this command wrote: "
                    "start anew without --resume"
                )
            i = int(line[0])
            case = self.cases[i] if 0 <= i < len(self.cases) else None
            if case is None or any(
                line[self.cols.index(k)] != _fmt(case.get(k, "")) for k in given
            ):
                raise ValueError(
                    f"{self.path}: row {i} is not case {i} of this sweep; start anew without "
                    "--resume"
                )
            self.done.add(i)
        if cut < len(text):  # a line cut short by a lost client: run that case again
            with open(self.path, "r+", encoding="utf-8", newline="") as f:
                f.truncate(len(text[:cut].encode("utf-8")))

    def _cell_problem(self, line: list[str]) -> str | None:
        """What is wrong with the cells of a row read back (None: nothing): the index an
        integer, the status one of STATUSES, every number a number (or empty: a metric the
        run did not reach), caught True or False."""
        from pendulum_fmu.sweep.runs import STATUSES

        cell = dict(zip(self.cols, line))
        if not cell["index"].isdigit():
            return f"index {cell['index']!r} is not a row number"
        if cell["status"] not in STATUSES:
            return f"status {cell['status']!r} is not one of {', '.join(STATUSES)}"
        for k, v in cell.items():
            if k in TEXT or k in ("index", "status") or v == "":
                continue
            if k == "caught":
                if v not in ("True", "False"):
                    return f"caught {v!r} is not True or False"
                continue
            try:
                float(v)
            except ValueError:
                if v not in ("True", "False"):  # (a Boolean parameter)
                    return f"{k} {v!r} is not a number"
        return None

    def write(self, row) -> bool:
        """Append the row and flush; False (nothing written) when its case is already in."""
        i = int(row["index"])
        if i in self.done:
            return False
        self.w.writerow([_fmt(row.get(c, "")) for c in self.cols])
        self.f.flush()
        self.done.add(i)
        return True

    def close(self, sort: bool = True) -> Path:
        """Close the file; sort: rewrite it in case order (a temporary file, then a rename)."""
        self.f.close()
        if sort:
            with open(self.path, newline="", encoding="utf-8") as f:
                header, *body = list(csv.reader(f))
            body.sort(key=lambda line: int(line[0]))
            tmp = self.path.with_name(self.path.name + ".tmp")
            with open(tmp, "w", newline="", encoding="utf-8") as f:
                w = csv.writer(f, lineterminator="\n")
                w.writerow(header)
                w.writerows(body)
            os.replace(tmp, self.path)
        return self.path

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if not self.f.closed:
            self.close(sort=exc[0] is None)


def write_traces(rows, folder) -> Path:
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for r in rows:
        tr = r.get("_trace")
        if not tr:
            continue
        names = list(tr)
        data = np.column_stack([np.asarray(tr[n], dtype=float) for n in names])
        np.savetxt(
            folder / f"run{int(r['index'])}.csv",
            data,
            delimiter=",",
            header=",".join(names),
            comments="",
            fmt="%.17g",
        )
    return folder
