"""The four masters of the closed loop by name (no plotting, no command line); see
pendulum_fmu.closed_loop.  Each takes an Experiment and returns a master.Result."""

from __future__ import annotations

from pendulum_fmu.closed_loop.container import run_container
from pendulum_fmu.closed_loop.libcosim import run_libcosim
from pendulum_fmu.closed_loop.own import run_own
from pendulum_fmu.closed_loop.ssp import run_ssp

MASTERS = ("own", "libcosim", "container", "ssp")
RUNNERS = {"own": run_own, "libcosim": run_libcosim, "container": run_container, "ssp": run_ssp}
