"""Misuse of the FMI API through fmpy on the packaged binary: a representative subset.

The split: the Rust C-API tests (tests/c_api_fmi2_misuse.rs, tests/c_api_fmi2_model_exchange.rs) own
the full matrix of misuse cases of both interfaces, each checked against a twin instance
that never saw the bad call.  Here one case per kind of misuse (support.misuse:
calls out of order, NULL pointers, NaN, unknown value references, variables the state does
not let be set, a bad parameter, bad steps, the other interface's functions, derivatives,
FMU-state buffers), each in its own process so that a crash is a failure of that case, checks
that the packaged binary loaded through fmpy behaves the same: the expected status, a log
message for every refused call, and a run that goes on bit-identical to the clean run, which
matches the reference.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pendulum_fmu import reference as R
from pendulum_fmu.experiments import PULSE_AMPLITUDE, grid
from pendulum_fmu.fmu import CO_SIMULATION, MODEL_EXCHANGE
from support import misuse, result, run_isolated, unhex

NAMES = list(misuse.CASES)
CLEAN = {"clean", "me_clean"}


@pytest.fixture(scope="module")
def results(model):
    """Every case, run concurrently, each in its own process."""
    return run_isolated("misuse", {n: ["--fmu-dir", model.unzipdir, n] for n in NAMES})


@pytest.fixture(scope="module")
def clean(results):
    return {
        CO_SIMULATION: result(results["clean"], "clean"),
        MODEL_EXCHANGE: result(results["me_clean"], "me_clean"),
    }


def test_clean_run_matches_reference(clean):
    out = clean[CO_SIMULATION]
    final = np.array(unhex(out["final"]))
    ref = R.tutorial(grid(1e-3, misuse.STOP_CS))[-1]
    assert np.abs(final - ref).max() < 1e-7
    assert out["time_status"] == pytest.approx(misuse.STOP_CS, abs=1e-12)


def _rk4_reference(stop, h=1e-3):
    """The same classic RK4 (h = 1 ms, F = 1000 N on the first step) on reference.accelerations."""

    def f(y, F):
        xdd, thdd = R.accelerations(*y, F)
        return np.array([y[1], xdd, y[3], thdd])

    y = np.array([0.0, 0.0, math.pi, 0.0])
    for k in range(int(round(stop / h))):
        F = PULSE_AMPLITUDE if k == 0 else 0.0
        k1 = f(y, F)
        k2 = f(y + h / 2 * k1, F)
        k3 = f(y + h / 2 * k2, F)
        k4 = f(y + h * k3, F)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


def test_me_clean_rk4_run_matches_reference(clean, figures):
    """The hand-driven ME run (RK4, h = 1 ms, pulse as an input event at 1 ms) to
    0.2 s equals the same RK4 on reference.accelerations up to rounding (bound 1e-12),
    and the exact solution up to RK4's own error at h = 1 ms (1.18e-6; bound 3e-6)."""
    out = clean[MODEL_EXCHANGE]
    final = np.array(unhex(out["final"]))
    same = float(np.abs(final - _rk4_reference(misuse.STOP_ME)).max())
    exact = R.simulate_cached(
        (0.0, 0.0, math.pi, 0.0), R.tutorial_segments(misuse.STOP_ME), np.array([misuse.STOP_ME])
    )[-1]
    err = float(np.abs(final - exact).max())
    figures("ME RK4(1 ms, by hand) max |state - same RK4 on reference| at 0.2 s", same)
    figures("ME RK4(1 ms, by hand) max |state - exact ref| at 0.2 s", err)
    assert same < 1e-12
    assert err < 3e-6
    # fmi2GetContinuousStates, fmi2GetReal and the integrator's own vector agree
    assert out["final"] == out["final_rk4"] == out["final_getreal"]


@pytest.mark.parametrize("name", [n for n in NAMES if n not in CLEAN])
def test_misuse(name, results, clean):
    out = result(results[name], name)
    found = misuse.problems(out, clean[misuse.CASES[name].interface])
    assert not found, f"case {name}:\n  " + "\n  ".join(found)


def test_a_case_of_each_kind():
    """A guard against losing a kind of misuse when editing the cases."""
    kinds = {
        "instantiation refused": "instantiate_wrong_guid",
        "hostile instance name": "percent_signs_in_instance_name",
        "out of order (CS)": "dostep_after_instantiate",
        "out of order (ME)": "me_completed_step_event",
        "NULL pointer": "setreal_null_value",
        "no instance": "null_component_dostep",
        "unknown value reference": "getreal_unknown_vr",
        "refused as a whole": "setreal_partly_unknown_keeps_F",
        "not settable in this state": "set_M_after_init",
        "non-physical parameter": "param_M_zero_instantiated",
        "NaN": "F_nan_keeps_F",
        "bad step": "step_size_negative",
        "wrong array size": "me_setstates_nx_3",
        "the other interface": "me_dostep_on_me",
        "unsupported function": "cancel_step",
        "directional derivative": "dd_cs_param_M_known",
        "FMU state": "serialize_buffer_too_small",
    }
    missing = {k: v for k, v in kinds.items() if v not in misuse.CASES}
    assert not missing
