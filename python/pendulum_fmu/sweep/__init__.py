"""Parameter sweeps of the InvertedPendulum / StateFeedback FMUs on Dask (dask.distributed).

Each run is one *case*: a flat dict of inputs.  Two modes:

  closed (default)  the closed loop of pendulum_fmu.master (its `run`, Jacobi coupling):
                    pendulum + LQR controller, reference r stepping from 0 to `r` at `r_time`.
  open              the pendulum alone through fmpy.simulate_fmu, as the open-loop job runs
                    it: the tutorial's pulse (`pulse` N for `pulse_width` s; pulse=0: no
                    force) from a given initial condition.

Inputs a case may carry (anything left out takes the default below or the FMU's start value):
  pendulum parameters    the pendulum FMU's parameters (M m b l I g solver fixedStep phiMax)
  controller parameters  the controller FMU's parameters (K1 K2 K3 K4 Nbar Fmax; closed loop)
  initial condition      x0 v0 phi0 omega0      (phi0 = theta0 - pi, the deviation from upright)
  experiment             h t_end tolerance; closed: r r_time phi_tol x_tol; open: pulse pulse_width
  divergence guard       guard (1: on, the default; 0: off), guard_x (100 m), guard_F (N; 0,
                         the default: the case's Fmax when it sets one, else no bound on F)
The parameters and every unit are read from the FMUs' modelDescription.xml.

The runs go to a Dask cluster: a LocalCluster by default (--workers N, one thread each) or a
running scheduler (--scheduler tcp://host:port).  A worker imports everything it runs from
pendulum_fmu.sweep.runs of the installed package (`pip install` the project where the
workers run; a LocalCluster's workers use this environment): the task function run_batch and
the worker plugin FMUCache.  The FMUs travel inside that plugin: each worker writes and
extracts them once, instantiates one pendulum and one controller per worker thread the first
time a run needs them, and every later run on that worker starts with fmi2Reset on those
instances (master.run(instances=...)).  The worker's FMU log messages are captured per
instance.

Workers may come and go during a sweep.  One that joins (or that its nanny restarts) gets the
plugin from the scheduler when it registers and imports it from the installed package.  One
that is stopped tears the plugin down while its task thread may still be inside the FMU: the
run in progress keeps its instances and frees them when it ends (nothing unloads the FMU's
library), and its task is run again on another worker (distributed.Reschedule); one that is
killed loses its tasks, which the scheduler runs again.  The client keeps one row per case,
so a case run twice still gives one row, bitwise the same as a plain loop's.

A run's row has status
  ok        completed
  discard   an FMU ended it with fmi2Discard: for the pendulum, a step ending with
            |phi| > phiMax (the pendulum "fell"), or its fail-fast (a step that would need
            more than 10^4 internal steps, or a state beyond 1e12); the metrics cover the
            run up to there
  diverged  the divergence guard ended it at the first communication point where |x| >
            guard_x or |F| > guard_F; t_reached is that time, the message says why
  failed    fmi2Error/fmi2Fatal, a refused parameter, any exception, or a task that failed
            as a whole (KilledWorker: its workers died under it too often); the message holds
            the exception text and the FMU's own log line(s)
and the sweep always goes on.  Output: a CSV table (one row per run: index, inputs, status,
message, worker, seconds, metrics), written row by row as the runs arrive (appended and
flushed: a client that is lost leaves every row it had), and, for 2-D grids, a heat-map PNG.
--resume continues a sweep from its CSV: the cases already in it are not run again.

Metrics, closed loop: t_reached, x_end, phi_end, F_end, max_abs_phi, max_abs_F, effort (the
  control effort, the integral of F^2 dt over the run, N^2 s),
  settling_time (2 % band: the last time |x - r| > 2 % of |r| after r_time, minus r_time
  (r = 0: a band of 2 % of x_tol); NaN if still outside at the end or the run did not
  complete), caught (status ok and, at the
  end, |phi| < phi_tol and |x - r| < x_tol), digest (SHA-1 of the x, phi, F trajectories: equal
  digests = bitwise-equal runs).
Metrics, open loop: t_reached, x_end, theta_end, phi_end, revolutions, max_abs_x, digest.

Commands (results/ by default; each prints a summary):

  # (a) region of attraction of the LQR loop over phi0 x omega0 (12 x 12, 5 s at 5 ms,
  #     Fmax = 20 N, phiMax = 1.2 rad as the "fell" bound): results/roa.csv, results/roa.png
  pendulum-fmu sweep roa [--n 12] [--phi0 -1.0:1.0] [--omega0 -5:5] [--fmax 20]
  # (b) robustness over pendulum mass m x length l (12 x 12, 0.2 m step at 0.5 s, 5 s at 5 ms):
  #     2 % settling time and the control effort: results/robustness.csv, robustness.png
  pendulum-fmu sweep robustness [--n 12] [--m 0.05:0.8] [--l 0.1:0.6]
  # any sweep: grid axes (a:b:n linspace, or a,b,c), or --sample N random draws (seeded)
  pendulum-fmu sweep run --grid phi0=-0.5:0.5:5 --grid Fmax=10,20,40 --set t_end=4 --name mine
  pendulum-fmu sweep run --mode open --sample 50 --seed 1 --range omega0=-1:1 --range l=0.2:0.5
  #     (a closed loop without phiMax -- the FMU's default pi is no bound -- and without Fmax
  #     lets a falling pendulum drive the cart away: the divergence guard ends such a run at
  #     |x| > 100 m as `diverged`; with --no-guard the FMU's fail-fast ends it as `discard`)
  # common options: --workers 2 | --scheduler tcp://host:port, --out DIR, --traces
  #     (also write every run's trajectory to DIR/<name>_runs/run<i>.csv, for
  #     `pendulum-fmu animate`), --resume (continue from DIR/<name>.csv), --no-guard
  # progress on stderr: runs done of all, runs/s, time left (a bar on a terminal, a line
  #     every 10 % elsewhere); a sweep of one case runs in-process and shows its simulated time

From Python:
  from pendulum_fmu import sweep
  cases = sweep.grid_cases({"phi0": [0.1, 0.2]}, {"omega0": 1.0})
  rows = sweep.run_sweep(cases, workers=2)            # or client=..., scheduler=...
  rows = sweep.run_plain(cases)                       # the same runs one by one, no Dask
  with sweep.RowWriter("s.csv", cases, resume=True) as w:   # rows as they arrive, resumable
      sweep.run_sweep(cases, on_row=w.write, skip=w.done)
"""

from pendulum_fmu.sweep.cases import (
    DEFAULTS,
    METRICS,
    STUDIES,
    grid_cases,
    inputs,
    random_cases,
    resolve,
    study_cases,
)
from pendulum_fmu.sweep.cli import command, configure
from pendulum_fmu.sweep.cluster import local_cluster, prepare_client, run_plain, run_sweep
from pendulum_fmu.sweep.figure import grid_values, heatmap
from pendulum_fmu.sweep.results import RowWriter, read_csv, write_csv, write_traces
from pendulum_fmu.sweep.runs import (
    STATUSES,
    Abandoned,
    FMUCache,
    divergence_guard,
    run_batch,
    run_case,
)
from pendulum_fmu.sweep.study import Study, describe

__all__ = [
    "Abandoned",
    "DEFAULTS",
    "FMUCache",
    "METRICS",
    "STATUSES",
    "STUDIES",
    "Study",
    "describe",
    "command",
    "configure",
    "divergence_guard",
    "grid_cases",
    "grid_values",
    "heatmap",
    "inputs",
    "local_cluster",
    "prepare_client",
    "RowWriter",
    "random_cases",
    "read_csv",
    "resolve",
    "run_batch",
    "run_case",
    "run_plain",
    "run_sweep",
    "study_cases",
    "write_csv",
    "write_traces",
]
