//! The tests' FMI 3.0 importer: an FMU as an importer holds it after
//! loading it ([`LoadedFmu3`]: the table of its 75 functions and its parsed
//! FMI 3.0 `modelDescription.xml`), and an owner of one instance ([`Fmu3`])
//! whose methods are one C call each, through that table only. The
//! callbacks (a plain logger, the intermediate update) are in
//! [`callbacks`].

pub mod callbacks;
mod functions;
pub mod model_description;

use std::ffi::{CStr, CString};
use std::ptr;

use fmu_runtime::FmuModel;
pub use fmu_runtime::c_types::fmi3::*;

pub use callbacks::{Env3, OnUpdate, Record3, Reply, Update, UpdateArgs};
pub use functions::Fmi3Functions;
pub use model_description::ModelDescription3;

use super::loaded::{Description, Loaded};
use super::logged::{Logged, errors, experiment};
use fmi3Status::*;

/// An FMU as an importer has it loaded: its functions and its FMI 3.0
/// model description.
pub type LoadedFmu3 = Loaded<Fmi3Functions, ModelDescription3>;

impl Description for ModelDescription3 {
    fn parse(xml: &str) -> Self {
        ModelDescription3::parse(xml)
    }

    fn xml_of<M: FmuModel>() -> String {
        fmu_runtime::with_fmi3_model_description::<M, _>(|md| md.to_xml("2026-01-01T00:00:00Z"))
    }

    fn token(&self) -> &str {
        &self.instantiation_token
    }

    fn vr(&self, name: &str) -> u32 {
        self.variable(name).value_reference
    }
}

/// The arguments all the instantiate functions of FMI 3.0 take.
struct InstantiateArgs {
    name: fmi3String,
    token: fmi3String,
    /// `resourcePath`.
    path: fmi3String,
    visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    logger: Option<fmi3LogMessageCallback>,
}

/// The Co-Simulation arguments of `fmi3InstantiateCoSimulation`.
#[derive(Default)]
pub struct CsOptions {
    pub logging_on: bool,
    pub event_mode_used: bool,
    pub early_return_allowed: bool,
    /// `requiredIntermediateVariables`.
    pub required: Vec<u32>,
    /// The intermediate-update callback is given when this is `Some`; the
    /// closure runs inside it.
    pub on_update: Option<OnUpdate>,
}

impl LoadedFmu3 {
    pub fn token(&self) -> &CStr {
        &self.token
    }

    /// `fmi3InstantiateCoSimulation` with the right token and the
    /// recording callbacks; on NULL, the environment with the log of the
    /// refusal.
    pub fn co_simulation_with(
        &'static self,
        name: &str,
        options: CsOptions,
    ) -> Result<Fmu3, Box<Env3>> {
        let callback = options
            .on_update
            .is_some()
            .then_some(callbacks::intermediate_update as fmi3IntermediateUpdateCallback);
        self.instantiate(name, options.logging_on, options.on_update, |a| {
            // SAFETY: as for `instantiate`; `required` holds as many value
            // references as passed.
            unsafe {
                (self.functions.fmi3InstantiateCoSimulation)(
                    a.name,
                    a.token,
                    a.path,
                    a.visible,
                    a.logging_on,
                    options.event_mode_used as fmi3Boolean,
                    options.early_return_allowed as fmi3Boolean,
                    options.required.as_ptr(),
                    options.required.len(),
                    a.env,
                    a.logger,
                    callback,
                )
            }
        })
    }

    /// `fmi3InstantiateModelExchange` with the right token and the
    /// recording logger.
    pub fn model_exchange_with(
        &'static self,
        name: &str,
        logging_on: bool,
    ) -> Result<Fmu3, Box<Env3>> {
        self.instantiate(name, logging_on, None, |a| {
            let me = self.functions.fmi3InstantiateModelExchange;
            // SAFETY: as for `instantiate`.
            unsafe {
                me(
                    a.name,
                    a.token,
                    a.path,
                    a.visible,
                    a.logging_on,
                    a.env,
                    a.logger,
                )
            }
        })
    }

    /// The instance that `call` returns given the arguments every
    /// instantiate function takes (a fresh recording environment with
    /// `on_update`, the right token, no resources, not visible, logging
    /// `logging_on`, the recording logger), owned; on NULL, the
    /// environment with the log of the refusal. The pointers stay valid during `call`, and the
    /// environment, boxed so that it does not move, outlives the instance
    /// (`Fmu3` frees the instance before its fields drop).
    fn instantiate(
        &'static self,
        name: &str,
        logging_on: bool,
        on_update: Option<OnUpdate>,
        call: impl FnOnce(InstantiateArgs) -> fmi3Instance,
    ) -> Result<Fmu3, Box<Env3>> {
        let env = Box::new(Env3::default());
        env.on_update(on_update);
        let name = CString::new(name).expect("a name without NUL");
        let c = call(InstantiateArgs {
            name: name.as_ptr(),
            token: self.token.as_ptr(),
            path: ptr::null(),
            visible: fmi3False,
            logging_on: logging_on.into(),
            env: env.as_environment(),
            logger: Some(callbacks::log_message),
        });
        self.own(c, env, name)
    }

    fn own(
        &'static self,
        c: fmi3Instance,
        env: Box<Env3>,
        name: CString,
    ) -> Result<Fmu3, Box<Env3>> {
        if c.is_null() {
            return Err(env);
        }
        env.set_instance(c);
        Ok(Fmu3 {
            loaded: self,
            c,
            env,
            name,
        })
    }

    /// A Co-Simulation instance with logging on and no options; panics on
    /// NULL.
    pub fn co_simulation(&'static self, name: &str) -> Fmu3 {
        let options = CsOptions {
            logging_on: true,
            ..CsOptions::default()
        };
        self.co_simulation_with(name, options)
            .unwrap_or_else(|env| panic!("fmi3InstantiateCoSimulation: NULL: {:?}", env.records()))
    }

    /// A Model Exchange instance with logging on; panics on NULL.
    pub fn model_exchange(&'static self, name: &str) -> Fmu3 {
        self.model_exchange_with(name, true)
            .unwrap_or_else(|env| panic!("fmi3InstantiateModelExchange: NULL: {:?}", env.records()))
    }
}

impl Logged for Record3 {
    fn is_error(&self) -> bool {
        self.status == fmi3Error
    }

    fn into_message(self) -> String {
        self.message
    }
}

/// One FMU instance, freed on drop; every method is one C call.
pub struct Fmu3 {
    pub loaded: &'static LoadedFmu3,
    pub c: fmi3Instance,
    /// Boxed so its address (the instance environment) never moves.
    pub env: Box<Env3>,
    pub name: CString,
}

impl Drop for Fmu3 {
    fn drop(&mut self) {
        self.loaded.states.forget_instance(self.c);
        // SAFETY: `c` came from an instantiate function and is freed once.
        unsafe { (self.api().fmi3FreeInstance)(self.c) };
    }
}

/// What `fmi3DoStep` says besides its status.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    pub event_handling_needed: bool,
    pub terminate_simulation: bool,
    pub early_return: bool,
    /// s
    pub last_successful_time: f64,
}

/// What `fmi3UpdateDiscreteStates` says besides its status.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscreteStates {
    pub need_update: bool,
    pub terminate_simulation: bool,
    pub nominals_changed: bool,
    pub values_changed: bool,
    /// s, when defined.
    pub next_event_time: Option<f64>,
}

/// A boolean output the FMU must overwrite (neither 0 nor 1 before).
const POISON: fmi3Boolean = 0x55;

fn flag(b: fmi3Boolean) -> bool {
    assert!(b == 0 || b == 1, "an fmi3Boolean output left at {b:#x}");
    b == 1
}

mod calls;
