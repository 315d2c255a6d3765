//! What most models take as it is: no continuous states, and a
//! [`ModelInfo`] with everything this runtime implements.

use fmu_model_description::{DefaultExperiment, ModelInfo, si};

/// The state vector of a model without continuous states.
pub type NoStates = nalgebra::SVector<f64, 0>;

/// The [`ModelInfo`] of a model called `name` (also its
/// `modelIdentifier`, so a C identifier), described by `description`:
/// Co-Simulation and Model Exchange of both FMI versions with every
/// capability of this runtime ([`crate::capabilities`]), the log categories
/// [`crate::LOG_CATEGORIES`], the unit `s` (of `time`) only, no enumeration
/// types, and a default experiment from 0 to 10 s at tolerance 1e-6 in
/// steps of 0.01 s; no version and no license ([`model_info!`](crate::model_info!) adds the
/// package's). A model changes what differs with struct update syntax:
///
/// ```
/// use fmu_model_description::{DefaultExperiment, ModelInfo};
/// const INFO: ModelInfo = ModelInfo {
///     version: "1.0",
///     model_exchange: None,
///     fmi3_model_exchange: None,
///     default_experiment: DefaultExperiment::new(0.0, 20.0, 1e-8, 1e-2),
///     ..fmu_runtime::model_info("VanDerPol", "Van der Pol oscillator")
/// };
/// assert_eq!(INFO.model_identifier, "VanDerPol");
/// ```
pub const fn model_info(name: &'static str, description: &'static str) -> ModelInfo {
    ModelInfo {
        model_name: name,
        model_identifier: name,
        description,
        author: "",
        version: "",
        copyright: "",
        license: "",
        generation_tool: concat!("fmu-runtime (Rust) ", env!("CARGO_PKG_VERSION")),
        model_exchange: Some(crate::capabilities::MODEL_EXCHANGE),
        co_simulation: crate::capabilities::CO_SIMULATION,
        fmi3_model_exchange: Some(crate::capabilities::FMI3_MODEL_EXCHANGE),
        fmi3_co_simulation: crate::capabilities::FMI3_CO_SIMULATION,
        units: &[si::S],
        enumeration_types: &[],
        log_categories: crate::LOG_CATEGORIES,
        default_experiment: DefaultExperiment::new(0.0, 10.0, 1e-6, 1e-2),
    }
}

/// [`model_info()`] with the calling package's `version` and `license`, as
/// its `Cargo.toml` declares them (read where the macro is used):
///
/// ```
/// const INFO: fmu_runtime::ModelInfo = fmu_runtime::model_info!("Decay", "exponential decay");
/// assert_eq!(INFO.version, env!("CARGO_PKG_VERSION"));
/// ```
#[macro_export]
macro_rules! model_info {
    ($name:expr, $description:expr $(,)?) => {
        $crate::ModelInfo {
            version: env!("CARGO_PKG_VERSION"),
            license: env!("CARGO_PKG_LICENSE"),
            ..$crate::model_info($name, $description)
        }
    };
}
