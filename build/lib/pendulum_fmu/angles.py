"""The one angle wrap.

theta is the pendulum angle from the downward vertical (theta = pi: upright), unwrapped;
phi = theta - pi is the deviation from upright, wrapped to [-pi, pi) as the FMU's output
phi is.
"""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2 * math.pi


def wrap(angle):
    """angle wrapped to [-pi, pi): a float for a scalar, an array for an array."""
    d = np.asarray(angle, dtype=float)
    w = d - TWO_PI * np.floor((d + math.pi) / TWO_PI)
    return float(w) if w.ndim == 0 else w


def phi_of(theta):
    """phi = theta - pi wrapped to [-pi, pi)."""
    return wrap(np.asarray(theta, dtype=float) - math.pi)
