"""Progress of a sweep (runs done of all, runs per second, the time left) or of one long run
(simulated time reached), drawn by tqdm.

On a terminal it is tqdm's bar, redrawn in place.  Anywhere else (a log file, a pipe, CI)
redrawing would pile up carriage returns, so the same figures are printed as a line of their
own every `every` of the total and at least every `interval` seconds, formatted by tqdm's
format_meter:

    sweep: 480/1600 runs [00:09<00:21, 52.31 run/s, 2 workers]
"""

from __future__ import annotations

import sys
import time

from tqdm import tqdm

UNIT = {"runs": "run", "time": "s"}  # runs of a sweep; simulated seconds of one run
COUNT = {"runs": "{n_fmt}/{total_fmt} runs", "time": "t = {n:.4g}/{total:.4g} s"}
TAIL = " [{elapsed}<{remaining}, {rate_fmt}{postfix}]"
LINE = "{desc}: "  # + COUNT + TAIL
BAR = "{desc}: {percentage:3.0f}%|{bar}| "  # + COUNT + TAIL


class Progress:
    """progress = Progress(total); progress.update(done) as often as wanted; close().

    kind "runs" (total: the runs of a sweep; initial: those done before, e.g. resumed) or
    "time" (total: the run's end time; update(t))."""

    def __init__(
        self,
        total: float,
        kind: str = "runs",
        desc: str = "sweep",
        initial: float = 0,
        file=None,
        every: float = 0.1,
        interval: float = 30.0,
    ):
        self.total, self.kind, self.desc, self.initial = total, kind, desc, initial
        self.file = file or sys.stderr
        self.unit, self.format = UNIT[kind], LINE + COUNT[kind] + TAIL
        self.every, self.interval = every * total, interval
        self.n, self.postfix = initial, None
        self.t0 = self.t_line = time.perf_counter()
        self.n_line = initial
        self.bar = None
        if getattr(self.file, "isatty", lambda: False)():
            self.bar = tqdm(
                total=total,
                initial=initial,
                desc=desc,
                unit=self.unit,
                file=self.file,
                bar_format=BAR + COUNT[kind] + TAIL,
                dynamic_ncols=True,
                mininterval=0.25,
            )

    def start(self):
        """Start the clock now: after a cluster's start-up, when the runs begin."""
        self.t0 = self.t_line = time.perf_counter()
        if self.bar is not None:
            self.bar.start_t = self.bar.last_print_t = time.time()  # (tqdm's clock)

    def update(self, n: float, postfix: str | None = None):
        """The position is now n (runs done, or the time reached)."""
        if postfix is not None:
            self.postfix = postfix
        if self.bar is not None:
            if postfix is not None:
                self.bar.set_postfix_str(postfix, refresh=False)
            self.bar.update(n - self.bar.n)
            return
        self.n = n
        now = time.perf_counter()
        if n >= self.n_line + self.every or now - self.t_line >= self.interval:
            self._line(now)

    def line(self) -> str:
        """The figures as one line: done, elapsed < time left, rate, postfix."""
        return tqdm.format_meter(
            self.n,
            self.total,
            time.perf_counter() - self.t0,
            prefix=self.desc,
            unit=self.unit,
            bar_format=self.format,
            postfix=self.postfix,
            initial=self.initial,
        )

    def _line(self, now):
        print(self.line(), file=self.file, flush=True)
        self.t_line, self.n_line = now, self.n

    def note(self, text: str):
        """A message of its own line, which the bar does not overwrite."""
        if self.bar is not None:
            self.bar.write(text, file=self.file)
        else:
            print(text, file=self.file, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        elif self.n != self.n_line:
            self._line(time.perf_counter())

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
