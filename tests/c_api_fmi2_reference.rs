//! The FMU's tutorial run against an independent reference
//! (`fmu_test_support::reference`): the equations of model.md written out
//! again in closed form (Cramer's rule on the 2x2 mass-matrix system) and
//! integrated by a fixed-step RK4, with a step 100 times smaller than the
//! communication step; its own accuracy is checked by Richardson's estimate
//! there. Nothing of `inverted_pendulum::pendulum` or `::solver` is used.

mod common2;

use common2::*;
use fmi2Status::*;

const STEPS: usize = 2000;

fn max_diff(a: &[[f64; 4]], b: &[[f64; 4]], i: usize) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p[i] - q[i]).abs())
        .fold(0.0, f64::max)
}

/// The FMU's run, as [x, v, theta, omega] after each step.
fn fmu_run(solver: &str, fixed_step: Option<f64>) -> Vec<[f64; 4]> {
    let f = pendulum("reference");
    f.set_solver(solver);
    if let Some(h) = fixed_step {
        assert_eq!(f.set_real(&[vr("fixedStep")], &[h]), fmi2OK);
    }
    f.init();
    let run: Vec<[f64; 4]> = f
        .pulse_run(0, STEPS)
        .into_iter()
        .map(|r| [r[0], r[1], r[2], r[3]].map(f64::from_bits))
        .collect();
    assert!(f.errors().is_empty(), "{:?}", f.errors());
    run
}

/// The reference over the first `STEPS` communication steps.
fn reference() -> Vec<[f64; 4]> {
    reference::pulse_response(STEPS, 100)
}

/// Asserts `run` follows the reference to 1e-8 in x and theta and has
/// model.md's state after the pulse (xd = 1.8180 m/s, thd = 4.5451 rad/s);
/// returns the largest difference in theta.
#[track_caller]
fn assert_matches_the_reference(run: &[[f64; 4]], reference: &[[f64; 4]], what: &str) -> f64 {
    let (dx, dth) = (max_diff(run, reference, 0), max_diff(run, reference, 2));
    assert!(dx < 1e-8, "{what}: max |x - x_ref| = {dx:e}");
    assert!(dth < 1e-8, "{what}: max |theta - theta_ref| = {dth:e}");
    for (i, name, published) in [(1, "v", 1.8180), (3, "omega", 4.5451)] {
        let after = run[0][i];
        assert!(
            (after - published).abs() < 5e-5,
            "{what}: {name} after the pulse = {after}"
        );
    }
    dth
}

#[test]
fn dormand_prince_run_matches_the_reference() {
    let run = fmu_run("DormandPrince45", None);
    assert_matches_the_reference(&run, &reference(), "Dormand-Prince");
}

#[test]
fn rk4_run_matches_the_reference() {
    let reference = reference();
    let run = fmu_run("RK4", Some(1e-4));
    let dth = assert_matches_the_reference(&run, &reference, "RK4 at 0.1 ms");
    // With the default fixedStep (1 ms) the error is 10^4 times larger:
    // RK4 is of order 4.
    let coarse = fmu_run("RK4", None);
    let order = (max_diff(&coarse, &reference, 2) / dth).log10();
    assert!((3.7..4.3).contains(&order), "observed order {order}");
}

/// The tolerance of fmi2SetupExperiment controls the error. With 1 ms
/// communication steps the step size, not the tolerance, limits it, so
/// this run communicates every 0.1 s after the pulse and compares at 2 s.
#[test]
fn tolerance_controls_the_error() {
    let reference = reference()[STEPS - 1];
    let err = |tol: f64| {
        let f = pendulum("tolerance");
        f.init_with(Some(tol), 0.0, None);
        assert_eq!(f.set_real(&[vr("F")], &[PULSE]), fmi2OK);
        assert_eq!(f.do_step(0.0, PULSE_END), fmi2OK);
        assert_eq!(f.set_real(&[vr("F")], &[0.0]), fmi2OK);
        let mut t = PULSE_END;
        for k in 0..20 {
            let h = if k < 19 { 0.1 } else { 2.0 - t };
            assert_eq!(f.do_step(t, h), fmi2OK);
            t += h;
        }
        assert!((f.real("time") - 2.0).abs() < 1e-12);
        let v = f.get_real(&[vr("x"), vr("theta")]);
        (v[0] - reference[0]).abs().max((v[1] - reference[2]).abs())
    };
    let (loose, tight) = (err(1e-5), err(1e-11));
    eprintln!("tolerance 1e-5: {loose:e}, 1e-11: {tight:e}");
    assert!(tight < 1e-8, "tolerance 1e-11: {tight:e}");
    assert!(
        loose > 100.0 * tight,
        "tolerance 1e-5: {loose:e} vs 1e-11: {tight:e}"
    );
    assert!(loose < 1e-2, "tolerance 1e-5: {loose:e}");
}
