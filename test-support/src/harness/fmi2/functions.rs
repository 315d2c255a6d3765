//! The 44 functions of the FMI 2.0 C API as a table of function pointers,
//! which is what an importer holds after loading a shared library: the
//! harness calls an FMU through it only, whichever FMU it is.

use std::ffi::c_int;

use fmu_runtime::c_types::fmi2::*;

use crate::harness::function_table::function_table;

/// `fmi2Get<T>` and `fmi2Set<T>` of the values of type `T`.
type Get<T> =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, size_t, *mut T) -> fmi2Status;
type Set<T> =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, size_t, *const T) -> fmi2Status;

function_table! { $; Fmi2Functions, fmi2_functions, harness::fmi2::Fmi2Functions, "2";
    fmi2GetTypesPlatform: fn() -> fmi2String;
    fmi2GetVersion: fn() -> fmi2String;
    fmi2SetDebugLogging: fn(fmi2Component, fmi2Boolean, size_t, *const fmi2String) -> fmi2Status;
    fmi2Instantiate: fn(fmi2String, c_int, fmi2String, fmi2String, *const fmi2CallbackFunctions, fmi2Boolean, fmi2Boolean) -> fmi2Component;
    fmi2FreeInstance: fn(fmi2Component);
    fmi2SetupExperiment: fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status;
    fmi2EnterInitializationMode: fn(fmi2Component) -> fmi2Status;
    fmi2ExitInitializationMode: fn(fmi2Component) -> fmi2Status;
    fmi2Terminate: fn(fmi2Component) -> fmi2Status;
    fmi2Reset: fn(fmi2Component) -> fmi2Status;
    fmi2GetFMUstate: fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
    fmi2SetFMUstate: fn(fmi2Component, fmi2FMUstate) -> fmi2Status;
    fmi2FreeFMUstate: fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
    fmi2SerializedFMUstateSize: fn(fmi2Component, fmi2FMUstate, *mut size_t) -> fmi2Status;
    fmi2SerializeFMUstate: fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, size_t) -> fmi2Status;
    fmi2DeSerializeFMUstate: fn(fmi2Component, *const fmi2Byte, size_t, *mut fmi2FMUstate) -> fmi2Status;
    fmi2GetDirectionalDerivative: fn(fmi2Component, *const fmi2ValueReference, size_t, *const fmi2ValueReference, size_t, *const fmi2Real, *mut fmi2Real) -> fmi2Status;
    fmi2EnterEventMode: fn(fmi2Component) -> fmi2Status;
    fmi2NewDiscreteStates: fn(fmi2Component, *mut fmi2EventInfo) -> fmi2Status;
    fmi2EnterContinuousTimeMode: fn(fmi2Component) -> fmi2Status;
    fmi2CompletedIntegratorStep: fn(fmi2Component, fmi2Boolean, *mut fmi2Boolean, *mut fmi2Boolean) -> fmi2Status;
    fmi2SetTime: fn(fmi2Component, fmi2Real) -> fmi2Status;
    fmi2SetContinuousStates: fn(fmi2Component, *const fmi2Real, size_t) -> fmi2Status;
    fmi2GetDerivatives: fn(fmi2Component, *mut fmi2Real, size_t) -> fmi2Status;
    fmi2GetEventIndicators: fn(fmi2Component, *mut fmi2Real, size_t) -> fmi2Status;
    fmi2GetContinuousStates: fn(fmi2Component, *mut fmi2Real, size_t) -> fmi2Status;
    fmi2GetNominalsOfContinuousStates: fn(fmi2Component, *mut fmi2Real, size_t) -> fmi2Status;
    fmi2SetRealInputDerivatives: fn(fmi2Component, *const fmi2ValueReference, size_t, *const fmi2Integer, *const fmi2Real) -> fmi2Status;
    fmi2GetRealOutputDerivatives: fn(fmi2Component, *const fmi2ValueReference, size_t, *const fmi2Integer, *mut fmi2Real) -> fmi2Status;
    fmi2DoStep: fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
    fmi2CancelStep: fn(fmi2Component) -> fmi2Status;
    fmi2GetStatus: fn(fmi2Component, c_int, *mut fmi2Status) -> fmi2Status;
    fmi2GetRealStatus: fn(fmi2Component, c_int, *mut fmi2Real) -> fmi2Status;
    fmi2GetIntegerStatus: fn(fmi2Component, c_int, *mut fmi2Integer) -> fmi2Status;
    fmi2GetBooleanStatus: fn(fmi2Component, c_int, *mut fmi2Boolean) -> fmi2Status;
    fmi2GetStringStatus: fn(fmi2Component, c_int, *mut fmi2String) -> fmi2Status;
    @ Get / Set {
        fmi2GetReal / fmi2SetReal: fmi2Real;
        fmi2GetInteger / fmi2SetInteger: fmi2Integer;
        fmi2GetBoolean / fmi2SetBoolean: fmi2Boolean;
        fmi2GetString / fmi2SetString: fmi2String;
    }
}

// FMI 2.0: 25 common functions, 10 of Model Exchange, 9 of Co-Simulation.
const _: () = assert!(Fmi2Functions::COUNT == 44, "FMI 2.0 has 44 functions");
