"""The runtime's DOP853 against scipy's: one step from the same state with the same step
size, and the continuous extension at points inside it, equal to rounding. scipy's
`DOP853` is an independent implementation of the same tableau (Hairer's dop853.f); the
Rust side is the example `dop853_step` of the crate fmu-runtime, run through cargo."""

from __future__ import annotations

import functools
import os
import subprocess

import numpy as np
import pytest
from scipy.integrate import DOP853

from pendulum_fmu import paths

THETAS = [0.1, 0.25, 0.5, 0.7, 0.9, 1.0]


def system(t: float, y: np.ndarray) -> np.ndarray:
    """The example's system, written again."""
    return np.array([y[1], -np.sin(y[0]) + 0.5 * np.cos(t), 0.5 * y[0] * y[2] - t])


@functools.cache
def rust_step(t: float, h: float, y: tuple[float, ...]) -> np.ndarray:
    """The example's output: the state at t + h, then the extension at THETAS."""
    cargo = os.environ.get("CARGO", "cargo")
    args = [repr(v) for v in (t, h, *y, *THETAS)]
    run = subprocess.run(
        [cargo, "run", "--quiet", "-p", "fmu-runtime", "--example", "dop853_step", "--"] + args,
        cwd=paths.REPO,
        capture_output=True,
        text=True,
        timeout=1800,
    )
    assert run.returncode == 0, run.stderr
    return np.array([[float(v) for v in line.split()] for line in run.stdout.splitlines()])


def scipy_step(t: float, h: float, y: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    """scipy's first step of exactly h (tolerances so loose that it is accepted), and its
    dense output at THETAS."""
    solver = DOP853(system, t, np.array(y), t + 10 * h, first_step=h, rtol=1e3, atol=1e3)
    solver.step()
    assert solver.status == "running" and solver.t == t + h, (solver.status, solver.t)
    dense = solver.dense_output()
    return solver.y, np.array([dense(t + theta * h) for theta in THETAS])


@pytest.mark.parametrize(
    "t,h,y",
    [(0.0, 0.1, (1.0, 0.0, 0.5)), (0.3, 0.5, (-2.0, 1.5, 0.25)), (2.0, 1e-3, (0.1, -0.2, 3.0))],
)
def test_one_step_and_its_extension_equal_scipy(t, h, y):
    ours = rust_step(t, h, y)
    y1, dense = scipy_step(t, h, y)
    # The step must move the state (else equality proves nothing), and both must agree
    # to rounding: a few ulps of the state's scale.
    assert np.max(np.abs(y1 - np.array(y))) > 1e3 * np.finfo(float).eps
    scale = np.max(np.abs(y1)) + 1.0
    assert np.max(np.abs(ours[0] - y1)) <= 8 * np.finfo(float).eps * scale, (ours[0], y1)
    assert np.max(np.abs(ours[1:] - dense)) <= 8 * np.finfo(float).eps * scale, (
        ours[1:],
        dense,
    )
    # theta = 1 is the step's end on both sides.
    assert np.max(np.abs(ours[-1] - y1)) <= 8 * np.finfo(float).eps * scale
