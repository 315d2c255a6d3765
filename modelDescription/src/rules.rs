//! The rules FMI 2.0 (section 2.2.7) and FMI 3.0 (section 2.4.7) set
//! alike on the declarations, each as one check that both versions' rules
//! ([`crate::fmi2`], [`crate::fmi3`]) call.

use std::collections::HashSet;

use crate::{Causality, Initial, ModelInfo, ScalarVariable, Type, Variability};

/// A C `modelIdentifier` (the same rule in FMI 2.0 and 3.0).
pub(crate) fn model_identifier_problems(info: &ModelInfo, problems: &mut Vec<String>) {
    if !is_c_identifier(info.model_identifier) {
        problems.push(format!(
            "modelIdentifier {:?} is not a C identifier",
            info.model_identifier
        ));
    }
}

/// Exactly one independent variable (the same rule in FMI 2.0 and 3.0).
pub(crate) fn independent_problems<'v>(
    variables: impl Iterator<Item = &'v ScalarVariable>,
    problems: &mut Vec<String>,
) {
    let independent = variables
        .filter(|v| v.causality == Causality::Independent)
        .count();
    if independent != 1 {
        problems.push(format!(
            "{independent} independent variables, exactly one is required"
        ));
    }
}

/// A name that is not empty and not in `names` (which it is added to).
pub(crate) fn name_problems(
    names: &mut HashSet<&'static str>,
    v: &ScalarVariable,
    problems: &mut Vec<String>,
) {
    let name = v.name;
    if name.is_empty() || !names.insert(name) {
        problems.push(format!("variable name {name:?} is empty or not unique"));
    }
}

/// Adds the default experiment's problems; the error lists every
/// violation, one per line.
pub(crate) fn verdict(info: &ModelInfo, mut problems: Vec<String>) -> Result<(), String> {
    default_experiment_problems(info, &mut problems);
    if problems.is_empty() {
        Ok(())
    } else {
        Err(problems.join("\n"))
    }
}

/// Which `initial` values are allowed for this causality/variability;
/// `exact_inputs`: an input may be `initial="exact"` (FMI 3.0; in FMI 2.0 it
/// has no `initial`).
pub(crate) fn initial_problems(v: &ScalarVariable, exact_inputs: bool, problems: &mut Vec<String>) {
    use Causality as C;
    use Variability as V;
    let Some(initial) = v.initial else {
        return;
    };
    let ok = match (v.causality, v.variability) {
        (C::Independent, _) => false,
        (C::Input, _) if !exact_inputs => false,
        (C::Input | C::Parameter, _) | (_, V::Constant) => initial == Initial::Exact,
        (C::CalculatedParameter, _) | (C::Local, V::Fixed | V::Tunable) => {
            initial != Initial::Exact
        }
        _ => true,
    };
    if !ok {
        problems.push(format!(
            "{}: initial {initial:?} is not allowed for causality {:?}, variability {:?}",
            v.name, v.causality, v.variability
        ));
    }
}

/// A state derivative is an unknown at initialization (`initial` approx or
/// calculated), never a state with `initial="exact"`. The standard lists
/// only the approx or calculated derivatives among the initial unknowns
/// (FMI 2.0.5 section 2.2.8, FMI 3.0.2 section 2.4.8), while fmusim (fmi-rs)
/// expects every derivative there: a derivative that is itself an exact
/// state (v = der(x)) makes the two disagree. The project's choice, as the
/// Reference FMUs do: a variable `der(x)` of its own, so both rules agree.
pub(crate) fn calculated_derivative_problems(
    v: &ScalarVariable,
    initial: Option<Initial>,
    problems: &mut Vec<String>,
) {
    if !matches!(initial, Some(Initial::Approx | Initial::Calculated)) {
        problems.push(format!(
            "{}: a state derivative must have initial approx or calculated (declare der(state) as a variable of its own)",
            v.name
        ));
    }
}

/// The combinations of causality and variability the standard allows (FMI
/// 2.0 section 2.2.7; FMI 3.0 section 2.4.7.4 has the same table, plus
/// structural parameters).
pub(crate) fn combination_allowed(causality: Causality, variability: Variability) -> bool {
    use Causality as C;
    use Variability as V;
    match causality {
        C::Parameter | C::CalculatedParameter => matches!(variability, V::Fixed | V::Tunable),
        C::Input | C::Output => {
            matches!(variability, V::Discrete | V::Continuous)
                || (causality == C::Output && variability == V::Constant)
        }
        C::Local => true,
        C::Independent => variability == V::Continuous,
    }
}

/// The references of a variable's type element: its unit and display unit
/// are defined (the display unit under its unit), an enumeration's type is
/// defined and its start value is an item of it (the same in both
/// versions).
pub(crate) fn type_problems(v: &ScalarVariable, info: &ModelInfo, problems: &mut Vec<String>) {
    let name = v.name;
    match v.ty {
        Type::Real {
            unit, display_unit, ..
        } => {
            let unit_def = unit.and_then(|u| info.units.iter().find(|d| d.name == u));
            if unit.is_some() && unit_def.is_none() {
                problems.push(format!("{name}: unit {unit:?} is not defined"));
            }
            if let Some(du) = display_unit {
                if !unit_def.is_some_and(|d| d.display_units.iter().any(|x| x.name == du)) {
                    problems.push(format!("{name}: display unit {du:?} is not defined"));
                }
            }
        }
        Type::Enumeration {
            declared_type,
            start,
        } => match info
            .enumeration_types
            .iter()
            .find(|t| t.name == declared_type)
        {
            None => problems.push(format!("{name}: type {declared_type:?} is not defined")),
            Some(t) => {
                if let Some(s) = start {
                    if !t.items.iter().any(|i| i.value == s) {
                        problems.push(format!(
                            "{name}: start {s} is not an item of {declared_type}"
                        ));
                    }
                }
            }
        },
        Type::Integer { .. } => {}
    }
}

/// A usable default experiment.
fn default_experiment_problems(info: &ModelInfo, problems: &mut Vec<String>) {
    let de = info.default_experiment;
    if !(de.start_time < de.stop_time && de.tolerance > 0.0 && de.step_size > 0.0) {
        problems.push("DefaultExperiment: needs start < stop, tolerance > 0, stepSize > 0".into());
    }
}

fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Whether `v` is an initial unknown (the rule of FMI 2.0 and 3.0 alike):
/// an output, or a state or state derivative (`continuous`), with `initial`
/// approx or calculated, or a calculated parameter.
pub(crate) fn is_initial_unknown(v: &ScalarVariable, continuous: bool) -> bool {
    let approx_or_calculated = matches!(
        v.effective_initial(),
        Some(Initial::Approx | Initial::Calculated)
    );
    match v.causality {
        Causality::Output => approx_or_calculated,
        Causality::CalculatedParameter => true,
        _ => continuous && approx_or_calculated,
    }
}
