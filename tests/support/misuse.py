"""Misuse of the FMI API through fmpy on the packaged binary: one representative case per
kind of misuse, of both interfaces, each run in its own process.

The Rust C-API tests (tests/c_api_misuse.rs, tests/c_api_model_exchange.rs) own the full
matrix of misuse cases; these cases check that the packaged binary, loaded the way an
importer loads it, behaves as those tests say: the expected status, a log message for every
refused call, and an instance that goes on exactly as if the call had not been made.

usage: python -m support.misuse --fmu-dir DIR CASE    (CASE "list": the names)

Co-Simulation cases run the tutorial's experiment to STOP_CS = 1 s with 1 ms steps
(setupExperiment stopTime 1 s, F = 1000 N on the first step).  Model Exchange cases
("me_*") drive an ME instance through the tutorial pulse to STOP_ME = 0.2 s:
setupExperiment, F = 1000 N set in initialization mode, exitInitializationMode (event
mode), newDiscreteStates, enterContinuousTimeMode, then classic RK4 with h = 1 ms through
fmi2SetTime / fmi2SetContinuousStates / fmi2GetDerivatives / fmi2CompletedIntegratorStep;
at t = 1 ms the input event (fmi2EnterEventMode, F := 0, fmi2NewDiscreteStates,
fmi2EnterContinuousTimeMode).  The misuse is done at the phase the case names.  Where the
state allows it, one valid fmi2GetDirectionalDerivative (d alpha / dF) is made just before
and just after the misuse (the "probe"): both must succeed with the same value.

Prints one line "RESULT {json}": the statuses of the case's calls and the ones expected, the
log, the probe, and the final state (hex floats), which the test compares with the clean
run of the same interface ("clean", "me_clean"), which it compares with the reference.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from ctypes import POINTER, byref, c_double, c_int, c_size_t, c_uint, c_void_p, create_string_buffer
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pendulum_fmu.experiments import PULSE_AMPLITUDE, grid, tutorial_F
from pendulum_fmu.fmu import (
    CO_SIMULATION,
    DISCARD,
    ERROR,
    LOGBOOK,
    MODEL_EXCHANGE,
    OK,
    Instance,
    Model,
    status_name,
)
from support import emit, hexs, ints, reals, unhex, vrs
from support.probes import completed_step, other_raw, unknown_vr

ERR, OK_ = (ERROR,), (OK,)
NULL_COMPONENT = "null-component"  # marker: the call had no instance, no log message possible
NULL_INSTANCE = "null-instance"  # fmi2Instantiate returned NULL

H1 = 1e-3
STOP_CS, K_MID_CS = 1.0, 500
STOP_ME, K_MID_ME = 0.2, 100
GRID_CS, GRID_ME = grid(H1, STOP_CS), grid(H1, STOP_ME)
#: the phases where a directional derivative is allowed, so the probe is made
PROBED = {
    CO_SIMULATION: {"step0", "mid", "last"},
    MODEL_EXCHANGE: {"init", "event0", "ct_start", "ct", "pulse_event", "end"},
}


@dataclass(frozen=True)
class Case:
    interface: str
    phase: str
    call: Callable[[Instance], list]  # the misuse: returns the status of each call it made
    expected: tuple  # per call, the statuses allowed


CASES: dict[str, Case] = {}


def cs(name, phase, call, *expected):
    CASES[name] = Case(CO_SIMULATION, phase, call, expected)


def me(name, phase, call, *expected):
    CASES[name] = Case(MODEL_EXCHANGE, phase, call, expected)


# ---- the calls ------------------------------------------------------------------------


def vr(*names):
    """The value references of names, given the instance ("?": one no Real variable has)."""
    return lambda s: vrs(
        *(unknown_vr(s.model, "Real") if n == "?" else s.model.vr(n) for n in names)
    )


def raw(fname, *args, other=None):
    """A case's call of fname on the case's instance; an argument that is a function is given
    the instance.  other: the argument types of a function of the other interface."""

    def call(s):
        values = [a(s) if callable(a) else a for a in args]
        return [
            s.raw(fname, s.c, *values) if other is None else other_raw(s, fname, other, *values)
        ]

    return call


def set_real(name, value):
    return raw("fmi2SetReal", vr(name), 1, reals(value))


def get_real(s, name):
    v = reals(0.0)
    return s.raw("fmi2GetReal", s.c, vrs(s.model.vr(name)), 1, v), v[0]


def no_instance(fname, *args):
    """fname called with a NULL instance: no log message is possible."""
    return lambda s: [NULL_COMPONENT, s.raw(fname, None, *args)]


def instantiate(name=b"ok", wrong_guid=False):
    """fmi2Instantiate (Co-Simulation) beside the case's instance; on success an invalid
    doStep on it (its message names the instance), then fmi2FreeInstance."""

    def call(s):
        guid = s.model.guid
        if wrong_guid:
            i = next(i for i, ch in enumerate(guid) if ch.isalnum())
            guid = guid[:i] + ("1" if guid[i] != "1" else "2") + guid[i + 1 :]
        loc = (Path(s.model.unzipdir) / "resources").as_uri().encode()
        f = s.fmu._functions
        c = f["fmi2Instantiate"](name, 1, guid.encode(), loc, byref(LOGBOOK.install()), 0, 0)
        if not c:
            return [NULL_INSTANCE]
        s.log_instance = name.decode("utf-8", "replace")
        failed = f["fmi2DoStep"](c, 0.0, -1.0, 1)
        s.fmu.fmi2FreeInstance(c)
        return ["instance", failed]

    return call


def dd(unknowns, knowns, result=True):
    """fmi2GetDirectionalDerivative of unknowns by knowns, unit seeds; result=False passes
    NULL for the result."""
    res = reals(*([0.0] * len(unknowns))) if result else None
    seeds = reals(*([1.0] * len(knowns)))
    return raw(
        "fmi2GetDirectionalDerivative",
        vr(*unknowns),
        len(unknowns),
        vr(*knowns),
        len(knowns),
        seeds,
        res,
    )


def dd_probe(s):
    """One valid directional derivative: d alpha / dF (status, hex value)."""
    out = reals(0.0)
    st = s.raw(
        "fmi2GetDirectionalDerivative",
        s.c,
        vrs(s.model.vr("alpha")),
        1,
        vrs(s.model.vr("F")),
        1,
        reals(1.0),
        out,
    )
    return st, out[0].hex()


def serialize_short(s):
    """fmi2SerializeFMUstate into a buffer one byte shorter than the state's size."""
    st = c_void_p()
    a = s.raw("fmi2GetFMUstate", s.c, byref(st))
    size = c_size_t()
    s.raw("fmi2SerializedFMUstateSize", s.c, st, byref(size))
    buf = create_string_buffer(max(1, size.value))
    b = s.raw("fmi2SerializeFMUstate", s.c, st, buf, max(0, size.value - 1))
    c = s.raw("fmi2FreeFMUstate", s.c, byref(st))
    return [a, b, c]


def event_info(s):
    from fmpy.fmi2 import fmi2EventInfo

    return byref(fmi2EventInfo())


NX = 4
T_MID_CS, T_MID_ME = GRID_CS[K_MID_CS], GRID_ME[K_MID_ME]
FLAGS = (byref(c_int()), byref(c_int()))
DOSTEP = (c_double, c_double, c_int)
OUTPUT_DERIVATIVES = (POINTER(c_uint), c_size_t, POINTER(c_int), POINTER(c_double))

# ---- Co-Simulation: one case per kind ---------------------------------------------------

# instantiation refused, and a hostile instance name (printf escapes) logged safely
cs("instantiate_wrong_guid", "before_instantiate", instantiate(wrong_guid=True), (NULL_INSTANCE,))
cs(
    "percent_signs_in_instance_name",
    "before_instantiate",
    instantiate(b"pct%s%n%d%%%s%s%s%s"),
    ("instance",),
    ERR,
)
# calls out of order
cs("dostep_after_instantiate", "instantiated", raw("fmi2DoStep", 0.0, H1, 1), ERR)
cs("enter_init_twice", "init", raw("fmi2EnterInitializationMode"), ERR)
cs(
    "dostep_after_terminate",
    "end",
    lambda s: raw("fmi2Terminate")(s) + raw("fmi2DoStep", STOP_CS, H1, 1)(s),
    OK_,
    ERR,
)
# NULL pointers, no instance
cs("setreal_null_value", "mid", raw("fmi2SetReal", vr("F"), 1, None), ERR)
cs(
    "null_component_dostep",
    "mid",
    no_instance("fmi2DoStep", T_MID_CS, H1, 1),
    (NULL_COMPONENT,),
    ERR,
)
# unknown value references, a call refused as a whole
cs("getreal_unknown_vr", "mid", raw("fmi2GetReal", vr("?"), 1, reals(0.0)), ERR)
cs(
    "setreal_partly_unknown_keeps_F",
    "step0",
    raw("fmi2SetReal", vr("F", "?"), 2, reals(123, 0)),
    ERR,
)
# variables the state does not let be set
cs("set_M_after_init", "mid", set_real("M", 1.0), ERR)
cs("set_phi_after_init", "mid", set_real("phi", 1.0), ERR)
# values refused: a non-physical parameter, a NaN input
cs("param_M_zero_instantiated", "instantiated", set_real("M", 0.0), ERR)
cs("F_nan_keeps_F", "step0", set_real("F", math.nan), ERR)
# doStep arguments
cs("step_size_negative", "mid", raw("fmi2DoStep", T_MID_CS, -H1, 1), ERR)
cs("comm_point_ahead", "mid", raw("fmi2DoStep", T_MID_CS + 10 * H1, H1, 1), ERR)
cs("step_past_stop_time", "last", raw("fmi2DoStep", GRID_CS[-2], 2 * H1, 1), ERR)
# an FMU-state buffer too small
cs("serialize_buffer_too_small", "mid", serialize_short, OK_, ERR, OK_)
# derivatives: an order beyond the capability, a known that is not allowed, NULL result
cs(
    "set_input_derivatives_order_3",
    "mid",
    raw("fmi2SetRealInputDerivatives", vr("F"), 1, ints(3), reals(0.0)),
    ERR,
)
cs("dd_cs_param_M_known", "mid", dd(["alpha"], ["M"]), ERR)
cs("dd_cs_null_result", "mid", dd(["alpha"], ["F"], result=False), ERR)
# an unsupported function, and the other interface's function on this instance
cs("cancel_step", "mid", raw("fmi2CancelStep"), ERR)
cs("cs_settime_on_cs", "mid", raw("fmi2SetTime", 0.5, other=(c_double,)), ERR)
cs("clean", "end", lambda s: [])

# ---- Model Exchange: one case per kind ---------------------------------------------------

# calls out of order, in each mode
me("me_settime_instantiated", "instantiated", raw("fmi2SetTime", c_double(0.0)), ERR)
me("me_completed_step_event", "event0", raw("fmi2CompletedIntegratorStep", 1, *FLAGS), ERR)
me("me_new_discrete_states_ct", "ct", raw("fmi2NewDiscreteStates", event_info), ERR)
# bad arguments: NaN, a wrong count, NULL, no instance
me(
    "me_setstates_nan",
    "ct",
    raw("fmi2SetContinuousStates", reals(0.1, math.nan, 3.0, 0.0), NX),
    ERR,
)
me("me_setstates_nx_3", "ct", raw("fmi2SetContinuousStates", reals(*([0.5] * 5)), 3), ERR)
me("me_getderivatives_null", "ct", raw("fmi2GetDerivatives", None, NX), ERR)
me(
    "me_null_component_settime",
    "ct",
    no_instance("fmi2SetTime", c_double(0.1)),
    (NULL_COMPONENT,),
    ERR,
)
# a parameter in continuous-time mode, an unknown value reference as an unknown
me("me_set_param_M_ct", "ct", set_real("M", 1.0), ERR)
me("dd_me_unknown_vr_unknown", "ct", dd(["?"], ["F"]), ERR)
# the other interface's functions on this instance
me("me_dostep_on_me", "ct", raw("fmi2DoStep", T_MID_ME, H1, 1, other=DOSTEP), ERR)
me(
    "me_get_output_derivatives_on_me",
    "ct",
    raw("fmi2GetRealOutputDerivatives", vr("x"), 1, ints(1), reals(0.0), other=OUTPUT_DERIVATIVES),
    ERR,
)
# an allowed call that must not disturb the run
me("me_enter_event_mode_in_event_mode_ok", "pulse_event", raw("fmi2EnterEventMode"), OK_)
me("me_clean", "end", lambda s: [])


# ---- the runs --------------------------------------------------------------------------


def _runner(s: Instance, name: str, case: Case, out: dict):
    """The hook that makes the misuse at its phase, with the probe and the check that the
    instance still answers."""

    def hook(phase):
        if phase != case.phase or name in ("clean", "me_clean"):
            return
        probed = phase in PROBED[case.interface]
        if probed:
            out["probe"]["before"] = dd_probe(s)
        mark = LOGBOOK.mark()
        out["statuses"] = case.call(s)
        out["log"] = [list(e) for e in LOGBOOK.since(mark)]
        out["instance"] = getattr(s, "log_instance", s.name)
        if probed:
            out["probe"]["after"] = dd_probe(s)
        if phase not in ("before_instantiate", "instantiated", "setup"):
            st, F = get_real(s, "F")
            out["after"] = {"getreal_F_status": st, "F": F.hex()}

    return hook


def run_cs(s: Instance, hook, out: dict):
    g = GRID_CS
    hook("before_instantiate")
    s.instantiate()
    hook("instantiated")
    s.setup(start=0.0, stop=STOP_CS)
    hook("setup")
    s.enter_init()
    hook("init")
    s.exit_init()
    y = s.run(
        g,
        F=tutorial_F,
        hooks={
            0: lambda _: hook("step0"),
            K_MID_CS: lambda _: hook("mid"),
            g.size - 2: lambda _: hook("last"),
        },
    )
    out["final"] = hexs(y[-1])
    out["F_final"] = s.get("F")[0]
    out["time_status"] = s.last_successful_time()
    hook("end")


def rk4(s: Instance, g, hooks, after_first_step):
    """Classic RK4 over the grid through the ME interface; hooks {k: fn} before step k (CT
    mode); after_first_step() runs after step 0 (the pulse edge)."""
    x = s.continuous_states()
    for k in range(g.size - 1):
        if k in hooks:
            hooks[k]()
        t, h = g[k], g[k + 1] - g[k]
        k1 = s.derivatives(t, x)
        k2 = s.derivatives(t + h / 2, x + h / 2 * k1)
        k3 = s.derivatives(t + h / 2, x + h / 2 * k2)
        k4 = s.derivatives(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        s.call("fmi2SetTime", c_double(g[k + 1]))
        s.call("fmi2SetContinuousStates", reals(*x), NX)
        enter, term = completed_step(s)
        if enter or term:
            raise RuntimeError(f"completedIntegratorStep asked for enter={enter} term={term}")
        if k == 0:
            after_first_step()
    return x


def run_me(s: Instance, hook, out: dict):
    def pulse_edge():
        s.enter_event_mode()
        s.set(F=0.0)
        hook("pulse_event")
        s.event_iteration()
        s.enter_continuous_time_mode()

    hook("before_instantiate")
    s.instantiate()
    hook("instantiated")
    s.setup(tolerance=None, start=0.0, stop=STOP_ME)
    s.enter_init()
    s.set(F=PULSE_AMPLITUDE)
    hook("init")
    s.exit_init()
    hook("event0")
    s.event_iteration()
    s.enter_continuous_time_mode()
    hook("ct_start")
    x = rk4(s, GRID_ME, {K_MID_ME: lambda: hook("ct")}, pulse_edge)
    out["final"] = hexs(s.continuous_states())
    out["final_rk4"] = hexs(x)
    out["final_getreal"] = hexs(s.states())
    out["F_final"] = s.get("F")[0]
    hook("end")


def run_case(unzipdir, name: str) -> dict:
    case = CASES[name]
    LOGBOOK.install()
    s = Model(None, unzipdir=unzipdir).instance(interface=case.interface, instantiate=False)
    out = {
        "case": name,
        "phase": case.phase,
        "statuses": [],
        "expected": [list(e) for e in case.expected],
        "log": [],
        "after": {},
        "probe": {},
    }
    (run_cs if case.interface == CO_SIMULATION else run_me)(s, _runner(s, name, case, out), out)
    s.free()
    return out


def problems(out: dict, clean: dict) -> list[str]:
    """What is wrong with a case's result, compared with its clean run (empty: passed)."""
    statuses, expected = out["statuses"], out["expected"]
    found = []
    if len(statuses) != len(expected):
        found.append(f"{len(statuses)} calls made, {len(expected)} expected")
    for i, (st, exp) in enumerate(zip(statuses, expected, strict=False)):
        if st not in exp:
            want = " or ".join(map(status_name, exp))
            found.append(f"call {i}: returned {status_name(st)}, expected {want}")
    # every refused call is explained in the log
    failing = [st for st in statuses if st in (DISCARD, ERROR, NULL_INSTANCE)]
    if failing and NULL_COMPONENT not in statuses:
        if NULL_INSTANCE in statuses:
            msgs = [e for e in out["log"] if e[1] >= ERROR]
        else:
            msgs = [e for e in out["log"] if e[0] == out["instance"] and e[1] in failing]
        if not msgs:
            found.append(
                f"no log message with status {failing} for the instance; log: {out['log']}"
            )
        elif any(not (e[3] or "").strip() for e in msgs):
            found.append(f"empty log message: {msgs}")
    # the instance still answers, its Jacobian is untouched, the run goes on as the clean one
    if out["after"] and out["after"].get("getreal_F_status") != OK:
        found.append(f"fmi2GetReal after the misuse returned {out['after']}")
    probe = out.get("probe", {})
    for when, (st, _) in probe.items():
        if st != OK:
            found.append(f"d alpha/dF {when} the misuse returned {status_name(st)}")
    if len(probe) == 2 and probe["before"][1] != probe["after"][1]:
        found.append(
            f"d alpha/dF changed by the misuse: {float.fromhex(probe['before'][1])!r} "
            f"-> {float.fromhex(probe['after'][1])!r}"
        )
    if out["final"] != clean["final"]:
        diff = np.abs(np.array(unhex(out["final"])) - np.array(unhex(clean["final"]))).max()
        found.append(f"final state differs from the clean run by {diff:.3e}")
    if out.get("F_final") != 0.0:
        found.append(f"F at the end is {out.get('F_final')}")
    return found


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu-dir")
    ap.add_argument("case")
    a = ap.parse_args(argv)
    if a.case == "list":
        print("\n".join(CASES))
        return 0
    if not a.fmu_dir:
        ap.error("--fmu-dir is required")
    emit(run_case(a.fmu_dir, a.case))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
