//! The 75 functions of the FMI 3.0 C API (`fmi3FunctionTypes.h`) as a table
//! of function pointers, as an importer holds them after loading the
//! shared library: the FMI 3.0 harness calls an FMU through it only.

use std::ffi::c_char;

use fmu_runtime::c_types::fmi3::*;

use crate::harness::function_table::function_table;

type I = fmi3Instance;
type Vr = *const fmi3ValueReference;
type S = fmi3Status;
/// `fmi3Get<T>` and `fmi3Set<T>` of the values of type `T`.
type Get<T> = unsafe extern "C" fn(I, Vr, usize, *mut T, usize) -> S;
type Set<T> = unsafe extern "C" fn(I, Vr, usize, *const T, usize) -> S;

function_table! { $; Fmi3Functions, fmi3_functions, harness::fmi3::Fmi3Functions, "3";
    fmi3GetVersion: fn() -> *const c_char;
    fmi3SetDebugLogging: fn(I, fmi3Boolean, usize, *const fmi3String) -> S;
    fmi3InstantiateModelExchange: fn(fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean, fmi3InstanceEnvironment, Option<fmi3LogMessageCallback>) -> I;
    fmi3InstantiateCoSimulation: fn(fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean, fmi3Boolean, fmi3Boolean, Vr, usize, fmi3InstanceEnvironment, Option<fmi3LogMessageCallback>, Option<fmi3IntermediateUpdateCallback>) -> I;
    fmi3InstantiateScheduledExecution: fn(fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean, fmi3InstanceEnvironment, Option<fmi3LogMessageCallback>, Option<fmi3ClockUpdateCallback>, Option<fmi3LockPreemptionCallback>, Option<fmi3UnlockPreemptionCallback>) -> I;
    fmi3FreeInstance: fn(I);
    fmi3EnterConfigurationMode: fn(I) -> S;
    fmi3ExitConfigurationMode: fn(I) -> S;
    fmi3EnterInitializationMode: fn(I, fmi3Boolean, f64, f64, fmi3Boolean, f64) -> S;
    fmi3ExitInitializationMode: fn(I) -> S;
    fmi3EnterEventMode: fn(I) -> S;
    fmi3Terminate: fn(I) -> S;
    fmi3Reset: fn(I) -> S;
    fmi3GetBinary: fn(I, Vr, usize, *mut usize, *mut fmi3Binary, usize) -> S;
    fmi3GetClock: fn(I, Vr, usize, *mut fmi3Clock) -> S;
    fmi3SetBinary: fn(I, Vr, usize, *const usize, *const fmi3Binary, usize) -> S;
    fmi3SetClock: fn(I, Vr, usize, *const fmi3Clock) -> S;
    fmi3GetNumberOfVariableDependencies: fn(I, fmi3ValueReference, *mut usize) -> S;
    fmi3GetVariableDependencies: fn(I, fmi3ValueReference, *mut usize, *mut fmi3ValueReference, *mut usize, *mut fmi3DependencyKind, usize) -> S;
    fmi3GetFMUState: fn(I, *mut fmi3FMUState) -> S;
    fmi3SetFMUState: fn(I, fmi3FMUState) -> S;
    fmi3FreeFMUState: fn(I, *mut fmi3FMUState) -> S;
    fmi3SerializedFMUStateSize: fn(I, fmi3FMUState, *mut usize) -> S;
    fmi3SerializeFMUState: fn(I, fmi3FMUState, *mut fmi3Byte, usize) -> S;
    fmi3DeserializeFMUState: fn(I, *const fmi3Byte, usize, *mut fmi3FMUState) -> S;
    fmi3GetDirectionalDerivative: fn(I, Vr, usize, Vr, usize, *const f64, usize, *mut f64, usize) -> S;
    fmi3GetAdjointDerivative: fn(I, Vr, usize, Vr, usize, *const f64, usize, *mut f64, usize) -> S;
    fmi3GetIntervalDecimal: fn(I, Vr, usize, *mut f64, *mut fmi3IntervalQualifier) -> S;
    fmi3GetIntervalFraction: fn(I, Vr, usize, *mut u64, *mut u64, *mut fmi3IntervalQualifier) -> S;
    fmi3GetShiftDecimal: fn(I, Vr, usize, *mut f64) -> S;
    fmi3GetShiftFraction: fn(I, Vr, usize, *mut u64, *mut u64) -> S;
    fmi3SetIntervalDecimal: fn(I, Vr, usize, *const f64) -> S;
    fmi3SetIntervalFraction: fn(I, Vr, usize, *const u64, *const u64) -> S;
    fmi3SetShiftDecimal: fn(I, Vr, usize, *const f64) -> S;
    fmi3SetShiftFraction: fn(I, Vr, usize, *const u64, *const u64) -> S;
    fmi3EvaluateDiscreteStates: fn(I) -> S;
    fmi3UpdateDiscreteStates: fn(I, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut f64) -> S;
    fmi3EnterContinuousTimeMode: fn(I) -> S;
    fmi3CompletedIntegratorStep: fn(I, fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean) -> S;
    fmi3SetTime: fn(I, f64) -> S;
    fmi3SetContinuousStates: fn(I, *const f64, usize) -> S;
    fmi3GetContinuousStateDerivatives: fn(I, *mut f64, usize) -> S;
    fmi3GetEventIndicators: fn(I, *mut f64, usize) -> S;
    fmi3GetContinuousStates: fn(I, *mut f64, usize) -> S;
    fmi3GetNominalsOfContinuousStates: fn(I, *mut f64, usize) -> S;
    fmi3GetNumberOfEventIndicators: fn(I, *mut usize) -> S;
    fmi3GetNumberOfContinuousStates: fn(I, *mut usize) -> S;
    fmi3EnterStepMode: fn(I) -> S;
    fmi3GetOutputDerivatives: fn(I, Vr, usize, *const fmi3Int32, *mut f64, usize) -> S;
    fmi3DoStep: fn(I, f64, f64, fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut f64) -> S;
    fmi3ActivateModelPartition: fn(I, fmi3ValueReference, f64) -> S;
    @ Get / Set {
        fmi3GetFloat32 / fmi3SetFloat32: fmi3Float32;
        fmi3GetFloat64 / fmi3SetFloat64: fmi3Float64;
        fmi3GetInt8 / fmi3SetInt8: fmi3Int8;
        fmi3GetUInt8 / fmi3SetUInt8: fmi3UInt8;
        fmi3GetInt16 / fmi3SetInt16: fmi3Int16;
        fmi3GetUInt16 / fmi3SetUInt16: fmi3UInt16;
        fmi3GetInt32 / fmi3SetInt32: fmi3Int32;
        fmi3GetUInt32 / fmi3SetUInt32: fmi3UInt32;
        fmi3GetInt64 / fmi3SetInt64: fmi3Int64;
        fmi3GetUInt64 / fmi3SetUInt64: fmi3UInt64;
        fmi3GetBoolean / fmi3SetBoolean: fmi3Boolean;
        fmi3GetString / fmi3SetString: fmi3String;
    }
}

const _: () = assert!(
    Fmi3Functions::COUNT == 75,
    "fmi3Functions.h has 75 functions"
);
