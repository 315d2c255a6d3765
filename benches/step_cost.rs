//! The bare step of each explicit error-controlled method against its
//! right-hand sides, no FMI layer: the integrator's own cost. Prints
//! figures; asserts nothing. Run: `cargo bench --bench step_cost`.
//!
//! The step is timed over the free motion after the tutorial's pulse (10 s,
//! the FMU's local tolerance), the right-hand side over the states that run
//! passes through, each evaluation waiting for the one before as a step's
//! stages do, both as CPU time of this thread pinned to one CPU, all
//! interleaved, best of several rounds.

use std::f64::consts::PI;
use std::hint::black_box;

use fmu_runtime::solver::{Dop853, DormandPrince45, Ode, Solver};
use fmu_test_support::bench::{best_of_interleaved, pin_to_one_cpu};
use inverted_pendulum::fmu::{DOP853_LOCAL_TOLERANCE, LOCAL_TOLERANCE};
use inverted_pendulum::pendulum::{self, Parameters, State};

const ROUNDS: usize = 15;
/// The default experiment's tolerance.
const TOLERANCE: f64 = 1e-9;

/// The state after the tutorial's pulse (1000 N over 1 ms), near enough.
fn after_pulse() -> State {
    State::new(9.1e-4, 1.818, PI + 2.27e-3, 4.545)
}

/// A method: its name, its right-hand sides per step (after the first, FSAL),
/// and the integrator at the FMU's local tolerance.
struct Method {
    name: &'static str,
    stages: usize,
    /// The fraction of the tolerance its steps are held to.
    local: f64,
    /// The integrator with this relative and absolute tolerance.
    new: fn(f64) -> Solver<State>,
}

impl Method {
    /// The integrator at the FMU's local tolerance: `local` of [`TOLERANCE`].
    fn solver(&self) -> Solver<State> {
        let local = TOLERANCE * self.local;
        (self.new)(local)
    }
}

const METHODS: [Method; 2] = [
    Method {
        name: "Dormand-Prince 5(4)",
        stages: 6,
        local: LOCAL_TOLERANCE,
        new: |tol| Solver::DormandPrince45(DormandPrince45::new(tol, tol)),
    },
    Method {
        name: "DOP853",
        stages: 12,
        local: DOP853_LOCAL_TOLERANCE,
        new: |tol| Solver::Dop853(Dop853::new(tol, tol)),
    },
];

/// Integrates the free motion for 10 s with `solver`; `on_rhs` sees every
/// state the right-hand side is evaluated at.
fn free_motion(mut solver: Solver<State>, p: &Parameters, mut on_rhs: impl FnMut(&State)) -> State {
    let (mut t, mut y) = (0.0, after_pulse());
    let mut f = Ode(|_t: f64, y: &State| {
        on_rhs(y);
        pendulum::derivatives(p, y, 0.0)
    });
    solver
        .advance(&mut f, &mut t, &mut y, 10.0)
        .expect("10 s within the step budget");
    y
}

fn main() {
    let p = Parameters::default();
    match pin_to_one_cpu() {
        Some(cpu) => {
            println!("(pinned to CPU {cpu}; CPU time, best of {ROUNDS} interleaved rounds)")
        }
        None => println!("(not pinned; CPU time, best of {ROUNDS} interleaved rounds)"),
    }
    for m in &METHODS {
        let mut states = Vec::new();
        free_motion(m.solver(), &p, |y| states.push(*y));
        // HINIT's two right-hand sides at the start, then `stages` per step.
        let steps = (states.len() - 2) / m.stages;
        println!(
            "{}, 10 s of free motion at tolerance {TOLERANCE:e} x {:.4}: \
             {steps} steps (accepted and rejected), {} right-hand sides",
            m.name,
            m.local,
            states.len()
        );
        let mut integrate = || {
            black_box(free_motion(m.solver(), &p, |_| {}));
        };
        // Each evaluation waits for the one before, as the stages of a step
        // do (`+ d * 0.0` is a true dependency: the compiler may not drop it).
        let mut rhs = || {
            let mut d = State::zeros();
            for s in &states {
                d = pendulum::derivatives(&p, &(*s + d * 0.0), 0.0);
            }
            black_box(d);
        };
        let [run, all_rhs] = best_of_interleaved(ROUNDS, &mut [&mut integrate, &mut rhs])[..]
        else {
            unreachable!()
        };
        let step_ns = run * 1e9 / steps as f64;
        let rhs_ns = all_rhs * 1e9 / states.len() as f64;
        let stages_ns = m.stages as f64 * rhs_ns;
        println!("  one right-hand side (sincos, the 2x2 solve):   {rhs_ns:>7.1} ns");
        println!("  {} right-hand sides: {stages_ns:>7.1} ns", m.stages);
        println!(
            "  one step (its right-hand sides, error estimate, controller): {step_ns:>7.1} ns = {:.2}x its right-hand sides",
            step_ns / stages_ns
        );
    }
}
