//! The FMI 3.0 layer: the C types, the state machine with its one table of
//! allowed calls, the log sink, what the calls of FMI 3.0 alone do to an
//! instance, and the exported functions (all 75 of `fmi3Functions.h`).
//!
//! Choices where the standard leaves room, or where FMI 3.0 differs from
//! what this runtime does for FMI 2.0:
//!
//! - A refused call (a call the state table does not allow, a bad argument)
//!   returns `fmi3Error` with a logged reason and, as FMI 3.0.2 (2.3.1)
//!   requires ("If any function called in super state FMU State Settable
//!   returns fmi3Error, the FMU enters state Terminated"), the instance
//!   enters Terminated. Nothing else of it changes: time, values, inputs,
//!   parameters and the integrator's memory are as before the call, so its
//!   values can still be read, `fmi3SetFMUState` with a state taken before
//!   continues bit for bit as if the call had not been made, and
//!   `fmi3Reset` starts over. Only an internal error (a caught panic) puts
//!   it in the runtime's error state, where nothing but `fmi3Reset`,
//!   `fmi3SetFMUState` and `fmi3FreeInstance` is allowed.
//! - Logging: with `loggingOn = fmi3False` only the reasons of errors are
//!   logged ("If a function does not return fmi3OK, it must provide the
//!   reason by calling logMessage", 2.3.1; FMI 3.0.3 makes it explicit that
//!   this holds whatever the settings); warnings, discards and events need
//!   `loggingOn` or `fmi3SetDebugLogging`. `logCalls` (every call with its
//!   arguments) is only switched on by `fmi3SetDebugLogging`.
//! - Co-Simulation (see `instance::co_simulation`): the model's bound
//!   (`phiMax` for the pendulum) is an event located on the continuous
//!   extension: with `earlyReturnAllowed` the step returns early there;
//!   with `eventModeUsed` the importer is asked to handle it in Event Mode,
//!   where `fmi3UpdateDiscreteStates` says `terminateSimulation`; without
//!   Event Mode the step says `terminateSimulation` at once. A step the
//!   integrator cannot finish returns `fmi3Discard` with the FMU as it was
//!   before the call.
//! - `fmi3Get*` after `fmi3Set*` in Step Mode without a step in between
//!   (which FMI 3.0.2, 4.2.1 forbids the importer, to allow in-place FMUs)
//!   is not refused: the outputs always follow the inputs, as a
//!   direct-feedthrough controller in a master's loop needs.
//! - Configuration Mode, clocks, Scheduled Execution, per-element
//!   dependencies: not offered; their functions return `fmi3Error` (NULL
//!   for `fmi3InstantiateScheduledExecution`) and log "not offered by this
//!   FMU".

pub mod c_types;
pub(crate) mod export;
pub(crate) mod instance;
pub mod sink;
pub mod states;

use crate::version::{Interface, Version};
use c_types::{fmi3InstanceEnvironment, fmi3IntermediateUpdateCallback};
use states::{Call, MachineState};

/// FMI 3.0.
#[derive(Debug)]
pub struct Fmi3;

/// What a Co-Simulation instance keeps of its importer.
#[derive(Debug, Default)]
pub struct Importer {
    /// The importer handles events in Event Mode.
    pub event_mode_used: bool,
    /// `fmi3DoStep` may return early.
    pub early_return_allowed: bool,
    /// Called after each internal step, with the environment to pass back.
    pub intermediate_update: Option<(fmi3IntermediateUpdateCallback, fmi3InstanceEnvironment)>,
    /// The outputs the importer may read during the callback.
    pub intermediate_outputs: Vec<u32>,
}

impl Version for Fmi3 {
    // Intermediate Update Mode is closed: no input is declared
    // intermediateUpdate, so nothing is set there.
    crate::version::version_states!(running: EventMode | StepMode);
    type Sink = sink::Fmi3Sink;
    type Importer = Importer;
    const PREFIX: &'static str = "fmi3";

    const CALLBACK_STATE: Option<MachineState> = Some(MachineState::IntermediateUpdateMode);
    const GET_FMU_STATE: Call = Call::GetFMUState;

    /// FMI 3.0.2, 2.3.1: "If any function called in super state FMU State
    /// Settable returns fmi3Error, the FMU enters state Terminated" (the
    /// error state after a caught panic stays). Intermediate Update Mode is
    /// not in that super state: a call refused there leaves the state as it
    /// was, and `fmi3DoStep` ends with the error when the callback returns.
    fn refused(state: MachineState) -> MachineState {
        match state {
            MachineState::Error | MachineState::IntermediateUpdateMode => state,
            _ => MachineState::Terminated,
        }
    }

    /// Co-Simulation enters Event Mode only with `eventModeUsed` (4.2.1).
    fn possible(state: MachineState, interface: Interface, importer: &Importer) -> bool {
        state != MachineState::EventMode
            || interface == Interface::ModelExchange
            || importer.event_mode_used
    }
}

/// An FMI 3.0 instance.
pub type Instance<M> = crate::instance::Instance<M, Fmi3>;

/// `fmi3GetVersion`.
pub const VERSION: &std::ffi::CStr = c"3.0";
