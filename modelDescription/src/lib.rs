//! The model description of an FMU, declared once in Rust, written for FMI
//! 2.0 and, from the same declarations, for FMI 3.0 ([`fmi3`]).
//!
//! An FMU's interface is written down exactly once, as a [`ModelInfo`] and a
//! list of [`ScalarVariable`]s. Everything else is derived from that one list:
//!
//! - the value reference of a variable is its index in the list (so the
//!   binary's dispatch and the XML cannot disagree),
//! - `modelDescription.xml` ([`ModelDescription::to_xml`]), including the
//!   `ModelStructure` that the standard's rules imply ([`structure`]),
//! - the GUID, a name-based UUID of the interface text
//!   ([`ModelDescription::guid`]): change any variable and the GUID changes.
//!
//! [`ModelDescription::check`] enforces the standard's rules on the
//! declarations (unique names, one independent variable, start values where
//! they are required and only there, known units and types).
//!
//! [`ModelDescription::fmi3`] is the same interface as FMI 3.0, with its own
//! rules, `ModelStructure`, XML and `instantiationToken`
//! ([`Fmi3Description`]).
//!
//! This crate knows nothing of any particular model and nothing of the C API.

#![warn(missing_docs)]

mod declarations;
mod document;
pub mod fmi3;
mod rules;
pub mod si;
pub mod structure;
mod xml;

pub use declarations::*;
pub use fmi3::Fmi3Description;
pub use rules::check;

/// A model's complete interface: its description and its variables.
///
/// The value reference of `variables[i]` is `i`.
#[derive(Debug, Clone, Copy)]
pub struct ModelDescription<'a> {
    /// Everything but the variables.
    pub info: &'a ModelInfo,
    /// The variables, `time` first.
    pub variables: &'a [ScalarVariable],
}

impl ModelDescription<'_> {
    /// Checks the declarations against the standard's rules.
    pub fn check(&self) -> Result<(), String> {
        rules::check(self)
    }

    /// The interface text the GUID is derived from: the model description
    /// without its GUID and generation date.
    pub fn interface_text(&self) -> String {
        document::interface_text(self)
    }

    /// The GUID: a version-5 (SHA-1, name-based) UUID of the interface text,
    /// in the `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` form FMI tools use.
    pub fn guid(&self) -> String {
        document::identity_text(self, &GUID_NAMESPACE)
    }

    /// The GUID's 16 bytes (used to tag serialized FMU states).
    pub fn guid_bytes(&self) -> [u8; 16] {
        *document::identity(self, &GUID_NAMESPACE).as_bytes()
    }

    /// `modelDescription.xml`. `generation_date_and_time` is an `xs:dateTime`
    /// such as `2026-12-15T10:00:00Z`.
    pub fn to_xml(&self, generation_date_and_time: &str) -> String {
        document::to_xml(self, &GUID_NAMESPACE, generation_date_and_time)
    }
}

/// The namespace of the name-based GUIDs (a fixed, random UUID).
const GUID_NAMESPACE: uuid::Uuid = uuid::Uuid::from_bytes([
    0x6b, 0x2e, 0x0c, 0x51, 0x93, 0x4d, 0x4f, 0x0a, 0x8e, 0x1c, 0x52, 0x7d, 0xa4, 0x31, 0xf0, 0x9e,
]);
