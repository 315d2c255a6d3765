//! The model description of an FMU, declared once in Rust and written, from
//! the same declarations, for FMI 2.0 ([`fmi2`]) and FMI 3.0 ([`fmi3`]).
//!
//! An FMU's interface is written down exactly once, as a [`ModelInfo`] and a
//! list of [`ScalarVariable`]s (a [`ModelDescription`]). Everything else is
//! derived from that one list:
//!
//! - the value reference of a variable is its index in the list (so the
//!   binary's dispatch and the XML cannot disagree),
//! - `modelDescription.xml` of either version, including the
//!   `ModelStructure` that the standard's rules imply ([`fmi2::structure`],
//!   [`fmi3::structure`]),
//! - the identity, a name-based UUID of the interface text: the FMI 2.0
//!   GUID ([`ModelDescription::guid`]) and the FMI 3.0
//!   `instantiationToken` ([`Fmi3Description::instantiation_token`]);
//!   change any variable and both change.
//!
//! [`ModelDescription::check`] and [`Fmi3Description::check`] enforce each
//! standard's rules on the declarations (unique names, one independent
//! variable, start values where they are required and only there, known
//! units and types).
//!
//! The layout: the two versions side by side, each with its rules,
//! `ModelStructure` and XML (`fmi2/`, `fmi3/`), beside what they share: the
//! declarations, the SI units ([`si`]), the rules both versions set alike
//! (`rules.rs`), the document's skeleton (`document.rs`) and the XML writer
//! (`writer.rs`).
//!
//! This crate knows nothing of any particular model and nothing of the C API.

#![warn(missing_docs)]

mod declarations;
mod document;
pub mod fmi2;
pub mod fmi3;
mod rules;
pub mod si;
mod writer;

pub use declarations::*;
pub use fmi3::Fmi3Description;
