"""`pendulum-fmu sweep roa | robustness | run`: the command line, parsed once into a checked
Study (pendulum_fmu.sweep.study), then executed (pendulum_fmu.sweep.execute).

Exit code 0 when every run ended ok, discard or diverged (results of the study); 1 when a run
failed (the summary and the first failure's message also on stderr) or was not done; 2 for
a refused argument (one line on stderr, nothing written)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pendulum_fmu import argtypes, paths
from pendulum_fmu.sweep.cases import STUDIES


def configure(ap):
    ap.formatter_class = argparse.RawDescriptionHelpFormatter
    ap.epilog = "Inputs, metrics and statuses: python -m pydoc pendulum_fmu.sweep"
    common = argparse.ArgumentParser(add_help=False)
    add = common.add_argument
    add(
        "--workers",
        type=argtypes.count(1),
        default=2,
        help="LocalCluster worker processes (default 2)",
    )
    add("--scheduler", default=None, help="address of a running scheduler, tcp://host:port")
    add("--plain", action="store_true", help="no Dask: one process, the runs one by one")
    add("--out", type=Path, default=paths.results_dir(), help="output folder (default results/)")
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
    sub = ap.add_subparsers(dest="study", required=True)
    for name, st in STUDIES.items():
        p = sub.add_parser(name, parents=[common], help=st.help, description=st.help + ".")
        p.set_defaults(prog=p.prog)
        p.add_argument(
            "--n", type=argtypes.count(2), default=12, help="grid points per axis (default 12)"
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
    gen = sub.add_parser(
        "run",
        parents=[common],
        help="any grid or random sample",
        description="Any grid (--grid) or seeded random sample (--sample).",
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
    gen.add_argument("--name", default="sweep", help="output base name (default sweep)")


def command(a) -> int:
    from pendulum_fmu.sweep.execute import execute, summary
    from pendulum_fmu.sweep.study import describe

    problem = paths.missing(paths.pendulum_fmu(), paths.controller_fmu())
    if problem:
        print(f"{a.prog}: {problem}", file=sys.stderr)
        return 2
    study = describe(a)
    rows, rc = execute(study)
    summary(study, rows)
    return rc
