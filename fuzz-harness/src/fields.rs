//! `state_fields`: structure-aware edits of valid serialized FMU states.
//!
//! A valid state is taken from a live instance (FMI 2.0 or 3.0,
//! Co-Simulation or Model Exchange, in one of four stages), split into its
//! fields by the format's documented layout (runtime/src/snapshot.rs and
//! solver/memory.rs, read here independently of the runtime's code), one to
//! four single fields are replaced, the checksum is recomputed, and the
//! result is deserialized, set, and stepped a few times.
//!
//! Input: byte 0: bit 0 FMI 3.0, bit 1 Model Exchange, bits 2..3 the stage
//! (instantiated, initialization mode, initialized, a few steps taken), bit
//! 4 (FMI 3.0 Co-Simulation) eventModeUsed; byte 1: the number of edits (1
//! to 4) and of steps after (1 to 4); each edit: the field (index modulo the
//! number of fields), how to change it, and the value (see [`edit`]).
//!
//! Invariants: no crash/UB/leak (the instance is always freed); a refused
//! state leaves the instance as it was (FMI 3.0: but Terminated); an
//! accepted one, once set, never leads to a non-finite output, derivative
//! or state with OK, nor to Fatal or Pending from any call.

use std::ptr;

use fmi3Status::*;

use crate::calls3::{self, PENDULUM3, Session, vr3};
use crate::deser;
use crate::input::Input;
use crate::*;
use fmu_test_support::harness::fmi3::*;

/// The number of continuous states (x, v, theta, omega).
const NX: usize = 4;

/// What a field holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// The machine state or the solver kind.
    Byte,
    Flag,
    F64,
    U32,
    I32,
}

/// One field of a serialized state: where it is and what it holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Field {
    pub offset: usize,
    pub kind: Kind,
}

/// Reads the layout field by field.
struct Walk<'a> {
    bytes: &'a [u8],
    at: usize,
    fields: Vec<Field>,
}

impl Walk<'_> {
    fn take(&mut self, kind: Kind) -> Option<u64> {
        let n = match kind {
            Kind::Byte | Kind::Flag => 1,
            Kind::U32 | Kind::I32 => 4,
            Kind::F64 => 8,
        };
        let raw = self.bytes.get(self.at..self.at + n)?;
        let mut b = [0u8; 8];
        b[..n].copy_from_slice(raw);
        self.fields.push(Field {
            offset: self.at,
            kind,
        });
        self.at += n;
        Some(u64::from_le_bytes(b))
    }
    fn f64s(&mut self, n: usize) -> Option<()> {
        (0..n).try_for_each(|_| self.take(Kind::F64).map(drop))
    }
    fn flag(&mut self) -> Option<bool> {
        match self.take(Kind::Flag)? {
            0 => Some(false),
            1 => Some(true),
            _ => None,
        }
    }
    /// The settable variables and the inputs' derivatives, to the end.
    fn tail(&mut self) -> Option<()> {
        let count = self.take(Kind::U32)?;
        for _ in 0..count {
            self.take(Kind::U32)?;
            match self.take(Kind::Byte)? {
                1 => self.take(Kind::F64)?,
                2 => self.take(Kind::I32)?,
                _ => return None,
            };
        }
        let inputs = self.take(Kind::U32)? as usize;
        self.f64s(2 * inputs)?;
        (self.at == self.bytes.len()).then_some(())
    }
}

/// The fields of a valid serialized state (header and checksum excluded),
/// by the documented layout. The length of a continuous extension is the
/// method's own: the one that makes the rest parse to the end.
pub fn fields(blob: &[u8]) -> Option<Vec<Field>> {
    let payload = blob.get(..blob.len().checked_sub(CHECKSUM)?)?;
    let mut w = Walk {
        bytes: payload,
        at: HEADER,
        fields: Vec::new(),
    };
    w.take(Kind::Byte)?; // machine state
    w.flag()?; // terminated
    w.flag()?; // stop time defined
    w.flag()?; // inputs changed
    w.f64s(5)?; // time, start, stop, tolerance, last successful time
    match w.take(Kind::Byte)? {
        // Dormand-Prince, Rosenbrock, DOP853: rtol, atol, step, error,
        // rejected, the position (time, state, the derivative there), the
        // last step (start, size, its continuous extension).
        1 | 3 | 4 => {
            w.f64s(4)?;
            w.flag()?;
            if w.flag()? {
                w.f64s(1 + NX)?;
                if w.flag()? {
                    w.f64s(NX)?;
                }
            }
            if w.flag()? {
                w.f64s(2)?;
                let (at, n) = (w.at, w.fields.len());
                return (0..=64).find_map(|len| {
                    let mut t = Walk {
                        bytes: payload,
                        at,
                        fields: w.fields[..n].to_vec(),
                    };
                    t.f64s(len)?;
                    t.tail()?;
                    Some(t.fields)
                });
            }
        }
        // RK4: its step, the position (time, state).
        2 => {
            w.f64s(1)?;
            if w.flag()? {
                w.f64s(1 + NX)?;
            }
        }
        _ => return None,
    }
    w.tail()?;
    Some(w.fields)
}

/// Replaces one field of `blob` as the input says: a byte or flag by a
/// byte; an integer by an integer; a number by one of the interesting
/// reals, by itself scaled, negated or moved by a few ulps.
pub fn edit(blob: &mut [u8], field: Field, inp: &mut Input) {
    let at = field.offset;
    match field.kind {
        Kind::Byte | Kind::Flag => blob[at] = inp.u8(),
        Kind::U32 | Kind::I32 => blob[at..at + 4].copy_from_slice(&inp.int32().to_le_bytes()),
        Kind::F64 => {
            let old = f64::from_le_bytes(blob[at..at + 8].try_into().unwrap());
            let new = match inp.u8() % 4 {
                0 => inp.real(),
                1 => old * inp.real(),
                2 => -old,
                _ => f64::from_bits(old.to_bits().wrapping_add_signed((inp.u8() % 5) as i64 - 2)),
            };
            blob[at..at + 8].copy_from_slice(&new.to_le_bytes());
        }
    }
}

/// One fuzz input; says whether the state before the edits ("state") and
/// the edited one ("edited state") were accepted.
pub fn run(data: &[u8]) -> Outcome {
    let mut outcome = Outcome::default();
    let [flags, counts, rest @ ..] = data else {
        return outcome;
    };
    let (edits, steps) = (1 + (counts & 3) as usize, 1 + ((counts >> 2) & 3) as usize);
    let stage = (flags >> 2) & 3;
    let mut inp = Input::new(rest, 0);
    let (base_accepted, accepted) = if flags & 1 == 0 {
        fmi2_case(flags & 2 != 0, stage, edits, steps, &mut inp)
    } else {
        fmi3_case(
            flags & 2 != 0,
            stage,
            flags & 16 != 0,
            edits,
            steps,
            &mut inp,
        )
    };
    outcome.record("state", base_accepted);
    outcome.record("edited state", accepted);
    outcome
}

/// The edited blob (or None if the base state does not parse, which is a
/// finding: every valid state must).
fn edited(good: &[u8], edits: usize, inp: &mut Input) -> Vec<u8> {
    let fields = fields(good).expect("a valid serialized state does not parse by its layout");
    let mut blob = good.to_vec();
    for _ in 0..edits {
        let field = fields[inp.u8() as usize % fields.len()];
        edit(&mut blob, field, inp);
    }
    reseal(&mut blob);
    blob
}

/// Whether the state before the edits, and the edited one, were accepted.
fn fmi2_case(me: bool, stage: u8, edits: usize, steps: usize, inp: &mut Input) -> (bool, bool) {
    let f = instance(
        if me {
            fmi2ModelExchange
        } else {
            fmi2CoSimulation
        },
        true,
        false,
    );
    deser::prepare(&f, stage);
    let good = f.snapshot().expect("a live instance can be serialized");
    let mut base: fmi2FMUstate = ptr::null_mut();
    // SAFETY: `good` holds `good.len()` bytes; `base` is NULL, then live
    // where accepted.
    let base_accepted = unsafe {
        let s = api::fmi2DeSerializeFMUstate(f.c, good.as_ptr().cast(), good.len(), &mut base);
        s == fmi2OK && api::fmi2FreeFMUstate(f.c, &mut base) == fmi2OK
    };
    let blob = edited(&good, edits, inp);
    let mut st: fmi2FMUstate = ptr::null_mut();
    // SAFETY: `blob` holds `blob.len()` bytes; `st` is NULL.
    let s = unsafe { api::fmi2DeSerializeFMUstate(f.c, blob.as_ptr().cast(), blob.len(), &mut st) };
    match s {
        fmi2Error => {
            assert!(st.is_null());
            assert_eq!(
                f.snapshot(),
                Some(good),
                "a refused state changed the instance"
            );
        }
        fmi2OK => {
            // SAFETY: `st` was accepted: a live state of this instance.
            let set = unsafe { api::fmi2SetFMUstate(f.c, st) };
            assert_eq!(set, fmi2OK, "an accepted FMU state could not be set");
            f.assert_finite_outputs("fmi2SetFMUstate of an edited state");
            for k in 0..steps {
                fmi2_step(&f, &format!("step {k} after an edited state"));
            }
            // SAFETY: `st` is live.
            assert_eq!(unsafe { api::fmi2FreeFMUstate(f.c, &mut st) }, fmi2OK);
        }
        other => panic!("fmi2DeSerializeFMUstate returned {other:?}"),
    }
    f.assert_log_well_formed("an edited state");
    (base_accepted, s == fmi2OK)
}

/// One step: fmi2DoStep, or the Model Exchange equivalent (derivatives,
/// an Euler step of the states, the time).
fn fmi2_step(f: &Fmu, what: &str) {
    let Some(t) = f.time() else {
        return;
    };
    // SAFETY: live instance; arrays match the counts.
    unsafe {
        if !f.is_me() {
            let s = api::fmi2DoStep(f.c, t, 1e-3, fmi2False);
            assert!(
                matches!(s, fmi2OK | fmi2Warning | fmi2Discard | fmi2Error),
                "{what}: {s:?}"
            );
            if s != fmi2Error {
                f.assert_finite_outputs(what);
            }
            return;
        }
        let stepped = euler_step(
            what,
            |x| api::fmi2GetContinuousStates(f.c, x.as_mut_ptr(), NX) == fmi2OK,
            |dx| {
                let s = api::fmi2GetDerivatives(f.c, dx.as_mut_ptr(), NX);
                assert!(!matches!(s, fmi2Fatal | fmi2Pending), "{what}: {s:?}");
                s == fmi2OK
            },
            |x1| {
                api::fmi2SetTime(f.c, t + 1e-3) == fmi2OK
                    && api::fmi2SetContinuousStates(f.c, x1.as_ptr(), NX) == fmi2OK
            },
        );
        if stepped {
            f.assert_finite_outputs(what);
        }
    }
}

/// The Model Exchange step of either FMI version: the states read (finite),
/// their derivatives read (finite), an Euler step of 1 ms, the time and the
/// states set. Each call says whether it succeeded (and asserts on its own
/// status); true when everything was set, so that the outputs are to be
/// checked.
fn euler_step(
    what: &str,
    get_states: impl FnOnce(&mut [f64; NX]) -> bool,
    get_derivatives: impl FnOnce(&mut [f64; NX]) -> bool,
    set_time_and_states: impl FnOnce(&[f64]) -> bool,
) -> bool {
    let (mut x, mut dx) = ([f64::NAN; NX], [f64::NAN; NX]);
    if !get_states(&mut x) {
        return false;
    }
    assert!(x.iter().all(|v| v.is_finite()), "{what}: states {x:?}");
    if !get_derivatives(&mut dx) {
        return false;
    }
    assert!(
        dx.iter().all(|v| v.is_finite()),
        "{what}: derivatives {dx:?}"
    );
    let x1: Vec<f64> = x.iter().zip(dx).map(|(x, d)| x + 1e-3 * d).collect();
    set_time_and_states(&x1)
}

/// The FMI 3.0 instance of the case, brought to `stage`.
fn fmi3_instance(me: bool, stage: u8, event_mode_used: bool) -> Session {
    let f = if me {
        PENDULUM3.model_exchange_with("fields3", false)
    } else {
        PENDULUM3.co_simulation_with(
            "fields3",
            CsOptions {
                event_mode_used,
                ..CsOptions::default()
            },
        )
    }
    .unwrap_or_else(|env| panic!("instantiation failed: {:?}", env.records()));
    let a = &PENDULUM3.functions;
    let c = f.c;
    // SAFETY (all calls): `c` is a live instance; arrays match the counts.
    unsafe {
        if stage >= 1 {
            assert_eq!(
                (a.fmi3EnterInitializationMode)(c, 0, 0.0, 0.0, 0, 0.0),
                fmi3OK
            );
        }
        if stage >= 2 {
            assert_eq!((a.fmi3ExitInitializationMode)(c), fmi3OK);
            if me {
                assert_eq!((a.fmi3EnterContinuousTimeMode)(c), fmi3OK);
            } else if event_mode_used {
                assert_eq!((a.fmi3EnterStepMode)(c), fmi3OK);
            }
        }
        if stage >= 3 {
            let force = vr3("F");
            for k in 0..3 {
                let t = k as f64 * 1e-3;
                (a.fmi3SetFloat64)(c, &force, 1, &1000.0, 1);
                if me {
                    (a.fmi3SetTime)(c, t + 1e-3);
                } else {
                    let (mut e, mut term, mut early, mut last) = (0, 0, 0, 0.0);
                    (a.fmi3DoStep)(c, t, 1e-3, 0, &mut e, &mut term, &mut early, &mut last);
                }
            }
        }
    }
    Session::new(f, me)
}

/// Whether the state before the edits, and the edited one, were accepted.
fn fmi3_case(
    me: bool,
    stage: u8,
    event_mode_used: bool,
    edits: usize,
    steps: usize,
    inp: &mut Input,
) -> (bool, bool) {
    let s = fmi3_instance(me, stage, event_mode_used);
    let a = &PENDULUM3.functions;
    let c = s.f.c;
    let good = s.snapshot().expect("a live instance can be serialized");
    let mut base: fmi3FMUState = ptr::null_mut();
    // SAFETY: `good` holds `good.len()` bytes; `base` is NULL, then live
    // where accepted.
    let base_accepted = unsafe {
        let r = (a.fmi3DeserializeFMUState)(c, good.as_ptr(), good.len(), &mut base);
        r == fmi3OK && (a.fmi3FreeFMUState)(c, &mut base) == fmi3OK
    };
    let blob = edited(&good, edits, inp);
    let mut st: fmi3FMUState = ptr::null_mut();
    // SAFETY: `blob` holds `blob.len()` bytes; `st` is NULL.
    let r = unsafe { (a.fmi3DeserializeFMUState)(c, blob.as_ptr(), blob.len(), &mut st) };
    match r {
        fmi3Error => {
            assert!(st.is_null());
            let mut expected = good.clone();
            expected[HEADER] = calls3::TERMINATED;
            reseal(&mut expected);
            assert!(
                s.snapshot() == Some(expected),
                "a refused state changed the instance beyond Terminated"
            );
        }
        fmi3OK => {
            // SAFETY: `st` was accepted: a live state of this instance.
            let set = unsafe { (a.fmi3SetFMUState)(c, st) };
            assert_eq!(set, fmi3OK, "an accepted FMU state could not be set");
            s.assert_finite_outputs("fmi3SetFMUState of an edited state");
            for k in 0..steps {
                fmi3_step(&s, &format!("step {k} after an edited state"));
            }
            // SAFETY: `st` is live.
            assert_eq!(unsafe { (a.fmi3FreeFMUState)(c, &mut st) }, fmi3OK);
        }
        other => panic!("fmi3DeserializeFMUState returned {other:?}"),
    }
    (base_accepted, r == fmi3OK)
}

fn fmi3_step(s: &Session, what: &str) {
    let Some(t) = s.time() else {
        return;
    };
    let a = &PENDULUM3.functions;
    let c = s.f.c;
    // SAFETY: live instance; arrays match the counts; outputs writable.
    unsafe {
        if !s.me {
            let (mut e, mut term, mut early, mut last) = (0, 0, 0, f64::NAN);
            let r = (a.fmi3DoStep)(c, t, 1e-3, 0, &mut e, &mut term, &mut early, &mut last);
            assert!(
                matches!(r, fmi3OK | fmi3Warning | fmi3Discard | fmi3Error),
                "{what}: {r:?}"
            );
            if r == fmi3OK {
                assert!(last.is_finite(), "{what}: lastSuccessfulTime {last}");
            }
            if r != fmi3Error {
                s.assert_finite_outputs(what);
            }
            return;
        }
        let stepped = euler_step(
            what,
            |x| (a.fmi3GetContinuousStates)(c, x.as_mut_ptr(), NX) == fmi3OK,
            |dx| {
                let r = (a.fmi3GetContinuousStateDerivatives)(c, dx.as_mut_ptr(), NX);
                assert!(r != fmi3Fatal, "{what}: {r:?}");
                r == fmi3OK
            },
            |x1| {
                (a.fmi3SetTime)(c, t + 1e-3) == fmi3OK
                    && (a.fmi3SetContinuousStates)(c, x1.as_ptr(), NX) == fmi3OK
            },
        );
        if stepped {
            s.assert_finite_outputs(what);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn size(kind: Kind) -> usize {
        match kind {
            Kind::Byte | Kind::Flag => 1,
            Kind::U32 | Kind::I32 => 4,
            Kind::F64 => 8,
        }
    }

    /// Every base state parses, its fields tile the payload exactly, and
    /// the time is where the layout says (after the four bytes).
    #[test]
    fn every_base_state_parses_by_the_layout() {
        for stage in 0..4 {
            for me in [false, true] {
                let f = instance(
                    if me {
                        fmi2ModelExchange
                    } else {
                        fmi2CoSimulation
                    },
                    false,
                    false,
                );
                deser::prepare(&f, stage);
                let s3 = fmi3_instance(me, stage, false);
                for blob in [f.snapshot().unwrap(), s3.snapshot().unwrap()] {
                    let fields = fields(&blob).expect("a valid state parses");
                    let mut at = HEADER;
                    for field in &fields {
                        assert_eq!(field.offset, at);
                        at += size(field.kind);
                    }
                    assert_eq!(at, blob.len() - CHECKSUM);
                    assert_eq!(
                        fields[4],
                        Field {
                            offset: HEADER + 4,
                            kind: Kind::F64
                        }
                    );
                }
            }
        }
    }
}
