//! The byte reader and the argument decoders the call-sequence harnesses
//! (`calls2`, FMI 2.0, and `calls3`, FMI 3.0) share. The seeds in
//! seeds/call_sequence* are written in this encoding: a change to what a
//! decoder reads changes what every checked-in seed means.

use std::ffi::{CStr, c_char};
use std::ptr;

/// `OPS` (the number of opcodes) and `$op::from_byte` (an opcode byte
/// modulo `OPS`) for a fieldless `#[repr(u8)]` enum `$op` whose last
/// variant is `$last`.
macro_rules! opcodes {
    ($op:ident, $last:ident) => {
        pub const OPS: u8 = $op::$last as u8 + 1;

        impl $op {
            pub fn from_byte(b: u8) -> $op {
                // SAFETY: `$op` is repr(u8) with discriminants 0 .. OPS.
                unsafe { std::mem::transmute::<u8, $op>(b % OPS) }
            }
        }
    };
}
pub(crate) use opcodes;

/// The argument bytes, 0 once exhausted.
pub struct Input<'a> {
    data: &'a [u8],
    pos: usize,
    /// One past the largest value reference of the FMU under test.
    n_vars: u32,
}

impl<'a> Input<'a> {
    pub fn new(data: &'a [u8], n_vars: u32) -> Input<'a> {
        Input {
            data,
            pos: 0,
            n_vars,
        }
    }
    pub fn done(&self) -> bool {
        self.pos >= self.data.len()
    }
    pub fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    pub fn u64(&mut self) -> u64 {
        (self.u32() as u64) | ((self.u32() as u64) << 32)
    }
    /// A real: mostly from a table of interesting values, else raw bits.
    pub fn real(&mut self) -> f64 {
        const T: [f64; 32] = [
            0.0,
            -0.0,
            1e-3,
            0.01,
            0.1,
            0.5,
            1.0,
            2.0,
            10.0,
            100.0,
            1e6,
            1e300,
            -1e-3,
            -1.0,
            -1e300,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            5e-324,
            f64::MAX,
            f64::MIN_POSITIVE,
            std::f64::consts::PI,
            1e-14,
            1e-15,
            0.999,
            1000.0,
            3.0,
            0.3,
            0.006,
            9.8,
            -9.8,
            1e-9,
        ];
        let b = self.u8();
        if (b as usize) < 224 {
            T[b as usize % T.len()]
        } else {
            f64::from_bits(self.u64())
        }
    }
    /// The experiment of fmi2SetupExperiment or fmi3EnterInitializationMode:
    /// (toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime),
    /// the two flags from bits 0 and 1 of one byte.
    pub fn experiment(&mut self) -> (bool, f64, f64, bool, f64) {
        let flags = self.u8();
        let (tol, start, stop) = (self.real(), self.real(), self.real());
        (flags & 1 != 0, tol, start, flags & 2 != 0, stop)
    }
    /// An fmi2Integer: mostly small, else the extremes or raw bits.
    pub fn int32(&mut self) -> i32 {
        match self.u8() {
            b @ 0..=200 => (b % 5) as i32 - 1,
            201..=220 => i32::MIN,
            221..=240 => i32::MAX,
            _ => self.u32() as i32,
        }
    }
    /// An integer of any FMI 3.0 width: mostly small, else the extremes of
    /// 32 and 64 bits or raw bits.
    pub fn int64(&mut self) -> i64 {
        match self.u8() {
            b @ 0..=200 => (b % 5) as i64 - 1,
            201..=210 => i32::MIN as i64,
            211..=220 => i32::MAX as i64,
            221..=230 => i64::MIN,
            231..=240 => i64::MAX,
            _ => self.u64() as i64,
        }
    }
    /// A value reference: mostly in range (any type, so wrong types too).
    pub fn vr(&mut self) -> u32 {
        let n = self.n_vars;
        match self.u8() {
            b @ 0..=223 => b as u32 % n,
            224..=231 => n,
            232..=239 => u32::MAX,
            240..=247 => n + 1 + self.u8() as u32,
            _ => self.u32(),
        }
    }
    /// A string argument: NULL, empty, or one with printf conversions.
    pub fn string(&mut self) -> *const c_char {
        match self.u8() % 3 {
            0 => ptr::null(),
            1 => c"".as_ptr(),
            _ => c"x%s%n".as_ptr(),
        }
    }
    /// A log category from `table`, or NULL.
    pub fn category(&mut self, table: &[&CStr]) -> *const c_char {
        match self.u8() as usize {
            b if b < 240 => table[b % table.len()].as_ptr(),
            _ => ptr::null(),
        }
    }
    /// The time of a SetTime: near `now` (the instance's time, 0 where it
    /// gives none), else any real.
    pub fn time_near(&mut self, now: impl FnOnce() -> Option<f64>) -> f64 {
        let b = self.u8();
        if b & 1 != 0 {
            now().unwrap_or(0.0) + [1e-3, 0.0, -1e-3, 1.0][(b as usize >> 1) % 4]
        } else {
            self.real()
        }
    }
    /// The blob of a deserialization whose flags byte is `b`: `blob` with
    /// up to three bytes overwritten, or (bit 4, where `random`) bytes from
    /// the input instead; then (bit 6) its length field and checksum fixed.
    fn blob(&mut self, b: u8, blob: &[u8], random: bool) -> Vec<u8> {
        let mut blob = self.flipped(blob);
        if random && b & 0x10 != 0 {
            let n = self.u8() as usize;
            blob = (0..n).map(|_| self.u8()).collect();
        }
        if b & 0x40 != 0 {
            crate::fix_up(&mut blob, false, true, true);
        }
        blob
    }
    /// `blob` with up to three bytes overwritten.
    fn flipped(&mut self, blob: &[u8]) -> Vec<u8> {
        let mut blob = blob.to_vec();
        let flips = self.u8() % 4;
        for _ in 0..flips {
            let pos = self.u8() as usize;
            let val = self.u8();
            if !blob.is_empty() {
                let n = blob.len();
                blob[pos % n] = val;
            }
        }
        blob
    }
    /// Calls `deserialize` with the data and size of a deserialization
    /// whose flags byte is `b`: `Self::blob` of `blob`, or (bit 5) NULL
    /// with any size.
    pub fn deserialize<S>(
        &mut self,
        b: u8,
        blob: &[u8],
        random: bool,
        deserialize: impl FnOnce(*const u8, usize) -> S,
    ) -> S {
        let blob = self.blob(b, blob, random);
        if b & 0x20 != 0 {
            deserialize(ptr::null(), self.u32() as usize)
        } else {
            deserialize(blob.as_ptr(), blob.len())
        }
    }
}

/// The log categories a SetDebugLogging picks from: the standard's, the
/// FMU's call log `call_log`, an unknown one and an empty one.
pub const fn categories(call_log: &'static CStr) -> [&'static CStr; 9] {
    [
        c"logEvents",
        c"logStatusWarning",
        c"logStatusDiscard",
        c"logStatusError",
        c"logStatusFatal",
        c"logAll",
        call_log,
        c"bogus",
        c"",
    ]
}

/// A huge count, passed only with a NULL array (the FMU must not read it).
pub fn huge(b: u8) -> usize {
    [usize::MAX, 1 << 40, isize::MAX as usize, 8][b as usize & 3]
}

pub fn cptr<T>(v: &[T], null: bool) -> *const T {
    if null { ptr::null() } else { v.as_ptr() }
}

pub fn mptr<T>(v: &mut [T], null: bool) -> *mut T {
    if null {
        ptr::null_mut()
    } else {
        v.as_mut_ptr()
    }
}

pub fn opt<T>(v: &mut T, null: bool) -> *mut T {
    if null { ptr::null_mut() } else { v }
}
