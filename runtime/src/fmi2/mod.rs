//! The FMI 2.0 layer: the C types, the state machine with its one table of
//! allowed calls, the log sink, what the calls of FMI 2.0 alone do to an
//! instance, and the exported functions.

pub mod c_types;
pub(crate) mod export;
pub(crate) mod instance;
pub mod sink;
pub mod states;

use crate::version::Version;
use states::{Call, MachineState};

/// FMI 2.0.
#[derive(Debug)]
pub struct Fmi2;

impl Version for Fmi2 {
    crate::version::version_states!(running: StepComplete | EventMode);
    type Sink = sink::Fmi2Sink;
    type Importer = ();
    const PREFIX: &'static str = "fmi2";
    const GET_FMU_STATE: Call = Call::GetFMUstate;
}

/// An FMI 2.0 instance.
pub type Instance<M> = crate::instance::Instance<M, Fmi2>;

/// `fmi2GetTypesPlatform`, `fmi2GetVersion`.
pub const TYPES_PLATFORM: &std::ffi::CStr = c"default";
/// What `fmi2GetVersion` returns.
pub const VERSION: &std::ffi::CStr = c"2.0";
