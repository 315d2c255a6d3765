//! FMI 3.0 Co-Simulation through the exported C API (`fmi3DoStep`, FMI
//! 3.0.2, 4.2.1):
//!
//! - the tutorial's run follows the independent reference of test-support
//!   (the equations of model.md again, RK4 at 10 us) to 1e-8 in x and
//!   theta, with model.md's velocities after the pulse;
//! - without Event Mode, early return or callback it is the FMI 2.0 FMU,
//!   bit for bit (the same runtime; the FMI 2.0 FMU is checked against the
//!   independent reference in `c_api_fmi2_reference`);
//! - the bound `phiMax` crossed inside a step: with early return the step
//!   returns at the crossing, located where |phi| = phiMax (to 1e-9 rad) and
//!   where the FMI 2.0 FMU stops; without it `terminateSimulation`; with
//!   Event Mode `eventHandlingNeeded`, then `fmi3UpdateDiscreteStates` says
//!   `terminateSimulation`; never `eventHandlingNeeded` without Event Mode;
//! - a step the integrator cannot finish is `fmi3Discard` with the FMU as
//!   it was before the call, and a shorter step then goes through.

mod common2;
mod common3;

use std::f64::consts::PI;

use common3::*;
use fmi3Status::*;

const STEPS: usize = 2000;

#[test]
fn the_tutorial_matches_the_reference() {
    use fmu_test_support::reference;
    let f = pendulum3("tutorial");
    f.init();
    let run = pulse_run3(&f, 0, STEPS);
    let reference = reference::pulse_response(STEPS, 100);
    for (i, name) in [(0, "x"), (2, "theta")] {
        let worst = run
            .iter()
            .zip(&reference)
            .map(|(r, q)| (f64::from_bits(r[i]) - q[i]).abs())
            .fold(0.0, f64::max);
        println!("max |{name} - {name}_ref| over {STEPS} steps: {worst:.2e}");
        assert!(worst < 1e-8, "max |{name} - {name}_ref| = {worst:e}");
    }
    for (i, name, published) in [(1, "v", 1.8180), (3, "omega", 4.5451)] {
        let after = f64::from_bits(run[0][i]);
        assert!(
            (after - published).abs() < 5e-5,
            "{name} after the pulse = {after}"
        );
    }
    assert!(f.errors().is_empty(), "{:?}", f.errors());
}

#[test]
fn without_options_it_is_the_fmi2_fmu_bit_for_bit() {
    use common2::Pendulum;
    let f2 = common2::pendulum("fmi2");
    f2.init();
    let run2 = f2.pulse_run(0, STEPS);
    let f3 = pendulum3("fmi3");
    f3.init();
    let run3 = pulse_run3(&f3, 0, STEPS);
    assert!(run2 == run3, "FMI 3.0 and FMI 2.0 runs differ");
    assert!(f3.errors().is_empty(), "{:?}", f3.errors());
}

/// An instance upright with `phiMax = 0.5` rad and `options`, pushed by
/// the tutorial's pulse (it falls past the bound in about 0.3 s).
fn falling(options: CsOptions) -> Fmu3 {
    let f = pendulum3_with(
        "falling",
        CsOptions {
            logging_on: true,
            ..options
        },
    );
    f.set(&["phiMax"], &[0.5]);
    f.init();
    f
}

/// Steps of 0.1 s (the pulse in its own first 1 ms step) until a step
/// does not reach its end; that step's outcome, and where it started.
fn until_the_bound(f: &Fmu3) -> (StepOutcome, f64) {
    f.set(&["F"], &[PULSE]);
    let (s, out) = f.do_step(0.0, PULSE_END);
    assert_eq!((s, out.map(|o| o.early_return)), (fmi3OK, Some(false)));
    f.set(&["F"], &[0.0]);
    let mut t = PULSE_END;
    for _ in 0..100 {
        let (s, out) = f.do_step(t, 0.1);
        assert_eq!(s, fmi3OK, "{:?}", f.records());
        let out = out.unwrap();
        if out.last_successful_time < t + 0.1
            || out.terminate_simulation
            || out.event_handling_needed
        {
            return (out, t);
        }
        t += 0.1;
    }
    panic!("the pendulum never reached its bound");
}

/// Where the FMI 2.0 FMU stops on the same run (fmi2LastSuccessfulTime).
fn fmi2_crossing() -> f64 {
    use common2::fmi2Status;
    let f = common2::pendulum("fmi2");
    f.set(&["phiMax"], &[0.5]);
    f.init();
    f.set(&["F"], &[PULSE]);
    assert_eq!(f.do_step(0.0, PULSE_END), fmi2Status::fmi2OK);
    f.set(&["F"], &[0.0]);
    let mut t = PULSE_END;
    while f.do_step(t, 0.1) == fmi2Status::fmi2OK {
        t += 0.1;
    }
    let (s, last) = f.real_status(common2::fmi2LastSuccessfulTime);
    assert_eq!(s, fmi2Status::fmi2OK);
    last
}

#[test]
fn early_return_at_the_bound() {
    let f = falling(CsOptions {
        early_return_allowed: true,
        ..CsOptions::default()
    });
    let (out, t) = until_the_bound(&f);
    assert!(
        out.early_return && out.terminate_simulation && !out.event_handling_needed,
        "{out:?}"
    );
    let crossing = out.last_successful_time;
    assert!(
        t < crossing && crossing < t + 0.1,
        "{crossing} in step from {t}"
    );
    let phi = f.real("phi");
    assert!(
        (phi.abs() - 0.5).abs() < 1e-9,
        "|phi| = {} at the crossing",
        phi.abs()
    );
    assert_eq!(f.real("time"), crossing);
    assert!(
        (crossing - fmi2_crossing()).abs() < 1e-12,
        "the FMI 2.0 FMU stops elsewhere"
    );
    assert!(f.real("phiMargin").abs() < 1e-9);
    // The bound still holds: the next step returns at once.
    let (s, next) = f.do_step(crossing, 0.1);
    assert_eq!(s, fmi3OK);
    let next = next.unwrap();
    assert!(next.early_return && next.terminate_simulation, "{next:?}");
    assert_eq!(next.last_successful_time, crossing);
    assert_eq!(f.terminate(), fmi3OK);
}

#[test]
fn without_early_return_the_bound_terminates_the_run() {
    let f = falling(CsOptions::default());
    let (out, _) = until_the_bound(&f);
    assert!(
        !out.early_return && out.terminate_simulation && !out.event_handling_needed,
        "{out:?}"
    );
    assert!((f.real("phi").abs() - 0.5).abs() < 1e-9);
    assert!((out.last_successful_time - fmi2_crossing()).abs() < 1e-12);
}

#[test]
fn with_event_mode_the_bound_is_an_event_that_ends_the_run() {
    let f = falling(CsOptions {
        event_mode_used: true,
        early_return_allowed: true,
        ..CsOptions::default()
    });
    // Exit initialization leads to Event Mode: one update, then Step Mode.
    let (s, d) = f.update_discrete_states();
    assert_eq!(s, fmi3OK);
    let d = d.unwrap();
    assert!(
        !d.need_update && !d.terminate_simulation && d.next_event_time.is_none(),
        "{d:?}"
    );
    assert!(!d.nominals_changed && !d.values_changed);
    assert_eq!(f.enter_step_mode(), fmi3OK);
    let (out, _) = until_the_bound(&f);
    assert!(
        out.early_return && out.event_handling_needed && !out.terminate_simulation,
        "{out:?}"
    );
    assert_eq!(f.enter_event_mode(), fmi3OK);
    let (s, d) = f.update_discrete_states();
    assert_eq!(s, fmi3OK);
    assert!(d.unwrap().terminate_simulation, "{d:?}");
    assert_eq!(f.terminate(), fmi3OK);
    assert!(f.errors().is_empty(), "{:?}", f.errors());
}

#[test]
fn event_mode_is_refused_when_not_used() {
    let f = pendulum3("no-events");
    f.init();
    f.env.take();
    assert_eq!(f.enter_event_mode(), fmi3Error);
    assert_refusal3(&f, "fmi3EnterEventMode", Some("eventModeUsed"));
}

/// RK4 with a 1 us step over a 1 s step needs 10^6 internal steps: more
/// than the budget, so the step fails.
#[test]
fn a_step_that_cannot_be_finished_is_discarded_and_changes_nothing() {
    let f = pendulum3("budget");
    f.set_item("solver", "RK4");
    f.set(&["fixedStep"], &[1e-6]);
    f.set(&["theta"], &[PI - 0.1]);
    f.init();
    pulse_run3(&f, 0, 3);
    let before = f.serialize_now();
    f.env.take();
    let (s, _) = f.do_step(3.0 * H, 1.0);
    assert_eq!(s, fmi3Discard);
    let recs = f.env.take();
    assert_eq!(recs.len(), 1, "{recs:?}");
    assert_eq!(
        (recs[0].status, recs[0].category.as_str()),
        (fmi3Discard, "logStatusDiscard")
    );
    assert!(
        recs[0].message.contains("as it was before"),
        "{}",
        recs[0].message
    );
    // The cause is the fixed step, not the tolerance (issue 17).
    assert!(
        recs[0].message.contains("fixedStep") && !recs[0].message.contains("tolerance"),
        "{}",
        recs[0].message
    );
    assert!(
        f.serialize_now() == before,
        "a discarded step changed the FMU state"
    );
    // A shorter step goes through from the same point.
    let (s, out) = f.do_step(3.0 * H, 1e-3);
    assert_eq!(s, fmi3OK);
    assert_eq!(out.unwrap().last_successful_time, 4.0 * H);
}
