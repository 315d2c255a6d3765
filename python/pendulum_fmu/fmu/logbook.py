"""The process-wide FMU log (`LOGBOOK`).

fmpy's native proxy (fmpy.logging.addLoggerProxy) formats the printf-style message and has
one target per process, so installing it redirects the messages of every instance in the
process, fmpy's default callbacks included.  It is installed only where its owner asks (the
test suite, a sweep worker); elsewhere instances log through fmpy's default logger, which
prints.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable
from ctypes import byref

from pendulum_fmu.fmu.status import WARNING, status_name


class Logbook:
    """Every message of every FMU instance of this process, once installed: entries
    (seq, instance, status, category, message), the last `keep` of them."""

    def __init__(self, keep: int = 10_000):
        self.keep = keep
        self.entries: list[tuple[int, str | None, int, str | None, str]] = []
        self.seq = 0
        self.lock = threading.Lock()
        self._callbacks = None
        self._logger = None
        self._proxy_target = None

    @property
    def installed(self) -> bool:
        return self._callbacks is not None

    def install(self):
        """Install the logger (once per process); returns the fmi2CallbackFunctions."""
        if self._callbacks is None:
            import fmpy
            from fmpy.fmi2 import (
                fmi2CallbackAllocateMemoryTYPE,
                fmi2CallbackFreeMemoryTYPE,
                fmi2CallbackFunctions,
                fmi2CallbackLoggerTYPE,
            )
            from fmpy.logging import addLoggerProxy

            def dec(b):
                return None if b is None else b.decode("utf-8", "replace")

            def logger(env, instance, status, category, message):
                with self.lock:
                    self.seq += 1
                    entry = (
                        self.seq,
                        dec(instance),
                        int(status),
                        dec(category),
                        dec(message) or "",
                    )
                    self.entries.append(entry)
                    if len(self.entries) > 2 * self.keep:
                        del self.entries[: -self.keep]

            cb = fmi2CallbackFunctions()
            cb.logger = fmi2CallbackLoggerTYPE(logger)
            cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
            cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
            addLoggerProxy(byref(cb))
            self._keep_alive = (logger, cb)
            self._callbacks = cb
            self._logger = logger
        return self._callbacks

    def repoint_proxy(self):
        """Point fmpy's process-wide logger proxy back at a target that lives as long as the
        process: this logbook's logger once installed, otherwise fmpy's printing logger.
        fmpy.simulate_fmu(logger=...) points the proxy at callbacks local to that call, so
        after it returns every instance that logs through fmpy's default callbacks would
        call freed memory (a segfault when one later logs in the same process)."""
        import fmpy
        from fmpy.fmi1 import printLogMessage
        from fmpy.fmi2 import (
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )
        from fmpy.logging import addLoggerProxy

        target = self._logger if self.installed else printLogMessage
        cb = fmi2CallbackFunctions()  # (the proxy takes its logger; the struct keeps the thunk)
        cb.logger = fmi2CallbackLoggerTYPE(target)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        addLoggerProxy(byref(cb))
        self._proxy_target = cb

    def mark(self) -> int:
        with self.lock:
            return self.seq

    def since(self, mark: int, instance: str | None = "*") -> list[tuple]:
        """(instance, status, category, message) logged after the mark, by one instance
        or ("*") by all."""
        with self.lock:
            tail = [e[1:] for e in self.entries if e[0] > mark]
        return tail if instance == "*" else [e for e in tail if e[0] == instance]

    def messages(self, mark: int, instances: Iterable[str], min_status: int = WARNING) -> list[str]:
        """'[Status] instance: message' of `instances` since the mark, Warning or worse."""
        names = set(instances)
        return [
            f"[{status_name(s)}] {inst}: {msg}"
            for inst, s, _, msg in self.since(mark)
            if inst in names and s >= min_status
        ]


LOGBOOK = Logbook()
