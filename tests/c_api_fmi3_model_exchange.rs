//! FMI 3.0 Model Exchange (FMI 3.0.2, 3.2) and the derivatives of both
//! interfaces through the exported C API, against `fmu_test_support::reference`
//! (model.md's equations written out again):
//!
//! - 4 continuous states, 1 event indicator, as the XML says;
//! - the state derivatives at arbitrary states are the reference's;
//! - the event indicator is phiMax - |phi|, and a state past the bound makes
//!   `fmi3UpdateDiscreteStates` end the simulation;
//! - directional derivatives at the upright equilibrium are the tutorial's
//!   A and B, and adjoint derivatives are their transpose products.

mod common3;

use std::f64::consts::PI;

use common3::*;
use fmi3Status::*;
use fmu_test_support::reference::{TUTORIAL, linear_model, phi, rhs};

const STATES: [&str; 4] = ["x", "v", "theta", "omega"];
const DERIVATIVES: [&str; 4] = ["der(x)", "a", "der(theta)", "alpha"];
const KNOWNS: [&str; 5] = ["x", "v", "theta", "omega", "F"];

/// A Model Exchange instance in Continuous-Time Mode, with `phiMax`.
fn continuous(phi_max: f64) -> Fmu3 {
    let f = PENDULUM3.model_exchange("me");
    f.set(&["phiMax"], &[phi_max]);
    f.init();
    let (s, d) = f.update_discrete_states();
    assert_eq!(s, fmi3OK);
    assert!(!d.unwrap().terminate_simulation);
    assert_eq!(f.enter_continuous_time_mode(), fmi3OK);
    f
}

#[test]
fn the_counts_are_those_of_the_model_description() {
    let f = PENDULUM3.model_exchange("counts");
    let ((sx, nx), (sz, nz)) = f.numbers();
    assert_eq!((sx, sz), (fmi3OK, fmi3OK));
    let xml = &PENDULUM3.description;
    assert_eq!(
        (nx, nz),
        (xml.derivatives.len(), xml.event_indicators.len())
    );
    assert_eq!((nx, nz), (4, 1));
    assert_eq!(xml.event_indicators[0].value_reference, vr3("phiMargin"));
}

#[test]
fn derivatives_and_indicator_are_the_reference() {
    let f = continuous(0.5);
    for (k, s) in [
        [0.0, 0.0, PI, 0.0],
        [0.3, -1.2, 2.0, 4.0],
        [-2.0, 0.5, PI + 0.4, -3.0],
    ]
    .into_iter()
    .enumerate()
    {
        let force = 10.0 * k as f64 - 7.0;
        assert_eq!(f.set_time(0.1 * k as f64), fmi3OK);
        assert_eq!(f.set_continuous_states(&s), fmi3OK);
        assert_eq!(f.set_f64(&[vr3("F")], &[force]), fmi3OK);
        let mut dx = [f64::NAN; 4];
        assert_eq!(f.derivatives_into(&mut dx), fmi3OK);
        let want = rhs(&TUTORIAL, s, force);
        for i in 0..4 {
            let d = (dx[i] - want[i]).abs();
            assert!(
                d <= 1e-12 * want[i].abs().max(1.0),
                "{s:?}: d{} {d:e}",
                STATES[i]
            );
        }
        let mut z = [f64::NAN];
        assert_eq!(f.event_indicators_into(&mut z), fmi3OK);
        assert!(
            (z[0] - (0.5 - phi(s[2]).abs())).abs() < 1e-15,
            "{z:?} at {s:?}"
        );
    }
}

#[test]
fn a_state_past_the_bound_ends_the_simulation_at_the_event() {
    let f = continuous(0.5);
    assert_eq!(f.set_continuous_states(&[0.0, 0.0, PI + 0.6, 0.0]), fmi3OK);
    let mut z = [f64::NAN];
    assert_eq!(f.event_indicators_into(&mut z), fmi3OK);
    assert!(z[0] < 0.0, "{z:?}");
    assert_eq!(f.enter_event_mode(), fmi3OK);
    let (s, d) = f.update_discrete_states();
    assert_eq!(s, fmi3OK);
    let d = d.unwrap();
    assert!(d.terminate_simulation && !d.need_update, "{d:?}");
    assert_eq!(f.terminate(), fmi3OK);
}

#[test]
fn directional_and_adjoint_derivatives_are_the_linear_model() {
    let want = linear_model(&TUTORIAL);
    let f = continuous(PI);
    assert_eq!(f.set_continuous_states(&[0.0, 0.0, PI, 0.0]), fmi3OK);
    let (unknowns, knowns) = (vrs3(&DERIVATIVES), vrs3(&KNOWNS));
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs() + 1e-12;
    let unit = |n: usize, k: usize| -> Vec<f64> { (0..n).map(|i| (i == k) as u8 as f64).collect() };
    for j in 0..5 {
        let column = f.directional(&unknowns, &knowns, &unit(5, j));
        for (i, (got, row)) in column.iter().zip(&want).enumerate() {
            assert!(close(*got, row[j]), "J[{i}][{j}] = {got}");
        }
    }
    for (i, row) in want.iter().enumerate() {
        let adjoint = f.adjoint(&unknowns, &knowns, &unit(4, i));
        for (j, (got, w)) in adjoint.iter().zip(row).enumerate() {
            assert!(close(*got, *w), "(J^T e{i})[{j}] = {got}");
        }
    }
    // The transpose products agree for any seeds: w^T (J s) = (w^T J) s.
    let (s, w) = ([0.3, -1.0, 2.0, 0.5, 4.0], [1.5, -0.2, 0.7, 3.0]);
    let js = f.directional(&unknowns, &knowns, &s);
    let wj = f.adjoint(&unknowns, &knowns, &w);
    let lhs: f64 = w.iter().zip(&js).map(|(a, b)| a * b).sum();
    let rhs_: f64 = wj.iter().zip(&s).map(|(a, b)| a * b).sum();
    assert!(
        (lhs - rhs_).abs() <= 1e-12 * lhs.abs().max(1.0),
        "{lhs} vs {rhs_}"
    );
}
