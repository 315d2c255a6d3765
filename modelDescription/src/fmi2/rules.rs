//! The FMI 2.0 rules on variable declarations (FMI 2.0.5, section 2.2.7):
//! those FMI 3.0 sets alike are [`crate::rules`]'s, the ones here are FMI
//! 2.0's own (an input has no `initial`, start values, dependencies and
//! derivatives by name).

use std::collections::HashSet;

use crate::rules::{
    calculated_derivative_problems, combination_allowed, independent_problems, initial_problems,
    model_identifier_problems, name_problems, type_problems, verdict,
};
use crate::{Causality, Initial, ModelDescription, ScalarVariable, Type, Variability};

/// Checks a model description against the standard's rules; the error lists
/// every violation, one per line.
pub(crate) fn check(md: &ModelDescription) -> Result<(), String> {
    let mut problems = Vec::new();
    model_identifier_problems(md.info, &mut problems);
    independent_problems(md.variables.iter(), &mut problems);
    let mut names = HashSet::new();
    for v in md.variables {
        name_problems(&mut names, v, &mut problems);
        variable_problems(md, v, &mut problems);
    }
    verdict(md.info, problems)
}

/// Every rule on one variable's declaration but the uniqueness of its name.
fn variable_problems(md: &ModelDescription, v: &ScalarVariable, problems: &mut Vec<String>) {
    let name = v.name;
    if !combination_allowed(v.causality, v.variability) {
        problems.push(format!(
            "{name}: causality {:?} with variability {:?} is not allowed",
            v.causality, v.variability
        ));
    }
    if v.variability == Variability::Continuous && !matches!(v.ty, Type::Real { .. }) {
        problems.push(format!("{name}: only Real variables can be continuous"));
    }
    initial_problems(v, false, problems);
    start_problems(v, problems);
    dependency_problems(md, v, problems);
    derivative_problems(md, v, problems);
    type_problems(v, md.info, problems);
}

/// Start values: required for exact/approx and inputs, forbidden otherwise.
fn start_problems(v: &ScalarVariable, problems: &mut Vec<String>) {
    let needs_start = v.causality == Causality::Input
        || matches!(
            v.effective_initial(),
            Some(Initial::Exact | Initial::Approx)
        );
    if needs_start != v.ty.has_start() {
        problems.push(format!(
            "{}: a start value is {} here",
            v.name,
            if needs_start {
                "required"
            } else {
                "not allowed"
            }
        ));
    }
}

/// Declared dependencies name inputs or continuous states.
fn dependency_problems(md: &ModelDescription, v: &ScalarVariable, problems: &mut Vec<String>) {
    for n in v.dependencies.unwrap_or_default() {
        let known = md.variables.iter().find(|k| k.name == *n);
        let is_state = md.variables.iter().any(|d| d.derivative() == Some(n));
        match known {
            Some(k) if k.causality == Causality::Input || is_state => {}
            _ => problems.push(format!(
                "{}: dependency {n:?} is not an input or a continuous state",
                v.name
            )),
        }
    }
}

/// A derivative's state is a continuous Real.
fn derivative_problems(md: &ModelDescription, v: &ScalarVariable, problems: &mut Vec<String>) {
    let Some(state) = v.derivative() else {
        return;
    };
    calculated_derivative_problems(v, v.effective_initial(), problems);
    let ok = md.variables.iter().any(|s| {
        s.name == state
            && matches!(s.ty, Type::Real { .. })
            && s.variability == Variability::Continuous
    });
    if !ok {
        problems.push(format!(
            "{}: derivative of {state:?}, which is not a continuous Real",
            v.name
        ));
    }
}
