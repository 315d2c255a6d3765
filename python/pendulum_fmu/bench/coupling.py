"""Coupling error of the closed loop (pendulum + LQR controller) against monolithic references.

For communication steps 1, 5 and 20 ms, prints a markdown table of the max error in x [m]
and phi [rad] over the 10 s experiment (theta(0) = pi + 0.1, r: 0 -> 0.2 m at 1 s), on the
communication grid, against
  * the continuous closed loop (F = law(state(t)) at every instant: no coupling at all), and
  * the zero-order-hold (ZOH) loop (law evaluated at each communication point, held over the
    step: what an exact Jacobi coupling of a stateless controller gives),
both from pendulum_fmu.reference (scipy DOP853 at 1e-12).  Rows: our master
(pendulum_fmu.master) without and with input/output derivatives, libcosim (one-step delay
of F) and the fmpy container FMU (r one step late).  Takes ~10 s.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from pendulum_fmu import argtypes, paths
from pendulum_fmu import closed_loop as CL
from pendulum_fmu import reference as ref
from pendulum_fmu.angles import phi_of

T_END = 10.0


def errors(res, Y):
    if res.status != "ok" or res.t.size != Y.shape[0]:
        return (float("nan"),) * 2
    return float(np.abs(res.x - Y[:, 0]).max()), float(np.abs(res.phi - phi_of(Y[:, 2])).max())


def _steps(text):
    """h1,h2,...: communication steps in (0, 1] s."""
    try:
        return [argtypes.check_number(s, "", 0.0, 1.0, lo_open=True) for s in text.split(",")]
    except argtypes.UsageError:
        raise argtypes.UsageError("--steps", text, "steps h1,h2,... each in (0, 1] s") from None


def configure(ap):
    ap.add_argument(
        "--steps",
        type=argtypes.arg_type(_steps, "steps"),
        default="0.001,0.005,0.02",
        help="communication steps [s], each > 0 and at most 1 s",
    )
    ap.add_argument("--no-others", action="store_true", help="only our own master")


def command(a) -> int:
    argtypes.require(paths.pendulum_fmu(), paths.controller_fmu())
    steps = a.steps if isinstance(a.steps, list) else _steps(a.steps)
    rows = []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for h in steps:
            n = int(round(T_END / h))
            ref_c = ref.continuous(np.arange(n + 1) * h)
            ref_z = ref.zoh(h, T_END)[0]
            exp = CL.Experiment(h=h, t_end=T_END)
            runs = [
                ("own, F held", CL.run_own(exp)),
                ("own, derivatives", CL.run_own(exp, derivatives=True)),
            ]
            if not a.no_others:
                runs.append(("libcosim", CL.run_libcosim(exp)))
                fmu = CL.build_container(Path(tmp) / f"c{n}.fmu", exp)
                runs.append(("fmpy container", CL.run_container(exp, fmu=fmu)))
            for name, res in runs:
                rows.append((h, name, res.status, *errors(res, ref_c), *errors(res, ref_z)))
    print(
        "| h [ms] | master | x vs continuous [m] | phi vs continuous [rad] | x vs ZOH [m] "
        "| phi vs ZOH [rad] |"
    )
    print("|---:|---|---:|---:|---:|---:|")
    for h, name, status, xc, pc, xz, pz in rows:
        st = "" if status == "ok" else f" ({status})"
        print(f"| {h * 1e3:g} | {name}{st} | {xc:.2e} | {pc:.2e} | {xz:.2e} | {pz:.2e} |")
    print(f"\n({time.perf_counter() - t0:.1f} s)")
    return 0
