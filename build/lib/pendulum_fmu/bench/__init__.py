"""Benchmarks: they print figures and assert nothing (`pendulum-fmu bench ...`).

accuracy   the FMU against the independent reference, through fmpy
fmpy       fmpy's own per-step overhead
stiff      the explicit pair against the Rosenbrock method on stiff settings
coupling   the closed loop's coupling error under the masters
sweep      runs per second of a sweep, plain and on Dask
"""
