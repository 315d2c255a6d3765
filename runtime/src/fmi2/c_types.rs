//! The C types of the FMI 2.0 API (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`).
#![allow(non_camel_case_types, non_upper_case_globals)]

// The C types spelled as the FMI headers do; the array lengths' size_t is
// the one both versions share.
pub use crate::c_types::size_t;
use libc::{c_char, c_double, c_int, c_uint, c_void};

crate::c_types::c_typedefs! {
    fmi2Component = *mut c_void, fmi2ComponentEnvironment = *mut c_void,
    fmi2FMUstate = *mut c_void, fmi2ValueReference = c_uint,
    fmi2Real = c_double, fmi2Integer = c_int, fmi2Boolean = c_int,
    fmi2Char = c_char, fmi2String = *const fmi2Char, fmi2Byte = c_char,
}

/// `fmi2True`.
pub const fmi2True: fmi2Boolean = 1;
/// `fmi2False`.
pub const fmi2False: fmi2Boolean = 0;

crate::c_types::c_status! {
    /// `fmi2Status`.
    fmi2Status { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending }
}

/// `fmi2Type`, received as a plain `int` (a C caller may pass any value).
pub const fmi2ModelExchange: c_int = 0;
/// `fmi2CoSimulation` of `fmi2Type`.
pub const fmi2CoSimulation: c_int = 1;

/// `fmi2StatusKind`, received as a plain `int`.
pub const fmi2DoStepStatus: c_int = 0;
/// `fmi2PendingStatus` of `fmi2StatusKind`.
pub const fmi2PendingStatus: c_int = 1;
/// `fmi2LastSuccessfulTime` of `fmi2StatusKind`.
pub const fmi2LastSuccessfulTime: c_int = 2;
/// `fmi2Terminated` of `fmi2StatusKind`.
pub const fmi2Terminated: c_int = 3;

/// `fmi2CallbackLogger`: C-variadic, printf semantics for `message`.
pub type fmi2CallbackLogger = unsafe extern "C" fn(
    env: fmi2ComponentEnvironment,
    instance_name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
    ...
);
/// `fmi2CallbackAllocateMemory`.
pub type fmi2CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
/// `fmi2CallbackFreeMemory`.
pub type fmi2CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
/// `fmi2StepFinished`.
pub type fmi2StepFinished = unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status);

/// `fmi2CallbackFunctions`; every member may be NULL (hence `Option`).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct fmi2CallbackFunctions {
    /// `logger`.
    pub logger: Option<fmi2CallbackLogger>,
    /// `allocateMemory`.
    pub allocate_memory: Option<fmi2CallbackAllocateMemory>,
    /// `freeMemory`.
    pub free_memory: Option<fmi2CallbackFreeMemory>,
    /// `stepFinished`.
    pub step_finished: Option<fmi2StepFinished>,
    /// `componentEnvironment`, passed back to the callbacks.
    pub component_environment: fmi2ComponentEnvironment,
}

/// `fmi2EventInfo`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct fmi2EventInfo {
    /// `newDiscreteStatesNeeded`.
    pub new_discrete_states_needed: fmi2Boolean,
    /// `terminateSimulation`.
    pub terminate_simulation: fmi2Boolean,
    /// `nominalsOfContinuousStatesChanged`.
    pub nominals_of_continuous_states_changed: fmi2Boolean,
    /// `valuesOfContinuousStatesChanged`.
    pub values_of_continuous_states_changed: fmi2Boolean,
    /// `nextEventTimeDefined`.
    pub next_event_time_defined: fmi2Boolean,
    /// `nextEventTime`, s.
    pub next_event_time: fmi2Real,
}
