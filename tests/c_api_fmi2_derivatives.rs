//! Input and output derivatives of the pendulum through the C API
//! (fmi2SetRealInputDerivatives, fmi2GetRealOutputDerivatives), their place
//! in FMU states, and the phiMax bound (fmi2Discard on a fall).
//!
//! References are independent of the FMU: an RK4 integration with a tiny
//! step of the mass-matrix equations of model.md (`fmu_test_support::
//! reference`, Cramer's rule), with the input as a continuous function of
//! time; and central differences in time of the FMU's own first derivatives.

mod common2;

use std::f64::consts::PI;
use std::ptr;

use common2::*;
use fmi2Status::*;

use reference::{TUTORIAL, force_gain, phi, rhs};

/// Classic RK4 of the reference from `t0` to `t1` in `n` steps with the
/// input `f(t)`.
fn rk4(s: [f64; 4], t0: f64, t1: f64, n: usize, f: impl Fn(f64) -> f64) -> [f64; 4] {
    reference::rk4(&TUTORIAL, s, t0, (t1 - t0) / n as f64, n, f)
}

fn state_vrs() -> [fmi2ValueReference; 4] {
    STATES.map(vr)
}

fn state_of(f: &Fmu) -> [f64; 4] {
    let v = f.get_real(&state_vrs());
    [v[0], v[1], v[2], v[3]]
}

/// Sets F and its derivatives (orders 1 and 2), asserting fmi2OK.
fn set_force(f: &Fmu, value: f64, d1: f64, d2: f64) {
    assert_eq!(f.set_real(&[vr("F")], &[value]), fmi2OK);
    assert_eq!(
        f.set_input_derivatives(&[vr("F"), vr("F")], &[1, 2], &[d1, d2]),
        fmi2OK,
        "{:?}",
        f.records()
    );
}

#[track_caller]
fn assert_close(got: f64, want: f64, rel: f64, what: &str) {
    let tol = rel * want.abs().max(1.0);
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got:e}, want {want:e} (difference {:e}, tolerance {tol:e})",
        (got - want).abs()
    );
}

/// A polynomial input `F(t) = c0 + c1 t + c2 t^2`.
#[derive(Clone, Copy)]
struct Poly([f64; 3]);

impl Poly {
    fn at(self, t: f64) -> f64 {
        self.0[0] + self.0[1] * t + self.0[2] * t * t
    }
    fn d1(self, t: f64) -> f64 {
        self.0[1] + 2.0 * self.0[2] * t
    }
    fn d2(self) -> f64 {
        2.0 * self.0[2]
    }
}

/// How the importer passes the input at each communication point.
#[derive(Clone, Copy, PartialEq)]
enum Feed {
    /// The value only (held over the step).
    Values,
    /// Value and the derivatives up to this order, at every point.
    Derivatives(i32),
    /// Value at every point, the derivatives (up to order 2) at t = 0 only:
    /// for a ramp they hold over every later step.
    DerivativesOnce,
}

const STEP: f64 = 0.1;
const STEPS: usize = 10;

/// From rest hanging (theta = 0), `STEPS` steps of `STEP` with the input
/// `p` fed as `feed`; the state at the end.
fn run_hanging(p: Poly, feed: Feed) -> [f64; 4] {
    run_hanging_with("DormandPrince45", p, feed)
}

fn run_hanging_with(solver: &str, p: Poly, feed: Feed) -> [f64; 4] {
    let f = pendulum("ramp");
    f.set_solver(solver);
    assert_eq!(f.set_real(&[vr("theta")], &[0.0]), fmi2OK);
    f.init();
    for k in 0..STEPS {
        let t = k as f64 * STEP;
        assert_eq!(f.set_real(&[vr("F")], &[p.at(t)]), fmi2OK);
        let (vrs, orders, values) = match feed {
            Feed::Values => (vec![], vec![], vec![]),
            Feed::DerivativesOnce if k > 0 => (vec![], vec![], vec![]),
            Feed::DerivativesOnce => (vec![vr("F"); 2], vec![1, 2], vec![p.d1(t), p.d2()]),
            Feed::Derivatives(1) => (vec![vr("F")], vec![1], vec![p.d1(t)]),
            Feed::Derivatives(_) => (vec![vr("F"); 2], vec![1, 2], vec![p.d1(t), p.d2()]),
        };
        assert_eq!(f.set_input_derivatives(&vrs, &orders, &values), fmi2OK);
        assert_eq!(f.do_step(t, STEP), fmi2OK, "step {k}: {:?}", f.records());
    }
    assert_close(f.real("time"), 1.0, 1e-12, "time");
    assert!(f.errors().is_empty(), "{:?}", f.errors());
    state_of(&f)
}

fn max_error(a: [f64; 4], b: [f64; 4]) -> f64 {
    (0..4).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
}

/// The FMU integrates the polynomial input the derivatives describe: the
/// continuous reference to ~1e-8, where the held value alone is far off.
#[test]
fn ramp_and_parabola_inputs_follow_the_continuous_reference() {
    let cases = [
        ("ramp F = 3 t", Poly([0.0, 3.0, 0.0]), 1),
        ("parabola F = t^2", Poly([0.0, 0.0, 1.0]), 2),
    ];
    for (what, p, order) in cases {
        let reference = rk4([0.0; 4], 0.0, 1.0, 20_000, |t| p.at(t));
        // The input matters: the cart has moved by centimetres.
        assert!(reference[0] > 0.05, "{what}: x = {}", reference[0]);
        let with = run_hanging(p, Feed::Derivatives(order));
        let without = run_hanging(p, Feed::Values);
        let (e_with, e_without) = (max_error(with, reference), max_error(without, reference));
        eprintln!("{what}: error with derivatives {e_with:e}, values only {e_without:e}");
        assert!(
            e_with < 1e-8,
            "{what}: {with:?} vs reference {reference:?}: error {e_with:e}"
        );
        assert!(
            e_without > 100.0 * e_with,
            "{what}: without derivatives the error is {e_without:e}, with {e_with:e}"
        );
        // The fixed-step RK4 solver (1 ms) follows the polynomial too.
        let rk = run_hanging_with("RK4", p, Feed::Derivatives(order));
        let e_rk = max_error(rk, reference);
        eprintln!("{what}: RK4 solver error {e_rk:e}");
        assert!(e_rk < 1e-8, "{what}: RK4 solver: error {e_rk:e}");
        // An order-1 derivative alone cannot describe the parabola.
        if order == 2 {
            let first_only = run_hanging(p, Feed::Derivatives(1));
            let e1 = max_error(first_only, reference);
            assert!(e1 > 100.0 * e_with, "{what}: order 1 only: {e1:e}");
        }
    }
}

/// Derivatives hold until set again: for a ramp, setting them once at
/// t = 0 gives the same run, bit for bit, as setting them at every point.
#[test]
fn input_derivatives_hold_until_set_again() {
    let p = Poly([0.0, 3.0, 0.0]);
    let once = run_hanging(p, Feed::DerivativesOnce);
    let every = run_hanging(p, Feed::Derivatives(1));
    assert_eq!(once.map(f64::to_bits), every.map(f64::to_bits));
}

/// A non-trivial initialized state (tight tolerance, for the differences).
fn at_general_state(name: &str) -> Fmu {
    let f = pendulum(name);
    assert_eq!(
        f.set_real(&state_vrs(), &[0.2, -0.4, 2.5, 1.3]),
        fmi2OK,
        "{:?}",
        f.records()
    );
    assert_eq!(f.set_real(&[vr("F")], &[1.7]), fmi2OK);
    f.init_with(Some(1e-13), 0.0, None);
    f
}

/// Every refused fmi2SetRealInputDerivatives returns fmi2Error, logs it and
/// leaves the instance (its serialized state) as it was.
#[test]
fn bad_input_derivatives_are_refused_without_effect() {
    let f = at_general_state("refusals");
    set_force(&f, 1.7, 0.25, -0.5);
    assert_eq!(f.do_step(0.0, 0.05), fmi2OK);
    let before = f.serialize_now();
    let force = vr("F");
    type Case = (&'static str, Vec<u32>, Vec<i32>, Vec<f64>);
    let cases: Vec<Case> = vec![
        ("an output (x)", vec![vr("x")], vec![1], vec![1.0]),
        ("a parameter (M)", vec![vr("M")], vec![1], vec![1.0]),
        ("a local (a)", vec![vr("a")], vec![1], vec![1.0]),
        (
            "an Integer (solver)",
            vec![vr("solver")],
            vec![1],
            vec![1.0],
        ),
        ("time", vec![0], vec![1], vec![1.0]),
        ("an unknown reference", vec![9999], vec![1], vec![1.0]),
        ("order 0", vec![force], vec![0], vec![1.0]),
        ("order 3", vec![force], vec![3], vec![1.0]),
        ("order -1", vec![force], vec![-1], vec![1.0]),
        ("NaN", vec![force], vec![1], vec![f64::NAN]),
        ("infinity", vec![force], vec![2], vec![f64::INFINITY]),
        (
            "a good one, then a bad one",
            vec![force, force, vr("x")],
            vec![1, 2, 1],
            vec![9.0, 9.0, 1.0],
        ),
        (
            "a good one, then order 3",
            vec![force, force],
            vec![1, 3],
            vec![9.0, 9.0],
        ),
    ];
    for (what, vrs, orders, values) in &cases {
        assert_eq!(
            f.set_input_derivatives(vrs, orders, values),
            fmi2Error,
            "{what}"
        );
        assert_refusal_logged(&f, "fmi2SetRealInputDerivatives");
        assert!(f.serialize_now() == before, "{what}: the instance changed");
    }
    // NULL arrays with nvr = 1.
    let (vrs, orders, values) = ([force], [1], [1.0]);
    let nulls: [(&str, *const u32, *const i32, *const f64); 3] = [
        ("vr", ptr::null(), orders.as_ptr(), values.as_ptr()),
        ("order", vrs.as_ptr(), ptr::null(), values.as_ptr()),
        ("value", vrs.as_ptr(), orders.as_ptr(), ptr::null()),
    ];
    for (what, v, o, x) in nulls {
        // SAFETY: each pointer is NULL or points to one element.
        let s = unsafe { api::fmi2SetRealInputDerivatives(f.c, v, 1, o, x) };
        assert_eq!(s, fmi2Error, "NULL {what}");
        assert_refusal_logged(&f, "fmi2SetRealInputDerivatives");
        assert!(
            f.serialize_now() == before,
            "NULL {what}: the instance changed"
        );
    }
    // Still usable, and the step from here is the one it would have made.
    let g = pendulum("untouched");
    let mut s = g.restore(&before);
    assert_eq!(f.do_step(0.05, 0.05), fmi2OK);
    assert_eq!(g.do_step(0.05, 0.05), fmi2OK);
    assert_eq!(
        state_of(&f).map(f64::to_bits),
        state_of(&g).map(f64::to_bits)
    );
    assert_eq!(g.free_state(&mut s), fmi2OK);

    // Model Exchange has no input derivatives.
    let me = pendulum_me("me");
    assert_eq!(me.set_input_derivatives(&[force], &[1], &[1.0]), fmi2Error);
    assert_refusal_logged(&me, "fmi2SetRealInputDerivatives");
}

const OUTPUTS: [&str; 5] = ["x", "v", "theta", "omega", "phi"];

/// Order 1 of the outputs is what fmi2GetReal says their derivatives are.
#[test]
fn first_output_derivatives_are_the_state_derivatives() {
    let f = at_general_state("order1");
    assert_eq!(f.do_step(0.0, 0.03), fmi2OK);
    let expect = f.get_real(&["v", "a", "omega", "alpha", "omega"].map(vr));
    for (with, d1) in [("no input derivative", 0.0), ("F' = 5", 5.0)] {
        set_force(&f, 1.7, d1, 0.0);
        let got = f.output_derivatives(&OUTPUTS, 1);
        for i in 0..5 {
            assert_close(
                got[i],
                expect[i],
                1e-14,
                &format!("{with}: d{}/dt", OUTPUTS[i]),
            );
        }
    }
    // Independent of the FMU: the right-hand side of model.md.
    let s = state_of(&f);
    let r = rhs(&TUTORIAL, s, f.real("F"));
    for (i, want) in [r[0], r[1], r[2], r[3], r[2]].into_iter().enumerate() {
        assert_close(
            expect[i],
            want,
            1e-12,
            &format!("d{}/dt vs model.md", OUTPUTS[i]),
        );
    }
}

/// Order 2 equals central differences in time of the order-1 values, along
/// a trajectory with a varying input; F' enters d2v/dt2 as da/dF F'.
#[test]
fn second_output_derivatives_match_central_differences() {
    let p = Poly([1.7, 4.0, -3.0]);
    let t0 = 0.2;
    let h = 1e-4;
    let f = at_general_state("order2");
    // Reach t0 - h with the input following p.
    let mut t = 0.0;
    for (k, dt) in [0.1, 0.1 - h].into_iter().enumerate() {
        set_force(&f, p.at(t), p.d1(t), p.d2());
        assert_eq!(f.do_step(t, dt), fmi2OK, "approach {k}");
        t += dt;
    }
    let mut first = Vec::new();
    let mut second = Vec::new();
    for k in -1..=1 {
        let t = t0 + k as f64 * h;
        assert_close(f.real("time"), t, 1e-13, "time");
        set_force(&f, p.at(t), p.d1(t), p.d2());
        first.push(f.output_derivatives(&OUTPUTS, 1));
        second.push(f.output_derivatives(&OUTPUTS, 2));
        if k < 1 {
            assert_eq!(f.do_step(t, h), fmi2OK);
        }
    }
    let d2 = &second[1];
    for i in 0..5 {
        let fd = (first[2][i] - first[0][i]) / (2.0 * h);
        eprintln!(
            "d2{}/dt2 = {:.12e}, central difference {fd:.12e}",
            OUTPUTS[i], d2[i]
        );
        let tol = 1e-6 * d2[i].abs().max(1.0);
        assert!(
            (d2[i] - fd).abs() <= tol,
            "d2{}/dt2 = {} vs central difference {fd}",
            OUTPUTS[i],
            d2[i]
        );
    }
    // Order 2 of v with F' set, minus without, is da/dF F' (model.md).
    let theta = f.real("theta");
    let (value, fp) = (f.real("F"), p.d1(f.real("time")));
    set_force(&f, value, 0.0, 0.0);
    let without = f.output_derivatives(&["v"], 2)[0];
    set_force(&f, value, fp, 0.0);
    let with = f.output_derivatives(&["v"], 2)[0];
    assert!(fp.abs() > 1.0);
    assert_close(
        with - without,
        force_gain(&TUTORIAL, theta)[0] * fp,
        1e-10,
        "da/dF F'",
    );
    // F'' does not enter order 2 of any output (none depends on F directly).
    set_force(&f, value, fp, 123.0);
    let with_second = f.output_derivatives(&OUTPUTS, 2);
    set_force(&f, value, fp, 0.0);
    assert_eq!(with_second, f.output_derivatives(&OUTPUTS, 2));
}

/// Order 2 at the hanging equilibrium, against the linearisation: with
/// everything at rest and F' set, d2v/dt2 = da/dF F' and d2omega/dt2 =
/// dalpha/dF F' (model.md's B at theta = 0, computed here).
#[test]
fn second_output_derivatives_at_rest_are_b_times_the_input_rate() {
    let f = pendulum("rest");
    assert_eq!(f.set_real(&[vr("theta")], &[0.0]), fmi2OK);
    f.init();
    set_force(&f, 0.0, 2.0, 0.0);
    let d2 = f.output_derivatives(&OUTPUTS, 2);
    let b = force_gain(&TUTORIAL, 0.0);
    assert_close(d2[1], b[0] * 2.0, 1e-12, "d2v/dt2");
    assert_close(d2[3], b[1] * 2.0, 1e-12, "d2omega/dt2");
    assert_eq!([d2[0], d2[2], d2[4]], [0.0, 0.0, 0.0]);
}

#[test]
fn output_derivatives_of_non_outputs_and_bad_orders_are_refused() {
    let f = pendulum("refused");
    // Not before initialization.
    let mut out = [f64::NAN];
    assert_eq!(
        f.output_derivatives_into(&[vr("x")], &[1], &mut out),
        fmi2Error
    );
    assert_refusal_logged(&f, "fmi2GetRealOutputDerivatives");
    f.init();
    let before = f.serialize_now();
    let cases: [(&str, u32, i32); 10] = [
        ("a (local)", vr("a"), 1),
        ("N (local)", vr("N"), 1),
        ("M (parameter)", vr("M"), 1),
        ("F (input)", vr("F"), 1),
        ("solver (Integer)", vr("solver"), 1),
        ("time", 0, 1),
        ("unknown", 9999, 1),
        ("order 0", vr("x"), 0),
        ("order 3", vr("x"), 3),
        ("order -1", vr("v"), -1),
    ];
    for (what, v, order) in cases {
        let mut out = [f64::NAN; 2];
        let s = f.output_derivatives_into(&[vr("x"), v], &[1, order], &mut out);
        assert_eq!(s, fmi2Error, "{what}");
        assert_refusal_logged(&f, "fmi2GetRealOutputDerivatives");
        assert!(f.serialize_now() == before, "{what}");
    }
    let (vrs, orders) = ([vr("x")], [1]);
    let mut value = [0.0];
    type Args = (*const u32, *const i32, *mut f64);
    let nulls: [(&str, Args); 3] = [
        ("vr", (ptr::null(), orders.as_ptr(), value.as_mut_ptr())),
        ("order", (vrs.as_ptr(), ptr::null(), value.as_mut_ptr())),
        ("value", (vrs.as_ptr(), orders.as_ptr(), ptr::null_mut())),
    ];
    for (what, (v, o, x)) in nulls {
        // SAFETY: each pointer is NULL or points to one element.
        let s = unsafe { api::fmi2GetRealOutputDerivatives(f.c, v, 1, o, x) };
        assert_eq!(s, fmi2Error, "NULL {what}");
        assert_refusal_logged(&f, "fmi2GetRealOutputDerivatives");
    }
}

/// Steps `n` times by `h` from the current time with no input set; the bits
/// of the state and the time after each.
fn run(f: &Fmu, n: usize, h: f64) -> Vec<[u64; 5]> {
    let mut t = f.real("time");
    (0..n)
        .map(|k| {
            assert_eq!(f.do_step(t, h), fmi2OK, "step {k}: {:?}", f.records());
            t = f.real("time");
            let s = state_of(f);
            [s[0], s[1], s[2], s[3], t].map(f64::to_bits)
        })
        .collect()
}

/// The input derivatives are part of an FMU state, in memory and serialized.
#[test]
fn fmu_states_carry_the_input_derivatives() {
    let f = at_general_state("first");
    assert_eq!(f.do_step(0.0, 0.05), fmi2OK);
    set_force(&f, -0.8, 6.0, -20.0);
    let mut s: fmi2FMUstate = ptr::null_mut();
    assert_eq!(f.get_state(&mut s), fmi2OK);
    let bytes = f.serialize(s);
    let d2 = f.output_derivatives(&OUTPUTS, 2);
    let original = run(&f, 8, 0.05);

    // The derivatives change the run (the test can fail).
    let g = pendulum("plain");
    let mut s2 = g.restore(&bytes);
    set_force(&g, -0.8, 0.0, 0.0);
    assert!(
        run(&g, 8, 0.05) != original,
        "input derivatives had no effect"
    );

    // Other derivatives set now; SetFMUstate brings the state's back.
    set_force(&f, -0.8, -1.0, 3.0);
    assert_eq!(f.set_state(s), fmi2OK);
    assert_eq!(f.output_derivatives(&OUTPUTS, 2), d2);
    assert!(
        run(&f, 8, 0.05) == original,
        "replay after SetFMUstate differs"
    );

    // Deserialized into a second instance that has none set.
    let h = pendulum("second");
    let mut s3: fmi2FMUstate = ptr::null_mut();
    assert_eq!(h.deserialize(&bytes, &mut s3), fmi2OK);
    assert_eq!(h.serialize(s3), bytes);
    assert_eq!(h.set_state(s3), fmi2OK);
    assert_eq!(h.output_derivatives(&OUTPUTS, 2), d2);
    assert!(
        run(&h, 8, 0.05) == original,
        "continuation in a second instance differs"
    );

    // fmi2Reset clears them.
    assert_eq!(h.reset(), fmi2OK);
    h.init();
    let fresh = pendulum("fresh");
    fresh.init();
    assert_eq!(
        h.output_derivatives(&OUTPUTS, 2),
        fresh.output_derivatives(&OUTPUTS, 2)
    );
    assert!(h.serialize_now() == fresh.serialize_now());

    assert_eq!(f.free_state(&mut s), fmi2OK);
    assert_eq!(g.free_state(&mut s2), fmi2OK);
    assert_eq!(h.free_state(&mut s3), fmi2OK);
}

/// phiMax: the step in which |phi| reaches the bound stops there (located on
/// the continuous extension) and returns fmi2Discard; the instance is
/// terminated until fmi2Reset or fmi2SetFMUstate.
#[test]
fn a_fall_past_phi_max_stops_at_the_crossing() {
    const PHI_MAX: f64 = 0.5;
    const H: f64 = 0.01;
    let theta0 = PI + 0.3;
    // Reference: RK4 at 10 us until |phi| passes the bound, then bisection
    // of the last sub-step (RK4 from its start) for the crossing time.
    let (mut s, mut t, sub) = ([0.0, 0.0, theta0, 0.0], 0.0, 1e-5);
    while phi(rk4(s, t, t + sub, 1, |_| 0.0)[2]).abs() <= PHI_MAX {
        s = rk4(s, t, t + sub, 1, |_| 0.0);
        t += sub;
        assert!(t < 10.0, "the pendulum falls");
    }
    let (mut lo, mut hi) = (0.0, sub);
    while hi - lo > 1e-14 {
        let mid = 0.5 * (lo + hi);
        match phi(rk4(s, t, t + mid, 1, |_| 0.0)[2]).abs() <= PHI_MAX {
            true => lo = mid,
            false => hi = mid,
        }
    }
    let crossing = t + hi;
    let k_fail = (crossing / H).floor() as usize;
    assert!(k_fail > 3, "k = {k_fail}");

    let f = pendulum("falls");
    assert_eq!(
        f.set_real(&[vr("phiMax")], &[-0.1]),
        fmi2Error,
        "phiMax < 0"
    );
    assert_refusal_logged(&f, "fmi2SetReal");
    assert_eq!(
        f.set_real(&[vr("phiMax"), vr("theta")], &[PHI_MAX, theta0]),
        fmi2OK
    );
    f.init();
    assert_eq!(f.real("phiMax"), PHI_MAX);
    let mut k = 0;
    let mut at_start: fmi2FMUstate = ptr::null_mut();
    let status = loop {
        assert_eq!(f.get_state(&mut at_start), fmi2OK);
        let status = f.do_step(k as f64 * H, H);
        if status != fmi2OK || k > 1000 {
            break status;
        }
        assert!(
            f.real("phi").abs() <= PHI_MAX,
            "step {k} ended beyond the bound"
        );
        k += 1;
    };
    assert_eq!(status, fmi2Discard, "{:?}", f.records());
    assert_eq!(k, k_fail, "the step with the crossing");
    assert!(
        f.records().iter().any(|r| r.status == fmi2Discard),
        "the discard is logged: {:?}",
        f.records()
    );
    let start = k as f64 * H;
    let (st, last) = f.real_status(fmi2LastSuccessfulTime);
    assert_eq!(st, fmi2OK);
    assert!(last > start && last < start + H, "stopped at {last}");
    assert!(
        (last - crossing).abs() < 1e-9,
        "stopped at {last}, the reference crosses at {crossing}"
    );
    assert_eq!(f.real("time").to_bits(), last.to_bits(), "time there");
    assert!((f.real("phi").abs() - PHI_MAX).abs() < 1e-9, "|phi| there");
    assert_eq!(f.boolean_status(fmi2Terminated), (fmi2OK, fmi2True));
    // Output derivatives are still available, at the crossing.
    assert_eq!(
        f.output_derivatives(&["theta"], 1)[0],
        f.real("omega"),
        "dtheta/dt after the discard"
    );
    f.clear_log();
    assert_eq!(f.do_step(last, H), fmi2Error, "DoStep after the discard");
    assert_refusal_logged(&f, "fmi2DoStep");

    // fmi2SetFMUstate to the step's start starts over from there: a
    // step that ends before the crossing stays within the bound.
    assert_eq!(f.set_state(at_start), fmi2OK);
    assert_eq!(f.boolean_status(fmi2Terminated), (fmi2OK, fmi2False));
    assert_eq!(
        f.do_step(start, (last - start) / 2.0),
        fmi2OK,
        "{:?}",
        f.records()
    );
    assert!(f.real("phi").abs() <= PHI_MAX);
    assert_eq!(f.free_state(&mut at_start), fmi2OK);

    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(f.set_real(&[vr("theta")], &[0.0]), fmi2OK);
    f.init();
    assert_eq!(f.real("phiMax"), PI, "reset to the start value");
    assert_eq!(f.do_step(0.0, H), fmi2OK, "after fmi2Reset");
    assert_eq!(f.boolean_status(fmi2Terminated), (fmi2OK, fmi2False));
}
