"""The command `pendulum-fmu`: one subcommand per job, each with --help.

pendulum-fmu open-loop      the tutorial's open-loop experiment (results/open_loop.*)
pendulum-fmu animate CSV    an animated GIF (and strip, MP4) of a result
pendulum-fmu linearize      trim and linearise through the FMU (results/linear/)
pendulum-fmu closed-loop    the pendulum and the LQR controller under four masters
pendulum-fmu sweep STUDY    parameter sweeps on Dask (roa, robustness, run)
pendulum-fmu bench NAME     benchmarks that print figures (accuracy, fmpy, stiff, coupling, sweep)
pendulum-fmu report         the benchmarks' figures into docs/figures.md
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys

from pendulum_fmu import extras, paths
from pendulum_fmu.argtypes import UsageError

#: (command words, module of pendulum_fmu, one-line help)
COMMANDS = [
    ("open-loop", "open_loop.cli", "the tutorial's open-loop experiment through fmpy"),
    ("animate", "animate.cli", "animate a result CSV (GIF, strip PNG, MP4)"),
    ("linearize", "linearize.cli", "trim and linearise the FMU (A, B, C, D, transfer functions)"),
    ("closed-loop", "closed_loop.cli", "the closed loop with the LQR controller, four masters"),
    ("sweep", "sweep", "parameter sweeps of the closed or open loop on Dask"),
    ("bench accuracy", "bench.accuracy", "accuracy and conservation against the reference"),
    ("bench fmpy", "bench.fmpy_overhead", "fmpy's own overhead per communication step"),
    ("bench stiff", "bench.stiff", "DormandPrince45 against Rosenbrock23 on stiff friction"),
    ("bench coupling", "bench.coupling", "the closed loop's coupling error under each master"),
    ("bench sweep", "bench.sweep", "runs per second of a sweep, plain and on Dask"),
    ("report", "report", "run the benchmarks and write docs/figures.md"),
]


#: a negative number as a value (argparse's own pattern misses -1e-3, -inf and -nan, and
#: took `--h -1e-3` for an option: "expected one argument")
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.I)

#: the exit status of a command stopped by Ctrl-C (128 + SIGINT), as the shells give it
INTERRUPTED = 130


class Parser(argparse.ArgumentParser):
    """argparse with the command's bad-input contract: a refused argument is one line on
    stderr (`pendulum-fmu open-loop: argument --h: invalid value '0' (allowed: ...)`) and
    exit code 2, without the usage block.  A negative number is a value, never an option."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self._negative_number_matcher = NEGATIVE_NUMBER

    def error(self, message):
        self.exit(2, f"{self.prog}: {message}\n")


def parser(argv=None) -> argparse.ArgumentParser:
    """The parser; only the module of the command in argv is imported and configured (so
    that `pendulum-fmu open-loop` does not import scipy, Dask and libcosim)."""
    words = [w for w in (sys.argv[1:] if argv is None else argv) if not w.startswith("-")]
    ap = Parser(
        prog="pendulum-fmu",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    groups = {(): ap.add_subparsers(dest="command_name", required=True, metavar="COMMAND")}
    for command_words, module, help_text in COMMANDS:
        *group, name = tuple(command_words.split())
        if tuple(group) not in groups:
            g = groups[()].add_parser(
                group[0],
                help=f"{group[0]}: "
                + ", ".join(c.split()[1] for c, _, _ in COMMANDS if c.startswith(group[0] + " ")),
            )
            groups[tuple(group)] = g.add_subparsers(dest=group[0], required=True, metavar="NAME")
        p = groups[tuple(group)].add_parser(
            name,
            help=help_text,
            description=help_text,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        if command_words.split() == words[: len(group) + 1]:
            mod = importlib.import_module(f"pendulum_fmu.{module}")
            p.description = (mod.__doc__ or help_text).strip()
            mod.configure(p)
            p.epilog = "\n".join(filter(None, (p.epilog, paths.where())))
            p.set_defaults(command=mod.command, prog=p.prog)
    ap.epilog = paths.where()
    return ap


def main(argv=None) -> int:
    """Parse, run; a UsageError (pendulum_fmu.argtypes) anywhere in the command becomes its
    one line on stderr and exit code 2, and so does an optional dependency not installed
    (pendulum_fmu.extras: which extra brings it).  Ctrl-C ends any command with one line and
    exit code 130 (the files written are whole: pendulum_fmu.paths.replacing removes the one
    being written; a sweep's CSV keeps its finished runs for --resume).  A file that cannot
    be written (a full disk, a folder that turned read-only) is one line and exit code 1."""
    prog = "pendulum-fmu"
    try:
        args = parser(argv).parse_args(argv)
        prog = args.prog
        try:
            return args.command(args)
        except UsageError as e:
            print(f"{args.prog}: {e}", file=sys.stderr)
            return 2
    except ModuleNotFoundError as e:  # an extra not installed: one line, exit 2
        if (line := extras.missing(e)) is None:
            raise
        print(f"pendulum-fmu: {line}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:  # (argtypes.Interrupted: with what was kept)
        print(f"{prog}: interrupted (Ctrl-C)" + (f"; {e}" if str(e) else ""), file=sys.stderr)
        return INTERRUPTED
    except OSError as e:
        if e.filename is None:
            raise
        print(f"{prog}: {e.filename}: {e.strerror}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
