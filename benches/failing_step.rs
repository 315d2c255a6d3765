//! The worst-case cost of a failing `fmi2DoStep` (issue 12's promise that no
//! call hangs, with a figure): the hard regimes of `tests/test_stiff.py` and
//! `tests/c_api_fmi2_stepping.rs` whose step cannot be finished, through the
//! exported C API. CPU time of this thread, best of several rounds; the
//! integrator's work comes from the FMU's log at termination. Prints
//! figures; asserts only that each step ends in `fmi2Discard`.
//!
//! Run: `cargo bench --bench failing_step`.

use fmu_runtime::solver::MAX_STEPS_PER_CALL;
use fmu_test_support::bench::{cpu_seconds, pin_to_one_cpu};
use fmu_test_support::fmi2_functions;
use fmu_test_support::harness::fmi2::{
    Fmu, LoadedFmu, fmi2CoSimulation, fmi2LastSuccessfulTime, fmi2Status,
};
use inverted_pendulum::fmu::InvertedPendulum;

const ROUNDS: usize = 5;

/// One failing case: what is set before initialization, the tolerance, and
/// the step that cannot be finished.
struct Case {
    name: &'static str,
    reals: &'static [(&'static str, f64)],
    solver: i32,
    tolerance: f64,
    step: f64,
}

const CASES: [Case; 5] = [
    Case {
        name: "stiff friction b = 1e5, Dormand-Prince, one 1e4 s step (test_stiff)",
        reals: &[("b", 1e5), ("v", 1.0)],
        solver: 1,
        tolerance: 1e-8,
        step: 1e4,
    },
    Case {
        name: "the same with RK4 at fixedStep 1 us (test_stiff)",
        reals: &[("b", 1e5), ("v", 1.0), ("fixedStep", 1e-6)],
        solver: 2,
        tolerance: 1e-8,
        step: 1e4,
    },
    Case {
        name: "rigid friction b = 1e6, tolerance 1e-6, one 10 s step (c_api_fmi2_stepping)",
        reals: &[("b", 1e6), ("v", 1.0)],
        solver: 1,
        tolerance: 1e-6,
        step: 10.0,
    },
    Case {
        name: "Rosenbrock23 at b = 1e5, tolerance 1e-9, one 5 s step (its order-2 steps)",
        reals: &[("b", 1e5), ("v", 1.0), ("theta", 2.5)],
        solver: 3,
        tolerance: 1e-9,
        step: 5.0,
    },
    Case {
        name: "a cart alone (m = 0) under F = 1e15 N: the state diverges (c_api_fmi2_stepping)",
        reals: &[("m", 0.0), ("F", 1e15)],
        solver: 1,
        tolerance: 1e-9,
        step: 10.0,
    },
];

fn instance(fmu: &'static LoadedFmu, case: &Case) -> Fmu {
    let f = fmu.instance("failing", fmi2CoSimulation, true);
    for (name, value) in case.reals {
        assert_eq!(
            f.set_real(&[fmu.vr(name)], &[*value]),
            fmi2Status::fmi2OK,
            "{name}"
        );
    }
    assert_eq!(
        f.set_integer(&[fmu.vr("solver")], &[case.solver]),
        fmi2Status::fmi2OK
    );
    f.init_with(Some(case.tolerance), 0.0, None);
    f
}

/// The integrator's work as the FMU logs it when the instance terminates.
fn logged_work(f: &Fmu) -> String {
    f.terminate();
    f.records()
        .into_iter()
        .filter_map(|r| {
            r.message
                .split_once("the integrator's work: ")
                .map(|(_, w)| w.to_string())
        })
        .next_back()
        .unwrap_or_default()
}

fn main() {
    let fmu: &'static LoadedFmu = Box::leak(Box::new(LoadedFmu::of::<InvertedPendulum>(
        fmi2_functions!(inverted_pendulum::fmi2_api),
    )));
    match pin_to_one_cpu() {
        Some(cpu) => println!("(pinned to CPU {cpu}; CPU time, best of {ROUNDS} rounds)"),
        None => println!("(not pinned; CPU time, best of {ROUNDS} rounds)"),
    }
    println!("| failing fmi2DoStep | CPU time | where it stopped | the integrator's work |");
    println!("|---|---:|---:|---|");
    let (mut worst, mut per_step): (f64, f64) = (0.0, 0.0);
    for case in &CASES {
        let mut best = f64::INFINITY;
        let mut last = None;
        for _ in 0..ROUNDS {
            let f = instance(fmu, case);
            let mut status = fmi2Status::fmi2OK;
            let s = cpu_seconds(&mut || status = f.do_step(0.0, case.step));
            assert_eq!(
                status,
                fmi2Status::fmi2Discard,
                "{}: {:?}",
                case.name,
                f.records()
            );
            best = best.min(s);
            last = Some(f);
        }
        let f = last.expect("ROUNDS > 0");
        let (_, t) = f.real_status(fmi2LastSuccessfulTime);
        let work = logged_work(&f);
        let steps: f64 = work
            .split_once(" internal steps")
            .and_then(|(n, _)| n.parse().ok())
            .unwrap_or(f64::NAN);
        println!(
            "| {} | {:.2} ms | t = {t:.3e} s | {work} |",
            case.name,
            best * 1e3
        );
        worst = worst.max(best);
        // Per step only where the steps outweigh the call's fixed cost.
        if steps >= 100.0 {
            per_step = per_step.max(best / steps);
        }
    }
    println!("worst case measured: {:.2} ms", worst * 1e3);
    println!(
        "a call that spent the whole budget of {MAX_STEPS_PER_CALL} internal steps at the costliest step above (of the cases with 100 steps or more: {:.2} us): {:.1} ms",
        per_step * 1e6,
        per_step * f64::from(MAX_STEPS_PER_CALL) * 1e3
    );
}
