//! The FMI 2.0 model description: a [`ModelDescription`] written as FMI
//! 2.0, with its rules ([`ModelDescription::check`]), `ModelStructure`
//! ([`structure`]), XML ([`ModelDescription::to_xml`]) and GUID
//! ([`ModelDescription::guid`]).
//!
//! The value reference of a variable is its position in the list (`time`
//! is 0); `Real`, `Integer` and `Enumeration` are written on each
//! `ScalarVariable` with its unit, and `ModelStructure` lists 1-based
//! indices into `ModelVariables`.

mod rules;
pub mod structure;
mod xml;

use crate::ModelDescription;
use crate::document;

impl ModelDescription<'_> {
    /// Checks the declarations against the FMI 2.0 rules; the error lists
    /// every violation, one per line.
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

    /// `modelDescription.xml` (FMI 2.0). `generation_date_and_time` is an
    /// `xs:dateTime` such as `2026-12-15T10:00:00Z`.
    pub fn to_xml(&self, generation_date_and_time: &str) -> String {
        document::to_xml(self, &GUID_NAMESPACE, generation_date_and_time)
    }
}

/// The namespace of the name-based GUIDs (a fixed, random UUID).
const GUID_NAMESPACE: uuid::Uuid = uuid::Uuid::from_bytes([
    0x6b, 0x2e, 0x0c, 0x51, 0x93, 0x4d, 0x4f, 0x0a, 0x8e, 0x1c, 0x52, 0x7d, 0xa4, 0x31, 0xf0, 0x9e,
]);
