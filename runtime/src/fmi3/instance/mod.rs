//! What the calls of FMI 3.0 alone do to an instance: instantiation (with
//! the Co-Simulation options), initialization, Event Mode and Step Mode;
//! getting and setting by FMI 3.0 type are in [`values`], the derivatives
//! with FMI 3.0's counts in [`derivatives`], the calls of one interface
//! only in [`co_simulation`] and [`model_exchange`]. The calls both
//! versions share are in [`crate::instance`].

pub(crate) mod co_simulation;
mod derivatives;
mod model_exchange;
mod values;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::ptr;

use fmu_model_description::Causality;

use super::c_types::*;
use super::sink::Fmi3Sink;
use super::states::MachineState;
use super::{Fmi3, Importer, Instance};
use crate::boundary::{slice, string};
use crate::declarations::{variable, with_fmi3_model_description};
use crate::logging::{Category, Logger, Sink};
use crate::model::FmuModel;
use crate::reentry::leak;
use crate::status::{CallResult, Refusal, Status};
use crate::version::Interface;

pub use derivatives::Product;
pub use values::Kind;
pub(crate) use values::bound_indicator_vr;

/// The importer's arguments to an instantiate function that every
/// interface has.
pub struct Common {
    /// `instanceName`.
    pub instance_name: fmi3String,
    /// `instantiationToken`.
    pub instantiation_token: fmi3String,
    /// `loggingOn`.
    pub logging_on: fmi3Boolean,
    /// `instanceEnvironment`, passed back to the callbacks.
    pub environment: fmi3InstanceEnvironment,
    /// `logMessage`.
    pub log_message: Option<fmi3LogMessageCallback>,
}

impl Common {
    /// The arguments in the order of the instantiate functions.
    pub fn new(
        instance_name: fmi3String,
        instantiation_token: fmi3String,
        logging_on: fmi3Boolean,
        environment: fmi3InstanceEnvironment,
        log_message: Option<fmi3LogMessageCallback>,
    ) -> Self {
        Common {
            instance_name,
            instantiation_token,
            logging_on,
            environment,
            log_message,
        }
    }
}

/// The logger of a new instance. With `loggingOn = fmi3False` the FMU may
/// not log (FMI 3.0.2, 2.3.1), yet a call that fails "must provide the
/// reason by calling logMessage" (2.3.1, logMessage): errors are logged
/// whatever the settings (as FMI 3.0.3 makes explicit), warnings, discards
/// and events only when switched on.
fn logger(common: &Common) -> Logger<Fmi3Sink> {
    let sink = common.log_message.map(|callback| Fmi3Sink {
        callback,
        environment: common.environment,
    });
    let on = common.logging_on != fmi3False;
    let mut logger = Logger::new(sink, on);
    if !on {
        // Known names: cannot fail.
        let _ = logger.set_debug_logging(false, &["logStatusWarning", "logStatusDiscard"]);
    }
    logger
}

/// `fmi3InstantiateCoSimulation`, `fmi3InstantiateModelExchange`: NULL
/// after logging why, on any refusal. `options` checks what only
/// Co-Simulation has.
///
/// # Safety
/// The arguments follow the FMI 3.0 contract: each pointer is NULL or valid
/// for the duration of the call.
pub unsafe fn instantiate<M: FmuModel>(
    common: Common,
    interface: Interface,
    options: impl FnOnce() -> Result<Importer, Refusal>,
) -> fmi3Instance {
    let made = catch_unwind(AssertUnwindSafe(|| {
        let logger = logger(&common);
        let function = match interface {
            Interface::CoSimulation => "fmi3InstantiateCoSimulation",
            Interface::ModelExchange => "fmi3InstantiateModelExchange",
        };
        // SAFETY: NULL or NUL-terminated strings valid during this call.
        let (name, token) = unsafe {
            (
                string(common.instance_name, "instanceName"),
                string(common.instantiation_token, "instantiationToken"),
            )
        };
        match admit::<M>(name, token, interface).and_then(|id| Ok((id, options()?))) {
            Ok((id, importer)) => {
                let instance = Instance::<M>::new(logger, interface, id, importer);
                instance
                    .logger
                    .event(|| format!("instantiated {} for {interface}", M::INFO.model_identifier));
                leak(instance)
            }
            Err(why) => {
                let message = format!("{function}: {}", why.message);
                logger.log(Status::Error, Category::StatusError, &message);
                ptr::null_mut()
            }
        }
    }));
    made.unwrap_or(ptr::null_mut())
}

/// `fmi3InstantiateScheduledExecution`: this FMU has no
/// `<ScheduledExecution>`, so NULL, with the reason logged if there is a
/// logger to say it to.
///
/// # Safety
/// `log_message`, if given, is a valid `fmi3LogMessageCallback`.
pub unsafe fn refuse_scheduled_execution(
    environment: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
) -> fmi3Instance {
    if let Some(callback) = log_message {
        let sink = Fmi3Sink {
            callback,
            environment,
        };
        let _ = catch_unwind(AssertUnwindSafe(|| {
            sink.emit(
                Status::Error,
                Category::StatusError,
                "fmi3InstantiateScheduledExecution: not offered by this FMU (its model description has no <ScheduledExecution>)",
            )
        }));
    }
    ptr::null_mut()
}

/// Whether an instance may be made: a name that is not blank, an interface
/// this FMU offers, and the instantiation token of this binary's model
/// description. Gives the token's bytes.
fn admit<M: FmuModel>(
    name: Result<&str, Refusal>,
    token: Result<&str, Refusal>,
    interface: Interface,
) -> Result<[u8; 16], Refusal> {
    if name?.trim().is_empty() {
        return Err(Refusal::error("instanceName is empty"));
    }
    if interface == Interface::ModelExchange && M::INFO.fmi3_model_exchange.is_none() {
        return Err(Refusal::error(format!(
            "{} offers no Model Exchange",
            M::INFO.model_identifier
        )));
    }
    let (ours, bytes) =
        with_fmi3_model_description::<M, _>(|md| (md.instantiation_token(), md.token_bytes()));
    match token? {
        t if t == ours => Ok(bytes),
        t => Err(Refusal::error(format!(
            "instantiationToken {t} does not match this binary's {ours}: the model description is not the one this binary was built with"
        ))),
    }
}

/// The Co-Simulation options of `fmi3InstantiateCoSimulation`, checked:
/// event mode needs `hasEventMode` ("otherwise the FMU must raise an
/// error", 2.3.1), the intermediate variables must be outputs, which the
/// model description declares `intermediateUpdate="true"`.
///
/// # Safety
/// `required` holds `n_required` value references, or is anything when
/// `n_required` is 0.
pub unsafe fn co_simulation_options<M: FmuModel>(
    event_mode_used: fmi3Boolean,
    early_return_allowed: fmi3Boolean,
    required: *const fmi3ValueReference,
    n_required: usize,
    environment: fmi3InstanceEnvironment,
    intermediate_update: Option<fmi3IntermediateUpdateCallback>,
) -> Result<Importer, Refusal> {
    if event_mode_used != fmi3False && !M::INFO.fmi3_co_simulation.has_event_mode {
        return Err(Refusal::error(
            "eventModeUsed = fmi3True, but this FMU has no Event Mode (hasEventMode=\"false\")",
        ));
    }
    // SAFETY: the caller's contract; `slice` checks NULL, alignment, length.
    let required = unsafe { slice(required, n_required, "requiredIntermediateVariables") }?;
    if let Some(&vr) = required
        .iter()
        .find(|&&vr| !variable::<M>(vr).is_some_and(|v| v.meta.causality == Causality::Output))
    {
        return Err(Refusal::error(format!(
            "requiredIntermediateVariables: value reference {vr} is not an output (only outputs are intermediateUpdate)"
        )));
    }
    Ok(Importer {
        event_mode_used: event_mode_used != fmi3False,
        early_return_allowed: early_return_allowed != fmi3False,
        intermediate_update: intermediate_update.map(|f| (f, environment)),
        intermediate_outputs: required.to_vec(),
    })
}

impl<M: FmuModel> crate::instance::Instance<M, Fmi3> {
    /// `fmi3EnterInitializationMode`.
    pub fn enter_initialization_mode(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> CallResult {
        let status = self.experiment(
            "fmi3EnterInitializationMode",
            tolerance,
            start_time,
            stop_time,
        )?;
        self.state = MachineState::InitializationMode;
        self.logger.event(|| "entered initialization mode".into());
        Ok(status)
    }

    /// `fmi3ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> CallResult {
        self.initialized(match self.interface {
            Interface::CoSimulation if !self.importer.event_mode_used => MachineState::StepMode,
            _ => MachineState::EventMode,
        })
    }

    /// `fmi3EnterEventMode`: from Continuous-Time Mode, or from Step Mode
    /// when the importer said it uses Event Mode.
    pub fn enter_event_mode(&mut self) -> CallResult {
        if self.interface == Interface::CoSimulation && !self.importer.event_mode_used {
            return Err(Refusal::error(
                "the instance was instantiated with eventModeUsed = false",
            ));
        }
        self.state = MachineState::EventMode;
        Ok(Status::Ok)
    }

    /// `fmi3UpdateDiscreteStates`: no discrete states and no time events;
    /// the bound reached is the end of the simulation.
    #[allow(clippy::too_many_arguments)]
    pub fn update_discrete_states(
        &mut self,
        discrete_states_need_update: &mut fmi3Boolean,
        terminate_simulation: &mut fmi3Boolean,
        nominals_changed: &mut fmi3Boolean,
        values_changed: &mut fmi3Boolean,
        next_event_time_defined: &mut fmi3Boolean,
        next_event_time: &mut f64,
    ) -> CallResult {
        let reached = self.bound_reached();
        if reached {
            let why = self.sim.model.bound_reached();
            self.log(
                Status::Ok,
                &format!("fmi3UpdateDiscreteStates: {why}: the simulation ends"),
            );
        }
        *discrete_states_need_update = fmi3False;
        *terminate_simulation = reached as fmi3Boolean;
        *nominals_changed = fmi3False;
        *values_changed = fmi3False;
        *next_event_time_defined = fmi3False;
        *next_event_time = 0.0;
        Ok(Status::Ok)
    }

    /// `fmi3EnterStepMode`: back to Step Mode after Event Mode.
    pub fn enter_step_mode(&mut self) -> CallResult {
        self.state = MachineState::StepMode;
        Ok(Status::Ok)
    }
}
