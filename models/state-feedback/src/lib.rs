//! `StateFeedback.fmu`: the state-feedback controller of the CTMS tutorial
//! "Inverted Pendulum: State-Space Methods for Controller Design", built on
//! the same FMI runtime as the pendulum.
//!
//! - [`law`]: the control law (pure Rust);
//! - [`fmu`]: its variables, bound to the law (everything else the
//!   runtime's defaults: no states, the default solver, no check beyond the
//!   declared limits).
//!
//! Its documentation page is generated from the declarations (the example
//! `describe-state-feedback` prints it for build-fmu).

pub mod fmu;
pub mod law;

fmu_runtime::export_fmi2!(fmu::StateFeedback);
fmu_runtime::export_fmi3!(fmu::StateFeedback);
