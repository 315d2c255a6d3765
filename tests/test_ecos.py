"""The FMUs under Ecos (NTNU's co-simulation engine, ecospy 0.7.2): the tutorial's run of
InvertedPendulum.fmu, and target/fmu/ClosedLoop.ssp loaded the way an Ecos user loads it.

Ecos's coupling (ecos/src/ecos/simulation.cpp and algorithm/fixed_step_algorithm.cpp,
confirmed here by experiment): each step, every instance gets the input values last
transferred, steps, and its outputs are read; only then are the connections transferred
(and the inputs set and the outputs read once more).  So the controller's F computed from
y(t_k) reaches the pendulum on the step after next: F on [t_k, t_k+1] = law(y(t_k-1)), and
law(y0) on the first step (initialization resolves the loop).  That is libcosim's scheme, the
one-step delay of pendulum_fmu.reference.zoh(delay=1), and an r set at
t = 1 s reaches the pendulum's F on [t_1001, t_1002] as law(y(t_1000), 0.2), as in the
reference.

- test_ecos_tutorial_matches_reference: InvertedPendulum.fmu alone (EcosSimulationStructure,
  1 ms steps, F = 1000 N on the first step, then 0, 10 s) against the scipy reference of
  pendulum_fmu.reference: max |dx|, |dtheta| < 1e-8, issue 10's bound (measured about 7e-9:
  the FMU integrates itself at its default tolerance 1e-9, stepping across communication
  points).
- test_ecos_ssp_matches_the_reference_of_its_coupling: EcosSimulation(ssp_path=ClosedLoop.ssp,
  step_size=1e-3), init(parameter_set="initial") (the SSD's one parameter set, which puts the
  pendulum 0.1 rad off upright), r = 0.2 set at t = 1 s: the pendulum is caught and the cart
  settles, x and phi match zoh(delay=1) to 1e-8 and differ from the undelayed zoh by O(h),
  and agree with libcosim (the same scheme, tests/test_closed_loop.py) to 1e-12: the same
  FMU calls with the same arguments in the same order give the same bits.
- test_ecos_applies_the_ssp_parameter_set_only_when_named: init() without a name leaves the
  pendulum upright at rest (theta = pi); the README says what to pass.  If this fails, Ecos
  now applies a default set.

Ecos missing (ecospy not importable, e.g. libtbb12 absent) skips with a loud reason;
FMU_REQUIRE_ECOS=1 turns the skip into a failure.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from pendulum_fmu import closed_loop as CL
from pendulum_fmu import paths
from pendulum_fmu import reference as R
from pendulum_fmu.angles import phi_of
from pendulum_fmu.experiments import R_STEP, R_STEP_TIME, THETA0, tutorial_F
from pendulum_fmu.master import Result
from support import importers, tools

FLAG = "FMU_REQUIRE_ECOS"
H = 1e-3
T_END = 10.0
PARAMETER_SET = "initial"  # the name of the SSD's parameter set (systems/ClosedLoop)
EXACT = 1e-8  # issue 10: a master against the reference (of its own coupling)
LIKE = 1e-12  # two masters with the same coupling


@pytest.fixture(scope="module")
def ecospy():
    try:
        import ecospy
    except (ImportError, OSError) as e:  # OSError: libecosc.so cannot load (libtbb12)
        tools.missing(
            FLAG,
            "ECOS",
            f"ecospy cannot be imported: {e} (pip install -r requirements.txt; "
            "apt-get install libtbb12; scripts/importers-toolchain.sh)",
        )
    ecospy.EcosLib.set_log_level("warn")
    return ecospy


def _need(*files):
    problem = paths.missing(*files)
    if problem:
        pytest.fail(problem, pytrace=False)


def _run(sim, names, n, before_step=None):
    """Record `names` at t_0 and after each of n steps; before_step(k) runs before step k."""
    out = np.empty((n + 1, len(names)))
    out[0] = [sim.get_real(v) for v in names]
    for k in range(n):
        if before_step:
            before_step(k)
        sim.step()
        out[k + 1] = [sim.get_real(v) for v in names]
    return out


def test_ecos_tutorial_matches_reference(ecospy, figures):
    _need(paths.pendulum_fmu())
    structure = ecospy.EcosSimulationStructure()
    structure.add_model("pendulum", str(paths.pendulum_fmu()))
    sim = ecospy.EcosSimulation(structure=structure, step_size=H)
    n = int(round(T_END / H))

    def pulse(k):  # the force on step k, set only where it changes
        if k < 2:
            sim.set_real("pendulum::F", tutorial_F(k, k * H))

    try:
        sim.init()
        t0 = time.perf_counter()
        rec = _run(sim, ["pendulum::x", "pendulum::theta"], n, pulse)
        secs = time.perf_counter() - t0
        assert sim.get_time() == pytest.approx(T_END, abs=1e-9)
        sim.terminate()
    finally:
        sim.free()
    err = importers.tutorial_run_error(
        {"time": np.arange(n + 1) * H, "x": rec[:, 0], "theta": rec[:, 1]}
    )
    figures("Ecos tutorial vs scipy reference: max |dx|, |dtheta|", err)
    figures("time: Ecos tutorial (10 s at 1 ms)", f"{secs:.2f} s")
    assert err < EXACT


def run_ecos_ssp(ecospy, t_end=T_END, parameter_set=PARAMETER_SET) -> Result:
    """ClosedLoop.ssp as an Ecos user runs it: x, v, theta, omega, phi, F on the 1 ms grid."""
    names = [f"pendulum::{v}" for v in ("x", "v", "theta", "omega", "phi")] + ["controller::F"]
    sim = ecospy.EcosSimulation(ssp_path=str(paths.ssp_file()), step_size=H)
    n = int(round(t_end / H))
    k_step = int(round(R_STEP_TIME / H))
    try:
        assert sim.init(parameter_set=parameter_set) is not False
        rec = _run(
            sim, names, n, lambda k: sim.set_real("controller::r", R_STEP) if k == k_step else None
        )
        sim.terminate()
    finally:
        sim.free()
    x, v, theta, omega, phi, F = rec.T
    t = np.arange(n + 1) * H
    return Result(t=t, x=x, v=v, theta=theta, omega=omega, phi=phi, F=F)


@pytest.fixture(scope="module")
def ecos_ssp(ecospy):
    _need(paths.ssp_file())
    t0 = time.perf_counter()
    res = run_ecos_ssp(ecospy)
    return res, time.perf_counter() - t0


def _err(res, Y):
    return (
        float(np.abs(res.x - Y[:, 0]).max()),
        float(np.abs(res.phi - phi_of(Y[:, 2])).max()),
    )


def test_ecos_ssp_matches_the_reference_of_its_coupling(ecos_ssp, figures):
    res, secs = ecos_ssp
    figures("time: Ecos ClosedLoop.ssp (10 s at 1 ms)", f"{secs:.2f} s")
    # caught and settled, as under the other masters (tests/test_closed_loop.py)
    late = res.t >= 4.0
    assert np.abs(res.phi).max() < 0.2
    assert np.abs(res.x[late] - R_STEP).max() < 0.02 * R_STEP
    assert abs(res.x[-1] - R_STEP) < 1e-6 and abs(res.phi[-1]) < 1e-6
    # the coupling: the one-step delay, not the plain zero-order hold
    ex, ep = _err(res, R.zoh(H, T_END, delay=1)[0])
    zx, zp = _err(res, R.zoh(H, T_END)[0])
    figures(
        "[ecos ssp] vs zoh delayed reference: max |dx| [m], max |dphi| [rad]", f"{ex:.2e}, {ep:.2e}"
    )
    figures(
        "[ecos ssp] vs zoh (undelayed) reference: max |dx| [m], max |dphi| [rad]",
        f"{zx:.2e}, {zp:.2e}",
    )
    assert ex < EXACT and ep < EXACT
    assert 1e-5 < zx < 2e-3 and 1e-5 < zp < 3e-3
    # like with like: libcosim couples the same way
    lib = CL.run_libcosim(CL.Experiment(h=H, t_end=T_END))
    dx = float(np.abs(res.x - lib.x).max())
    dp = float(np.abs(res.phi - lib.phi).max())
    figures("[ecos ssp] vs [libcosim]: max |dx|, |dphi|", f"{dx:.1e}, {dp:.1e}")
    assert dx < LIKE and dp < LIKE


def test_ecos_applies_the_ssp_parameter_set_only_when_named(ecospy):
    _need(paths.ssp_file())
    res = run_ecos_ssp(ecospy, t_end=0.01, parameter_set=None)
    assert res.theta[0] == math.pi and np.all(res.phi == 0.0)
    named = run_ecos_ssp(ecospy, t_end=0.01)
    assert named.theta[0] == THETA0
