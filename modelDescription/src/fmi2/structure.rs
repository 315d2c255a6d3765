//! `ModelStructure`, derived from the variables by the standard's rules
//! (FMI 2.0, section 2.2.8), so it cannot be forgotten when a variable changes.

use crate::rules::is_initial_unknown;
use crate::{Causality, ModelDescription, ScalarVariable};

/// One `Unknown` element.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unknown {
    /// 1-based index into `ModelVariables`.
    pub index: usize,
    /// 1-based indices of the knowns it depends on, ascending; `None`: all.
    pub dependencies: Option<Vec<usize>>,
}

/// The derived `ModelStructure`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelStructure {
    /// Every variable with `causality="output"`, in declaration order.
    pub outputs: Vec<Unknown>,
    /// Every variable with a `derivative` attribute, in declaration order:
    /// this order is the order of the continuous states.
    pub derivatives: Vec<Unknown>,
    /// Outputs with `initial` approx or calculated, calculated parameters,
    /// and the states and derivatives of `Derivatives` with `initial` approx
    /// or calculated; ascending, no duplicates. Their dependencies are left
    /// out (they depend on the start values of every known).
    pub initial_unknowns: Vec<Unknown>,
}

/// The 1-based index of the variable called `name`.
pub fn index_of(md: &ModelDescription, name: &str) -> Option<usize> {
    md.variables
        .iter()
        .position(|v| v.name == name)
        .map(|i| i + 1)
}

/// Derives the `ModelStructure` of a model description.
pub fn derive(md: &ModelDescription) -> ModelStructure {
    let outputs = unknowns_where(md, |v| v.causality == Causality::Output);
    let derivatives = unknowns_where(md, |v| v.derivative().is_some());
    ModelStructure {
        outputs,
        initial_unknowns: initial_unknowns(md, &derivatives),
        derivatives,
    }
}

/// The 1-based indices, in declaration order, of the variables `pick` accepts.
fn indices_where(
    md: &ModelDescription,
    pick: impl Fn(&ScalarVariable) -> bool,
) -> impl Iterator<Item = usize> {
    md.variables
        .iter()
        .enumerate()
        .filter(move |(_, v)| pick(v))
        .map(|(i, _)| i + 1)
}

fn unknowns_where(md: &ModelDescription, pick: impl Fn(&ScalarVariable) -> bool) -> Vec<Unknown> {
    indices_where(md, pick).map(|i| unknown(md, i)).collect()
}

/// The `Unknown` at `index`, with its declared dependencies.
fn unknown(md: &ModelDescription, index: usize) -> Unknown {
    let v = &md.variables[index - 1];
    let dependencies = v.dependencies.map(|names| {
        let mut d: Vec<usize> = names.iter().filter_map(|n| index_of(md, n)).collect();
        d.sort_unstable();
        d.dedup();
        d
    });
    Unknown {
        index,
        dependencies,
    }
}

/// `InitialUnknowns`: ascending, no duplicates, dependencies left out.
fn initial_unknowns(md: &ModelDescription, derivatives: &[Unknown]) -> Vec<Unknown> {
    let continuous: Vec<usize> = md
        .variables
        .iter()
        .filter_map(|v| v.derivative().and_then(|s| index_of(md, s)))
        .chain(derivatives.iter().map(|u| u.index))
        .collect();
    md.variables
        .iter()
        .zip(1..)
        .filter(|&(v, i)| is_initial_unknown(v, continuous.contains(&i)))
        .map(|(_, index)| Unknown {
            index,
            dependencies: None,
        })
        .collect()
}
