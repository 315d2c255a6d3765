"""Write the figures page (docs/figures.md): run the benchmarks and put what they print into
markdown, each section with the date, the machine and the command that made it.

The page is generated, not edited: run `pendulum-fmu report` again after a change that moves
the figures (tests/test_figures.py checks that the accuracy section is what `pendulum-fmu
bench accuracy` prints now). `--only NAME` (repeatable) runs some sections and keeps the
others as they are in the page; `--cargo` adds the Rust benchmarks (`cargo bench`), which take
minutes.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from pendulum_fmu import argtypes, paths

TITLE = "# Figures"


@dataclass(frozen=True)
class Section:
    name: str  # for --only
    title: str  # the section's heading (its anchor is what the other pages link to)
    command: tuple[str, ...]  # what runs, from the repository root
    cargo: bool = False  # a Rust benchmark: only with --cargo


_PY = ("pendulum-fmu",)
SECTIONS = (
    Section("accuracy", "Accuracy against the reference", (*_PY, "bench", "accuracy")),
    Section("fmpy", "fmpy's own overhead per step", (*_PY, "bench", "fmpy")),
    Section(
        "stiff", "Stiff friction: DormandPrince45 against Rosenbrock23", (*_PY, "bench", "stiff")
    ),
    Section("coupling", "Coupling error of the closed loop", (*_PY, "bench", "coupling")),
    Section("sweep", "Runs per second of a sweep", (*_PY, "bench", "sweep")),
    Section(
        "communication",
        "Cost per communication step (C API)",
        ("cargo", "bench", "--bench", "communication"),
        cargo=True,
    ),
    Section(
        "work_precision",
        "Work and precision of every solver (C API)",
        ("taskset", "-c", "1", "cargo", "bench", "--bench", "work_precision", "--", "--markdown"),
        cargo=True,
    ),
    Section(
        "step_cost",
        "Cost of the bare step",
        ("cargo", "bench", "--bench", "step_cost"),
        cargo=True,
    ),
    Section(
        "failing_step",
        "Failing steps (C API)",
        ("cargo", "bench", "--bench", "failing_step"),
        cargo=True,
    ),
)


def slug(title: str) -> str:
    """GitHub's anchor of a heading."""
    s = re.sub(r"[^\w\- ]", "", title.strip().lower())
    return s.replace(" ", "-")


def machine() -> str:
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "?"
    return (
        f"{platform.machine()}, {os.cpu_count()} CPUs, {platform.system()} "
        f"{platform.release()}, load average {load}, Python {platform.python_version()}"
    )


def commit() -> str:
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=paths.REPO,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=paths.REPO,
            capture_output=True,
            text=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return rev + (" with local changes" if dirty else "")


def run(section: Section) -> str:
    """What the section's command prints (stdout); a failure is reported in the page."""
    cmd = list(section.command)
    if cmd[0] == "pendulum-fmu":
        cmd = [sys.executable, "-m", "pendulum_fmu", *cmd[1:]]
    r = subprocess.run(cmd, cwd=paths.REPO, capture_output=True, text=True)
    if r.returncode != 0:
        tail = "\n".join(r.stderr.strip().splitlines()[-5:])
        return f"{r.stdout}\nthe command failed (exit status {r.returncode}):\n{tail}\n"
    return r.stdout


#: a log line of the FMU ([DISCARD] ...) or of libcosim ([2026-12-24 ...]): not a figure
LOG_LINE = re.compile(r"^\[(\d{4}-\d\d-\d\d |[A-Z]+\])")


def as_markdown(output: str) -> str:
    """Markdown tables (lines starting with |) as they are; every other run of lines fenced
    as text; the log lines of the FMU and the libraries left out."""
    blocks, lines, table = [], [], None
    kept = [line for line in output.rstrip().splitlines() if not LOG_LINE.match(line)]
    for line in kept + [None]:
        is_table = line is not None and line.startswith("|")
        if line is None or (table is not None and is_table != table):
            text = "\n".join(lines).strip("\n")
            if text:
                blocks.append(text if table else f"```text\n{text}\n```")
            lines = []
        if line is not None:
            lines.append(line)
            table = is_table
    return "\n\n".join(blocks)


def section_text(section: Section, output: str, when: str) -> str:
    command = " ".join(section.command)
    return (
        f"## {section.title}\n\n"
        f"`{command}`, {when}, commit {commit()}; {machine()}.\n\n{as_markdown(output)}\n"
    )


def existing_sections(page: Path) -> dict[str, str]:
    """{heading: section text} of the page as it is."""
    if not page.is_file():
        return {}
    parts = re.split(r"^(?=## )", page.read_text(), flags=re.M)
    return {p.splitlines()[0][3:].strip(): p.rstrip() + "\n" for p in parts if p.startswith("## ")}


def header(selected: list[Section]) -> str:
    contents = "\n".join(f"- [{s.title}](#{slug(s.title)})" for s in selected)
    return (
        f"{TITLE}\n\n"
        "<!-- Generated by `pendulum-fmu report` (python/pendulum_fmu/report.py): do not edit; "
        "run the command again. -->\n\n"
        "Every measured figure of the project, as the commands print them. Each section says "
        "when, on which machine and with which command it was measured; timings on a loaded "
        "machine are long, so compare the ratios beside them. The benchmarks run their variants "
        "interleaved, best of several rounds.\n\n"
        f"Contents\n\n{contents}\n"
    )


def configure(ap):
    ap.formatter_class = argparse.RawDescriptionHelpFormatter
    names = [s.name for s in SECTIONS]
    ap.add_argument(
        "--out", type=argtypes.path, default=paths.REPO / "docs" / "figures.md", help="%(default)s"
    )
    ap.add_argument("--only", action="append", choices=names, help="run only these sections")
    ap.add_argument("--cargo", action="store_true", help="also the Rust benchmarks (minutes)")


def command(a) -> int:
    argtypes.output_file(a.out, ".md", "--out")  # before minutes of benchmarks
    old = existing_sections(a.out)
    todo = set(a.only or (s.name for s in SECTIONS if not s.cargo or a.cargo))
    shown = [s for s in SECTIONS if s.name in todo or s.title in old or not s.cargo]
    body = []
    for s in shown:
        if s.name in todo:
            print(f"report: {' '.join(s.command)}", file=sys.stderr, flush=True)
            when = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
            body.append(section_text(s, run(s), when))
        else:
            body.append(old.get(s.title, f"## {s.title}\n\nNot measured yet.\n"))
    with paths.replacing(a.out) as tmp:
        tmp.write_text(header(shown) + "\n" + "\n".join(body))
    print(f"wrote {a.out}")
    return 0
