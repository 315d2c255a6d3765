//! `InvertedPendulum.fmu`: the nonlinear inverted pendulum on a cart of the
//! CTMS tutorial as an FMI 2.0 FMU (Co-Simulation, integrating itself, and
//! Model Exchange).
//!
//! The layers, each knowing only the one below it:
//!
//! - [`pendulum`]: the physics (pure Rust, no FFI, no FMI);
//! - [`fmu`]: the pendulum's FMU: its variables, bound to the physics;
//! - `documentation` and `experiment` (with the feature `describe`):
//!   the FMU's documentation page, its picture, and the reference files of
//!   the tutorial's experiment, which `src/bin/` prints for build-fmu with
//!   the model description;
//! - the FMI 2.0 runtime (crate `fmu-runtime`): the instance and its state
//!   machine, FMU states, logging, the C boundary, and the integrators.
//!
//! The C API is exported by the one line at the bottom of this file.
//!
//! # The runtime's API is sound
//!
//! Safe code cannot reach the C boundary's raw pointers: the functions the
//! export macro calls take them as `unsafe fn` (so a crate that forbids
//! `unsafe` cannot call them with the pointer 64), and everything else of
//! the boundary is private to the runtime.
//!
//! ```compile_fail,E0133
//! #![forbid(unsafe_code)]
//! use inverted_pendulum::fmu::InvertedPendulum;
//! fmu_runtime::__private::fmi2::free_instance::<InvertedPendulum>(64 as *mut std::ffi::c_void);
//! ```
//!
//! ```compile_fail,E0133
//! #![forbid(unsafe_code)]
//! use fmu_runtime::__private::fmi2::{Call, Status, call};
//! use inverted_pendulum::fmu::InvertedPendulum;
//! call::<InvertedPendulum>(64 as *mut std::ffi::c_void, Call::Reset, String::new, |_| {
//!     Ok(Status::Ok)
//! });
//! ```
//!
//! ```compile_fail,E0603
//! // The instance, the FMU-state format and the state table are not public.
//! use fmu_runtime::snapshot;
//! ```

#[cfg(feature = "describe")]
pub mod documentation;
#[cfg(feature = "describe")]
pub mod experiment;
pub mod fmu;
pub mod pendulum;

fmu_runtime::export_fmi2!(fmu::InvertedPendulum);
fmu_runtime::export_fmi3!(fmu::InvertedPendulum);
