"""The own master: pendulum_fmu.master on fmpy's FMU2Slave."""

from __future__ import annotations

from pendulum_fmu import master
from pendulum_fmu.closed_loop.experiment import Experiment
from pendulum_fmu.master import Result


def run_own(exp: Experiment, **kw) -> Result:
    """The own master (pendulum_fmu.master.run); kw: its further options."""
    pp, cp = exp.parameters()
    return master.run(h=exp.h, t_end=exp.t_end, pendulum_params=pp, controller_params=cp, **kw)
