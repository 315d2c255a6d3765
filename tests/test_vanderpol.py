"""VanDerPol.fmu, the runtime's example model (models/vanderpol/src/lib.rs), in both
FMI versions: fmpy's validation finds no problem, the variables are the Reference FMUs' (names and
value references), and what fmpy simulates, Co-Simulation (the FMU's own integrator) and Model
Exchange (fmpy's CVode), matches an independent solution of the same equations (scipy's
solve_ivp, DOP853 at 1e-13) within 1e-8 over the default experiment (a limit cycle, 0 to 20 s).
A third model built on the runtime needs nothing from the pendulum.
"""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from pendulum_fmu import paths

MU = 1.0  # the start value of mu
X_START = (2.0, 0.0)  # the start values of x0, x1
# The Reference FMUs' VanDerPol: value reference of each variable.
REFERENCE_VRS = {"time": 0, "x0": 1, "der(x0)": 2, "x1": 3, "der(x1)": 4, "mu": 5}
TOLERANCE = 1e-8  # the agreement required with the independent solution


def _fmu(version: int):
    folder = paths.fmu_dir() if version == 2 else paths.fmi3_dir()
    path = folder / "VanDerPol.fmu"
    if not path.is_file():
        pytest.fail(f"FMU not found: {path} ({paths.BUILD_HINT})", pytrace=False)
    return path


def _reference(t: np.ndarray) -> np.ndarray:
    """x0, x1 at the times t, from scipy (rows: x0, x1)."""

    def rhs(_t, x):
        return [x[1], MU * (1 - x[0] ** 2) * x[1] - x[0]]

    sol = solve_ivp(rhs, (t[0], t[-1]), X_START, method="DOP853", rtol=1e-13, atol=1e-13, t_eval=t)
    assert sol.success, sol.message
    return sol.y


@pytest.mark.parametrize("version", [2, 3])
def test_vanderpol_validates_with_the_reference_variables(version):
    path = _fmu(version)
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    assert md.modelName == "VanDerPol"
    assert {v.name: v.valueReference for v in md.modelVariables} == REFERENCE_VRS
    states = [d.variable.derivative.name for d in md.derivatives]
    assert states == ["x0", "x1"]


@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("version", [2, 3])
def test_vanderpol_matches_scipy(version, interface, figures):
    path = _fmu(version)
    result = simulate_fmu(
        str(path),
        fmi_type=interface,
        relative_tolerance=1e-12,
        output=["x0", "x1"],
        output_interval=0.01,
    )
    t = result["time"]
    assert t[0] == 0.0 and t[-1] == pytest.approx(20.0)
    expected = _reference(t)
    error = max(np.max(np.abs(result[name] - expected[i])) for i, name in enumerate(("x0", "x1")))
    figures(f"VanDerPol FMI {version}.0 {interface}: max |x - scipy| over 0..20 s", float(error))
    assert error < TOLERANCE
