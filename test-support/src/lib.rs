//! What the workspace's tests share.
//!
//! - [`reference`](mod@reference): the pendulum's equations written again, independently of
//!   the FMU's code, and the tutorial's experiment integrated with them (the
//!   reference result the FMU ships, and the tests' reference).
//! - `harness` (feature `harness`): the tests' importer, which drives any
//!   FMU of this workspace through its exported C API only; [`mod@bench`]: the
//!   benchmarks' clock and side-by-side rounds.

#[cfg(feature = "harness")]
pub mod bench;
#[cfg(feature = "harness")]
pub mod harness;
pub mod reference;
