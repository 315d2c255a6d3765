//! The FMI 3.0.2 rules on a model description (sections 2.4.1 to 2.4.8,
//! 3.4 and 4.4 of the standard). What the writer guarantees by construction
//! is not checked again: value references unique across all types, every
//! output, state derivative and event indicator listed in
//! `<ModelStructure>`, `intermediateUpdate` only on outputs.

use std::collections::HashSet;

use super::description::{Float64Type, Fmi3Description, effective_initial};
use crate::rules::{
    calculated_derivative_problems, combination_allowed, independent_problems, initial_problems,
    model_identifier_problems, name_problems, type_problems, verdict,
};
use crate::{Causality, Initial, ModelInfo, ScalarVariable, Type, Variability};

/// Checks a model description against the rules; the error lists every
/// violation, one per line.
pub(crate) fn check(md: &Fmi3Description) -> Result<(), String> {
    check_with_types(md, &md.float64_types())
}

/// [`check`] with the given `<Float64Type>`s in place of the derived ones
/// (a test removes one to see a dangling `declaredType` refused).
pub(super) fn check_with_types(md: &Fmi3Description, types: &[Float64Type]) -> Result<(), String> {
    let mut problems = Vec::new();
    interface_problems(md, &mut problems);
    float64_type_problems(md.info, types, &mut problems);
    independent_problems(md.all().map(|(_, v)| v), &mut problems);
    let mut names = HashSet::new();
    for (vr, v) in md.all() {
        name_problems(&mut names, v, &mut problems);
        variable_problems(md, v, &mut problems);
        declared_type_problems(types, v, &mut problems);
        if md.is_event_indicator(vr) {
            event_indicator_problems(v, &mut problems);
        }
    }
    let type_names = md
        .info
        .enumeration_types
        .iter()
        .map(|t| t.name)
        .chain(types.iter().map(|t| t.name.as_str()));
    for t in type_names {
        if names.contains(t) {
            problems.push(format!(
                "type {t:?} has the name of a variable (section 2.4.4)"
            ));
        }
    }
    let mut derived = HashSet::new();
    for v in md.all().filter_map(|(_, v)| v.derivative()) {
        if !derived.insert(v) {
            problems.push(format!("{v}: more than one variable is its derivative"));
        }
    }
    verdict(md.info, problems)
}

/// Everything but the variables: the model identifier, the capability
/// flags that depend on each other, and the uniqueness of the names of
/// units, display units, types, enumeration items and log categories.
fn interface_problems(md: &Fmi3Description, problems: &mut Vec<String>) {
    let info = md.info;
    model_identifier_problems(info, problems);
    capability_problems(info, problems);
    unit_problems(info, problems);
    enumeration_problems(info, problems);
    unique(
        "log category",
        info.log_categories.iter().map(|c| c.name),
        problems,
    );
}

/// The capability flags that need another one.
fn capability_problems(info: &ModelInfo, problems: &mut Vec<String>) {
    let cs = info.fmi3_co_simulation;
    let me = info.fmi3_model_exchange;
    let serialize_without_state = [
        (
            "CoSimulation",
            Some((cs.can_serialize_fmu_state, cs.can_get_and_set_fmu_state)),
        ),
        (
            "ModelExchange",
            me.map(|me| (me.can_serialize_fmu_state, me.can_get_and_set_fmu_state)),
        ),
    ];
    for (element, flags) in serialize_without_state {
        if flags.is_some_and(|(serialize, get_set)| serialize && !get_set) {
            problems.push(format!(
                "{element}: canSerializeFMUState needs canGetAndSetFMUState"
            ));
        }
    }
    if cs.can_return_early_after_intermediate_update && !cs.provides_intermediate_update {
        problems.push(
            "CoSimulation: canReturnEarlyAfterIntermediateUpdate needs providesIntermediateUpdate"
                .into(),
        );
    }
}

/// Unit names, and the display unit names of each unit, are unique.
fn unit_problems(info: &ModelInfo, problems: &mut Vec<String>) {
    unique("unit", info.units.iter().map(|u| u.name), problems);
    for u in info.units {
        unique(
            &format!("display unit of {}", u.name),
            u.display_units.iter().map(|d| d.name),
            problems,
        );
    }
}

/// Each enumeration has items, with unique names and values.
fn enumeration_problems(info: &ModelInfo, problems: &mut Vec<String>) {
    for t in info.enumeration_types {
        if t.items.is_empty() {
            problems.push(format!("type {}: an enumeration needs items", t.name));
        }
        unique(
            &format!("item of {}", t.name),
            t.items.iter().map(|i| i.name),
            problems,
        );
        let mut values = HashSet::new();
        for i in t.items {
            if !values.insert(i.value) {
                problems.push(format!(
                    "type {}: item value {} is not unique",
                    t.name, i.value
                ));
            }
        }
    }
}

/// Type names are unique across the `<Float64Type>`s and the enumerations;
/// a `<Float64Type>`'s unit is in `<UnitDefinitions>`, its display unit
/// under that unit (section 2.4.3).
fn float64_type_problems(info: &ModelInfo, types: &[Float64Type], problems: &mut Vec<String>) {
    let names = types
        .iter()
        .map(|t| t.name.as_str())
        .chain(info.enumeration_types.iter().map(|t| t.name));
    unique("type", names, problems);
    for t in types {
        let Some(unit) = info.units.iter().find(|u| u.name == t.unit) else {
            problems.push(format!("type {}: unit {:?} is not defined", t.name, t.unit));
            continue;
        };
        if let Some(du) = t.display_unit {
            if !unit.display_units.iter().any(|d| d.name == du) {
                problems.push(format!(
                    "type {}: display unit {du:?} is not defined",
                    t.name
                ));
            }
        }
    }
}

/// A Float64 variable with a unit names, in `declaredType`, a
/// `<Float64Type>` that is defined and carries that unit and display unit.
fn declared_type_problems(types: &[Float64Type], v: &ScalarVariable, problems: &mut Vec<String>) {
    if let Type::Real {
        unit: Some(unit),
        display_unit,
        ..
    } = v.ty
    {
        if Float64Type::declared(types, v).is_none() {
            problems.push(format!(
                "{}: declaredType of unit {unit:?} and display unit {display_unit:?} is not a defined Float64Type",
                v.name
            ));
        }
    }
}

/// The names of one list are non-empty and unique.
fn unique<'n>(what: &str, names: impl Iterator<Item = &'n str>, problems: &mut Vec<String>) {
    let mut seen = HashSet::new();
    for name in names {
        if name.is_empty() || !seen.insert(name) {
            problems.push(format!("{what} name {name:?} is empty or not unique"));
        }
    }
}

/// The rules on one variable (sections 2.4.7.4 and 2.4.7.5).
fn variable_problems(md: &Fmi3Description, v: &ScalarVariable, problems: &mut Vec<String>) {
    // variableNamingConvention="flat": an xs:normalizedString.
    if v.name.contains(['\r', '\n', '\t']) {
        problems.push(format!(
            "{:?}: a flat name has no carriage return, line feed or tab",
            v.name
        ));
    }
    kind_problems(v, problems);
    initial_problems(v, true, problems);
    start_problems(v, problems);
    type_problems(v, md.info, problems);
    bounds_problems(v, problems);
    derivative_problems(md, v, problems);
    dependency_problems(md, v, problems);
}

/// Causality, variability and type go together.
fn kind_problems(v: &ScalarVariable, problems: &mut Vec<String>) {
    let name = v.name;
    let is_real = matches!(v.ty, Type::Real { .. });
    if !combination_allowed(v.causality, v.variability) {
        problems.push(format!(
            "{name}: causality {:?} with variability {:?} is not allowed",
            v.causality, v.variability
        ));
    }
    if v.variability == Variability::Continuous && !is_real {
        problems.push(format!("{name}: only Float64 variables can be continuous"));
    }
    if v.causality == Causality::Independent && !is_real {
        problems.push(format!(
            "{name}: the independent variable must be a Float64"
        ));
    }
}

/// Start values: required for exact/approx, inputs, parameters and
/// constants; not allowed for calculated ones and the independent variable.
fn start_problems(v: &ScalarVariable, problems: &mut Vec<String>) {
    let needs_start = matches!(effective_initial(v), Some(Initial::Exact | Initial::Approx))
        || matches!(v.causality, Causality::Input | Causality::Parameter)
        || v.variability == Variability::Constant;
    let forbids_start =
        v.causality == Causality::Independent || effective_initial(v) == Some(Initial::Calculated);
    if forbids_start && v.ty.has_start() {
        problems.push(format!("{}: a start value is not allowed here", v.name));
    } else if needs_start && !forbids_start && !v.ty.has_start() {
        problems.push(format!("{}: a start value is required here", v.name));
    }
}

/// A state derivative is continuous, of another continuous Float64 that is
/// a local or an output.
fn derivative_problems(md: &Fmi3Description, v: &ScalarVariable, problems: &mut Vec<String>) {
    let name = v.name;
    let Some(state) = v.derivative() else {
        return;
    };
    calculated_derivative_problems(v, effective_initial(v), problems);
    if v.variability != Variability::Continuous {
        problems.push(format!(
            "{name}: a state derivative must be continuous (section 2.4.8)"
        ));
    }
    match md.all().find(|(_, s)| s.name == state) {
        Some((_, s))
            if s.name != name
                && matches!(s.ty, Type::Real { .. })
                && s.variability == Variability::Continuous =>
        {
            if !matches!(s.causality, Causality::Local | Causality::Output) {
                problems.push(format!(
                    "{state}: a continuous state must be a local or an output"
                ));
            }
        }
        _ => problems.push(format!(
            "{name}: derivative of {state:?}, which is not another continuous Float64"
        )),
    }
}

/// Declared dependencies name inputs or continuous states.
fn dependency_problems(md: &Fmi3Description, v: &ScalarVariable, problems: &mut Vec<String>) {
    for n in v.dependencies.unwrap_or_default() {
        let input = md
            .all()
            .any(|(_, k)| k.name == *n && k.causality == Causality::Input);
        let state = md.all().any(|(_, d)| d.derivative() == Some(n));
        if !(input || state) {
            problems.push(format!(
                "{}: dependency {n:?} is not an input or a continuous state",
                v.name
            ));
        }
    }
}

/// `min <= max`, and a start value inside them: `min` and `max` bound the
/// value of the variable, and a start value is a value (section 2.4.4).
fn bounds_problems(v: &ScalarVariable, problems: &mut Vec<String>) {
    let (start, min, max) = match v.ty {
        Type::Real {
            start, min, max, ..
        } => (start, min, max),
        Type::Integer { start, min, max } => {
            (start.map(f64::from), min.map(f64::from), max.map(f64::from))
        }
        Type::Enumeration { .. } => return,
    };
    let above_min = |x: f64| min.is_none_or(|m| x >= m);
    let below_max = |x: f64| max.is_none_or(|m| x <= m);
    if let (Some(lo), Some(hi)) = (min, max) {
        if lo > hi {
            problems.push(format!("{}: min {lo} > max {hi}", v.name));
        }
    }
    if let Some(s) = start {
        if !(above_min(s) && below_max(s)) {
            problems.push(format!("{}: start {s} is outside [min, max]", v.name));
        }
    }
}

/// An event indicator is a continuous Float64, a local or an output, and
/// never an initial unknown (section 2.4.8).
fn event_indicator_problems(v: &ScalarVariable, problems: &mut Vec<String>) {
    let name = v.name;
    if !(matches!(v.ty, Type::Real { .. }) && v.variability == Variability::Continuous) {
        problems.push(format!(
            "{name}: an event indicator must be a continuous Float64"
        ));
    }
    match v.causality {
        Causality::Local => {}
        Causality::Output if effective_initial(v) == Some(Initial::Exact) => {}
        Causality::Output => problems.push(format!(
            "{name}: an event indicator must not be an initial unknown (an output with initial approx or calculated)"
        )),
        _ => problems.push(format!(
            "{name}: an event indicator must be a local or an output"
        )),
    }
}
