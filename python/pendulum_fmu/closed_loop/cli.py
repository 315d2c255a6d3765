"""`pendulum-fmu closed-loop`: the closed loop under one master or all four (see
pendulum_fmu.closed_loop).

Every argument is checked before a master runs: the steps and lengths finite and > 0, the
parameters (--param, --fmax, --phi-max) by their declared types and bounds, then offered to
the FMUs themselves (pendulum_fmu.admission), so a master is never handed a set-up its FMUs
refuse (libcosim would abort the process).  A refused argument: one line on stderr, exit 2.
A run that a master ends early (a step refused, the pendulum fell past phiMax): its status
and message, the CSV of the part that ran, exit 1.
"""

from __future__ import annotations

import argparse
import sys
import warnings

import numpy as np

from pendulum_fmu import argtypes, extras, paths
from pendulum_fmu.admission import check_accepted
from pendulum_fmu.experiments import MAX_STEPS, THETA0

MASTER_CHOICES = ("own", "libcosim", "container", "ssp", "all")


def configure(ap):
    import pendulum_fmu.closed_loop as package

    ap.description = package.__doc__ + "\n" + __doc__
    ap.formatter_class = argparse.RawDescriptionHelpFormatter
    ap.add_argument("--master", choices=MASTER_CHOICES, default="own")
    ap.add_argument(
        "--h", type=argtypes.positive, default=1e-3, help="communication step [s] (default 1e-3)"
    )
    ap.add_argument(
        "--t-end", type=argtypes.positive, default=10.0, help="run length [s] (default 10)"
    )
    ap.add_argument("--derivatives", action="store_true", help="own master: exchange derivatives")
    ap.add_argument(
        "--coupling",
        choices=("jacobi", "gauss-seidel"),
        default=None,
        help="own master (default jacobi)",
    )
    ap.add_argument(
        "--lagged",
        action="store_true",
        help="own master: sample all outputs before setting inputs (libcosim's way)",
    )
    ap.add_argument("--fmax", default=None, metavar="N", help="controller force limit Fmax [N]")
    ap.add_argument("--phi-max", default=None, metavar="RAD", help="pendulum bound phiMax [rad]")
    argtypes.add_param_option(
        ap, help="a parameter of the pendulum or the controller, by name (repeatable)"
    )
    ap.add_argument(
        "--out",
        type=argtypes.path,
        default=paths.results_dir(),
        help="output folder (default: results/)",
    )


def _parameters(a, pendulum, controller):
    """(pendulum's, controller's) parameters from --param, --phi-max, --fmax, each checked
    by its declared type and bounds; UsageError otherwise."""
    from pendulum_fmu.fmu import Model

    dp = argtypes.declared(Model(pendulum, extract_archive=False))
    dc = argtypes.declared(Model(controller, extract_archive=False))
    # each name is looked up in both FMUs (their parameter names do not overlap), so that an
    # unknown one is refused with the parameters of both
    argtypes.parse_params(a.param, {**dp, **dc})
    pp = argtypes.parse_params([it for it in a.param if it[0] in dp], dp)
    cp = argtypes.parse_params([it for it in a.param if it[0] not in dp], dc)
    for flag, text, decl, into in (
        ("--phi-max", a.phi_max, dp["phiMax"], pp),
        ("--fmax", a.fmax, dc["Fmax"], cp),
    ):
        if text is not None:
            if decl.name in into:
                raise argtypes.UsageError(
                    flag, text, f"{decl.name} given once (it is also in --param)"
                )
            into[decl.name] = decl.parse(text, flag)
    return pp, cp


def _given(a) -> str:
    items = [f"{n}={v}" for n, v in a.param]
    items += [f"phiMax={a.phi_max}"] if a.phi_max is not None else []
    items += [f"Fmax={a.fmax}"] if a.fmax is not None else []
    return " ".join(items)


def _check_steps(a):
    """--t-end a whole number of --h steps (a run stops at the last whole step: 0.999 s for
    --h 0.003 --t-end 1), and not more than MAX_STEPS of them."""
    if a.t_end < a.h:
        raise argtypes.UsageError("--t-end", a.t_end, f"a run length >= --h = {a.h:g} s")
    n = a.t_end / a.h
    if n > MAX_STEPS:
        raise argtypes.UsageError(
            "--t-end", a.t_end, f"at most {MAX_STEPS} steps of --h = {a.h:g} s"
        )
    if abs(n - round(n)) > 1e-9 * n:
        k = max(1, int(n))
        raise argtypes.UsageError(
            "--t-end",
            a.t_end,
            f"a whole number of --h = {a.h:g} s steps (e.g. {k * a.h:.12g} or "
            f"{(k + 1) * a.h:.12g})",
        )


def _check_own_options(a):
    """--derivatives, --coupling and --lagged are options of our own master: refused with a
    master that does not have them (they were silently ignored)."""
    given = [
        flag
        for flag, on in (
            ("--derivatives", a.derivatives),
            ("--coupling", a.coupling is not None),
            ("--lagged", a.lagged),
        )
        if on
    ]
    if given and a.master not in ("own", "all"):
        raise argtypes.UsageError(
            given[0],
            "on" if given[0] != "--coupling" else a.coupling,
            f"only with --master own (or all); {a.master} has its own coupling",
        )
    a.coupling = a.coupling or "jacobi"


def check(a, masters):
    """Every check of the command line; returns (pendulum's, controller's) parameters."""
    from pendulum_fmu.closed_loop.ssp import SSP_STEP

    _check_steps(a)
    _check_own_options(a)
    if "ssp" in masters and abs(a.h - SSP_STEP) > 1e-15:
        raise argtypes.UsageError(
            "--h", a.h, f"{SSP_STEP:g} with --master {a.master} (the SSD's baseStepSize)"
        )
    if a.lagged and a.coupling != "jacobi":
        raise argtypes.UsageError("--lagged", "on", "only with --coupling jacobi")
    argtypes.output_folder(a.out)
    pendulum, controller = paths.pendulum_fmu(), paths.controller_fmu()
    pp, cp = _parameters(a, pendulum, controller)
    if "container" in masters:
        from pendulum_fmu.fmu import Model

        for fmu, values in ((pendulum, pp), (controller, cp)):
            model = Model(fmu, extract_archive=False)
            for name in values:
                if model.type(name) != "Real":
                    raise argtypes.UsageError(
                        "--param", name, f"Real parameters with --master {a.master}"
                    )
    if pp or cp:
        given = _given(a)
        check_accepted(pendulum, {"theta": THETA0, **pp}, "--param", given, stop=a.t_end)
        check_accepted(controller, cp, "--param", given, stop=a.t_end)
    return pp, cp


def command(a) -> int:
    from pendulum_fmu.closed_loop.experiment import Experiment
    from pendulum_fmu.closed_loop.figure import plot
    from pendulum_fmu.closed_loop.masters import MASTERS, RUNNERS
    from pendulum_fmu.closed_loop.monolithic import monolithic
    from pendulum_fmu.closed_loop.noise import NOISE_NOTE
    from pendulum_fmu.closed_loop.settling import settling

    masters = MASTERS if a.master == "all" else (a.master,)
    needed = [paths.pendulum_fmu(), paths.controller_fmu()]
    problem = paths.missing(*needed, *([paths.ssp_file()] if "ssp" in masters else []))
    if problem:
        print(f"{a.prog}: {problem}", file=sys.stderr)
        return 2
    pp, cp = check(a, masters)
    exp = Experiment(h=a.h, t_end=a.t_end, pendulum_params=pp, controller_params=cp)
    results, rc, noise = {}, 0, 0
    for m in masters:
        kw = {}
        if m == "own":
            kw.update(derivatives=a.derivatives, coupling=a.coupling, lagged=a.lagged)
        label = m + (" (derivatives)" if m == "own" and a.derivatives else "")
        try:
            res = RUNNERS[m](exp, **kw)
        except Exception as e:  # a master's own failure: one line, the others still run
            if isinstance(e, ModuleNotFoundError) and extras.missing(e) is not None:
                raise  # an extra not installed: cli.main says which, in one line
            print(f"{a.prog}: master {m} failed: {type(e).__name__}: {e}", file=sys.stderr)
            rc = 1
            continue
        noise += res.info.get("noise", 0)
        print(f"== {label}: status {res.status}" + (f": {res.message}" if res.message else ""))
        if res.status != "ok":
            rc = 1
            print(f"{a.prog}: master {m}: {res.status}: {res.message}", file=sys.stderr)
            if res.failed_at is not None:
                print(
                    f"   failed at t = {res.failed_at:.6g} s; lastSuccessfulTime = "
                    f"{res.last_successful_time}, terminated = {res.terminated}"
                )
        if res.t.size:
            csv = a.out / f"closed_loop_{m}.csv"
            with paths.replacing(csv) as tmp:
                res.write_csv(tmp)
            results[label] = res
            if res.t[-1] >= 4.0:
                s = settling(res)
                print(
                    f"   settling time (2 %) {s['settling_time']:.3f} s after the step, overshoot "
                    f"{s['overshoot_pct']:.2f} %, x({res.t[-1]:g}) = {s['x_final']:.6f} m, "
                    f"max |phi| after 4 s = {s['max_abs_phi_after_4s']:.2e} rad"
                )
            print(f"   wrote {csv}")
    if noise:
        print("note: " + NOISE_NOTE.format(n=noise))
    if results:
        note = ""
        # the reference over the part that ran (a falling, diverging loop took scipy minutes
        # past the FMU's discard), without its overflow warnings (one line per failure)
        end = a.h * round(max(res.t[-1] for res in results.values()) / a.h)
        try:
            with warnings.catch_warnings(), np.errstate(all="ignore"):
                warnings.simplefilter("ignore")
                reference = monolithic(a.h, max(end, a.h), pp, cp)
        except RuntimeError as e:  # the reference integration gave up (a falling pendulum)
            note = f"the monolithic reference gave up ({e})"
            print(f"note: no monolithic reference ({e}): the figure shows no differences")
            reference = None
        png = a.out / "closed_loop.png"
        extra = "".join(f", {k} = {v:g}" for k, v in {**pp, **cp}.items())
        with paths.replacing(png) as tmp:
            plot(results, tmp, reference, extra, note)
        print(f"wrote {png}")
    return rc
