//! What the calls of FMI 2.0 alone do to an instance: instantiation,
//! setting up the experiment, initialization; those of one interface only
//! are in [`co_simulation`] and [`model_exchange`]. The calls both versions
//! share are in [`crate::instance`].

mod co_simulation;
mod model_exchange;

use std::ffi::{CString, c_int};
use std::panic::catch_unwind;
use std::ptr;

use super::c_types::*;
use super::sink::Fmi2Sink;
use super::states::MachineState;
use super::{Fmi2, Instance};
use crate::boundary::string;
use crate::declarations::with_model_description;
use crate::logging::{Category, Logger};
use crate::model::FmuModel;
use crate::reentry::leak;
use crate::status::{CallResult, Refusal, Status};
use crate::version::Interface;

/// `fmi2Instantiate`: NULL after logging why, on any refusal.
///
/// # Safety
/// The arguments follow the FMI 2.0 contract: each pointer is NULL or valid
/// for the duration of the call.
pub unsafe fn instantiate<M: FmuModel>(
    instance_name: fmi2String,
    fmu_type: c_int,
    guid: fmi2String,
    functions: *const fmi2CallbackFunctions,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let made = catch_unwind(|| {
        if functions.is_null() || !functions.is_aligned() {
            return ptr::null_mut(); // no logger to say why
        }
        // SAFETY: non-NULL and aligned; the importer passes a valid struct,
        // copied here because it is only valid during this call.
        let callbacks = unsafe { *functions };
        // SAFETY: NULL or a NUL-terminated string valid during this call.
        let name = unsafe { string(instance_name, "instanceName") }
            .ok()
            .unwrap_or("");
        let sink = callbacks.logger.map(|callback| Fmi2Sink {
            callback,
            environment: callbacks.component_environment,
            instance_name: CString::new(name).unwrap_or_default(),
        });
        let logger = Logger::new(sink, logging_on != fmi2False);
        // SAFETY: as for instanceName.
        let guid = unsafe { string(guid, "fmuGUID") };
        match admit::<M>(name, fmu_type, guid) {
            Ok((interface, guid_bytes)) => {
                let instance = Instance::<M>::new(logger, interface, guid_bytes, ());
                instance
                    .logger
                    .event(|| format!("instantiated {} for {interface}", M::INFO.model_identifier));
                leak(instance)
            }
            Err(why) => {
                logger.log(
                    Status::Error,
                    Category::StatusError,
                    &format!("fmi2Instantiate: {}", why.message),
                );
                ptr::null_mut()
            }
        }
    });
    made.unwrap_or(ptr::null_mut())
}

/// Whether an instance may be made: a name, an interface this FMU offers,
/// and the GUID of this binary's model description. Gives the interface and
/// the GUID's bytes.
fn admit<M: FmuModel>(
    name: &str,
    fmu_type: c_int,
    guid: Result<&str, Refusal>,
) -> Result<(Interface, [u8; 16]), Refusal> {
    if name.is_empty() {
        return Err(Refusal::error("instanceName is NULL or empty"));
    }
    let interface = match fmu_type {
        t if t == fmi2CoSimulation => Interface::CoSimulation,
        t if t == fmi2ModelExchange && M::INFO.model_exchange.is_some() => Interface::ModelExchange,
        _ => {
            return Err(Refusal::error(format!(
                "fmuType {fmu_type} ({}) is not offered by {}",
                if fmu_type == fmi2ModelExchange {
                    "Model Exchange"
                } else {
                    "not an fmi2Type"
                },
                M::INFO.model_identifier
            )));
        }
    };
    let (ours, bytes) = with_model_description::<M, _>(|md| (md.guid(), md.guid_bytes()));
    match guid? {
        g if g == ours => Ok((interface, bytes)),
        g => Err(Refusal::error(format!(
            "fmuGUID {g} does not match this binary's {ours}: the model description is not the one this binary was built with"
        ))),
    }
}

impl<M: FmuModel> crate::instance::Instance<M, Fmi2> {
    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> CallResult {
        self.experiment("fmi2SetupExperiment", tolerance, start_time, stop_time)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> CallResult {
        self.state = MachineState::InitializationMode;
        self.logger.event(|| "entered initialization mode".into());
        Ok(Status::Ok)
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> CallResult {
        self.initialized(match self.interface {
            Interface::CoSimulation => MachineState::StepComplete,
            Interface::ModelExchange => MachineState::EventMode,
        })
    }
}
