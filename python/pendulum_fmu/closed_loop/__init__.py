"""The closed loop of the CTMS inverted pendulum (InvertedPendulum.fmu + the LQR controller
StateFeedback.fmu) under four co-simulation masters.

The experiment (pendulum_fmu.experiments): the pendulum starts 0.1 rad off upright
(theta = pi + 0.1) at rest, the reference r of the cart position steps from 0 to 0.2 m at
t = 1 s, communication step 1 ms, 10 s.

Masters
  own        pendulum_fmu.master: our fixed-step master on fmpy's FMU2Slave.  Jacobi with
             the controller's direct feedthrough resolved at every communication point, so F
             is a zero-order hold of the control law; --derivatives exchanges output/input
             derivatives (F extrapolated over the step).
  libcosim   OSP libcosim (libcosimpy): both FMUs as local slaves, five connections, theta
             set with real_initial_value, the r step by an override manipulator at t = 1 s.
             Its fixed-step algorithm reads each output right after the FMU's doStep and sets
             inputs just before the next one, so the controller's F reaches the pendulum one
             step late (F on [t, t + h] from y(t - h)).
  container  fmpy.container_fmu: one system FMU ClosedLoopContainer.fmu (input r, parameter
             theta0, outputs x, phi, F; fixed internal step = h) made from the two FMUs,
             checked with fmpy's validate_fmu, simulated with fmpy.simulate_fmu.  Its
             coupling is the zero-order hold too (it copies the connections in their order
             after every internal step, so F follows y at once), but the outer input r
             reaches the pendulum one step late: r = 0.2 set at t = 1 s reaches the
             controller at once, yet F is copied to the pendulum only after the step
             [1 s, 1.001 s].
  ssp        libcosim loading target/fmu/ClosedLoop.ssp (CosimExecution.from_ssp_file), then
             as libcosim.  libcosim applies SSP parameter sets only to parameters and inputs,
             so the SSD's theta = pi + 0.1 (theta is an output with initial="exact") is
             skipped with a warning; the runner sets it with real_initial_value.

A failing step: --fmax 1 --phi-max 0.5 (the force limit lets the pendulum fall, the
pendulum's DoStep returns fmi2Discard past 0.5 rad; each master reports it as a status).

The command writes OUT/closed_loop_<master>.csv (time,x,phi,F; of the part that ran when a
master ended early) and OUT/closed_loop.png (cart position, phi, each master's difference
from the monolithic reference on a log scale, and F; a dotted line where a run ended early;
with --master all, every master in one figure), and prints
settling figures: the 2 % settling time of x after the r step, the overshoot, final x and
max |phi| after 4 s.  Exit status 0 when the run ended OK, 1 when a step failed.

--param NAME=VALUE (repeatable) sets a parameter of the pendulum (M, m, b, l, I, g, solver,
fixedStep, phiMax) or of the controller (K1..K4, Nbar, Fmax), by its name, parsed by its
declared type and checked against its declared bounds; every value is then offered to the
FMUs themselves before a master gets it (pendulum_fmu.admission: libcosim would abort the
process on a refusal).

Modules, one job each: experiment (Experiment, what every master runs), own, libcosim, ssp,
container (the four masters; from Python: run_own, run_libcosim, run_ssp, run_container take an
Experiment and return master.Result), masters (the four by name: MASTERS, RUNNERS),
container_build (build_container, ClosedLoopContainer.fmu), noise (libcosim's known noise,
hidden), settling (settling(res), the figures), monolithic (the reference), figure (the
figure), cli (the command).
"""

from pendulum_fmu.closed_loop.container import run_container
from pendulum_fmu.closed_loop.container_build import build_container
from pendulum_fmu.closed_loop.experiment import Experiment
from pendulum_fmu.closed_loop.libcosim import run_libcosim
from pendulum_fmu.closed_loop.masters import MASTERS, RUNNERS
from pendulum_fmu.closed_loop.monolithic import monolithic
from pendulum_fmu.closed_loop.own import run_own
from pendulum_fmu.closed_loop.settling import settling
from pendulum_fmu.closed_loop.ssp import run_ssp
from pendulum_fmu.master import Result

__all__ = [
    "MASTERS",
    "RUNNERS",
    "Experiment",
    "Result",
    "build_container",
    "monolithic",
    "run_container",
    "run_libcosim",
    "run_own",
    "run_ssp",
    "settling",
]
