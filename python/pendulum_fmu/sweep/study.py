"""The sweep's command line, parsed once into a checked description of the study (`Study`):
the cases, where the rows go, how the runs are executed, the figure.  Everything after the
parse (pendulum_fmu.sweep.execute) takes a Study, never the argparse namespace.

What the command line means (`sweep run`):
  --grid NAME=a:b:n | NAME=a,b,c   a grid axis: n >= 2 points from a to b (n = 1: just a), or
                                   the values listed; the axes combine as a cartesian product
  --sample N --range NAME=a:b      N seeded uniform draws over the --range axes (a < b);
                                   --range needs --sample and --sample needs a --range
  both                             the cartesian product of the grid with the N draws: every
                                   grid point is run with the same N draws (N x grid cases)
  --set NAME=VALUE                 an input of every run, parsed by its declared type
Every value is checked where it is parsed (pendulum_fmu.sweep.cases.parse_value: parameters
by the FMUs' declared types and bounds, the experiment's inputs by their rules), then every
case as a whole (t_end >= h, no controller parameter in an open loop).  An input given twice
(in two of --grid, --range, --set, or twice in one) is refused.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pendulum_fmu import argtypes
from pendulum_fmu.argtypes import UsageError
from pendulum_fmu.sweep.cases import (
    STUDIES,
    Inputs,
    check_case,
    grid_cases,
    inputs,
    parse_value,
    random_cases,
)


@dataclass(frozen=True)
class Execution:
    """How the runs are executed: plain (one process, no Dask), on a running scheduler, or
    on a LocalCluster of `workers` processes."""

    plain: bool = False
    workers: int = 2
    scheduler: str | None = None


@dataclass(frozen=True)
class Output:
    folder: Path
    name: str
    resume: bool = False
    traces: bool = False

    @property
    def csv(self) -> Path:
        return self.folder / f"{self.name}.csv"

    @property
    def png(self) -> Path:
        return self.folder / f"{self.name}.png"

    @property
    def traces_folder(self) -> Path:
        return self.folder / f"{self.name}_runs"


@dataclass(frozen=True)
class Figure:
    """The heat map of a 2-D grid: its two axes, panels (see figure.heatmap), title."""

    axes: tuple[str, str]
    panels: list
    title: str = ""


@dataclass(frozen=True)
class Study:
    kind: str  # roa | robustness | run
    cases: list[dict]
    output: Output
    execution: Execution
    figure: Figure | None = None
    settings: dict = field(default_factory=dict)  # what the summary names (phiMax, Fmax)


# ---- the pieces of the command line ------------------------------------------------------


def _value(key, text, known, argument):
    return parse_value(key, text, known, argument)


def parse_axis(text: str, known: Inputs, argument: str = "--grid") -> tuple[str, list]:
    """'NAME=a:b:n' (n >= 2 points from a to b, n = 1: a) or 'NAME=a,b,c' -> (name, values),
    each value checked as an input NAME."""
    name, spec = argtypes.split_assignment(text, argument)
    allowed = f"{name}=a:b:n (n an integer >= 2, or 1 meaning a) or {name}=a,b,c"
    if name == "mode":
        raise UsageError(argument, text, "a numeric input (mode is set with --mode)")
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise UsageError(argument, text, allowed)
        lo, hi = (argtypes.check_number(p, argument) for p in parts[:2])
        try:
            n = argtypes.check_integer(parts[2], argument, lo=1)
        except UsageError:
            raise UsageError(argument, text, allowed) from None
        raw = [lo] if n == 1 else np.linspace(lo, hi, n).tolist()
    else:
        raw = [p.strip() for p in spec.split(",")]
        if not all(raw):
            raise UsageError(argument, text, allowed)
    d = known.declared.get(name)
    if ":" in spec and d is not None and d.type in ("Integer", "Enumeration"):
        raw = [int(v) if float(v).is_integer() else v for v in raw]  # (linspace gives floats)
    return name, [_value(name, v, known, argument) for v in raw]


def parse_range(text: str, known: Inputs, argument: str = "--range") -> tuple[str, tuple]:
    """'NAME=a:b' (a < b, both allowed values of NAME, which must be Real) -> (name, (a, b))."""
    name, spec = argtypes.split_assignment(text, argument)
    parts = spec.split(":")
    allowed = f"{name}=a:b with a < b"
    if len(parts) != 2:
        raise UsageError(argument, text, allowed)
    d = known.declared.get(name)
    if name == "mode" or (d is not None and d.type != "Real"):
        raise UsageError(argument, text, "a Real input (draws are uniform in [a, b])")
    try:
        lo, hi = (_value(name, p.strip(), known, argument) for p in parts)
    except UsageError as e:
        raise UsageError(argument, text, e.allowed) from None
    if not lo < hi:
        raise UsageError(argument, text, allowed)
    return name, (float(lo), float(hi))


def _once(argument: str, name: str, seen: dict):
    if name in seen:
        raise UsageError(argument, name, f"an input not given already (it is in {seen[name]})")
    seen[name] = argument


def parse_sets(items, known: Inputs, seen: dict) -> dict:
    fixed = {}
    for text in items:
        name, v = argtypes.split_assignment(text, "--set")
        _once("--set", name, seen)
        fixed[name] = _value(name, v, known, "--set")
    return fixed


_ADDRESS = re.compile(r"^(tcp|tls|inproc|ucx|ws|wss)://[^\s:/]+(:\d{1,5})?/?$")


def check_scheduler(text):
    if text is not None and not _ADDRESS.match(text):
        raise UsageError("--scheduler", text, "an address such as tcp://host:port")
    return text


# ---- the whole command line ------------------------------------------------------------


def describe(a) -> Study:
    """The checked Study of a `pendulum-fmu sweep` command line (argparse namespace a);
    UsageError at the first argument refused."""
    known = inputs()
    seen: dict = {}
    fixed = parse_sets(a.set, known, seen)
    for flag, key, v in (("--h", "h", a.h), ("--t-end", "t_end", a.t_end)):
        if v is not None:
            _once(flag, key, seen)
            fixed[key] = _value(key, v, known, flag)
    if a.no_guard:
        _once("--no-guard", "guard", seen)
        fixed["guard"] = 0.0
    execution = Execution(plain=a.plain, workers=a.workers, scheduler=check_scheduler(a.scheduler))
    folder = argtypes.output_folder(a.out)
    figure, settings = None, {}
    if a.study in STUDIES:
        st = STUDIES[a.study]
        for flag, key in (("--phi-max", "phiMax"), ("--fmax", "Fmax")):
            if key in st.fixed:  # (--set KEY=... wins over the option's default)
                if key not in fixed:
                    fixed[key] = _value(key, getattr(a, flag[2:].replace("-", "_")), known, flag)
                settings[key] = fixed[key]
        axes = {}
        for axis in st.axes:
            flag = "--" + axis
            name, (lo, hi) = parse_range(f"{axis}={getattr(a, axis)}", known, flag)
            axes[name] = np.linspace(lo, hi, a.n).tolist()
        for k in seen:
            if k in axes:
                raise UsageError(seen[k], k, f"an input other than the study's axes {list(axes)}")
        cases = grid_cases(axes, {**st.fixed, **fixed})
        figure = _study_figure(a.study, settings)
        name = a.study
    else:
        if a.mode is not None and fixed.get("mode", a.mode) != a.mode:
            raise UsageError("--mode", a.mode, f"the mode of --set mode={fixed['mode']}, or one")
        fixed["mode"] = a.mode or fixed.get("mode", "closed")
        grid = {}
        for text in a.grid:
            name, values = parse_axis(text, known)
            _once("--grid", name, seen)
            grid[name] = values
        ranges = {}
        for text in a.range:
            name, bounds = parse_range(text, known)
            _once("--range", name, seen)
            ranges[name] = bounds
        if ranges and not a.sample:
            raise UsageError("--range", a.range[0], "--range only with --sample N (N draws)")
        if a.sample and not ranges:
            raise UsageError("--sample", a.sample, "--sample N with at least one --range NAME=a:b")
        cases = grid_cases(grid, fixed) if grid else [dict(fixed)]
        if a.sample:
            draws = random_cases(ranges, a.sample, a.seed)
            cases = [{**c, **d} for c in cases for d in draws]
        if len(grid) == 2 and not a.sample:
            figure = Figure(tuple(grid), _run_panels(fixed["mode"]))
        name = a.name
    for c in cases:
        check_case(c, known, seen)
    return Study(
        kind=a.study,
        cases=cases,
        output=Output(folder, name, resume=a.resume, traces=a.traces),
        execution=execution,
        figure=figure,
        settings=settings,
    )


def _run_panels(mode):
    """The heat map of a 2-D `sweep run` grid.  Closed loop: caught, and the settling time of
    the runs that completed; open loop: x_end of the runs that completed (a run the guard
    ended has x_end near the guard's 100 m, which swamped the scale).  (The mode was read
    from --mode only: a closed loop without --mode got the open loop's x_end.)"""
    if mode == "closed":
        return [
            ("caught", "caught", ["#d73027", "#1a9850"], 0, 1),
            ("settling_time", "2 % settling time of x [s]", "viridis_r", None, None, ("ok",)),
        ]
    return [("x_end", "x_end", "viridis", None, None, ("ok",))]


def _study_figure(study: str, s: dict) -> Figure:
    if study == "roa":
        return Figure(
            ("phi0", "omega0"),
            [
                ("caught", "caught", ["#d73027", "#1a9850"], 0, 1),
                ("max_abs_phi", "max |phi| [rad]", "viridis", 0, s["phiMax"]),
            ],
            f"Region of attraction of the LQR loop: Fmax = {s['Fmax']:g} N, fell at |phi| > "
            f"{s['phiMax']:g} rad, caught: |phi| < 0.05 rad and |x| < 0.05 m at t_end",
        )
    return Figure(
        ("m", "l"),
        [
            ("settling_time", "2 % settling time of x [s]", "viridis_r", None, None),
            (
                "effort",
                "control effort: integral of F^2 dt [N^2 s]\n(runs that stayed up; log scale)",
                "magma",
                "log",
                None,
                ("ok",),
            ),
        ],
        "Robustness of the LQR loop (gains for m = 0.2 kg, l = 0.3 m): 0.2 m step at 0.5 s; "
        f"grey: fell (|phi| > {s['phiMax']:g} rad) or did not settle.\nForce panel: the control "
        "effort, not the peak |F| (every settling run peaks at Nbar r = 14.14 N at the step)",
    )
