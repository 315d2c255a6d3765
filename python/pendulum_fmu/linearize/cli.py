"""`pendulum-fmu linearize`: trim and linearise the FMU (see pendulum_fmu.linearize).

usage:
  pendulum-fmu linearize [--fmu target/fmu/InvertedPendulum.fmu] [--out results/linear]
         [--operating-point upright|hanging] [--force F0] [--guess x,v,theta,omega]
         [--param NAME=VALUE ...] [--impulse 1e-3] [--duration 0.5]

  --operating-point  upright (theta = pi, default) or hanging (theta = 0): the
                     default starting guess of the trim
  --force F0         force held during the trim and as the operating input
                     (default 0; a nonzero constant force has no equilibrium,
                     the trim then reports a nonzero residual and a warning)
  --guess            starting guess of the states (x is kept as given)
  --param NAME=VALUE FMU parameter (M, m, b, l, I, g, ...), repeatable, parsed by its
                     declared type and checked against its declared bounds
  --impulse J        area of the test impulse in N s (default 1e-3, not 0)
  --duration T       length of the impulse-response comparison in s (default 0.5, > 2 ms,
                     <= 60 s)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pendulum_fmu import argtypes, paths
from pendulum_fmu.admission import check_accepted
from pendulum_fmu.linearize.compute import GUESSES, PULSE_WIDTH

#: s: the comparison takes 1 ms steps (60 s: 6e4 steps, seconds); the upright linear model's
#: response grows as exp(5.6 t), past 1e300 beyond about 125 s
MAX_DURATION = 60.0


def _guess(text):
    parts = text.split(",")
    if len(parts) != 4:
        raise argtypes.UsageError("", text, "4 finite numbers x,v,theta,omega")
    try:
        return [argtypes.check_number(p, "") for p in parts]
    except argtypes.UsageError:
        raise argtypes.UsageError("", text, "4 finite numbers x,v,theta,omega") from None


def _impulse(text):
    v = argtypes.check_number(text, "")
    if v == 0:
        raise argtypes.UsageError("", text, "a finite number other than 0")
    return v


def configure(ap):
    import pendulum_fmu.linearize as package

    ap.description = package.__doc__ + "\n" + __doc__[__doc__.index("usage:") :]
    ap.formatter_class = argparse.RawDescriptionHelpFormatter
    ap.add_argument(
        "--fmu",
        type=argtypes.arg_type(
            lambda s: argtypes.check_pendulum_fmu(s, "--fmu", fmi2=True), "pendulum_fmu2_file"
        ),
        default=paths.pendulum_fmu(),
        help="the FMI 2.0 pendulum FMU (default: %(default)s)",
    )
    ap.add_argument(
        "--out",
        type=argtypes.path,
        default=paths.results_dir() / "linear",
        help="output folder (default: %(default)s)",
    )
    ap.add_argument("--operating-point", choices=sorted(GUESSES), default="upright")
    ap.add_argument("--force", type=argtypes.finite, default=0.0, metavar="F0")
    ap.add_argument(
        "--guess",
        type=argtypes.arg_type(_guess, "guess"),
        metavar="x,v,theta,omega",
    )
    argtypes.add_param_option(ap)
    ap.add_argument(
        "--impulse", type=argtypes.arg_type(_impulse, "impulse"), default=1e-3, metavar="J"
    )
    ap.add_argument(
        "--duration",
        type=argtypes.number(lo=2 * PULSE_WIDTH, hi=MAX_DURATION, lo_open=True),
        default=0.5,
        help=f"s, in (2 ms, {MAX_DURATION:g} s] (default 0.5; 1 ms steps)",
    )


def command(a) -> int:
    from fmpy.fmi1 import FMICallException

    from pendulum_fmu.fmu import Model
    from pendulum_fmu.linearize import run

    fmu = argtypes.check_pendulum_fmu(a.fmu, fmi2=True)
    argtypes.output_folder(a.out)
    for name in (
        "linear_model.json",
        "linear_model.npz",
        "linear_model.txt",
        "impulse_response.png",
    ):
        argtypes.output_file(a.out / name, Path(name).suffix, "--out")
    params = argtypes.parse_params(a.param, argtypes.declared(Model(fmu, extract_archive=False)))
    if params:
        given = " ".join(f"{n}={v}" for n, v in a.param)
        check_accepted(fmu, params, "--param", given)
    try:
        r = run(fmu, a.out, a.operating_point, a.force, a.guess, params, a.impulse, a.duration)
    except FMICallException as e:
        print(f"{a.prog}: the FMU refused a call: {e} (its message is above)", file=sys.stderr)
        return 1
    return 0 if r["trim"]["converged"] else 1
