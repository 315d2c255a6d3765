"""requirements.txt pins every package the project's Python side installs, the ones its pins
pull in included (issue 18: fmpy's unpinned `cmake` gave every fresh machine the newest CMake,
which broke the Compliance Checker's build).  Walks the requirements of the installed pinned
distributions (importlib.metadata, markers evaluated for this interpreter, extras only where a
pin asks for them) and requires each one pinned, at the version installed.
"""

from __future__ import annotations

import importlib.metadata as md
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

REQUIREMENTS = Path(__file__).resolve().parent.parent / "requirements.txt"


def pins() -> dict[str, tuple[str, set[str]]]:
    """requirements.txt: canonical name -> (version, extras)."""
    out = {}
    for line in REQUIREMENTS.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        r = Requirement(line)
        spec = list(r.specifier)
        assert len(spec) == 1 and spec[0].operator == "==", f"not an exact pin: {line!r}"
        out[canonicalize_name(r.name)] = (spec[0].version, set(r.extras))
    return out


def test_every_installed_dependency_is_pinned():
    pinned = pins()
    todo = [(name, extras) for name, (_, extras) in pinned.items()]
    seen: set[str] = set()
    problems = []
    while todo:
        name, extras = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        try:
            dist = md.distribution(name)
        except md.PackageNotFoundError:
            problems.append(f"{name}: not installed (run scripts/python-env.sh)")
            continue
        if name not in pinned:
            problems.append(f"{name}=={dist.version}: installed as a dependency, not pinned")
        elif pinned[name][0] != dist.version:
            problems.append(f"{name}: pinned {pinned[name][0]}, installed {dist.version}")
        for text in dist.requires or []:
            r = Requirement(text)
            env = [{"extra": e} for e in extras] or [{"extra": ""}]
            if r.marker is None or any(r.marker.evaluate(e) for e in env):
                todo.append((canonicalize_name(r.name), set(r.extras)))
    assert not problems, "\n".join(problems)
