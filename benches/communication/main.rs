//! The cost of a communication step through the exported C API, this tree's
//! FMUs (stepping across communication points) beside the baseline's
//! (landing on every one, [`builds::COMMIT`]), measured in the same run:
//! CPU time of this thread, the variants interleaved, best of several
//! rounds. Prints figures; asserts nothing but that the runs succeed.
//!
//! Run: `cargo bench --bench communication` (the first run builds both
//! trees' FMUs, a few minutes). The measurements run pinned to one CPU.

mod builds;
mod coupling;

use std::f64::consts::{PI, TAU};

use fmu_test_support::bench::{best_ns_per_item, pin_to_one_cpu};
use fmu_test_support::harness::fmi2::{Fmu, LoadedFmu, fmi2CoSimulation, fmi2Status};
use fmu_test_support::reference;

use builds::{Baseline, Build};
use coupling::step_closed_loop;

const ROUNDS: usize = 9;
/// s: the tutorial's communication step and stop time.
const H: f64 = 1e-3;
const STOP: f64 = 10.0;
const STEPS: usize = 10_000;

/// A Co-Simulation instance of `fmu`, initialized with `tolerance` (the
/// default when `None`) and stop time `stop`, after `parameters` are set.
fn started(
    fmu: &'static LoadedFmu,
    tolerance: Option<f64>,
    stop: f64,
    parameters: &[(&str, f64)],
) -> Fmu {
    let f = fmu.co_simulation("bench");
    for (name, value) in parameters {
        f.set(&[name], &[*value]);
    }
    f.init_with(tolerance, 0.0, Some(stop));
    f
}

/// The tutorial's run with input `force(t)` and communication step `h`
/// (after a first step `h0`): per step set F, step, get x and theta. The
/// last x and theta, or the first status that was not fmi2OK.
fn open_loop(
    f: &Fmu,
    h0: f64,
    h: f64,
    n: usize,
    force: impl Fn(f64) -> f64,
    mut each: impl FnMut(f64, [f64; 2]),
) {
    let (vf, out) = ([f.vr("F")], [f.vr("x"), f.vr("theta")]);
    let mut y = [0.0; 2];
    let mut t = 0.0;
    for k in 0..=n {
        let step = if k == 0 { h0 } else { h };
        f.set_real(&vf, &[force(t)]);
        let status = f.do_step(t, step);
        assert_eq!(
            status,
            fmi2Status::fmi2OK,
            "step at {t} s: {:?}",
            f.records()
        );
        t += step;
        f.get_real_into(&out, &mut y);
        each(t, y);
    }
}

/// The tutorial's pulse: 1000 N over the first millisecond.
fn pulse(t: f64) -> f64 {
    if t < 1e-3 - 1e-12 { 1000.0 } else { 0.0 }
}

/// The tutorial at 1 ms, 10 s: max |x - x_ref|, |theta - theta_ref| over
/// every communication point, against the independent reference.
fn tutorial_error(fmu: &'static LoadedFmu, tolerance: Option<f64>) -> f64 {
    let reference = reference::tutorial(1);
    let f = started(fmu, tolerance, STOP, &[]);
    let mut err: f64 = 0.0;
    let mut k = 0;
    open_loop(&f, H, H, STEPS - 1, pulse, |_, y| {
        k += 1;
        let r = reference[k].1;
        err = err.max((y[0] - r[0]).abs()).max((y[1] - r[2]).abs());
    });
    err
}

/// The closed loop: the pendulum from theta = pi + 0.1 held by the
/// controller, both stepped at 1 ms for 10 s (pendulum outputs to the
/// controller, its F to the pendulum, one step each).
fn closed_loop(b: Build) -> f64 {
    let p = started(b.pendulum, None, STOP, &[("theta", PI + 0.1)]);
    let c = started(b.controller, None, STOP, &[]);
    step_closed_loop(&p, &c, STEPS, H);
    let mut phi = [0.0];
    p.get_real_into(&[p.vr("phi")], &mut phi);
    phi[0]
}

/// Prints one row per build, with its ratio to the first (the baseline).
fn report(title: &str, builds: &[Build], ns: &[f64]) {
    println!("{title}");
    for (b, t) in builds.iter().zip(ns) {
        println!("  {:<34} {:>8.1} ns   {:.3}x", b.name, t, t / ns[0]);
    }
}

/// The new FMU's right-hand sides as it logs them at termination.
fn logged_right_hand_sides(f: &Fmu) -> u64 {
    f.terminate();
    let records = f.records();
    records
        .iter()
        .rev()
        .find_map(|r| {
            let (_, rest) = r.message.split_once("internal steps, ")?;
            rest.split_whitespace().next()?.parse().ok()
        })
        .unwrap_or_else(|| panic!("no work logged at termination: {records:?}"))
}

/// The table: right-hand sides and CPU time per simulated second against
/// the communication step, for the free motion after the pulse (one 1 ms
/// step with F = 1000 N, then F = 0).
fn table(base: Option<&Baseline>, builds: &[Build], new: Build) {
    println!();
    println!(
        "Per simulated second of the free motion after the pulse, against the communication step:"
    );
    println!(
        "| communication step | RHS, landing ({}) | RHS, across | CPU time, landing | CPU time, across | ratio |",
        builds::COMMIT
    );
    println!("|---:|---:|---:|---:|---:|---:|");
    for h in [1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 1e-1] {
        let n = ((STOP - H) / h).floor() as usize;
        let simulated = H + n as f64 * h;
        let run = |b: Build| {
            let f = started(b.pendulum, None, STOP, &[]);
            open_loop(
                &f,
                H,
                h,
                n,
                |t| if t == 0.0 { 1000.0 } else { 0.0 },
                |_, _| {},
            );
        };
        let ns = best_ns_per_item(ROUNDS, builds, 1, run);
        let per_s = |ns: f64| ns * 1e-6 / simulated;
        // The new FMU's count, from its log (logging on: not timed).
        let f = new.pendulum.instance("count", fmi2CoSimulation, true);
        f.init_with(None, 0.0, Some(STOP));
        open_loop(
            &f,
            H,
            h,
            n,
            |t| if t == 0.0 { 1000.0 } else { 0.0 },
            |_, _| {},
        );
        let new_rhs = logged_right_hand_sides(&f) as f64 / simulated;
        let old_rhs = base.map(|b| count_baseline(b, h, n) as f64 / simulated);
        let (old_ms, new_ms) = match ns.len() {
            2 => (format!("{:.2} ms", per_s(ns[0])), per_s(ns[1])),
            _ => ("-".into(), per_s(ns[0])),
        };
        println!(
            "| {} ms | {} | {:.0} | {} | {:.2} ms | {} |",
            h * 1e3,
            old_rhs.map_or("-".into(), |r| format!("{r:.0}")),
            new_rhs,
            old_ms,
            new_ms,
            match ns.len() {
                2 => format!("{:.3}x", ns[1] / ns[0]),
                _ => "-".into(),
            }
        );
    }
}

/// The baseline's right-hand sides for the table's run, checked to end on
/// the bits of the baseline FMU's own run.
fn count_baseline(base: &Baseline, h: f64, n: usize) -> u64 {
    let (count, bits) = base
        .rhs_count(1000.0, H, 0.0, h, n)
        .unwrap_or_else(|e| panic!("{e}"));
    let f = started(base.build.pendulum, None, STOP, &[]);
    let mut last = [0.0; 2];
    open_loop(
        &f,
        H,
        h,
        n,
        |t| if t == 0.0 { 1000.0 } else { 0.0 },
        |_, y| last = y,
    );
    assert_eq!(
        last.map(f64::to_bits),
        bits,
        "the counting program did not reproduce the baseline FMU's run at h = {h}"
    );
    count
}

fn main() {
    let base = Baseline::load()
        .map_err(|e| eprintln!("!! no baseline ({e}): this tree's figures only"))
        .ok();
    let new = builds::current().unwrap_or_else(|e| panic!("this tree's FMUs: {e}"));
    let mut builds: Vec<Build> = base.iter().map(|b| b.build).collect();
    builds.push(new);
    match pin_to_one_cpu() {
        Some(cpu) => println!("(pinned to CPU {cpu})"),
        None => println!("(not pinned: sched_setaffinity failed)"),
    }
    println!(
        "CPU time per 1 ms fmi2DoStep through the exported C API, best of {ROUNDS} interleaved rounds of 10 s:"
    );
    let ns = best_ns_per_item(ROUNDS, &builds, STEPS, |b| {
        let f = started(b.pendulum, None, STOP, &[]);
        open_loop(&f, H, H, STEPS - 1, pulse, |_, _| {});
    });
    report(
        "the tutorial (pulse, then F = 0; set F, step, get x and theta):",
        &builds,
        &ns,
    );
    let ns = best_ns_per_item(ROUNDS, &builds, STEPS, |b| {
        let f = started(b.pendulum, None, STOP, &[]);
        open_loop(&f, H, H, STEPS - 1, |t| (TAU * t).sin(), |_, _| {});
    });
    report("F = sin(2 pi t), set at every step:", &builds, &ns);
    let ns = best_ns_per_item(ROUNDS, &builds, STEPS, |b| {
        closed_loop(b);
    });
    report(
        "the closed loop with StateFeedback (both FMUs' steps):",
        &builds,
        &ns,
    );

    println!();
    println!(
        "The tutorial's max error in x and theta against the independent reference (RK4 at 10 us):"
    );
    for b in &builds {
        println!(
            "  {:<34} default tolerance {:.1e}, tolerance 1e-10 {:.1e}",
            b.name,
            tutorial_error(b.pendulum, None),
            tutorial_error(b.pendulum, Some(1e-10))
        );
    }
    table(base.as_ref(), &builds, new);
}
