"""Trim and linearisation through the FMU (pendulum_fmu.linearize, `pendulum-fmu linearize`)
and the FMU's fmi2GetDirectionalDerivative.

Expected values are independent of the FMU: the linear-model formulas of model.md
(pendulum_fmu.reference), the figures the tutorial publishes, and central finite
differences of the reference's accelerations().  The misuse of
fmi2GetDirectionalDerivative is among the cases of test_misuse.py.
"""

from __future__ import annotations

import json
import math

import control
import numpy as np
import pytest
from scipy.linalg import expm

from pendulum_fmu import linearize as lin
from pendulum_fmu import reference as R
from pendulum_fmu.reference import STATES
from support import command

TUTORIAL_TF = "Phi(s)/F(s) = 4.5455 s / (s^3 + 0.1818 s^2 - 31.1818 s - 4.4545)"
TUTORIAL_POLES = [-5.6041, -0.1428, 0.0, 5.5651]
NONDEFAULT = {"M": 1.0, "m": 0.3, "l": 0.5, "I": 0.01, "b": 0.2}


def model_md_upright(**params):
    """A, B (a column) about theta = pi exactly as model.md writes them."""
    A, B = R.linear_upright(R.DEFAULT.with_(**params))
    return A, B.reshape(4, 1)


def hanging(**params):
    """A, B (a column) about theta = 0 (R.linear_hanging)."""
    A, B = R.linear_hanging(R.DEFAULT.with_(**params))
    return A, B.reshape(4, 1)


def rel_err(got, want):
    """max |got - want| / max(|want|) elementwise-safe (zeros compared absolutely)."""
    scale = np.maximum(np.abs(want), np.max(np.abs(want)) * 1e-3)
    return float(np.max(np.abs(np.asarray(got) - want) / scale))


@pytest.fixture(scope="module")
def upright(fmu_file, tmp_path_factory):
    return lin.run(fmu_file, tmp_path_factory.mktemp("lin_upright"), plot_png=False, quiet=True)


# ---- the model at the upright equilibrium --------------------------------------------------


def test_upright_trim(upright, figures):
    op, tr = upright["operating_point"], upright["trim"]
    figures("trim upright (default guess) residual", tr["residual_norm"])
    assert tr["converged"] and tr["residual_norm"] < 1e-12
    assert op["theta"] == pytest.approx(math.pi, abs=1e-12)
    assert op["x"] == 0.0 and abs(op["v"]) < 1e-12 and abs(op["omega"]) < 1e-12
    assert abs(op["phi"]) < 1e-12


def test_upright_matches_model_md_and_tutorial(upright, figures):
    A, B, C, D = (np.array(upright[k]) for k in "ABCD")
    Af, Bf = model_md_upright()
    ea, eb = rel_err(A, Af), rel_err(B, Bf)
    figures("upright A max rel error vs model.md", ea)
    figures("upright B max rel error vs model.md", eb)
    assert ea < 1e-9 and eb < 1e-9
    assert np.array_equal(C, [[1, 0, 0, 0], [0, 0, 1, 0]]) and np.array_equal(D, [[0], [0]])
    # the published figures, to 4 decimals
    assert [round(A[1, 1], 4), round(A[1, 2], 4), round(A[3, 1], 4), round(A[3, 2], 4)] == [
        -0.1818,
        2.6727,
        -0.4545,
        31.1818,
    ]
    assert [round(v, 4) for v in B[:, 0]] == [0.0, 1.8182, 0.0, 4.5455]
    poles = sorted(complex(*p).real for p in upright["poles"])
    assert all(abs(complex(*p).imag) < 1e-12 for p in upright["poles"])
    assert np.max(np.abs(np.array(poles) - TUTORIAL_POLES)) < 1e-4
    tf = upright["transfer_functions"]["F->phi"]
    num, den = np.array(tf["num"]), np.array(tf["den"])
    assert num.size == 2 and den.size == 4, "the common factor s was not cancelled"
    assert np.max(np.abs(num - [4.5455, 0.0])) < 1e-4
    assert np.max(np.abs(den - [1.0, 0.1818, -31.1818, -4.4545])) < 1e-4
    assert lin.tf_str(num, den) == TUTORIAL_TF.split(" = ")[1]


def test_nondefault_parameters_match_model_md(fmu_file, tmp_path, figures):
    r = lin.run(fmu_file, tmp_path, params=NONDEFAULT, duration=0.05, plot_png=False, quiet=True)
    assert r["trim"]["residual_norm"] < 1e-12
    for k, v in NONDEFAULT.items():
        assert r["parameters"][k] == v
    Af, Bf = model_md_upright(**NONDEFAULT)
    ea, eb = rel_err(r["A"], Af), rel_err(r["B"], Bf)
    figures("non-default parameters: A, B max rel error vs model.md", max(ea, eb))
    assert ea < 1e-9 and eb < 1e-9


# ---- the directional derivatives themselves ----------------------------------------------------

DERS = ["v", "a", "omega", "alpha"]
KNOWNS = list(STATES) + ["F"]


def _jacobian(sim, unknowns, knowns=KNOWNS):
    vu = [sim.model.vr(n) for n in unknowns]
    vk = [sim.model.vr(n) for n in knowns]
    return np.array([sim.fmu.getDirectionalDerivative(vu, vk, list(e)) for e in np.eye(len(vk))]).T


def _fd_reference(z, p=R.DEFAULT, h=1e-5):
    """Central differences of (v, xdd, omega, thdd) of reference.accelerations with respect
    to (x, v, theta, omega, F)."""

    def f(z):
        xdd, thdd = R.accelerations(*z, p)
        return np.array([z[1], xdd, z[3], thdd])

    J = np.empty((4, 5))
    for j in range(5):
        d = np.zeros(5)
        d[j] = h * max(1.0, abs(z[j]))
        J[:, j] = (f(z + d) - f(z - d)) / (2 * d[j])
    return J


@pytest.mark.parametrize("where", ["initialization mode", "communication point"])
def test_directional_derivatives_match_reference_finite_differences(sim_factory, where, figures):
    """Away from equilibrium, F != 0; non-default parameters in the second case."""
    s = sim_factory()
    if where == "initialization mode":
        p = R.DEFAULT
        z = np.array([0.3, -0.7, 2.0, 1.3, 2.5])
        s.setup()
        s.fmu.enterInitializationMode()
        s.set(**dict(zip(KNOWNS, z)))
    else:
        p = R.DEFAULT.with_(**NONDEFAULT)
        s.set(**NONDEFAULT)
        s.init(x=0.1, theta=2.6, omega=-1.1)
        s.set(F=-4.0)
        for k in range(37):
            s.step(k * 1e-3, 1e-3)
        z = np.array(s.states() + [-4.0])
    J = _jacobian(s, DERS)
    fd = _fd_reference(z, p)
    err = float(np.max(np.abs(J - fd) / np.maximum(np.abs(fd), 1e-3 * np.abs(fd).max())))
    figures(f"dir. derivatives vs FD of reference ({where}) max rel error", err)
    assert err < 1e-6, (J, fd)
    # the trivial rows: der(x) = v, der(theta) = omega (exact)
    assert np.array_equal(J[0], [0, 1, 0, 0, 0]) and np.array_equal(J[2], [0, 0, 0, 1, 0])
    # outputs: dx/d(.) and dphi/d(.) (phi = theta - pi wrapped: d phi / d theta = 1)
    Jy = _jacobian(s, ["x", "phi", "theta", "omega"])
    assert np.array_equal(Jy, np.eye(5)[[0, 2, 2, 3]])
    # a directional derivative is J @ seed for any seed, in one call
    seed = np.array([0.3, -1.2, 0.7, 2.0, -0.4])
    one = s.fmu.getDirectionalDerivative(
        [s.model.vr(n) for n in DERS], [s.model.vr(n) for n in KNOWNS], list(seed)
    )
    assert np.allclose(one, J @ seed, rtol=1e-14, atol=1e-14)
    # knowns in another order, a subset of unknowns
    sub = _jacobian(s, ["alpha", "a"], ["F", "theta"])
    assert np.allclose(sub, J[[3, 1]][:, [4, 2]], rtol=1e-15, atol=0)


# ---- trimming --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "guess", [(0.0, 0.4, 2.5, 1.5), (1.7, -0.6, 3.9, -2.0), (-0.5, 0.0, 2.2, 0.0)]
)
def test_trim_from_poor_guess_finds_upright(fmu_file, guess, figures):
    pt = lin.FmuPoint(fmu_file)
    try:
        z, res, it, hist = lin.trim(pt, guess)
    finally:
        pt.close()
    figures(f"trim upright from {guess}: iterations, residual", f"{it}, {res:.2e}")
    assert res < 1e-12
    assert z[0] == guess[0], "x must be held at its requested value"
    assert abs(z[2] - math.pi) < 1e-12
    assert abs(z[1]) < 1e-12 and abs(z[3]) < 1e-12
    assert it <= 20


def test_trim_hanging_and_its_stable_linearisation(fmu_file, tmp_path, figures):
    r = lin.run(
        fmu_file,
        tmp_path,
        op="hanging",
        guess=(0.3, 0.5, 0.7, -1.0),
        duration=0.05,
        plot_png=False,
        quiet=True,
    )
    op = r["operating_point"]
    figures(
        "trim hanging from (0.3, 0.5, 0.7, -1): iterations, residual",
        f"{r['trim']['iterations']}, {r['trim']['residual_norm']:.2e}",
    )
    assert r["trim"]["residual_norm"] < 1e-12
    assert abs(op["theta"]) < 1e-12 and abs(op["v"]) < 1e-12 and abs(op["omega"]) < 1e-12
    assert op["x"] == 0.3
    Af, Bf = hanging()
    assert rel_err(r["A"], Af) < 1e-9 and rel_err(r["B"], Bf) < 1e-9
    poles = np.array([complex(*p) for p in r["poles"]])
    assert np.all(poles.real <= 1e-12), poles  # stable (0: the free cart position)
    osc = poles[np.abs(poles.imag) > 1e-6]
    assert osc.size == 2, poles  # the pendulum's swing
    wn = R.hanging_natural_frequency(R.DEFAULT)
    assert abs(abs(osc[0]) - wn) < 0.05 * wn  # ~omega_n, slightly damped via the cart
    assert np.all(osc.real < 0)


def test_trim_with_constant_force_reports_no_equilibrium(fmu_file):
    """A constant F != 0 has no equilibrium (the cart accelerates): not converged."""
    pt = lin.FmuPoint(fmu_file)
    try:
        z, res, it, _ = lin.trim(pt, lin.GUESSES["upright"], F0=1.0)
    finally:
        pt.close()
    assert res > 1e-3


# ---- impulse responses ---------------------------------------------------------------------

#: Nonlinear FMU (1 ms pulse of 1 N = 1e-3 N s) vs the linear model's ideal impulse
#: response: the pulse acts on average 0.5 ms late, so the unstable mode (5.57 1/s)
#: of the pulse response is smaller by ~5.57 * 0.5e-3 = 0.28 %; the nonlinear terms
#: add at most O(phi^2) ~ 4e-5 relative (phi <= 6.5e-3 rad).  Measured 0.28 % (phi),
#: 0.18 % (x); bound 1 % of the peak (a 2 % bound would also pass a B off by 1.5 %).
#: Against the linear response to the same 1 ms pulse (exact, from the matrix
#: exponential) only the nonlinearity and the FMU's integration error remain:
#: measured ~4e-6 relative, bound 1e-4.
IMPULSE_BOUND, PULSE_BOUND = 1e-2, 1e-4


def test_impulse_response_nonlinear_vs_linear(fmu_file, upright, figures):
    A, B, C, D = (np.array(upright[k]) for k in "ABCD")
    J, T = 1e-3, 0.5
    t, nl, lin_imp, agree = lin.impulse_comparison(
        fmu_file, STATES, [0.0, 0.0, math.pi, 0.0], 0.0, {}, J, T, A, B, C, D
    )
    assert t.size == 501 and t[-1] == pytest.approx(T)
    for n in ("x", "phi"):
        figures(
            f"impulse 1e-3 N s: max |{n}_nl - {n}_lin| / max |{n}_lin| (ideal impulse)",
            agree[f"max_rel_diff_{n}"],
        )
    assert agree["max_rel_diff_phi"] < IMPULSE_BOUND and agree["max_rel_diff_x"] < IMPULSE_BOUND
    # the same from the independent formulas (model.md), ideal impulse: y = C e^{At} B J
    Af, Bf = model_md_upright()
    y_imp = np.array([C @ expm(Af * tk) @ Bf[:, 0] * J for tk in t])
    assert np.max(np.abs(y_imp - lin_imp)) < 1e-9 * np.max(np.abs(y_imp))
    # the linear response to the 1 ms pulse itself: [[A, B], [0, 0]] exponential
    w, amp = 1e-3, J / 1e-3
    aug = np.block([[Af, Bf], [np.zeros((1, 5))]])  # expm(aug t)[:4, 4] = int_0^t e^{As} B ds

    def x_on(tk):  # the state during the pulse
        return expm(aug * tk)[:4, 4] * amp

    y_pulse = np.array([C @ (x_on(tk) if tk <= w else expm(Af * (tk - w)) @ x_on(w)) for tk in t])
    peak = np.max(np.abs(y_pulse), axis=0)
    rel = np.max(np.abs(nl - y_pulse), axis=0) / peak
    figures(
        "impulse 1e-3 N s: nonlinear vs linear 1 ms pulse (x, phi) rel",
        f"{rel[0]:.2e}, {rel[1]:.2e}",
    )
    assert np.all(rel < PULSE_BOUND)
    # the comparison discriminates: a 10 % larger B would be far outside the bound
    assert np.max(np.abs(nl - 1.1 * y_pulse)[:, 1]) / peak[1] > 5 * PULSE_BOUND


# ---- files and the command line -------------------------------------------------------------


@pytest.fixture(scope="module")
def cli_run(fmu_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("lin_cli")
    r = command("linearize", "--fmu", fmu_file, "--out", out, timeout=120)
    return r, out


def test_cli_end_to_end(cli_run):
    r, out = cli_run
    assert r.returncode == 0, r.stdout + r.stderr
    assert TUTORIAL_TF in r.stdout
    assert "poles: -5.6041, -0.1428, " in r.stdout and ", 5.5651" in r.stdout
    for f in ("linear_model.txt", "linear_model.json", "linear_model.npz", "impulse_response.png"):
        assert (out / f).is_file() and (out / f).stat().st_size > 0, f
    text = (out / "linear_model.txt").read_text()
    assert TUTORIAL_TF in text and "residual" in text and "A =" in text
    png = (out / "impulse_response.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    import matplotlib.image

    img = matplotlib.image.imread(out / "impulse_response.png")
    assert img.shape[0] > 300 and img.shape[1] > 400 and img.std() > 0.01


def test_files_load_into_python_control(cli_run, upright):
    _, out = cli_run
    want = np.sort_complex(np.array([complex(*p) for p in upright["poles"]]))
    j = json.loads((out / "linear_model.json").read_text())
    for key in (
        "A",
        "B",
        "C",
        "D",
        "state_names",
        "input_names",
        "output_names",
        "operating_point",
        "parameters",
    ):
        assert key in j, key
    assert j["state_names"] == list(STATES) and j["input_names"] == ["F"]
    assert j["output_names"] == ["x", "phi"]
    assert j["parameters"]["M"] == 0.5 and j["operating_point"]["theta"] == pytest.approx(math.pi)
    z = np.load(out / "linear_model.npz")
    for sys_ in (
        control.ss(j["A"], j["B"], j["C"], j["D"]),
        control.ss(z["A"], z["B"], z["C"], z["D"]),
    ):
        assert sys_.nstates == 4 and sys_.ninputs == 1 and sys_.noutputs == 2
        got = np.sort_complex(np.asarray(control.poles(sys_)))
        assert np.allclose(got, want, atol=1e-12)
    assert list(z["state_names"]) == list(STATES)


def test_cli_hanging_with_parameters_and_bad_parameter(fmu_file, tmp_path):
    r = command(
        "linearize",
        *("--fmu", fmu_file, "--out", tmp_path, "--operating-point", "hanging"),
        *"--param M=1 --param b=0.2 --duration 0.1 --impulse 2e-3".split(),
        timeout=120,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    j = json.loads((tmp_path / "linear_model.json").read_text())
    Af, Bf = hanging(M=1.0, b=0.2)
    assert rel_err(j["A"], Af) < 1e-9 and rel_err(j["B"], Bf) < 1e-9
    assert j["impulse"]["area"] == 2e-3 and j["impulse"]["duration"] == 0.1
    bad = command("linearize", "--fmu", fmu_file, "--out", tmp_path, "--param", "N=1", timeout=120)
    assert bad.returncode != 0 and "not a parameter" in (bad.stdout + bad.stderr)
