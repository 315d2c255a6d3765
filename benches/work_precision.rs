//! Work-precision of the integrators through the exported C API: for each
//! `fmi2SetupExperiment` tolerance from 1e-4 to 1e-13 and each error-
//! controlled explicit solver, the CPU time per 1 ms `fmi2DoStep` and the
//! error reached on the tutorial, and the time per step of the closed loop
//! with StateFeedback; beside them the landing Dormand-Prince 5(4) of
//! [`builds::COMMIT`] (every step shortened to land on the 1 ms point) as
//! the baseline, and, when built, the tree before DOP853 ([`TODAY`]). All
//! variants interleaved in one run, best of [`ROUNDS`] rounds, this thread's
//! CPU time, pinned to one CPU. Prints figures; asserts only that the runs
//! succeed.
//!
//! Run: `taskset -c 1 cargo bench --bench work_precision` (add
//! `-- --markdown` for the tables as markdown, `-- --defaults-only` for the
//! three default variants alone). The first run builds the
//! FMUs of this tree and of the baseline commits (minutes).

// Shared with the communication benchmark, which also counts the
// baseline's right-hand sides (`Baseline`).
#[allow(dead_code)]
#[path = "communication/builds.rs"]
mod builds;
#[path = "communication/coupling.rs"]
mod coupling;

use std::f64::consts::{PI, TAU};

use fmu_runtime::solver::{Dop853, Ode, Solver};
use fmu_test_support::bench::{best_ns_per_item, pin_to_one_cpu};
use fmu_test_support::harness::fmi2::{Fmu, LoadedFmu, fmi2Status};
use fmu_test_support::reference;
use nalgebra::Vector4;

use builds::Build;
use coupling::step_closed_loop;

const ROUNDS: usize = 9;
/// s: the tutorial's communication step and stop time.
const H: f64 = 1e-3;
const STOP: f64 = 10.0;
const STEPS: usize = 10_000;
const TOLERANCES: [f64; 10] = [
    1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13,
];
/// The `solver` items compared: Dormand-Prince 5(4) and DOP853.
const SOLVERS: [(&str, i32); 2] = [("DormandPrince45", 1), ("DOP853", 4)];
/// The tree before DOP853 (stepping across with Dormand-Prince 5(4)).
const TODAY: &str = "7d73d3c";

/// One variant: a build, and the tolerance and solver item it is set to
/// (`None`: the FMU's default).
#[derive(Clone, Copy)]
struct Variant {
    name: &'static str,
    build: Build,
    tolerance: Option<f64>,
    solver: Option<i32>,
}

/// A Co-Simulation instance of `fmu`, initialized with `tolerance`, its
/// `solver` set first.
fn started(fmu: &'static LoadedFmu, tolerance: Option<f64>, solver: Option<i32>) -> Fmu {
    let f = fmu.co_simulation("bench");
    if let Some(s) = solver {
        assert_eq!(f.set_integer(&[f.vr("solver")], &[s]), fmi2Status::fmi2OK);
    }
    f.init_with(tolerance, 0.0, Some(STOP));
    f
}

/// The tutorial's pulse: 1000 N over the first millisecond.
fn pulse(t: f64) -> f64 {
    if t < 1e-3 - 1e-12 { 1000.0 } else { 0.0 }
}

/// 1 ms steps to 10 s with input `force(t)` set before each; `each(k, x,
/// theta)` after step k. `Err` names the first step that was not fmi2OK.
fn open_loop(
    f: &Fmu,
    force: impl Fn(f64) -> f64,
    mut each: impl FnMut(usize, [f64; 2]),
) -> Result<(), String> {
    let (vf, out) = ([f.vr("F")], [f.vr("x"), f.vr("theta")]);
    let mut y = [0.0; 2];
    for k in 0..STEPS {
        let t = k as f64 * H;
        f.set_real(&vf, &[force(t)]);
        let status = f.do_step(t, H);
        if status != fmi2Status::fmi2OK {
            return Err(format!("{status:?} at {t} s"));
        }
        f.get_real_into(&out, &mut y);
        each(k, y);
    }
    Ok(())
}

/// The closed loop: the pendulum from theta = pi + 0.1 held by the
/// controller, both stepped at 1 ms for 10 s.
fn closed_loop(v: Variant) {
    let p = v.build.pendulum.co_simulation("bench");
    if let Some(s) = v.solver {
        assert_eq!(p.set_integer(&[p.vr("solver")], &[s]), fmi2Status::fmi2OK);
    }
    p.set(&["theta"], &[PI + 0.1]);
    p.init_with(v.tolerance, 0.0, Some(STOP));
    let c = started(v.build.controller, None, None);
    step_closed_loop(&p, &c, STEPS, H);
}

/// The tutorial's max error in x and theta over every communication point,
/// or how the run failed.
fn tutorial_error(v: Variant, reference: &[[f64; 4]]) -> Result<f64, String> {
    let f = started(v.build.pendulum, v.tolerance, v.solver);
    let mut err: f64 = 0.0;
    open_loop(&f, pulse, |k, y| {
        let r = reference[k];
        err = err.max((y[0] - r[0]).abs()).max((y[1] - r[2]).abs());
    })?;
    Ok(err)
}

/// The tutorial's states after each 1 ms step: DOP853 at tolerance 1e-14
/// landing on every point, on test-support's right-hand side (written apart
/// from the FMU's), the force held over each step as the FMU sees it.
fn tight_reference() -> Vec<[f64; 4]> {
    let mut solver = Solver::Dop853(Dop853::new(1e-14, 1e-14));
    let (mut t, mut y) = (0.0, Vector4::new(0.0, 0.0, PI, 0.0));
    (0..STEPS)
        .map(|k| {
            let force = pulse(k as f64 * H);
            let mut rhs = Ode(|_t: f64, s: &Vector4<f64>| {
                let d = reference::rhs(&reference::TUTORIAL, [s[0], s[1], s[2], s[3]], force);
                Vector4::new(d[0], d[1], d[2], d[3])
            });
            // A new force: the integrator starts afresh from the point.
            solver.invalidate();
            let t_end = (k + 1) as f64 * H;
            solver
                .advance(&mut rhs, &mut t, &mut y, t_end)
                .expect("the reference run");
            t = t_end;
            [y[0], y[1], y[2], y[3]]
        })
        .collect()
}

/// The machine's load averages (1, 5, 15 min), as uptime prints them.
fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

fn tolerance_name(t: Option<f64>) -> String {
    t.map_or("default".into(), |t| format!("{t:.0e}"))
}

fn main() {
    let markdown = std::env::args().any(|a| a == "--markdown");
    // Only the defaults (the baseline, the tree before DOP853, this tree):
    // the comparison of today's and this tree's defaults, quickly.
    let defaults_only = std::env::args().any(|a| a == "--defaults-only");
    let base = builds::at_commit(builds::COMMIT, "landing DP5 (baseline)")
        .unwrap_or_else(|e| panic!("the baseline {}: {e}", builds::COMMIT));
    let today = builds::at_commit(TODAY, "stepping across, DP5 (before DOP853)")
        .map_err(|e| eprintln!("!! no build of {TODAY} ({e}): without it"))
        .ok();
    let new = builds::current().unwrap_or_else(|e| panic!("this tree's FMUs: {e}"));
    let pinned = pin_to_one_cpu();
    let reference = tight_reference();
    // Beside it test-support's RK4 at 10 us (whose rounding, a million
    // steps amplified by the unstable pendulum, is what it differs by).
    let rk4 = reference::pulse_response(STEPS, 100);
    let reference_error = reference
        .iter()
        .zip(&rk4)
        .map(|(a, b)| (a[0] - b[0]).abs().max((a[2] - b[2]).abs()))
        .fold(0.0, f64::max);

    let baseline = Variant {
        name: base.name,
        build: base,
        tolerance: None,
        solver: None,
    };
    let mut variants = vec![baseline];
    variants.extend(today.map(|b| Variant {
        name: "DP5 across, before DOP853",
        build: b,
        tolerance: None,
        solver: None,
    }));
    variants.push(Variant {
        name: "this tree, default solver",
        build: new,
        tolerance: None,
        solver: None,
    });
    let fixed = variants.len();
    for tol in TOLERANCES.iter().copied().filter(|_| !defaults_only) {
        for (name, item) in SOLVERS {
            variants.push(Variant {
                name,
                build: new,
                tolerance: Some(tol),
                solver: Some(item),
            });
        }
    }

    // The runs that fail (a tolerance below what rounding allows) are
    // reported, not timed.
    let mut failed = vec![];
    let mut errors = vec![];
    variants.retain(|&v| match tutorial_error(v, &reference) {
        Ok(e) => {
            errors.push(e);
            true
        }
        Err(why) => {
            failed.push(format!(
                "{} at {}: {why}",
                v.name,
                tolerance_name(v.tolerance)
            ));
            false
        }
    });
    println!(
        "Work-precision, CPU time per 1 ms fmi2DoStep through the exported C API, best of {ROUNDS} interleaved rounds of 10 s ({}; load {} before):",
        pinned.map_or("not pinned".into(), |c| format!("pinned to CPU {c}")),
        load()
    );
    let tutorial = best_ns_per_item(ROUNDS, &variants, STEPS, |v| {
        let f = started(v.build.pendulum, v.tolerance, v.solver);
        open_loop(&f, pulse, |_, _| {}).expect("as before");
    });
    let load_tutorial = load();
    let closed = best_ns_per_item(ROUNDS, &variants, STEPS, closed_loop);
    let load_closed = load();
    let sine = best_ns_per_item(ROUNDS, &variants[..fixed], STEPS, |v| {
        let f = started(v.build.pendulum, v.tolerance, v.solver);
        open_loop(&f, |t| (TAU * t).sin(), |_, _| {}).expect("the sine input");
    });
    let load_sine = load();

    let (b_tut, b_closed, b_sine) = (tutorial[0], closed[0], sine[0]);
    let cell = |ns: f64, base: f64| format!("{ns:.0} ns ({:.2}x)", ns / base);
    println!(
        "(the tutorial measured at load {load_tutorial}, the closed loop at {load_closed}, F = sin(2 pi t) at {load_sine}; errors against DOP853 at 1e-14 landing at every point, which differs from RK4 at 10 us by {reference_error:.1e})"
    );
    if markdown {
        println!();
        println!(
            "| variant | tolerance | tutorial, per step | its error | closed loop, per step | F = sin(2 pi t), per step |"
        );
        println!("|---|---|---:|---:|---:|---:|");
    }
    for (i, v) in variants.iter().enumerate() {
        let sine_cell = sine.get(i).map_or("-".into(), |&s| cell(s, b_sine));
        let row = [
            v.name.to_string(),
            tolerance_name(v.tolerance),
            cell(tutorial[i], b_tut),
            format!("{:.1e}", errors[i]),
            cell(closed[i], b_closed),
            sine_cell,
        ];
        if markdown {
            println!("| {} |", row.join(" | "));
        } else {
            println!(
                "  {:<28} {:>8} tutorial {:>16}  error {:>8}  closed loop {:>16}  sine {:>16}",
                row[0], row[1], row[2], row[3], row[4], row[5]
            );
        }
    }
    for why in &failed {
        println!("  failed: {why}");
    }
    // The cheapest at each accuracy: for each tolerance, the solver whose
    // tutorial reached an error no larger for less time.
    println!();
    println!("Cheapest solver reaching at most the error of each row (tutorial; closed loop):");
    for (i, v) in variants.iter().enumerate().skip(fixed) {
        let reaching: Vec<usize> = (fixed..variants.len())
            .filter(|&j| errors[j] <= errors[i])
            .collect();
        let best = |cost: &[f64]| {
            reaching
                .iter()
                .copied()
                .min_by(|&a, &b| cost[a].total_cmp(&cost[b]))
                .map(|j| {
                    format!(
                        "{} at {}",
                        variants[j].name,
                        tolerance_name(variants[j].tolerance)
                    )
                })
                .unwrap_or_default()
        };
        println!(
            "  {} at {} (error {:.1e}): {}; {}",
            v.name,
            tolerance_name(v.tolerance),
            errors[i],
            best(&tutorial),
            best(&closed)
        );
    }
}
