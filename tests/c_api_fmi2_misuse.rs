//! Misuse of the C API. Every refusal must
//!
//! - return fmi2Error (NULL for fmi2Instantiate),
//! - log one fmi2Error message, in category logStatusError, naming the
//!   function (FMI 2.0.5, 2.1.5: fmi2Error "the FMU encountered an error";
//!   the instance stays usable as this runtime documents),
//! - leave the instance unchanged: its serialized FMU state equals that of a
//!   twin that never saw the bad call, and a valid continuation is
//!   bit-identical to the twin's (`common2::Refusal`).

mod common2;

use std::ffi::{CStr, c_char};
use std::ptr;

use common2::*;
use fmi2Status::*;

/// Where the bad call happens, and how a valid run continues from there.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Cs {
    /// Right after fmi2Instantiate.
    Instantiated,
    /// After SetupExperiment and EnterInitializationMode.
    InitMode,
    /// Initialized and stepped to t = 0.1 s (100 steps of the pulse run).
    Stepping,
    /// As `Stepping`, with stopTime = 0.2 s.
    SteppingWithStop,
    /// As `Stepping`, then fmi2Terminate.
    Terminated,
}
use Cs::*;

const PREPARED_STEPS: usize = 100;
const CONTINUED_STEPS: usize = 200;
/// The time after the prepared steps.
const T: f64 = PREPARED_STEPS as f64 * H;

impl Phase for Cs {
    fn prepare(self, name: &str) -> Fmu {
        let fmu = pendulum(name);
        match self {
            Instantiated => {}
            InitMode => {
                assert_eq!(fmu.setup(None, 0.0, None), fmi2OK);
                assert_eq!(fmu.enter_init(), fmi2OK);
            }
            Stepping | Terminated => fmu.init(),
            SteppingWithStop => fmu.init_with(None, 0.0, Some(0.2)),
        }
        if matches!(self, Stepping | SteppingWithStop | Terminated) {
            fmu.pulse_run(0, PREPARED_STEPS);
        }
        if self == Terminated {
            assert_eq!(fmu.terminate(), fmi2OK);
        }
        assert!(fmu.records().is_empty(), "{:?}", fmu.records());
        fmu
    }

    fn continue_run(self, fmu: &Fmu) -> Vec<[u64; 5]> {
        match self {
            Instantiated => {
                fmu.init();
                fmu.pulse_run(0, CONTINUED_STEPS)
            }
            InitMode => {
                assert_eq!(fmu.exit_init(), fmi2OK);
                fmu.pulse_run(0, CONTINUED_STEPS)
            }
            Stepping => fmu.pulse_run(PREPARED_STEPS, CONTINUED_STEPS),
            // Up to the stop time exactly.
            SteppingWithStop => fmu.pulse_run(PREPARED_STEPS, 100),
            // The outputs can still be read; then Reset and a new run.
            Terminated => {
                let v = fmu.get(&["x", "v", "theta", "omega", "time"]);
                let mut run = vec![[0, 1, 2, 3, 4].map(|i| v[i].to_bits())];
                assert_eq!(fmu.reset(), fmi2OK);
                fmu.init();
                run.extend(fmu.pulse_run(0, CONTINUED_STEPS));
                run
            }
        }
    }
}

/// A bad call and the function its message must name.
type Call = (&'static str, fn(&Fmu) -> fmi2Status);

/// A refusal: `(label, the phases the call is made in, a word the message
/// must also contain, the call)`.
type Row = (&'static str, &'static [Cs], Option<&'static str>, Call);

fn refusals(rows: &[Row]) -> Vec<Refusal<Cs>> {
    let mut out = vec![];
    for &(name, phases, reason, (function, call)) in rows {
        for &phase in phases {
            out.push(Refusal {
                name: name.into(),
                phase,
                function,
                reason,
                call: Box::new(call),
            });
        }
    }
    out
}

/// A bad `fmi2SetReal` of `(name, value)` pairs, as a [`Row`] has it.
type BadSet = (
    &'static str,
    &'static [Cs],
    Option<&'static str>,
    &'static [(&'static str, f64)],
);

fn set_reals(rows: &[BadSet]) -> Vec<Refusal<Cs>> {
    let mut out = vec![];
    for &(name, phases, reason, pairs) in rows {
        for &phase in phases {
            out.push(Refusal {
                name: name.into(),
                phase,
                function: "fmi2SetReal",
                reason,
                call: Box::new(move |f: &Fmu| {
                    let (names, values): (Vec<_>, Vec<f64>) = pairs.iter().copied().unzip();
                    f.set_real(&vrs(&names), &values)
                }),
            });
        }
    }
    out
}

const INSTANTIATED: &[Cs] = &[Instantiated];
const STEPPING: &[Cs] = &[Stepping];
const BEFORE_INIT_ENDS: &[Cs] = &[Instantiated, InitMode];
const ALWAYS: &[Cs] = &[Instantiated, InitMode, Stepping];

/// A NULL array with one element, as the label names it.
#[test]
fn null_arrays_with_nvr_above_zero_are_refused() {
    const GET: &[Cs] = &[InitMode, Stepping];
    const SET: &[Cs] = &[Instantiated, Stepping];
    const NULL: Option<&str> = Some("NULL");
    #[rustfmt::skip]
    let rows: [Row; 19] = [
        ("GetReal vr", GET, NULL, raw!(fmi2GetReal(ptr::null(), 1, [0.0].as_mut_ptr()))),
        ("GetReal value", GET, NULL, raw!(fmi2GetReal([vr("x")].as_ptr(), 1, ptr::null_mut()))),
        ("GetInteger vr", GET, NULL, raw!(fmi2GetInteger(ptr::null(), 1, [0].as_mut_ptr()))),
        ("GetInteger value", GET, NULL, raw!(fmi2GetInteger([vr("solver")].as_ptr(), 1, ptr::null_mut()))),
        ("GetBoolean both", GET, NULL, raw!(fmi2GetBoolean(ptr::null(), 1, ptr::null_mut()))),
        ("GetString both", GET, NULL, raw!(fmi2GetString(ptr::null(), 1, ptr::null_mut()))),
        ("SetReal vr", SET, NULL, raw!(fmi2SetReal(ptr::null(), 1, [1.0].as_ptr()))),
        ("SetReal value", SET, NULL, raw!(fmi2SetReal([vr("F")].as_ptr(), 1, ptr::null()))),
        ("SetBoolean both", SET, NULL, raw!(fmi2SetBoolean(ptr::null(), 1, ptr::null()))),
        ("SetString both", SET, NULL, raw!(fmi2SetString(ptr::null(), 1, ptr::null()))),
        ("SetInteger vr", BEFORE_INIT_ENDS, NULL, raw!(fmi2SetInteger(ptr::null(), 1, [1].as_ptr()))),
        ("SetInteger value", BEFORE_INIT_ENDS, NULL, raw!(fmi2SetInteger([vr("solver")].as_ptr(), 1, ptr::null()))),
        ("GetFMUstate", STEPPING, NULL, raw!(fmi2GetFMUstate(ptr::null_mut()))),
        ("SetFMUstate", STEPPING, NULL, raw!(fmi2SetFMUstate(ptr::null_mut()))),
        ("SerializedFMUstateSize state", STEPPING, NULL, raw!(fmi2SerializedFMUstateSize(ptr::null_mut(), &mut 0))),
        ("DeSerializeFMUstate data", STEPPING, NULL, ("fmi2DeSerializeFMUstate", |f| {
            let mut s: fmi2FMUstate = ptr::null_mut();
            // SAFETY: the NULL data is the misuse under test; `s` is writable.
            let status = unsafe { api::fmi2DeSerializeFMUstate(f.c, ptr::null(), 100, &mut s) };
            assert!(s.is_null(), "a refused deserialization returned a state");
            status
        })),
        ("GetRealStatus value", STEPPING, NULL, raw!(fmi2GetRealStatus(fmi2LastSuccessfulTime, ptr::null_mut()))),
        ("GetBooleanStatus value", STEPPING, NULL, raw!(fmi2GetBooleanStatus(fmi2Terminated, ptr::null_mut()))),
        ("SetDebugLogging categories", STEPPING, NULL, raw!(fmi2SetDebugLogging(fmi2True, 1, ptr::null()))),
    ];
    check_refusals(&refusals(&rows), fmi2Error);
}

#[test]
fn unknown_and_unsettable_variables_are_refused() {
    #[rustfmt::skip]
    let rows: [Row; 7] = [
        ("GetReal unknown VR", STEPPING, Some("9999"), ("fmi2GetReal", |f| f.get_real_into(&[vr("x"), 9999], &mut [0.0; 2]))),
        ("SetReal unknown VR", &[Instantiated, Stepping], Some("9999"), ("fmi2SetReal", |f| f.set_real(&[9999], &[1.0]))),
        // The wrong type.
        ("GetReal of the Integer solver", STEPPING, None, ("fmi2GetReal", |f| f.get_real_into(&[vr("solver")], &mut [0.0]))),
        ("GetInteger of the Real x", STEPPING, None, ("fmi2GetInteger", |f| f.get_integer(&[vr("x")]).0)),
        ("GetBoolean (there are none)", STEPPING, None, raw!(fmi2GetBoolean([vr("x")].as_ptr(), 1, [0].as_mut_ptr()))),
        ("SetInteger of the Real x", INSTANTIATED, None, ("fmi2SetInteger", |f| f.set_integer(&[vr("x")], &[1]))),
        ("SetReal of the Integer solver", INSTANTIATED, None, ("fmi2SetReal", |f| f.set_real(&[vr("solver")], &[1.0]))),
    ];
    let mut cases = refusals(&rows);
    // A fixed parameter after initialization (FMI 2.0.5, 4.2.4: only inputs
    // and tunable parameters in stepComplete).
    cases.extend(refusals(&[(
        "SetInteger solver",
        STEPPING,
        Some("solver"),
        ("fmi2SetInteger", |f| {
            f.set_integer(&[vr("solver")], &[solver_value("RK4")])
        }),
    )]));
    #[rustfmt::skip]
    let sets: [BadSet; 12] = [
        ("time", STEPPING, Some("time"), &[("time", 5.0)]),
        // Outputs that are calculated: never settable.
        ("phi", ALWAYS, Some("phi"), &[("phi", 0.1)]),
        ("a", STEPPING, Some("a"), &[("a", 0.1)]),
        ("alpha", INSTANTIATED, Some("alpha"), &[("alpha", 1.0)]),
        ("N", STEPPING, None, &[("N", 1.0)]),
        // A state (output, initial exact) after initialization.
        ("x", STEPPING, Some("x"), &[("x", 1.0)]),
        ("theta", STEPPING, Some("theta"), &[("theta", 1.0)]),
        // Fixed parameters after initialization.
        ("M", STEPPING, Some("M"), &[("M", 1.0)]),
        ("fixedStep", STEPPING, Some("fixedStep"), &[("fixedStep", 1e-4)]),
        ("g", STEPPING, Some("g"), &[("g", 9.81)]),
        // A valid input together with an unsettable variable: nothing is set.
        ("[F, phi]", STEPPING, Some("phi"), &[("F", 5.0), ("phi", 0.0)]),
        ("[F, M]", STEPPING, Some("M"), &[("F", 5.0), ("M", 1.0)]),
    ];
    cases.extend(set_reals(&sets));
    check_refusals(&cases, fmi2Error);
}

#[test]
fn bad_values_are_refused() {
    const AT_INIT: &[Cs] = BEFORE_INIT_ENDS;
    #[rustfmt::skip]
    let sets: [BadSet; 19] = [
        ("M = 0", AT_INIT, Some("M"), &[("M", 0.0)]),
        ("M < 0", AT_INIT, Some("M"), &[("M", -1.0)]),
        ("m < 0", AT_INIT, Some("m"), &[("m", -0.1)]),
        ("l = 0", AT_INIT, Some("l"), &[("l", 0.0)]),
        ("l < 0", AT_INIT, Some("l"), &[("l", -0.3)]),
        ("I < 0", AT_INIT, Some("I"), &[("I", -1e-3)]),
        ("m = I = 0", AT_INIT, None, &[("m", 0.0), ("I", 0.0)]),
        ("M NaN", AT_INIT, Some("M"), &[("M", f64::NAN)]),
        ("g inf", AT_INIT, Some("g"), &[("g", f64::INFINITY)]),
        ("fixedStep = 0", AT_INIT, Some("fixedStep"), &[("fixedStep", 0.0)]),
        ("fixedStep < 0", AT_INIT, Some("fixedStep"), &[("fixedStep", -1e-3)]),
        // A valid input with a bad parameter: F must not change either.
        ("[F, M = -1]", AT_INIT, Some("M"), &[("F", 5.0), ("M", -1.0)]),
        ("[M = -1, F]", AT_INIT, Some("M"), &[("M", -1.0), ("F", 5.0)]),
        ("[m ok, M = 0]", AT_INIT, Some("M"), &[("m", 0.3), ("M", 0.0)]),
        ("x NaN", AT_INIT, Some("x"), &[("x", f64::NAN)]),
        ("F NaN", ALWAYS, Some("F"), &[("F", f64::NAN)]),
        ("F +inf", ALWAYS, Some("F"), &[("F", f64::INFINITY)]),
        ("F -inf", ALWAYS, Some("F"), &[("F", f64::NEG_INFINITY)]),
        ("[F ok, F NaN]", ALWAYS, Some("F"), &[("F", 3.0), ("F", f64::NAN)]),
    ];
    #[rustfmt::skip]
    let rows: [Row; 7] = [
        ("solver 6", AT_INIT, Some("solver"), ("fmi2SetInteger", |f| f.set_integer(&[vr("solver")], &[6]))),
        ("solver 0", AT_INIT, Some("solver"), ("fmi2SetInteger", |f| f.set_integer(&[vr("solver")], &[0]))),
        ("[solver ok, solver -1]", AT_INIT, Some("solver"), ("fmi2SetInteger", |f| {
            f.set_integer(&[vr("solver"); 2], &[solver_value("RK4"), -1])
        })),
        ("tolerance < 0", INSTANTIATED, Some("tolerance"), ("fmi2SetupExperiment", |f| f.setup(Some(-1e-6), 0.0, None))),
        ("tolerance NaN", INSTANTIATED, Some("tolerance"), ("fmi2SetupExperiment", |f| f.setup(Some(f64::NAN), 0.0, None))),
        ("stop < start", INSTANTIATED, Some("stopTime"), ("fmi2SetupExperiment", |f| f.setup(None, 1.0, Some(0.5)))),
        ("start NaN", INSTANTIATED, Some("startTime"), ("fmi2SetupExperiment", |f| f.setup(None, f64::NAN, None))),
    ];
    let mut cases = set_reals(&sets);
    cases.extend(refusals(&rows));
    check_refusals(&cases, fmi2Error);
}

#[test]
fn bad_steps_are_refused() {
    const BOTH: &[Cs] = &[Stepping, SteppingWithStop];
    const WITH_STOP: &[Cs] = &[SteppingWithStop];
    const H_: Option<&str> = Some("communicationStepSize");
    const T_: Option<&str> = Some("currentCommunicationPoint");
    #[rustfmt::skip]
    let rows: [Row; 10] = [
        ("h = 0", BOTH, H_, ("fmi2DoStep", |f| f.do_step(T, 0.0))),
        ("h < 0", BOTH, H_, ("fmi2DoStep", |f| f.do_step(T, -H))),
        ("h NaN", BOTH, H_, ("fmi2DoStep", |f| f.do_step(T, f64::NAN))),
        ("h inf", BOTH, H_, ("fmi2DoStep", |f| f.do_step(T, f64::INFINITY))),
        ("t ahead", BOTH, T_, ("fmi2DoStep", |f| f.do_step(T + 0.05, H))),
        ("t behind", BOTH, T_, ("fmi2DoStep", |f| f.do_step(T - H, H))),
        ("t off by 1e-9", BOTH, T_, ("fmi2DoStep", |f| f.do_step(T + 1e-9, H))),
        ("t NaN", BOTH, T_, ("fmi2DoStep", |f| f.do_step(f64::NAN, H))),
        ("past stopTime", WITH_STOP, Some("stopTime"), ("fmi2DoStep", |f| f.do_step(T, 0.2))),
        ("just past stopTime", WITH_STOP, Some("stopTime"), ("fmi2DoStep", |f| f.do_step(T, 0.1 + 1e-6))),
    ];
    check_refusals(&refusals(&rows), fmi2Error);
}

/// Calls with valid arguments where the state machine does not allow them,
/// and bad arguments of the status and logging calls.
#[test]
fn calls_out_of_order_are_refused() {
    const INIT_MODE: &[Cs] = &[InitMode];
    const TERMINATED: &[Cs] = &[Terminated];
    #[rustfmt::skip]
    let rows: [Row; 19] = [
        ("DoStep", INSTANTIATED, Some("instantiated"), ("fmi2DoStep", |f| f.do_step(0.0, H))),
        ("DoStep", INIT_MODE, Some("initializationMode"), ("fmi2DoStep", |f| f.do_step(0.0, H))),
        ("DoStep", TERMINATED, Some("terminated"), ("fmi2DoStep", |f| f.do_step(T, H))),
        ("EnterInitializationMode twice", INIT_MODE, Some("initializationMode"), ("fmi2EnterInitializationMode", Fmu::enter_init)),
        ("EnterInitializationMode", &[Stepping, Terminated], None, ("fmi2EnterInitializationMode", Fmu::enter_init)),
        ("ExitInitializationMode", INSTANTIATED, Some("instantiated"), ("fmi2ExitInitializationMode", Fmu::exit_init)),
        ("ExitInitializationMode twice", STEPPING, Some("stepComplete"), ("fmi2ExitInitializationMode", Fmu::exit_init)),
        ("SetupExperiment", &[InitMode, Stepping], None, ("fmi2SetupExperiment", |f| f.setup(None, 0.0, None))),
        ("GetReal", INSTANTIATED, Some("instantiated"), ("fmi2GetReal", |f| f.get_real_into(&[vr("x")], &mut [0.0]))),
        ("GetInteger", INSTANTIATED, None, ("fmi2GetInteger", |f| f.get_integer(&[vr("solver")]).0)),
        ("SetReal F", TERMINATED, None, ("fmi2SetReal", |f| f.set_real(&[vr("F")], &[1.0]))),
        ("Terminate", INSTANTIATED, None, ("fmi2Terminate", Fmu::terminate)),
        ("Terminate twice", TERMINATED, None, ("fmi2Terminate", Fmu::terminate)),
        ("GetRealStatus", INSTANTIATED, None, ("fmi2GetRealStatus", |f| f.real_status(fmi2LastSuccessfulTime).0)),
        ("GetBooleanStatus", INIT_MODE, None, ("fmi2GetBooleanStatus", |f| f.boolean_status(fmi2Terminated).0)),
        ("GetRealStatus unknown kind", STEPPING, Some("99"), ("fmi2GetRealStatus", |f| f.real_status(99).0)),
        ("GetBooleanStatus unknown kind", STEPPING, Some("-1"), ("fmi2GetBooleanStatus", |f| f.boolean_status(-1).0)),
        ("SetDebugLogging unknown category", STEPPING, Some("logNonsense"),
            raw!(fmi2SetDebugLogging(fmi2True, 2, [c"logEvents".as_ptr(), c"logNonsense".as_ptr()].as_ptr()))),
        // A pointer to something that is no FMU state (8-byte aligned, and
        // larger than a Snapshot's tag and GUID, so reading them is in
        // bounds): the FMU checks a tag before trusting the pointer.
        ("SetFMUstate of garbage", STEPPING, None, raw!(fmi2SetFMUstate([0u64; 64].as_mut_ptr().cast()))),
    ];
    check_refusals(&refusals(&rows), fmi2Error);
}

/// The functions whose capability flag says `false`. (fmi2GetDirectionalDerivative
/// is supported since `providesDirectionalDerivative="true"`: see c_api_fmi2_jacobian.)
#[test]
fn unsupported_functions_are_refused() {
    let rows: [Row; 1] = [("CancelStep", STEPPING, None, raw!(fmi2CancelStep()))];
    check_refusals(&refusals(&rows), fmi2Error);
}

/// A status the FMU cannot report (no asynchronous steps): fmi2Discard
/// (FMI 2.0.5, 4.2.3: "If a status is requested which is not available, the
/// function returns fmi2Discard"), with the instance unchanged.
#[test]
fn unavailable_statuses_are_discard() {
    #[rustfmt::skip]
    let rows: [Row; 5] = [
        ("GetStatus DoStepStatus", STEPPING, None, raw!(fmi2GetStatus(fmi2DoStepStatus, &mut fmi2OK))),
        ("GetIntegerStatus", STEPPING, None, raw!(fmi2GetIntegerStatus(fmi2DoStepStatus, &mut 0))),
        ("GetStringStatus PendingStatus", STEPPING, None, raw!(fmi2GetStringStatus(fmi2PendingStatus, &mut ptr::null()))),
        ("GetRealStatus Terminated", STEPPING, None, ("fmi2GetRealStatus", |f| f.real_status(fmi2Terminated).0)),
        ("GetBooleanStatus LastSuccessfulTime", STEPPING, None, ("fmi2GetBooleanStatus", |f| f.boolean_status(fmi2LastSuccessfulTime).0)),
    ];
    check_refusals(&refusals(&rows), fmi2Discard);
}

/// No instance, no logger: fmi2Error from every function that takes one.
#[test]
fn null_component_is_refused_everywhere() {
    let n: fmi2Component = ptr::null_mut();
    let (vrs, mut r, mut i) = ([1u32], [0.0], [0i32]);
    let mut st: fmi2FMUstate = ptr::null_mut();
    let mut size = 0usize;
    let mut bytes = [0 as c_char; 64];
    let mut status = fmi2OK;
    let mut string: fmi2String = ptr::null();
    let mut event_info = poisoned_event_info();
    let (mut x, mut flag) = ([0.0; 4], 0);
    // SAFETY: every pointer but the component is valid; the NULL component
    // is the point.
    let statuses = unsafe {
        [
            api::fmi2SetDebugLogging(n, fmi2True, 0, ptr::null()),
            api::fmi2SetupExperiment(n, 0, 0.0, 0.0, 0, 0.0),
            api::fmi2EnterInitializationMode(n),
            api::fmi2ExitInitializationMode(n),
            api::fmi2Terminate(n),
            api::fmi2Reset(n),
            api::fmi2GetReal(n, vrs.as_ptr(), 1, r.as_mut_ptr()),
            api::fmi2GetInteger(n, vrs.as_ptr(), 1, i.as_mut_ptr()),
            api::fmi2GetBoolean(n, vrs.as_ptr(), 1, i.as_mut_ptr()),
            api::fmi2GetString(n, vrs.as_ptr(), 1, &mut string),
            api::fmi2SetReal(n, vrs.as_ptr(), 1, r.as_ptr()),
            api::fmi2SetInteger(n, vrs.as_ptr(), 1, i.as_ptr()),
            api::fmi2SetBoolean(n, vrs.as_ptr(), 1, i.as_ptr()),
            api::fmi2SetString(n, vrs.as_ptr(), 1, &string),
            api::fmi2GetFMUstate(n, &mut st),
            api::fmi2SetFMUstate(n, st),
            api::fmi2FreeFMUstate(n, &mut st),
            api::fmi2SerializedFMUstateSize(n, st, &mut size),
            api::fmi2SerializeFMUstate(n, st, bytes.as_mut_ptr(), 64),
            api::fmi2DeSerializeFMUstate(n, bytes.as_ptr(), 64, &mut st),
            api::fmi2GetDirectionalDerivative(
                n,
                vrs.as_ptr(),
                1,
                vrs.as_ptr(),
                1,
                r.as_ptr(),
                r.as_mut_ptr(),
            ),
            api::fmi2SetRealInputDerivatives(n, vrs.as_ptr(), 1, i.as_ptr(), r.as_ptr()),
            api::fmi2GetRealOutputDerivatives(n, vrs.as_ptr(), 1, i.as_ptr(), r.as_mut_ptr()),
            api::fmi2DoStep(n, 0.0, H, fmi2False),
            api::fmi2CancelStep(n),
            api::fmi2GetStatus(n, fmi2DoStepStatus, &mut status),
            api::fmi2GetRealStatus(n, fmi2LastSuccessfulTime, r.as_mut_ptr()),
            api::fmi2GetIntegerStatus(n, fmi2DoStepStatus, i.as_mut_ptr()),
            api::fmi2GetBooleanStatus(n, fmi2Terminated, i.as_mut_ptr()),
            api::fmi2GetStringStatus(n, fmi2PendingStatus, &mut string),
            // Model Exchange.
            api::fmi2EnterEventMode(n),
            api::fmi2NewDiscreteStates(n, &mut event_info),
            api::fmi2EnterContinuousTimeMode(n),
            api::fmi2CompletedIntegratorStep(n, fmi2True, &mut i[0], &mut flag),
            api::fmi2SetTime(n, 0.0),
            api::fmi2SetContinuousStates(n, x.as_ptr(), 4),
            api::fmi2GetDerivatives(n, x.as_mut_ptr(), 4),
            api::fmi2GetEventIndicators(n, x.as_mut_ptr(), 0),
            api::fmi2GetContinuousStates(n, x.as_mut_ptr(), 4),
            api::fmi2GetNominalsOfContinuousStates(n, x.as_mut_ptr(), 4),
        ]
    };
    for (k, s) in statuses.iter().enumerate() {
        assert_eq!(*s, fmi2Error, "call #{k} with a NULL component");
    }
    assert!(st.is_null(), "no state was made");
    assert_eq!(statuses.len(), 40, "every function that takes an instance");
    // Harmless: fmi2FreeInstance(NULL).
    // SAFETY: NULL is allowed (FMI 2.0.5, 2.1.5).
    unsafe { api::fmi2FreeInstance(ptr::null_mut()) };
}

/// Calls fmi2Instantiate with the given arguments and a recording logger.
fn instantiate(
    name: *const c_char,
    fmu_type: i32,
    guid: *const c_char,
    log: &Log,
) -> fmi2Component {
    let cb = callbacks(log);
    // SAFETY: every pointer is NULL or valid during the call.
    unsafe { api::fmi2Instantiate(name, fmu_type, guid, ptr::null(), &cb, fmi2False, fmi2False) }
}

#[test]
fn bad_instantiations_return_null_and_say_why() {
    let good_guid = PENDULUM.guid();
    let wrong_guid = c"{00000000-0000-0000-0000-000000000000}";
    // Another instance running alongside is not disturbed by any of this.
    let bystander = pendulum("bystander");
    let twin = pendulum("twin");
    bystander.init();
    twin.init();
    let a = bystander.pulse_run(0, 50);

    let cases: [(&str, *const c_char, i32, *const c_char, &str); 8] = [
        (
            "wrong GUID",
            c"i".as_ptr(),
            fmi2CoSimulation,
            wrong_guid.as_ptr(),
            "GUID",
        ),
        (
            "NULL GUID",
            c"i".as_ptr(),
            fmi2CoSimulation,
            ptr::null(),
            "NULL",
        ),
        (
            "empty name",
            c"".as_ptr(),
            fmi2CoSimulation,
            good_guid.as_ptr(),
            "instanceName",
        ),
        (
            "NULL name",
            ptr::null(),
            fmi2CoSimulation,
            good_guid.as_ptr(),
            "instanceName",
        ),
        ("fmuType 7", c"i".as_ptr(), 7, good_guid.as_ptr(), "fmuType"),
        ("fmuType 2", c"i".as_ptr(), 2, good_guid.as_ptr(), "fmuType"),
        (
            "fmuType -1",
            c"i".as_ptr(),
            -1,
            good_guid.as_ptr(),
            "fmuType",
        ),
        (
            "Model Exchange, wrong GUID",
            c"i".as_ptr(),
            fmi2ModelExchange,
            wrong_guid.as_ptr(),
            "GUID",
        ),
    ];
    for (label, name, ty, g, reason) in cases {
        let log = Log::default();
        let c = instantiate(name, ty, g, &log);
        assert!(c.is_null(), "{label}: fmi2Instantiate returned an instance");
        let recs = log.records();
        assert_eq!(recs.len(), 1, "{label}: {recs:#?}");
        assert_eq!(recs[0].status, fmi2Error, "{label}");
        assert_eq!(recs[0].category, "logStatusError", "{label}");
        assert!(
            recs[0].message.contains("fmi2Instantiate") && recs[0].message.contains(reason),
            "{label}: {:?} should name fmi2Instantiate and say {reason:?}",
            recs[0].message
        );
    }
    // NULL callbacks: NULL, and nothing to log with.
    // SAFETY: NULL functions is the misuse under test; the strings are valid.
    let c = unsafe {
        api::fmi2Instantiate(
            c"i".as_ptr(),
            fmi2CoSimulation,
            good_guid.as_ptr(),
            ptr::null(),
            ptr::null(),
            fmi2False,
            fmi2False,
        )
    };
    assert!(c.is_null(), "NULL callbacks: an instance was returned");

    // The control: the same arguments with a good name, type and GUID work,
    // for both interfaces (fmuType 0, Model Exchange, is offered too), and
    // say nothing with logging off.
    for ty in [fmi2CoSimulation, fmi2ModelExchange] {
        let log = Log::default();
        let c = instantiate(c"i".as_ptr(), ty, good_guid.as_ptr(), &log);
        assert!(!c.is_null(), "fmuType {ty}: {:?}", log.records());
        assert!(log.records().is_empty(), "fmuType {ty}");
        // SAFETY: `c` was just instantiated and is freed once.
        unsafe { api::fmi2FreeInstance(c) };
    }

    let b = twin.pulse_run(0, 50);
    assert!(a == b, "the bystander's run changed");
    assert!(bystander.errors().is_empty());
}

#[test]
fn debug_logging_categories() {
    // Off at instantiation: only problems are logged.
    let f = pendulum("logging");
    assert_eq!(f.setup(None, 0.0, None), fmi2OK);
    // A valid category is accepted, and takes effect: the exit of
    // initialization mode is an event.
    let cats = [c"logEvents".as_ptr()];
    // SAFETY: `cats` holds one C string.
    let s = unsafe { api::fmi2SetDebugLogging(f.c, fmi2True, 1, cats.as_ptr()) };
    assert_eq!(s, fmi2OK);
    assert!(f.records().is_empty(), "{:?}", f.records());
    assert_eq!(f.enter_init(), fmi2OK);
    assert_eq!(f.exit_init(), fmi2OK);
    let recs = f.records();
    assert!(
        recs.iter()
            .any(|r| r.category == "logEvents" && r.status == fmi2OK),
        "no logEvents message after enabling it: {recs:#?}"
    );
    f.clear_log();

    // An unknown name refuses the whole call and changes nothing: logEvents,
    // listed with it, stays on.
    let cats = [c"logEvents".as_ptr(), c"noSuchCategory".as_ptr()];
    // SAFETY: `cats` holds two C strings.
    let s = unsafe { api::fmi2SetDebugLogging(f.c, fmi2False, 2, cats.as_ptr()) };
    assert_eq!(s, fmi2Error);
    assert_refusal_logged(&f, "fmi2SetDebugLogging");
    assert_eq!(f.reset(), fmi2OK);
    f.init();
    assert!(
        f.records().iter().any(|r| r.category == "logEvents"),
        "logEvents was switched off by a refused call: {:?}",
        f.records()
    );
    f.clear_log();

    // Switching logStatusError off silences refusals; n = 0 switches all on.
    let cats = [c"logStatusError".as_ptr()];
    // SAFETY: `cats` holds one C string.
    let s = unsafe { api::fmi2SetDebugLogging(f.c, fmi2False, 1, cats.as_ptr()) };
    assert_eq!(s, fmi2OK);
    assert_eq!(f.do_step(0.0, -1.0), fmi2Error);
    assert!(f.errors().is_empty(), "{:?}", f.errors());
    // SAFETY: n = 0, no categories are read.
    let s = unsafe { api::fmi2SetDebugLogging(f.c, fmi2True, 0, ptr::null()) };
    assert_eq!(s, fmi2OK);
    // n = 0 switches on the call log too: each call is logged with its
    // arguments and status, after the refusal's own message.
    assert_eq!(f.do_step(0.0, -1.0), fmi2Error);
    let calls: Vec<_> = f
        .records()
        .into_iter()
        .filter(|r| r.category == "logCalls")
        .collect();
    assert_eq!(calls.len(), 1, "{:?}", f.records());
    assert!(
        calls[0].message.starts_with(
            "fmi2DoStep(current_communication_point=0.0, communication_step_size=-1.0"
        ) && calls[0].message.ends_with("-> fmi2Error"),
        "{:?}",
        calls[0]
    );
    let off = [c"logCalls".as_ptr()];
    // SAFETY: `off` holds one C string.
    let s = unsafe { api::fmi2SetDebugLogging(f.c, fmi2False, 1, off.as_ptr()) };
    assert_eq!(s, fmi2OK);
    f.clear_log();
    assert_eq!(f.do_step(0.0, -1.0), fmi2Error);
    assert_refusal_logged(&f, "fmi2DoStep");
    // Every category the model description declares is accepted.
    let declared = &PENDULUM.description.log_categories;
    for name in declared {
        let name = std::ffi::CString::new(name.as_str()).unwrap();
        let cats = [name.as_ptr()];
        // SAFETY: `cats` holds one C string.
        let s = unsafe { api::fmi2SetDebugLogging(f.c, fmi2True, 1, cats.as_ptr()) };
        assert_eq!(s, fmi2OK, "{name:?}");
    }
    assert!(declared.len() >= 5, "{declared:?} in the XML");
}

#[test]
fn status_queries_and_version_strings() {
    // SAFETY: both return static NUL-terminated strings.
    let (platform, version) = unsafe {
        (
            CStr::from_ptr(api::fmi2GetTypesPlatform()),
            CStr::from_ptr(api::fmi2GetVersion()),
        )
    };
    assert_eq!(platform.to_str().unwrap(), "default");
    assert_eq!(version.to_str().unwrap(), "2.0");

    let f = pendulum("status");
    f.init();
    f.pulse_run(0, 250);
    let (s, t) = f.real_status(fmi2LastSuccessfulTime);
    assert_eq!(s, fmi2OK);
    assert_eq!(
        t.to_bits(),
        f.real("time").to_bits(),
        "LastSuccessfulTime = time"
    );
    assert!((t - 0.25).abs() < 1e-12, "{t}");
    assert_eq!(f.boolean_status(fmi2Terminated), (fmi2OK, fmi2False));
    let mut v = fmi2OK;
    // SAFETY: `v` is writable.
    let s = unsafe { api::fmi2GetStatus(f.c, fmi2DoStepStatus, &mut v) };
    assert_eq!(s, fmi2Discard);

    // FreeFMUstate with a NULL pointer, or a pointer to NULL: harmless.
    // SAFETY: NULL is allowed.
    let s = unsafe { api::fmi2FreeFMUstate(f.c, ptr::null_mut()) };
    assert_eq!(s, fmi2OK);
    let mut st: fmi2FMUstate = ptr::null_mut();
    assert_eq!(f.free_state(&mut st), fmi2OK);
    assert!(st.is_null());
    assert!(f.errors().is_empty(), "{:?}", f.errors());
    // Still fine afterwards.
    f.pulse_run(250, 10);
}

/// The value references an importer reads from modelDescription.xml (the
/// ones the tests use) are the ones the binary's declarations number: the
/// position in `VARIABLES` plus one, `time` 0; so are the solver items.
#[test]
fn value_references_match_the_declarations() {
    use fmu_runtime::FmuModel;
    use inverted_pendulum::fmu::InvertedPendulum;
    let md = &PENDULUM.description;
    let (time, declared) = md.variables.split_first().unwrap();
    assert_eq!((time.name.as_str(), time.value_reference), ("time", 0));
    let names: Vec<_> = InvertedPendulum::VARIABLES
        .iter()
        .map(|v| v.meta.name)
        .collect();
    assert_eq!(declared.iter().map(|v| &v.name).collect::<Vec<_>>(), names);
    for (i, v) in declared.iter().enumerate() {
        assert_eq!(v.value_reference as usize, i + 1, "{}", v.name);
    }
    assert!(declared.len() >= 18, "{} variables", declared.len());
    assert_eq!(
        solver_value("DormandPrince45"),
        inverted_pendulum::fmu::DORMAND_PRINCE_45
    );
    assert_eq!(solver_value("RK4"), inverted_pendulum::fmu::RK4);
}

/// A finite but absurd input (F = 1e300) overflows the state within the
/// step: fmi2Discard (FMI 2.0.5, 4.2.3: only part of the step was done),
/// LastSuccessfulTime before t + h, Terminated true, outputs still finite;
/// after that DoStep is refused (stepFailed), SetFMUstate and Reset recover.
#[test]
fn overflowing_step_is_discarded_and_recoverable() {
    for solver in ["DormandPrince45", "RK4"] {
        let f = pendulum("blowup");
        let twin = pendulum("twin");
        for x in [&f, &twin] {
            x.set_solver(solver);
            x.init();
            x.pulse_run(0, 100);
        }
        let t = 100.0 * H;
        let mut before: fmi2FMUstate = ptr::null_mut();
        assert_eq!(f.get_state(&mut before), fmi2OK);

        assert_eq!(
            f.set_real(&[vr("F")], &[1e300]),
            fmi2OK,
            "{solver}: 1e300 is finite"
        );
        assert_eq!(f.do_step(t, H), fmi2Discard, "{solver}");
        let recs = f.records();
        assert!(
            recs.iter().any(|r| r.status == fmi2Discard
                && r.category == "logStatusDiscard"
                && r.message.contains("fmi2DoStep")),
            "{solver}: {recs:#?}"
        );
        f.clear_log();
        let (s, last) = f.real_status(fmi2LastSuccessfulTime);
        assert_eq!(s, fmi2OK);
        assert!(
            last >= t && last < t + H,
            "{solver}: LastSuccessfulTime {last}"
        );
        assert_eq!(
            f.boolean_status(fmi2Terminated),
            (fmi2OK, fmi2True),
            "{solver}"
        );
        let v = f.get_real(&[vr("x"), vr("v"), vr("theta"), vr("omega"), vr("time")]);
        assert!(v.iter().all(|v| v.is_finite()), "{solver}: {v:?}");
        assert_eq!(
            v[4].to_bits(),
            last.to_bits(),
            "{solver}: time = LastSuccessfulTime"
        );

        // No stepping on from a failed step.
        assert_eq!(f.do_step(last, H), fmi2Error, "{solver}");
        assert_refusal_logged(&f, "fmi2DoStep");

        // SetFMUstate goes back to before the failure and continues like the twin.
        assert_eq!(f.set_state(before), fmi2OK);
        assert_eq!(f.boolean_status(fmi2Terminated), (fmi2OK, fmi2False));
        assert!(
            f.pulse_run(100, 100) == twin.pulse_run(100, 100),
            "{solver}"
        );
        assert_eq!(f.free_state(&mut before), fmi2OK);

        // Fail again, then Reset: the instance is a fresh one.
        assert_eq!(f.set_real(&[vr("F")], &[1e300]), fmi2OK);
        assert_eq!(f.do_step(200.0 * H, H), fmi2Discard);
        assert_eq!(f.reset(), fmi2OK);
        let fresh = pendulum("fresh");
        for x in [&f, &fresh] {
            x.set_solver(solver);
            x.init();
        }
        assert_eq!(f.boolean_status(fmi2Terminated), (fmi2OK, fmi2False));
        assert!(
            f.pulse_run(0, 200) == fresh.pulse_run(0, 200),
            "{solver}: after Reset"
        );
    }
}

/// The first step starts at the start time of fmi2SetupExperiment.
#[test]
fn the_first_step_starts_at_the_start_time() {
    let f = pendulum("start");
    assert_eq!(f.setup(None, 1.5, None), fmi2OK);
    assert_eq!(f.enter_init(), fmi2OK);
    assert_eq!(f.real("time"), 1.5);
    assert_eq!(f.exit_init(), fmi2OK);
    assert_eq!(f.set_real(&[vr("F")], &[PULSE]), fmi2OK);
    assert_eq!(f.do_step(0.0, H), fmi2Error);
    assert_refusal_logged(&f, "fmi2DoStep");
    assert_eq!(f.do_step(1.5, H), fmi2OK);
    assert!((f.real("time") - 1.501).abs() < 1e-12);
    // The dynamics are autonomous: the pulse from 1.5 s acts as from 0 (up
    // to the rounding of times near 1.5 rather than near 0).
    let g = pendulum("zero");
    g.init();
    assert_eq!(g.pulse_step(0), fmi2OK);
    for name in ["x", "v", "theta", "omega"] {
        let (a, b) = (f.real(name), g.real(name));
        assert!(
            (a - b).abs() < 1e-12 * b.abs().max(1.0),
            "{name}: {a} vs {b}"
        );
    }
    assert!(g.real("v") > 1.8);
}

/// Empty calls (nvr = 0) are valid even with NULL arrays.
#[test]
fn empty_calls_are_fine() {
    let f = pendulum("empty");
    f.init();
    // SAFETY: nvr = 0: no element is read or written.
    let s = unsafe {
        [
            api::fmi2GetReal(f.c, ptr::null(), 0, ptr::null_mut()),
            api::fmi2SetReal(f.c, ptr::null(), 0, ptr::null()),
            api::fmi2GetInteger(f.c, ptr::null(), 0, ptr::null_mut()),
            api::fmi2GetBoolean(f.c, ptr::null(), 0, ptr::null_mut()),
            api::fmi2GetString(f.c, ptr::null(), 0, ptr::null_mut()),
            api::fmi2SetBoolean(f.c, ptr::null(), 0, ptr::null()),
        ]
    };
    assert_eq!(s, [fmi2OK; 6]);
    assert!(f.records().is_empty(), "{:?}", f.records());
}

/// Log messages are printf formats: a '%' from user input reaches the
/// logger escaped, so that a printf-formatting importer (the harness's
/// logger formats with vsnprintf) shows it as it was; and long messages are
/// cut to fit importers' buffers.
#[test]
fn log_messages_are_printf_safe() {
    let f = pendulum("printf");
    let cats = [c"log%s%n%d".as_ptr()];
    // SAFETY: `cats` holds one C string.
    let s = unsafe { api::fmi2SetDebugLogging(f.c, fmi2True, 1, cats.as_ptr()) };
    assert_eq!(s, fmi2Error);
    let r = f.records().pop().unwrap();
    // What the importer shows: the name as given ...
    assert!(r.message.contains("\"log%s%n%d\""), "{r:?}");
    // ... from a format whose every '%' is escaped (no conversion, so no
    // argument is read).
    assert!(
        !r.raw.replace("%%", "").contains('%'),
        "unescaped '%' in the format {:?}",
        r.raw
    );

    let long = std::ffi::CString::new("x".repeat(10_000)).unwrap();
    let cats = [long.as_ptr()];
    // SAFETY: `cats` holds one C string.
    let s = unsafe { api::fmi2SetDebugLogging(f.c, fmi2True, 1, cats.as_ptr()) };
    assert_eq!(s, fmi2Error);
    let r = f.records().pop().unwrap();
    // fmpy formats into 2048 bytes, the terminating NUL included.
    assert!(
        r.message.len() < 2048,
        "{} bytes formatted: longer than fmpy's buffer",
        r.message.len()
    );
    assert!(r.message.contains("fmi2SetDebugLogging"), "{r:?}");
}

/// With loggingOn, the instantiation is logged as an event.
#[test]
fn logging_on_logs_events() {
    let f = PENDULUM.instance("loud", fmi2CoSimulation, true);
    let recs = f.records();
    assert!(
        recs.iter()
            .any(|r| r.status == fmi2OK && r.category == "logEvents" && r.instance == "loud"),
        "{recs:#?}"
    );
    let quiet = pendulum("quiet");
    quiet.init();
    assert!(
        quiet.records().is_empty(),
        "loggingOn = false: {:?}",
        quiet.records()
    );
}
