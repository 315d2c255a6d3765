"""Calls that only the tests make on a pendulum_fmu.fmu Instance: they probe the FMU where
a program would not (a value reference no variable has, a function of the other interface,
a status wanted instead of an exception).  Kept out of the package so that its wrapper
offers what programs need and no more."""

from __future__ import annotations

from collections.abc import Sequence
from ctypes import byref, c_int, c_uint, c_void_p

from pendulum_fmu.fmu import Instance, Model
from pendulum_fmu.fmu.instance import CTYPES


def unknown_vr(model: Model, type_: str) -> int:
    """A value reference that no variable of this type has."""
    used = [v.valueReference for v in model.md.modelVariables if model.type(v.name) == type_]
    return (max(used) + 1000) if used else 1000


def other_raw(s: Instance, fname: str, argtypes: Sequence, *args) -> int:
    """Call a function of the other interface (fmpy loads only its own) on this instance:
    the binary exports both.  Returns its status."""
    f = getattr(s.fmu.dll, fname)
    f.argtypes, f.restype = [c_void_p, *argtypes], c_int
    return f(s.c, *args)


def set_status(s: Instance, name: str, value) -> int:
    """fmi2Set* of one variable; returns the status instead of raising."""
    t = s.model.type(name)
    vals = (CTYPES[t] * 1)(float(value) if t == "Real" else int(value))
    return s.raw("fmi2Set" + t, s.c, (c_uint * 1)(s.model.vr(name)), 1, vals)


def completed_step(s: Instance) -> tuple[int, int]:
    """fmi2CompletedIntegratorStep: (enterEventMode, terminateSimulation); the flags start
    at 7, so a call that does not write them shows."""
    enter, term = c_int(7), c_int(7)
    s.call("fmi2CompletedIntegratorStep", 1, byref(enter), byref(term))
    return enter.value, term.value
