"""The linear model as text (linear_model.txt), JSON and NPZ."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from pendulum_fmu import paths
from pendulum_fmu.linearize.compute import INPUT, OUTPUTS


def poly_str(c, var="s"):
    """'s^3 + 0.1818 s^2 - 31.1818 s - 4.4545' (4 decimals, unit coefficients omitted)."""
    n, terms = len(c) - 1, []
    for k, a in enumerate(c):
        if a == 0:
            continue
        p = n - k
        mono = "" if p == 0 else (var if p == 1 else f"{var}^{p}")
        mag = f"{abs(a):.4f}"
        coef = "" if (mono and mag == "1.0000") else mag
        terms.append((" - " if a < 0 else " + ") + " ".join(filter(None, (coef, mono))))
    s = "".join(terms)
    return "0" if not s else (s[3:] if s.startswith(" + ") else "-" + s[3:])


def tf_str(num, den):
    n = poly_str(num)
    return (f"({n})" if np.count_nonzero(num) > 1 else n) + f" / ({poly_str(den)})"


def compact_json(obj):
    """JSON with indentation, but every innermost list (a matrix row) on one line."""
    text = json.dumps(obj, indent=2)
    return (
        re.sub(r"\[\s*([^\[\]{}]*?)\s*\]", lambda m: "[" + " ".join(m.group(1).split()) + "]", text)
        + "\n"
    )


def _matrix(M) -> str:
    return "\n".join(
        "    [" + "  ".join(f"{v:12.6f}" for v in row) + " ]" for row in np.atleast_2d(M)
    )


def report(r, poles, tfs):
    mat = _matrix
    op = r["operating_point"]
    tr = r["trim"]
    lines = [
        f"Linear model of {Path(r['fmu']).name} about the {op['name']} equilibrium",
        "operating point: "
        + ", ".join(f"{n} = {op[n]:.12g}" for n in r["state_names"])
        + f", F = {op['F']:g}, phi = {op['phi']:.12g}",
        f"trim: {tr['iterations']} Gauss-Newton iterations, residual "
        f"||(v, a, omega, alpha)|| = {tr['residual_norm']:.3e} (from guess {tr['guess']})",
    ]
    if not tr["converged"]:
        lines.append("WARNING: no equilibrium found (residual > 1e-12)")
    lines += [
        "parameters: " + ", ".join(f"{k} = {v:g}" for k, v in r["parameters"].items()),
        "states "
        + str(r["state_names"])
        + " (deviations), input ['F'], outputs "
        + str(r["output_names"]),
        "A =",
        mat(r["A"]),
        "B =",
        mat(r["B"]),
        "C =",
        mat(r["C"]),
        "D =",
        mat(r["D"]),
        "poles: "
        + ", ".join(f"{p.real:.4f}" + (f"{p.imag:+.4f}j" if p.imag else "") for p in poles),
    ]
    for n in OUTPUTS:
        lines.append(f"{n.capitalize()}(s)/F(s) = {tf_str(*tfs[n])}")
    if "impulse" in r:
        im = r["impulse"]
        lines.append(
            f"impulse {im['area']:g} N s over {im['duration']:g} s: max |nonlinear - linear| = "
            + ", ".join(f"{100 * im['max_rel_diff_' + n]:.3f} % ({n})" for n in OUTPUTS)
            + " of the linear peak"
        )
    return "\n".join(lines) + "\n"


def write(out, result, poles, tfs) -> str:
    """linear_model.json, .npz and .txt into the folder out (each whole or not there);
    returns the text."""
    out = Path(out)
    with paths.replacing(out / "linear_model.json") as tmp:
        tmp.write_text(compact_json(result))
    with paths.replacing(out / "linear_model.npz") as tmp:
        with open(tmp, "wb") as f:
            np.savez(
                f,
                A=result["A"],
                B=result["B"],
                C=result["C"],
                D=result["D"],
                state_names=result["state_names"],
                input_names=[INPUT],
                output_names=list(OUTPUTS),
                operating_point=[result["operating_point"][n] for n in result["state_names"]],
                F0=result["operating_point"][INPUT],
                parameter_names=list(result["parameters"]),
                parameter_values=list(result["parameters"].values()),
            )
    text = report(result, poles, tfs)
    with paths.replacing(out / "linear_model.txt") as tmp:
        tmp.write_text(text)
    return text
