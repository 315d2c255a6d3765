"""The open-loop experiment of the CTMS tutorial "Inverted Pendulum: Simulink Modeling".

Simulates the InvertedPendulum FMU with fmpy.simulate_fmu: an impulse on the
cart approximated by a pulse, F = 1000 N for t in [0, 1 ms) and 0 afterwards
(area 1 N s), 10 s, pendulum starting upright (theta = pi) at rest, 1 ms
communication/output interval.

Writes
  OUT/open_loop.csv   columns time,F,x,v,theta,omega,phi
  OUT/open_loop.png   cart position and pendulum angle over time (the Scope view)
and prints a short summary.

In the CSV, F at time t is the force applied on [t, t + 1 ms) (the pulse is
1000 N at t = 0 only); x, v, theta, omega, phi are the FMU's outputs at t.

usage: pendulum-fmu open-loop [--fmu PATH] [--out DIR] [--relative-tolerance TOL]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from pendulum_fmu import experiments, extras, paths
from pendulum_fmu.experiments import INTERVAL, PULSE_WIDTH, applied_force, pulse_input


def simulate(fmu, relative_tolerance=None):
    """The tutorial's run through fmpy.simulate_fmu: the FMU's inputs and outputs."""
    return experiments.simulate(fmu, relative_tolerance=relative_tolerance, input=pulse_input())


def write_csv(path, res):
    """time, then the recorded variables; F at t is the force applied on [t, t + 1 ms)."""
    t = res["time"]
    columns = ["time", *res.dtype.names[1:]]
    data = np.column_stack([t] + [applied_force(t) if c == "F" else res[c] for c in columns[1:]])
    np.savetxt(path, data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")


def plot(path, res):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = res["time"]
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(9, 6.5))
    ax1.plot(t, res["x"], color="tab:blue")
    ax1.set_ylabel("cart position x [m]")
    ax1.set_title("Inverted pendulum, open-loop response to a 1 N s impulse (1000 N for 1 ms)")
    ax1.grid(True)
    ax2.plot(t, res["theta"], color="tab:red")
    ax2.set_ylabel("pendulum angle theta [rad]\n(from downward vertical)")
    ax2.set_xlabel("time [s]")
    ax2.grid(True)
    for k in range(0, int(np.nanmax(res["theta"]) / (2 * math.pi)) + 2):
        ax2.axhline(math.pi + 2 * math.pi * k, color="0.8", lw=0.6, zorder=0)
    ax2.set_xlim(t[0], t[-1])
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def summary(res):
    t, x, th = res["time"], res["x"], res["theta"]
    i = int(np.argmin(np.abs(t - PULSE_WIDTH)))
    revs = (th[-1] - th[0]) / (2 * math.pi)
    full = int(np.floor(abs(revs)))
    return "\n".join(
        [
            f"samples: {t.size} (t = {t[0]:g} .. {t[-1]:g} s, every {INTERVAL * 1e3:g} ms)",
            f"just after the pulse (t = {t[i] * 1e3:g} ms): xd = {res['v'][i]:.4f} m/s, "
            f"thd = {res['omega'][i]:.4f} rad/s",
            f"final cart position x({t[-1]:g} s) = {x[-1]:.4f} m",
            f"pendulum revolutions: {revs:.3f} ({full} full turns, theta = {th[-1]:.4f} rad)",
        ]
    )


def configure(ap):
    ap.description = __doc__
    ap.formatter_class = argparse.RawDescriptionHelpFormatter
    ap.add_argument(
        "--fmu", type=Path, default=paths.pendulum_fmu(), help="FMU file (default: %(default)s)"
    )
    ap.add_argument(
        "--out", type=Path, default=paths.results_dir(), help="output folder (default: %(default)s)"
    )
    ap.add_argument(
        "--relative-tolerance",
        type=float,
        default=None,
        help="tolerance passed to fmi2SetupExperiment (default: the FMU's DefaultExperiment)",
    )


def command(a) -> int:
    problem = paths.missing(a.fmu)
    if problem:
        print(f"open-loop: {problem}", file=sys.stderr)
        return 2
    res = simulate(a.fmu, a.relative_tolerance)
    a.out.mkdir(parents=True, exist_ok=True)
    csv, png = a.out / "open_loop.csv", a.out / "open_loop.png"
    write_csv(csv, res)
    plotted = extras.available("matplotlib")  # the core runs without the extra [plot]
    if plotted:
        plot(png, res)
    print(summary(res))
    print(f"wrote {csv}")
    print(f"wrote {png}" if plotted else f"not written: {png} ({extras.hint('matplotlib')})")
    return 0
