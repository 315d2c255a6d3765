//! StateFeedback.fmu through its C API (`state_feedback::fmi2_api`): the
//! control law against the formula computed here from the gains read back,
//! saturation, steps of any size, directional and output derivatives,
//! misuse, and FMU states.
//!
//! The instance owner, the recording logger and the value-reference look-up
//! are the shared harness's (`fmu_test_support::harness::fmi2`).

use std::ptr;
use std::sync::LazyLock;

use fmi2Status::*;
use fmu_test_support::fmi2_functions;
use fmu_test_support::harness::Rng;
use fmu_test_support::harness::fmi2::*;
use state_feedback::fmu::StateFeedback;

/// `StateFeedback.fmu`, loaded.
static CONTROLLER: LazyLock<LoadedFmu> =
    LazyLock::new(|| LoadedFmu::of::<StateFeedback>(fmi2_functions!(state_feedback::fmi2_api)));

const INPUTS: [&str; 5] = ["x", "v", "phi", "omega", "r"];
const GAINS: [&str; 5] = ["K1", "K2", "K3", "K4", "Nbar"];

fn vr(name: &str) -> fmi2ValueReference {
    CONTROLLER.vr(name)
}

fn vrs(names: &[&str]) -> Vec<fmi2ValueReference> {
    CONTROLLER.vrs(names)
}

/// A Co-Simulation instance.
fn controller(name: &str) -> Fmu {
    CONTROLLER.co_simulation(name)
}

/// Instantiated, `setup` with the defaults, initialized.
fn initialized(name: &str) -> Fmu {
    let f = controller(name);
    f.init();
    f
}

/// Sets order `order` of every input to `values` (x, v, phi, omega, r).
fn set_input_rates(f: &Fmu, order: i32, values: &[f64; 5]) {
    let s = f.set_input_derivatives(&CONTROLLER.vrs(&INPUTS), &[order; 5], values);
    assert_eq!(s, fmi2OK, "{:?}", f.records());
}

/// Order `order` of dF/dt, asserting fmi2OK.
fn force_derivative(f: &Fmu, order: i32) -> f64 {
    f.output_derivatives(&["F"], order)[0]
}

/// dF along the seed `dv` of the knowns `known`.
fn directional_derivative(f: &Fmu, known: &[fmi2ValueReference], dv: &[f64]) -> f64 {
    f.directional_derivative(&[vr("F")], known, dv)[0]
}

/// The gains read back: (K, Nbar).
fn gains(f: &Fmu) -> ([f64; 4], f64) {
    let g = f.get(&GAINS);
    ([g[0], g[1], g[2], g[3]], g[4])
}

/// `Nbar r - K (x, v, phi, omega)` from the gains read back, saturated at
/// the limit read back.
fn expected_force(f: &Fmu, u: &[f64; 5]) -> f64 {
    let (k, nbar) = gains(f);
    let linear = nbar * u[4] - (0..4).map(|i| k[i] * u[i]).sum::<f64>();
    let fmax = f.real("Fmax");
    if fmax > 0.0 {
        linear.clamp(-fmax, fmax)
    } else {
        linear
    }
}

/// Random inputs in [-2, 2).
fn random_inputs(rng: &mut Rng) -> [f64; 5] {
    std::array::from_fn(|_| rng.uniform(-2.0, 2.0))
}

#[track_caller]
fn assert_close(got: f64, want: f64, what: &str) {
    let tol = 1e-12 * want.abs().max(1.0);
    assert!((got - want).abs() <= tol, "{what}: got {got}, want {want}");
}

/// Checks F against the formula for `n` random input vectors.
fn check_law(f: &Fmu, rng: &mut Rng, n: usize, what: &str) {
    for _ in 0..n {
        let u = random_inputs(rng);
        f.set(&INPUTS, &u);
        assert_close(
            f.real("F"),
            expected_force(f, &u),
            &format!("{what}: F at {u:?}"),
        );
    }
}

#[test]
fn force_is_the_state_feedback_law_with_the_gains_set() {
    let mut rng = Rng(0x5eed_1234_abcd_ef01);
    // The defaults are the CTMS LQR design.
    let (k, nbar) = gains(&initialized("defaults"));
    assert_eq!(k, [-70.7107, -37.8345, 105.5298, 20.9238]);
    assert_eq!(nbar, -70.7107);
    let f = controller("law");
    // Non-default gains, set in the instantiated state.
    f.set(&GAINS, &[1.5, -2.25, 30.0, 4.0, -3.5]);
    f.init();
    assert_eq!(gains(&f), ([1.5, -2.25, 30.0, 4.0], -3.5));
    check_law(&f, &mut rng, 50, "gains set before initialization");
    // A hand-computed value: F = Nbar r - K u.
    f.set(&INPUTS, &[1.0, 2.0, 0.5, -1.0, 2.0]);
    assert_close(
        f.real("F"),
        -3.5 * 2.0 - (1.5 - 4.5 + 15.0 - 4.0),
        "hand-computed",
    );

    // Tunable: new gains at a communication point.
    assert_eq!(f.do_step(0.0, 0.01), fmi2OK);
    f.set(&GAINS, &[-10.0, 0.5, 7.0, -0.25, 11.0]);
    assert_eq!(gains(&f), ([-10.0, 0.5, 7.0, -0.25], 11.0));
    check_law(&f, &mut rng, 50, "gains set at a communication point");

    // Saturation at +-Fmax.
    f.set(&["Fmax"], &[5.0]);
    let (mut low, mut high, mut inside) = (0, 0, 0);
    for _ in 0..200 {
        let u = random_inputs(&mut rng);
        f.set(&INPUTS, &u);
        let got = f.real("F");
        assert_close(got, expected_force(&f, &u), "saturated law");
        assert!(got.abs() <= 5.0);
        match got {
            5.0 => high += 1,
            -5.0 => low += 1,
            _ => inside += 1,
        }
    }
    assert!(low > 0 && high > 0 && inside > 0, "{low} {high} {inside}");

    // Fmax < 0 is refused, and nothing changes.
    let before = f.serialize_now();
    assert_eq!(f.set_real(&[vr("Fmax")], &[-1.0]), fmi2Error);
    assert_refusal_logged(&f, "fmi2SetReal");
    assert_eq!(f.real("Fmax"), 5.0);
    assert!(f.serialize_now() == before);
    // Fmax = 0 is no limit again.
    f.set(&["Fmax"], &[0.0]);
    f.set(&INPUTS, &[100.0, 0.0, 0.0, 0.0, 0.0]);
    assert_close(f.real("F"), 1000.0, "no limit");
}

/// Steps of any size: time advances, and the force stays the law of the
/// inputs, which move over the step along the derivatives set (FMI 2.0.5,
/// 4.2.1: fmi2SetRealInputDerivatives describes the inputs over the step).
#[test]
fn steps_of_any_size_keep_the_force_a_function_of_the_inputs() {
    let mut rng = Rng(42);
    let f = initialized("steps");
    let mut t = 0.0;
    for h in [1e-9, 1e-3, 0.5, 7.0, 1e-6, 123.0] {
        let u = random_inputs(&mut rng);
        f.set(&INPUTS, &u);
        let rates = random_inputs(&mut rng);
        set_input_rates(&f, 1, &rates);
        assert_eq!(f.do_step(t, h), fmi2OK, "h = {h}: {:?}", f.records());
        t += h;
        assert_close(f.real("time"), t, "time");
        assert_eq!(
            f.real_status(fmi2LastSuccessfulTime),
            (fmi2OK, f.real("time"))
        );
        let moved: [f64; 5] = std::array::from_fn(|i| u[i] + rates[i] * h);
        for ((name, got), want) in INPUTS.iter().zip(f.get(&INPUTS)).zip(moved) {
            assert_close(got, want, &format!("h = {h}: input {name} after the step"));
        }
        assert_close(f.real("F"), expected_force(&f, &moved), "F after the step");
    }
}

/// Issue 11, defect 1: a stateless FMU ignored its input derivatives over a
/// step (F read -0.0 after it, the law at the old x = 0). With the default
/// gains F = -K1 x = 70.7107 x.
#[test]
fn the_output_follows_an_input_moving_over_a_step() {
    let f = initialized("ramp");
    f.set(&["x"], &[0.0]);
    let s = f.set_input_derivatives(&[vr("x")], &[1], &[1.0]);
    assert_eq!(s, fmi2OK, "{:?}", f.records());
    assert_close(force_derivative(&f, 1), 70.7107, "dF/dt with x' = 1");
    assert_eq!(f.do_step(0.0, 1.0), fmi2OK, "{:?}", f.records());
    assert_close(f.real("F"), 70.7107, "F after the step");
    assert_close(f.real("x"), 1.0, "x after the step");
}

#[test]
fn directional_derivative_is_minus_k_and_nbar() {
    let f = controller("partials");
    f.set(&GAINS, &[2.0, -3.0, 40.0, 5.0, 1.25]);
    f.init();
    f.set(&INPUTS, &[0.1, -0.2, 0.05, 0.3, 0.4]);
    let known = vrs(&INPUTS);
    let (k, nbar) = gains(&f);
    let expect = [-k[0], -k[1], -k[2], -k[3], nbar];
    for (j, want) in expect.iter().enumerate() {
        let mut seed = [0.0; 5];
        seed[j] = 1.0;
        assert_close(directional_derivative(&f, &known, &seed), *want, INPUTS[j]);
        // Against a difference of F itself (F is linear: exact up to rounding).
        let mut u = [0.1, -0.2, 0.05, 0.3, 0.4];
        u[j] += 0.5;
        f.set(&INPUTS, &u);
        let up = f.real("F");
        u[j] -= 1.0;
        f.set(&INPUTS, &u);
        let down = f.real("F");
        assert!(
            (up - down - *want).abs() < 1e-9,
            "{}: difference",
            INPUTS[j]
        );
        f.set(&INPUTS, &[0.1, -0.2, 0.05, 0.3, 0.4]);
    }
    // A combined seed is the dot product.
    let seed = [0.5, 1.0, -2.0, 0.25, 4.0];
    let dot: f64 = expect.iter().zip(seed).map(|(a, b)| a * b).sum();
    assert_close(
        directional_derivative(&f, &known, &seed),
        dot,
        "combined seed",
    );

    // Saturated: flat.
    f.set(&["Fmax"], &[1.0]);
    f.set(&INPUTS, &[0.0, 0.0, 1.0, 0.0, 0.0]); // F = -40 before the limit
    assert_eq!(f.real("F"), -1.0);
    for j in 0..5 {
        let mut seed = [0.0; 5];
        seed[j] = 1.0;
        assert_eq!(
            directional_derivative(&f, &known, &seed),
            0.0,
            "{}",
            INPUTS[j]
        );
    }
}

#[test]
fn input_derivatives_give_the_output_derivatives() {
    let f = controller("rates");
    f.set(&GAINS, &[2.0, -3.0, 40.0, 5.0, 1.25]);
    // Input derivatives may be set before initialization too.
    set_input_rates(&f, 1, &[9.0, 9.0, 9.0, 9.0, 9.0]);
    f.init();
    f.set(&INPUTS, &[0.1, -0.2, 0.05, 0.3, 0.4]);
    let (k, nbar) = gains(&f);
    let rate = |d: &[f64; 5]| nbar * d[4] - (0..4).map(|i| k[i] * d[i]).sum::<f64>();
    assert_close(
        force_derivative(&f, 1),
        rate(&[9.0; 5]),
        "set before initialization",
    );
    assert_eq!(force_derivative(&f, 2), 0.0, "no second derivative set");

    let d1 = [0.5, -1.5, 2.0, 0.75, -3.0];
    let d2 = [-4.0, 0.25, 1.0, -2.0, 6.0];
    set_input_rates(&f, 1, &d1);
    set_input_rates(&f, 2, &d2);
    assert_close(force_derivative(&f, 1), rate(&d1), "dF/dt");
    assert_close(force_derivative(&f, 2), rate(&d2), "d2F/dt2");
    // Both orders in one call, one input only.
    assert_eq!(
        f.set_input_derivatives(&[vr("r"), vr("r")], &[1, 2], &[10.0, -10.0]),
        fmi2OK
    );
    let (d1r, d2r) = (
        [d1[0], d1[1], d1[2], d1[3], 10.0],
        [d2[0], d2[1], d2[2], d2[3], -10.0],
    );
    assert_close(force_derivative(&f, 1), rate(&d1r), "dF/dt after r'");
    assert_close(force_derivative(&f, 2), rate(&d2r), "d2F/dt2 after r''");
    // Over a step of h the inputs follow their polynomials u + u' t +
    // u'' t^2 / 2: at its end the inputs and their first derivatives have
    // moved, the second derivatives hold.
    let (u0, h) = ([0.1, -0.2, 0.05, 0.3, 0.4], 0.1);
    assert_eq!(f.do_step(0.0, h), fmi2OK);
    let u1: [f64; 5] = std::array::from_fn(|i| u0[i] + d1r[i] * h + 0.5 * d2r[i] * h * h);
    let d1h: [f64; 5] = std::array::from_fn(|i| d1r[i] + d2r[i] * h);
    for ((name, got), want) in INPUTS.iter().zip(f.get(&INPUTS)).zip(u1) {
        assert_close(got, want, &format!("{name} after a step"));
    }
    assert_close(force_derivative(&f, 1), rate(&d1h), "dF/dt after a step");
    assert_close(force_derivative(&f, 2), rate(&d2r), "d2F/dt2 after a step");

    // Against the law's own difference in time there:
    // F(u1 + u1' dt + u'' dt^2/2).
    let at = |dt: f64| -> f64 {
        let u: [f64; 5] = std::array::from_fn(|i| u1[i] + d1h[i] * dt + 0.5 * d2r[i] * dt * dt);
        f.set(&INPUTS, &u);
        f.real("F")
    };
    let dt = 1e-3;
    let (fp, f0, fm) = (at(dt), at(0.0), at(-dt));
    assert!((force_derivative(&f, 1) - (fp - fm) / (2.0 * dt)).abs() < 1e-8);
    assert!((force_derivative(&f, 2) - (fp - 2.0 * f0 + fm) / (dt * dt)).abs() < 1e-5);

    // Saturated: the output is constant.
    f.set(&["Fmax"], &[1.0]);
    f.set(&INPUTS, &[0.0, 0.0, 1.0, 0.0, 0.0]);
    assert_eq!(
        (force_derivative(&f, 1), force_derivative(&f, 2)),
        (0.0, 0.0)
    );

    // Refused: derivatives of the output or of a parameter, bad orders,
    // output derivatives of an input or a parameter.
    let before = f.serialize_now();
    for (what, v, order) in [
        ("F (output)", vr("F"), 1),
        ("K1 (parameter)", vr("K1"), 1),
        ("order 0", vr("x"), 0),
        ("order 3", vr("x"), 3),
    ] {
        assert_eq!(
            f.set_input_derivatives(&[v], &[order], &[1.0]),
            fmi2Error,
            "{what}"
        );
        assert_refusal_logged(&f, "fmi2SetRealInputDerivatives");
        assert!(f.serialize_now() == before, "{what}");
    }
    assert_eq!(
        f.set_input_derivatives(&[vr("x")], &[1], &[f64::NAN]),
        fmi2Error
    );
    assert_refusal_logged(&f, "fmi2SetRealInputDerivatives");
    for (what, v, order) in [
        ("x (input)", vr("x"), 1),
        ("Nbar (parameter)", vr("Nbar"), 1),
        ("order 0", vr("F"), 0),
        ("order 3", vr("F"), 3),
    ] {
        let mut out = [f64::NAN];
        assert_eq!(
            f.output_derivatives_into(&[v], &[order], &mut out),
            fmi2Error,
            "{what}"
        );
        assert_refusal_logged(&f, "fmi2GetRealOutputDerivatives");
    }
    assert!(f.serialize_now() == before);
}

#[test]
fn misuse_is_refused_and_logged() {
    // Model Exchange is not offered.
    let refused = CONTROLLER.instantiate_with("me", fmi2ModelExchange, false, Some(logger()));
    let recs = refused
        .err()
        .expect("StateFeedback is Co-Simulation only")
        .records();
    assert!(
        recs.iter().any(|r| r.status == fmi2Error
            && r.message.contains("fmi2Instantiate")
            && r.message.contains("Model Exchange")),
        "{recs:?}"
    );
    let f = controller("misuse");
    // DoStep before initialization.
    assert_eq!(f.do_step(0.0, 0.1), fmi2Error);
    assert_refusal_logged(&f, "fmi2DoStep");
    f.init();
    let before = f.serialize_now();
    // Unknown value reference.
    assert_eq!(f.set_real(&[9999], &[1.0]), fmi2Error);
    assert_refusal_logged(&f, "fmi2SetReal");
    let mut out = [f64::NAN];
    assert_eq!(f.get_real_into(&[9999], &mut out), fmi2Error);
    assert_refusal_logged(&f, "fmi2GetReal");
    // The output cannot be set.
    assert_eq!(f.set_real(&[vr("F")], &[1.0]), fmi2Error);
    assert_refusal_logged(&f, "fmi2SetReal");
    // Non-finite inputs, also among good ones.
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(f.set_real(&vrs(&["x", "v"]), &[0.5, bad]), fmi2Error);
        assert_refusal_logged(&f, "fmi2SetReal");
    }
    assert!(
        f.serialize_now() == before,
        "the refusals changed the instance"
    );
    assert_eq!(f.real("x"), 0.0);
    // Bad steps.
    assert_eq!(f.do_step(0.0, 0.0), fmi2Error);
    assert_refusal_logged(&f, "fmi2DoStep");
    assert_eq!(f.do_step(1.0, 0.1), fmi2Error);
    assert_refusal_logged(&f, "fmi2DoStep");
    // Still usable.
    assert_eq!(f.do_step(0.0, 0.1), fmi2OK);
    assert!(f.records().iter().all(|r| r.status != fmi2Error));
}

#[test]
fn fmu_states_restore_gains_inputs_and_input_derivatives() {
    let f = initialized("first");
    assert_eq!(f.do_step(0.0, 0.25), fmi2OK);
    let gains = [3.0, -1.0, 25.0, 6.5, -2.0];
    let inputs = [0.3, -0.1, 0.02, 0.4, 1.0];
    let (d1, d2) = ([1.0, 2.0, 3.0, 4.0, 5.0], [-0.5, 0.5, -1.5, 1.5, 2.5]);
    f.set(&GAINS, &gains);
    f.set(&["Fmax"], &[50.0]);
    f.set(&INPUTS, &inputs);
    set_input_rates(&f, 1, &d1);
    set_input_rates(&f, 2, &d2);
    let all: Vec<&str> = GAINS
        .iter()
        .chain(&INPUTS)
        .chain(&["Fmax", "F", "time"])
        .copied()
        .collect();
    let values = f.get(&all);
    let rates = (force_derivative(&f, 1), force_derivative(&f, 2));
    assert!(rates.0 != 0.0 && rates.1 != 0.0);

    let mut s: fmi2FMUstate = ptr::null_mut();
    assert_eq!(f.get_state(&mut s), fmi2OK);
    let bytes = f.serialize(s);

    // Change everything, step on, then restore.
    f.set(&GAINS, &[1.0; 5]);
    f.set(&["Fmax"], &[0.0]);
    f.set(&INPUTS, &[0.0; 5]);
    set_input_rates(&f, 1, &[0.0; 5]);
    set_input_rates(&f, 2, &[7.0; 5]);
    assert_eq!(f.do_step(0.25, 1.0), fmi2OK);
    assert!(f.get(&all) != values);
    assert_eq!(f.set_state(s), fmi2OK);
    assert_eq!(f.get(&all), values, "restored by fmi2SetFMUstate");
    assert_eq!((force_derivative(&f, 1), force_derivative(&f, 2)), rates);
    assert!(f.serialize_now() == bytes);

    // Deserialized into a fresh instance (still instantiated).
    let g = controller("second");
    let mut s2: fmi2FMUstate = ptr::null_mut();
    assert_eq!(g.deserialize(&bytes, &mut s2), fmi2OK);
    assert_eq!(g.serialize(s2), bytes);
    assert_eq!(g.set_state(s2), fmi2OK);
    assert_eq!(g.get(&all), values, "restored by deserialization");
    assert_eq!((force_derivative(&g, 1), force_derivative(&g, 2)), rates);
    // And it continues as the first would.
    assert_eq!(g.do_step(0.25, 0.5), fmi2OK);
    assert_eq!(f.do_step(0.25, 0.5), fmi2OK);
    assert!(g.serialize_now() == f.serialize_now());

    // A corrupt blob is refused without effect.
    let mut bad = bytes.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x40;
    let before = g.serialize_now();
    let mut s3: fmi2FMUstate = ptr::null_mut();
    assert_eq!(g.deserialize(&bad, &mut s3), fmi2Error);
    assert!(s3.is_null());
    assert_refusal_logged(&g, "fmi2DeSerializeFMUstate");
    assert!(g.serialize_now() == before);

    assert_eq!(f.free_state(&mut s), fmi2OK);
    assert_eq!(g.free_state(&mut s2), fmi2OK);
}
