"""A failure inside a step of the closed loop, under one master, in its own process.

usage: python -m support.closed_loop_failure MASTER
       (MASTER: own | libcosim | container | ssp)

The controller's force is limited to Fmax = 1 N, too little to catch the pendulum, and
the pendulum's bound is phiMax = 0.5 rad: once the pendulum falls past it, its fmi2DoStep
returns fmi2Discard.  Prints one line "RESULT {json}" with the master's status, message,
time of failure and the last recorded state.  A crash (signal, abort) shows as a
non-zero exit code, which the test counts as a failure.
"""

from __future__ import annotations

import sys

from pendulum_fmu import closed_loop as CL
from support import emit

FMAX, PHI_MAX, T_END = 1.0, 0.5, 3.0


def main(master):
    res = CL.RUNNERS[master](CL.Experiment(t_end=T_END, fmax=FMAX, phi_max=PHI_MAX))
    last = {}
    if res.t.size:
        last = {"t": float(res.t[-1]), "x": float(res.x[-1]), "phi": float(res.phi[-1])}
    out = {
        "master": master,
        "status": res.status,
        "message": res.message,
        "failed_at": res.failed_at,
        "last_successful_time": res.last_successful_time,
        "terminated": res.terminated,
        "last": last,
        "samples": int(res.t.size),
        "info": {
            k: (v if isinstance(v, (int, float, str, bool)) else str(v))
            for k, v in res.info.items()
        },
    }
    emit(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
