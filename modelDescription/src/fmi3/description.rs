//! The FMI 3.0 view of the declarations: [`Fmi3Description`], the value
//! references of its variables and event indicators, the `<Float64Type>`s
//! that carry the units ([`Float64Type`]), and `initial` as FMI 3.0 defines
//! it when left out.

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
