//! Model Exchange through the C API, driven as an importer drives it:
//! instantiate, set up, initialize (ending in event mode), fmi2NewDiscreteStates,
//! continuous-time mode, and an integrator of the test's own (classic RK4
//! over fmi2SetTime / fmi2SetContinuousStates / fmi2GetDerivatives /
//! fmi2CompletedIntegratorStep) with the tutorial's pulse as an input event.
//! The run is compared with the Co-Simulation interface of the same FMU.
//!
//! Also: the order of the continuous states, nominals, event indicators,
//! misuse (fmi2Error, one log message naming the function, the instance
//! unchanged), Terminate from both ME modes, and FMU states, within ME and
//! across the interfaces.

mod common2;

use std::ptr;

use common2::*;
use fmi2Status::*;

/// The importer's RK4 step, s (an integer number of them per millisecond).
const RK_H: f64 = 1e-4;
const RK_PER_MS: usize = 10;

/// Readable names for the continuous states.
fn state_vrs() -> Vec<fmi2ValueReference> {
    STATES.iter().map(|n| vr(n)).collect()
}

fn derivative_vrs() -> Vec<fmi2ValueReference> {
    DERIVATIVES.iter().map(|n| vr(n)).collect()
}

/// The importer: a Model Exchange instance in continuous-time mode, the
/// time and the states it integrates.
struct Importer {
    t: f64,
    y: [f64; 4],
    /// RK4 steps taken (the time is `RK_H` times this, from 0).
    steps: usize,
}

fn axpy(y: &[f64; 4], h: f64, k: &[f64; 4]) -> [f64; 4] {
    [0, 1, 2, 3].map(|i| y[i] + h * k[i])
}

impl Importer {
    /// Reads where the FMU is (time and states).
    fn attach(fmu: &Fmu) -> Self {
        let t = fmu.real("time");
        let steps = (t / RK_H).round() as usize;
        Self {
            t,
            y: fmu.continuous_states().try_into().unwrap(),
            steps,
        }
    }

    /// f(t, y) through the ME interface.
    fn rhs(fmu: &Fmu, t: f64, y: &[f64; 4]) -> [f64; 4] {
        assert_eq!(fmu.set_time(t), fmi2OK);
        assert_eq!(fmu.set_continuous_states(y), fmi2OK);
        fmu.derivatives().try_into().unwrap()
    }

    /// One classic RK4 step of `RK_H`, then the step is completed at the
    /// new point, as an importer does.
    fn step(&mut self, fmu: &Fmu) {
        let (t, y, h) = (self.t, self.y, RK_H);
        let k1 = Self::rhs(fmu, t, &y);
        let k2 = Self::rhs(fmu, t + 0.5 * h, &axpy(&y, 0.5 * h, &k1));
        let k3 = Self::rhs(fmu, t + 0.5 * h, &axpy(&y, 0.5 * h, &k2));
        let k4 = Self::rhs(fmu, t + h, &axpy(&y, h, &k3));
        self.y = [0, 1, 2, 3].map(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]));
        self.steps += 1;
        self.t = self.steps as f64 * RK_H;
        assert_eq!(fmu.set_time(self.t), fmi2OK);
        assert_eq!(fmu.set_continuous_states(&self.y), fmi2OK);
        assert_eq!(
            fmu.completed_integrator_step(),
            (fmi2OK, fmi2False, fmi2False),
            "fmi2CompletedIntegratorStep"
        );
    }

    /// Integrates `n` milliseconds, recording the bits of x, v, theta, omega
    /// and time (as read with fmi2GetReal) after each one.
    fn run_ms(&mut self, fmu: &Fmu, n: usize) -> Vec<[u64; 5]> {
        let vrs = [vr("x"), vr("v"), vr("theta"), vr("omega"), vr("time")];
        let mut out = Vec::with_capacity(n);
        let mut v = [0.0; 5];
        for _ in 0..n {
            for _ in 0..RK_PER_MS {
                self.step(fmu);
            }
            assert_eq!(fmu.get_real_into(&vrs, &mut v), fmi2OK);
            out.push(v.map(f64::to_bits));
        }
        out
    }
}

/// Event iteration as an importer does it: fmi2NewDiscreteStates until no
/// new discrete states are needed (once here), checking the event info,
/// then continuous-time mode.
fn event_iteration(fmu: &Fmu) {
    let (s, info) = fmu.new_discrete_states();
    assert_eq!(s, fmi2OK, "fmi2NewDiscreteStates: {:?}", fmu.records());
    assert_eq!(
        info,
        fmi2EventInfo {
            new_discrete_states_needed: fmi2False,
            terminate_simulation: fmi2False,
            nominals_of_continuous_states_changed: fmi2False,
            values_of_continuous_states_changed: fmi2False,
            next_event_time_defined: fmi2False,
            // Meaningless when not defined; the FMU writes 0.
            next_event_time: info.next_event_time,
        }
    );
    assert!(
        !info.next_event_time.is_nan(),
        "nextEventTime left unwritten"
    );
    assert_eq!(fmu.enter_continuous_time_mode(), fmi2OK);
}

/// An ME instance through initialization, with F = `PULSE` as the input
/// set in initialization mode: ends in event mode at t = 0.
fn me_in_event_mode(name: &str) -> Fmu {
    let f = pendulum_me(name);
    assert_eq!(f.setup(None, 0.0, Some(2.0)), fmi2OK);
    assert_eq!(f.enter_init(), fmi2OK);
    assert_eq!(f.set_real(&[vr("F")], &[PULSE]), fmi2OK);
    assert_eq!(f.exit_init(), fmi2OK);
    f
}

/// As [`me_in_event_mode`], then in continuous-time mode.
fn me_continuous(name: &str) -> Fmu {
    let f = me_in_event_mode(name);
    event_iteration(&f);
    f
}

/// The pulse over ME: integrate through the first millisecond with
/// F = 1000 N, then an input event at t = 1 ms (event mode, F = 0, event
/// iteration), then integrate to `ms` milliseconds. The trajectory after
/// every millisecond.
fn me_pulse_run(fmu: &Fmu, ms: usize) -> Vec<[u64; 5]> {
    let mut imp = Importer::attach(fmu);
    assert_eq!(imp.steps, 0);
    let mut run = imp.run_ms(fmu, 1);
    assert_eq!(fmu.enter_event_mode(), fmi2OK);
    assert_eq!(fmu.set_real(&[vr("F")], &[0.0]), fmi2OK);
    event_iteration(fmu);
    run.extend(imp.run_ms(fmu, ms - 1));
    run
}

fn values(run: &[[u64; 5]]) -> Vec<[f64; 5]> {
    run.iter().map(|r| r.map(f64::from_bits)).collect()
}

#[track_caller]
fn assert_runs_agree(me: &[[u64; 5]], cs: &[[u64; 5]], tol: f64, what: &str) {
    assert_eq!(me.len(), cs.len());
    let mut worst = 0.0f64;
    for (k, (a, b)) in values(me).iter().zip(values(cs)).enumerate() {
        assert!(
            (a[4] - b[4]).abs() <= 1e-12,
            "{what}: times differ at {k}: {} vs {}",
            a[4],
            b[4]
        );
        for i in 0..4 {
            let err = (a[i] - b[i]).abs() / b[i].abs().max(1.0);
            worst = worst.max(err);
            assert!(
                err <= tol,
                "{what}: {} differs at t = {} s: ME {} vs CS {} (relative {err:e})",
                STATES[i],
                b[4],
                a[i],
                b[i]
            );
        }
    }
    eprintln!("{what}: largest relative difference {worst:e}");
}

#[test]
fn importer_run_matches_co_simulation() {
    const MS: usize = 2000;
    let me = me_continuous("me");
    let me_run = me_pulse_run(&me, MS);
    assert!(me.errors().is_empty(), "{:?}", me.errors());
    // The ME instance's view of the end point: GetReal and GetContinuousStates agree.
    let end = values(&me_run)[MS - 1];
    assert_eq!(me.continuous_states(), [end[0], end[1], end[2], end[3]]);
    assert_eq!(end[4], 2.0);

    // Co-Simulation, the error-controlled integrator at a tight tolerance.
    let cs = pendulum("cs");
    cs.init_with(Some(1e-12), 0.0, Some(2.0));
    let cs_run = cs.pulse_run(0, MS);
    assert_runs_agree(
        &me_run,
        &cs_run,
        1e-8,
        "ME RK4 vs CS Dormand-Prince (rtol 1e-12)",
    );

    // Co-Simulation with the FMU's RK4 at the importer's step: the same
    // method, so only rounding differs.
    let cs4 = pendulum("cs4");
    cs4.set_solver("RK4");
    assert_eq!(cs4.set_real(&[vr("fixedStep")], &[RK_H]), fmi2OK);
    cs4.init();
    let cs4_run = cs4.pulse_run(0, MS);
    assert_runs_agree(&me_run, &cs4_run, 1e-10, "ME RK4 vs CS RK4 (same step)");

    // The published state after the pulse (model.md): xd = 1.8180 m/s,
    // thd = 4.5451 rad/s (to the 4 decimals given).
    let after = values(&me_run)[0];
    assert!(
        (after[1] - 1.8180).abs() < 1e-3,
        "v after the pulse {}",
        after[1]
    );
    assert!(
        (after[3] - 4.5451).abs() < 1e-3,
        "omega after the pulse {}",
        after[3]
    );
}

#[test]
fn continuous_states_are_x_v_theta_omega() {
    let f = pendulum_me("me");
    // Nominals are available from instantiation on.
    let mut nominal = [f64::NAN; 4];
    assert_eq!(f.get_nominals_into(&mut nominal), fmi2OK);
    assert!(
        nominal.iter().all(|v| v.is_finite() && *v > 0.0),
        "{nominal:?}"
    );
    assert_eq!(f.setup(None, 0.0, None), fmi2OK);
    assert_eq!(f.enter_init(), fmi2OK);
    // Start values set in initialization mode show in the state vector there.
    let start = [0.25, -0.5, 2.5, 1.5];
    assert_eq!(f.set_real(&state_vrs(), &start), fmi2OK);
    assert_eq!(f.continuous_states(), start);
    assert_eq!(f.exit_init(), fmi2OK);
    assert_eq!(f.continuous_states(), start);
    assert_eq!(f.get_real(&state_vrs()), start);
    event_iteration(&f);

    for x in [[1.0, 2.0, 3.0, 4.0], [-7.0, 0.125, -40.0, 1e3], start] {
        assert_eq!(f.set_continuous_states(&x), fmi2OK);
        assert_eq!(f.continuous_states(), x, "fmi2GetContinuousStates");
        assert_eq!(
            f.get_real(&state_vrs()),
            x,
            "fmi2GetReal x, v, theta, omega"
        );
        // The derivatives are der(x) = v, der(v) = a, der(theta) = omega,
        // der(omega) = alpha, in that order.
        let dx = f.derivatives();
        assert_eq!(dx.to_vec(), f.get_real(&derivative_vrs()));
        assert_eq!((dx[0], dx[2]), (x[1], x[3]));
    }
    let mut nominal = [f64::NAN; 4];
    assert_eq!(f.get_nominals_into(&mut nominal), fmi2OK);
    assert!(
        nominal.iter().all(|v| v.is_finite() && *v > 0.0),
        "{nominal:?}"
    );
    assert!(f.errors().is_empty(), "{:?}", f.errors());
}

#[test]
fn no_event_indicators() {
    let f = me_continuous("me");
    let mut z = [f64::NAN; 1];
    assert_eq!(f.get_event_indicators_into(&mut z[..0]), fmi2OK);
    // SAFETY: ni = 0: nothing is written.
    assert_eq!(
        unsafe { api::fmi2GetEventIndicators(f.c, ptr::null_mut(), 0) },
        fmi2OK
    );
    let before = f.serialize_now();
    assert_eq!(f.get_event_indicators_into(&mut z), fmi2Error);
    assert_refusal_logged(&f, "fmi2GetEventIndicators");
    assert!(f.serialize_now() == before);
    assert!(z[0].is_nan(), "nothing written");
}

// Misuse.

/// Where a bad call happens.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Me {
    Instantiated,
    Init,
    /// After initialization, at t = 0, before the event iteration.
    Event,
    /// Integrated to t = 0.1 s (the pulse run), in continuous-time mode.
    Continuous,
    /// As `Continuous`, then fmi2EnterEventMode.
    EventLater,
    /// Co-Simulation, stepped to 0.1 s.
    CsStepping,
}

impl Phase for Me {
    fn prepare(self, name: &str) -> Fmu {
        let f = match self {
            Me::Instantiated => pendulum_me(name),
            Me::Init => {
                let f = pendulum_me(name);
                assert_eq!(f.setup(None, 0.0, None), fmi2OK);
                assert_eq!(f.enter_init(), fmi2OK);
                f
            }
            Me::Event => me_in_event_mode(name),
            Me::Continuous | Me::EventLater => {
                let f = me_continuous(name);
                me_pulse_run(&f, 100);
                if self == Me::EventLater {
                    assert_eq!(f.enter_event_mode(), fmi2OK);
                }
                f
            }
            Me::CsStepping => {
                let f = pendulum(name);
                f.init();
                f.pulse_run(0, 100);
                f
            }
        };
        assert!(f.records().is_empty(), "{:?}", f.records());
        f
    }

    fn continue_run(self, f: &Fmu) -> Vec<[u64; 5]> {
        if self == Me::Instantiated {
            assert_eq!(f.setup(None, 0.0, None), fmi2OK);
            assert_eq!(f.enter_init(), fmi2OK);
        }
        if matches!(self, Me::Instantiated | Me::Init) {
            assert_eq!(f.set_real(&[vr("F")], &[PULSE]), fmi2OK);
            assert_eq!(f.exit_init(), fmi2OK);
        }
        match self {
            Me::Instantiated | Me::Init | Me::Event => {
                event_iteration(f);
                me_pulse_run(f, 50)
            }
            Me::Continuous => Importer::attach(f).run_ms(f, 50),
            Me::EventLater => {
                event_iteration(f);
                Importer::attach(f).run_ms(f, 50)
            }
            Me::CsStepping => f.pulse_run(100, 50),
        }
    }
}

/// A bad call and the function its message must name.
type Call = (&'static str, fn(&Fmu) -> fmi2Status);

/// Every `(label, phase, call)` must be refused with fmi2Error (see
/// `common2::Refusal`).
fn check_all(cases: &[(&'static str, Me, Call)]) {
    let cases: Vec<_> = cases
        .iter()
        .map(|&(name, phase, (function, call))| Refusal {
            name: name.into(),
            phase,
            function,
            reason: None,
            call: Box::new(call),
        })
        .collect();
    check_refusals(&cases, fmi2Error);
}

/// Valid continuous states (for the calls whose mode is wrong).
const X: [f64; 4] = [0.1, 0.2, 3.0, 0.4];
const SCS: &str = "fmi2SetContinuousStates";
const NOMINALS: &str = "fmi2GetNominalsOfContinuousStates";

#[test]
fn bad_arguments_are_refused() {
    use Me::{Continuous, Event};
    #[rustfmt::skip]
    let cases: [(&str, Me, Call); 13] = [
        ("SetContinuousStates nx = 3", Continuous, (SCS, |f| f.set_continuous_states(&X[..3]))),
        ("SetContinuousStates nx = 5", Continuous, (SCS, |f| f.set_continuous_states(&[0.1, 0.2, 3.0, 0.4, 0.5]))),
        ("SetContinuousStates nx = 0", Continuous, (SCS, |f| f.set_continuous_states(&[]))),
        ("SetContinuousStates NaN", Continuous, (SCS, |f| f.set_continuous_states(&[0.0, f64::NAN, 3.0, 0.0]))),
        ("SetContinuousStates inf", Continuous, (SCS, |f| f.set_continuous_states(&[0.0, 0.0, 3.0, f64::INFINITY]))),
        ("GetDerivatives nx = 3", Continuous, ("fmi2GetDerivatives", |f| f.get_derivatives_into(&mut [0.0; 3]))),
        ("GetDerivatives nx = 5", Event, ("fmi2GetDerivatives", |f| f.get_derivatives_into(&mut [0.0; 5]))),
        ("GetContinuousStates nx = 5", Continuous, ("fmi2GetContinuousStates", |f| f.get_continuous_states_into(&mut [0.0; 5]))),
        ("GetNominalsOfContinuousStates nx = 3", Event, (NOMINALS, |f| f.get_nominals_into(&mut [0.0; 3]))),
        ("SetTime NaN", Continuous, ("fmi2SetTime", |f| f.set_time(f64::NAN))),
        ("SetTime +inf", Continuous, ("fmi2SetTime", |f| f.set_time(f64::INFINITY))),
        ("SetTime -inf", Event, ("fmi2SetTime", |f| f.set_time(f64::NEG_INFINITY))),
        ("SetReal F = NaN", Continuous, ("fmi2SetReal", |f| f.set_real(&[vr("F")], &[f64::NAN]))),
    ];
    check_all(&cases);
}

/// NULL arrays (or outputs) with a count above zero.
#[test]
fn null_arrays_are_refused() {
    use Me::{Continuous, Event};
    #[rustfmt::skip]
    let cases: [(&str, Me, Call); 8] = [
        ("SetContinuousStates", Continuous, raw!(fmi2SetContinuousStates(ptr::null(), 4))),
        ("GetDerivatives", Continuous, raw!(fmi2GetDerivatives(ptr::null_mut(), 4))),
        ("GetContinuousStates", Event, raw!(fmi2GetContinuousStates(ptr::null_mut(), 4))),
        ("GetNominalsOfContinuousStates", Continuous, raw!(fmi2GetNominalsOfContinuousStates(ptr::null_mut(), 4))),
        ("GetEventIndicators, ni = 1", Continuous, raw!(fmi2GetEventIndicators(ptr::null_mut(), 1))),
        ("NewDiscreteStates", Event, raw!(fmi2NewDiscreteStates(ptr::null_mut()))),
        ("CompletedIntegratorStep enterEventMode", Continuous, raw!(fmi2CompletedIntegratorStep(fmi2True, ptr::null_mut(), &mut 0))),
        ("CompletedIntegratorStep terminateSimulation", Continuous, raw!(fmi2CompletedIntegratorStep(fmi2True, &mut 0, ptr::null_mut()))),
    ];
    check_all(&cases);
}

/// Calls with valid arguments in a mode that does not allow them.
#[test]
fn calls_out_of_order_are_refused() {
    use Me::*;
    #[rustfmt::skip]
    let cases: [(&str, Me, Call); 41] = [
        ("SetContinuousStates", Event, (SCS, |f| f.set_continuous_states(&X))),
        ("SetContinuousStates", EventLater, (SCS, |f| f.set_continuous_states(&X))),
        ("SetContinuousStates", Init, (SCS, |f| f.set_continuous_states(&X))),
        ("NewDiscreteStates", Continuous, ("fmi2NewDiscreteStates", |f| f.new_discrete_states().0)),
        ("NewDiscreteStates", Init, ("fmi2NewDiscreteStates", |f| f.new_discrete_states().0)),
        ("CompletedIntegratorStep", Event, ("fmi2CompletedIntegratorStep", |f| f.completed_integrator_step().0)),
        ("EnterContinuousTimeMode", Continuous, ("fmi2EnterContinuousTimeMode", Fmu::enter_continuous_time_mode)),
        ("EnterContinuousTimeMode", Init, ("fmi2EnterContinuousTimeMode", Fmu::enter_continuous_time_mode)),
        ("EnterEventMode", Init, ("fmi2EnterEventMode", Fmu::enter_event_mode)),
        ("SetTime", Init, ("fmi2SetTime", |f| f.set_time(0.5))),
        ("SetTime", Instantiated, ("fmi2SetTime", |f| f.set_time(0.5))),
        ("GetDerivatives", Init, ("fmi2GetDerivatives", |f| f.get_derivatives_into(&mut [0.0; 4]))),
        ("GetDerivatives", Instantiated, ("fmi2GetDerivatives", |f| f.get_derivatives_into(&mut [0.0; 4]))),
        ("GetContinuousStates", Instantiated, ("fmi2GetContinuousStates", |f| f.get_continuous_states_into(&mut [0.0; 4]))),
        ("Terminate", Init, ("fmi2Terminate", Fmu::terminate)),
        ("ExitInitializationMode", Event, ("fmi2ExitInitializationMode", Fmu::exit_init)),
        ("EnterInitializationMode", Continuous, ("fmi2EnterInitializationMode", Fmu::enter_init)),
        ("SetupExperiment", Event, ("fmi2SetupExperiment", |f| f.setup(None, 0.0, None))),
        // Variables that cannot be set in these modes.
        ("fixed parameter M", EventLater, ("fmi2SetReal", |f| f.set_real(&[vr("M")], &[1.0]))),
        ("fixed parameter M", Continuous, ("fmi2SetReal", |f| f.set_real(&[vr("M")], &[1.0]))),
        ("fixed parameter solver", Event, ("fmi2SetInteger", |f| f.set_integer(&[vr("solver")], &[solver_value("RK4")]))),
        ("state x through SetReal", Continuous, ("fmi2SetReal", |f| f.set_real(&[vr("x")], &[1.0]))),
        ("state theta through SetReal", EventLater, ("fmi2SetReal", |f| f.set_real(&[vr("theta")], &[1.0]))),
        // Co-Simulation functions on a Model Exchange instance.
        ("DoStep", Event, ("fmi2DoStep", |f| f.do_step(0.0, H))),
        ("DoStep", Continuous, ("fmi2DoStep", |f| f.do_step(0.5, H))),
        ("DoStep", Instantiated, ("fmi2DoStep", |f| f.do_step(0.0, H))),
        ("GetRealStatus", Continuous, ("fmi2GetRealStatus", |f| f.real_status(fmi2LastSuccessfulTime).0)),
        ("GetBooleanStatus", Event, ("fmi2GetBooleanStatus", |f| f.boolean_status(fmi2Terminated).0)),
        ("GetStatus", Continuous, raw!(fmi2GetStatus(fmi2DoStepStatus, &mut fmi2OK))),
        ("CancelStep", Continuous, raw!(fmi2CancelStep())),
        ("SetRealInputDerivatives", Event, ("fmi2SetRealInputDerivatives", |f| f.set_input_derivatives(&[vr("F")], &[1], &[10.0]))),
        // Model Exchange functions on a Co-Simulation instance: all ten.
        ("NewDiscreteStates", CsStepping, ("fmi2NewDiscreteStates", |f| f.new_discrete_states().0)),
        ("SetTime", CsStepping, ("fmi2SetTime", |f| f.set_time(0.1))),
        ("EnterEventMode", CsStepping, ("fmi2EnterEventMode", Fmu::enter_event_mode)),
        ("EnterContinuousTimeMode", CsStepping, ("fmi2EnterContinuousTimeMode", Fmu::enter_continuous_time_mode)),
        ("CompletedIntegratorStep", CsStepping, ("fmi2CompletedIntegratorStep", |f| f.completed_integrator_step().0)),
        ("SetContinuousStates", CsStepping, (SCS, |f| f.set_continuous_states(&X))),
        ("GetDerivatives", CsStepping, ("fmi2GetDerivatives", |f| f.get_derivatives_into(&mut [0.0; 4]))),
        ("GetEventIndicators", CsStepping, ("fmi2GetEventIndicators", |f| f.get_event_indicators_into(&mut []))),
        ("GetContinuousStates", CsStepping, ("fmi2GetContinuousStates", |f| f.get_continuous_states_into(&mut [0.0; 4]))),
        ("GetNominalsOfContinuousStates", CsStepping, (NOMINALS, |f| f.get_nominals_into(&mut [0.0; 4]))),
    ];
    check_all(&cases);
}

/// What an importer may do besides integrating: inputs in continuous-time
/// mode, event mode from either mode, Terminate from both ME modes.
#[test]
fn allowed_calls_work() {
    // A continuous input can be set in continuous-time mode and takes effect
    // at once (the derivatives change, the states do not).
    let f = me_continuous("me");
    let x = f.continuous_states();
    let before = f.derivatives();
    assert_eq!(f.set_real(&[vr("F")], &[-250.0]), fmi2OK);
    assert_eq!(f.real("F"), -250.0);
    let after = f.derivatives();
    assert_eq!(f.continuous_states(), x);
    assert!(
        after[1] < before[1] && after[3] != before[3],
        "{before:?} -> {after:?}"
    );
    // The time is the importer's.
    assert_eq!(f.set_time(0.75), fmi2OK);
    assert_eq!(f.real("time"), 0.75);
    // Event mode can be entered from event mode too (the table allows it).
    assert_eq!(f.enter_event_mode(), fmi2OK);
    assert_eq!(f.enter_event_mode(), fmi2OK);
    // In event mode: inputs, time, derivatives, states can be used.
    assert_eq!(f.set_real(&[vr("F")], &[3.0]), fmi2OK);
    assert_eq!(f.set_time(0.75), fmi2OK);
    let _ = f.derivatives();
    event_iteration(&f);
    assert!(f.errors().is_empty(), "{:?}", f.errors());

    // Terminate from event mode and from continuous-time mode; afterwards
    // the values can still be read.
    for from_continuous in [false, true] {
        let f = if from_continuous {
            let f = me_continuous("me");
            me_pulse_run(&f, 100);
            f
        } else {
            me_in_event_mode("me")
        };
        let x = f.continuous_states();
        assert_eq!(f.terminate(), fmi2OK, "{:?}", f.records());
        assert_eq!(f.continuous_states(), x);
        assert_eq!(f.get_real(&state_vrs()), x);
        let dx = f.derivatives();
        assert_eq!(dx[0], x[1]);
        // Terminated: no more integration, no second Terminate.
        assert_eq!(f.set_time(1.0), fmi2Error);
        assert_refusal_logged(&f, "fmi2SetTime");
        assert_eq!(f.terminate(), fmi2Error);
        assert_refusal_logged(&f, "fmi2Terminate");
        // Reset and a new run; the instance is still a Model Exchange one.
        assert_eq!(f.reset(), fmi2OK);
        assert_eq!(f.do_step(0.0, H), fmi2Error);
        assert_refusal_logged(&f, "fmi2DoStep");
        assert_eq!(f.setup(None, 0.0, None), fmi2OK);
        assert_eq!(f.enter_init(), fmi2OK);
        assert_eq!(f.set_real(&[vr("F")], &[PULSE]), fmi2OK);
        assert_eq!(f.exit_init(), fmi2OK);
        event_iteration(&f);
        let run = me_pulse_run(&f, 20);
        let g = me_continuous("fresh");
        assert!(
            run == me_pulse_run(&g, 20),
            "after Reset, a run as a fresh instance's"
        );
        assert!(f.errors().is_empty(), "{:?}", f.errors());
    }
}

// FMU states.

#[test]
fn model_exchange_states_round_trip_bit_for_bit() {
    for event_mode in [false, true] {
        let f = me_continuous("me");
        me_pulse_run(&f, 300);
        if event_mode {
            assert_eq!(f.enter_event_mode(), fmi2OK);
        }
        let continue_run = |f: &Fmu| {
            if event_mode {
                event_iteration(f);
            }
            Importer::attach(f).run_ms(f, 200)
        };
        let mut s: fmi2FMUstate = ptr::null_mut();
        assert_eq!(f.get_state(&mut s), fmi2OK);
        let bytes = f.serialize(s);
        let original = continue_run(&f);

        // SetFMUstate and replay, twice.
        for _ in 0..2 {
            assert_eq!(f.set_state(s), fmi2OK);
            assert!((f.real("time") - 0.3).abs() < 1e-12);
            assert!(continue_run(&f) == original, "replay after SetFMUstate");
        }

        // Deserialized into a fresh ME instance, set there, continued.
        let g = pendulum_me("second");
        let mut s2: fmi2FMUstate = ptr::null_mut();
        assert_eq!(g.deserialize(&bytes, &mut s2), fmi2OK, "{:?}", g.records());
        assert!(g.serialize(s2) == bytes, "serialize(deserialize(b)) == b");
        assert_eq!(g.set_state(s2), fmi2OK, "{:?}", g.records());
        assert!(continue_run(&g) == original, "replay in a second instance");
        // Its state now equals the first's after the same continuation.
        assert!(g.serialize_now() == f.serialize_now());

        // Deserializing into the same instance works too.
        let mut s3 = f.restore(&bytes);
        assert!(f.serialize_now() == bytes);
        assert!(continue_run(&f) == original);

        for (fmu, st) in [(&f, &mut s), (&g, &mut s2), (&f, &mut s3)] {
            assert_eq!(fmu.free_state(st), fmi2OK);
            assert!(st.is_null());
        }
        assert!(f.errors().is_empty() && g.errors().is_empty());
    }
}

/// A state of one interface is refused by an instance of the other, through
/// SetFMUstate and DeSerializeFMUstate, leaving the instance unchanged.
#[test]
fn states_do_not_cross_interfaces() {
    let cs = pendulum("cs");
    cs.init();
    cs.pulse_run(0, 100);
    let me = me_continuous("me");
    me_pulse_run(&me, 100);
    assert_eq!(me.enter_event_mode(), fmi2OK);

    let take = |f: &Fmu| {
        let mut s: fmi2FMUstate = ptr::null_mut();
        assert_eq!(f.get_state(&mut s), fmi2OK);
        let bytes = f.serialize(s);
        (s, bytes)
    };
    // stepComplete (CS) and eventMode (ME).
    let (mut cs_state, cs_bytes) = take(&cs);
    let (mut me_state, me_bytes) = take(&me);
    // Both are states of this FMU, told apart only by their machine state
    // (a Co-Simulation state also holds the integrator's look-ahead).
    assert_eq!(cs_bytes[..26], me_bytes[..26], "magic, version, GUID");

    for (target, state, bytes, kind) in [
        (&me, cs_state, &cs_bytes, "stepComplete"),
        (&cs, me_state, &me_bytes, "eventMode"),
    ] {
        target.clear_log();
        let before = target.serialize_now();
        assert_eq!(
            target.set_state(state),
            fmi2Error,
            "SetFMUstate of a {kind} state"
        );
        assert_refusal_logged(target, "fmi2SetFMUstate");
        assert!(
            target.serialize_now() == before,
            "SetFMUstate changed the instance"
        );

        let mut fresh: fmi2FMUstate = ptr::null_mut();
        assert_eq!(
            target.deserialize(bytes, &mut fresh),
            fmi2Error,
            "DeSerializeFMUstate of a {kind} state"
        );
        assert_refusal_logged(target, "fmi2DeSerializeFMUstate");
        assert!(fresh.is_null(), "no state was made");
        assert!(
            target.serialize_now() == before,
            "DeSerializeFMUstate changed the instance"
        );

        // Deserializing over an existing state of the target leaves it as it was.
        let mut own: fmi2FMUstate = ptr::null_mut();
        assert_eq!(target.get_state(&mut own), fmi2OK);
        let own_bytes = target.serialize(own);
        assert_eq!(target.deserialize(bytes, &mut own), fmi2Error);
        assert_refusal_logged(target, "fmi2DeSerializeFMUstate");
        assert!(
            target.serialize(own) == own_bytes,
            "the existing state was overwritten"
        );
        assert_eq!(target.free_state(&mut own), fmi2OK);
    }
    // Both instances go on as before.
    assert_eq!(cs.set_state(cs_state), fmi2OK);
    cs.pulse_run(100, 10);
    assert_eq!(me.set_state(me_state), fmi2OK);
    event_iteration(&me);
    Importer::attach(&me).run_ms(&me, 10);
    assert_eq!(cs.free_state(&mut cs_state), fmi2OK);
    assert_eq!(me.free_state(&mut me_state), fmi2OK);
    assert!(cs.errors().is_empty() && me.errors().is_empty());
}
