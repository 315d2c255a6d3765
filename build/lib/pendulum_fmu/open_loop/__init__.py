"""The open-loop experiment of the CTMS tutorial "Inverted Pendulum: Simulink Modeling".

Simulates the InvertedPendulum FMU with fmpy.simulate_fmu: an impulse on the cart
approximated by a pulse, F = 1000 N for t in [0, 1 ms) and 0 afterwards (area 1 N s), 10 s,
pendulum starting upright (theta = pi) at rest, 1 ms communication/output interval.

  compute  the run, the CSV's columns and the summary
  figure   the figure (x, phi wrapped in degrees, revolutions)
  cli      `pendulum-fmu open-loop`
"""

from pendulum_fmu.open_loop.compute import simulate, summary, write_csv

__all__ = ["simulate", "summary", "write_csv"]
