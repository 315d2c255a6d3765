"""The optional dependencies: which extra of pyproject.toml brings each one, and the one line
a command prints when one is missing (the core, `pip install .`, is fmpy, numpy and scipy)."""

from __future__ import annotations

import importlib.util

#: top-level module -> the extra that installs it (pyproject.toml [project.optional-dependencies])
EXTRA_OF = {
    "matplotlib": "plot",
    "dask": "sweep",
    "distributed": "sweep",
    "tqdm": "sweep",
    "libcosimpy": "cosim",
    "ecospy": "cosim",
    "control": "linearize",
}


def available(module: str) -> bool:
    """Whether an optional module can be imported (without importing it)."""
    return importlib.util.find_spec(module) is not None


def hint(module: str) -> str:
    """What to install for a missing optional module, in one line."""
    extra = EXTRA_OF[module]
    return f"{module} is not installed; install the extra: pip install 'pendulum-fmu[{extra}]'"


def missing(error: ModuleNotFoundError) -> str | None:
    """The hint for the optional module whose import failed, or None when the missing module
    is not an optional dependency (then the error is a bug, not a user's choice)."""
    top = (error.name or "").partition(".")[0]
    return hint(top) if top in EXTRA_OF else None
