//! The FMI 3.0 model description, written from the same declarations as
//! the FMI 2.0 one: a [`ModelDescription`](crate::ModelDescription) seen
//! as FMI 3.0 is an [`Fmi3Description`].
//!
//! What the FMI 3.0 view adds or changes, and why:
//!
//! - The value references are the FMI 2.0 ones, the position in the
//!   variable list (`time` is 0). FMI 3.0 requires them unique across all
//!   types, which positions are.
//! - An event indicator is a variable in FMI 3.0. The event indicators come
//!   after the variables, FMI 3.0 only: `event_indicators[i]` has value
//!   reference `variables.len() + i`, and `<ModelStructure>` lists them as
//!   `<EventIndicator>`.
//! - `Real` is written as `<Float64>`, `Integer` as `<Int32>`, an
//!   enumeration as `<Enumeration declaredType=...>` of an
//!   `<EnumerationType>`; `derivative` and every `<ModelStructure>` entry and
//!   dependency are value references.
//! - Units are written on type definitions, not on the variables: each
//!   distinct (unit, display unit) pair of the Float64 variables is one
//!   `<Float64Type>` ([`Float64Type`]), and a Float64 variable with a unit
//!   names it in `declaredType` (and has no `unit` or `displayUnit` of its
//!   own). FMI 3.0.2 allows both forms (a variable inherits the unit and
//!   display unit of its declared type, section 2.4.4); we choose this one
//!   because fmi-sim 0.7.0 reads units only from type definitions and
//!   refuses a `unit` attribute on `<Float64>`; fmpy's schema check and
//!   fmutool accept this form too.
//! - The `instantiationToken` is a version-5 UUID of the FMI 3.0 interface
//!   text (the XML without token and date) under a namespace of its own, so
//!   it changes with the interface and never equals the FMI 2.0 GUID.
//!
//! [`Fmi3Description::check`] enforces the FMI 3.0.2 rules on the
//! declarations; [`structure`] derives `<ModelStructure>`.

mod description;
mod rules;
pub mod structure;
#[cfg(test)]
mod tests;
mod xml;

pub use description::{Float64Type, Fmi3Description};

use crate::document;

impl Fmi3Description<'_> {
    /// Checks the declarations against the FMI 3.0.2 rules; the error lists
    /// every violation, one per line.
    pub fn check(&self) -> Result<(), String> {
        rules::check(self)
    }

    /// The derived `<ModelStructure>`.
    pub fn structure(&self) -> structure::ModelStructure {
        structure::derive(self)
    }

    /// The interface text the instantiation token is derived from: the
    /// model description without its token and generation date.
    pub fn interface_text(&self) -> String {
        document::interface_text(self)
    }

    /// The `instantiationToken`: a version-5 (SHA-1, name-based) UUID of the
    /// interface text, in the `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` form.
    pub fn instantiation_token(&self) -> String {
        document::identity_text(self, &TOKEN_NAMESPACE)
    }

    /// The token's 16 bytes (to tag serialized FMU states).
    pub fn token_bytes(&self) -> [u8; 16] {
        *document::identity(self, &TOKEN_NAMESPACE).as_bytes()
    }

    /// `modelDescription.xml` (FMI 3.0). `generation_date_and_time` is an
    /// `xs:dateTime` such as `2026-12-15T10:00:00Z`.
    pub fn to_xml(&self, generation_date_and_time: &str) -> String {
        document::to_xml(self, &TOKEN_NAMESPACE, generation_date_and_time)
    }
}

/// The namespace of the name-based instantiation tokens (a fixed, random
/// UUID, not the FMI 2.0 GUID's).
const TOKEN_NAMESPACE: uuid::Uuid = uuid::Uuid::from_bytes([
    0xda, 0x33, 0xaa, 0x5e, 0xc0, 0x40, 0x47, 0x64, 0xbd, 0x23, 0x52, 0x3c, 0x8c, 0x16, 0x0a, 0x41,
]);
