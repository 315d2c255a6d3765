//! The harnesses behind the fuzz targets (`fuzz_targets/*.rs`), kept in a
//! library so the seed generator (`examples/make_seeds.rs`) shares the
//! input encoding.
//!
//! The two FMI versions side by side: [`calls2`] (target `call_sequence2`)
//! and [`calls3`] (`call_sequence3`) turn the input into calls of the FMI
//! 2.0 and FMI 3.0 API; [`deser`] (`deserialize`) is FMI 2.0's
//! deserialization, [`fields`] (`state_fields`) edits the states of both.
//! What they share: the input's decoders ([`input`]), the FMU states held
//! ([`states`]), the [`Outcome`] of a run; this file also holds the FMI 2.0
//! pendulum as the FMI 2.0 harnesses load it (calls3.rs holds the FMI 3.0
//! one).
//!
//! Everything goes through the exported C API (`inverted_pendulum::fmi2_api`,
//! `fmi3_api`) exactly as an importer calls it. Pointers handed to the FMU
//! are always NULL or valid for the count passed (anything else would be
//! the caller's UB, not the FMU's), and FMU states passed back are always
//! live ones.

#![allow(clippy::missing_safety_doc)]

use std::ptr;
use std::sync::LazyLock;

use fmi2Status::*;
use fmu_test_support::fmi2_functions;
pub use fmu_test_support::harness::blob::{CHECKSUM, HEADER, fnv1a, reseal};
pub use fmu_test_support::harness::fmi2::{Fmu, LoadedFmu, log, logger};
pub use fmu_test_support::harness::fmi2::{
    fmi2Boolean, fmi2CoSimulation, fmi2Component, fmi2EventInfo, fmi2FMUstate, fmi2False,
    fmi2ModelExchange, fmi2Status, fmi2String, fmi2True, fmi2ValueReference,
};
pub use inverted_pendulum::fmi2_api as api;
use inverted_pendulum::fmu::InvertedPendulum;

/// `InvertedPendulum.fmu`, loaded as the tests' harness loads it.
pub static PENDULUM: LazyLock<LoadedFmu> = LazyLock::new(|| {
    LoadedFmu::of::<InvertedPendulum>(fmi2_functions!(inverted_pendulum::fmi2_api))
});

/// The value reference of `name`, from the model description.
pub fn vr(name: &str) -> fmi2ValueReference {
    PENDULUM.vr(name)
}

/// One past the largest value reference.
pub fn n_vars() -> u32 {
    PENDULUM.description.variables.len() as u32
}

/// The interface bit 0 of a fuzz input's first byte selects.
pub fn interface(flags: u8) -> i32 {
    if flags & 1 != 0 {
        fmi2ModelExchange
    } else {
        fmi2CoSimulation
    }
}

/// An instance of `interface` (`fmi2CoSimulation` or `fmi2ModelExchange`)
/// with the harness's recording logger, or a NULL one.
pub fn instance(interface: i32, with_logger: bool, logging_on: bool) -> Fmu {
    PENDULUM
        .instantiate_with("fuzzed", interface, logging_on, with_logger.then(logger))
        .unwrap_or_else(|log| panic!("fmi2Instantiate returned NULL: {:?}", log.records()))
}

/// What the fuzz targets check of an instance.
pub trait Fuzzed {
    fn is_me(&self) -> bool;
    /// The current state serialized, or None where fmi2GetFMUstate or the
    /// serialization is refused.
    fn snapshot(&self) -> Option<Vec<u8>>;
    /// Asserts x, v, theta, omega and phi are finite wherever fmi2GetReal
    /// answers fmi2OK; `what` names the call that preceded.
    fn assert_finite_outputs(&self, what: &str);
    fn time(&self) -> Option<f64>;
    /// Asserts that no message since the last check came with a NULL
    /// category (one importer crashes on it) or a NULL message; the logger
    /// has read every string to its NUL, so ASan sees a bad one.
    fn assert_log_well_formed(&self, what: &str);
}

impl Fuzzed for Fmu {
    fn is_me(&self) -> bool {
        self.fmu_type == fmi2ModelExchange
    }

    fn snapshot(&self) -> Option<Vec<u8>> {
        states::snapshot_with(
            // SAFETY: `st` is NULL: a new FMU state.
            |st| unsafe { api::fmi2GetFMUstate(self.c, st) } == fmi2OK,
            // SAFETY: `st` is the live state just made by this instance.
            |st| unsafe { serialize(self.c, st) },
            // SAFETY: `st` is a live state of this instance.
            |st| unsafe { api::fmi2FreeFMUstate(self.c, st) } == fmi2OK,
            "fmi2GetFMUstate",
        )
    }

    fn assert_finite_outputs(&self, what: &str) {
        let vrs = OUTPUTS.map(vr);
        let mut v = [f64::NAN; 5];
        // SAFETY: both arrays hold 5 elements.
        let s = unsafe { api::fmi2GetReal(self.c, vrs.as_ptr(), 5, v.as_mut_ptr()) };
        states::assert_finite(what, "fmi2GetReal", s == fmi2OK || s == fmi2Warning, s, v);
    }

    fn time(&self) -> Option<f64> {
        let r = 0u32;
        let mut t = f64::NAN;
        // SAFETY: one element each.
        let s = unsafe { api::fmi2GetReal(self.c, &r, 1, &mut t) };
        (s == fmi2OK).then_some(t)
    }

    fn assert_log_well_formed(&self, what: &str) {
        for r in self.log.take() {
            assert!(
                r.category != log::NULL,
                "after {what}: a NULL category: {r:?}"
            );
            assert!(r.raw != log::NULL, "after {what}: a NULL message: {r:?}");
        }
    }
}

pub const OUTPUTS: [&str; 5] = ["x", "v", "theta", "omega", "phi"];

/// fmi2SerializedFMUstateSize + fmi2SerializeFMUstate of a live state.
///
/// # Safety
/// `c` is a live instance and `st` a live FMU state of this FMU.
pub unsafe fn serialize(c: fmi2Component, st: fmi2FMUstate) -> Option<Vec<u8>> {
    states::serialize_with(
        // SAFETY: the caller's contract; `size` is writable.
        |size| unsafe { api::fmi2SerializedFMUstateSize(c, st, size) } == fmi2OK,
        // SAFETY: as above; `bytes` holds as many bytes as passed.
        |bytes| unsafe {
            api::fmi2SerializeFMUstate(c, st, bytes.as_mut_ptr().cast(), bytes.len()) == fmi2OK
        },
        "fmi2SerializeFMUstate",
    )
}

/// Makes a mutated blob self-consistent so the fuzzer reaches the payload
/// checks: header magic/version/GUID (optionally), length field, checksum.
pub fn fix_up(bytes: &mut [u8], fix_header: bool, fix_length: bool, fix_checksum: bool) {
    if bytes.len() < HEADER + CHECKSUM {
        return;
    }
    if fix_header {
        // Magic, format version and GUID as a fresh state carries them.
        bytes[..26].copy_from_slice(&fresh_header());
    }
    if fix_length {
        let n = (bytes.len() - HEADER - CHECKSUM) as u32;
        bytes[26..30].copy_from_slice(&n.to_le_bytes());
    }
    if fix_checksum {
        reseal(bytes);
    }
}

/// The magic, format version and GUID as a fresh serialized state carries
/// them (the first 26 bytes).
pub fn fresh_header() -> [u8; 26] {
    use std::sync::OnceLock;
    static G: OnceLock<[u8; 26]> = OnceLock::new();
    *G.get_or_init(|| {
        let f = instance(fmi2CoSimulation, false, false);
        let b = f.snapshot().unwrap();
        b[..26].try_into().unwrap()
    })
}

/// What one run of a harness did, for the seed replay (tests/fuzz_seeds.rs)
/// to check that a seed still does what it was written for: the calls that
/// returned a status, accepted (OK, Warning, Discard) or refused (Error),
/// each by its name (the opcode's, or the function's).
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct Outcome {
    pub accepted: Vec<String>,
    pub refused: Vec<String>,
}

impl Outcome {
    /// Records `name`, accepted or not.
    pub fn record(&mut self, name: impl Into<String>, accepted: bool) {
        let list = if accepted {
            &mut self.accepted
        } else {
            &mut self.refused
        };
        list.push(name.into());
    }
}

pub mod calls2;
pub mod calls3;
pub mod deser;
pub mod fields;
pub mod input;
pub mod states;
