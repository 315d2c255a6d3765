"""The documentation is tested: every ```python and ```sh block of README.md and docs/*.md runs
from the repository root against the FMUs the build made, unless the line before it says
`<!-- not run: REASON -->`; a block states its result by asserting it, by a check in the block
(`test -s FILE`, `grep -q`), or by `<!-- expect: TEXT -->` lines before it (its output must
contain each TEXT).  The other tests check what the pages name: every repository path in
backticks exists, every relative link and anchor resolves, every log category is one the
runtime declares, and the README is a front door (at most 150 lines, the quick start within
the first 80, the two commands its first code block).

Blocks run in the order of the pages (README.md first), so a block may use what an earlier
block of its page wrote (results/...).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from pendulum_fmu import paths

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
