"""The sweep's cases: what a case may set (read from the two FMUs' model descriptions), the
defaults of each mode, grids, random samples and the two studies."""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import numpy as np

from pendulum_fmu import paths
from pendulum_fmu.argtypes import Declared, UsageError, check_number, declared
from pendulum_fmu.fmu import Model

INITIAL = ("x0", "v0", "phi0", "omega0")


_START = dict(tolerance=None, x0=0.0, v0=0.0, omega0=0.0)

#: the divergence guard, on by default (guard=0: off): a run ends as `diverged` at the first
#: communication point where |x| > guard_x, or |F| > guard_F (guard_F = 0: the controller's
#: Fmax when the case sets one, else no bound on F)
GUARD = dict(guard=1.0, guard_x=100.0, guard_F=0.0)


DEFAULTS = {
    "closed": dict(
        _START, **GUARD, h=5e-3, t_end=5.0, r=0.2, r_time=1.0, phi_tol=0.05, x_tol=0.05, phi0=0.1
    ),
    "open": dict(_START, **GUARD, h=1e-3, t_end=10.0, pulse=1000.0, pulse_width=1e-3, phi0=0.0),
}


EXPERIMENT = (
    *("h", "t_end", "tolerance", "r", "r_time", "phi_tol", "x_tol", "pulse", "pulse_width"),
    *GUARD,
)


#: the sweep's own inputs, by the pendulum variable whose unit they have (from the XML)
UNIT_OF = {
    **dict.fromkeys(("h", "t_end", "r_time", "pulse_width"), "time"),
    **dict.fromkeys(("x0", "x_tol", "r", "guard_x"), "x"),  # r: the cart position's reference
    **dict.fromkeys(("phi0", "phi_tol"), "phi"),
    **{"v0": "v", "omega0": "omega", "pulse": "F", "guard_F": "F"},
}


METRICS = {
    "closed": (
        "t_reached",
        "x_end",
        "phi_end",
        "F_end",
        "max_abs_phi",
        "max_abs_F",
        "effort",
        "settling_time",
        "caught",
        "digest",
    ),
    "open": ("t_reached", "x_end", "theta_end", "phi_end", "revolutions", "max_abs_x", "digest"),
}


@dataclass(frozen=True)
class Inputs:
    """What a case may set, read from the two FMUs' model descriptions."""

    pendulum: tuple[str, ...]  # the pendulum's parameters
    controller: tuple[str, ...]  # the controller's parameters
    units: dict  # input name -> unit
    outputs: tuple[str, ...]  # the pendulum's inputs and outputs (the open loop records them)
    declared: dict  # parameter name -> argtypes.Declared (type, min, max, items)

    @property
    def known(self) -> set[str]:
        return {"mode"} | set(self.pendulum) | set(self.controller) | set(INITIAL) | set(EXPERIMENT)


@functools.lru_cache(maxsize=8)
def _inputs(pendulum_fmu: str, controller_fmu: str) -> Inputs:
    pend = Model(pendulum_fmu, extract_archive=False)
    ctrl = Model(controller_fmu, extract_archive=False)
    units = {n: pend.unit(n) for n in pend.names("parameter")}
    units |= {n: ctrl.unit(n) for n in ctrl.names("parameter")}
    units |= {k: pend.unit(var) for k, var in UNIT_OF.items()}
    return Inputs(
        tuple(pend.names("parameter")),
        tuple(ctrl.names("parameter")),
        {k: u for k, u in units.items() if u},
        tuple(pend.names("input") + pend.names("output")),
        {**declared(pend), **declared(ctrl)},
    )


def inputs(pendulum_fmu=None, controller_fmu=None) -> Inputs:
    """The sweep's inputs of these FMUs (default: the built ones)."""
    return _inputs(
        str(pendulum_fmu or paths.pendulum_fmu()), str(controller_fmu or paths.controller_fmu())
    )


def resolve(case: dict, known: Inputs | None = None) -> dict:
    """The case with its mode's defaults filled in; unknown keys are refused."""
    known = known or inputs()
    mode = case.get("mode", "closed")
    if mode not in DEFAULTS:
        raise ValueError(f"mode {mode!r}: closed or open")
    unknown = set(case) - known.known
    if unknown:
        raise ValueError(f"unknown case keys {sorted(unknown)}; known: {sorted(known.known)}")
    if mode == "open" and set(case) & set(known.controller):
        raise ValueError("controller parameters in an open-loop case")
    return {**DEFAULTS[mode], **case, "mode": mode}


#: the experiment's inputs and what each allows: (lo, hi, lo_open, hi_open) of a finite number
EXPERIMENT_RULES = {
    "h": (0.0, None, True, False),
    "t_end": (0.0, None, True, False),
    "tolerance": (0.0, 1.0, True, True),
    "r": (None, None, False, False),
    "r_time": (0.0, None, False, False),
    "phi_tol": (0.0, None, True, False),
    "x_tol": (0.0, None, True, False),
    "pulse": (None, None, False, False),
    "pulse_width": (0.0, None, True, False),
    "guard_x": (0.0, None, True, False),
    "guard_F": (0.0, None, False, False),
    **dict.fromkeys(INITIAL, (None, None, False, False)),
}
SWITCHES = ("guard",)  # 1: on, 0: off


def parse_value(key: str, text, known: Inputs | None = None, argument: str = "--set"):
    """The value of one input of a case from text (or a number): a parameter by its declared
    type and bounds (argtypes.Declared), an experiment input by EXPERIMENT_RULES, mode closed
    or open, a switch 0 or 1.  UsageError(argument, "key=text", what is allowed) otherwise,
    also for a key that is no input."""
    known = known or inputs()
    given = f"{key}={text}"
    if key == "mode":
        if str(text) not in DEFAULTS:
            raise UsageError(argument, given, "mode=closed or mode=open")
        return str(text)
    if key in known.declared:
        d: Declared = known.declared[key]
        try:
            return d.parse(text, argument)
        except UsageError as e:
            raise UsageError(argument, given, f"{key}: {e.allowed}") from None
    if key in SWITCHES:
        if str(text).strip() in ("0", "1", "0.0", "1.0"):
            return float(text)
        raise UsageError(argument, given, f"{key}=1 (on) or {key}=0 (off)")
    if key in EXPERIMENT_RULES:
        lo, hi, lo_open, hi_open = EXPERIMENT_RULES[key]
        try:
            return check_number(text, argument, lo, hi, lo_open, hi_open)
        except UsageError as e:
            raise UsageError(argument, given, f"{key}: {e.allowed}") from None
    raise UsageError(argument, given, "a known input: " + ", ".join(sorted(known.known)))


def check_case(case: dict, known: Inputs | None = None, where: dict | None = None) -> dict:
    """The case resolved (resolve) and checked as a whole: every value as parse_value does,
    t_end >= h (at least one step), no controller parameter in an open loop.  Returns the
    resolved case; UsageError otherwise, naming the argument that set the key (where: key ->
    argument, e.g. {"t_end": "--set"})."""
    known = known or inputs()
    where = where or {}
    for k, v in case.items():
        parse_value(k, v, known, where.get(k, "--set"))
    if case.get("mode") == "open":
        ctrl = [k for k in case if k in known.controller]
        if ctrl:
            k = ctrl[0]
            raise UsageError(
                where.get(k, "--set"), f"{k}={case[k]}", "no controller parameter with mode open"
            )
    c = resolve(case, known)
    if c["t_end"] < c["h"]:
        raise UsageError(
            where.get("t_end") or where.get("h") or "--t-end",
            f"t_end={c['t_end']:g}",
            f"t_end >= h = {c['h']:g} s (at least one step)",
        )
    return c


def grid_cases(axes: dict, fixed: dict | None = None) -> list[dict]:
    """Full grid: every combination of the axes' values (first axis slowest), plus `fixed`.
    Values keep their type (an Integer parameter's stay int); numpy numbers become float."""
    names = list(axes)
    return [
        {**(fixed or {}), **dict(zip(names, map(_plain, combo)))}
        for combo in itertools.product(*(axes[n] for n in names))
    ]


def _plain(v):
    return v if isinstance(v, int | str) else float(v)


def random_cases(ranges: dict, n: int, seed: int = 0, fixed: dict | None = None) -> list[dict]:
    """n draws, uniform in each [lo, hi] of `ranges`, from numpy's default_rng(seed)."""
    rng = np.random.default_rng(seed)
    draws = {k: rng.uniform(lo, hi, n) for k, (lo, hi) in ranges.items()}
    return [{**(fixed or {}), **{k: float(draws[k][i]) for k in ranges}} for i in range(n)]


@dataclass(frozen=True)
class NamedStudy:
    """A study run by name (`sweep roa`, `sweep robustness`): the grid of two inputs and what
    every run of it sets; `sweep run` describes its own cases instead."""

    axes: dict  # the grid's two axes and their default ranges
    fixed: dict  # the inputs every run of the study has
    help: str


STUDIES = {
    "roa": NamedStudy(
        {"phi0": (-1.0, 1.0), "omega0": (-5.0, 5.0)},
        {"r": 0.0, "r_time": 0.0, "Fmax": 20.0, "phiMax": 1.2},
        "region of attraction of the LQR loop over phi0 x omega0",
    ),
    "robustness": NamedStudy(
        {"m": (0.05, 0.8), "l": (0.1, 0.6)},
        {"phi0": 0.0, "r": 0.2, "r_time": 0.5, "phiMax": 1.2},
        "settling time and control effort (the integral of F^2) of the LQR loop over m x l",
    ),
}


def study_cases(
    study: str, n: int = 12, ranges: dict | None = None, fixed: dict | None = None
) -> list[dict]:
    """The cases of a study on an n x n grid; ranges and fixed override its defaults."""
    st = STUDIES[study]
    ranges = {**st.axes, **(ranges or {})}
    return grid_cases(
        {k: np.linspace(*ranges[k], n) for k in st.axes}, {**st.fixed, **(fixed or {})}
    )
