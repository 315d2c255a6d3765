//! The pendulum's layer over the FMI 2.0 harness
//! (`fmu_test_support::harness::fmi2`) for the `c_api_fmi2_*` integration
//! tests (and the FMI 2.0 side of `c_api_fmi3_cosim`):
//! `InvertedPendulum.fmu` loaded as an importer loads it (its exported
//! functions and its model description), and the tutorial's pulse
//! experiment.
#![allow(dead_code, unused_imports)] // each test binary uses a different subset

use std::sync::LazyLock;

pub use fmu_test_support::harness::fmi2::*;
pub use fmu_test_support::harness::{Rng, blob, check_each};
pub use fmu_test_support::reference::{self, PULSE, PULSE_END, STEP as H};
pub use inverted_pendulum::fmi2_api as api;

use fmu_test_support::fmi2_functions;
use inverted_pendulum::fmu::InvertedPendulum;

/// `InvertedPendulum.fmu`, loaded.
pub static PENDULUM: LazyLock<LoadedFmu> = LazyLock::new(|| {
    LoadedFmu::of::<InvertedPendulum>(fmi2_functions!(inverted_pendulum::fmi2_api))
});

/// A Co-Simulation instance (logging off); panics on NULL.
pub fn pendulum(name: &str) -> Fmu {
    PENDULUM.co_simulation(name)
}

/// A Model Exchange instance (logging off); panics on NULL.
pub fn pendulum_me(name: &str) -> Fmu {
    PENDULUM.model_exchange(name)
}

/// The value reference of the variable called `name`, from the model description.
pub fn vr(name: &str) -> fmi2ValueReference {
    PENDULUM.vr(name)
}

pub fn vrs(names: &[&str]) -> Vec<fmi2ValueReference> {
    PENDULUM.vrs(names)
}

/// The value of the solver item called `name`, from the model description.
pub fn solver_value(name: &str) -> i32 {
    PENDULUM.description.item_value("solver", name)
}

/// The continuous states in Model Exchange order, and their derivatives.
pub const STATES: [&str; 4] = ["x", "v", "theta", "omega"];
pub const DERIVATIVES: [&str; 4] = ["der(x)", "a", "der(theta)", "alpha"];

/// What the pendulum's tests do to an instance besides single calls.
pub trait Pendulum {
    /// Selects the solver item called `name` (in the instantiated state).
    fn set_solver(&self, name: &str);
    /// One communication step of the tutorial's pulse experiment: step `k`
    /// (from `k H` to `(k+1) H`) gets F = 1000 N when it lies in the pulse.
    fn pulse_step(&self, k: usize) -> fmi2Status;
    /// Steps `k0 .. k0 + n` of the pulse experiment, each asserted fmi2OK,
    /// recording the bits of x, v, theta, omega and time after each.
    fn pulse_run(&self, k0: usize, n: usize) -> Vec<[u64; 5]>;
}

impl Pendulum for Fmu {
    fn set_solver(&self, name: &str) {
        self.set_item("solver", name);
    }

    fn pulse_step(&self, k: usize) -> fmi2Status {
        let t = k as f64 * H;
        let f = if t < PULSE_END - 1e-12 { PULSE } else { 0.0 };
        let s = self.set_real(&[vr("F")], &[f]);
        if s != fmi2Status::fmi2OK {
            return s;
        }
        self.do_step(t, H)
    }

    fn pulse_run(&self, k0: usize, n: usize) -> Vec<[u64; 5]> {
        let vrs = vrs(&["x", "v", "theta", "omega", "time"]);
        let mut v = [0.0; 5];
        (k0..k0 + n)
            .map(|k| {
                assert_eq!(self.pulse_step(k), fmi2Status::fmi2OK, "step {k}");
                assert_eq!(self.get_real_into(&vrs, &mut v), fmi2Status::fmi2OK);
                v.map(f64::to_bits)
            })
            .collect()
    }
}

/// A component pointer that may move to another thread.
#[derive(Clone, Copy)]
pub struct SendComponent(pub fmi2Component);

// SAFETY: an instance has no thread affinity (no thread-locals, no global
// state); FMI only requires that one instance is not called from two threads
// at once. The thread tests hand each pointer to one thread at a time, and
// the owning `Fmu` outlives the threads.
unsafe impl Send for SendComponent {}

/// Where a refused call happens, and how a valid run goes on from there.
pub trait Phase: Copy + std::fmt::Debug {
    /// An instance called `name`, brought to this phase; nothing logged.
    fn prepare(self, name: &str) -> Fmu;
    /// A valid continuation; its trajectory (bits).
    fn continue_run(self, f: &Fmu) -> Vec<[u64; 5]>;
}

/// A call that must be refused.
pub struct Refusal<P> {
    pub name: String,
    pub phase: P,
    /// The function the log message must name.
    pub function: &'static str,
    /// A word the message must also contain (the reason), if any.
    pub reason: Option<&'static str>,
    pub call: Box<dyn Fn(&Fmu) -> fmi2Status>,
}

impl<P: Phase> Refusal<P> {
    /// The call must return `expected` and log exactly one message of that
    /// status, from the instance, naming the function (and the reason);
    /// the instance must be unchanged: its serialized FMU state is byte for
    /// byte that of a twin that never saw the call, and a valid
    /// continuation is bit-identical to the twin's.
    fn check(&self, expected: fmi2Status) {
        let twin = self.phase.prepare("twin");
        let subject = self.phase.prepare("subject");
        assert_eq!((self.call)(&subject), expected, "status");

        let recs = subject.log.take();
        assert_eq!(recs.len(), 1, "exactly one message expected: {recs:#?}");
        let r = &recs[0];
        let category = match expected {
            fmi2Status::fmi2Error => "logStatusError",
            fmi2Status::fmi2Discard => "logStatusDiscard",
            other => panic!("no category for {other:?}"),
        };
        assert_eq!(
            (r.status, r.category.as_str(), r.instance.as_str()),
            (expected, category, "subject"),
            "{r:?}"
        );
        for word in std::iter::once(self.function).chain(self.reason) {
            assert!(
                r.message.contains(word),
                "{:?} does not say {word:?}",
                r.message
            );
        }

        // The complete FMU state (time, parameters, inputs, states, solver
        // memory, machine state) is the twin's ...
        assert!(
            subject.serialize_now() == twin.serialize_now(),
            "the serialized state differs from the twin's after the refused call"
        );
        // ... and the instance goes on exactly as the twin does.
        let a = self.phase.continue_run(&twin);
        let b = self.phase.continue_run(&subject);
        assert!(a == b, "the continuation differs from the twin's");
        assert!(subject.serialize_now() == twin.serialize_now());
        assert!(twin.errors().is_empty(), "{:?}", twin.errors());
        assert!(subject.errors().is_empty(), "{:?}", subject.errors());
    }
}

/// Checks every refusal (see [`Refusal::check`]), collecting the failures
/// so that one report lists them all.
pub fn check_refusals<P: Phase>(cases: &[Refusal<P>], expected: fmi2Status) {
    check_each(
        cases,
        |c| format!("{} ({:?})", c.name, c.phase),
        |c| c.check(expected),
    );
}

/// `api::$function(c, args)` on the instance under test, as a refusal's
/// call, with the function's name: `raw!(fmi2GetReal(ptr::null(), 1,
/// [0.0].as_mut_ptr()))`. Each pointer among the arguments is NULL or
/// valid for the count passed with it (temporaries live until the call
/// returns); the misuse under test is in the arguments.
#[allow(unused_macros)] // each test binary uses a different subset
macro_rules! raw {
    ($function:ident($($arg:expr),* $(,)?)) => {
        (stringify!($function), |f: &Fmu| {
            // SAFETY: `f.c` is a live instance; every pointer argument is
            // NULL or valid for its count (see the macro's documentation).
            unsafe { api::$function(f.c, $($arg),*) }
        })
    };
}
pub(crate) use raw;
