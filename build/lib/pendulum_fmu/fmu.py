"""The one wrapper around fmpy's FMU2Slave and FMU2Model.

* `Model`: an FMU archive, unpacked once, and its modelDescription.xml (fmpy's
  read_model_description): value references, types, units, start values and the
  parameters by name.  Nothing about the pendulum is written here: it is all read from the
  model description.
* `Instance`: one instance of either interface (Co-Simulation: FMU2Slave, Model Exchange:
  FMU2Model), with its variables set and read by name, the life cycle, the FMU state,
  input/output and directional derivatives, and `raw()` for calls that must return their
  status instead of raising.
* `LOGBOOK`: the process-wide FMU logger.  fmpy's native proxy (fmpy.logging.addLoggerProxy)
  formats the printf-style message and has one target per process, so installing it
  redirects the messages of every instance in the process, fmpy's default callbacks
  included.  It is installed only where its owner asks (the test suite, a sweep worker);
  elsewhere instances log through fmpy's default logger, which prints.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import threading
from collections.abc import Callable, Iterable, Sequence
from ctypes import byref, c_double, c_int, c_uint, c_void_p
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, FMU2Slave, fmi2Discard, fmi2Error, fmi2Fatal, fmi2OK, fmi2Warning

OK, WARNING, DISCARD, ERROR, FATAL = fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal
STATUS_NAMES = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}
CO_SIMULATION, MODEL_EXCHANGE = "CoSimulation", "ModelExchange"


def status_name(status) -> str:
    return STATUS_NAMES.get(status, str(status)) if isinstance(status, int) else str(status)


# ---- the FMU log ----------------------------------------------------------------------------


class Logbook:
    """Every message of every FMU instance of this process, once installed: entries
    (seq, instance, status, category, message), the last `keep` of them."""

    def __init__(self, keep: int = 10_000):
        self.keep = keep
        self.entries: list[tuple[int, str | None, int, str | None, str]] = []
        self.seq = 0
        self.lock = threading.Lock()
        self._callbacks = None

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
        return self._callbacks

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


# ---- the FMU archive and its model description -------------------------------------------


class Model:
    """An FMU archive and its model description.

    path: the .fmu (extracted into a temporary folder, removed by cleanup()); or unzipdir:
    an already extracted FMU (left in place).  extract=False reads only the model
    description (no instances can be made)."""

    def __init__(self, path=None, unzipdir=None, extract_archive: bool = True):
        self.path = Path(path) if path else None
        self._own_dir = unzipdir is None and extract_archive
        if unzipdir is not None:
            self.unzipdir = Path(unzipdir)
        elif extract_archive:
            self.unzipdir = Path(extract(str(self.path)))
        else:
            self.unzipdir = None
        self.md = read_model_description(str(self.unzipdir or self.path))
        self.guid = self.md.guid
        self.vars = {v.name: v for v in self.md.modelVariables}
        exp = self.md.defaultExperiment
        self.default_tolerance = float(exp.tolerance) if exp and exp.tolerance else None

    @property
    def identifier(self) -> str:
        """The Co-Simulation model identifier."""
        return self.identifier_of(CO_SIMULATION)

    def identifier_of(self, interface: str) -> str:
        kind = self.md.coSimulation if interface == CO_SIMULATION else self.md.modelExchange
        if kind is None:
            raise ValueError(f"{self.md.modelName} does not offer {interface}")
        return kind.modelIdentifier

    def vr(self, name: str) -> int:
        return self.vars[name].valueReference

    def type(self, name: str) -> str:
        """Real, Integer (also for an Enumeration), Boolean or String."""
        t = self.vars[name].type
        return "Integer" if t == "Enumeration" else t

    def unit(self, name: str) -> str | None:
        v = self.vars[name]
        return v.unit or getattr(v.declaredType, "unit", None)

    def start(self, name: str):
        """The start value as a number (None where the variable has none)."""
        v = self.vars[name]
        if v.start is None:
            return None
        if v.type == "Real":
            return float(v.start)
        if v.type in ("Integer", "Enumeration"):
            return int(v.start)
        if v.type == "Boolean":
            return 1 if str(v.start).lower() in ("true", "1") else 0
        return v.start

    def names(self, causality: str) -> list[str]:
        """The variables of one causality (parameter, input, output, ...), in XML order."""
        return [v.name for v in self.md.modelVariables if v.causality == causality]

    @property
    def state_names(self) -> list[str]:
        """The continuous states, in the order of <Derivatives>."""
        return [u.variable.derivative.name for u in self.md.derivatives]

    @property
    def derivative_names(self) -> list[str]:
        return [u.variable.name for u in self.md.derivatives]

    def unknown_vr(self, type_: str) -> int:
        """A value reference that no variable of this type has."""
        used = [v.valueReference for v in self.md.modelVariables if self.type(v.name) == type_]
        return (max(used) + 1000) if used else 1000

    def instance(self, **kw) -> Instance:
        return Instance(self, **kw)

    def cleanup(self):
        if self._own_dir:
            shutil.rmtree(self.unzipdir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.cleanup()


# ---- one instance ------------------------------------------------------------------------

_counter = 0
_counter_lock = threading.Lock()


def unique_name(prefix: str = "ip") -> str:
    global _counter
    with _counter_lock:
        _counter += 1
        return f"{prefix}{os.getpid()}_{_counter}"


_CTYPE = {"Real": c_double, "Integer": c_int, "Boolean": c_int}


class Instance:
    """One FMU instance.  `fmu` is fmpy's FMU2Slave (CoSimulation) or FMU2Model
    (ModelExchange), whose methods raise FMICallException on an error status; `raw()`
    calls an FMI function and returns its status.

    callbacks: None uses LOGBOOK's when it is installed in this process, else fmpy's
    default logger (which prints)."""

    def __init__(
        self,
        model: Model,
        name: str | None = None,
        interface: str = CO_SIMULATION,
        guid: str | None = None,
        logging_on: bool = False,
        instantiate: bool = True,
        callbacks=None,
    ):
        self.model = model
        self.interface = interface
        self.name = name or unique_name("me" if interface == MODEL_EXCHANGE else "ip")
        cls = FMU2Slave if interface == CO_SIMULATION else FMU2Model
        self.fmu = cls(
            guid=guid or model.guid,
            unzipDirectory=str(model.unzipdir),
            modelIdentifier=model.identifier_of(interface),
            instanceName=self.name,
        )
        self.logging_on = logging_on
        self.time = None
        self._arrays_cache = {}
        if instantiate:
            self.instantiate(callbacks)

    # ---- raw access -------------------------------------------------------------------
    @property
    def c(self):
        return self.fmu.component

    def raw(self, fname: str, *args) -> int:
        """Call an FMI function of this interface directly; returns its status."""
        return self.fmu._functions[fname](*args)

    def other_raw(self, fname: str, argtypes: Sequence, *args) -> int:
        """Call a function of the other interface (fmpy loads only its own) on this
        instance: the binary exports both."""
        f = getattr(self.fmu.dll, fname)
        f.argtypes, f.restype = [c_void_p, *argtypes], c_int
        return f(self.c, *args)

    def call(self, fname: str, *args) -> int:
        """raw(), raising FMICallException on a status worse than Warning."""
        st = self.raw(fname, self.c, *args)
        if st > WARNING:
            raise FMICallException(function=fname, status=st)
        return st

    # ---- life cycle -------------------------------------------------------------------
    def instantiate(self, callbacks=None):
        if callbacks is None and LOGBOOK.installed:
            callbacks = LOGBOOK.install()
        self.fmu.instantiate(callbacks=callbacks, loggingOn=self.logging_on)

    def free(self):
        """fmi2FreeInstance (without fmi2Terminate: the state may not allow it)."""
        if self.fmu.component is not None:
            self.fmu.fmi2FreeInstance(self.fmu.component)
            self.fmu.component = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.free()

    def close(self, terminate: bool = True):
        """fmi2Terminate (when `terminate`: the caller knows the state allows it, i.e. the
        instance was initialized and no call returned fmi2Error since), fmi2FreeInstance, and
        the library released (fmpy's freeInstance)."""
        if self.fmu.component is not None:
            if terminate:
                self.raw("fmi2Terminate", self.c)
            self.fmu.freeInstance()
            self.fmu.component = None

    def setup(self, tolerance="default", start=0.0, stop=None):
        """fmi2SetupExperiment; tolerance "default": the DefaultExperiment's."""
        tol = self.model.default_tolerance if tolerance == "default" else tolerance
        self.fmu.setupExperiment(tolerance=tol, startTime=start, stopTime=stop)
        self.time = start

    def enter_init(self, **start_values):
        """Set start_values (before the mode change), then fmi2EnterInitializationMode."""
        self.set(**start_values)
        self.fmu.enterInitializationMode()

    def exit_init(self):
        self.fmu.exitInitializationMode()

    def init(self, tolerance="default", start=0.0, stop=None, **start_values):
        self.setup(tolerance, start, stop)
        self.enter_init(**start_values)
        self.exit_init()
        return self

    def step(self, t, h):
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        self.time = t + h

    # ---- values by name ---------------------------------------------------------------
    def _arrays(self, names: tuple):
        hit = self._arrays_cache.get(names)
        if hit is None:
            types = {self.model.type(n) for n in names}
            if len(types) != 1:
                raise ValueError(f"variables of mixed types in one call: {names}")
            t = types.pop()
            vrs = (c_uint * len(names))(*[self.model.vr(n) for n in names])
            hit = (t, vrs, (_CTYPE[t] * len(names))())
            self._arrays_cache[names] = hit
        return hit

    def get(self, *names) -> list:
        """The values of variables of one type, in one fmi2Get* call."""
        t, vrs, vals = self._arrays(names)
        getattr(self.fmu, "fmi2Get" + t)(self.c, vrs, len(vrs), vals)
        return list(vals)

    def set_many(self, names: Sequence[str], values: Sequence):
        """Variables of one type in one fmi2Set* call."""
        t, vrs, vals = self._arrays(tuple(names))
        cast = float if t == "Real" else int
        for i, v in enumerate(values):
            vals[i] = cast(v)
        getattr(self.fmu, "fmi2Set" + t)(self.c, vrs, len(vrs), vals)

    def set(self, **values):
        """Each variable in its own fmi2Set* call, in the order given."""
        for name, value in values.items():
            self.set_many((name,), (value,))

    def set_status(self, name: str, value) -> int:
        """fmi2Set* of one variable; returns the status instead of raising."""
        t, vrs, vals = self._arrays((name,))
        vals[0] = float(value) if t == "Real" else int(value)
        return self.raw("fmi2Set" + t, self.c, vrs, 1, vals)

    def states(self) -> list[float]:
        return self.get(*self.model.state_names)

    # ---- derivatives --------------------------------------------------------------------
    def get_output_derivatives(self, names: Sequence[str], order: int) -> list[float]:
        vrs = [self.model.vr(n) for n in names]
        return self.fmu.getRealOutputDerivatives(vrs, [order] * len(vrs))

    def set_input_derivatives(self, names: Sequence[str], order: int, values: Sequence[float]):
        vrs = [self.model.vr(n) for n in names]
        self.fmu.setRealInputDerivatives(vrs, [order] * len(vrs), list(values))

    def jacobian(self, unknowns: Sequence[str], knowns: Sequence[str]) -> np.ndarray:
        """d(unknowns)/d(knowns), one fmi2GetDirectionalDerivative per column."""
        vu = [self.model.vr(n) for n in unknowns]
        vk = [self.model.vr(n) for n in knowns]
        cols = [self.fmu.getDirectionalDerivative(vu, vk, list(e)) for e in np.eye(len(vk))]
        return np.array(cols, dtype=float).T.reshape(len(vu), len(vk))

    # ---- stepping ------------------------------------------------------------------------
    def run(
        self,
        grid,
        F: Callable[[int, float], float] | None = None,
        record: Sequence[str] | None = None,
        start_index: int = 0,
        hooks: dict | None = None,
    ) -> np.ndarray:
        """Step over grid[start_index:], return the recorded values at every point.

        F: None (leave the input alone) or F(k, t), the force on step k = [grid[k],
        grid[k+1]); it is set only when it changes.  record: the Real variables to record
        (default: the states).  hooks: {k: callable(instance)} called before doStep k (after
        the input).  Returns an array (len(grid) - start_index, len(record)); row 0 is the
        value at grid[start_index]."""
        grid = np.asarray(grid, dtype=float)
        record = tuple(record or self.model.state_names)
        out = np.empty((grid.size - start_index, len(record)))
        _, rvrs, rvals = self._arrays(record)
        getter = self.fmu._functions["fmi2GetReal"]
        dostep = self.fmu._functions["fmi2DoStep"]
        setreal = self.fmu._functions["fmi2SetReal"]
        c = self.c
        if F is not None:
            _, fvrs, fvals = self._arrays(("F",))
        last_F = None
        nrec = len(record)

        def check(status, what, k):
            if status > WARNING:
                raise FMICallException(function=f"{what} (step {k}, t={grid[k]!r})", status=status)

        check(getter(c, rvrs, nrec, rvals), "fmi2GetReal", start_index)
        out[0] = rvals[:]
        for k in range(start_index, grid.size - 1):
            t = grid[k]
            if F is not None:
                f = F(k, t)
                if f != last_F:
                    fvals[0] = f
                    check(setreal(c, fvrs, 1, fvals), "fmi2SetReal", k)
                    last_F = f
            if hooks and k in hooks:
                hooks[k](self)
            check(dostep(c, c_double(t), c_double(grid[k + 1] - t), 1), "fmi2DoStep", k)
            check(getter(c, rvrs, nrec, rvals), "fmi2GetReal", k + 1)
            out[k + 1 - start_index] = rvals[:]
        self.time = grid[-1]
        return out

    # ---- Model Exchange --------------------------------------------------------------------
    def derivatives(self, t: float, x: Sequence[float]) -> np.ndarray:
        """fmi2SetTime, fmi2SetContinuousStates, fmi2GetDerivatives."""
        n = len(x)
        self.call("fmi2SetTime", c_double(t))
        self.call("fmi2SetContinuousStates", (c_double * n)(*x), n)
        dx = (c_double * n)()
        self.call("fmi2GetDerivatives", dx, n)
        return np.array(dx[:])

    def continuous_states(self) -> np.ndarray:
        n = len(self.model.state_names)
        x = (c_double * n)()
        self.call("fmi2GetContinuousStates", x, n)
        return np.array(x[:])

    def event_iteration(self):
        """fmi2NewDiscreteStates until no new discrete states; returns the last flags."""
        while True:
            flags = self.fmu.newDiscreteStates()
            if not flags[0]:
                return flags

    def completed_step(self) -> tuple[int, int]:
        """fmi2CompletedIntegratorStep: (enterEventMode, terminateSimulation)."""
        enter, term = c_int(7), c_int(7)
        self.call("fmi2CompletedIntegratorStep", 1, byref(enter), byref(term))
        return enter.value, term.value

    # ---- FMU state ------------------------------------------------------------------------
    def get_state(self, state=None):
        if state is None:
            state = c_void_p()
        self.fmu.fmi2GetFMUstate(self.c, byref(state))
        return state

    def set_state(self, state):
        self.fmu.fmi2SetFMUstate(self.c, state)

    def free_state(self, state):
        self.fmu.fmi2FreeFMUstate(self.c, byref(state))

    def serialize(self, state) -> bytes:
        return self.fmu.serializeFMUstate(state)

    def deserialize(self, blob: bytes, state=None):
        return self.fmu.deSerializeFMUstate(blob, state)

    def deserialize_status(self, blob: bytes, state=None):
        """(status, state) of fmi2DeSerializeFMUstate without raising."""
        if state is None:
            state = c_void_p()
        buf = (
            ctypes.create_string_buffer(blob, len(blob)) if blob else ctypes.create_string_buffer(1)
        )
        status = self.raw("fmi2DeSerializeFMUstate", self.c, buf, len(blob), byref(state))
        return status, state
