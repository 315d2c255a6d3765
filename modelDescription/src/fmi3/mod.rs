//! The FMI 3.0 model description, written from the same declarations as
//! the FMI 2.0 one: a [`ModelDescription`] seen as FMI 3.0 is an
//! [`Fmi3Description`].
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

mod rules;
pub mod structure;
#[cfg(test)]
mod tests;
mod xml;

use crate::document;
use crate::{Causality, Initial, ModelDescription, ModelInfo, ScalarVariable, Type};

/// A model's FMI 3.0 interface: its description, its variables and its
/// event indicators.
#[derive(Debug, Clone, Copy)]
pub struct Fmi3Description<'a> {
    /// Everything but the variables, shared with FMI 2.0.
    pub info: &'a ModelInfo,
    /// `time` first: the value reference of `variables[i]` is `i`.
    pub variables: &'a [ScalarVariable],
    /// FMI 3.0-only variables: `event_indicators[i]` has value reference
    /// `variables.len() + i`.
    pub event_indicators: &'a [ScalarVariable],
}

impl<'a> ModelDescription<'a> {
    /// The FMI 3.0 view of this model description, with the given event
    /// indicators appended after its variables.
    pub fn fmi3(&self, event_indicators: &'a [ScalarVariable]) -> Fmi3Description<'a> {
        Fmi3Description {
            info: self.info,
            variables: self.variables,
            event_indicators,
        }
    }
}

impl Fmi3Description<'_> {
    /// Every variable with its value reference: the variables, then the
    /// event indicators.
    pub fn all(&self) -> impl Iterator<Item = (u32, &ScalarVariable)> + '_ {
        self.variables
            .iter()
            .chain(self.event_indicators)
            .enumerate()
            .map(|(i, v)| (i as u32, v))
    }

    /// The variable of value reference `vr`.
    pub fn variable(&self, vr: u32) -> Option<&ScalarVariable> {
        let i = vr as usize;
        match i.checked_sub(self.variables.len()) {
            None => self.variables.get(i),
            Some(j) => self.event_indicators.get(j),
        }
    }

    /// The value reference of the variable called `name`.
    pub fn value_reference(&self, name: &str) -> Option<u32> {
        self.all().find(|(_, v)| v.name == name).map(|(vr, _)| vr)
    }

    /// Whether `vr` is one of the event indicators.
    pub fn is_event_indicator(&self, vr: u32) -> bool {
        (vr as usize)
            .checked_sub(self.variables.len())
            .is_some_and(|j| j < self.event_indicators.len())
    }

    /// Checks the declarations against the FMI 3.0.2 rules; the error lists
    /// every violation, one per line.
    pub fn check(&self) -> Result<(), String> {
        rules::check(self)
    }

    /// The `<Float64Type>`s: one per distinct (unit, display unit) pair of
    /// the Float64 variables, in the order of their first use (by value
    /// reference), so the XML is deterministic.
    pub fn float64_types(&self) -> Vec<Float64Type> {
        let mut types: Vec<Float64Type> = Vec::new();
        for (_, v) in self.all() {
            if let Some(t) = Float64Type::of(v) {
                if !types.contains(&t) {
                    types.push(t);
                }
            }
        }
        types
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

/// A `<Float64Type>` of `<TypeDefinitions>`: one per distinct (unit,
/// display unit) pair of the Float64 variables, which name it in
/// `declaredType`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Float64Type {
    /// `Float64[<unit>]`, or `Float64[<unit> as <displayUnit>]`: derived
    /// from the pair, so distinct pairs have distinct names (the rules check
    /// that they are also unique among all types and variable names).
    pub name: String,
    /// The unit's name.
    pub unit: &'static str,
    /// The display unit, if any.
    pub display_unit: Option<&'static str>,
}

impl Float64Type {
    /// The type of `v`'s unit and display unit, if `v` is a Float64 with a unit.
    fn of(v: &ScalarVariable) -> Option<Float64Type> {
        let Type::Real {
            unit: Some(unit),
            display_unit,
            ..
        } = v.ty
        else {
            return None;
        };
        let name = match display_unit {
            None => format!("Float64[{unit}]"),
            Some(du) => format!("Float64[{unit} as {du}]"),
        };
        Some(Float64Type {
            name,
            unit,
            display_unit,
        })
    }

    /// The type in `types` that `v` declares, if `v` has a unit: the one
    /// with `v`'s unit and display unit (`None` if there is none, or if `v`
    /// has no unit).
    pub fn declared<'t>(types: &'t [Float64Type], v: &ScalarVariable) -> Option<&'t Self> {
        let wanted = Float64Type::of(v)?;
        types
            .iter()
            .find(|t| t.unit == wanted.unit && t.display_unit == wanted.display_unit)
    }
}

/// `initial` as FMI 3.0 defines it when the attribute is left out (FMI
/// 3.0.2, table "Definition of initial"): as in FMI 2.0, except that an
/// input is `exact`.
pub(crate) fn effective_initial(v: &ScalarVariable) -> Option<Initial> {
    match (v.initial, v.causality) {
        (None, Causality::Input) => Some(Initial::Exact),
        _ => v.effective_initial(),
    }
}

/// The namespace of the name-based instantiation tokens (a fixed, random
/// UUID, not the FMI 2.0 GUID's).
const TOKEN_NAMESPACE: uuid::Uuid = uuid::Uuid::from_bytes([
    0xda, 0x33, 0xaa, 0x5e, 0xc0, 0x40, 0x47, 0x64, 0xbd, 0x23, 0x52, 0x3c, 0x8c, 0x16, 0x0a, 0x41,
]);
