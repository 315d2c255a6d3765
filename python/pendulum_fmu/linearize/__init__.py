"""Trim and linearise the InvertedPendulum FMU (the last step of the CTMS tutorial
"Inverted Pendulum: Simulink Modeling"), entirely through the FMU.

1. Trim: find an equilibrium from the starting guess (the one damped
   Gauss-Newton reaches, not always the nearest: from theta = 1.5 it reaches
   -pi, though 0 is nearer), i.e. the states at which all state derivatives
   vanish (der(x) = v = 0, a = 0, der(theta) = omega = 0, alpha = 0) with the
   cart position x held at its requested value (the equilibria form a family in
   x) and the force held at F0.  Damped Gauss-Newton: the residual
   r = (v, a, omega, alpha) is read from the FMU with fmi2GetReal, its Jacobian
   wrt (v, theta, omega) with fmi2GetDirectionalDerivative.  The FMU is a Co-Simulation instance in
   initialization mode (states and F are set there, derivatives read back).
2. Linearise at the trimmed point with fmi2GetDirectionalDerivative (unit seeds):
   A = d(v, a, omega, alpha)/d(x, v, theta, omega), B = d(...)/dF, and for the
   outputs y = (x, phi) C = dy/d(x, v, theta, omega), D = dy/dF.  The linear
   state is the deviation from the operating point (about upright:
   [x, xd, phi, phid] of the tutorial).  Poles, and the transfer functions after
   cancelling common pole/zero pairs (minimal realisation; F -> phi reads as the
   tutorial's 4.5455 s / (s^3 + 0.1818 s^2 - 31.1818 s - 4.4545)).
3. Compare impulse responses: the nonlinear FMU (fmpy Co-Simulation, 1 ms
   steps) driven by a pulse of area J (J / 1 ms for 1 ms, on top of F0) from
   the operating point, against the linear model's impulse response times J.

Writes into --out: linear_model.txt (A, B, C, D, operating point, trim residual,
poles, transfer functions), linear_model.json (keys A, B, C, D as nested lists,
state_names, input_names, output_names, operating_point, parameters, ...),
linear_model.npz (same arrays; control.ss(A, B, C, D) loads it) and
impulse_response.png.  Prints the trim result, the poles and F -> phi.
Exit status 0, or 1 when the trim found no equilibrium (residual > 1e-12); a refused
argument (a parameter of the wrong type or out of its declared bounds, one the FMU refuses,
--guess not 4 finite numbers, ...): one line on stderr, exit 2.

Modules: compute (FmuPoint, trim, linearize, transfer_functions, impulse_comparison), report
(the text, JSON and NPZ files), figure (impulse_response.png), cli (the command); `run` here
is the whole tool from Python.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pendulum_fmu import paths
from pendulum_fmu.angles import wrap
from pendulum_fmu.linearize.compute import (
    GUESSES,
    INPUT,
    OUTPUTS,
    PULSE_WIDTH,
    FmuPoint,
    impulse_comparison,
    linearize,
    transfer_functions,
    trim,
)
from pendulum_fmu.linearize.report import compact_json, poly_str, report, tf_str, write

__all__ = [
    "GUESSES",
    "INPUT",
    "OUTPUTS",
    "PULSE_WIDTH",
    "FmuPoint",
    "compact_json",
    "equilibrium_name",
    "impulse_comparison",
    "linearize",
    "poly_str",
    "report",
    "run",
    "study",
    "tf_str",
    "transfer_functions",
    "trim",
]


def equilibrium_name(phi: float, converged: bool) -> str:
    """upright (phi = 0) or hanging (phi = +-pi) for the point the trim reached, whatever
    --operating-point asked (a --guess may lead elsewhere); "trimmed" for any other."""
    d = abs(float(wrap(phi)))
    if converged and d < 1e-6:
        return "upright"
    if converged and abs(d - np.pi) < 1e-6:
        return "hanging"
    return "trimmed"


def study(fmu, op="upright", F0=0.0, guess=None, params=None, J=1e-3, duration=0.5):
    """Trim, linearise, compare impulse responses: (result dict, poles, transfer functions,
    (t, nonlinear, linear, agreement) of the comparison).  Writes nothing."""
    params = params or {}
    pt = FmuPoint(fmu, params)
    try:
        g = GUESSES[op] if guess is None else tuple(guess)
        states, resid, iters, hist = trim(pt, g, F0)
        A, B, C, D = linearize(pt, states, F0)
        phi_op = float(pt.get(["phi"])[0])
        all_params = pt.parameters()
        names = list(pt.state_names)
    finally:
        pt.close()
    poles = np.linalg.eigvals(A)
    poles = poles[np.lexsort((poles.imag, poles.real))]
    tfs = transfer_functions(A, B, C, D)
    result = {
        "fmu": str(fmu),
        "A": A.tolist(),
        "B": B.tolist(),
        "C": C.tolist(),
        "D": D.tolist(),
        "state_names": names,
        "input_names": [INPUT],
        "output_names": list(OUTPUTS),
        "operating_point": {
            "name": equilibrium_name(phi_op, resid <= 1e-12),
            "requested": op,
            **dict(zip(names, map(float, states))),
            INPUT: F0,
            "phi": phi_op,
        },
        "parameters": all_params,
        "trim": {
            "guess": list(map(float, g)),
            "iterations": iters,
            "residual_norm": resid,
            "history": hist,
            "converged": resid <= 1e-12,
        },
        "poles": [[float(p.real), float(p.imag)] for p in poles],
        "transfer_functions": {
            f"{INPUT}->{n}": {"num": tfs[n][0].tolist(), "den": tfs[n][1].tolist()} for n in OUTPUTS
        },
    }
    comparison = impulse_comparison(fmu, names, states, F0, all_params, J, duration, A, B, C, D)
    result["impulse"] = {"area": J, "duration": duration, **comparison[3]}
    return result, poles, tfs, comparison


def run(
    fmu,
    out,
    op="upright",
    F0=0.0,
    guess=None,
    params=None,
    J=1e-3,
    duration=0.5,
    plot_png=True,
    quiet=False,
):
    """The whole tool: study(), its files into out (each whole or not there) and, unless
    quiet, the report on stdout; returns the result dict (also written as JSON)."""
    from pendulum_fmu.linearize.figure import plot

    result, poles, tfs, (t, nl, lin, agree) = study(fmu, op, F0, guess, params, J, duration)
    out = Path(out)
    text = write(out, result, poles, tfs)
    found = result["operating_point"]["name"]
    if plot_png:
        with paths.replacing(out / "impulse_response.png") as tmp:
            plot(tmp, t, nl, lin, J, found, agree)
    if not quiet:
        if found != op:
            print(
                f"note: the trim reached the {found} point (theta = "
                f"{result['operating_point']['theta']:.6g} rad), not the {op} one that "
                "--operating-point names: the report and the figure say which"
            )
        print(text, end="")
        print(
            f"wrote {out / 'linear_model.txt'}, linear_model.json, linear_model.npz"
            + (", impulse_response.png" if plot_png else "")
        )
    return result
