"""Restore a serialized FMU state in a fresh process and continue the run.

usage: python -m support.restore_state --fmu-dir DIR --blob FILE --mode MODE
           --out FILE.npy [--h 1e-3 --t0 2.0 --t1 4.0]

MODE:
  instantiated  fmi2Instantiate, fmi2DeSerializeFMUstate, fmi2SetFMUstate, then doStep
  initialized   instantiate, setupExperiment/enter/exitInitializationMode, then restore
  fmpy          fmpy.simulate_fmu(fmu_state=bytes, start_time=t0, ...) (fmpy's own way)

The continuation does NOT set the input F: it must come from the state.
Writes the recorded (x, v, theta, omega) rows at t0, t0+h, ..., t1 to --out.
"""

import argparse
from pathlib import Path

import numpy as np

from pendulum_fmu.experiments import grid
from pendulum_fmu.fmu import Model


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--fmu-dir", required=True)
    ap.add_argument("--blob", required=True)
    ap.add_argument("--mode", required=True, choices=["instantiated", "initialized", "fmpy"])
    ap.add_argument("--out", required=True)
    ap.add_argument("--h", type=float, default=1e-3)
    ap.add_argument("--t0", type=float, default=2.0)
    ap.add_argument("--t1", type=float, default=4.0)
    a = ap.parse_args(argv)
    blob = Path(a.blob).read_bytes()
    model = Model(None, unzipdir=a.fmu_dir)
    states = model.state_names

    if a.mode == "fmpy":
        import fmpy

        r = fmpy.simulate_fmu(
            a.fmu_dir,
            start_time=a.t0,
            stop_time=a.t1,
            output_interval=a.h,
            fmu_state=blob,
            output=states,
        )
        y = np.column_stack([r[n] for n in states])
        np.save(a.out, y)
        print(f"rows {y.shape[0]}")
        return 0

    s = model.instance()
    if a.mode == "initialized":
        s.init(stop=10.0)
    state = s.deserialize(blob)
    s.set_state(state)
    s.free_state(state)
    g = grid(a.h, a.t1)
    k0 = int(round(a.t0 / a.h))
    y = s.run(g, F=None, start_index=k0)
    s.free()
    np.save(a.out, y)
    print(f"rows {y.shape[0]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
