//! [`export_fmi2!`](crate::export_fmi2): the thin `extern "C"` layer, all 25
//! common, 10 Model Exchange and 9 Co-Simulation functions of FMI 2.0 for
//! one model type.
//!
//! Every function that takes an instance is written with one macro,
//! [`fmi2_entry!`](crate::fmi2_entry), so that each reads the same and gets
//! the same barrier: one [`call`](crate::boundary::call) with the function's
//! [`Call`](super::states::Call), a call-log line formatted only when that
//! category is on, and a body that checks its pointer arguments with the
//! helpers of [`boundary`](crate::boundary) and hands safe values to the
//! [`Instance`](super::Instance).

/// One `extern "C"` entry point that takes an instance: the panic barrier,
/// the state table, the call log and the pointer checks of
/// `boundary::call` around `body` (see `fmi_entry!`). Plain names: rustdoc
/// checks no links in `#[doc(hidden)]` items.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi2_entry {
    ($($entry:tt)*) => {
        $crate::fmi_entry!(Fmi2, fmi2Component, fmi2Status, call; $($entry)*);
    };
}

/// Exports the FMI 2.0 C API (Model Exchange and Co-Simulation) for the
/// model type `$model`. Invoke once per cdylib.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        #[allow(non_snake_case, clippy::missing_safety_doc)]
        pub mod fmi2_api {
            //! The exported C functions. Each one's safety contract is the FMI 2.0
            //! standard's for its arguments.
            use super::*;
            use std::ffi::c_int;
            use $crate::__private::fmi2::{
                self as boundary, Call, Fmi2, call, out, show, slice, slice_mut, unsupported,
            };
            use $crate::c_types::fmi2::*;
            use $crate::fmi2_entry as entry;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> fmi2String {
                boundary::TYPES_PLATFORM.as_ptr()
            }

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> fmi2String {
                boundary::VERSION.as_ptr()
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                instance_name: fmi2String,
                fmu_type: c_int,
                guid: fmi2String,
                _resource_location: fmi2String,
                functions: *const fmi2CallbackFunctions,
                _visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                // SAFETY: the FMI contract for fmi2Instantiate's arguments.
                unsafe {
                    boundary::instantiate::<$model>(instance_name, fmu_type, guid, functions, logging_on)
                }
            }

            $crate::fmi_lifecycle_entries!($model; Fmi2; fmi2Component, fmi2Boolean, fmi2Real, fmi2String, fmi2False;
                fmi2FreeInstance, fmi2SetDebugLogging, fmi2SetupExperiment = SetupExperiment => setup_experiment,
                fmi2ExitInitializationMode, fmi2Terminate, fmi2Reset);
            entry!($model; fmi2EnterInitializationMode(c) = EnterInitializationMode, log(""), |i| i.enter_initialization_mode());

            entry!($model; fmi2GetReal(c, vr: *const fmi2ValueReference, nvr: size_t, value: *mut fmi2Real) = GetReal,
                log("vr={}, value={value:p}", show(vr, nvr)),
                |i| i.get(slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?));
            entry!($model; fmi2GetInteger(c, vr: *const fmi2ValueReference, nvr: size_t, value: *mut fmi2Integer) = GetInteger,
                log("vr={}, value={value:p}", show(vr, nvr)),
                |i| i.get(slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?));
            entry!($model; fmi2GetBoolean(c, vr: *const fmi2ValueReference, nvr: size_t, value: *mut fmi2Boolean) = GetBoolean,
                log("vr={}, value={value:p}", show(vr, nvr)),
                |i| { slice_mut(value, nvr, "value")?; i.no_variables(slice(vr, nvr, "vr")?, "Boolean") });
            entry!($model; fmi2GetString(c, vr: *const fmi2ValueReference, nvr: size_t, value: *mut fmi2String) = GetString,
                log("vr={}, value={value:p}", show(vr, nvr)),
                |i| { slice_mut(value, nvr, "value")?; i.no_variables(slice(vr, nvr, "vr")?, "String") });
            entry!($model; fmi2SetReal(c, vr: *const fmi2ValueReference, nvr: size_t, value: *const fmi2Real) = SetReal,
                log("vr={}, value={}", show(vr, nvr), show(value, nvr)),
                |i| i.set(slice(vr, nvr, "vr")?, slice(value, nvr, "value")?));
            entry!($model; fmi2SetInteger(c, vr: *const fmi2ValueReference, nvr: size_t, value: *const fmi2Integer) = SetInteger,
                log("vr={}, value={}", show(vr, nvr), show(value, nvr)),
                |i| i.set(slice(vr, nvr, "vr")?, slice(value, nvr, "value")?));
            entry!($model; fmi2SetBoolean(c, vr: *const fmi2ValueReference, nvr: size_t, value: *const fmi2Boolean) = SetBoolean,
                log("vr={}, value={}", show(vr, nvr), show(value, nvr)),
                |i| { slice(value, nvr, "value")?; i.no_variables(slice(vr, nvr, "vr")?, "Boolean") });
            entry!($model; fmi2SetString(c, vr: *const fmi2ValueReference, nvr: size_t, value: *const fmi2String) = SetString,
                log("vr={}, value={}", show(vr, nvr), show(value, nvr)),
                |i| { slice(value, nvr, "value")?; i.no_variables(slice(vr, nvr, "vr")?, "String") });

            entry!($model; fmi2GetFMUstate(c, state: *mut fmi2FMUstate) = GetFMUstate,
                log("state={state:p}"), |i| boundary::get_fmu_state(i, state));
            entry!($model; fmi2SetFMUstate(c, state: fmi2FMUstate) = SetFMUstate,
                log("state={state:p}"), |i| boundary::set_fmu_state(i, state));
            entry!($model; fmi2FreeFMUstate(c, state: *mut fmi2FMUstate) = FreeFMUstate,
                log("state={state:p}"), |i| boundary::free_fmu_state(i, state));
            entry!($model; fmi2SerializedFMUstateSize(c, state: fmi2FMUstate, size: *mut size_t) = SerializedFMUstateSize,
                log("state={state:p}, size={size:p}"), |i| boundary::serialized_size(i, state, size));
            entry!($model; fmi2SerializeFMUstate(c, state: fmi2FMUstate, data: *mut fmi2Byte, size: size_t) = SerializeFMUstate,
                log("state={state:p}, data={data:p}"), |i| boundary::serialize(i, state, data.cast(), size));
            entry!($model; fmi2DeSerializeFMUstate(c, data: *const fmi2Byte, size: size_t, state: *mut fmi2FMUstate) = DeSerializeFMUstate,
                log("data={data:p}, state={state:p}"), |i| boundary::deserialize(i, data.cast(), size, state));

            entry!($model; fmi2GetDirectionalDerivative(c, unknown: *const fmi2ValueReference, n_unknown: size_t, known: *const fmi2ValueReference, n_known: size_t, dv_known: *const fmi2Real, dv_unknown: *mut fmi2Real) = GetDirectionalDerivative,
                log("unknown={}, known={}, dv_known={}, dv_unknown={dv_unknown:p}", show(unknown, n_unknown), show(known, n_known), show(dv_known, n_known)),
                |i| i.directional_derivative(
                    slice(unknown, n_unknown, "vUnknown_ref")?,
                    slice(known, n_known, "vKnown_ref")?,
                    slice(dv_known, n_known, "dvKnown")?,
                    slice_mut(dv_unknown, n_unknown, "dvUnknown")?,
                ));

            // Model Exchange.
            entry!($model; fmi2EnterEventMode(c) = EnterEventMode, log(""), |i| i.enter_event_mode());
            entry!($model; fmi2NewDiscreteStates(c, event_info: *mut fmi2EventInfo) = NewDiscreteStates,
                log("event_info={event_info:p}"), |i| i.new_discrete_states(out(event_info, "fmi2eventInfo")?));
            entry!($model; fmi2EnterContinuousTimeMode(c) = EnterContinuousTimeMode, log(""), |i| i.enter_continuous_time_mode());
            entry!($model; fmi2CompletedIntegratorStep(c, no_set_prior: fmi2Boolean, enter_event_mode: *mut fmi2Boolean, terminate_simulation: *mut fmi2Boolean) = CompletedIntegratorStep,
                log("no_set_fmu_state_prior_to_current_point={no_set_prior:?}, enter_event_mode={enter_event_mode:p}, terminate_simulation={terminate_simulation:p}"),
                |i| i.completed_integrator_step(
                    out(enter_event_mode, "enterEventMode")?,
                    out(terminate_simulation, "terminateSimulation")?,
                ));
            entry!($model; fmi2SetTime(c, time: fmi2Real) = SetTime, log("time={time:?}"), |i| i.set_time(time));
            entry!($model; fmi2SetContinuousStates(c, x: *const fmi2Real, nx: size_t) = SetContinuousStates,
                log("x={}", show(x, nx)), |i| i.set_continuous_states(slice(x, nx, "x")?));
            entry!($model; fmi2GetDerivatives(c, derivatives: *mut fmi2Real, nx: size_t) = GetDerivatives,
                log("derivatives={derivatives:p}"), |i| i.get_derivatives(slice_mut(derivatives, nx, "derivatives")?));
            entry!($model; fmi2GetEventIndicators(c, indicators: *mut fmi2Real, ni: size_t) = GetEventIndicators,
                log("indicators={indicators:p}"), |i| i.get_event_indicators(slice_mut(indicators, ni, "eventIndicators")?));
            entry!($model; fmi2GetContinuousStates(c, x: *mut fmi2Real, nx: size_t) = GetContinuousStates,
                log("x={x:p}"), |i| i.get_continuous_states(slice_mut(x, nx, "x")?));
            entry!($model; fmi2GetNominalsOfContinuousStates(c, x_nominal: *mut fmi2Real, nx: size_t) = GetNominalsOfContinuousStates,
                log("x_nominal={x_nominal:p}"), |i| i.get_nominals(slice_mut(x_nominal, nx, "x_nominal")?));

            // Co-Simulation.
            entry!($model; fmi2SetRealInputDerivatives(c, vr: *const fmi2ValueReference, nvr: size_t, order: *const fmi2Integer, value: *const fmi2Real) = SetRealInputDerivatives,
                log("vr={}, order={}, value={}", show(vr, nvr), show(order, nvr), show(value, nvr)),
                |i| if !<$model as $crate::FmuModel>::INFO.co_simulation.can_interpolate_inputs {
                    unsupported("canInterpolateInputs=\"false\"")
                } else {
                    i.set_input_derivatives(slice(vr, nvr, "vr")?, slice(order, nvr, "order")?, slice(value, nvr, "value")?)
                });
            entry!($model; fmi2GetRealOutputDerivatives(c, vr: *const fmi2ValueReference, nvr: size_t, order: *const fmi2Integer, value: *mut fmi2Real) = GetRealOutputDerivatives,
                log("vr={}, order={}, value={value:p}", show(vr, nvr), show(order, nvr)),
                |i| i.get_output_derivatives(slice(vr, nvr, "vr")?, slice(order, nvr, "order")?, slice_mut(value, nvr, "value")?));
            entry!($model; fmi2DoStep(c, current_communication_point: fmi2Real, communication_step_size: fmi2Real, no_set_prior: fmi2Boolean) = DoStep,
                log("current_communication_point={current_communication_point:?}, communication_step_size={communication_step_size:?}, no_set_fmu_state_prior_to_current_point={no_set_prior:?}"),
                |i| i.do_step(current_communication_point, communication_step_size));
            entry!($model; fmi2CancelStep(c) = CancelStep, log(""), |_| unsupported("canRunAsynchronuously=\"false\""));
            entry!($model; fmi2GetStatus(c, kind: c_int, value: *mut fmi2Status) = GetStatus,
                log("kind={kind:?}, value={value:p}"),
                |i| { out(value, "value")?; i.status_not_available("fmi2GetStatus", kind) });
            entry!($model; fmi2GetRealStatus(c, kind: c_int, value: *mut fmi2Real) = GetRealStatus,
                log("kind={kind:?}, value={value:p}"), |i| i.get_real_status(kind, out(value, "value")?));
            entry!($model; fmi2GetIntegerStatus(c, kind: c_int, value: *mut fmi2Integer) = GetIntegerStatus,
                log("kind={kind:?}, value={value:p}"),
                |i| { out(value, "value")?; i.status_not_available("fmi2GetIntegerStatus", kind) });
            entry!($model; fmi2GetBooleanStatus(c, kind: c_int, value: *mut fmi2Boolean) = GetBooleanStatus,
                log("kind={kind:?}, value={value:p}"), |i| i.get_boolean_status(kind, out(value, "value")?));
            entry!($model; fmi2GetStringStatus(c, kind: c_int, value: *mut fmi2String) = GetStringStatus,
                log("kind={kind:?}, value={value:p}"),
                |i| { out(value, "value")?; i.status_not_available("fmi2GetStringStatus", kind) });
        }
    };
}
