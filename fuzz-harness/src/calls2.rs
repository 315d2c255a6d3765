//! `call_sequence2`: the input bytes as a sequence of FMI 2.0 calls with
//! arguments against one instance.
//!
//! Byte 0: bit 0 Model Exchange, bit 1 a NULL logger, bit 2 loggingOn.
//! Then each call is an opcode byte (`op % OPS`) followed by the argument
//! bytes it reads (a missing byte reads as 0). See [`Op`] for the calls.
//!
//! Invariants, checked after every call: no crash/UB/leak; a call returning
//! fmi2Error leaves the instance's serialized FMU state (where fmi2GetFMUstate
//! answers) and every live FMU state it holds byte-identical; a call returning
//! fmi2OK, fmi2Warning or fmi2Discard leaves x, v, theta, omega, phi finite
//! (where fmi2GetReal answers).

use std::ffi::{CStr, c_char};

use super::*;
use crate::input::{Input, cptr, huge, mptr};
use crate::states::{self, Slots};

/// The calls, in opcode order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Op {
    SetupExperiment,
    EnterInit,
    ExitInit,
    Terminate,
    Reset,
    SetReal,
    GetReal,
    SetInteger,
    GetInteger,
    SetBoolean,
    GetBoolean,
    SetString,
    GetString,
    /// fmi2DoStep from the instance's time or any, with any step size.
    DoStep,
    /// The FMU-state calls: a byte names the slot (`b % 3`), or (bit 7)
    /// NULL; see [`Slots`].
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    /// A slot's state into the blob, or the size/serialize calls misused.
    SerializeFMUstate,
    /// The blob, changed, into a slot (see [`Input::deserialize`]).
    DeSerializeFMUstate,
    DirectionalDerivative,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominals,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    Status,
    SetDebugLogging,
    CancelStep,
    NullInstance,
    /// SetReal F then DoStep(time, h): a well-formed step, to get deep.
    Step,
}

crate::input::opcodes!(Op, Step);

/// An array argument: `n` elements, or NULL with a count that may be huge
/// (only when every array of the call is NULL, so the FMU must not read).
struct Arrays {
    n: usize,
    null: [bool; 3],
}

fn arrays(inp: &mut Input, k: usize) -> Arrays {
    let n = (inp.u8() % 7) as usize;
    let p = inp.u8();
    let mut null = [false; 3];
    for (i, z) in null.iter_mut().enumerate().take(k) {
        *z = p & (1 << i) != 0;
    }
    let all_null = null[..k].iter().all(|&z| z);
    let n = if all_null && p & 0x80 != 0 {
        huge(p >> 4)
    } else {
        n
    };
    Arrays { n, null }
}

/// The interpreter's state: the instance, its live FMU states, the last
/// serialized blob.
pub struct Session {
    pub f: Fmu,
    states: Slots,
    blob: Vec<u8>,
}

impl Session {
    fn slot_bytes(&self) -> Vec<Option<Vec<u8>>> {
        // SAFETY: the slots hold NULL or live states of this instance.
        self.states.bytes(|st| unsafe { serialize(self.f.c, st) })
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        let c = self.f.c;
        self.states.free_all(|st| {
            // SAFETY: a live state of this instance.
            let r = unsafe { api::fmi2FreeFMUstate(c, st) };
            assert_eq!(r, fmi2OK);
        });
    }
}

const CATEGORIES: [&CStr; 9] = crate::input::categories(c"logFmi2Call");

/// Runs one call; returns its status (None for calls without one).
///
/// # Safety
/// None for the caller: every pointer passed is NULL or valid for its count.
fn one(s: &mut Session, op: Op, inp: &mut Input) -> Option<fmi2Status> {
    let c = s.f.c;
    // SAFETY (the whole match): each pointer passed is NULL or points to
    // as many valid elements as the count passed; FMU states are live.
    let st = unsafe {
        match op {
            Op::SetupExperiment => {
                let (tol_defined, tol, start, stop_defined, stop) = inp.experiment();
                api::fmi2SetupExperiment(
                    c,
                    tol_defined as i32,
                    tol,
                    start,
                    stop_defined as i32,
                    stop,
                )
            }
            Op::EnterInit => api::fmi2EnterInitializationMode(c),
            Op::ExitInit => api::fmi2ExitInitializationMode(c),
            Op::Terminate => api::fmi2Terminate(c),
            Op::Reset => api::fmi2Reset(c),
            Op::SetReal | Op::SetInteger | Op::SetBoolean | Op::SetString => {
                let a = arrays(inp, 2);
                let k = a.n.min(6);
                let vrs: Vec<u32> = (0..k).map(|_| inp.vr()).collect();
                match op {
                    Op::SetReal => {
                        let v: Vec<f64> = (0..k).map(|_| inp.real()).collect();
                        api::fmi2SetReal(c, cptr(&vrs, a.null[0]), a.n, cptr(&v, a.null[1]))
                    }
                    Op::SetInteger => {
                        let v: Vec<i32> = (0..k).map(|_| inp.int32()).collect();
                        api::fmi2SetInteger(c, cptr(&vrs, a.null[0]), a.n, cptr(&v, a.null[1]))
                    }
                    Op::SetBoolean => {
                        let v: Vec<i32> = (0..k).map(|_| inp.int32()).collect();
                        api::fmi2SetBoolean(c, cptr(&vrs, a.null[0]), a.n, cptr(&v, a.null[1]))
                    }
                    _ => {
                        let v: Vec<fmi2String> = (0..k).map(|_| inp.string()).collect();
                        api::fmi2SetString(c, cptr(&vrs, a.null[0]), a.n, cptr(&v, a.null[1]))
                    }
                }
            }
            Op::GetReal | Op::GetInteger | Op::GetBoolean | Op::GetString => {
                let a = arrays(inp, 2);
                let k = a.n.min(6);
                let vrs: Vec<u32> = (0..k).map(|_| inp.vr()).collect();
                let p = cptr(&vrs, a.null[0]);
                match op {
                    Op::GetReal => {
                        let mut v = vec![0.0f64; k];
                        let r = api::fmi2GetReal(c, p, a.n, mptr(&mut v, a.null[1]));
                        if r == fmi2OK && !a.null[1] {
                            // Every real the FMU hands out with OK is finite.
                            finite("fmi2GetReal", &v[..a.n.min(k)]);
                        }
                        r
                    }
                    Op::GetInteger => {
                        let mut v = vec![0i32; k];
                        api::fmi2GetInteger(c, p, a.n, mptr(&mut v, a.null[1]))
                    }
                    Op::GetBoolean => {
                        let mut v = vec![0i32; k];
                        api::fmi2GetBoolean(c, p, a.n, mptr(&mut v, a.null[1]))
                    }
                    _ => {
                        let mut v = vec![ptr::null::<c_char>(); k];
                        api::fmi2GetString(c, p, a.n, mptr(&mut v, a.null[1]))
                    }
                }
            }
            Op::DoStep => {
                let b = inp.u8();
                let t = if b & 3 != 0 {
                    s.f.time().unwrap_or(0.0)
                } else {
                    inp.real()
                };
                let h = inp.real();
                api::fmi2DoStep(c, t, h, (b >> 2 & 1) as i32)
            }
            Op::Step => {
                let force = vr("F");
                let fv = inp.real();
                let r = api::fmi2SetReal(c, &force, 1, &fv);
                if r == fmi2Error {
                    return Some(r);
                }
                // Two calls: the step is checked on its own.
                if r != fmi2Error {
                    s.f.assert_finite_outputs("Step: fmi2SetReal F");
                }
                let t = s.f.time().unwrap_or(0.0);
                let h = [1e-3, 1e-2, 0.1, 0.5][inp.u8() as usize % 4];
                let before = s.f.snapshot();
                let r = api::fmi2DoStep(c, t, h, fmi2False);
                if r == fmi2Error {
                    assert_eq!(
                        before,
                        s.f.snapshot(),
                        "Step: fmi2DoStep refused and changed the instance"
                    );
                } else {
                    s.f.assert_finite_outputs(&format!("Step: fmi2DoStep ({r:?})"));
                }
                return None;
            }
            Op::GetFMUstate => api::fmi2GetFMUstate(c, s.states.out(inp.u8())),
            Op::SetFMUstate => api::fmi2SetFMUstate(c, s.states.get(inp.u8())),
            Op::FreeFMUstate => api::fmi2FreeFMUstate(c, s.states.out(inp.u8())),
            Op::SerializeFMUstate => {
                let b = inp.u8();
                let stp = s.states.at(b);
                match (b >> 2) % 4 {
                    0 => api::fmi2SerializedFMUstateSize(c, stp, ptr::null_mut()),
                    1 => {
                        let mut buf = [0u8; 16];
                        api::fmi2SerializeFMUstate(c, stp, buf.as_mut_ptr().cast(), buf.len())
                    }
                    2 => api::fmi2SerializeFMUstate(c, stp, ptr::null_mut(), inp.u32() as usize),
                    _ => states::serialize_into(
                        &mut s.blob,
                        fmi2OK,
                        |size| api::fmi2SerializedFMUstateSize(c, stp, size),
                        |buf| {
                            api::fmi2SerializeFMUstate(c, stp, buf.as_mut_ptr().cast(), buf.len())
                        },
                    ),
                }
            }
            Op::DeSerializeFMUstate => {
                let b = inp.u8();
                let out = s.states.out(b);
                inp.deserialize(b, &s.blob, false, |data, size| {
                    api::fmi2DeSerializeFMUstate(c, data.cast(), size, out)
                })
            }
            Op::DirectionalDerivative => {
                let nu = (inp.u8() % 6) as usize;
                let nk = (inp.u8() % 7) as usize;
                let nulls = inp.u8();
                let unk: Vec<u32> = (0..nu).map(|_| inp.vr()).collect();
                let kn: Vec<u32> = (0..nk).map(|_| inp.vr()).collect();
                let dvk: Vec<f64> = (0..nk).map(|_| inp.real()).collect();
                let mut dvu = vec![f64::NAN; nu];
                let r = api::fmi2GetDirectionalDerivative(
                    c,
                    cptr(&unk, nulls & 1 != 0),
                    nu,
                    cptr(&kn, nulls & 2 != 0),
                    nk,
                    cptr(&dvk, nulls & 4 != 0),
                    mptr(&mut dvu, nulls & 8 != 0),
                );
                // A finite seed gives finite sensitivities with OK.
                if r == fmi2OK && dvk.iter().all(|v| v.is_finite()) {
                    finite("fmi2GetDirectionalDerivative", &dvu);
                }
                r
            }
            Op::EnterEventMode => api::fmi2EnterEventMode(c),
            Op::NewDiscreteStates => {
                if inp.u8() & 1 != 0 {
                    api::fmi2NewDiscreteStates(c, ptr::null_mut())
                } else {
                    let mut info = std::mem::zeroed::<fmi2EventInfo>();
                    api::fmi2NewDiscreteStates(c, &mut info)
                }
            }
            Op::EnterContinuousTimeMode => api::fmi2EnterContinuousTimeMode(c),
            Op::CompletedIntegratorStep => {
                let b = inp.u8();
                let (mut e, mut t) = (0, 0);
                api::fmi2CompletedIntegratorStep(
                    c,
                    (b & 1) as i32,
                    if b & 2 != 0 { ptr::null_mut() } else { &mut e },
                    if b & 4 != 0 { ptr::null_mut() } else { &mut t },
                )
            }
            Op::SetTime => api::fmi2SetTime(c, inp.time_near(|| s.f.time())),
            Op::SetContinuousStates
            | Op::GetDerivatives
            | Op::GetEventIndicators
            | Op::GetContinuousStates
            | Op::GetNominals => {
                let a = arrays(inp, 1);
                let k = a.n.min(6);
                let mut v: Vec<f64> = (0..k).map(|_| inp.real()).collect();
                let p = mptr(&mut v, a.null[0]);
                let r = match op {
                    Op::SetContinuousStates => api::fmi2SetContinuousStates(c, p, a.n),
                    Op::GetDerivatives => api::fmi2GetDerivatives(c, p, a.n),
                    Op::GetEventIndicators => api::fmi2GetEventIndicators(c, p, a.n),
                    Op::GetContinuousStates => api::fmi2GetContinuousStates(c, p, a.n),
                    _ => api::fmi2GetNominalsOfContinuousStates(c, p, a.n),
                };
                if r == fmi2OK && op != Op::SetContinuousStates && !a.null[0] {
                    finite(&format!("{op:?}"), &v[..a.n.min(k)]);
                }
                r
            }
            Op::SetRealInputDerivatives | Op::GetRealOutputDerivatives => {
                let a = arrays(inp, 3);
                let k = a.n.min(6);
                let vrs: Vec<u32> = (0..k).map(|_| inp.vr()).collect();
                let ord: Vec<i32> = (0..k).map(|_| inp.int32()).collect();
                let mut v: Vec<f64> = (0..k).map(|_| inp.real()).collect();
                if op == Op::SetRealInputDerivatives {
                    api::fmi2SetRealInputDerivatives(
                        c,
                        cptr(&vrs, a.null[0]),
                        a.n,
                        cptr(&ord, a.null[1]),
                        cptr(&v, a.null[2]),
                    )
                } else {
                    let r = api::fmi2GetRealOutputDerivatives(
                        c,
                        cptr(&vrs, a.null[0]),
                        a.n,
                        cptr(&ord, a.null[1]),
                        mptr(&mut v, a.null[2]),
                    );
                    if r == fmi2OK && !a.null[2] {
                        finite("fmi2GetRealOutputDerivatives", &v[..a.n.min(k)]);
                    }
                    r
                }
            }
            Op::Status => {
                let b = inp.u8();
                let kind = match b >> 4 {
                    0..=11 => (b >> 4) as i32 % 5,
                    12 => -1,
                    13 => i32::MAX,
                    _ => inp.u32() as i32,
                };
                let null = b & 8 != 0;
                match b % 5 {
                    0 => {
                        let mut v = fmi2OK;
                        api::fmi2GetStatus(c, kind, if null { ptr::null_mut() } else { &mut v })
                    }
                    1 => {
                        let mut v = 0.0;
                        api::fmi2GetRealStatus(c, kind, if null { ptr::null_mut() } else { &mut v })
                    }
                    2 => {
                        let mut v = 0;
                        api::fmi2GetIntegerStatus(
                            c,
                            kind,
                            if null { ptr::null_mut() } else { &mut v },
                        )
                    }
                    3 => {
                        let mut v = 0;
                        api::fmi2GetBooleanStatus(
                            c,
                            kind,
                            if null { ptr::null_mut() } else { &mut v },
                        )
                    }
                    _ => {
                        let mut v = ptr::null();
                        api::fmi2GetStringStatus(
                            c,
                            kind,
                            if null { ptr::null_mut() } else { &mut v },
                        )
                    }
                }
            }
            Op::SetDebugLogging => {
                let on = inp.int32();
                let a = arrays(inp, 1);
                let k = a.n.min(6);
                let cats: Vec<fmi2String> = (0..k).map(|_| inp.category(&CATEGORIES)).collect();
                api::fmi2SetDebugLogging(c, on, a.n, cptr(&cats, a.null[0]))
            }
            Op::CancelStep => api::fmi2CancelStep(c),
            Op::NullInstance => {
                let n = ptr::null_mut();
                let r = match inp.u8() % 6 {
                    0 => api::fmi2DoStep(n, 0.0, 1e-3, fmi2False),
                    1 => api::fmi2Reset(n),
                    2 => {
                        let mut st = ptr::null_mut();
                        api::fmi2GetFMUstate(n, &mut st)
                    }
                    3 => {
                        let mut x = 0.0;
                        let r = 0u32;
                        api::fmi2GetReal(n, &r, 1, &mut x)
                    }
                    4 => {
                        api::fmi2FreeInstance(n);
                        assert!(!api::fmi2GetVersion().is_null());
                        assert!(!api::fmi2GetTypesPlatform().is_null());
                        fmi2Error
                    }
                    _ => api::fmi2SetupExperiment(n, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                };
                assert_eq!(r, fmi2Error, "a call on a NULL instance was not refused");
                return None;
            }
        }
    };
    Some(st)
}

/// Asserts that the values a call answered with fmi2OK are finite.
fn finite(what: &str, values: &[f64]) {
    assert!(
        values.iter().all(|v| v.is_finite()),
        "{what} answered fmi2OK with {values:?}"
    );
}

/// One fuzz input; says which calls were accepted and which refused.
pub fn run(data: &[u8]) -> Outcome {
    let mut outcome = Outcome::default();
    let Some((&flags, rest)) = data.split_first() else {
        return outcome;
    };
    let interface = interface(flags);
    let mut s = Session {
        f: instance(interface, flags & 2 == 0, flags & 4 != 0),
        states: Slots::default(),
        blob: Vec::new(),
    };
    let mut inp = Input::new(rest, n_vars());
    let mut n = 0;
    while !inp.done() && n < 256 {
        n += 1;
        let op = Op::from_byte(inp.u8());
        let before = s.f.snapshot();
        let slots_before = s.slot_bytes();
        let status = one(&mut s, op, &mut inp);
        s.f.assert_log_well_formed(&format!("call {n} {op:?}"));
        let Some(status) = status else {
            continue;
        };
        outcome.record(format!("{op:?}"), status != fmi2Error);
        match status {
            fmi2Error => {
                let after = s.f.snapshot();
                assert_eq!(
                    before, after,
                    "call {n} {op:?} returned fmi2Error and changed the instance"
                );
                assert_eq!(
                    slots_before,
                    s.slot_bytes(),
                    "call {n} {op:?} returned fmi2Error and changed an FMU state"
                );
            }
            fmi2OK | fmi2Warning | fmi2Discard => {
                s.f.assert_finite_outputs(&format!("call {n} {op:?} ({status:?})"))
            }
            // Nothing in one instance can damage another (never fmi2Fatal),
            // and no step runs asynchronously (never fmi2Pending).
            fmi2Fatal | fmi2Pending => panic!("call {n} {op:?} returned {status:?}"),
        }
    }
    outcome
}
