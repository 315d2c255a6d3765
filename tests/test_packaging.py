"""The Python package ships only what users run: the core dependencies are fmpy, numpy and
scipy, the heavy ones are extras, the tests' support is not in the package, and a command
whose extra is missing says which one to install in one line and exits 2."""

from __future__ import annotations

import subprocess
import sys

import pytest
import tomllib

from pendulum_fmu import extras, paths

PYPROJECT = tomllib.loads((paths.REPO / "pyproject.toml").read_text())["project"]


def test_core_is_fmpy_numpy_scipy_and_pytest_is_no_runtime_dependency():
    assert PYPROJECT["dependencies"] == ["fmpy", "numpy", "scipy"]
    assert (paths.REPO / "python/pendulum_fmu").is_dir()
    assert not (paths.REPO / "python/pendulum_fmu/testing").exists()


def test_every_optional_module_is_in_its_extra():
    optional = PYPROJECT["optional-dependencies"]
    for module, extra in extras.EXTRA_OF.items():
        assert module in optional[extra], (module, extra)
    assert "pytest" in optional["test"]
    assert not any("pytest" in d for e, deps in optional.items() if e != "test" for d in deps)


def _without(modules, *command, cwd=None):
    """`pendulum-fmu COMMAND` in a process where the given modules cannot be imported."""
    code = (
        "import sys\n"
        f"for m in {list(modules)!r}: sys.modules[m] = None\n"
        "from pendulum_fmu.cli import main\n"
        f"sys.exit(main({list(map(str, command))!r}))\n"
    )
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=cwd
    )


@pytest.mark.parametrize(
    "modules, command, extra",
    [
        (["dask", "distributed", "tqdm"], ["sweep", "roa"], "sweep"),
        (["control"], ["linearize"], "linearize"),
        (["libcosimpy"], ["closed-loop", "--master", "libcosim"], "cosim"),
    ],
)
def test_missing_extra_is_one_line_and_exit_2(modules, command, extra, tmp_path):
    r = _without(modules, *command, "--out", tmp_path, cwd=paths.REPO)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and f"pip install 'pendulum-fmu[{extra}]'" in lines[0], r.stderr


def test_open_loop_runs_on_the_core(fmu_file, tmp_path):
    r = _without(["matplotlib"], "open-loop", "--fmu", fmu_file, "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "open_loop.csv").is_file()
    assert not (tmp_path / "open_loop.png").exists()
    assert "pip install 'pendulum-fmu[plot]'" in r.stdout
