"""The documentation is tested: every ```python and ```sh block of README.md and docs/*.md runs
from the repository root against the FMUs the build made, unless the line before it says
`<!-- not run: REASON -->`.  A block that runs must state its result, not only exit 0
(test_every_run_block_states_its_result): by asserting it (python), by a check in the block
(sh: `test -s FILE`, `grep -q TEXT`; `test $? = N` checks only a status), or by
`<!-- expect: TEXT -->` lines before it (its output must contain each TEXT).  An expected
figure is not the code's own earlier output (test_every_expected_figure_is_independent): a
TEXT with a number in it is a reference number of docs/model.md (the tutorial's, and an
independent integration's), or one of INDEPENDENT, whose TEXT this file computes by another
path (scipy's integration of the equations, pendulum_fmu.reference, not the FMUs).

The other tests check what the pages name: every repository path in
backticks exists, every relative link and anchor resolves, every log category is one the
runtime declares, and the README is a front door (at most 150 lines, the quick start within
the first 80, the two commands its first code block).

Blocks run in the order of the pages (README.md first), so a block may use what an earlier
block of its page wrote (results/...).
"""

from __future__ import annotations

import ast
import math
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from pendulum_fmu import paths
from pendulum_fmu import reference as R
from pendulum_fmu.angles import phi_of

REPO = paths.REPO
PAGES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
RUN = {"python", "sh"}
FENCE = re.compile(r"^```(\w*)\s*$")
MARKER = re.compile(r"^<!--\s*(not run|expect):\s*(.*?)\s*-->$")


@dataclass
class Block:
    page: Path
    line: int  # of the opening fence, 1-based
    lang: str
    code: str
    not_run: str | None  # the reason
    expect: list[str]

    @property
    def id(self) -> str:
        return f"{self.page.relative_to(REPO)}:{self.line}"


def blocks(page: Path) -> list[Block]:
    """The fenced code blocks of a page, with the markers on the lines just before each."""
    lines = page.read_text().splitlines()
    out, i = [], 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        j = i + 1
        while j < len(lines) and lines[j].rstrip() != "```":
            j += 1
        not_run, expect, k = None, [], i - 1
        while k >= 0 and (mk := MARKER.match(lines[k].strip())):
            if mk[1] == "not run":
                not_run = mk[2]
            else:
                expect.append(mk[2])
            k -= 1
        out.append(Block(page, i + 1, m[1], "\n".join(lines[i + 1 : j]) + "\n", not_run, expect))
        i = j + 1
    return out


ALL_BLOCKS = [b for p in PAGES for b in blocks(p)]
RUNNABLE = [b for b in ALL_BLOCKS if b.lang in RUN]


def prose(page: Path) -> str:
    """The page without its fenced code blocks."""
    text, keep = [], True
    for line in page.read_text().splitlines():
        if FENCE.match(line) or (not keep and line.rstrip() == "```"):
            keep = not keep
            continue
        if keep:
            text.append(line)
    return "\n".join(text)


def run_block(b: Block) -> subprocess.CompletedProcess:
    venv_bin = str(Path(sys.executable).parent)
    env = dict(os.environ, PATH=venv_bin + os.pathsep + os.environ["PATH"], MPLBACKEND="Agg")
    cmd = (
        [sys.executable, "-c", b.code]
        if b.lang == "python"
        else ["bash", "-euo", "pipefail", "-c", b.code]
    )
    return subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=900)


@pytest.mark.parametrize("block", RUNNABLE, ids=lambda b: b.id)
def test_block_runs(block, fmu_file):
    if block.not_run is not None:
        assert block.not_run, f"{block.id}: a block marked not run says why"
        pytest.skip(f"not run: {block.not_run}")
    (REPO / "results").mkdir(exist_ok=True)
    r = run_block(block)
    out = r.stdout + r.stderr
    assert r.returncode == 0, f"{block.id} failed ({r.returncode}):\n{block.code}\n{out[-4000:]}"
    for text in block.expect:
        assert text in out, f"{block.id}: the output lacks {text!r}:\n{out[-4000:]}"


# --- a block states its result, and the result is independent ------------------------------

#: an sh command whose exit status checks a result (`test $? = 1` only checks the status of
#: the command before it, which is no result)
SH_CHECK = re.compile(
    r"(?:^|[;&|(]|\bthen|\bdo)\s*"
    r"(?:test\s+(?!\$\?)|\[\s+(?!\$\?)|grep\s+(?:-\w+\s+)*-\w*q|cmp\s|diff\s)",
    re.M,
)


def result_stated(b: Block) -> str | None:
    """How a block states its result: expect markers, an assert (python), a check (sh); None
    when it only exits 0."""
    if b.expect:
        return "expect"
    if b.lang == "python":
        asserts = any(isinstance(n, ast.Assert) for n in ast.walk(ast.parse(b.code)))
        return "assert" if asserts else None
    return "check" if SH_CHECK.search(b.code) else None


TO_RUN = [b for b in RUNNABLE if b.not_run is None]


@pytest.mark.parametrize("block", TO_RUN, ids=lambda b: b.id)
def test_every_run_block_states_its_result(block):
    assert result_stated(block), (
        f"{block.id}: the block states no result, exit 0 is all it has to do: assert the result "
        "(python), check it (sh: test -s FILE, grep -q TEXT), or name it in "
        "<!-- expect: TEXT --> lines before the block"
    )


def reference_numbers() -> str:
    """docs/model.md (the tutorial's numbers and an independent integration's), with its
    superscripts written as the commands print them (s^2)."""
    return (REPO / "docs" / "model.md").read_text().replace("²", "^2").replace("³", "^3")


def closed_loop_reference(
    phi0=0.1, omega0=0.0, h=1e-3, t_end=10.0, Fmax=0.0, phi_max=math.inf, r_time=1.0, r=0.2
):
    """The closed loop (the CTMS LQR law held over each communication step h, clipped to
    Fmax > 0, the r step to r at r_time) integrated by scipy (DOP853, rtol 1e-10) on the
    equations of docs/model.md (pendulum_fmu.reference), not by the FMUs, from phi0 = theta0 -
    pi and omega0 at rest.  Returns (fell, state): fell when |phi| passed phi_max at a
    communication point; state (x, v, theta, omega) where the run ended."""
    from scipy.integrate import ode

    loop = R.Loop(theta0=math.pi + phi0, Fmax=Fmax, r_step_time=r_time, r_step=r)
    F = [0.0]

    def rhs(t, y):
        xdd, thdd = R.accelerations(*y, F[0], loop.p)
        return (y[1], xdd, y[3], thdd)

    solver = ode(rhs).set_integrator("dop853", rtol=1e-10, atol=1e-10, nsteps=100_000)
    y = np.array([0.0, 0.0, math.pi + phi0, omega0])
    for k in range(int(round(t_end / h))):
        F[0] = loop.law(y, loop.r(k * h))
        solver.set_initial_value(y, k * h)
        y = solver.integrate((k + 1) * h)
        if abs(phi_of(y[2])) > phi_max:
            return True, y
    return False, y


def closed_loop_x10() -> str:
    """The closed loop's cart position at 10 s (the experiment of docs/cosimulation.md)."""
    _, y = closed_loop_reference()
    return f"x(10) = {y[0]:.6f} m"


def roa_caught() -> str:
    """`sweep roa --n 6`: a 6 x 6 grid of phi0 in [-1, 1] rad and omega0 in [-5, 5] rad/s,
    h = 5 ms, 5 s, r = 0, Fmax = 20 N; fell past phiMax = 1.2 rad; caught: |phi| < 0.05 rad
    and |x| < 0.05 m at the end (pendulum_fmu.sweep.cases: the study and the closed mode)."""
    caught, n = 0, 6
    for phi0 in np.linspace(-1.0, 1.0, n):
        for omega0 in np.linspace(-5.0, 5.0, n):
            fell, y = closed_loop_reference(
                phi0, omega0, h=5e-3, t_end=5.0, Fmax=20.0, phi_max=1.2, r_time=0.0, r=0.0
            )
            caught += not fell and abs(phi_of(y[2])) < 0.05 and abs(y[0]) < 0.05
    return f"caught {caught} of {n * n} starts"


def falls_with_fmax_1() -> str:
    """`closed-loop --fmax 1 --phi-max 0.5`: the force bound lets the pendulum fall."""
    fell, _ = closed_loop_reference(Fmax=1.0, phi_max=0.5)
    return "the pendulum fell past its bound: |phi| reached phiMax = 0.5 rad" if fell else "-"


#: expected texts with a figure that docs/model.md does not give, each computed by another
#: path than the code that prints it
INDEPENDENT = {
    "x(10) = 0.200000 m": closed_loop_x10,
    "caught 12 of 36 starts": roa_caught,
    "the pendulum fell past its bound: |phi| reached phiMax = 0.5 rad": falls_with_fmax_1,
}


def test_every_expected_figure_is_independent():
    ref = reference_numbers()
    expected = [(b.id, t) for b in RUNNABLE for t in b.expect]
    own = [
        f"{where}: {t!r}"
        for where, t in expected
        if re.search(r"\d", t) and t not in ref and t not in INDEPENDENT
    ]
    assert not own, f"expected figures neither in docs/model.md nor computed here: {own}"
    unused = set(INDEPENDENT) - {t for _, t in expected}
    assert not unused, f"INDEPENDENT texts no page expects: {unused}"


@pytest.mark.parametrize("text", sorted(INDEPENDENT))
def test_independent_figure_holds(text):
    assert INDEPENDENT[text]() == text


def test_every_block_is_python_sh_or_text():
    """A block of another language would silently escape the test."""
    other = [b.id for b in ALL_BLOCKS if b.lang not in RUN | {"text"}]
    assert not other, f"blocks neither run nor marked as text: {other}"


# --- what the pages name -------------------------------------------------------------------

TRACKED = subprocess.run(
    ["git", "ls-files", "--cached", "--others", "--exclude-standard"],
    cwd=REPO,
    capture_output=True,
    text=True,
    check=True,
).stdout.split()
TOP = {p.split("/")[0] for p in TRACKED}
BASENAMES = {Path(p).name for p in TRACKED}
#: bare file names checked against the tree (other extensions are outputs or inside archives)
SOURCE_EXT = {".rs", ".py", ".sh", ".c", ".toml", ".ssd", ".ini"}
TEST_FILES = [REPO / p for p in TRACKED if re.search(r"(^|/)tests/[^/]+\.(py|rs)$", p)]
PY_TESTS = {
    m
    for f in TEST_FILES
    if f.suffix == ".py"
    for m in re.findall(r"^def (test_\w+)", f.read_text(), re.M)
}


def backticked(page: Path) -> list[str]:
    return re.findall(r"`([^`\n]+)`", prose(page))


#: where the Python packages named in the pages live
PACKAGES = {"pendulum_fmu": REPO / "python" / "pendulum_fmu", "support": REPO / "tests" / "support"}


def source(module: Path) -> str:
    """The text of a module file, or of a package's __init__.py."""
    init = module / "__init__.py"
    return init.read_text() if module.is_dir() else module.read_text()


def module_problem(dotted: str) -> str | None:
    """A module of the package (pendulum_fmu.sweep.runs), or a name defined in one
    (pendulum_fmu.fmu.LOGBOOK), or why not."""
    first, *rest = dotted.split(".")
    here = PACKAGES[first]
    for i, part in enumerate(rest):
        if (here / part).is_dir():
            here = here / part
        elif (here / f"{part}.py").is_file():
            here = here / f"{part}.py"
        elif re.search(rf"\b{part}\b", source(here)):
            return None if i == len(rest) - 1 else f"{part} is not a module"
        else:
            return f"no module or name {part} in {here.relative_to(REPO)}"
    return None


def path_problem(token: str) -> str | None:
    """Why a token that names something in the repository names nothing, or None."""
    t = token.strip()
    if re.fullmatch(r"(test_\w+\.py|c_api_\w+(\.rs)?)::\w+", t):
        stem, name = t.split("::")
        stem = stem.removesuffix(".py").removesuffix(".rs")
        files = [f for f in TEST_FILES if f.stem == stem]
        if not files:
            return f"no test file {stem}"
        kw = "def" if stem.startswith("test_") else "fn"
        if not any(re.search(rf"^\s*{kw} {name}\b", f.read_text(), re.M) for f in files):
            return f"no {kw} {name} in {files[0].relative_to(REPO)}"
        return None
    if re.fullmatch(r"(pendulum_fmu|support)(\.\w+)+", t):
        return module_problem(t)
    if re.fullmatch(r"test_\w+", t):
        return None if t in PY_TESTS else f"no test function {t}"
    if re.fullmatch(r"c_api_\w+", t):
        return None if any(f.stem == t for f in TEST_FILES) else f"no test file {t}.rs"
    if not re.fullmatch(r"[\w.\-/]+", t) or "..." in t:
        return None  # not a path (a command, a pattern, a placeholder)
    if "/" in t:
        first = t.split("/")[0]
        if first == "target":
            if not t.startswith("target/fmu"):
                return None  # other build outputs: made by cargo bench etc.
        elif first not in TOP:
            return None  # inside an archive (binaries/...), or relative to a folder named nearby
        return None if (REPO / t.rstrip("/")).exists() else "does not exist"
    if Path(t).suffix in SOURCE_EXT and t not in BASENAMES:
        return "no file of this name in the repository"
    return None


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_every_path_named_exists(page, fmu_file):
    bad = {t: why for t in backticked(page) if (why := path_problem(t))}
    assert not bad, f"{page.relative_to(REPO)} names what does not exist: {bad}"


def slug(heading: str) -> str:
    """GitHub's anchor of a heading."""
    s = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return s.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    return {slug(h) for h in re.findall(r"^#{1,6} (.+)$", prose(page), re.M)}


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_every_relative_link_resolves(page):
    bad = []
    for target in re.findall(r"\]\(([^)\s]+)\)", prose(page)):
        if re.match(r"[a-z]+:", target):
            continue  # https:, mailto:
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists():
            bad.append(f"{target}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            bad.append(f"{target}: no heading #{anchor} in {dest.name}")
    assert not bad, f"{page.relative_to(REPO)}: {bad}"


def declared_categories() -> set[str]:
    src = (REPO / "runtime/src/logging.rs").read_text()
    return set(re.findall(r'"(log[A-Z]\w*)"', src))


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_every_log_category_named_is_declared(page):
    known = declared_categories()
    assert {"logEvents", "logCalls", "logAll"} <= known
    named = set(re.findall(r"\b(log[A-Z]\w*)\b", page.read_text()))
    assert named <= known, f"{page.relative_to(REPO)}: unknown categories {named - known}"


def test_readme_is_a_front_door():
    lines = (REPO / "README.md").read_text().splitlines()
    assert len(lines) <= 150, f"README.md has {len(lines)} lines"
    start = lines.index("## Quick start") + 1
    end = next(i for i in range(start, len(lines)) if lines[i].startswith("## ")) + 1
    assert end - 1 <= 80, f"the quick start runs to line {end - 1}"
    first = blocks(REPO / "README.md")[0]
    assert first.code.split() == ["./scripts/open-loop", "./scripts/test"]
    assert "./scripts/test" in (REPO / ".ci/run").read_text().split()
    quick = "\n".join(lines[start:end])
    for needed in (
        "start_values",
        '"x"',
        '"theta"',
        "ModelExchange",
        "CVode",
        "fmi3/",
        "ClosedLoop.ssp",
        "closed-loop",
        "sweep",
        "linearize",
    ):
        assert needed in quick, f"the quick start lacks {needed}"
