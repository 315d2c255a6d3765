//! `InvertedPendulum.fmu`: the nonlinear inverted pendulum on a cart of the
//! CTMS tutorial as an FMU of FMI 2.0 and FMI 3.0 in one binary
//! (Co-Simulation, integrating itself, and Model Exchange).
//!
//! The layers, each knowing only the one below it:
//!
//! - [`pendulum`]: the physics (pure Rust, no FFI, no FMI);
//! - [`fmu`]: the pendulum's FMU: its variables, bound to the physics;
//! - the FMU's documentation page, its picture and the reference files of
//!   the tutorial's experiment are not in the library: the example
//!   `describe-inverted-pendulum` prints them for build-fmu with the model
//!   descriptions;
//! - the FMI runtime (crate `fmu-runtime`): for each of FMI 2.0 and FMI 3.0
//!   the instance's state machine, FMU states, logging and the C boundary,
//!   and the integrators both share.
//!
//! The C API of both versions is exported by the two lines at the bottom of
//! this file.
//!
//! The runtime's API is sound: safe code cannot reach the C boundary's raw
//! pointers (the functions the export macros call take them as `unsafe fn`,
//! and everything else of the boundary is private to the runtime). The
//! compile-fail tests of `runtime/tests/soundness.rs` show it, each against
//! the compiler's message.

pub mod fmu;
pub mod pendulum;

fmu_runtime::export_fmi2!(fmu::InvertedPendulum);
fmu_runtime::export_fmi3!(fmu::InvertedPendulum);
