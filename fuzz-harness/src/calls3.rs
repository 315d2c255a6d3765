//! `call_sequence3`: the input bytes as a sequence of FMI 3.0 calls with
//! arguments against one instance, through the function table an importer
//! holds (`Fmi3Functions`, filled from `inverted_pendulum::fmi3_api`).
//!
//! Byte 0: bit 0 Model Exchange, else Co-Simulation with bit 1
//! eventModeUsed, bit 2 earlyReturnAllowed, bit 3 the intermediate-update
//! callback (it only records: it sets nothing and never asks to return
//! early), bit 5 requiredIntermediateVariables = {x, theta} (the FMU may
//! refuse the instantiation: then the input ends); bit 4 loggingOn (both
//! interfaces). Then each call is an opcode byte (`op % OPS`) followed by
//! the argument bytes it reads (a missing byte reads as 0). See [`Op`].
//!
//! Invariants, checked after every call: no crash/UB/leak; no log message
//! with a NULL category or message; no panic in a callback. A call
//! returning fmi3Error leaves the instance's serialized FMU state (where
//! fmi3GetFMUState answers) byte-identical except the machine state, which
//! FMI 3.0.2 (2.3.1) moves to Terminated (the runtime's error state after a
//! caught panic stays, and there no state can be taken), and leaves every
//! live FMU state the harness holds byte-identical. A call returning
//! fmi3OK, fmi3Warning or fmi3Discard leaves x, v, theta, omega, phi finite
//! (where fmi3GetFloat64 answers).

use std::ffi::{CStr, c_char};
use std::ptr;
use std::sync::LazyLock;

use fmi3Status::*;
use fmu_test_support::fmi3_functions;
pub use fmu_test_support::harness::blob::{HEADER, reseal};
pub use fmu_test_support::harness::fmi3::*;
use inverted_pendulum::fmu::InvertedPendulum;

use crate::input::{Input, cptr, huge, mptr, opt};
use crate::states::{self, Slots};
use crate::{OUTPUTS, Outcome};

/// `InvertedPendulum.fmu` as FMI 3.0, loaded as tests/common3 loads it.
pub static PENDULUM3: LazyLock<LoadedFmu3> = LazyLock::new(|| {
    LoadedFmu3::of::<InvertedPendulum>(fmi3_functions!(inverted_pendulum::fmi3_api))
});

fn api() -> &'static Fmi3Functions {
    &PENDULUM3.functions
}

pub fn vr3(name: &str) -> u32 {
    PENDULUM3.vr(name)
}

/// One past the largest value reference.
pub fn n_vars3() -> u32 {
    static N: LazyLock<u32> = LazyLock::new(|| {
        PENDULUM3
            .description
            .variables
            .iter()
            .map(|v| v.value_reference)
            .max()
            .unwrap_or(0)
            + 1
    });
    *N
}

/// The code of Terminated in the FMU-state format (runtime/src/fmi3/states.rs).
pub const TERMINATED: u8 = 7;

/// The calls, in opcode order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Op {
    EnterInit,
    ExitInit,
    EnterEventMode,
    UpdateDiscreteStates,
    EnterContinuousTimeMode,
    EnterStepMode,
    Terminate,
    Reset,
    SetFloat64,
    GetFloat64,
    SetInt32,
    GetInt32,
    SetInt64,
    GetInt64,
    SetBoolean,
    GetBoolean,
    SetString,
    GetString,
    /// Float32, UInt8, UInt64, Binary getters and setters.
    OtherTypes,
    DoStep,
    GetFMUState,
    SetFMUState,
    FreeFMUState,
    SerializeFMUState,
    DeserializeFMUState,
    DirectionalDerivative,
    AdjointDerivative,
    SetTime,
    CompletedIntegratorStep,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominals,
    GetNumbers,
    GetOutputDerivatives,
    /// Clocks, Configuration Mode, dependencies, Scheduled Execution.
    NotOffered,
    SetDebugLogging,
    NullInstance,
    /// A well-formed step, to get deep: CS SetFloat64 F + DoStep(time, h);
    /// ME SetFloat64 F, explicit Euler through the ME calls.
    Step,
}

crate::input::opcodes!(Op, Step);

/// `fmi3Get<T>` and `fmi3Set<T>`.
type Get<T> = unsafe extern "C" fn(fmi3Instance, *const u32, usize, *mut T, usize) -> fmi3Status;
type Set<T> = unsafe extern "C" fn(fmi3Instance, *const u32, usize, *const T, usize) -> fmi3Status;

/// The arguments of a Get/Set call: value references and values, each
/// NULL or valid for its count; nValues may differ from nValueReferences.
struct Counts {
    nvr: usize,
    nval: usize,
    vrs: Vec<u32>,
    null_vr: bool,
    null_val: bool,
}

impl Counts {
    fn read(inp: &mut Input) -> Counts {
        let p = inp.u8();
        let mut nvr = (inp.u8() % 7) as usize;
        let mut nval = if p & 0x40 != 0 {
            (inp.u8() % 13) as usize
        } else {
            nvr
        };
        let (null_vr, null_val) = (p & 1 != 0, p & 2 != 0);
        let vrs = (0..nvr).map(|_| inp.vr()).collect();
        if p & 0x80 != 0 {
            if null_vr {
                nvr = huge(p >> 2);
            }
            if null_val {
                nval = huge(p >> 4);
            }
        }
        Counts {
            nvr,
            nval,
            vrs,
            null_vr,
            null_val,
        }
    }
    /// Calls the getter `f` with a values buffer of `zero`s.
    ///
    /// # Safety
    /// `c` is NULL or a live instance.
    unsafe fn get<T: Clone>(&self, c: fmi3Instance, f: Get<T>, zero: T) -> fmi3Status {
        let mut v = vec![zero; self.len()];
        // SAFETY: each array is NULL or valid for the count passed with it.
        unsafe {
            f(
                c,
                self.vrp(),
                self.nvr,
                mptr(&mut v, self.null_val),
                self.nval,
            )
        }
    }
    /// Calls the setter `f` with `v` (`self.len()` values).
    ///
    /// # Safety
    /// `c` is NULL or a live instance.
    unsafe fn set<T>(&self, c: fmi3Instance, f: Set<T>, v: &[T]) -> fmi3Status {
        debug_assert_eq!(v.len(), self.len());
        // SAFETY: each array is NULL or valid for the count passed with it.
        unsafe { f(c, self.vrp(), self.nvr, cptr(v, self.null_val), self.nval) }
    }
    /// Buffer length of the values array.
    fn len(&self) -> usize {
        if self.null_val { 0 } else { self.nval }
    }
    fn vrp(&self) -> *const u32 {
        cptr(&self.vrs, self.null_vr)
    }
}

/// The interpreter's state: the instance, its live FMU states, the last
/// serialized blob.
pub struct Session {
    pub f: Fmu3,
    pub me: bool,
    states: Slots,
    blob: Vec<u8>,
}

/// fmi3SerializedFMUStateSize + fmi3SerializeFMUState of a live state.
///
/// # Safety
/// `c` is a live instance and `st` a live FMU state of this FMU.
pub unsafe fn serialize3(c: fmi3Instance, st: fmi3FMUState) -> Option<Vec<u8>> {
    states::serialize_with(
        // SAFETY: the caller's contract; `size` is writable.
        |size| unsafe { (api().fmi3SerializedFMUStateSize)(c, st, size) } == fmi3OK,
        // SAFETY: as above; `bytes` holds as many bytes as passed.
        |bytes| unsafe {
            (api().fmi3SerializeFMUState)(c, st, bytes.as_mut_ptr(), bytes.len()) == fmi3OK
        },
        "fmi3SerializeFMUState",
    )
}

impl Session {
    /// A session of `f` (a Model Exchange instance when `me`) with no FMU
    /// states held.
    pub fn new(f: Fmu3, me: bool) -> Self {
        Self {
            f,
            me,
            states: Slots::default(),
            blob: Vec::new(),
        }
    }

    /// The current state serialized, or None where fmi3GetFMUState or the
    /// serialization is refused (only in the runtime's error state, which
    /// a refusal does not leave, so taking it changes nothing).
    pub fn snapshot(&self) -> Option<Vec<u8>> {
        states::snapshot_with(
            // SAFETY: `st` is NULL: a new FMU state.
            |st| unsafe { (api().fmi3GetFMUState)(self.f.c, st) } == fmi3OK,
            // SAFETY: `st` is the live state just made by this instance.
            |st| unsafe { serialize3(self.f.c, st) },
            // SAFETY: `st` is a live state of this instance.
            |st| unsafe { (api().fmi3FreeFMUState)(self.f.c, st) } == fmi3OK,
            "fmi3GetFMUState",
        )
    }

    fn slot_bytes(&self) -> Vec<Option<Vec<u8>>> {
        // SAFETY: the slots hold NULL or live states of this instance.
        self.states.bytes(|st| unsafe { serialize3(self.f.c, st) })
    }

    pub fn time(&self) -> Option<f64> {
        let r = vr3("time");
        let mut t = f64::NAN;
        // SAFETY: one element each.
        let s = unsafe { (api().fmi3GetFloat64)(self.f.c, &r, 1, &mut t, 1) };
        (s == fmi3OK).then_some(t)
    }

    /// Asserts x, v, theta, omega and phi are finite wherever
    /// fmi3GetFloat64 answers fmi3OK or fmi3Warning.
    pub fn assert_finite_outputs(&self, what: &str) {
        let vrs = OUTPUTS.map(vr3);
        let mut v = [f64::NAN; 5];
        // SAFETY: both arrays hold 5 elements.
        let s = unsafe { (api().fmi3GetFloat64)(self.f.c, vrs.as_ptr(), 5, v.as_mut_ptr(), 5) };
        states::assert_finite(
            what,
            "fmi3GetFloat64",
            s == fmi3OK || s == fmi3Warning,
            s,
            v,
        );
    }

    /// No NULL category or message since the last check (the recording
    /// logger read both to their NUL, so ASan sees a bad one); no panic in
    /// a callback; the recorded intermediate updates are dropped.
    fn assert_callbacks_sound(&self, what: &str) {
        for r in self.f.env.take() {
            assert!(
                r.category != "<NULL>",
                "after {what}: a NULL category: {r:?}"
            );
            assert!(r.message != "<NULL>", "after {what}: a NULL message: {r:?}");
        }
        for u in self.f.env.take_updates() {
            assert!(
                u.args.time.is_finite(),
                "after {what}: update at {:?}",
                u.args
            );
        }
        assert!(
            !self
                .f
                .env
                .panicked
                .load(std::sync::atomic::Ordering::SeqCst),
            "after {what}: a callback panicked"
        );
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        let c = self.f.c;
        // In the runtime's error state the free may be refused; the
        // instance's drop frees what it still owns.
        self.states.free_all(|st| {
            // SAFETY: a live state of this instance.
            let _ = unsafe { (api().fmi3FreeFMUState)(c, st) };
        });
    }
}

const CATEGORIES: [&CStr; 9] = crate::input::categories(c"logCalls");

/// Reads each string the FMU returned (valid until the next call).
///
/// # Safety
/// Each element is NULL or a NUL-terminated string.
unsafe fn touch_strings(v: &[fmi3String]) {
    for &p in v {
        if !p.is_null() {
            // SAFETY: the caller's contract.
            std::hint::black_box(unsafe { CStr::from_ptr(p) }.to_bytes().len());
        }
    }
}

/// Asserts that the values a call answered with fmi3OK are finite.
fn finite(what: &str, values: &[f64]) {
    assert!(
        values.iter().all(|v| v.is_finite()),
        "{what} answered fmi3OK with {values:?}"
    );
}

/// Runs one call; returns its status (None for calls checked on their own).
fn one(s: &mut Session, op: Op, inp: &mut Input) -> Option<fmi3Status> {
    let a = api();
    let c = s.f.c;
    // SAFETY (the whole match): every array passed is NULL or holds the
    // count passed with it, every FMU state is NULL or a live one of `c`.
    let st = unsafe {
        match op {
            Op::EnterInit => {
                let (tol_defined, tol, start, stop_defined, stop) = inp.experiment();
                let (td, sd) = (tol_defined as u8, stop_defined as u8);
                (a.fmi3EnterInitializationMode)(c, td, tol, start, sd, stop)
            }
            Op::ExitInit => (a.fmi3ExitInitializationMode)(c),
            Op::EnterEventMode => (a.fmi3EnterEventMode)(c),
            Op::UpdateDiscreteStates => {
                let n = inp.u8();
                let mut b = [0x55u8; 5];
                let mut t = f64::NAN;
                let [b0, b1, b2, b3, b4] = &mut b;
                (a.fmi3UpdateDiscreteStates)(
                    c,
                    opt(b0, n & 1 != 0),
                    opt(b1, n & 2 != 0),
                    opt(b2, n & 4 != 0),
                    opt(b3, n & 8 != 0),
                    opt(b4, n & 16 != 0),
                    opt(&mut t, n & 32 != 0),
                )
            }
            Op::EnterContinuousTimeMode => (a.fmi3EnterContinuousTimeMode)(c),
            Op::EnterStepMode => (a.fmi3EnterStepMode)(c),
            Op::Terminate => (a.fmi3Terminate)(c),
            Op::Reset => (a.fmi3Reset)(c),
            Op::SetFloat64 | Op::SetInt32 | Op::SetInt64 | Op::SetBoolean | Op::SetString => {
                let k = Counts::read(inp);
                let n = k.len();
                match op {
                    Op::SetFloat64 => {
                        let v: Vec<f64> = (0..n).map(|_| inp.real()).collect();
                        k.set(c, a.fmi3SetFloat64, &v)
                    }
                    Op::SetInt32 => {
                        let v: Vec<i32> = (0..n).map(|_| inp.int64() as i32).collect();
                        k.set(c, a.fmi3SetInt32, &v)
                    }
                    Op::SetInt64 => {
                        let v: Vec<i64> = (0..n).map(|_| inp.int64()).collect();
                        k.set(c, a.fmi3SetInt64, &v)
                    }
                    Op::SetBoolean => {
                        let v: Vec<u8> = (0..n).map(|_| inp.u8() % 4).collect();
                        k.set(c, a.fmi3SetBoolean, &v)
                    }
                    _ => {
                        let v: Vec<fmi3String> = (0..n).map(|_| inp.string()).collect();
                        k.set(c, a.fmi3SetString, &v)
                    }
                }
            }
            Op::GetFloat64 | Op::GetInt32 | Op::GetInt64 | Op::GetBoolean | Op::GetString => {
                let k = Counts::read(inp);
                let n = k.len();
                match op {
                    Op::GetFloat64 => {
                        let mut v = vec![f64::NAN; n];
                        let r =
                            (a.fmi3GetFloat64)(c, k.vrp(), k.nvr, mptr(&mut v, k.null_val), k.nval);
                        if r == fmi3OK && !k.null_val {
                            finite("fmi3GetFloat64", &v[..k.nval.min(n)]);
                        }
                        r
                    }
                    Op::GetInt32 => k.get(c, a.fmi3GetInt32, 0i32),
                    Op::GetInt64 => k.get(c, a.fmi3GetInt64, 0i64),
                    Op::GetBoolean => {
                        let mut v = vec![0x55u8; n];
                        let r =
                            (a.fmi3GetBoolean)(c, k.vrp(), k.nvr, mptr(&mut v, k.null_val), k.nval);
                        if r == fmi3OK {
                            assert!(v.iter().all(|&b| b <= 1), "fmi3GetBoolean gave {v:?}");
                        }
                        r
                    }
                    _ => {
                        let mut v = vec![ptr::null::<c_char>(); n];
                        let r =
                            (a.fmi3GetString)(c, k.vrp(), k.nvr, mptr(&mut v, k.null_val), k.nval);
                        if r == fmi3OK {
                            touch_strings(&v);
                        }
                        r
                    }
                }
            }
            Op::OtherTypes => {
                let which = inp.u8();
                let k = Counts::read(inp);
                let n = k.len();
                match which % 8 {
                    0 => k.get(c, a.fmi3GetFloat32, 0f32),
                    1 => {
                        let v: Vec<f32> = (0..n).map(|_| inp.real() as f32).collect();
                        k.set(c, a.fmi3SetFloat32, &v)
                    }
                    2 => k.get(c, a.fmi3GetUInt8, 0u8),
                    3 => {
                        let v: Vec<u64> = (0..n).map(|_| inp.int64() as u64).collect();
                        k.set(c, a.fmi3SetUInt64, &v)
                    }
                    4 => k.get(c, a.fmi3GetInt16, 0i16),
                    5 => k.get(c, a.fmi3GetUInt32, 0u32),
                    6 => {
                        let mut sizes = vec![0usize; n];
                        let mut v = vec![ptr::null::<u8>(); n];
                        let r = (a.fmi3GetBinary)(
                            c,
                            k.vrp(),
                            k.nvr,
                            mptr(&mut sizes, k.null_val),
                            mptr(&mut v, k.null_val),
                            k.nval,
                        );
                        if r == fmi3OK {
                            for (&p, &len) in v.iter().zip(&sizes) {
                                if !p.is_null() {
                                    std::hint::black_box(std::slice::from_raw_parts(p, len));
                                }
                            }
                        }
                        r
                    }
                    _ => {
                        let data = [1u8, 2, 3];
                        let sizes: Vec<usize> = (0..n).map(|_| inp.u8() as usize % 4).collect();
                        let v: Vec<*const u8> = (0..n).map(|_| data.as_ptr()).collect();
                        (a.fmi3SetBinary)(
                            c,
                            k.vrp(),
                            k.nvr,
                            cptr(&sizes, k.null_val),
                            cptr(&v, k.null_val),
                            k.nval,
                        )
                    }
                }
            }
            Op::DoStep => {
                let b = inp.u8();
                let t = if b & 3 != 0 {
                    s.time().unwrap_or(0.0)
                } else {
                    inp.real()
                };
                let h = inp.real();
                let nulls = inp.u8();
                let (mut e, mut term, mut early) = (0x55u8, 0x55u8, 0x55u8);
                let mut last = f64::NAN;
                (a.fmi3DoStep)(
                    c,
                    t,
                    h,
                    (b >> 2) & 1,
                    opt(&mut e, nulls & 1 != 0),
                    opt(&mut term, nulls & 2 != 0),
                    opt(&mut early, nulls & 4 != 0),
                    opt(&mut last, nulls & 8 != 0),
                )
            }
            Op::Step => {
                step(s, inp);
                return None;
            }
            Op::GetFMUState => (a.fmi3GetFMUState)(c, s.states.out(inp.u8())),
            Op::SetFMUState => (a.fmi3SetFMUState)(c, s.states.get(inp.u8())),
            Op::FreeFMUState => (a.fmi3FreeFMUState)(c, s.states.out(inp.u8())),
            Op::SerializeFMUState => {
                let b = inp.u8();
                let stp = s.states.at(b);
                match (b >> 2) % 4 {
                    0 => (a.fmi3SerializedFMUStateSize)(c, stp, ptr::null_mut()),
                    1 => {
                        let mut buf = [0u8; 16];
                        (a.fmi3SerializeFMUState)(c, stp, buf.as_mut_ptr(), buf.len())
                    }
                    2 => (a.fmi3SerializeFMUState)(c, stp, ptr::null_mut(), inp.u32() as usize),
                    _ => states::serialize_into(
                        &mut s.blob,
                        fmi3OK,
                        |size| (a.fmi3SerializedFMUStateSize)(c, stp, size),
                        |buf| (a.fmi3SerializeFMUState)(c, stp, buf.as_mut_ptr(), buf.len()),
                    ),
                }
            }
            Op::DeserializeFMUState => {
                let b = inp.u8();
                let out = s.states.out(b);
                inp.deserialize(b, &s.blob, true, |data, size| {
                    (a.fmi3DeserializeFMUState)(c, data, size, out)
                })
            }
            Op::DirectionalDerivative | Op::AdjointDerivative => {
                let nu = (inp.u8() % 6) as usize;
                let nk = (inp.u8() % 7) as usize;
                let nulls = inp.u8();
                let mismatch = inp.u8();
                let unk: Vec<u32> = (0..nu).map(|_| inp.vr()).collect();
                let kn: Vec<u32> = (0..nk).map(|_| inp.vr()).collect();
                // Directional: the seed has nKnowns elements, the
                // sensitivity nUnknowns; adjoint the other way round.
                let (ns, nv) = if op == Op::DirectionalDerivative {
                    (nk, nu)
                } else {
                    (nu, nk)
                };
                let ns = if mismatch & 1 != 0 {
                    (mismatch as usize >> 1) % 7
                } else {
                    ns
                };
                let nv = if mismatch & 0x10 != 0 {
                    (mismatch as usize >> 5) % 7
                } else {
                    nv
                };
                let seed: Vec<f64> = (0..ns).map(|_| inp.real()).collect();
                let mut out = vec![0.0; nv];
                let f = if op == Op::DirectionalDerivative {
                    a.fmi3GetDirectionalDerivative
                } else {
                    a.fmi3GetAdjointDerivative
                };
                let r = f(
                    c,
                    cptr(&unk, nulls & 1 != 0),
                    nu,
                    cptr(&kn, nulls & 2 != 0),
                    nk,
                    cptr(&seed, nulls & 4 != 0),
                    ns,
                    mptr(&mut out, nulls & 8 != 0),
                    nv,
                );
                // A finite seed gives finite sensitivities with OK.
                if r == fmi3OK && seed.iter().all(|v| v.is_finite()) {
                    finite(&format!("{op:?}"), &out);
                }
                r
            }
            Op::SetTime => (a.fmi3SetTime)(c, inp.time_near(|| s.time())),
            Op::CompletedIntegratorStep => {
                let b = inp.u8();
                let (mut e, mut t) = (0x55u8, 0x55u8);
                (a.fmi3CompletedIntegratorStep)(
                    c,
                    b & 1,
                    opt(&mut e, b & 2 != 0),
                    opt(&mut t, b & 4 != 0),
                )
            }
            Op::SetContinuousStates
            | Op::GetDerivatives
            | Op::GetEventIndicators
            | Op::GetContinuousStates
            | Op::GetNominals => {
                let p = inp.u8();
                let null = p & 1 != 0;
                let k = (inp.u8() % 7) as usize;
                let mut v: Vec<f64> = (0..k).map(|_| inp.real()).collect();
                let n = if null && p & 0x80 != 0 {
                    huge(p >> 2)
                } else {
                    k
                };
                let vp = mptr(&mut v, null);
                let r = match op {
                    Op::SetContinuousStates => (a.fmi3SetContinuousStates)(c, vp, n),
                    Op::GetDerivatives => (a.fmi3GetContinuousStateDerivatives)(c, vp, n),
                    Op::GetEventIndicators => (a.fmi3GetEventIndicators)(c, vp, n),
                    Op::GetContinuousStates => (a.fmi3GetContinuousStates)(c, vp, n),
                    _ => (a.fmi3GetNominalsOfContinuousStates)(c, vp, n),
                };
                if r == fmi3OK && op != Op::SetContinuousStates && !null {
                    finite(&format!("{op:?}"), &v);
                }
                r
            }
            Op::GetNumbers => {
                let b = inp.u8();
                let mut n = usize::MAX;
                let np = opt(&mut n, b & 2 != 0);
                if b & 1 != 0 {
                    (a.fmi3GetNumberOfEventIndicators)(c, np)
                } else {
                    (a.fmi3GetNumberOfContinuousStates)(c, np)
                }
            }
            Op::GetOutputDerivatives => {
                let k = Counts::read(inp);
                let orders: Vec<i32> = (0..k.vrs.len()).map(|_| inp.int64() as i32).collect();
                let null_ord = inp.u8() & 1 != 0;
                let mut v = vec![f64::NAN; k.len()];
                let r = (a.fmi3GetOutputDerivatives)(
                    c,
                    k.vrp(),
                    if k.null_vr || !null_ord {
                        k.nvr
                    } else {
                        k.vrs.len()
                    },
                    cptr(&orders, null_ord || k.null_vr),
                    mptr(&mut v, k.null_val),
                    k.nval,
                );
                if r == fmi3OK && !k.null_val {
                    finite("fmi3GetOutputDerivatives", &v[..k.nval.min(v.len())]);
                }
                r
            }
            Op::NotOffered => not_offered(c, inp),
            Op::SetDebugLogging => {
                let on = inp.u8() % 3;
                let p = inp.u8();
                let null = p & 1 != 0;
                let k = (inp.u8() % 7) as usize;
                let cats: Vec<fmi3String> = (0..k).map(|_| inp.category(&CATEGORIES)).collect();
                let n = if null && p & 0x80 != 0 {
                    huge(p >> 2)
                } else {
                    k
                };
                (a.fmi3SetDebugLogging)(c, on, n, cptr(&cats, null))
            }
            Op::NullInstance => {
                null_instance(inp);
                return None;
            }
        }
    };
    Some(st)
}

/// The functions of what this FMU does not offer: clocks, Configuration
/// Mode, per-element dependencies, model partitions.
///
/// # Safety
/// `c` is a live instance.
unsafe fn not_offered(c: fmi3Instance, inp: &mut Input) -> fmi3Status {
    let a = api();
    let vr = inp.vr();
    let vrs = [vr];
    let b = inp.u8();
    let n = (b >> 4) as usize % 2;
    // SAFETY: every array holds one element, the counts are 0 or 1.
    unsafe {
        match b % 12 {
            0 => {
                let r = (a.fmi3EnterConfigurationMode)(c);
                assert_eq!(
                    r, fmi3Error,
                    "fmi3EnterConfigurationMode without structural parameters"
                );
                r
            }
            1 => (a.fmi3ExitConfigurationMode)(c),
            2 => {
                let mut v = [0x55u8];
                (a.fmi3GetClock)(c, vrs.as_ptr(), n, v.as_mut_ptr())
            }
            3 => (a.fmi3SetClock)(c, vrs.as_ptr(), n, [1u8].as_ptr()),
            4 => {
                let (mut v, mut q) = ([0.0], [0]);
                (a.fmi3GetIntervalDecimal)(c, vrs.as_ptr(), n, v.as_mut_ptr(), q.as_mut_ptr())
            }
            5 => {
                let (mut p, mut r, mut q) = ([0u64], [0u64], [0]);
                (a.fmi3GetIntervalFraction)(
                    c,
                    vrs.as_ptr(),
                    n,
                    p.as_mut_ptr(),
                    r.as_mut_ptr(),
                    q.as_mut_ptr(),
                )
            }
            6 => (a.fmi3SetIntervalDecimal)(c, vrs.as_ptr(), n, [0.1].as_ptr()),
            7 => {
                let mut v = [0.0];
                (a.fmi3GetShiftDecimal)(c, vrs.as_ptr(), n, v.as_mut_ptr())
            }
            8 => (a.fmi3ActivateModelPartition)(c, vr, 0.0),
            9 => {
                let mut k = 0usize;
                (a.fmi3GetNumberOfVariableDependencies)(c, vr, &mut k)
            }
            10 => {
                let (mut dep, mut ind, mut ind_el, mut kind) = ([0usize], [0u32], [0usize], [0]);
                (a.fmi3GetVariableDependencies)(
                    c,
                    vr,
                    dep.as_mut_ptr(),
                    ind.as_mut_ptr(),
                    ind_el.as_mut_ptr(),
                    kind.as_mut_ptr(),
                    n,
                )
            }
            _ => {
                let name = c"scheduled";
                let i = (a.fmi3InstantiateScheduledExecution)(
                    name.as_ptr(),
                    PENDULUM3.token().as_ptr(),
                    ptr::null(),
                    fmi3False,
                    fmi3False,
                    ptr::null_mut(),
                    None,
                    None,
                    None,
                    None,
                );
                assert!(i.is_null(), "Scheduled Execution instantiated");
                (a.fmi3EvaluateDiscreteStates)(c)
            }
        }
    }
}

/// Calls on a NULL instance, each refused with fmi3Error.
fn null_instance(inp: &mut Input) {
    let a = api();
    let n = ptr::null_mut();
    // SAFETY: a NULL instance; every other pointer is valid for its count.
    let r = unsafe {
        match inp.u8() % 8 {
            0 => {
                let (mut e, mut t, mut r, mut l) = (0, 0, 0, 0.0);
                (a.fmi3DoStep)(n, 0.0, 1e-3, fmi3False, &mut e, &mut t, &mut r, &mut l)
            }
            1 => (a.fmi3Reset)(n),
            2 => {
                let mut st = ptr::null_mut();
                (a.fmi3GetFMUState)(n, &mut st)
            }
            3 => {
                let mut x = 0.0;
                (a.fmi3GetFloat64)(n, &0u32, 1, &mut x, 1)
            }
            4 => {
                (a.fmi3FreeInstance)(n);
                let v = (a.fmi3GetVersion)();
                assert!(!v.is_null());
                assert_eq!(CStr::from_ptr(v), c"3.0");
                fmi3Error
            }
            5 => (a.fmi3EnterInitializationMode)(n, fmi3False, 0.0, 0.0, fmi3False, 0.0),
            6 => (a.fmi3SetTime)(n, 0.0),
            _ => (a.fmi3Terminate)(n),
        }
    };
    assert_eq!(r, fmi3Error, "a call on a NULL instance was not refused");
}

/// A well-formed step: F from the input, then (CS) DoStep(time, h) or (ME)
/// one explicit Euler step through SetTime / SetContinuousStates /
/// CompletedIntegratorStep. Each call is checked like the others.
fn step(s: &mut Session, inp: &mut Input) {
    let a = api();
    let c = s.f.c;
    let force = vr3("F");
    let fv = inp.real();
    let h = [1e-3, 1e-2, 0.1, 0.5][inp.u8() as usize % 4];
    // SAFETY: one-element arrays.
    let r = check(s, "Step: fmi3SetFloat64 F", |_| unsafe {
        (a.fmi3SetFloat64)(c, &force, 1, &fv, 1)
    });
    if r == fmi3Error {
        return;
    }
    let t = s.time().unwrap_or(0.0);
    if !s.me {
        let (mut e, mut term, mut early, mut last) = (0u8, 0u8, 0u8, 0.0);
        // SAFETY: all outputs are writable.
        check(s, "Step: fmi3DoStep", |_| unsafe {
            (a.fmi3DoStep)(c, t, h, fmi3False, &mut e, &mut term, &mut early, &mut last)
        });
        return;
    }
    let (mut x, mut dx) = ([0.0; 4], [0.0; 4]);
    // SAFETY: 4-element arrays with count 4.
    if check(s, "Step: fmi3GetContinuousStates", |_| unsafe {
        (a.fmi3GetContinuousStates)(c, x.as_mut_ptr(), 4)
    }) != fmi3OK
    {
        return;
    }
    // SAFETY: as above.
    if check(s, "Step: fmi3GetContinuousStateDerivatives", |_| unsafe {
        (a.fmi3GetContinuousStateDerivatives)(c, dx.as_mut_ptr(), 4)
    }) != fmi3OK
    {
        return;
    }
    // SAFETY: no pointers.
    if check(s, "Step: fmi3SetTime", |_| unsafe {
        (a.fmi3SetTime)(c, t + h)
    }) != fmi3OK
    {
        return;
    }
    let x1: Vec<f64> = x.iter().zip(dx).map(|(x, d)| x + h * d).collect();
    // SAFETY: 4 elements, count 4.
    if check(s, "Step: fmi3SetContinuousStates", |_| unsafe {
        (a.fmi3SetContinuousStates)(c, x1.as_ptr(), 4)
    }) != fmi3OK
    {
        return;
    }
    let (mut e, mut term) = (0u8, 0u8);
    // SAFETY: both outputs writable.
    check(s, "Step: fmi3CompletedIntegratorStep", |_| unsafe {
        (a.fmi3CompletedIntegratorStep)(c, fmi3True, &mut e, &mut term)
    });
}

/// Makes one call with the invariants around it.
fn check(s: &mut Session, what: &str, call: impl FnOnce(&mut Session) -> fmi3Status) -> fmi3Status {
    let before = s.snapshot();
    let slots_before = s.slot_bytes();
    let status = call(s);
    s.assert_callbacks_sound(what);
    after(s, what, status, before, slots_before);
    status
}

fn after(
    s: &Session,
    what: &str,
    status: fmi3Status,
    before: Option<Vec<u8>>,
    slots_before: Vec<Option<Vec<u8>>>,
) {
    match status {
        fmi3Error => {
            let after = s.snapshot();
            // Only a caught panic enters the runtime's error state.
            assert!(
                before.is_none() || after.is_some(),
                "{what} returned fmi3Error and left the instance in the error state (a caught panic)"
            );
            if let (Some(b), Some(after)) = (&before, after) {
                let mut expected = b.clone();
                expected[HEADER] = TERMINATED;
                reseal(&mut expected);
                assert!(
                    after == expected,
                    "{what} returned fmi3Error and changed the instance beyond \
                     Terminated (machine state {} -> {})",
                    b[HEADER],
                    after[HEADER]
                );
            }
            assert!(
                slots_before == s.slot_bytes(),
                "{what} returned fmi3Error and changed an FMU state"
            );
        }
        fmi3OK | fmi3Warning | fmi3Discard => {
            s.assert_finite_outputs(&format!("{what} ({status:?})"))
        }
        // Nothing in one instance can damage another: never fmi3Fatal.
        fmi3Fatal => panic!("{what} returned fmi3Fatal"),
    }
}

fn instance(flags: u8) -> Option<Fmu3> {
    let logging_on = flags & 16 != 0;
    if flags & 1 != 0 {
        return Some(
            PENDULUM3
                .model_exchange_with("fuzzed3", logging_on)
                .unwrap_or_else(|env| {
                    panic!("fmi3InstantiateModelExchange: NULL: {:?}", env.records())
                }),
        );
    }
    let options = CsOptions {
        logging_on,
        event_mode_used: flags & 2 != 0,
        early_return_allowed: flags & 4 != 0,
        required: if flags & 32 != 0 {
            vec![vr3("x"), vr3("theta")]
        } else {
            Vec::new()
        },
        on_update: (flags & 8 != 0)
            .then(|| Box::new(|_: fmi3Instance, _: &UpdateArgs| Reply::default()) as OnUpdate),
    };
    let required = flags & 32 != 0;
    match PENDULUM3.co_simulation_with("fuzzed3", options) {
        Ok(f) => Some(f),
        // A required variable that is not an intermediate one may be refused.
        Err(_) if required => None,
        Err(env) => panic!("fmi3InstantiateCoSimulation: NULL: {:?}", env.records()),
    }
}

/// One fuzz input; says which calls were accepted and which refused.
pub fn run(data: &[u8]) -> Outcome {
    let mut outcome = Outcome::default();
    let Some((&flags, rest)) = data.split_first() else {
        return outcome;
    };
    let Some(f) = instance(flags) else {
        outcome.record("instantiate", false);
        return outcome;
    };
    let mut s = Session {
        f,
        me: flags & 1 != 0,
        states: Slots::default(),
        blob: Vec::new(),
    };
    s.assert_callbacks_sound("instantiation");
    let mut inp = Input::new(rest, n_vars3());
    let mut n = 0;
    while !inp.done() && n < 256 {
        n += 1;
        let op = Op::from_byte(inp.u8());
        let what = format!("call {n} {op:?}");
        let before = s.snapshot();
        let slots_before = s.slot_bytes();
        let status = one(&mut s, op, &mut inp);
        s.assert_callbacks_sound(&what);
        if let Some(status) = status {
            outcome.record(format!("{op:?}"), status != fmi3Error);
            after(&s, &what, status, before, slots_before);
        }
    }
    outcome
}
