"""`pendulum-fmu sweep roa | robustness | run`: the command line, parsed once into a checked
Study (pendulum_fmu.sweep.study), then executed (pendulum_fmu.sweep.execute).

Exit code 0 when every run ended ok, discard or diverged (results of the study); 1 when a run
failed (the summary and the first failure's message also on stderr) or was not done; 2 for
a refused argument (one line on stderr, nothing written)."""

from __future__ import annotations

import argparse

from pendulum_fmu import argtypes, paths
from pendulum_fmu.experiments import MAX_STEPS
from pendulum_fmu.sweep.cases import STUDIES

#: the most runs a sweep takes (each a row of the CSV; the cases are made before the first run)
MAX_CASES = 1_000_000
MAX_N = 1000  # grid points per axis of roa and robustness (MAX_N ** 2 = MAX_CASES)


def configure(ap):
    ap.formatter_class = argparse.RawDescriptionHelpFormatter
    ap.epilog = "Inputs, metrics and statuses: python -m pydoc pendulum_fmu.sweep"
    common = _common()
    sub = ap.add_subparsers(dest="study", required=True)
    for name, st in STUDIES.items():
        _add_study(sub, common, name, st)
    _add_run(sub, common)


def _common() -> argparse.ArgumentParser:
    """The options of every study: execution, output, the fixed inputs."""
    common = argparse.ArgumentParser(add_help=False)
    add = common.add_argument
    add(
        "--workers",
        type=argtypes.count(1, 256),
        default=None,
        help="LocalCluster worker processes (default 2; not with --plain or --scheduler)",
    )
    add("--scheduler", default=None, help="address of a running scheduler, tcp://host:port")
    add(
        "--plain",
        action="store_true",
        help="no Dask: one process, the runs one by one (not with --workers, --scheduler)",
    )
    add(
        "--out",
        type=argtypes.path,
        default=paths.results_dir(),
        help="output folder (default results/)",
    )
    add("--traces", action="store_true", help="also write each run's trajectory CSV")
    add(
        "--resume",
        action="store_true",
        help="continue the sweep of OUT/NAME.csv: keep its rows, run only the cases not in it",
    )
    add(
        "--no-guard",
        action="store_true",
        help="no divergence guard (|x| > 100 m; |F| > Fmax): a run ends only by itself or "
        "by the FMU (fmi2Discard)",
    )
    add(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a fixed input for every run (repeatable)",
    )
    add("--h", default=None, help="communication step (s)")
    add("--t-end", default=None, help="run length (s)")
    return common


def _add_study(sub, common, name, st):
    """roa or robustness: an n x n grid over the study's two axes."""
    p = sub.add_parser(
        name,
        parents=[common],
        help=st.help,
        description=st.help + ".",
        epilog=paths.where(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.set_defaults(prog=p.prog)
    p.add_argument(
        "--n",
        type=argtypes.count(2, MAX_N),
        default=12,
        help=f"grid points per axis, 2 to {MAX_N} (default 12)",
    )
    for axis, (lo, hi) in st.axes.items():
        p.add_argument(
            f"--{axis}",
            default=f"{lo:g}:{hi:g}",
            help=f"the range a:b of {axis} (default %(default)s)",
        )
    p.add_argument(
        "--phi-max",
        default=st.fixed["phiMax"],
        help="the pendulum's fell bound phiMax (rad, default %(default)s)",
    )
    if "Fmax" in st.fixed:
        p.add_argument(
            "--fmax",
            default=st.fixed["Fmax"],
            help="controller force limit (N, default %(default)s; 0: none)",
        )


def _add_run(sub, common):
    """sweep run: any grid or seeded random sample."""
    gen = sub.add_parser(
        "run",
        parents=[common],
        help="any grid or random sample",
        description="Any grid (--grid) or seeded random sample (--sample).",
        epilog=paths.where(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    gen.set_defaults(prog=gen.prog)
    gen.add_argument(
        "--mode", choices=("closed", "open"), default=None, help="closed (default) or open"
    )
    gen.add_argument("--grid", action="append", default=[], metavar="NAME=a:b:n|a,b,c")
    gen.add_argument(
        "--range",
        action="append",
        default=[],
        metavar="NAME=a:b",
        help="with --sample: a uniform range",
    )
    gen.add_argument(
        "--sample",
        type=argtypes.count(1),
        default=0,
        metavar="N",
        help="N seeded random draws over the --range axes (with --grid: N at every grid point)",
    )
    gen.add_argument("--seed", type=argtypes.count(0), default=0)
    gen.add_argument(
        "--name",
        type=argtypes.arg_type(argtypes.file_stem, "name"),
        default="sweep",
        help="output base name, a file name without a folder (default sweep): OUT/NAME.csv",
    )


def _size(text: str) -> int:
    """The number of values of a --grid axis as written (NAME=a:b:n or NAME=a,b,c); 1 where
    it cannot tell (describe refuses what it cannot parse)."""
    spec = str(text).partition("=")[2]
    if ":" in spec:
        n = spec.split(":")[-1].strip()
        return int(n) if n.isdigit() else 1
    return len(spec.split(","))


def check(a) -> None:
    """What the study's parse does not see: the execution options that exclude each other,
    the names of the inputs, the number of cases (before any is made) and the CSV's path."""
    from pendulum_fmu.sweep.cases import inputs

    if a.plain and (a.workers is not None or a.scheduler is not None):
        flag = "--workers" if a.workers is not None else "--scheduler"
        raise argtypes.UsageError(
            flag, a.workers if a.workers is not None else a.scheduler, "not with --plain"
        )
    if a.workers is not None and a.scheduler is not None:
        raise argtypes.UsageError("--workers", a.workers, "not with --scheduler")
    a.workers = 2 if a.workers is None else a.workers
    known = inputs().known
    items = [("--set", t) for t in a.set]
    items += [(f, t) for f in ("--grid", "--range") for t in getattr(a, f[2:], [])]
    for flag, text in items:
        name = str(text).partition("=")[0].strip()
        if "=" in str(text) and name and name not in known:
            raise argtypes.UsageError(
                flag,
                text,
                f"an input of the sweep ({', '.join(sorted(known))}); {name} is not an input",
            )
    if a.study == "run":
        cases = max(1, a.sample)
        for text in a.grid:
            cases *= _size(text)
    else:
        cases = a.n**2
    if cases > MAX_CASES:
        raise argtypes.UsageError(
            "--grid"
            if a.study == "run" and a.grid
            else ("--sample" if a.study == "run" else "--n"),
            f"{cases} runs",
            f"at most {MAX_CASES} runs in one sweep (split it with --name)",
        )
    csv = argtypes.output_folder(a.out) / f"{getattr(a, 'name', a.study)}.csv"
    if csv.is_dir():
        raise argtypes.UsageError(
            "--out", a.out, f"a folder where {csv.name} is a file ({csv} is a folder)"
        )


def _flag_of(a, key: str) -> str:
    """The argument that set the input key (for its line)."""
    if getattr(a, key, None) is not None:
        return "--" + key.replace("_", "-")
    for flag in ("--set", "--grid", "--range"):
        if any(str(t).partition("=")[0].strip() == key for t in getattr(a, flag[2:], [])):
            return flag
    return "--set"


def _check_steps(a, cases) -> None:
    """Every run at most MAX_STEPS communication steps (a run keeps every step's values)."""
    from pendulum_fmu.sweep.cases import resolve

    seen = set()
    for c in cases:
        key = (c.get("mode"), c.get("t_end"), c.get("h"))
        if key in seen:
            continue
        seen.add(key)
        r = resolve(c)
        if r["t_end"] / r["h"] > MAX_STEPS:
            raise argtypes.UsageError(
                _flag_of(a, "t_end" if "t_end" in c else "h"),
                f"t_end={r['t_end']:g}, h={r['h']:g}",
                f"at most {MAX_STEPS} steps of h in a run (t_end / h)",
            )


def command(a) -> int:
    from pendulum_fmu.sweep.execute import execute, summary
    from pendulum_fmu.sweep.study import describe

    argtypes.require(paths.pendulum_fmu(), paths.controller_fmu())
    check(a)
    study = describe(a)
    _check_steps(a, study.cases)
    rows, rc = execute(study)
    summary(study, rows)
    return rc
