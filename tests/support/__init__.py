"""Support of the acceptance tests (tests/): raw calls through fmpy on ctypes arrays, the
calls that only tests make on a pendulum_fmu Instance (support.probes), and cases that run
each in a process of their own (a crash is then a failure of that case only).

A test-only package: not installed with pendulum_fmu. pytest finds it through
`pythonpath = tests` in pytest.ini; a case's process finds it through case_env().

A case module is run as `python -m support.<module> ARGS` and prints one line
"RESULT {json}"; run_isolated() runs such processes concurrently and result() reads them.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from ctypes import c_double, c_int, c_uint
from pathlib import Path

RESULT = "RESULT "

#: tests/, the folder that holds this package
TESTS_DIR = Path(__file__).resolve().parent.parent


def case_env() -> dict:
    """The environment of a case's process: this one's, with tests/ on PYTHONPATH so that
    `python -m support.<module>` finds the package from any working folder."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(TESTS_DIR), env.get("PYTHONPATH")]))
    return env


def reals(*v):
    return (c_double * len(v))(*v)


def ints(*v):
    return (c_int * len(v))(*v)


def vrs(*v):
    return (c_uint * len(v))(*v)


def hexs(values) -> list[str]:
    """Floats as exact hex strings (a JSON round trip keeps every bit)."""
    return [float(v).hex() for v in values]


def unhex(values) -> list[float]:
    return [float.fromhex(h) for h in values]


def emit(out: dict):
    """Print a case's result for result()."""
    print(RESULT + json.dumps(out), flush=True)


def command(*args, timeout: float = 300) -> subprocess.CompletedProcess:
    """`pendulum-fmu ARGS` (as python -m pendulum_fmu) in a process of its own."""
    cmd = [sys.executable, "-m", "pendulum_fmu", *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def run_isolated(module: str, argsets: dict, timeout: float = 120, cwd=None) -> dict:
    """{key: process result} of `python -m support.<module> *args` for each
    (key, args) of argsets, run concurrently."""

    def one(args):
        cmd = [sys.executable, "-m", f"support.{module}", *map(str, args)]
        try:
            r = subprocess.run(
                cmd, capture_output=True, text=True, timeout=timeout, cwd=cwd, env=case_env()
            )
        except subprocess.TimeoutExpired as e:
            return {
                "returncode": "timeout",
                "stdout": str(e.stdout or ""),
                "stderr": str(e.stderr or ""),
            }
        return {"returncode": r.returncode, "stdout": r.stdout, "stderr": r.stderr}

    with ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2)) as ex:
        futures = {key: ex.submit(one, args) for key, args in argsets.items()}
        return {key: f.result() for key, f in futures.items()}


def result(res: dict, name: str) -> dict:
    """The RESULT of one case's process; asserts that the process ran to its end."""
    rc = res["returncode"]
    assert rc == 0, (
        f"case {name} process failed (exit code {rc}; negative = signal):\n"
        f"stdout:\n{res['stdout'][-3000:]}\nstderr:\n{res['stderr'][-3000:]}"
    )
    lines = [ln for ln in res["stdout"].splitlines() if ln.startswith(RESULT)]
    assert lines, f"case {name}: no RESULT line:\n{res['stdout'][-3000:]}"
    return json.loads(lines[-1][len(RESULT) :])
