"""The SSP master: libcosim loading target/fmu/ClosedLoop.ssp, then as the libcosim master."""

from __future__ import annotations

from pendulum_fmu import paths
from pendulum_fmu.closed_loop.experiment import Experiment
from pendulum_fmu.closed_loop.libcosim import quiet, run_execution
from pendulum_fmu.closed_loop.noise import known_noise_hidden
from pendulum_fmu.master import Result

SSP_STEP = 1e-3  # s: the SSD's FixedStepAlgorithm baseStepSize


def run_ssp(exp: Experiment, ssp_file=None, set_theta=True) -> Result:
    """libcosim on the SSP: components, connections, parameter sets and the algorithm
    (FixedStepAlgorithm, baseStepSize 1 ms) from the .ssd.  h must equal the SSD's step.
    As run_libcosim: check the values first; the known noise is hidden."""
    from libcosimpy.CosimExecution import CosimExecution

    if abs(exp.h - SSP_STEP) > 1e-15:
        raise ValueError("the SSD's FixedStepAlgorithm has baseStepSize 1 ms")
    pp, cp = exp.parameters()
    info = {}
    with known_noise_hidden(info):
        quiet()
        ex = CosimExecution.from_ssp_file(ssp_path=str(ssp_file or paths.ssp_file()))
        pend = ex.slave_index_from_instance_name("pendulum")
        ctrl = ex.slave_index_from_instance_name("controller")
        res = run_execution(ex, pend, ctrl, exp.h, exp.t_end, pp, cp, set_theta=set_theta)
    res.info.update(info)
    return res
