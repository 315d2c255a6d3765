"""Accuracy and conservation figures of the packaged FMU, measured through fmpy against the
independent scipy DOP853 reference (pendulum_fmu.reference).  Prints figures; asserts
nothing (the tests assert looser bounds).
"""

from __future__ import annotations

import numpy as np

from pendulum_fmu import argtypes, paths
from pendulum_fmu import reference as ref
from pendulum_fmu.experiments import pulse_input, simulate
from pendulum_fmu.fmu import Model


def configure(ap):
    ap.add_argument("--fmu", type=argtypes.pendulum_fmu_file, default=paths.pendulum_fmu())


def command(a) -> int:
    argtypes.check_pendulum_fmu(a.fmu)  # (the default is not parsed by the type)
    model = Model(a.fmu, extract_archive=False)
    states = model.state_names
    print(
        f"accuracy of {a.fmu.name} (default tolerance {model.default_tolerance:g}) against "
        "scipy DOP853 at 1e-13"
    )

    def run(h, tolerance=None, start_values=None, pulse=False):
        return simulate(
            a.fmu,
            output_interval=h,
            relative_tolerance=tolerance,
            output=states,
            start_values=start_values,
            input=pulse_input() if pulse else None,
        )

    print("tutorial experiment (1000 N for 1 ms, 10 s), 1 ms communication steps:")
    for tol in (None, 1e-10):
        r = run(1e-3, tol, pulse=True)
        y = ref.tutorial(r["time"])
        ex, et = np.max(np.abs(r["x"] - y[:, 0])), np.max(np.abs(r["theta"] - y[:, 2]))
        label = "default" if tol is None else f"{tol:g}"
        print(
            f"  tolerance {label:>8}: max |x error| {ex:.2e} m, max |theta error| {et:.2e} rad"
            "   (targets 1e-8 / 1e-9)"
        )

    y0 = (0.0, 0.3, 2.0, 1.0)
    start = dict(zip(states[1:], y0[1:], strict=True))
    print("free motion from x=0, v=0.3, theta=2, omega=1 over 10 s, default tolerance:")
    for h in (1e-3, 0.05, 0.5):
        r = run(h, start_values=start)
        y = ref.simulate(y0, ((0.0, 10.0, 0.0),), r["time"])
        err = max(np.max(np.abs(r[k] - y[:, i])) for i, k in enumerate(states))
        print(f"  {h * 1000:6.0f} ms steps: max state error {err:.2e}   (target at 0.5 s: 1e-6)")

    p = ref.DEFAULT.with_(b=0.0)
    print("conservation with b = 0, F = 0 over 10 s, default tolerance (target 1e-7):")
    for h in (1e-3, 0.5):
        r = run(h, start_values=dict(start, b=0.0))
        E = ref.energy(r["v"], r["theta"], r["omega"], p)
        P = ref.momentum(r["v"], r["theta"], r["omega"], p)
        print(
            f"  {h * 1000:6.0f} ms steps: energy drift {np.max(np.abs(E - E[0])):.2e} J,"
            f" momentum drift {np.max(np.abs(P - P[0])):.2e} kg m/s"
        )
    return 0
