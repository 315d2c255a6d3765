"""Independent reference solutions of the inverted pendulum on a cart, open and closed loop.

This module knows nothing about the FMUs: it implements the equations of
docs/model.md (the CTMS "Inverted Pendulum: Simulink Modeling"
system) directly and integrates them with scipy's DOP853 at rtol = atol = 1e-13
(the tutorial trajectory then agrees with a 1e-14 run to ~1e-11).  The tests and the
benchmarks compare the FMUs against it.

State y = [x, xd, theta, thd]; theta is measured from the downward vertical
(theta = pi is upright).  Mass-matrix form (docs/model.md):

    [ M + m            m l cos(theta) ] [ xdd  ]   [ F - b xd + m l thd^2 sin(theta) ]
    [ m l cos(theta)   I + m l^2      ] [ thdd ] = [ -m g l sin(theta)               ]

The 2x2 system is solved in closed form (Cramer's rule); `accelerations_solve`
solves the same system with numpy.linalg.solve as a cross-check.

The input F is piecewise constant; every constant-input interval is integrated
separately so that discontinuities of F (the pulse edge) fall exactly on an
integration boundary.

The closed loop (`zoh`, `continuous`): the same plant with the controller's law
F = Nbar r - (K1 x + K2 v + K3 phi + K4 omega), |F| <= Fmax if Fmax > 0, written out here
from the controller's specification with the CTMS LQR gains (K_DEFAULT, NBAR_DEFAULT).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.integrate import ode, solve_ivp

from pendulum_fmu.angles import phi_of
from pendulum_fmu.experiments import PULSE_AMPLITUDE, PULSE_WIDTH, R_STEP, R_STEP_TIME, THETA0

#: the state vector y, by the FMU's names of the states
STATES = ("x", "v", "theta", "omega")


@dataclass(frozen=True)
class Params:
    M: float = 0.5  # cart mass, kg
    m: float = 0.2  # pendulum mass, kg
    b: float = 0.1  # cart friction, N/(m/s)
    l: float = 0.3  # pivot to pendulum centre of mass, m
    I: float = 0.006  # pendulum inertia about its centre of mass, kg m^2
    g: float = 9.8  # gravity, m/s^2

    def with_(self, **kw) -> Params:
        return replace(self, **kw)


DEFAULT = Params()

TUTORIAL_STOP = 10.0

#: the CTMS LQR design, Q = diag(5000, 0, 100, 0), R = 1 (the state-space page's figures)
K_DEFAULT = (-70.7107, -37.8345, 105.5298, 20.9238)
NBAR_DEFAULT = -70.7107


def tutorial_segments(stop: float = TUTORIAL_STOP):
    """Piecewise-constant input of the tutorial: [(t0, t1, F), ...]."""
    return ((0.0, PULSE_WIDTH, PULSE_AMPLITUDE), (PULSE_WIDTH, stop, 0.0))


def accelerations(x, xd, theta, thd, F, p: Params = DEFAULT):
    """(xdd, thdd) from the mass-matrix form, closed form."""
    s, c = math.sin(theta), math.cos(theta)
    a11 = p.M + p.m
    a12 = p.m * p.l * c
    a22 = p.I + p.m * p.l**2
    r1 = F - p.b * xd + p.m * p.l * thd**2 * s
    r2 = -p.m * p.g * p.l * s
    det = a11 * a22 - a12 * a12
    return (r1 * a22 - a12 * r2) / det, (a11 * r2 - a12 * r1) / det


def accelerations_solve(x, xd, theta, thd, F, p: Params = DEFAULT):
    """(xdd, thdd) with numpy.linalg.solve (cross-check of the closed form)."""
    s, c = np.sin(theta), np.cos(theta)
    A = np.array([[p.M + p.m, p.m * p.l * c], [p.m * p.l * c, p.I + p.m * p.l**2]])
    r = np.array([F - p.b * xd + p.m * p.l * thd**2 * s, -p.m * p.g * p.l * s])
    return tuple(np.linalg.solve(A, r))


def interaction_forces(theta, thd, xdd, thdd, p: Params = DEFAULT):
    """(N, P): the interaction forces of docs/model.md."""
    s, c = np.sin(theta), np.cos(theta)
    N = p.m * (xdd - p.l * thd**2 * s + p.l * thdd * c)
    P = p.m * (p.l * thd**2 * c + p.l * thdd * s + p.g)
    return N, P


def energy(xd, theta, thd, p: Params = DEFAULT):
    """Total energy E of docs/model.md (conserved for b = 0, F = 0)."""
    xd, theta, thd = map(np.asarray, (xd, theta, thd))
    return (
        0.5 * p.M * xd**2
        + 0.5 * p.m * ((xd + p.l * thd * np.cos(theta)) ** 2 + (p.l * thd * np.sin(theta)) ** 2)
        + 0.5 * p.I * thd**2
        - p.m * p.g * p.l * np.cos(theta)
    )


def momentum(xd, theta, thd, p: Params = DEFAULT):
    """Horizontal momentum p of docs/model.md (conserved for b = 0, F = 0)."""
    xd, theta, thd = map(np.asarray, (xd, theta, thd))
    return (p.M + p.m) * xd + p.m * p.l * thd * np.cos(theta)


def linear_upright(p: Params = DEFAULT):
    """A, B of the linear model about theta = pi (docs/model.md)."""
    q = p.I * (p.M + p.m) + p.M * p.m * p.l**2
    A = np.array(
        [
            [0, 1, 0, 0],
            [0, -(p.I + p.m * p.l**2) * p.b / q, p.m**2 * p.g * p.l**2 / q, 0],
            [0, 0, 0, 1],
            [0, -p.m * p.l * p.b / q, p.m * p.g * p.l * (p.M + p.m) / q, 0],
        ]
    )
    B = np.array([0, (p.I + p.m * p.l**2) / q, 0, p.m * p.l / q])
    return A, B


def linear_hanging(p: Params = DEFAULT):
    """A, B of the linear model about theta = 0: with cos = 1, sin theta ~ theta the mass
    matrix [[M+m, m l], [m l, I+m l^2]] (det q) inverts to [[I+m l^2, -m l], [-m l, M+m]] / q;
    the right-hand side is [F - b xd, -m g l theta]."""
    q = p.I * (p.M + p.m) + p.M * p.m * p.l**2
    A = np.array(
        [
            [0, 1, 0, 0],
            [0, -(p.I + p.m * p.l**2) * p.b / q, p.m**2 * p.g * p.l**2 / q, 0],
            [0, 0, 0, 1],
            [0, p.m * p.l * p.b / q, -p.m * p.g * p.l * (p.M + p.m) / q, 0],
        ]
    )
    B = np.array([0, (p.I + p.m * p.l**2) / q, 0, -p.m * p.l / q])
    return A, B


def hanging_natural_frequency(p: Params) -> float:
    """omega_n of the small swing about theta = 0 for b = 0 (free cart)."""
    return math.sqrt(p.m * p.g * p.l * (p.M + p.m) / (p.I * (p.M + p.m) + p.M * p.m * p.l**2))


def _rhs(F, p):
    """dy/dt with the force F: a number, or a function F(t, y)."""
    force = F if callable(F) else (lambda t, y: F)

    def f(t, y):
        xdd, thdd = accelerations(y[0], y[1], y[2], y[3], force(t, y), p)
        return (y[1], xdd, y[3], thdd)

    return f


def simulate(y0, segments, t_eval, p: Params = DEFAULT, rtol=1e-13, atol=1e-13):
    """Integrate from y0 = (x, xd, theta, thd) over piecewise-constant input.

    segments: sequence of (t0, t1, F), contiguous and increasing.
    t_eval:   sorted sample times inside [segments[0][0], segments[-1][1]].
              A sample exactly on a boundary between two segments takes the
              value at the end of the earlier segment (the state is continuous).
    Returns an array of shape (len(t_eval), 4).
    """
    t_eval = np.asarray(t_eval, dtype=float)
    out = np.empty((t_eval.size, 4))
    done = np.zeros(t_eval.size, dtype=bool)
    y = np.asarray(y0, dtype=float)
    for k, (t0, t1, F) in enumerate(segments):
        if k == 0:
            at0 = t_eval == t0
            out[at0] = y
            done |= at0
        sel = (~done) & (t_eval > t0) & (t_eval <= t1)
        te = t_eval[sel]
        if te.size and te[-1] == t1:
            te_solver = te
        else:
            te_solver = np.append(te, t1)
        sol = solve_ivp(
            _rhs(F, p), (t0, t1), y, method="DOP853", t_eval=te_solver, rtol=rtol, atol=atol
        )
        if sol.status != 0:
            raise RuntimeError(f"reference integration failed: {sol.message}")
        out[sel] = sol.y[:, : te.size].T
        done |= sel
        # continue exactly from the end of this segment
        y = sol.y[:, -1].copy()
    if not done.all():
        raise ValueError("t_eval outside the segments")
    return out


@functools.lru_cache(maxsize=64)
def _cached(y0, segments, t_key, p, rtol, atol):
    t_eval = np.frombuffer(t_key, dtype=float)
    r = simulate(y0, segments, t_eval, p, rtol, atol)
    r.setflags(write=False)
    return r


def simulate_cached(y0, segments, t_eval, p: Params = DEFAULT, rtol=1e-13, atol=1e-13):
    """simulate() memoised on its arguments (read-only result)."""
    t_eval = np.ascontiguousarray(t_eval, dtype=float)
    return _cached(
        tuple(map(float, y0)),
        tuple(tuple(map(float, s)) for s in segments),
        t_eval.tobytes(),
        p,
        rtol,
        atol,
    )


def tutorial(t_eval, rtol=1e-13, atol=1e-13):
    """The tutorial's open-loop experiment from rest, upright (theta = pi)."""
    return simulate_cached(
        (0.0, 0.0, math.pi, 0.0),
        tutorial_segments(float(np.max(t_eval))),
        t_eval,
        DEFAULT,
        rtol,
        atol,
    )


def radau(y0, t_end, p: Params = DEFAULT, F=0.0, t_eval=None):
    """scipy's Radau (implicit, for the stiff settings) at rtol 1e-11: states at t_eval."""
    sol = solve_ivp(
        _rhs(F, p), (0.0, t_end), y0, method="Radau", rtol=1e-11, atol=1e-12, t_eval=t_eval
    )
    if not sol.success:
        raise RuntimeError(f"reference integration failed: {sol.message}")
    return sol.y.T


# ---- the closed loop ---------------------------------------------------------------------


@dataclass(frozen=True)
class Loop:
    """The closed loop's set-up: the plant's parameters, the law's gains and limit, the
    initial angle and the reference step."""

    theta0: float = THETA0
    K: tuple = K_DEFAULT
    Nbar: float = NBAR_DEFAULT
    Fmax: float = 0.0  # 0: no limit
    r_step_time: float = R_STEP_TIME
    r_step: float = R_STEP
    p: Params = DEFAULT

    def law(self, y, r):
        """The state-feedback law on the pendulum's state y = (x, v, theta, omega)."""
        x, v, theta, omega = y
        K = self.K
        F = self.Nbar * r - (K[0] * x + K[1] * v + K[2] * phi_of(theta) + K[3] * omega)
        if self.Fmax > 0:
            F = min(max(F, -self.Fmax), self.Fmax)
        return F

    def r(self, t):
        return self.r_step if t >= self.r_step_time - 1e-12 else 0.0


def zoh(h=1e-3, t_end=10.0, delay=0, first_F=None, rtol=1e-12, atol=1e-12, **setup):
    """The law evaluated on the communication grid and held over each step (zero-order
    hold).  delay=1 evaluates it one step late (F on [t_k, t_k+1] from the state at t_k-1,
    and from t_0 on the first step): the coupling of libcosim, whose controller output is
    read after its doStep, before the new inputs reach it.  first_F gives the force on the
    first step instead of the law (0: no initial output propagation).  setup: the fields of
    Loop.  Integration: scipy's DOP853 (the Fortran code of scipy.integrate.ode).

    Returns the states (n+1, 4) = x, v, theta, omega on the grid k h, and the force of each
    step (n,)."""
    loop = Loop(**setup)
    n = int(round(t_end / h))
    F_now = [0.0]
    solver = ode(_rhs(lambda t, y: F_now[0], loop.p))
    solver.set_integrator("dop853", rtol=rtol, atol=atol, nsteps=100000)
    Y = np.empty((n + 1, 4))
    Fs = np.empty(n)
    Y[0] = (0.0, 0.0, loop.theta0, 0.0)
    for k in range(n):
        j = max(k - delay, 0)
        F = loop.law(Y[j], loop.r(j * h))
        if k == 0 and first_F is not None:
            F = first_F
        F_now[0] = Fs[k] = F
        solver.set_initial_value(Y[k], k * h)
        Y[k + 1] = solver.integrate((k + 1) * h)
        if not solver.successful():
            raise RuntimeError(f"reference integration failed at step {k}")
    return Y, Fs


def continuous(t_eval, rtol=1e-12, atol=1e-12, **setup):
    """States (len(t_eval), 4) of the continuous closed loop F = law(state(t)) (no coupling
    at all); the r step at r_step_time is an integration boundary.  setup: the fields of
    Loop."""
    loop = Loop(**setup)
    t_eval = np.asarray(t_eval, dtype=float)
    out = np.empty((t_eval.size, 4))
    y = np.array([0.0, 0.0, loop.theta0, 0.0])
    segs = [(0.0, loop.r_step_time, 0.0), (loop.r_step_time, float(t_eval[-1]), loop.r_step)]
    for i, (t0, t1, r) in enumerate(segs):
        f = _rhs(lambda t, y, r=r: loop.law(y, r), loop.p)
        sel = (t_eval >= t0) & (t_eval <= t1) if i == 0 else (t_eval > t0) & (t_eval <= t1)
        te = t_eval[sel] if sel.any() and t_eval[sel][-1] == t1 else np.append(t_eval[sel], t1)
        sol = solve_ivp(f, (t0, t1), y, method="DOP853", t_eval=te, rtol=rtol, atol=atol)
        if sol.status != 0:
            raise RuntimeError(sol.message)
        out[sel] = sol.y[:, : sel.sum()].T
        y = sol.y[:, -1].copy()
    return out
