"""One FMU instance of either interface (Co-Simulation: fmpy's FMU2Slave, Model Exchange:
FMU2Model): its variables set and read by name, the life cycle, the FMU state, input/output
and directional derivatives, and `raw()` for calls that must return their status instead of
raising.  Callers go through these methods, not through fmpy's object (`Instance.fmu`), which
stays reachable for fmpy's own functions (simulate_fmu's fmu_instance).
"""

from __future__ import annotations

import ctypes
import os
import threading
from collections.abc import Callable, Sequence
from ctypes import byref, c_double, c_int, c_uint, c_void_p
from typing import TYPE_CHECKING

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, FMU2Slave, fmi2LastSuccessfulTime, fmi2Terminated

from pendulum_fmu.fmu.logbook import LOGBOOK
from pendulum_fmu.fmu.model import CO_SIMULATION, MODEL_EXCHANGE
from pendulum_fmu.fmu.status import WARNING

if TYPE_CHECKING:
    from pendulum_fmu.fmu.model import Model

_counter = 0
_counter_lock = threading.Lock()


def unique_name(prefix: str = "ip") -> str:
    global _counter
    with _counter_lock:
        _counter += 1
        return f"{prefix}{os.getpid()}_{_counter}"


#: the ctypes type of each FMI 2.0 variable type
CTYPES = {"Real": c_double, "Integer": c_int, "Boolean": c_int}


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

    def reset(self):
        """fmi2Reset: back to the state after instantiation, instantiated."""
        self.fmu.reset()

    def terminate(self):
        """fmi2Terminate (the state must allow it: initialized, no fmi2Error since)."""
        return self.fmu.terminate()

    # ---- status of a step that ended early -------------------------------------------
    def last_successful_time(self) -> float:
        """fmi2GetRealStatus(fmi2LastSuccessfulTime) (s)."""
        return self.fmu.getRealStatus(fmi2LastSuccessfulTime)

    def terminated(self) -> bool:
        """fmi2GetBooleanStatus(fmi2Terminated): the FMU asks to end the simulation."""
        return self.fmu.getBooleanStatus(fmi2Terminated)

    # ---- values by name ---------------------------------------------------------------
    def _arrays(self, names: tuple):
        hit = self._arrays_cache.get(names)
        if hit is None:
            types = {self.model.type(n) for n in names}
            if len(types) != 1:
                raise ValueError(f"variables of mixed types in one call: {names}")
            t = types.pop()
            vrs = (c_uint * len(names))(*[self.model.vr(n) for n in names])
            hit = (t, vrs, (CTYPES[t] * len(names))())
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

    def enter_event_mode(self):
        self.fmu.enterEventMode()

    def enter_continuous_time_mode(self):
        self.fmu.enterContinuousTimeMode()

    def event_iteration(self):
        """fmi2NewDiscreteStates until no new discrete states; returns the last flags."""
        while True:
            flags = self.fmu.newDiscreteStates()
            if not flags[0]:
                return flags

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
