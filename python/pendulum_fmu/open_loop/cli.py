"""`pendulum-fmu open-loop`: the open-loop experiment of the CTMS tutorial "Inverted
Pendulum: Simulink Modeling" through fmpy.simulate_fmu.

An impulse on the cart approximated by a pulse, F = 1000 N for t in [0, 1 ms) and 0
afterwards (area 1 N s), 10 s, pendulum starting upright (theta = pi) at rest, 1 ms
communication/output interval.

Writes
  OUT/open_loop.csv   columns time,F,x,v,theta,omega,phi
  OUT/open_loop.png   cart position x, the deviation from upright phi (wrapped, degrees) and
                      the pendulum's revolutions over time
and prints a short summary.  A run that the FMU ends early (fmi2Discard: the pendulum past
phiMax, a step that would need too many internal steps, a state beyond 1e12) or refuses
(fmi2Error) ends with one line on stderr (the FMU's message) and exit status 1; the CSV and
PNG then hold the part that ran.

In the CSV, F at time t is the force applied on [t, t + 1 ms) (the pulse is
1000 N at t = 0 only); x, v, theta, omega, phi are the FMU's outputs at t.

--param NAME=VALUE (repeatable) sets a parameter of the FMU (M, m, b, l, I, g, solver,
fixedStep, phiMax), parsed by its declared type and checked against its declared bounds.

usage: pendulum-fmu open-loop [--fmu PATH] [--out DIR] [--relative-tolerance TOL]
                              [--param NAME=VALUE ...]
"""

from __future__ import annotations

import argparse
import sys

from pendulum_fmu import argtypes, extras, paths
from pendulum_fmu.admission import check_accepted
from pendulum_fmu.fmu import Model


def configure(ap):
    ap.description = __doc__
    ap.formatter_class = argparse.RawDescriptionHelpFormatter
    ap.add_argument(
        "--fmu",
        type=argtypes.pendulum_fmu_file,
        default=paths.pendulum_fmu(),
        help="FMU file (default: %(default)s)",
    )
    ap.add_argument(
        "--out",
        type=argtypes.path,
        default=paths.results_dir(),
        help="output folder (default: %(default)s)",
    )
    ap.add_argument(
        "--relative-tolerance",
        type=argtypes.number(lo=0.0, hi=1.0, lo_open=True, hi_open=True),
        default=None,
        metavar="TOL",
        help="tolerance passed to fmi2SetupExperiment, in (0, 1) (default: the FMU's "
        "DefaultExperiment)",
    )
    argtypes.add_param_option(ap, help="a parameter of the FMU (repeatable)")


def command(a) -> int:
    from fmpy.fmi1 import FMICallException

    from pendulum_fmu.experiments import STOP_TIME, FmuLog
    from pendulum_fmu.open_loop.compute import simulate, summary, write_csv

    fmu = argtypes.check_pendulum_fmu(a.fmu)  # (the default is not parsed by the type)
    out = argtypes.output_folder(a.out)
    csv, png = out / "open_loop.csv", out / "open_loop.png"
    for path in (csv, png):
        argtypes.output_file(path, path.suffix, "--out")
    model = Model(fmu, extract_archive=False)
    params = argtypes.parse_params(a.param, argtypes.declared(model))
    if params and str(model.md.fmiVersion).startswith("2"):  # (admission speaks FMI 2.0; an
        given = " ".join(f"{n}={v}" for n, v in a.param)  # FMI 3.0 refusal is the run's)
        check_accepted(fmu, params, "--param", given, tolerance=a.relative_tolerance)
    log = FmuLog()
    try:
        res = simulate(fmu, a.relative_tolerance, params, logger=log)
    except FMICallException as e:
        print(f"{a.prog}: the FMU refused the run: {log.last() or e}", file=sys.stderr)
        return 1
    t_end = float(res["time"][-1])
    ended_early = t_end < STOP_TIME * (1 - 1e-9)
    with paths.replacing(csv) as tmp:
        write_csv(tmp, res)
    plotted = extras.available("matplotlib")  # the core runs without the extra [plot]
    if plotted:
        from pendulum_fmu.open_loop.figure import plot

        with paths.replacing(png) as tmp:
            plot(tmp, res, "".join(f", {k} = {v:g}" for k, v in params.items()))
    print(summary(res))
    print(f"wrote {csv}")
    print(f"wrote {png}" if plotted else f"not written: {png} ({extras.hint('matplotlib')})")
    if ended_early:
        print(
            f"{a.prog}: the run ended at t = {t_end:.6g} s of {STOP_TIME:g} s: "
            f"{log.last() or 'the FMU discarded the step'} (the files hold the part that ran)",
            file=sys.stderr,
        )
        return 1
    return 0
