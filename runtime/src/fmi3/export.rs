//! [`export_fmi3!`](crate::export_fmi3): the thin `extern "C"` layer, all 75
//! functions of FMI 3.0's `fmi3Functions.h` for one model type. Every
//! function that takes an instance is written with one macro,
//! [`fmi3_entry!`](crate::fmi3_entry), as for FMI 2.0: the same barrier, the
//! state table, the call log and the pointer checks.

/// One `extern "C"` FMI 3.0 entry point that takes an instance (see
/// `fmi2_entry!`). `reentrant` bodies get a `Handle` instead of a borrow
/// (they call back into the importer).
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_entry {
    ($model:ty; reentrant $($entry:tt)*) => {
        $crate::fmi_entry!(Fmi3, fmi3Instance, fmi3Status, call_reentrant; $model; $($entry)*);
    };
    ($model:ty; $($entry:tt)*) => {
        $crate::fmi_entry!(Fmi3, fmi3Instance, fmi3Status, call; $model; $($entry)*);
    };
}

/// The Get and Set functions of the FMI 3.0 types the model has no
/// variables of: only an empty call succeeds.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_no_variables {
    ($model:ty; $($get:ident, $set:ident: $t:ty;)*) => {$(
        entry!($model; $get(c, vr: *const fmi3ValueReference, nvr: size_t, value: *mut $t, n_values: size_t) = GetOther,
            log("vr={}, n_values={n_values}", show(vr, nvr)),
            |i| { slice_mut(value, n_values, "values")?; i.no_values(slice(vr, nvr, "valueReferences")?, n_values, stringify!($t)) });
        entry!($model; $set(c, vr: *const fmi3ValueReference, nvr: size_t, value: *const $t, n_values: size_t) = SetOther,
            log("vr={}, n_values={n_values}", show(vr, nvr)),
            |i| { slice(value, n_values, "values")?; i.no_values(slice(vr, nvr, "valueReferences")?, n_values, stringify!($t)) });
    )*};
}

/// Functions of what this FMU does not offer: refused by the state table in
/// every state, with a message that says so.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_not_offered {
    ($model:ty; $($name:ident($($arg:ident: $ty:ty),*) = $call:ident;)*) => {$(
        entry!($model; $name(c $(, $arg: $ty)*) = $call, log(""), |_| {
            let _ = ($($arg,)*);
            // The state table refuses the call in every state first.
            boundary::unsupported("not in the model description")
        });
    )*};
}

/// Exports the FMI 3.0 C API (Model Exchange and Co-Simulation) for the
/// model type `$model`. Invoke once per cdylib (it may export FMI 2.0 too:
/// the names do not clash).
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        #[allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
        pub mod fmi3_api {
            //! The exported C functions. Each one's safety contract is the FMI 3.0
            //! standard's for its arguments.
            use super::*;
            use $crate::__private::fmi3::{
                self as boundary, Call, Fmi3, call, call_reentrant, out, show, slice, slice_mut,
            };
            use $crate::c_types::fmi3::*;
            use $crate::fmi3_entry as entry;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const std::ffi::c_char {
                boundary::VERSION.as_ptr()
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                instance_name: fmi3String,
                instantiation_token: fmi3String,
                _resource_path: fmi3String,
                _visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                event_mode_used: fmi3Boolean,
                early_return_allowed: fmi3Boolean,
                required_intermediate_variables: *const fmi3ValueReference,
                n_required_intermediate_variables: size_t,
                instance_environment: fmi3InstanceEnvironment,
                log_message: Option<fmi3LogMessageCallback>,
                intermediate_update: Option<fmi3IntermediateUpdateCallback>,
            ) -> fmi3Instance {
                let common = boundary::Common::new(instance_name, instantiation_token, logging_on, instance_environment, log_message);
                // SAFETY: the FMI 3.0 contract for the arguments.
                unsafe {
                    boundary::instantiate::<$model>(common, boundary::Interface::CoSimulation, || {
                        boundary::co_simulation_options::<$model>(
                            event_mode_used,
                            early_return_allowed,
                            required_intermediate_variables,
                            n_required_intermediate_variables,
                            instance_environment,
                            intermediate_update,
                        )
                    })
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                instance_name: fmi3String,
                instantiation_token: fmi3String,
                _resource_path: fmi3String,
                _visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                instance_environment: fmi3InstanceEnvironment,
                log_message: Option<fmi3LogMessageCallback>,
            ) -> fmi3Instance {
                let common = boundary::Common::new(instance_name, instantiation_token, logging_on, instance_environment, log_message);
                // SAFETY: the FMI 3.0 contract for the arguments.
                unsafe {
                    boundary::instantiate::<$model>(common, boundary::Interface::ModelExchange, || {
                        Ok(Default::default())
                    })
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                _instance_name: fmi3String,
                _instantiation_token: fmi3String,
                _resource_path: fmi3String,
                _visible: fmi3Boolean,
                _logging_on: fmi3Boolean,
                instance_environment: fmi3InstanceEnvironment,
                log_message: Option<fmi3LogMessageCallback>,
                _clock_update: Option<fmi3ClockUpdateCallback>,
                _lock_preemption: Option<fmi3LockPreemptionCallback>,
                _unlock_preemption: Option<fmi3UnlockPreemptionCallback>,
            ) -> fmi3Instance {
                // SAFETY: the FMI 3.0 contract: a valid callback or NULL.
                unsafe { boundary::refuse_scheduled_execution(instance_environment, log_message) }
            }

            $crate::fmi_lifecycle_entries!($model; Fmi3; fmi3Instance, fmi3Boolean, fmi3Float64, fmi3String, fmi3False;
                fmi3FreeInstance, fmi3SetDebugLogging, fmi3EnterInitializationMode = EnterInitializationMode => enter_initialization_mode,
                fmi3ExitInitializationMode, fmi3Terminate, fmi3Reset);
            entry!($model; fmi3EnterEventMode(c) = EnterEventMode, log(""), |i| i.enter_event_mode());

            entry!($model; fmi3GetFloat64(c, vr: *const fmi3ValueReference, nvr: size_t, value: *mut fmi3Float64, n_values: size_t) = GetFloat64,
                log("vr={}, n_values={n_values}", show(vr, nvr)),
                |i| i.get3(boundary::Kind::Float64, slice(vr, nvr, "valueReferences")?, slice_mut(value, nvr.min(n_values), "values")?, n_values));
            entry!($model; fmi3GetInt32(c, vr: *const fmi3ValueReference, nvr: size_t, value: *mut fmi3Int32, n_values: size_t) = GetInt32,
                log("vr={}, n_values={n_values}", show(vr, nvr)),
                |i| i.get3(boundary::Kind::Int32, slice(vr, nvr, "valueReferences")?, slice_mut(value, nvr.min(n_values), "values")?, n_values));
            entry!($model; fmi3GetInt64(c, vr: *const fmi3ValueReference, nvr: size_t, value: *mut fmi3Int64, n_values: size_t) = GetInt64,
                log("vr={}, n_values={n_values}", show(vr, nvr)),
                |i| i.get3(boundary::Kind::Int64, slice(vr, nvr, "valueReferences")?, slice_mut(value, nvr.min(n_values), "values")?, n_values));
            entry!($model; fmi3SetFloat64(c, vr: *const fmi3ValueReference, nvr: size_t, value: *const fmi3Float64, n_values: size_t) = SetFloat64,
                log("vr={}, value={}", show(vr, nvr), show(value, n_values)),
                |i| i.set3(boundary::Kind::Float64, slice(vr, nvr, "valueReferences")?, slice(value, nvr.min(n_values), "values")?, n_values));
            entry!($model; fmi3SetInt32(c, vr: *const fmi3ValueReference, nvr: size_t, value: *const fmi3Int32, n_values: size_t) = SetInt32,
                log("vr={}, value={}", show(vr, nvr), show(value, n_values)),
                |i| i.set3(boundary::Kind::Int32, slice(vr, nvr, "valueReferences")?, slice(value, nvr.min(n_values), "values")?, n_values));
            entry!($model; fmi3SetInt64(c, vr: *const fmi3ValueReference, nvr: size_t, value: *const fmi3Int64, n_values: size_t) = SetInt64,
                log("vr={}, value={}", show(vr, nvr), show(value, n_values)),
                |i| i.set3(boundary::Kind::Int64, slice(vr, nvr, "valueReferences")?, slice(value, nvr.min(n_values), "values")?, n_values));
            $crate::fmi3_no_variables! { $model;
                fmi3GetFloat32, fmi3SetFloat32: fmi3Float32;
                fmi3GetInt8, fmi3SetInt8: fmi3Int8;
                fmi3GetUInt8, fmi3SetUInt8: fmi3UInt8;
                fmi3GetInt16, fmi3SetInt16: fmi3Int16;
                fmi3GetUInt16, fmi3SetUInt16: fmi3UInt16;
                fmi3GetUInt32, fmi3SetUInt32: fmi3UInt32;
                fmi3GetUInt64, fmi3SetUInt64: fmi3UInt64;
                fmi3GetBoolean, fmi3SetBoolean: fmi3Boolean;
                fmi3GetString, fmi3SetString: fmi3String;
            }
            entry!($model; fmi3GetBinary(c, vr: *const fmi3ValueReference, nvr: size_t, sizes: *mut size_t, value: *mut fmi3Binary, n_values: size_t) = GetOther,
                log("vr={}, n_values={n_values}", show(vr, nvr)),
                |i| { slice_mut(sizes, n_values, "valueSizes")?; slice_mut(value, n_values, "values")?; i.no_values(slice(vr, nvr, "valueReferences")?, n_values, "Binary") });
            entry!($model; fmi3SetBinary(c, vr: *const fmi3ValueReference, nvr: size_t, sizes: *const size_t, value: *const fmi3Binary, n_values: size_t) = SetOther,
                log("vr={}, n_values={n_values}", show(vr, nvr)),
                |i| { slice(sizes, n_values, "valueSizes")?; slice(value, n_values, "values")?; i.no_values(slice(vr, nvr, "valueReferences")?, n_values, "Binary") });

            entry!($model; fmi3GetFMUState(c, state: *mut fmi3FMUState) = GetFMUState,
                log("state={state:p}"), |i| boundary::get_fmu_state(i, state));
            entry!($model; fmi3SetFMUState(c, state: fmi3FMUState) = SetFMUState,
                log("state={state:p}"), |i| boundary::set_fmu_state(i, state));
            entry!($model; fmi3FreeFMUState(c, state: *mut fmi3FMUState) = FreeFMUState,
                log("state={state:p}"), |i| boundary::free_fmu_state(i, state));
            entry!($model; fmi3SerializedFMUStateSize(c, state: fmi3FMUState, size: *mut size_t) = SerializedFMUStateSize,
                log("state={state:p}, size={size:p}"), |i| boundary::serialized_size(i, state, size));
            entry!($model; fmi3SerializeFMUState(c, state: fmi3FMUState, data: *mut fmi3Byte, size: size_t) = SerializeFMUState,
                log("state={state:p}, data={data:p}"), |i| boundary::serialize(i, state, data, size));
            entry!($model; fmi3DeserializeFMUState(c, data: *const fmi3Byte, size: size_t, state: *mut fmi3FMUState) = DeserializeFMUState,
                log("data={data:p}, state={state:p}"), |i| boundary::deserialize(i, data, size, state));

            entry!($model; fmi3GetDirectionalDerivative(c, unknowns: *const fmi3ValueReference, n_unknowns: size_t, knowns: *const fmi3ValueReference, n_knowns: size_t, seed: *const fmi3Float64, n_seed: size_t, sensitivity: *mut fmi3Float64, n_sensitivity: size_t) = GetDirectionalDerivative,
                log("unknowns={}, knowns={}, seed={}", show(unknowns, n_unknowns), show(knowns, n_knowns), show(seed, n_seed)),
                |i| i.jacobian_product(boundary::Product::Directional, (slice(unknowns, n_unknowns, "unknowns")?, slice(knowns, n_knowns, "knowns")?), (slice(seed, n_seed, "seed")?, slice_mut(sensitivity, n_sensitivity, "sensitivity")?)));
            entry!($model; fmi3GetAdjointDerivative(c, unknowns: *const fmi3ValueReference, n_unknowns: size_t, knowns: *const fmi3ValueReference, n_knowns: size_t, seed: *const fmi3Float64, n_seed: size_t, sensitivity: *mut fmi3Float64, n_sensitivity: size_t) = GetAdjointDerivative,
                log("unknowns={}, knowns={}, seed={}", show(unknowns, n_unknowns), show(knowns, n_knowns), show(seed, n_seed)),
                |i| i.jacobian_product(boundary::Product::Adjoint, (slice(unknowns, n_unknowns, "unknowns")?, slice(knowns, n_knowns, "knowns")?), (slice(seed, n_seed, "seed")?, slice_mut(sensitivity, n_sensitivity, "sensitivity")?)));

            entry!($model; fmi3EvaluateDiscreteStates(c) = EvaluateDiscreteStates, log(""), |_| Ok(boundary::Status::Ok));
            entry!($model; fmi3UpdateDiscreteStates(c, discrete_states_need_update: *mut fmi3Boolean, terminate_simulation: *mut fmi3Boolean, nominals_changed: *mut fmi3Boolean, values_changed: *mut fmi3Boolean, next_event_time_defined: *mut fmi3Boolean, next_event_time: *mut fmi3Float64) = UpdateDiscreteStates,
                log(""),
                |i| i.update_discrete_states(
                    out(discrete_states_need_update, "discreteStatesNeedUpdate")?,
                    out(terminate_simulation, "terminateSimulation")?,
                    out(nominals_changed, "nominalsOfContinuousStatesChanged")?,
                    out(values_changed, "valuesOfContinuousStatesChanged")?,
                    out(next_event_time_defined, "nextEventTimeDefined")?,
                    out(next_event_time, "nextEventTime")?,
                ));

            // Model Exchange.
            entry!($model; fmi3EnterContinuousTimeMode(c) = EnterContinuousTimeMode, log(""), |i| i.enter_continuous_time_mode());
            entry!($model; fmi3CompletedIntegratorStep(c, no_set_prior: fmi3Boolean, enter_event_mode: *mut fmi3Boolean, terminate_simulation: *mut fmi3Boolean) = CompletedIntegratorStep,
                log("no_set_fmu_state_prior_to_current_point={no_set_prior:?}"),
                |i| i.completed_integrator_step3(out(enter_event_mode, "enterEventMode")?, out(terminate_simulation, "terminateSimulation")?));
            entry!($model; fmi3SetTime(c, time: fmi3Float64) = SetTime, log("time={time:?}"), |i| i.set_time(time));
            entry!($model; fmi3SetContinuousStates(c, x: *const fmi3Float64, nx: size_t) = SetContinuousStates,
                log("x={}", show(x, nx)), |i| i.set_continuous_states(slice(x, nx, "continuousStates")?));
            entry!($model; fmi3GetContinuousStateDerivatives(c, dx: *mut fmi3Float64, nx: size_t) = GetContinuousStateDerivatives,
                log("derivatives={dx:p}"), |i| i.get_derivatives(slice_mut(dx, nx, "derivatives")?));
            entry!($model; fmi3GetEventIndicators(c, z: *mut fmi3Float64, nz: size_t) = GetEventIndicators,
                log("indicators={z:p}"), |i| i.get_event_indicators3(slice_mut(z, nz, "eventIndicators")?));
            entry!($model; fmi3GetContinuousStates(c, x: *mut fmi3Float64, nx: size_t) = GetContinuousStates,
                log("x={x:p}"), |i| i.get_continuous_states(slice_mut(x, nx, "continuousStates")?));
            entry!($model; fmi3GetNominalsOfContinuousStates(c, x: *mut fmi3Float64, nx: size_t) = GetNominalsOfContinuousStates,
                log("nominals={x:p}"), |i| i.get_nominals(slice_mut(x, nx, "nominals")?));
            entry!($model; fmi3GetNumberOfEventIndicators(c, n: *mut size_t) = GetNumberOfEventIndicators,
                log("n={n:p}"), |i| i.number_of_event_indicators(out(n, "nEventIndicators")?));
            entry!($model; fmi3GetNumberOfContinuousStates(c, n: *mut size_t) = GetNumberOfContinuousStates,
                log("n={n:p}"), |i| i.number_of_continuous_states(out(n, "nContinuousStates")?));

            // Co-Simulation.
            entry!($model; fmi3EnterStepMode(c) = EnterStepMode, log(""), |i| i.enter_step_mode());
            entry!($model; fmi3GetOutputDerivatives(c, vr: *const fmi3ValueReference, nvr: size_t, orders: *const fmi3Int32, value: *mut fmi3Float64, n_values: size_t) = GetOutputDerivatives,
                log("vr={}, orders={}", show(vr, nvr), show(orders, nvr)),
                |i| i.output_derivatives3(slice(vr, nvr, "valueReferences")?, slice(orders, nvr, "orders")?, slice_mut(value, nvr.min(n_values), "values")?, n_values));
            entry!($model; reentrant fmi3DoStep(c, current_communication_point: fmi3Float64, communication_step_size: fmi3Float64, no_set_prior: fmi3Boolean, event_handling_needed: *mut fmi3Boolean, terminate_simulation: *mut fmi3Boolean, early_return: *mut fmi3Boolean, last_successful_time: *mut fmi3Float64) = DoStep,
                log("current_communication_point={current_communication_point:?}, communication_step_size={communication_step_size:?}, no_set_fmu_state_prior_to_current_point={no_set_prior:?}"),
                |h| boundary::do_step(h, current_communication_point, communication_step_size, boundary::StepReport {
                    event_handling_needed: out(event_handling_needed, "eventHandlingNeeded")?,
                    terminate_simulation: out(terminate_simulation, "terminateSimulation")?,
                    early_return: out(early_return, "earlyReturn")?,
                    last_successful_time: out(last_successful_time, "lastSuccessfulTime")?,
                }));

            $crate::fmi3_not_offered! { $model;
                fmi3GetClock(vr: *const fmi3ValueReference, nvr: size_t, value: *mut fmi3Clock) = GetClock;
                fmi3SetClock(vr: *const fmi3ValueReference, nvr: size_t, value: *const fmi3Clock) = SetClock;
                fmi3GetNumberOfVariableDependencies(vr: fmi3ValueReference, n: *mut size_t) = GetNumberOfVariableDependencies;
                fmi3GetVariableDependencies(dependent: fmi3ValueReference, element_indices_of_dependent: *mut size_t, independents: *mut fmi3ValueReference, element_indices_of_independents: *mut size_t, kinds: *mut fmi3DependencyKind, n: size_t) = GetVariableDependencies;
                fmi3EnterConfigurationMode() = EnterConfigurationMode;
                fmi3ExitConfigurationMode() = ExitConfigurationMode;
                fmi3GetIntervalDecimal(vr: *const fmi3ValueReference, nvr: size_t, intervals: *mut fmi3Float64, qualifiers: *mut fmi3IntervalQualifier) = GetIntervalDecimal;
                fmi3GetIntervalFraction(vr: *const fmi3ValueReference, nvr: size_t, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64, qualifiers: *mut fmi3IntervalQualifier) = GetIntervalFraction;
                fmi3GetShiftDecimal(vr: *const fmi3ValueReference, nvr: size_t, shifts: *mut fmi3Float64) = GetShiftDecimal;
                fmi3GetShiftFraction(vr: *const fmi3ValueReference, nvr: size_t, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64) = GetShiftFraction;
                fmi3SetIntervalDecimal(vr: *const fmi3ValueReference, nvr: size_t, intervals: *const fmi3Float64) = SetIntervalDecimal;
                fmi3SetIntervalFraction(vr: *const fmi3ValueReference, nvr: size_t, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64) = SetIntervalFraction;
                fmi3SetShiftDecimal(vr: *const fmi3ValueReference, nvr: size_t, shifts: *const fmi3Float64) = SetShiftDecimal;
                fmi3SetShiftFraction(vr: *const fmi3ValueReference, nvr: size_t, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64) = SetShiftFraction;
                fmi3ActivateModelPartition(clock: fmi3ValueReference, activation_time: fmi3Float64) = ActivateModelPartition;
            }
        }
    };
}
