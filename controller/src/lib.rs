//! `StateFeedback.fmu`: the state-feedback controller of the CTMS tutorial
//! "Inverted Pendulum: State-Space Methods for Controller Design", built on
//! the same FMI runtime as the pendulum.
//!
//! - [`law`]: the control law (pure Rust);
//! - [`fmu`]: its variables, bound to the law;
//! - [`documentation`] (with the feature `describe`): its documentation
//!   page and picture, which `src/bin/` prints for build-fmu.

#[cfg(feature = "describe")]
pub mod documentation;
pub mod fmu;
pub mod law;

fmu_runtime::export_fmi2!(fmu::StateFeedback);
fmu_runtime::export_fmi3!(fmu::StateFeedback);
