"""No Python function over 80 lines (the developers' guide), in python/ and tests/: every
function and method of the tracked .py files, counted from its `def` line to its last line
(nested functions count in their enclosing function too), parsed with `ast`.
"""

from __future__ import annotations

import ast
import subprocess
import textwrap

from pendulum_fmu import paths

LIMIT = 80
ROOTS = ("python/", "tests/")


def python_files() -> list[str]:
    tracked = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", *ROOTS],
        cwd=paths.REPO,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    return [f for f in tracked if f.endswith(".py") and (paths.REPO / f).is_file()]


def long_functions(source: str, limit: int = LIMIT) -> dict[str, int]:
    """{function name: its length in lines} of the functions of `source` over `limit`."""
    out = {}
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = node.end_lineno - node.lineno + 1
            if length > limit:
                out[node.name] = length
    return out


def over_limit() -> dict[tuple[str, str], int]:
    return {
        (f, name): n
        for f in python_files()
        for name, n in long_functions((paths.REPO / f).read_text()).items()
    }


def test_the_count_sees_a_long_function():
    """The check itself: 81 lines are found, 80 are not, a method and a nested function too."""
    body = "".join(f"    x{i} = {i}\n" for i in range(79))
    assert long_functions(f"def f():\n{body}    return 0\n") == {"f": 81}
    assert long_functions(f"def f():\n{body}") == {}
    nested = "class C:\n    def m(self):\n        def g():\n" + textwrap.indent(body, "        ")
    assert set(long_functions(nested + "            return 0\n")) == {"m", "g"}


def test_no_function_is_over_80_lines():
    files = python_files()
    assert "python/pendulum_fmu/master.py" in files and "tests/test_docs.py" in files
    long = over_limit()
    assert not long, "functions over 80 lines: " + ", ".join(
        f"{f}::{name} ({n} lines)" for (f, name), n in sorted(long.items())
    )
