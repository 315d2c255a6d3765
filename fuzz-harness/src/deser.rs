//! `deserialize`: arbitrary bytes into fmi2DeSerializeFMUstate on a live
//! instance (CS or ME, in one of several states).
//!
//! Input: byte 0 = flags, the rest = the blob.
//! flags bit 0: Model Exchange; bits 1..3: fix up the header (magic,
//! version, GUID), the length field, the checksum, so mutations reach the
//! payload checks; bit 4: deserialize into an existing FMU state instead of
//! a new one; bits 5..6: the instance's state before (instantiated,
//! initialization mode, after initialization, after a few steps); bit 7: a
//! NULL logger.
//!
//! Invariants: no crash/UB/leak; a refused blob leaves the instance's
//! serialized state (and the existing FMU state) byte-identical; an accepted
//! blob is a fixed point of serialize-deserialize, and after fmi2SetFMUstate
//! x, v, theta, omega and phi are finite (and stay so after a step).

use super::*;

/// Brings `f` to `stage` (see the module docs).
pub fn prepare(f: &Fmu, stage: u8) {
    // SAFETY (all calls): `f.c` is a live instance; arrays match counts.
    unsafe {
        if stage == 0 {
            return;
        }
        api::fmi2SetupExperiment(f.c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
        api::fmi2EnterInitializationMode(f.c);
        if stage == 1 {
            return;
        }
        api::fmi2ExitInitializationMode(f.c);
        if f.is_me() {
            let mut info = std::mem::zeroed::<fmi2EventInfo>();
            api::fmi2NewDiscreteStates(f.c, &mut info);
            api::fmi2EnterContinuousTimeMode(f.c);
        }
        if stage == 2 {
            return;
        }
        let force = vr("F");
        for k in 0..3 {
            let t = k as f64 * 1e-3;
            api::fmi2SetReal(f.c, &force, 1, &1000.0);
            if f.is_me() {
                api::fmi2SetTime(f.c, t + 1e-3);
            } else {
                api::fmi2DoStep(f.c, t, 1e-3, fmi2False);
            }
        }
    }
}

/// One fuzz input; says whether the blob was accepted.
pub fn run(data: &[u8]) -> Outcome {
    let mut outcome = Outcome::default();
    let Some((&flags, blob)) = data.split_first() else {
        return outcome;
    };
    let interface = interface(flags);
    let mut blob = blob.to_vec();
    fix_up(&mut blob, flags & 2 != 0, flags & 4 != 0, flags & 8 != 0);
    let into_existing = flags & 16 != 0;
    let stage = (flags >> 5) & 3;
    let f = instance(interface, flags & 128 == 0, false);
    prepare(&f, stage);

    let before = f.snapshot().expect("a live instance can be serialized");
    let mut st: fmi2FMUstate = ptr::null_mut();
    let mut existing_before = None;
    if into_existing {
        // SAFETY: `st` is NULL: a new state.
        assert_eq!(unsafe { api::fmi2GetFMUstate(f.c, &mut st) }, fmi2OK);
        // SAFETY: `st` was just made by this instance.
        existing_before = unsafe { serialize(f.c, st) };
    }
    let st_before = st;
    // SAFETY: `blob` holds `blob.len()` bytes; `st` is NULL or live.
    let s = unsafe { api::fmi2DeSerializeFMUstate(f.c, blob.as_ptr().cast(), blob.len(), &mut st) };
    let after = f.snapshot().expect("a live instance can be serialized");
    assert_eq!(
        before, after,
        "fmi2DeSerializeFMUstate ({s:?}) changed the instance"
    );
    outcome.record("fmi2DeSerializeFMUstate", s != fmi2Error);
    match s {
        fmi2Error => {
            assert_eq!(
                st, st_before,
                "a refused blob replaced the FMU state pointer"
            );
            if into_existing {
                assert_eq!(
                    // SAFETY: `st` is the existing state, still live.
                    unsafe { serialize(f.c, st) },
                    existing_before,
                    "a refused blob changed the existing FMU state"
                );
            }
        }
        fmi2OK => {
            assert!(!st.is_null());
            if into_existing {
                assert_eq!(st, st_before, "deserializing into a state must reuse it");
            }
            // SAFETY: `st` was accepted: a live state of this instance.
            let again = unsafe { serialize(f.c, st) }.expect("an accepted state serializes");
            // A fixed point: the re-serialized state deserializes to itself.
            let mut st2: fmi2FMUstate = ptr::null_mut();
            // SAFETY: as above.
            let s2 = unsafe {
                api::fmi2DeSerializeFMUstate(f.c, again.as_ptr().cast(), again.len(), &mut st2)
            };
            assert_eq!(s2, fmi2OK, "the re-serialized accepted state was refused");
            // SAFETY: `st2` was accepted: a live state of this instance.
            assert_eq!(unsafe { serialize(f.c, st2) }.as_ref(), Some(&again));
            // SAFETY: `st2` is live.
            assert_eq!(unsafe { api::fmi2FreeFMUstate(f.c, &mut st2) }, fmi2OK);

            // SAFETY: `st` is live and of this instance's interface.
            let set = unsafe { api::fmi2SetFMUstate(f.c, st) };
            assert_eq!(set, fmi2OK, "an accepted FMU state could not be set");
            f.assert_finite_outputs("fmi2SetFMUstate of a deserialized state");
            assert_eq!(f.snapshot().as_ref(), Some(&again));
            // Drive it on a little: whatever is OK leaves finite outputs.
            // SAFETY: live instance; arrays match counts.
            unsafe {
                if f.is_me() {
                    let mut dx = [f64::NAN; 4];
                    if api::fmi2GetDerivatives(f.c, dx.as_mut_ptr(), 4) == fmi2OK {
                        // Never a non-finite derivative with OK.
                        assert!(
                            dx.iter().all(|v| v.is_finite()),
                            "fmi2GetDerivatives answered fmi2OK with {dx:?}"
                        );
                    }
                    if let Some(t) = f.time() {
                        let s = api::fmi2SetTime(f.c, t + 1e-3);
                        if s == fmi2OK {
                            f.assert_finite_outputs("fmi2SetTime");
                        }
                    }
                } else if let Some(t) = f.time() {
                    let s = api::fmi2DoStep(f.c, t, 1e-3, fmi2False);
                    assert!(
                        !matches!(s, fmi2Fatal | fmi2Pending),
                        "fmi2DoStep returned {s:?}"
                    );
                    if s != fmi2Error {
                        f.assert_finite_outputs("fmi2DoStep after a deserialized state");
                    }
                }
            }
        }
        other => panic!("fmi2DeSerializeFMUstate returned {other:?}"),
    }
    // SAFETY: `st` is NULL or live.
    assert_eq!(unsafe { api::fmi2FreeFMUstate(f.c, &mut st) }, fmi2OK);
    f.assert_log_well_formed("fmi2DeSerializeFMUstate and what followed");
    outcome
}
