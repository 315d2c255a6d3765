//! `fmi2GetDirectionalDerivative` through the C API: the analytic Jacobian
//! of the state derivatives (v, a, omega, alpha) and of the outputs
//! (x, v, theta, omega, phi) with respect to the knowns (the states x, v,
//! theta, omega and the input F).
//!
//! - at the upright equilibrium it is the tutorial's linear model (A, B of
//!   model.md, written out again in `fmu_test_support::reference`), also for
//!   other parameters;
//! - elsewhere it equals central differences of an independent closed-form
//!   implementation of the equations (the reference's Cramer's rule on the
//!   mass-matrix system of model.md; `inverted_pendulum::pendulum` is not
//!   used);
//! - seeds combine linearly; the output rows are rows of the identity;
//! - refusals (fmi2Error, a log message naming the function, the instance
//!   unchanged) and the states the call is allowed in;
//! - the dependencies declared in the ModelStructure of the generated
//!   modelDescription.xml (as the harness reads it) cover every nonzero
//!   partial.

mod common2;

use std::f64::consts::PI;
use std::ptr;

use common2::*;
use fmi2Status::*;
use reference::{Params, TUTORIAL, jacobian_by_differences, linear_model, rhs};

/// The knowns, in the order of the columns below: the states, then F.
const KNOWNS: [&str; 5] = ["x", "v", "theta", "omega", "F"];
/// The outputs.
const OUTPUTS: [&str; 5] = ["x", "v", "theta", "omega", "phi"];

/// Sets all six parameters (allowed in the instantiated state).
fn set_params(fmu: &Fmu, p: &Params) {
    let (names, values): (Vec<_>, Vec<_>) = p.named().into_iter().unzip();
    fmu.set(&names, &values);
}

/// The Jacobian rows of `unknowns` wrt [`KNOWNS`], one column (unit seed) per call.
fn jacobian_by_columns(fmu: &Fmu, unknowns: &[&str]) -> Vec<[f64; 5]> {
    let unknown = vrs(unknowns);
    let mut rows = vec![[f64::NAN; 5]; unknowns.len()];
    for (j, known) in KNOWNS.iter().enumerate() {
        let col = fmu.directional_derivative(&unknown, &[vr(known)], &[1.0]);
        for (row, v) in rows.iter_mut().zip(col) {
            row[j] = v;
        }
    }
    rows
}

/// The Jacobian of the state derivatives.
fn state_jacobian(fmu: &Fmu) -> [[f64; 5]; 4] {
    let rows = jacobian_by_columns(fmu, &DERIVATIVES);
    [rows[0], rows[1], rows[2], rows[3]]
}

/// `|got - want| <= rel |want| + abs`, per element, with a useful message.
#[track_caller]
fn assert_close(got: &[[f64; 5]; 4], want: &[[f64; 5]; 4], rel: f64, abs: f64, what: &str) {
    for i in 0..4 {
        for j in 0..5 {
            let (g, w) = (got[i][j], want[i][j]);
            assert!(
                (g - w).abs() <= rel * w.abs() + abs,
                "{what}: d {} / d {} = {g:e}, expected {w:e}",
                DERIVATIVES[i],
                KNOWNS[j]
            );
        }
    }
}

/// A Co-Simulation instance with `params` (set when instantiated), initialized.
fn initialized_cs(name: &str, params: Option<&Params>) -> Fmu {
    let f = pendulum(name);
    if let Some(p) = params {
        set_params(&f, p);
    }
    f.init();
    f
}

/// A Model Exchange instance in continuous-time mode.
fn continuous_me(name: &str, params: Option<&Params>) -> Fmu {
    let f = pendulum_me(name);
    if let Some(p) = params {
        set_params(&f, p);
    }
    f.init();
    let (s, info) = f.new_discrete_states();
    assert_eq!(s, fmi2OK);
    assert_eq!(info.new_discrete_states_needed, fmi2False);
    assert_eq!(f.enter_continuous_time_mode(), fmi2OK);
    f
}

/// Moves a continuous-time-mode ME instance to state `s` with force `F`.
#[allow(non_snake_case)]
fn move_to(fmu: &Fmu, s: [f64; 4], F: f64) {
    assert_eq!(fmu.set_continuous_states(&s), fmi2OK);
    assert_eq!(fmu.set_real(&[vr("F")], &[F]), fmi2OK);
}

#[test]
fn upright_jacobian_is_the_linear_model() {
    let want = linear_model(&TUTORIAL);
    let f = initialized_cs("upright", None);
    // The start values are the upright equilibrium at rest, F = 0.
    assert_eq!(
        f.get_real(&vrs(&["x", "v", "theta", "omega", "F"])),
        [0.0, 0.0, PI, 0.0, 0.0]
    );
    let j = state_jacobian(&f);
    // sin(pi) is 1.2e-16 in floating point, hence the tiny absolute slack.
    assert_close(&j, &want, 1e-9, 1e-12, "upright, tutorial parameters");

    // The published figures (4 decimals).
    for ((r, c), v) in reference::PUBLISHED_LINEAR_MODEL {
        assert!(
            (j[r][c] - v).abs() < 0.5e-4 + 1e-12,
            "J[{r}][{c}] = {} is not the published {v}",
            j[r][c]
        );
    }
    for (r, c) in [(0, 1), (2, 3)] {
        assert_eq!(j[r][c], 1.0, "kinematic row {r}");
    }
    assert!(f.errors().is_empty(), "{:?}", f.errors());
}

#[test]
fn other_parameters_follow_the_same_formulas() {
    let sets = [
        Params {
            M: 1.2,
            m: 0.35,
            b: 0.4,
            l: 0.55,
            I: 0.02,
            g: 9.81,
        },
        Params {
            M: 3.0,
            m: 1.0,
            b: 0.0,
            l: 1.0,
            I: 0.0,
            g: 1.62,
        },
        Params {
            M: 0.05,
            m: 2.0,
            b: 2.5,
            l: 0.1,
            I: 0.3,
            g: 9.8,
        },
    ];
    for p in &sets {
        let want = linear_model(p);
        let cs = initialized_cs("cs", Some(p));
        assert_close(
            &state_jacobian(&cs),
            &want,
            1e-9,
            1e-12,
            &format!("CS {p:?}"),
        );
        let me = continuous_me("me", Some(p));
        assert_close(
            &state_jacobian(&me),
            &want,
            1e-9,
            1e-12,
            &format!("ME {p:?}"),
        );
        assert!(cs.errors().is_empty() && me.errors().is_empty());
    }
}

/// States away from equilibrium, with a force; (state, F).
fn test_points() -> Vec<([f64; 4], f64)> {
    vec![
        ([0.3, -1.2, 2.0, 4.0], 12.0),
        ([-5.0, 3.0, -7.5, -2.5], -3.5),
        ([1.0, 0.5, 0.0, 0.1], 0.7),
        ([0.1, 0.2, PI / 2.0, 1.0], 1000.0),
        ([2.0, -0.4, 4.0, -6.0], -20.0),
    ]
}

#[test]
#[allow(non_snake_case)]
fn away_from_equilibrium_the_jacobian_matches_finite_differences() {
    let other = Params {
        b: 0.7,
        m: 0.4,
        ..TUTORIAL
    };
    for p in [TUTORIAL, other] {
        let me = continuous_me("me", Some(&p));
        for (s, F) in test_points() {
            move_to(&me, s, F);
            // The independent implementation is the FMU's right-hand side.
            let dx = me.derivatives();
            let mine = rhs(&p, s, F);
            for i in 0..4 {
                assert!(
                    (dx[i] - mine[i]).abs() <= 1e-12 * mine[i].abs().max(1.0),
                    "{s:?}, F = {F}: der {i}: FMU {} vs {}",
                    dx[i],
                    mine[i]
                );
            }
            let j = state_jacobian(&me);
            let fd = jacobian_by_differences(&p, s, F);
            for r in 0..4 {
                for c in 0..5 {
                    let scale = fd[r][c].abs().max(1.0);
                    assert!(
                        (j[r][c] - fd[r][c]).abs() <= 1e-6 * scale,
                        "{p:?} at {s:?}, F = {F}: d {} / d {} = {}, central difference {}",
                        DERIVATIVES[r],
                        KNOWNS[c],
                        j[r][c],
                        fd[r][c]
                    );
                }
            }
        }
        assert!(me.errors().is_empty(), "{:?}", me.errors());
    }
}

/// A Co-Simulation instance whose states are set in initialization mode
/// gives the same Jacobian there and at the first communication point as
/// the ME instance at the same point.
#[test]
#[allow(non_snake_case)]
fn co_simulation_and_model_exchange_agree_off_equilibrium() {
    let me = continuous_me("me", None);
    for (s, F) in test_points() {
        move_to(&me, s, F);
        let want = state_jacobian(&me);
        let cs = pendulum("cs");
        assert_eq!(cs.setup(None, 0.0, None), fmi2OK);
        assert_eq!(cs.enter_init(), fmi2OK);
        let names = vrs(&["x", "v", "theta", "omega", "F"]);
        assert_eq!(cs.set_real(&names, &[s[0], s[1], s[2], s[3], F]), fmi2OK);
        let in_init = state_jacobian(&cs);
        assert_close(&in_init, &want, 0.0, 0.0, "initialization mode");
        assert_eq!(cs.exit_init(), fmi2OK);
        let at_point = state_jacobian(&cs);
        assert_close(&at_point, &want, 0.0, 0.0, "stepComplete");
    }
}

#[test]
#[allow(non_snake_case)]
fn combined_seeds_are_the_sum_of_the_columns() {
    let me = continuous_me("me", None);
    let unknown_names = ["v", "a", "omega", "alpha", "x", "theta", "phi"];
    let unknown = vrs(&unknown_names);
    for (s, F) in test_points() {
        move_to(&me, s, F);
        let rows = jacobian_by_columns(&me, &unknown_names);
        let seeds = [
            (
                vec!["x", "v", "theta", "omega", "F"],
                vec![0.3, -0.7, 1.1, 0.25, -2.0],
            ),
            (vec!["F", "theta"], vec![1.5, -4.0]),
            (vec!["omega", "v", "x"], vec![1e3, 2.0, -1e-3]),
            // The same known twice: the seeds add up.
            (vec!["theta", "theta", "F"], vec![0.5, 0.25, 1.0]),
        ];
        for (names, seed) in seeds {
            let got = me.directional_derivative(&unknown, &vrs(&names), &seed);
            for (i, row) in rows.iter().enumerate() {
                let mut want = 0.0;
                let mut scale = 0.0;
                for (n, dv) in names.iter().zip(&seed) {
                    let c = KNOWNS.iter().position(|k| k == n).unwrap();
                    want += row[c] * dv;
                    scale += (row[c] * dv).abs();
                }
                assert!(
                    (got[i] - want).abs() <= 1e-12 * scale.max(1e-300),
                    "{s:?}: d {} along {names:?} {seed:?} = {}, the columns give {want}",
                    unknown_names[i],
                    got[i]
                );
            }
        }
        // No known: every directional derivative is 0.
        assert_eq!(me.directional_derivative(&unknown, &[], &[]), vec![0.0; 7]);
        // No unknown: nothing to do.
        assert!(
            me.directional_derivative(&[], &[vr("x")], &[1.0])
                .is_empty()
        );
    }
}

#[test]
#[allow(non_snake_case)]
fn output_rows_are_rows_of_the_identity() {
    let me = continuous_me("me", None);
    let mut points = test_points();
    points.push(([0.0, 0.0, PI, 0.0], 0.0));
    // phi wraps at the seam theta = 0 (mod 2 pi); its derivative is 1 elsewhere.
    points.push(([0.0, 0.0, 3.0 * PI + 0.2, 0.0], 0.0));
    for (s, F) in points {
        move_to(&me, s, F);
        let rows = jacobian_by_columns(&me, &OUTPUTS);
        // x, v, theta, omega are the states themselves; phi = theta - pi (wrapped).
        let want: [[f64; 5]; 5] = [
            [1.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0, 0.0, 0.0],
        ];
        for (i, row) in rows.iter().enumerate() {
            assert_eq!(row, &want[i], "{s:?}: row of {}", OUTPUTS[i]);
        }
    }
}

/// One refusal: status fmi2Error, one error message naming the function,
/// and the instance's serialized state unchanged.
#[track_caller]
fn assert_refused(fmu: &Fmu, label: &str, call: impl FnOnce(&Fmu) -> fmi2Status) {
    fmu.clear_log();
    let before = fmu.serialize_now();
    fmu.clear_log();
    let s = call(fmu);
    assert_eq!(s, fmi2Error, "{label}: status");
    assert_refusal_logged(fmu, "fmi2GetDirectionalDerivative");
    assert!(
        fmu.serialize_now() == before,
        "{label}: the instance changed"
    );
    fmu.clear_log();
}

/// `fmi2GetDirectionalDerivative` with one unknown and one known.
fn one(fmu: &Fmu, unknown: fmi2ValueReference, known: fmi2ValueReference, dv: f64) -> fmi2Status {
    let mut out = [f64::NAN];
    fmu.directional_derivative_into(&[unknown], &[known], &[dv], &mut out)
}

#[test]
fn bad_arguments_are_refused_and_change_nothing() {
    let cs = initialized_cs("subject", None);
    cs.pulse_run(0, 20);
    let me = continuous_me("subject", None);
    move_to(&me, [0.3, -1.2, 2.0, 4.0], 12.0);
    let (a, alpha) = (vr("a"), vr("alpha"));
    for f in [&cs, &me] {
        // Knowns that are not knowns: a parameter, time, a local, a state
        // derivative that is no state, an output that is no state, no variable.
        for (label, known) in [
            ("parameter M", vr("M")),
            ("parameter fixedStep", vr("fixedStep")),
            ("time", 0),
            ("local N", vr("N")),
            ("derivative a", a),
            ("output phi", vr("phi")),
            ("value reference 999", 999),
            ("value reference u32::MAX", u32::MAX),
        ] {
            assert_refused(f, &format!("known {label}"), |f| one(f, a, known, 1.0));
        }
        // Unknowns that are not unknowns: locals, the input, parameters, time.
        for (label, unknown) in [
            ("local N", vr("N")),
            ("local P", vr("P")),
            ("input F", vr("F")),
            ("parameter M", vr("M")),
            ("time", 0),
            ("value reference 999", 999),
        ] {
            assert_refused(f, &format!("unknown {label}"), |f| {
                one(f, unknown, vr("x"), 1.0)
            });
        }
        // A bad unknown after good ones, a bad known after good ones.
        assert_refused(f, "good then bad unknown", |f| {
            let mut out = [f64::NAN; 3];
            f.directional_derivative_into(&[a, alpha, vr("N")], &[vr("theta")], &[1.0], &mut out)
        });
        assert_refused(f, "good then bad known", |f| {
            let mut out = [f64::NAN; 2];
            f.directional_derivative_into(
                &[a, alpha],
                &[vr("theta"), vr("g")],
                &[1.0, 1.0],
                &mut out,
            )
        });
        // Seeds that are not finite.
        for dv in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_refused(f, &format!("seed {dv}"), |f| one(f, a, vr("theta"), dv));
        }
        // NULL arrays with n > 0.
        let (unknown, known, dv) = ([a], [vr("theta")], [1.0]);
        let mut out = [f64::NAN];
        let out_ptr = out.as_mut_ptr();
        for (label, u, k, d, o) in [
            (
                "vUnknown_ref NULL",
                ptr::null(),
                known.as_ptr(),
                dv.as_ptr(),
                out_ptr,
            ),
            (
                "vKnown_ref NULL",
                unknown.as_ptr(),
                ptr::null(),
                dv.as_ptr(),
                out_ptr,
            ),
            (
                "dvKnown NULL",
                unknown.as_ptr(),
                known.as_ptr(),
                ptr::null(),
                out_ptr,
            ),
            (
                "dvUnknown NULL",
                unknown.as_ptr(),
                known.as_ptr(),
                dv.as_ptr(),
                ptr::null_mut(),
            ),
        ] {
            assert_refused(f, label, |f| {
                // SAFETY: every non-NULL pointer points to one element, as
                // the counts of 1 say; the NULL one is the misuse under test.
                unsafe { api::fmi2GetDirectionalDerivative(f.c, u, 1, k, 1, d, o) }
            });
        }
        // NULL arrays with n = 0 are fine.
        // SAFETY: no element is read or written when both counts are 0.
        let s = unsafe {
            api::fmi2GetDirectionalDerivative(
                f.c,
                ptr::null(),
                0,
                ptr::null(),
                0,
                ptr::null(),
                ptr::null_mut(),
            )
        };
        assert_eq!(s, fmi2OK, "empty call with NULL arrays");
        assert!(f.errors().is_empty(), "{:?}", f.errors());
    }
    // The instances still work: the CS one steps on, the ME one still
    // gives its Jacobian.
    cs.pulse_run(20, 20);
    assert!(state_jacobian(&me)[1][2].is_finite());
}

#[test]
fn allowed_in_the_initialized_states_refused_when_instantiated() {
    let want = linear_model(&TUTORIAL);
    let check = |f: &Fmu, label: &str| {
        let before = f.serialize_now();
        assert_close(&state_jacobian(f), &want, 1e-9, 1e-12, label);
        assert!(
            f.serialize_now() == before,
            "{label}: the call changed the instance"
        );
        assert!(f.errors().is_empty(), "{label}: {:?}", f.errors());
    };
    for fmu_type in [fmi2CoSimulation, fmi2ModelExchange] {
        let f = PENDULUM.instance("subject", fmu_type, false);
        assert_refused(&f, "instantiated", |f| one(f, vr("a"), vr("theta"), 1.0));
        assert_eq!(f.setup(None, 0.0, None), fmi2OK);
        assert_refused(&f, "instantiated, after setup", |f| {
            one(f, vr("a"), vr("theta"), 1.0)
        });
        assert_eq!(f.enter_init(), fmi2OK);
        check(&f, "initialization mode");
        assert_eq!(f.exit_init(), fmi2OK);
        if fmu_type == fmi2CoSimulation {
            check(&f, "stepComplete");
        } else {
            check(&f, "event mode");
            assert_eq!(f.new_discrete_states().0, fmi2OK);
            check(&f, "event mode, after fmi2NewDiscreteStates");
            assert_eq!(f.enter_continuous_time_mode(), fmi2OK);
            check(&f, "continuous-time mode");
            assert_eq!(f.enter_event_mode(), fmi2OK);
            check(&f, "event mode again");
        }
        assert_eq!(f.terminate(), fmi2OK);
        check(&f, "terminated");
        assert_eq!(f.reset(), fmi2OK);
        assert_refused(&f, "instantiated after fmi2Reset", |f| {
            one(f, vr("a"), vr("theta"), 1.0)
        });
    }
}

/// One `<Unknown>` of a ModelStructure list, by names: its variable and its
/// dependencies (`None`: the attribute is absent, which means "all knowns").
#[derive(Debug)]
struct Unknown {
    name: String,
    dependencies: Option<Vec<String>>,
}

/// The ModelStructure list `list` of the model description, by names.
fn by_names(list: &[model_description::Unknown]) -> Vec<Unknown> {
    let md = &PENDULUM.description;
    list.iter()
        .map(|u| Unknown {
            name: md.by_vr(u.value_reference).name.clone(),
            dependencies: u
                .dependencies
                .as_ref()
                .map(|d| d.iter().map(|&vr| md.by_vr(vr).name.clone()).collect()),
        })
        .collect()
}

#[test]
fn declared_dependencies_cover_every_nonzero_partial() {
    let md = &PENDULUM.description;
    assert_eq!(md.variables[0].name, "time");
    for (i, v) in md.variables.iter().enumerate() {
        assert_eq!(
            v.value_reference as usize,
            i,
            "{}: index {} is value reference + 1",
            v.name,
            i + 1
        );
    }
    let outputs = by_names(&md.outputs);
    let derivatives = by_names(&md.derivatives);
    let listed = |l: &[Unknown]| l.iter().map(|u| u.name.clone()).collect::<Vec<_>>();
    assert_eq!(listed(&outputs), OUTPUTS, "the Outputs list");
    assert_eq!(
        listed(&derivatives),
        DERIVATIVES,
        "the Derivatives list, in state order"
    );

    let unknowns: Vec<&Unknown> = outputs.iter().chain(&derivatives).collect();
    let unknown_names: Vec<&str> = unknowns.iter().map(|u| u.name.as_str()).collect();
    // Dependencies may only name knowns (states and inputs).
    for u in &unknowns {
        for d in u.dependencies.iter().flatten() {
            assert!(
                KNOWNS.contains(&d.as_str()),
                "{}: dependency {d} is not a state or an input",
                u.name
            );
        }
    }

    let me = continuous_me("me", None);
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut uniform = |lo, hi| rng.uniform(lo, hi);
    // Which declared dependencies were seen nonzero somewhere (tightness).
    let mut seen = vec![[false; 5]; unknowns.len()];
    for _ in 0..8 {
        let s = [
            uniform(-5.0, 5.0),
            uniform(-3.0, 3.0),
            uniform(-10.0, 10.0),
            uniform(-6.0, 6.0),
        ];
        let force = uniform(-50.0, 50.0);
        move_to(&me, s, force);
        let rows = jacobian_by_columns(&me, &unknown_names);
        for (k, (u, row)) in unknowns.iter().zip(&rows).enumerate() {
            for (c, known) in KNOWNS.iter().enumerate() {
                let declared = u
                    .dependencies
                    .as_ref()
                    .is_none_or(|d| d.iter().any(|n| n == known));
                if row[c] != 0.0 {
                    seen[k][c] = true;
                    assert!(
                        declared,
                        "{} of the {} list: d/d {known} = {} at {s:?}, F = {force}, but {known} \
                         is not among its declared dependencies {:?}",
                        u.name,
                        if k < outputs.len() {
                            "Outputs"
                        } else {
                            "Derivatives"
                        },
                        row[c],
                        u.dependencies
                    );
                }
            }
        }
    }
    // And no declared dependency is spurious at these states.
    for (k, u) in unknowns.iter().enumerate() {
        for d in u.dependencies.iter().flatten() {
            let c = KNOWNS.iter().position(|k| k == d).unwrap();
            assert!(
                seen[k][c],
                "{}: declared dependency {d} was always 0",
                u.name
            );
        }
    }
}
