"""fmpy's own per-step overhead on the tutorial run (1 ms steps, 10 s: 10000 steps).

Prints, in microseconds per communication step (best of --repeat runs):
  simulate_fmu           fmpy.simulate_fmu, pulse as an input table, all outputs
                         recorded (whole call, and its stepping loop alone)
  FMU2Slave loop         fmu.setReal([F]), fmu.doStep(t, h), fmu.getReal([x, theta])
  raw ctypes loop        the same three calls on preallocated ctypes arrays: the
                         FMU's own cost plus the least Python can add
and the overheads of the first two over the raw loop.  A benchmark, not a test.
"""

from __future__ import annotations

import time
from ctypes import c_double, c_uint

from pendulum_fmu import argtypes, paths
from pendulum_fmu.experiments import INTERVAL as H
from pendulum_fmu.experiments import PULSE_AMPLITUDE, STOP_TIME, pulse_input, simulate
from pendulum_fmu.fmu import Model

N = int(round(STOP_TIME / H))


def bench_simulate_fmu(fmu, solver):
    marks = []

    def step_finished(t, recorder):
        marks.append(time.perf_counter())
        return True

    outputs = Model(fmu, extract_archive=False).names("output")
    t0 = time.perf_counter()
    res = simulate(
        fmu,
        input=pulse_input(),
        start_values={"solver": solver},
        output=outputs,
        step_finished=step_finished,
    )
    t1 = time.perf_counter()
    assert res["time"].size == N + 1
    # the loop alone: from the end of the first step to the end of the last, per step
    return (t1 - t0) / N, (marks[-1] - marks[0]) / (len(marks) - 1)


def _initialized(model, name, solver):
    s = model.instance(name=name)
    s.setup(stop=STOP_TIME)
    s.set(solver=solver)
    s.enter_init()
    s.exit_init()
    return s


def bench_slave(model, solver):
    s = _initialized(model, "bench_slave", solver)
    fmu = s.fmu
    vF, vxth = [model.vr("F")], [model.vr("x"), model.vr("theta")]
    t0 = time.perf_counter()
    for k in range(N):
        t = k * H
        fmu.setReal(vF, [PULSE_AMPLITUDE if k == 0 else 0.0])
        fmu.doStep(t, (k + 1) * H - t)
        fmu.getReal(vxth)
    t1 = time.perf_counter()
    s.close()
    return (t1 - t0) / N


def bench_raw(model, solver):
    s = _initialized(model, "bench_raw", solver)
    c = s.c
    setreal, dostep, getreal = (
        s.fmu._functions[n] for n in ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal")
    )
    vF = (c_uint * 1)(model.vr("F"))
    vxth = (c_uint * 2)(model.vr("x"), model.vr("theta"))
    out = (c_double * 2)()
    pulse, zero = (c_double * 1)(PULSE_AMPLITUDE), (c_double * 1)(0.0)
    t0 = time.perf_counter()
    for k in range(N):
        t = k * H
        setreal(c, vF, 1, pulse if k == 0 else zero)
        if dostep(c, t, (k + 1) * H - t, 1) > 1:
            raise RuntimeError(f"doStep failed at t={t}")
        getreal(c, vxth, 2, out)
    t1 = time.perf_counter()
    s.close()
    return (t1 - t0) / N


def configure(ap):
    ap.add_argument("--fmu", type=argtypes.pendulum_fmu_file, default=paths.pendulum_fmu())
    ap.add_argument("--repeat", type=argtypes.count(1, 100), default=3, help="1 to 100 (default 3)")
    ap.add_argument(
        "--solver",
        type=int,
        default=1,
        choices=(1, 2),
        help="the FMU's solver in this benchmark: 1 = DormandPrince45 (the benchmark's "
        "default; the FMU's own is 5, Automatic), 2 = RK4",
    )


def command(a) -> int:
    import fmpy

    argtypes.check_pendulum_fmu(a.fmu)  # (the default is not parsed by the type)
    model = Model(a.fmu)
    try:
        best = {}
        for _ in range(a.repeat):
            whole, loop = bench_simulate_fmu(a.fmu, a.solver)
            for key, val in (
                ("simulate_fmu", whole),
                ("simulate_fmu loop", loop),
                ("FMU2Slave loop", bench_slave(model, a.solver)),
                ("raw ctypes loop", bench_raw(model, a.solver)),
            ):
                best[key] = min(best.get(key, float("inf")), val)
        us = {k: v * 1e6 for k, v in best.items()}
        solver = {int(i.value): i.name for i in model.vars["solver"].declaredType.items}[a.solver]
        print(
            f"fmpy {fmpy.__version__}, tutorial run, {N} steps of {H * 1e3:g} ms, solver "
            f"{solver}, best of {a.repeat}"
        )
        print(f"  simulate_fmu (whole call)          {us['simulate_fmu']:8.2f} us/step")
        print(f"  simulate_fmu (stepping loop)       {us['simulate_fmu loop']:8.2f} us/step")
        print(f"  FMU2Slave loop (set, doStep, get)  {us['FMU2Slave loop']:8.2f} us/step")
        print(f"  raw ctypes loop (same calls)       {us['raw ctypes loop']:8.2f} us/step")
        raw = us["raw ctypes loop"]
        print(f"  fmpy overhead: simulate_fmu loop   {us['simulate_fmu loop'] - raw:8.2f} us/step")
        print(f"  fmpy overhead: FMU2Slave wrappers  {us['FMU2Slave loop'] - raw:8.2f} us/step")
    finally:
        model.cleanup()
    return 0
