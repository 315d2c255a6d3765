"""The closed loop InvertedPendulum.fmu + StateFeedback.fmu (LQR) under several masters.

Experiment (pendulum_fmu.closed_loop): theta(0) = pi + 0.1, r: 0 -> 0.2 m at t = 1 s, 1 ms
communication steps, 10 s.

Settling criterion: after t = 4 s (3 s after the step) |x - 0.2| < 2 % of 0.2 and
|phi| < 0.01 rad; the pendulum never leaves |phi| < 0.2 rad (it is caught).

Couplings, and the reference each master must match (pendulum_fmu.reference: the nonlinear
equations with the control law, scipy DOP853 1e-12):
* own master (pendulum_fmu.master), Jacobi with the controller's direct feedthrough resolved
  at each communication point (and Gauss-Seidel, identical for a stateless controller):
  F on [t_k, t_k+1] = law(y(t_k)), the zero-order-hold (ZOH) reference.
* fmpy container FMU: the same ZOH, except that the outer input r reaches the pendulum one
  step late (r set at 1 s; F is copied to the pendulum after the step [1, 1.001]):
  ZOH reference with the step at 1.001 s.
* libcosim: outputs read after each doStep, inputs applied at the next one, so F on
  [t_k, t_k+1] = law(y(t_k-1)) (and law(y0) on the first step, from its initialization):
  the ZOH reference with a one-step delay.
These differences are O(h): up to ~7e-4 m in x and ~1.6e-3 rad in phi between masters at
1 ms, while like-with-like pairs agree to rounding (~1e-14) and each master matches its
reference to < 1e-8 (the FMU integrates at its default tolerance 1e-9).
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import fmi2LastSuccessfulTime
from fmpy.validation import validate_fmu
from scipy.optimize import brentq

from pendulum_fmu import closed_loop as CL
from pendulum_fmu import linearize as lin
from pendulum_fmu import paths
from pendulum_fmu import reference as R
from pendulum_fmu.angles import phi_of
from pendulum_fmu.experiments import R_STEP, grid
from pendulum_fmu.fmu import DISCARD, Instance, Model
from support import result, run_isolated

H_COMM = 1e-3
T_END = 10.0
EXACT = 1e-8  # a master against the reference of its own coupling
LIKE = 1e-12  # two masters with the same coupling


def _need_fmus():
    problem = paths.missing(paths.pendulum_fmu(), paths.controller_fmu(), paths.ssp_file())
    if problem:
        pytest.fail(problem, pytrace=False)


# ---- LQR design ---------------------------------------------------------------------------------

Q = np.diag([5000.0, 0.0, 100.0, 0.0])
R_WEIGHT = np.array([[1.0]])


def _design(A, B):
    K, _, _ = control.lqr(A, B.reshape(4, 1), Q, R_WEIGHT)
    Cx = np.array([[1.0, 0.0, 0.0, 0.0]])
    # CTMS (state-space page): u = -K x + Nbar r, Nbar = -1 / (C (A - B K)^-1 B)  (C picks x)
    Nbar = -1.0 / (Cx @ np.linalg.inv(A - B.reshape(4, 1) @ K) @ B.reshape(4, 1))
    return np.asarray(K).ravel(), float(Nbar[0, 0])


def _controller_defaults():
    md = read_model_description(str(paths.controller_fmu()))
    v = {
        sv.name: float(sv.start)
        for sv in md.modelVariables
        if sv.name in ("K1", "K2", "K3", "K4", "Nbar")
    }
    return np.array([v["K1"], v["K2"], v["K3"], v["K4"]]), v["Nbar"]


def test_lqr_gains_equal_the_controller_defaults(figures):
    _need_fmus()
    K_fmu, Nbar_fmu = _controller_defaults()
    # (a) the tutorial's linear model (model.md formulas)
    A, B = R.linear_upright()
    K, Nbar = _design(A, B)
    # (b) the pendulum FMU's own linearisation at upright (directional derivatives)
    pt = lin.FmuPoint(paths.pendulum_fmu())
    try:
        A2, B2, _, _ = lin.linearize(pt, (0.0, 0.0, math.pi, 0.0), 0.0)
    finally:
        pt.close()
    K2, Nbar2 = _design(A2, B2.ravel())
    figures("LQR K (model.md A, B)", np.array2string(K, precision=4))
    figures("LQR Nbar", Nbar, "{:.4f}")
    assert np.round(K, 4).tolist() == K_fmu.tolist()
    assert np.round(K2, 4).tolist() == K_fmu.tolist()
    assert round(Nbar, 4) == Nbar_fmu == -70.7107
    assert round(Nbar2, 4) == Nbar_fmu
    # for r in x the reference gain is minus the x gain: Nbar = K1 (x tracks r with no offset)
    assert Nbar == pytest.approx(K[0], rel=1e-9)
    # closed-loop poles stable
    assert np.all(np.linalg.eigvals(A - B.reshape(4, 1) @ K.reshape(1, 4)).real < 0)


# ---- the runs (module-scoped: each runs once) ----------------------------------------------


@pytest.fixture(scope="module")
def runs():
    _need_fmus()
    exp = CL.Experiment(h=H_COMM, t_end=T_END)
    return {
        "own": CL.run_own(exp),
        "own gauss-seidel": CL.run_own(exp, coupling="gauss-seidel"),
        "own derivatives": CL.run_own(exp, derivatives=True),
        "own gauss-seidel derivatives": CL.run_own(exp, derivatives=True, coupling="gauss-seidel"),
        "libcosim": CL.run_libcosim(exp),
        "ssp": CL.run_ssp(exp),
        "container": CL.run_container(exp),
        # like-with-like twins of libcosim and of the container, on our own master
        "own lagged": CL.run_own(exp, lagged=True),
        "own r late": CL.run_own(exp, r_step_time=1.0 + H_COMM),
    }


@pytest.fixture(scope="module")
def refs():
    t = np.arange(int(round(T_END / H_COMM)) + 1) * H_COMM
    return {
        "zoh": R.zoh(H_COMM, T_END)[0],
        "zoh delayed": R.zoh(H_COMM, T_END, delay=1)[0],
        "zoh r late": R.zoh(H_COMM, T_END, r_step_time=1.0 + H_COMM)[0],
        "continuous": R.continuous(t),
    }


def _err(res, Y):
    """max |dx|, max |dphi| of a run against reference states on the same grid."""
    assert res.t.size == Y.shape[0]
    return float(np.abs(res.x - Y[:, 0]).max()), float(np.abs(res.phi - phi_of(Y[:, 2])).max())


def _diff(a, b):
    assert a.t.size == b.t.size and np.allclose(a.t, b.t, atol=1e-9)
    return float(np.abs(a.x - b.x).max()), float(np.abs(a.phi - b.phi).max())


@pytest.mark.parametrize(
    "master", ["own", "own gauss-seidel", "own derivatives", "libcosim", "ssp", "container"]
)
def test_pendulum_caught_and_cart_settles(runs, master, figures):
    res = runs[master]
    assert res.status == "ok", res.message
    assert res.t[-1] == pytest.approx(T_END)
    s = CL.settling(res)
    figures(
        f"closed loop [{master}]: 2% settling time after the step [s]", s["settling_time"], "{:.3f}"
    )
    late = res.t >= 4.0
    assert np.abs(res.phi).max() < 0.2  # caught, never falls
    assert np.abs(res.x[late] - R_STEP).max() < 0.02 * R_STEP
    assert np.abs(res.phi[late]).max() < 0.01
    assert s["settling_time"] < 3.0
    assert abs(res.x[-1] - R_STEP) < 1e-6 and abs(res.phi[-1]) < 1e-6
    before = res.t < 1.0  # r = 0 until 1 s: catching the pendulum moves the cart
    assert np.abs(res.x[before]).max() < 0.1  # (by ~8 cm), then it returns
    assert abs(res.x[np.searchsorted(res.t, 1.0 - 1e-9)]) < 0.005


@pytest.mark.parametrize(
    "master, ref",
    [
        ("own", "zoh"),
        ("own gauss-seidel", "zoh"),
        ("container", "zoh r late"),
        ("own r late", "zoh r late"),
        ("libcosim", "zoh delayed"),
        ("own lagged", "zoh delayed"),
    ],
)
def test_master_matches_the_reference_of_its_coupling(runs, refs, master, ref, figures):
    ex, ep = _err(runs[master], refs[ref])
    figures(f"[{master}] vs {ref} reference: max |dx| [m], max |dphi| [rad]", f"{ex:.2e}, {ep:.2e}")
    assert ex < EXACT and ep < EXACT


@pytest.mark.parametrize(
    "a, b",
    [
        ("own", "own gauss-seidel"),
        ("libcosim", "own lagged"),
        ("own derivatives", "own gauss-seidel derivatives"),
        ("container", "own r late"),
        ("ssp", "libcosim"),
    ],
)
def test_like_couplings_agree_to_rounding(runs, a, b, figures):
    dx, dp = _diff(runs[a], runs[b])
    figures(f"[{a}] vs [{b}]: max |dx|, max |dphi|", f"{dx:.1e}, {dp:.1e}")
    assert dx < LIKE and dp < LIKE


@pytest.mark.parametrize(
    "a, b, why",
    [
        ("own", "libcosim", "libcosim's one-step delay of F"),
        ("own", "container", "the container's one-step delay of r"),
        ("libcosim", "container", "both"),
    ],
)
def test_different_couplings_differ_by_O_h(runs, a, b, why, figures):
    """The masters disagree by what their coupling explains: a one-step (1 ms) shift of F or
    of r changes x by ~7e-4 m and phi by ~1.5e-3 rad (both shifts: 1.2e-3, 1.9e-3); the
    difference is real (> 1e-5) and O(h) (< 2e-3 m, < 3e-3 rad)."""
    dx, dp = _diff(runs[a], runs[b])
    figures(f"[{a}] vs [{b}] ({why}): max |dx| [m], max |dphi| [rad]", f"{dx:.2e}, {dp:.2e}")
    assert 1e-5 < dx < 2e-3 and 1e-5 < dp < 3e-3


def test_derivatives_bring_the_own_master_closer_to_the_continuous_loop(runs, refs, figures):
    """Extrapolating F over the step with the exchanged derivatives (orders 1 and 2, in
    dependency order): the coupled run follows the continuous (no ZOH) closed loop to ~1e-8
    at 1 ms (the error is O(h^3), see `pendulum-fmu bench coupling`), the ZOH run to ~6e-4."""
    e_zoh = _err(runs["own"], refs["continuous"])
    e_der = _err(runs["own derivatives"], refs["continuous"])
    figures(
        "own master vs continuous loop, ZOH: max |dx|, |dphi|", f"{e_zoh[0]:.2e}, {e_zoh[1]:.2e}"
    )
    figures(
        "own master vs continuous loop, derivatives: max |dx|, |dphi|",
        f"{e_der[0]:.2e}, {e_der[1]:.2e}",
    )
    assert e_der[0] < 1e-7 and e_der[1] < 1e-7
    assert e_zoh[0] / e_der[0] > 1000 and e_zoh[1] / e_der[1] > 1000


# ---- SSP -----------------------------------------------------------------------------------


def test_ssp_equals_the_hand_built_libcosim_execution(runs):
    """from_ssp_file(target/fmu/ClosedLoop.ssp): same components, connections, parameters and
    1 ms FixedStepAlgorithm as run_libcosim; the results are identical."""
    dx, dp = _diff(runs["ssp"], runs["libcosim"])
    assert dx <= 1e-12 and dp <= 1e-12
    assert np.abs(runs["ssp"].F - runs["libcosim"].F).max() <= 1e-12


def test_ssp_theta_binding_is_not_applied_by_libcosim():
    """libcosim applies SSP parameter sets to parameters and inputs only; the SSD's
    pendulum theta = pi + 0.1 (an output, initial="exact") is skipped with a warning, so the
    runner sets it with real_initial_value.  If this fails, libcosim now applies it and the
    workaround in closed_loop.run_ssp can go."""
    _need_fmus()
    res = CL.run_ssp(CL.Experiment(h=H_COMM, t_end=0.01), set_theta=False)
    assert res.status == "ok"
    assert res.theta[0] == math.pi and np.all(res.phi == 0.0)


# ---- the container FMU itself -------------------------------------------------------------------


def test_container_fmu_validates_and_simulates(tmp_path):
    _need_fmus()
    exp = CL.Experiment(h=H_COMM, t_end=2.0)
    fmu = CL.build_container(tmp_path / "ClosedLoopContainer.fmu", exp)
    assert validate_fmu(str(fmu)) == []
    res = CL.run_container(exp, fmu=fmu)
    assert res.status == "ok" and res.t[-1] == pytest.approx(2.0)
    assert abs(res.phi[0] - 0.1) < 1e-12  # theta0 reached the pendulum


# ---- a failure inside a step, under each master, each in its own process ------------------------

FAIL_MASTERS = ("own", "libcosim", "container", "ssp")


@pytest.fixture(scope="module")
def failures():
    """support.closed_loop_failure under each master, each in its own process."""
    _need_fmus()
    return run_isolated("closed_loop_failure", {m: [m] for m in FAIL_MASTERS})


@pytest.fixture(scope="module")
def failing_step():
    """The reference's first step that ends with |phi| > 0.5 (Fmax = 1 N): (ZOH, delayed)."""
    out = []
    for delay in (0, 1):
        Y, _ = R.zoh(H_COMM, 1.0, delay=delay, Fmax=1.0)
        phi = phi_of(Y[:, 2])
        k = int(np.argmax(np.abs(phi) > 0.5))  # first point beyond the bound
        out.append((k - 1) * H_COMM)  # the step that ends there starts here
    return out


def _crossing(y0, t0, t1, F, phi_max, p=R.DEFAULT):
    """The reference's time in (t0, t1] where |phi| reaches phi_max, from y0 at t0 under the
    constant force F: brentq on the DOP853 integration (1e-13), to 1e-15 s."""

    def g(t):
        y = R.simulate(y0, ((t0, t, F),), [t], p)[0]
        return abs(phi_of(y[2])) - phi_max

    return brentq(g, t0 + 1e-9, t1, xtol=1e-15, rtol=4 * np.finfo(float).eps)


@pytest.fixture(scope="module")
def reference_crossing():
    """Where the ZOH reference (Fmax = 1 N) reaches |phi| = 0.5 inside its failing step, and
    |omega| there (rad/s)."""
    Y, Fs = R.zoh(H_COMM, 1.0, Fmax=1.0)
    k = int(np.argmax(np.abs(phi_of(Y[:, 2])) > 0.5)) - 1
    tc = _crossing(Y[k], k * H_COMM, (k + 1) * H_COMM, Fs[k], 0.5)
    yc = R.simulate(Y[k], ((k * H_COMM, tc, Fs[k]),), [tc])[0]
    return tc, abs(yc[3])


def test_failure_own_master_reports_the_discard(
    failures, failing_step, reference_crossing, figures
):
    """The pendulum locates the bound inside the refused step (README: fmi2LastSuccessfulTime
    says where the FMU stopped; runtime: the crossing is located on the integrator's
    continuous extension to EVENT_TIME_TOL = 1e-12 s).  Reference: the crossing of the ZOH
    reference, found by root-finding on scipy's integration.  The FMU's trajectory matches
    that reference to EXACT = 1e-8 in phi, so the crossing times agree to EXACT / |omega|
    plus the location tolerance."""
    out = result(failures["own"], "own")
    assert out["status"] == "discard"
    assert out["failed_at"] == pytest.approx(failing_step[0], abs=1e-9)
    t_last = out["last_successful_time"]
    # inside the refused step [failed_at, failed_at + h]
    assert out["failed_at"] < t_last <= out["failed_at"] + H_COMM * (1 + 1e-12)
    tc, omega = reference_crossing
    figures("own master: fmi2LastSuccessfulTime - reference crossing [s]", t_last - tc)
    assert abs(t_last - tc) <= EXACT / omega + 1e-12, f"crossing {t_last!r} vs reference {tc!r}"
    assert out["terminated"] is True
    assert out["message"].startswith("pendulum:")
    assert abs(out["last"]["phi"]) <= 0.5 and out["last"]["t"] == pytest.approx(out["failed_at"])
    # the FMU's own log line (fmpy's default logger prints it)
    assert "fell past its bound" in failures["own"]["stdout"]


def test_bound_located_where_phi_reaches_phi_max(figures):
    """The pendulum alone, falling from theta = pi + 0.1 with F = 0, phiMax = 0.5, 1 ms
    steps: the step that crosses the bound returns fmi2Discard, fmi2LastSuccessfulTime is
    inside that step, and the state the FMU holds there has |phi| = phiMax to within what
    locating the crossing to EVENT_TIME_TOL = 1e-12 s allows (|omega| 1e-12 rad, plus
    rounding).  The time is checked against the reference's crossing as above."""
    model = Model(paths.pendulum_fmu())
    g = grid(H_COMM, 2.0)
    try:
        with Instance(model) as s:
            s.init(stop=2.0, theta=math.pi + 0.1, phiMax=0.5)
            k, status = 0, 0
            for k in range(g.size - 1):
                status = s.raw("fmi2DoStep", s.c, g[k], g[k + 1] - g[k], 1)
                if status != 0:
                    break
            assert status == DISCARD
            t_last = s.fmu.getRealStatus(fmi2LastSuccessfulTime)
            phi, omega = s.get("phi", "omega")
    finally:
        model.cleanup()
    assert g[k] < t_last <= g[k + 1]
    figures("open-loop fall: |phi| - phiMax at fmi2LastSuccessfulTime [rad]", abs(phi) - 0.5)
    assert abs(abs(phi) - 0.5) <= abs(omega) * 1e-12 + 1e-15, f"|phi| = {abs(phi)!r}"
    tc = _crossing((0.0, 0.0, math.pi + 0.1, 0.0), 0.0, g[k + 1], 0.0, 0.5)
    figures("open-loop fall: fmi2LastSuccessfulTime - reference crossing [s]", t_last - tc)
    assert abs(t_last - tc) <= EXACT / abs(omega) + 1e-12, f"{t_last!r} vs reference {tc!r}"


@pytest.mark.parametrize("master", ["libcosim", "ssp"])
def test_failure_libcosim_returns_false_with_the_message(failures, failing_step, master):
    out = result(failures[master], master)
    assert out["status"] == "error"  # simulate_until returned False
    assert out["info"]["state"] == "ERROR"
    assert "pendulum" in out["message"] and "Step not complete" in out["message"]
    # libcosim's execution stops at the start of the failed step (its coupling is the delayed one)
    assert out["failed_at"] == pytest.approx(failing_step[1], abs=1e-9)
    assert abs(out["last"]["phi"]) <= 0.5


def test_failure_container_returns_a_non_ok_status(failures, failing_step):
    out = result(failures["container"], "container")
    assert out["status"] in ("error", "discard")
    assert out["info"]["status_code"] >= 2  # fmpy raised FMICallException
    assert out["failed_at"] == pytest.approx(failing_step[0], abs=1e-9)
    assert (
        "fell past its bound" in failures["container"]["stdout"] + failures["container"]["stderr"]
    )
