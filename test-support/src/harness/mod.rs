//! The tests' importer, for FMI 2.0 ([`fmi2`]) and FMI 3.0 ([`fmi3`]) side
//! by side: an FMU as an importer holds it after loading it (the table of
//! its functions and its parsed `modelDescription.xml`), and an owner of one
//! instance whose methods are one C call each, through that table only.
//!
//! What both versions share is here: the loaded FMU ([`Loaded`]), the
//! function-table macro, the shared library ([`SharedLibrary`]), the FMU
//! states alive, the model-description reader's walk over the XML, the
//! serialized state's frame ([`blob`]) and the tests' case runner
//! ([`check_each`], [`Rng`]).

pub mod blob;
mod cases;
pub mod fmi2;
pub mod fmi3;
mod function_table;
mod library;
mod loaded;
mod logged;
mod states;
mod xml;

pub use cases::{Rng, check_each};
pub use library::SharedLibrary;
pub use loaded::{Description, Loaded};
