//! The C types of the FMI 3.0 API (`fmi3PlatformTypes.h`,
//! `fmi3FunctionTypes.h`).
//!
//! `fmi3Boolean` is C's `bool`. It is received as a byte and read as
//! "not zero", so that an importer passing another value than 0 or 1 is not
//! undefined behaviour; it is written as 0 or 1.
#![allow(non_camel_case_types, non_upper_case_globals)]

pub use crate::c_types::size_t;
use libc::{c_char, c_void};

crate::c_types::c_typedefs! {
    fmi3Instance = *mut c_void, fmi3InstanceEnvironment = *mut c_void,
    fmi3FMUState = *mut c_void, fmi3ValueReference = u32,
    fmi3Float32 = f32, fmi3Float64 = f64,
    fmi3Int8 = i8, fmi3UInt8 = u8, fmi3Int16 = i16, fmi3UInt16 = u16,
    fmi3Int32 = i32, fmi3UInt32 = u32, fmi3Int64 = i64, fmi3UInt64 = u64,
    fmi3Boolean = u8, fmi3Char = c_char, fmi3String = *const fmi3Char,
    fmi3Byte = u8, fmi3Binary = *const fmi3Byte, fmi3Clock = u8,
}

/// `fmi3True`.
pub const fmi3True: fmi3Boolean = 1;
/// `fmi3False`.
pub const fmi3False: fmi3Boolean = 0;

crate::c_types::c_status! {
    /// `fmi3Status`.
    fmi3Status { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal }
}

/// `fmi3DependencyKind`, written as a C `int`-sized enum.
pub type fmi3DependencyKind = libc::c_int;
/// `fmi3IntervalQualifier`, written as a C `int`-sized enum.
pub type fmi3IntervalQualifier = libc::c_int;

/// `fmi3LogMessageCallback`: a finished message, no printf format.
pub type fmi3LogMessageCallback = unsafe extern "C" fn(
    instance_environment: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
);

/// `fmi3IntermediateUpdateCallback`.
pub type fmi3IntermediateUpdateCallback = unsafe extern "C" fn(
    instance_environment: fmi3InstanceEnvironment,
    intermediate_update_time: fmi3Float64,
    intermediate_variable_set_requested: fmi3Boolean,
    intermediate_variable_get_allowed: fmi3Boolean,
    intermediate_step_finished: fmi3Boolean,
    can_return_early: fmi3Boolean,
    early_return_requested: *mut fmi3Boolean,
    early_return_time: *mut fmi3Float64,
);

/// `fmi3ClockUpdateCallback`.
pub type fmi3ClockUpdateCallback =
    unsafe extern "C" fn(instance_environment: fmi3InstanceEnvironment);
/// `fmi3LockPreemptionCallback`.
pub type fmi3LockPreemptionCallback = unsafe extern "C" fn();
/// `fmi3UnlockPreemptionCallback`.
pub type fmi3UnlockPreemptionCallback = unsafe extern "C" fn();
