//! The re-entrancy matrix (issue 17): every FMI 3.0 function that takes an
//! instance, called from inside the intermediate-update callback of
//! `fmi3DoStep`, once plain and once after a refused call.
//!
//! FMI 3.0.2 (4.2.1, Intermediate Update Mode) allows there only
//! `fmi3Get{VariableType}` and `fmi3GetOutputDerivatives` of the registered
//! intermediate variables and `fmi3Set{VariableType}` of intermediate
//! inputs (this FMU has none); a getter, or a setter of a type without
//! variables, that names none is empty and succeeds (the setters of Int32
//! and Int64, which the runtime serves, are refused even empty). Each value
//! call refused inside is accepted outside the callback, so the refusal is
//! the re-entrancy rule's. Everything else is refused with fmi3Error,
//! and a refused call changes nothing: the next call inside gets the same
//! answer, the instance is never freed or reset under the running step,
//! and the step then ends with fmi3Error with the FMU as before the step,
//! Terminated (2.3.1). When every call inside was accepted, the step goes
//! on and returns fmi3OK. Run under ASan and valgrind by scripts/hardening.

mod common3;

use std::ptr::{null, null_mut};
use std::sync::{Arc, LazyLock, Mutex, OnceLock};

use common3::*;
use fmi3Status::*;

fn api() -> &'static Fmi3Functions {
    &PENDULUM3.functions
}

/// The registered intermediate variable, an input and an enumeration
/// (Int64 in FMI 3.0) parameter, which are not. The pendulum has no Int32
/// variable, and no Int64 one it can set in Step Mode: those calls are
/// made empty (accepted), and the refusals of a variable's value inside are
/// those of F and solver, which the same calls outside the callback accept
/// (`refused_inside_but_accepted_outside`).
static X: LazyLock<u32> = LazyLock::new(|| vr3("x"));
static F: LazyLock<u32> = LazyLock::new(|| vr3("F"));
static SOLVER: LazyLock<u32> = LazyLock::new(|| vr3("solver"));

/// One call inside the callback: on the instance calling back, with the
/// instance's environment (its log) to read what a call without status did.
type Call = fn(fmi3Instance, &Env3) -> fmi3Status;

/// What Intermediate Update Mode accepts.
const ACCEPTED: &[&str] = &[
    "fmi3GetFloat64(x)",
    "fmi3GetOutputDerivatives(x)",
    "fmi3GetFloat32()",
    "fmi3GetInt8()",
    "fmi3GetInt32()",
    "fmi3GetBoolean()",
    "fmi3GetString()",
    "fmi3GetBinary()",
    "fmi3GetUInt8()",
    "fmi3GetInt16()",
    "fmi3GetUInt16()",
    "fmi3GetUInt32()",
    "fmi3GetUInt64()",
    "fmi3SetFloat32()",
    "fmi3SetInt8()",
    "fmi3SetUInt8()",
    "fmi3SetInt16()",
    "fmi3SetUInt16()",
    "fmi3SetUInt32()",
    "fmi3SetUInt64()",
    "fmi3SetBoolean()",
    "fmi3SetString()",
    "fmi3SetBinary()",
];

/// Every function that takes an instance, with harmless arguments: all
/// pointers valid for the counts passed.
// SAFETY (every entry): `c` is the live instance calling back; each array
// holds the count passed with it, each output is writable.
fn matrix() -> Vec<(&'static str, Call)> {
    macro_rules! empty_get {
        ($name:literal, $f:ident, $t:ty) => {
            ($name, |c, _| unsafe {
                let mut v: [$t; 0] = [];
                (api().$f)(c, null(), 0, v.as_mut_ptr(), 0)
            })
        };
    }
    macro_rules! empty_set {
        ($name:literal, $f:ident) => {
            ($name, |c, _| unsafe { (api().$f)(c, null(), 0, null(), 0) })
        };
    }
    // A Float64 array with room for the four states, `$n` of them asked for.
    macro_rules! into_states {
        ($name:literal, $f:ident, $n:literal) => {
            ($name, |c, _| unsafe {
                let mut v = [0.0; 4];
                (api().$f)(c, v.as_mut_ptr(), $n)
            })
        };
    }
    vec![
        ("fmi3GetFloat64(x)", |c, _| unsafe {
            let mut v = f64::NAN;
            (api().fmi3GetFloat64)(c, &*X, 1, &mut v, 1)
        }),
        ("fmi3GetFloat64(F)", |c, _| unsafe {
            let mut v = f64::NAN;
            (api().fmi3GetFloat64)(c, &*F, 1, &mut v, 1)
        }),
        ("fmi3GetOutputDerivatives(x)", |c, _| unsafe {
            let mut v = f64::NAN;
            (api().fmi3GetOutputDerivatives)(c, &*X, 1, &1, &mut v, 1)
        }),
        ("fmi3SetFloat64(F)", |c, _| unsafe {
            (api().fmi3SetFloat64)(c, &*F, 1, &1.0, 1)
        }),
        empty_get!("fmi3GetFloat32()", fmi3GetFloat32, f32),
        empty_get!("fmi3GetInt8()", fmi3GetInt8, i8),
        empty_get!("fmi3GetBoolean()", fmi3GetBoolean, u8),
        empty_get!("fmi3GetString()", fmi3GetString, fmi3String),
        empty_get!("fmi3GetUInt8()", fmi3GetUInt8, u8),
        empty_get!("fmi3GetInt16()", fmi3GetInt16, i16),
        empty_get!("fmi3GetUInt16()", fmi3GetUInt16, u16),
        empty_get!("fmi3GetUInt32()", fmi3GetUInt32, u32),
        empty_get!("fmi3GetUInt64()", fmi3GetUInt64, u64),
        empty_set!("fmi3SetInt8()", fmi3SetInt8),
        empty_set!("fmi3SetUInt8()", fmi3SetUInt8),
        empty_set!("fmi3SetInt16()", fmi3SetInt16),
        empty_set!("fmi3SetUInt16()", fmi3SetUInt16),
        empty_set!("fmi3SetUInt32()", fmi3SetUInt32),
        empty_set!("fmi3SetUInt64()", fmi3SetUInt64),
        empty_set!("fmi3SetBoolean()", fmi3SetBoolean),
        empty_set!("fmi3SetString()", fmi3SetString),
        empty_get!("fmi3GetInt32()", fmi3GetInt32, i32),
        ("fmi3GetInt64(solver)", |c, _| unsafe {
            let mut v = 0;
            (api().fmi3GetInt64)(c, &*SOLVER, 1, &mut v, 1)
        }),
        ("fmi3GetBinary()", |c, _| unsafe {
            (api().fmi3GetBinary)(c, null(), 0, null_mut(), null_mut(), 0)
        }),
        empty_set!("fmi3SetFloat32()", fmi3SetFloat32),
        empty_set!("fmi3SetInt32()", fmi3SetInt32),
        empty_set!("fmi3SetInt64()", fmi3SetInt64),
        ("fmi3SetBinary()", |c, _| unsafe {
            (api().fmi3SetBinary)(c, null(), 0, null(), null(), 0)
        }),
        ("fmi3SetDebugLogging", |c, _| unsafe {
            (api().fmi3SetDebugLogging)(c, fmi3True, 0, null())
        }),
        ("fmi3EnterInitializationMode", |c, _| unsafe {
            (api().fmi3EnterInitializationMode)(c, fmi3False, 0.0, 0.0, fmi3False, 0.0)
        }),
        ("fmi3ExitInitializationMode", |c, _| unsafe {
            (api().fmi3ExitInitializationMode)(c)
        }),
        ("fmi3EnterEventMode", |c, _| unsafe {
            (api().fmi3EnterEventMode)(c)
        }),
        ("fmi3Terminate", |c, _| unsafe { (api().fmi3Terminate)(c) }),
        ("fmi3Reset", |c, _| unsafe { (api().fmi3Reset)(c) }),
        ("fmi3FreeInstance", |c, env| {
            // No status: the refusal is the message naming it (and the
            // step's error, and the instance alive after: step_with).
            let before = env.records().len();
            // SAFETY: as above.
            unsafe { (api().fmi3FreeInstance)(c) };
            refusal_logged(&env.records()[before..], "fmi3FreeInstance")
        }),
        ("fmi3GetFMUState", |c, _| unsafe {
            let mut st: fmi3FMUState = null_mut();
            let s = (api().fmi3GetFMUState)(c, &mut st);
            assert!(st.is_null(), "a refused fmi3GetFMUState made a state");
            s
        }),
        ("fmi3SetFMUState", |c, _| unsafe {
            (api().fmi3SetFMUState)(c, null_mut())
        }),
        ("fmi3FreeFMUState", |c, _| unsafe {
            let mut st: fmi3FMUState = null_mut();
            (api().fmi3FreeFMUState)(c, &mut st)
        }),
        ("fmi3SerializedFMUStateSize", |c, _| unsafe {
            let mut n = 0;
            (api().fmi3SerializedFMUStateSize)(c, null_mut(), &mut n)
        }),
        ("fmi3SerializeFMUState", |c, _| unsafe {
            (api().fmi3SerializeFMUState)(c, null_mut(), null_mut(), 0)
        }),
        ("fmi3DeserializeFMUState", |c, _| unsafe {
            let mut st: fmi3FMUState = null_mut();
            let b = [0u8; 8];
            (api().fmi3DeserializeFMUState)(c, b.as_ptr(), b.len(), &mut st)
        }),
        ("fmi3GetDirectionalDerivative", |c, _| unsafe {
            let mut v = f64::NAN;
            (api().fmi3GetDirectionalDerivative)(c, &*X, 1, &*X, 1, &1.0, 1, &mut v, 1)
        }),
        ("fmi3GetAdjointDerivative", |c, _| unsafe {
            let mut v = f64::NAN;
            (api().fmi3GetAdjointDerivative)(c, &*X, 1, &*X, 1, &1.0, 1, &mut v, 1)
        }),
        ("fmi3EnterConfigurationMode", |c, _| unsafe {
            (api().fmi3EnterConfigurationMode)(c)
        }),
        ("fmi3ExitConfigurationMode", |c, _| unsafe {
            (api().fmi3ExitConfigurationMode)(c)
        }),
        ("fmi3GetClock", |c, _| unsafe {
            (api().fmi3GetClock)(c, null(), 0, null_mut())
        }),
        ("fmi3SetClock", |c, _| unsafe {
            (api().fmi3SetClock)(c, null(), 0, null())
        }),
        ("fmi3GetNumberOfVariableDependencies", |c, _| unsafe {
            let mut n = 0;
            (api().fmi3GetNumberOfVariableDependencies)(c, *X, &mut n)
        }),
        ("fmi3GetVariableDependencies", |c, _| unsafe {
            (api().fmi3GetVariableDependencies)(
                c,
                *X,
                null_mut(),
                null_mut(),
                null_mut(),
                null_mut(),
                0,
            )
        }),
        ("fmi3GetIntervalDecimal", |c, _| unsafe {
            (api().fmi3GetIntervalDecimal)(c, null(), 0, null_mut(), null_mut())
        }),
        ("fmi3GetIntervalFraction", |c, _| unsafe {
            (api().fmi3GetIntervalFraction)(c, null(), 0, null_mut(), null_mut(), null_mut())
        }),
        ("fmi3GetShiftDecimal", |c, _| unsafe {
            (api().fmi3GetShiftDecimal)(c, null(), 0, null_mut())
        }),
        ("fmi3GetShiftFraction", |c, _| unsafe {
            (api().fmi3GetShiftFraction)(c, null(), 0, null_mut(), null_mut())
        }),
        ("fmi3SetIntervalDecimal", |c, _| unsafe {
            (api().fmi3SetIntervalDecimal)(c, null(), 0, null())
        }),
        ("fmi3SetIntervalFraction", |c, _| unsafe {
            (api().fmi3SetIntervalFraction)(c, null(), 0, null(), null())
        }),
        ("fmi3SetShiftDecimal", |c, _| unsafe {
            (api().fmi3SetShiftDecimal)(c, null(), 0, null())
        }),
        ("fmi3SetShiftFraction", |c, _| unsafe {
            (api().fmi3SetShiftFraction)(c, null(), 0, null(), null())
        }),
        ("fmi3EvaluateDiscreteStates", |c, _| unsafe {
            (api().fmi3EvaluateDiscreteStates)(c)
        }),
        ("fmi3UpdateDiscreteStates", |c, _| unsafe {
            let (mut a, mut b, mut d, mut e, mut f, mut t) = (0, 0, 0, 0, 0, 0.0);
            (api().fmi3UpdateDiscreteStates)(c, &mut a, &mut b, &mut d, &mut e, &mut f, &mut t)
        }),
        ("fmi3EnterContinuousTimeMode", |c, _| unsafe {
            (api().fmi3EnterContinuousTimeMode)(c)
        }),
        ("fmi3CompletedIntegratorStep", |c, _| unsafe {
            let (mut e, mut t) = (0, 0);
            (api().fmi3CompletedIntegratorStep)(c, fmi3True, &mut e, &mut t)
        }),
        ("fmi3SetTime", |c, _| unsafe { (api().fmi3SetTime)(c, 0.5) }),
        ("fmi3SetContinuousStates", |c, _| unsafe {
            (api().fmi3SetContinuousStates)(c, [0.0; 4].as_ptr(), 4)
        }),
        into_states!(
            "fmi3GetContinuousStateDerivatives",
            fmi3GetContinuousStateDerivatives,
            4
        ),
        into_states!("fmi3GetEventIndicators", fmi3GetEventIndicators, 0),
        into_states!("fmi3GetContinuousStates", fmi3GetContinuousStates, 4),
        into_states!(
            "fmi3GetNominalsOfContinuousStates",
            fmi3GetNominalsOfContinuousStates,
            4
        ),
        ("fmi3GetNumberOfEventIndicators", |c, _| unsafe {
            let mut n = 0;
            (api().fmi3GetNumberOfEventIndicators)(c, &mut n)
        }),
        ("fmi3GetNumberOfContinuousStates", |c, _| unsafe {
            let mut n = 0;
            (api().fmi3GetNumberOfContinuousStates)(c, &mut n)
        }),
        ("fmi3EnterStepMode", |c, _| unsafe {
            (api().fmi3EnterStepMode)(c)
        }),
        ("fmi3DoStep", |c, _| unsafe {
            let (mut e, mut t, mut r, mut l) = (0, 0, 0, 0.0);
            (api().fmi3DoStep)(c, 0.0, 1e-3, fmi3False, &mut e, &mut t, &mut r, &mut l)
        }),
        ("fmi3ActivateModelPartition", |c, _| unsafe {
            (api().fmi3ActivateModelPartition)(c, 0, 0.0)
        }),
    ]
}

/// fmi3Error if `records` hold an Error message naming `function` (a
/// refusal), else fmi3OK: the status of a call that returns none.
fn refusal_logged(records: &[Record3], function: &str) -> fmi3Status {
    let refused = records
        .iter()
        .any(|r| r.status == fmi3Error && r.message.contains(function));
    if refused { fmi3Error } else { fmi3OK }
}

/// The statuses the calls inside the first intermediate update returned.
type Seen = Arc<Mutex<Option<Vec<fmi3Status>>>>;

/// One step of a fresh instance whose first intermediate update makes
/// `calls`; the step's status, the statuses inside, and whether the FMU is
/// then as before the step (Terminated after an error).
fn step_with(calls: Vec<Call>) -> (fmi3Status, Vec<fmi3Status>, bool) {
    let seen: Seen = Arc::default();
    let kept = Arc::clone(&seen);
    // The instance's environment, known once instantiated (below).
    let env: Arc<OnceLock<usize>> = Arc::default();
    let env_inside = Arc::clone(&env);
    let mut calls = Some(calls);
    let on_update: OnUpdate = Box::new(move |c, _| {
        if let Some(calls) = calls.take() {
            let addr = *env_inside
                .get()
                .expect("the environment is set before the step");
            // SAFETY: the boxed `Env3` of `f` below, which outlives its step.
            let env = unsafe { &*(addr as *const Env3) };
            *kept.lock().unwrap() = Some(calls.iter().map(|call| call(c, env)).collect());
        }
        Reply::default()
    });
    let f = pendulum3_with(
        "reentry",
        CsOptions {
            logging_on: true,
            required: vec![*X],
            on_update: Some(on_update),
            ..CsOptions::default()
        },
    );
    env.set(std::ptr::from_ref::<Env3>(&f.env) as usize)
        .expect("set once");
    f.init();
    let before = f.serialize_now();
    let (status, _) = f.do_step(0.0, H);
    let inside = seen.lock().unwrap().take().expect("no intermediate update");
    let as_before = f.serialize_now() == with_machine_state(&before, TERMINATED);
    // The instance is alive and usable: it steps again after a reset.
    assert_eq!(f.reset(), fmi3OK);
    f.init();
    assert_eq!(f.do_step(0.0, H).0, fmi3OK, "{:?}", f.records());
    (status, inside, as_before)
}

#[test]
fn every_function_inside_the_intermediate_update() {
    let refused: Call = |c, _| {
        let mut v = f64::NAN;
        // SAFETY: the live instance calling back; one value each.
        unsafe { (api().fmi3GetFloat64)(c, &*F, 1, &mut v, 1) }
    };
    for (name, call) in matrix() {
        let accepted = ACCEPTED.contains(&name);
        let expected = if accepted { fmi3OK } else { fmi3Error };

        let (step, inside, as_before) = step_with(vec![call]);
        assert_eq!(inside, [expected], "{name} inside the callback");
        if accepted {
            assert_eq!(step, fmi3OK, "{name}: the step goes on");
        } else {
            assert_eq!(step, fmi3Error, "{name}: the step ends with the error");
            assert!(as_before, "{name}: the FMU is not as before the step");
        }

        // After a refused call the answer is the same: nothing changed.
        let (step, inside, as_before) = step_with(vec![refused, call, refused]);
        assert_eq!(
            inside,
            [fmi3Error, expected, fmi3Error],
            "{name} after a refused call"
        );
        assert_eq!(step, fmi3Error, "{name} after a refused call");
        assert!(as_before, "{name} after a refused call: not as before");
    }
}

/// The matrix names every function of the FMI 3.0 API that takes an
/// instance, and nothing else: the harness's table of the 75 functions
/// (written from `fmi3FunctionTypes.h`, its count checked against the
/// standard's when it compiles, each name bound to the FMU's export by
/// `fmi3_functions!`) less fmi3GetVersion and the three instantiate
/// functions.
#[test]
fn the_matrix_covers_every_function() {
    let mut names: Vec<&str> = matrix()
        .iter()
        .map(|(n, _)| n.split('(').next().unwrap())
        .collect();
    names.sort_unstable();
    names.dedup();
    let mut api: Vec<&str> = Fmi3Functions::NAMES
        .iter()
        .copied()
        .filter(|n| *n != "fmi3GetVersion" && !n.starts_with("fmi3Instantiate"))
        .collect();
    api.sort_unstable();
    assert_eq!(api.len(), 75 - 4, "{api:?}");
    assert_eq!(names, api, "the matrix against the API's functions");
}

/// The getters and setters the matrix sees refused inside the callback are
/// refused for the re-entrancy rule only: outside the callback, in Step
/// Mode, the same calls are accepted.
#[test]
fn refused_inside_but_accepted_outside() {
    let f = pendulum3("reentry outside");
    f.init();
    let value_calls: Vec<(&str, Call)> = matrix()
        .into_iter()
        .filter(|(n, _)| n.contains('(') && !ACCEPTED.contains(n))
        .collect();
    let names: Vec<&str> = value_calls.iter().map(|(n, _)| *n).collect();
    assert!(names.len() >= 3, "{names:?}");
    for (name, call) in value_calls {
        assert_eq!(
            call(f.c, &f.env),
            fmi3OK,
            "{name} outside: {:?}",
            f.records()
        );
    }
}
