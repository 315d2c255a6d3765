"""The command's argument types and checks: one place per concept, for every subcommand.

The bad-input contract of `pendulum-fmu`: an invalid argument ends the command with one line
on stderr that names the argument, the value given and what is allowed, exit code 2, no
traceback, and no output file written.  Every check here raises `UsageError` (a ValueError);
`pendulum_fmu.cli` turns it into that line.  As argparse types (`number`, `count`, `fmu_file`,
`assignment`, ...) they raise argparse.ArgumentTypeError with the same text, which the
command's parser prints the same way.

Values of FMU variables (`--param NAME=VALUE`, `sweep --set`, `--grid`, `--range`) are parsed
by the variable's declared type in the model description (Real: a finite number; Integer: an
integer; Enumeration: an item's value or name; Boolean: true/false/1/0) and checked against
its declared min and max.
"""

from __future__ import annotations

import argparse
import math
import os
import zipfile
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path


class UsageError(ValueError):
    """A value the command refuses: `argument` (e.g. "--h"), the value given, what is
    allowed."""

    def __init__(self, argument: str, value, allowed: str):
        self.argument, self.value, self.allowed = argument, value, allowed
        super().__init__(f"argument {argument}: invalid value {str(value)!r} (allowed: {allowed})")


class FmuNotFound(UsageError):
    """A built FMU the command needs is not there: its line says where it was looked for
    and how to build it (exit code 2, as a refused argument)."""

    def __init__(self, message: str):
        self.argument, self.value, self.allowed = "", "", message
        ValueError.__init__(self, message)


def require(*files) -> None:
    """FmuNotFound for the first of the files (FMUs the command takes by default) that is
    not there."""
    from pendulum_fmu.paths import missing

    if (problem := missing(*files)) is not None:
        raise FmuNotFound(problem)


class Interrupted(KeyboardInterrupt):
    """Ctrl-C, with what the command kept (e.g. "results/sweep.csv keeps the finished
    runs: --resume continues"); pendulum_fmu.cli prints it in its one line, exit code 130."""


def arg_type(check: Callable[[str], object], name: str):
    """An argparse type from a check(text) that raises UsageError (argparse names the
    argument itself)."""

    def parse(text):
        try:
            return check(text)
        except UsageError as e:
            raise argparse.ArgumentTypeError(
                f"invalid value {text!r} (allowed: {e.allowed})"
            ) from None

    parse.__name__ = name
    return parse


# ---- numbers --------------------------------------------------------------------------------


def bounds_text(lo=None, hi=None, lo_open=False, hi_open=False, kind="a finite number") -> str:
    parts = []
    if lo is not None:
        parts.append(f"{'>' if lo_open else '>='} {lo:g}")
    if hi is not None:
        parts.append(f"{'<' if hi_open else '<='} {hi:g}")
    return kind + (" " + " and ".join(parts) if parts else "")


def check_number(
    text, argument: str, lo=None, hi=None, lo_open=False, hi_open=False, kind="a finite number"
) -> float:
    """A finite float within the bounds, from text (or a number)."""
    allowed = bounds_text(lo, hi, lo_open, hi_open, kind)
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise UsageError(argument, text, allowed) from None
    if not math.isfinite(v):
        raise UsageError(argument, text, allowed)
    if lo is not None and (v <= lo if lo_open else v < lo):
        raise UsageError(argument, text, allowed)
    if hi is not None and (v >= hi if hi_open else v > hi):
        raise UsageError(argument, text, allowed)
    return v


def check_integer(text, argument: str, lo=None, hi=None) -> int:
    """An integer (written as one: "3", not "3.0" or "2.5") within [lo, hi]."""
    allowed = bounds_text(lo, hi, kind="an integer")
    try:
        v = int(str(text).strip())
    except ValueError:
        raise UsageError(argument, text, allowed) from None
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise UsageError(argument, text, allowed)
    return v


def number(lo=None, hi=None, lo_open=False, hi_open=False):
    """argparse type: a finite float within the bounds."""
    return arg_type(
        lambda s: check_number(s, "", lo, hi, lo_open, hi_open),
        f"number({bounds_text(lo, hi, lo_open, hi_open)})",
    )


finite = number()
positive = number(lo=0.0, lo_open=True)
nonnegative = number(lo=0.0)


def count(lo=1, hi=None):
    """argparse type: an integer >= lo (and <= hi)."""
    return arg_type(lambda s: check_integer(s, "", lo, hi), "count")


# ---- files ---------------------------------------------------------------------------------


def check_fmu(path, argument: str = "--fmu") -> Path:
    """An FMU file: it exists and is a zip archive holding modelDescription.xml."""
    from pendulum_fmu.paths import BUILD_HINT

    p = Path(path)
    if not p.is_file():
        raise UsageError(argument, str(p), f"an existing .fmu file; {BUILD_HINT}")
    try:
        with zipfile.ZipFile(p) as z:
            z.getinfo("modelDescription.xml")
    except (zipfile.BadZipFile, KeyError, OSError):
        raise UsageError(
            argument, str(p), "an FMU (a zip archive with modelDescription.xml)"
        ) from None
    return p


fmu_file = arg_type(check_fmu, "fmu_file")

#: what a command made for the pendulum reads and sets: the force, the states, phi and l
PENDULUM_VARIABLES = ("F", "x", "v", "theta", "omega", "phi", "l")


def check_pendulum_fmu(path, argument: str = "--fmu", fmi2: bool = False) -> Path:
    """check_fmu, and the FMU is the pendulum: it has PENDULUM_VARIABLES (another FMU, such
    as StateFeedback.fmu, is refused before anything runs); fmi2: an FMI 2.0 one (the
    commands that drive the FMU through FMI 2.0 calls of their own)."""
    from pendulum_fmu.fmu import Model

    p = check_fmu(path, argument)
    want = "the InvertedPendulum FMU (the variables " + ", ".join(PENDULUM_VARIABLES) + ")"
    try:
        md = Model(p, extract_archive=False).md
    except Exception as e:  # (fmpy's reader: an XML it cannot read)
        raise UsageError(argument, str(p), f"{want}; its modelDescription.xml: {e}") from None
    names = {v.name for v in md.modelVariables}
    missing = [n for n in PENDULUM_VARIABLES if n not in names]
    if missing:
        raise UsageError(argument, str(p), f"{want}; {md.modelName} has no {', '.join(missing)}")
    if fmi2 and not str(md.fmiVersion).startswith("2"):
        raise UsageError(
            argument,
            str(p),
            f"an FMI 2.0 FMU (this one is FMI {md.fmiVersion}; the FMI 2.0 pendulum is "
            "target/fmu/InvertedPendulum.fmu)",
        )
    return p


pendulum_fmu_file = arg_type(check_pendulum_fmu, "pendulum_fmu_file")


def _alternatives(column: str) -> str:
    """ "theta|phi" -> "theta (or phi)"."""
    first, *rest = column.split("|")
    return first + (f" (or {', '.join(rest)})" if rest else "")


def check_csv(path, argument: str, columns: Iterable[str] = ()) -> Path:
    """A text CSV file whose header row has `columns` (each a name, or "a|b": one of them)."""
    p = Path(path)
    need = list(columns)
    allowed = "an existing CSV file" + (
        f" with the columns {', '.join(map(_alternatives, need))}" if need else ""
    )
    if not p.is_file():
        raise UsageError(argument, str(p), allowed)
    try:
        with open(p, encoding="utf-8") as f:
            header = f.readline()
    except (UnicodeDecodeError, OSError):
        raise UsageError(argument, str(p), allowed + " (this is not a text file)") from None
    found = [c.strip() for c in header.strip().split(",")] if header.strip() else []
    missing = [_alternatives(c) for c in need if not any(a in found for a in c.split("|"))]
    if missing:
        raise UsageError(
            argument,
            str(p),
            f"{allowed}; missing column(s) {', '.join(missing)} "
            f"(found: {', '.join(found) or 'no header'})",
        )
    return p


def output_folder(path, argument: str = "--out") -> Path:
    """An output folder: it exists as a folder we may write into, or it can be made there
    (the nearest folder that exists is writable); nothing is made here.  "" is refused
    (write into the current folder with --out .)."""
    allowed = "a folder that exists and is writable, or a path where one can be made"
    if str(path).strip() == "":
        raise UsageError(argument, path, allowed + " (for the current folder: .)")
    p = Path(path)
    for q in (p, *p.absolute().parents):
        if q.exists():
            if not q.is_dir():
                raise UsageError(argument, str(p), f"{allowed}; {q} is a file")
            if not os.access(q, os.W_OK | os.X_OK):
                raise UsageError(argument, str(p), f"{allowed}; {q} is not writable")
            break
    return p


def _path_text(text) -> Path:
    """A path as given on the command line; "" refused (Path("") would be the current
    folder: a command given --out "" wrote into it)."""
    if str(text).strip() == "":
        raise UsageError("", text, "a path (for the current folder: .)")
    return Path(text)


#: argparse type of --out, --strip, --mp4, ...: a path, not ""
path = arg_type(_path_text, "path")


def output_file(path, suffix: str, argument: str) -> Path:
    """A file to write, of the kind its suffix names (the writers go by it), in an output
    folder; not a folder itself."""
    p = Path(path)
    if p.suffix.lower() != suffix:
        raise UsageError(argument, str(p), f"a file name ending in {suffix}")
    if p.is_dir():
        raise UsageError(argument, str(p), f"a file to write ({p} is a folder)")
    output_folder(p.parent, argument)
    return p


def file_stem(text, argument: str = "--name") -> str:
    """A base name of output files: not empty, no folder in it, not hidden."""
    s = str(text)
    bad = not s.strip() or s.startswith(".") or any(c in s for c in "/\\\0") or s != s.strip()
    if bad:
        raise UsageError(
            argument,
            s,
            "a file name without a folder: letters, digits, - and _, not "
            "starting with a dot (the files go into --out)",
        )
    return s


# ---- NAME=VALUE ----------------------------------------------------------------------------


def split_assignment(text: str, argument: str) -> tuple[str, str]:
    name, sep, value = str(text).partition("=")
    if not sep or not name.strip() or not value.strip():
        raise UsageError(argument, text, "NAME=VALUE")
    return name.strip(), value.strip()


assignment = arg_type(lambda s: split_assignment(s, ""), "assignment")


def add_param_option(ap, help: str | None = None) -> None:
    """`--param NAME=VALUE`, repeatable, into `param`, a list of (NAME, VALUE) (the values
    are checked later, against the FMU's declarations: parse_params)."""
    ap.add_argument(
        "--param",
        type=assignment,
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help=help,
    )


#: FMI 3.0's variable types by the FMI 2.0 type that parses them (an FMI 3.0 Float64 was
#: taken for a string)
FMI3_TYPES = {
    **dict.fromkeys(("Float32", "Float64"), "Real"),
    **dict.fromkeys(
        ("Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64"), "Integer"
    ),
}


@dataclass(frozen=True)
class Declared:
    """An FMU variable's declared type and bounds, from its model description."""

    name: str
    type: str  # Real, Integer, Enumeration, Boolean, String
    min: float | None = None
    max: float | None = None
    items: tuple[tuple[str, int], ...] = ()  # an Enumeration's (name, value)
    owner: str = ""  # the FMU's model name

    @classmethod
    def of(cls, v, owner: str = "") -> Declared:
        """From an fmpy ModelVariable (its own min/max, else its declared type's)."""
        dt = v.declaredType

        def bound(attr):
            b = getattr(v, attr, None)
            if b is None and dt is not None:
                b = getattr(dt, attr, None)
            return None if b in (None, "") else float(b)

        items = ()
        if v.type == "Enumeration" and dt is not None:
            items = tuple((it.name, int(it.value)) for it in dt.items)
        return cls(v.name, FMI3_TYPES.get(v.type, v.type), bound("min"), bound("max"), items, owner)

    def allowed(self) -> str:
        if self.type == "Real":
            text = bounds_text(self.min, self.max)
        elif self.type == "Integer":
            text = bounds_text(self.min, self.max, kind="an integer")
        elif self.type == "Enumeration":
            text = "one of " + ", ".join(f"{v} ({n})" for n, v in self.items)
        elif self.type == "Boolean":
            text = "true, false, 1 or 0"
        else:
            text = "a string"
        where = f"{self.owner}.{self.name}" if self.owner else self.name
        return f"{text} (the declared {self.type} {where})"

    def parse(self, text, argument: str):
        """The value of text by the declared type, checked against min and max."""
        allowed = self.allowed()
        if self.type == "Real":
            try:
                return check_number(text, argument, self.min, self.max)
            except UsageError:
                raise UsageError(argument, text, allowed) from None
        if self.type == "Integer":
            try:
                return check_integer(text, argument, self.min, self.max)
            except UsageError:
                raise UsageError(argument, text, allowed) from None
        if self.type == "Enumeration":
            s = str(text).strip()
            for n, v in self.items:
                if s == n or s == str(v):
                    return v
            raise UsageError(argument, text, allowed)
        if self.type == "Boolean":
            s = str(text).strip().lower()
            if s in ("true", "1"):
                return True
            if s in ("false", "0"):
                return False
            raise UsageError(argument, text, allowed)
        return str(text)


def declared(model, causality: str = "parameter") -> dict[str, Declared]:
    """{name: Declared} of the variables of one causality of a pendulum_fmu.fmu.Model."""
    owner = model.md.modelName
    return {
        v.name: Declared.of(v, owner) for v in model.md.modelVariables if v.causality == causality
    }


def parse_params(
    items: Iterable, variables: Mapping[str, Declared], argument: str = "--param"
) -> dict:
    """{name: value} of NAME=VALUE items (strings, or (name, value) pairs from the
    `assignment` type), each a variable of `variables` parsed by its declared type."""
    out = {}
    for it in items or ():
        name, text = it if isinstance(it, tuple) else split_assignment(it, argument)
        if name in out:
            raise UsageError(
                argument, f"{name}={text}", f"each parameter given once ({name} is twice)"
            )
        if name not in variables:
            raise UsageError(
                argument,
                f"{name}={text}",
                f"a parameter ({', '.join(variables)}); {name} is not a parameter",
            )
        try:
            out[name] = variables[name].parse(text, argument)
        except UsageError as e:
            raise UsageError(argument, f"{name}={text}", e.allowed) from None
    return out
