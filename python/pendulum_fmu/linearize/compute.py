"""Trim and linearisation through the FMU, and the impulse-response comparison (no
files, no plotting, no command line); see pendulum_fmu.linearize."""

from __future__ import annotations

import math

import numpy as np

from pendulum_fmu.angles import phi_of, wrap
from pendulum_fmu.argtypes import UsageError
from pendulum_fmu.experiments import pulse_input
from pendulum_fmu.fmu import Model

OUTPUTS = ("x", "phi")
INPUT = "F"
GUESSES = {"upright": (0.0, 0.0, math.pi, 0.0), "hanging": (0.0, 0.0, 0.0, 0.0)}
PULSE_WIDTH = 1e-3  # s, also the communication step of the nonlinear run
TRIM_TOL = 1e-13


class FmuPoint:
    """A Co-Simulation instance held in initialization mode: set states and F, read
    derivatives and directional derivatives there.  The states and their derivatives are
    those of the model description's <Derivatives>."""

    def __init__(self, fmu_path, params=None):
        self.model = Model(fmu_path)
        md = self.model.md
        try:
            if not md.derivatives:
                raise UsageError("--fmu", fmu_path, "an FMU whose ModelStructure lists Derivatives")
            if not (md.coSimulation and md.coSimulation.providesDirectionalDerivative):
                raise UsageError("--fmu", fmu_path, "an FMU that provides directional derivatives")
            parameters = self.model.names("parameter")
            bad = [n for n in (params or {}) if n not in parameters]
            if bad:
                raise UsageError(
                    "--param",
                    bad[0],
                    f"a parameter of the FMU ({', '.join(parameters)}); "
                    f"{bad[0]} is not a parameter",
                )
            self.der_names = self.model.derivative_names
            self.state_names = self.model.state_names
            self.inst = self.model.instance(name="linearize")
        except BaseException:
            self.model.cleanup()
            raise
        try:
            self.inst.set(**(params or {}))
            self.inst.setup(tolerance=None, start=0.0)
            self.inst.enter_init()
        except Exception:
            self.close()
            raise

    def get(self, names):
        return np.array(self.inst.get(*names))

    def set_point(self, states, F):
        self.inst.set(**dict(zip(self.state_names, states, strict=True)), **{INPUT: F})

    def jacobian(self, unknowns, knowns):
        return self.inst.jacobian(unknowns, knowns)

    def parameters(self):
        names = [n for n in self.model.names("parameter") if self.model.type(n) == "Real"]
        return dict(zip(names, map(float, self.get(names)), strict=True))

    def close(self):
        self.inst.close(terminate=False)
        self.model.cleanup()


def trim(pt: FmuPoint, guess, F0=0.0, max_iter=50, tol=TRIM_TOL):
    """Damped Gauss-Newton on r(z) = derivatives, z = (v, theta, omega); x fixed.
    Returns (states, residual norm, iterations, history of residual norms)."""
    z = np.array(guess, dtype=float)
    free = [1, 2, 3]

    def residual(zz):
        pt.set_point(zz, F0)
        return pt.get(pt.der_names)

    r = residual(z)
    hist = [float(np.linalg.norm(r))]
    it = 0
    while hist[-1] > tol and it < max_iter:
        J = pt.jacobian(pt.der_names, pt.state_names)[:, free]
        dz = np.linalg.lstsq(J, -r, rcond=None)[0]
        lam = 1.0
        while True:  # backtracking: accept the first step that reduces ||r||
            zn = z.copy()
            zn[free] += lam * dz
            rn = residual(zn)
            if np.linalg.norm(rn) < hist[-1] or lam < 1e-6:
                break
            lam /= 2
        it += 1
        if np.linalg.norm(rn) >= hist[-1]:  # stagnation at the rounding floor
            break
        z, r = zn, rn
        hist.append(float(np.linalg.norm(r)))
        if np.linalg.norm(lam * dz) <= 1e-15 * (1 + np.linalg.norm(z)):
            break
    pt.set_point(z, F0)
    return z, hist[-1], it, hist


def linearize(pt: FmuPoint, states, F0):
    """(A, B, C, D) at the point, from the FMU's directional derivatives."""
    pt.set_point(states, F0)
    A = pt.jacobian(pt.der_names, pt.state_names)
    B = pt.jacobian(pt.der_names, [INPUT])
    C = pt.jacobian(list(OUTPUTS), pt.state_names)
    D = pt.jacobian(list(OUTPUTS), [INPUT])
    return A, B, C, D


def transfer_functions(A, B, C, D, tol=1e-10):
    """{output: (num, den)} of F -> output after pole/zero cancellation, monic den."""
    import control

    tf = control.ss2tf(control.ss(A, B, C, D))
    out = {}
    for i, name in enumerate(OUTPUTS):
        g = control.minreal(tf[i, 0], tol=1e-7, verbose=False)
        num, den = (np.asarray(p, dtype=float).ravel() for p in (g.num[0][0], g.den[0][0]))
        scale = np.max(np.abs(np.concatenate([num, den])))
        num = np.where(np.abs(num) < tol * scale, 0.0, num)
        den = np.where(np.abs(den) < tol * scale, 0.0, den)
        num, den = np.trim_zeros(num, "f"), np.trim_zeros(den, "f")
        num, den = num / den[0], den / den[0]
        out[name] = (num if num.size else np.zeros(1), den)
    return out


def impulse_comparison(fmu_path, names, states, F0, params, J, duration, A, B, C, D):
    """Nonlinear FMU (fmpy CS, 1 ms steps, pulse J/1ms on [0, 1 ms)) vs J * linear impulse
    response.  Returns t, nonlinear deviations (x, phi), linear (x, phi), agreement."""
    import control
    import fmpy

    sig = pulse_input(duration, J / PULSE_WIDTH, PULSE_WIDTH, base=F0, name=INPUT)
    start = dict(params) | dict(zip(names, map(float, states)))
    res = fmpy.simulate_fmu(
        str(fmu_path),
        fmi_type="CoSimulation",
        start_time=0.0,
        stop_time=duration,
        output_interval=PULSE_WIDTH,
        input=sig,
        start_values=start,
        output=list(OUTPUTS),
    )
    t = res["time"]
    x0, phi0 = states[0], phi_of(states[2])
    nl = np.column_stack([res["x"] - x0, wrap(res["phi"] - phi0)])
    lin = J * control.impulse_response(control.ss(A, B, C, D), T=t, input=0).outputs[:, 0, :].T
    peak = np.max(np.abs(lin), axis=0)
    rel = np.max(np.abs(nl - lin), axis=0) / np.where(peak > 0, peak, 1.0)
    return t, nl, lin, {f"max_rel_diff_{n}": float(e) for n, e in zip(OUTPUTS, rel)}
