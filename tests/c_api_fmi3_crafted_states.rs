//! FMU states that `fmi3GetFMUState` of this FMU could never have produced,
//! crafted from valid serialized states by editing one field of the
//! documented layout (runtime/src/snapshot.rs) and recomputing the
//! checksum (issue 17): each is refused by `fmi3DeserializeFMUState` with a
//! message, and the instance is unchanged (its own state serializes to the
//! same bytes, it still steps and frees).

mod common3;

use common3::*;
use fmi3Status::*;

/// Offset of the FMU's time (f64) in a serialized state: after the machine
/// state, terminated, stop-time-defined and inputs-changed bytes.
const TIME: usize = blob::HEADER + 4;

/// The codes of FMI 3.0's states in the format (runtime/src/fmi3/states.rs).
const EVENT_MODE: u8 = 3;
const INTERMEDIATE_UPDATE_MODE: u8 = 6;

fn with_time(bytes: &[u8], t: f64) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[TIME..TIME + 8].copy_from_slice(&t.to_le_bytes());
    blob::reseal(&mut b);
    b
}

/// A Co-Simulation instance a few steps into the pulse run.
fn stepping(name: &str) -> Fmu3 {
    let f = pendulum3(name);
    f.init();
    pulse_run3(&f, 0, 3);
    f
}

/// `bytes` is refused with a message that says `why`, and `f` is as it was.
#[track_caller]
fn refused_and_unchanged(f: &Fmu3, bytes: &[u8], why: &str) {
    let before = f.serialize_now();
    f.env.take();
    let mut state = std::ptr::null_mut();
    assert_eq!(f.deserialize(bytes, &mut state), fmi3Error);
    assert!(state.is_null(), "a refused blob made an FMU state");
    let errors = f.errors();
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(
        errors[0].contains("fmi3DeserializeFMUState") && errors[0].contains(why),
        "{errors:?} does not say {why:?}"
    );
    // The refusal moved the instance to Terminated (FMI 3.0.2, 2.3.1) and
    // changed nothing else.
    assert!(
        f.serialize_now() == with_machine_state(&before, TERMINATED),
        "a refused FMU state changed the instance"
    );
}

/// Item 2: the time moved far before the integrator's position. Accepted,
/// the next step returned fmi3OK with inf/NaN outputs.
#[test]
fn a_time_outside_the_integrators_last_step_is_refused() {
    let f = stepping("time");
    let good = f.serialize_now();
    for t in [-1e300, -1e10, -1.0, 1.0] {
        refused_and_unchanged(&f, &with_time(&good, t), "integrator");
        // Start over from the good state (the refusal terminated it).
        let mut st = f.restore(&good);
        assert_eq!(f.free_state(&mut st), fmi3OK);
    }
    let (s, _) = f.do_step(3.0 * H, H);
    assert_eq!(s, fmi3OK, "{:?}", f.records());
    assert!(f.get(&RECORDED).iter().all(|v| v.is_finite()));
}

/// Item 3: Intermediate Update Mode, which GetFMUState is never allowed
/// in. Accepted, the instance could then not be freed.
#[test]
fn a_state_in_intermediate_update_mode_is_refused() {
    let f = stepping("intermediate");
    let bytes = with_machine_state(&f.serialize_now(), INTERMEDIATE_UPDATE_MODE);
    refused_and_unchanged(&f, &bytes, "Intermediate Update Mode");
    // Dropping `f` frees the instance (fmi3FreeInstance is allowed).
}

/// Item 4: a Model Exchange state in Event Mode, into a Co-Simulation
/// instance that did not ask for Event Mode (it could never leave it).
#[test]
fn event_mode_is_refused_without_event_mode_used() {
    let me = PENDULUM3.model_exchange("me");
    me.init();
    let event = me.serialize_now();
    assert_eq!(event[MACHINE_STATE_BYTE], EVENT_MODE);
    let f = stepping("no-event-mode");
    refused_and_unchanged(&f, &event, "Event Mode");
    // The same bytes are fine for an instance that uses Event Mode.
    let g = pendulum3_with(
        "event-mode",
        CsOptions {
            logging_on: true,
            event_mode_used: true,
            ..CsOptions::default()
        },
    );
    g.init();
    let mut st = g.restore(&event);
    assert_eq!(g.free_state(&mut st), fmi3OK);
}
