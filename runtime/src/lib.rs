//! The FMI runtime shared by this workspace's FMUs: the whole C API of FMI
//! 2.0 and FMI 3.0 (Model Exchange and Co-Simulation) from one binary,
//! generic over a model ([`FmuModel`]). A model crate declares its variables
//! and its equations, and exports the C API of each version with one line,
//! `fmu_runtime::export_fmi2!(MyModel);` and `fmu_runtime::export_fmi3!(MyModel);`.
//!
//! What a model crate uses:
//!
//! - [`FmuModel`], [`Variable`], [`Access`]: the trait and the variable list
//!   (each variable declared once, with its accessors and partials);
//! - [`solver`]: the integrators a model's parameters select from;
//! - [`capabilities`] and [`LOG_CATEGORIES`] for its [`ModelInfo`]
//!   (re-exported from the model description crate with the declarations);
//! - [`check_declarations`], [`scalar_variables`],
//!   [`with_model_description`] and [`with_fmi3_model_description`] for its
//!   tests, documentation and describe example;
//! - [`model_info!`] (the function [`model_info()`] without the package's
//!   version and license) and [`NoStates`]: the defaults most models take;
//! - [`export_fmi2!`] and [`export_fmi3!`] for its `cdylib`.
//!
//! # Writing a model
//!
//! A model is a struct that holds its parameters, inputs and states, its
//! variables (each declared once, with its accessors), and its equations;
//! [`model_info!`] and the trait's defaults give the rest (a model without
//! states writes `type State = NoStates;` and no equations). The complete
//! example, the Van der Pol oscillator of the Reference FMUs packaged by
//! build-fmu, is `models/vanderpol/src/lib.rs`; exponential decay
//! in a few lines:
//!
//! ```
//! use fmu_model_description::{ModelInfo, ScalarVariable as Sv};
//! use fmu_runtime::{FmuModel, Variable};
//! use nalgebra::Vector1;
//!
//! /// `der(x) = -k x`.
//! #[derive(Debug, Clone)]
//! pub struct Decay {
//!     x: Vector1<f64>,
//!     k: f64,
//! }
//!
//! type V = Variable<Decay>;
//!
//! impl FmuModel for Decay {
//!     type State = Vector1<f64>;
//!     const INFO: ModelInfo = fmu_runtime::model_info!("Decay", "exponential decay");
//!     // Value references 1, 2, 3 (0 is time); partials by the states.
//!     const VARIABLES: &'static [V] = &[
//!         V::state::<0>(Sv::real("x", "the decaying quantity").start(1.0)),
//!         V::derivative::<0>(Sv::real("der(x)", "dx/dt").derivative_of("x"))
//!             .with_partials(|s, d| d[0] = -s.k),
//!         V::real(Sv::real("k", "rate").fixed_parameter().start(1.0), |s| s.k, Some(|s, v| s.k = v)),
//!     ];
//!     fn new() -> Self {
//!         Self { x: Vector1::new(1.0), k: 1.0 }
//!     }
//!     fn states(&self) -> Vector1<f64> {
//!         self.x
//!     }
//!     fn set_states(&mut self, x: &Vector1<f64>) {
//!         self.x = *x;
//!     }
//!     fn derivatives(&self, _t: f64, x: &Vector1<f64>) -> Vector1<f64> {
//!         -self.k * x
//!     }
//! }
//!
//! // The C API of both versions, for the crate's cdylib.
//! fmu_runtime::export_fmi2!(Decay);
//! fmu_runtime::export_fmi3!(Decay);
//!
//! fn main() {
//!     // What the describe example checks before it writes the XML.
//!     fmu_runtime::check_declarations::<Decay>().unwrap();
//!     let xml = Decay::model_description_xml("2026-01-01T00:00:00Z");
//!     assert!(xml.contains(r#"name="der(x)""#));
//! }
//! ```
//!
//! build-fmu packages every workspace package that has a
//! `[package.metadata.fmu]` table, a `cdylib` and an example
//! `describe-<package>` (`fmu_describe::run`, with `fmu-describe` a
//! dev-dependency).
//!
//! [`c_types`] are the C types of the FMI headers, each version's under its
//! name ([`c_types::fmi2`], [`c_types::fmi3`]), for importers written in
//! Rust (this workspace's tests).
//!
//! Inside, from the inside out: the integrators ([`solver`]), the
//! simulation both FMI versions share (the model, time, inputs that move
//! over a step, the Co-Simulation step), the FMU-state format, then what
//! the two versions' layers share (the instance, the logger, the C boundary
//! with its panic barrier and pointer checks, the re-entrancy guard, the
//! entry-point macros), and beside it one layer per version, FMI 2.0 and
//! FMI 3.0 alike: its state machine with the one table of allowed calls,
//! what its calls do to an instance, its log sink, its C types and its
//! `extern "C"` functions.
//!
//! Choices where the standard leaves room, and what importers expect (said
//! here for FMI 2.0; where FMI 3.0 differs, its layer says so, and
//! docs/fmi-behaviour.md has both):
//!
//! - A refused call (misuse, bad argument) returns `fmi2Error` with a log
//!   message and leaves the instance as it was, so it stays usable; only an
//!   internal error (a caught panic) moves it to the `error` state.
//! - Inputs may be set in the `instantiated` state too (their start value),
//!   as fmpy does.
//! - After a failed step (`fmi2Discard`), `fmi2Terminated` is `true`: the
//!   slave cannot continue from there, and `fmi2LastSuccessfulTime` says
//!   where it stopped. `fmi2SetFMUstate` or `fmi2Reset` start over.
//! - The memory callbacks are not used (`canNotUseMemoryManagementFunctions`).
//! - A NULL logger is accepted: the instance then logs nothing.

#![warn(missing_docs)]

mod boundary;
pub mod c_types;
mod declarations;
mod defaults;
mod export;
mod fmi2;
mod fmi3;
mod fmu_state;
mod input;
mod instance;
mod logging;
mod model;
mod reentry;
mod simulation;
mod snapshot;
pub mod solver;
mod status;
#[cfg(test)]
mod test_model;
mod version;

pub use declarations::{
    check_declarations, scalar_variables, with_fmi3_model_description, with_model_description,
};
pub use defaults::{NoStates, model_info};
pub use fmu_model_description::ModelInfo;
pub use logging::LOG_CATEGORIES;
pub use model::{Access, FmuModel, Variable};

/// What this runtime implements, as model-description capability flags.
/// A model takes these, and may only switch features off (for example
/// `max_output_derivative_order: 1` when its outputs are not linear in the
/// states and inputs, or no Model Exchange).
pub mod capabilities {
    use fmu_model_description::{
        CoSimulationCapabilities, Fmi3CoSimulationCapabilities, Fmi3ModelExchangeCapabilities,
        ModelExchangeCapabilities,
    };

    /// FMI 2.0 Co-Simulation: variable steps, interpolated inputs, output derivatives up to order
    /// 2, FMU states, directional derivatives.
    pub const CO_SIMULATION: CoSimulationCapabilities = CoSimulationCapabilities {
        needs_execution_tool: false,
        can_handle_variable_communication_step_size: true,
        can_interpolate_inputs: true,
        max_output_derivative_order: 2,
        can_run_asynchronuously: false,
        can_be_instantiated_only_once_per_process: false,
        can_not_use_memory_management_functions: true,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: true,
    };

    /// FMI 2.0 Model Exchange: FMU states, directional derivatives; `fmi2CompletedIntegratorStep`
    /// is not needed.
    pub const MODEL_EXCHANGE: ModelExchangeCapabilities = ModelExchangeCapabilities {
        needs_execution_tool: false,
        completed_integrator_step_not_needed: true,
        can_be_instantiated_only_once_per_process: false,
        can_not_use_memory_management_functions: true,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: true,
    };

    /// The attributes that `<ModelExchange>` and `<CoSimulation>` of FMI 3.0
    /// share, set alike for both, and `$ty`'s own ones.
    macro_rules! fmi3_capabilities {
        ($ty:ident { $($field:ident: $value:expr,)* }) => {
            $ty {
                needs_execution_tool: false,
                can_be_instantiated_only_once_per_process: false,
                can_get_and_set_fmu_state: true,
                can_serialize_fmu_state: true,
                provides_directional_derivatives: true,
                provides_adjoint_derivatives: true,
                provides_per_element_dependencies: false,
                $($field: $value,)*
            }
        };
    }

    /// FMI 3.0 Co-Simulation: event mode, early return (also when the
    /// intermediate-update callback asks for it), intermediate update
    /// (outputs readable inside the callback), directional and adjoint
    /// derivatives, FMU states, variable steps, output derivatives up to
    /// order 2.
    pub const FMI3_CO_SIMULATION: Fmi3CoSimulationCapabilities = fmi3_capabilities! {
        Fmi3CoSimulationCapabilities {
            can_handle_variable_communication_step_size: true,
            max_output_derivative_order: 2,
            recommended_intermediate_input_smoothness: 0,
            provides_intermediate_update: true,
            might_return_early_from_do_step: true,
            can_return_early_after_intermediate_update: true,
            has_event_mode: true,
            provides_evaluate_discrete_states: false,
        }
    };

    /// FMI 3.0 Model Exchange: directional and adjoint derivatives, FMU
    /// states; `fmi3CompletedIntegratorStep` is not needed.
    pub const FMI3_MODEL_EXCHANGE: Fmi3ModelExchangeCapabilities = fmi3_capabilities! {
        Fmi3ModelExchangeCapabilities {
            needs_completed_integrator_step: false,
            provides_evaluate_discrete_states: false,
        }
    };
}

/// What `export_fmi2!` and `export_fmi3!` expand to calls of; not an API.
#[doc(hidden)]
pub mod __private {
    pub use crate::logging::Sink;
    pub use crate::model::Phase;
    pub use crate::snapshot::MachineCode;
    pub use crate::version::{Belongs, Call, Interface, State, Version};

    pub mod fmi2 {
        pub use crate::boundary::*;
        pub use crate::fmi2::instance::instantiate;
        pub use crate::fmi2::states::Call;
        pub use crate::fmi2::{Fmi2, TYPES_PLATFORM, VERSION};
        pub use crate::fmu_state::*;
        pub use crate::instance::Instance;
        pub use crate::reentry::free_instance;
        pub use crate::simulation::values::Scalar;
        pub use crate::status::{CallResult, Status};
    }

    pub mod fmi3 {
        pub use crate::boundary::*;
        pub use crate::fmi3::instance::co_simulation::{StepReport, do_step};
        pub use crate::fmi3::instance::{
            Common, Kind, Product, co_simulation_options, instantiate, refuse_scheduled_execution,
        };
        pub use crate::fmi3::states::Call;
        pub use crate::fmi3::{Fmi3, VERSION};
        pub use crate::fmu_state::*;
        pub use crate::instance::Instance;
        pub use crate::reentry::free_instance;
        pub use crate::status::{CallResult, Status};
        pub use crate::version::Interface;
    }
}
