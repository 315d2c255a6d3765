//! The FMI 3.0 `<ModelStructure>`, derived from the variables by the
//! standard's rules (FMI 3.0.2, section 2.4.8), by value reference.
//!
//! The declared `dependencies` of a variable name the inputs and continuous
//! states it depends on (what its partial derivatives cover). FMI 3.0 counts
//! more knowns, and the lists are completed from the declarations:
//!
//! - `<Output>`, `<ContinuousStateDerivative>`, `<EventIndicator>`: the
//!   knowns are the inputs, the states, the parameters and the independent
//!   variable. A fixed parameter cannot change in Event Mode, Continuous-Time
//!   Mode or at a communication point, so it is "frozen" there and not
//!   listed; a tunable one can, and every tunable parameter is listed (the
//!   declarations do not say which ones matter: an upper bound, exact when
//!   an unknown depends on all of them).
//! - `<InitialUnknown>`: the knowns are the inputs, the variables with
//!   `initial="exact"` (parameters, initial states) and the independent
//!   variable. The list is the declared dependencies (inputs and states,
//!   which must then be exact) and every exact variable that is not a state
//!   or an input (parameters, above all), again an upper bound. Where a
//!   declared dependency is not a known in Initialization Mode, or nothing
//!   is declared, the attribute is left out: the unknown depends on every
//!   known.
//!
//! The independent variable is never listed: the declarations say the
//! models do not depend on time directly (FMI 2.0 counts it as a known
//! too).

use super::description::{Fmi3Description, effective_initial};
use crate::rules::is_initial_unknown;
use crate::{Causality, Initial, ScalarVariable, Variability};

/// One entry of `<Output>`, `<ContinuousStateDerivative>`,
/// `<InitialUnknown>` or `<EventIndicator>`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unknown {
    /// The unknown's value reference.
    pub value_reference: u32,
    /// Value references of the knowns it depends on, ascending; `None`: all.
    pub dependencies: Option<Vec<u32>>,
}

/// The derived `<ModelStructure>`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelStructure {
    /// Every variable with `causality="output"`, in declaration order.
    pub outputs: Vec<Unknown>,
    /// Every variable with a `derivative` attribute, in declaration order:
    /// this order is the order of the continuous states.
    pub continuous_state_derivatives: Vec<Unknown>,
    /// Outputs with `initial` approx or calculated, calculated parameters,
    /// and the states and derivatives with `initial` approx or calculated;
    /// no event indicator; ascending, no duplicates.
    pub initial_unknowns: Vec<Unknown>,
    /// The event indicators, in declaration order.
    pub event_indicators: Vec<Unknown>,
}

/// The value references of the continuous states, in state order.
pub fn states(md: &Fmi3Description) -> Vec<u32> {
    md.all()
        .filter_map(|(_, v)| v.derivative().and_then(|s| md.value_reference(s)))
        .collect()
}

/// Derives the `<ModelStructure>` of a model description.
pub fn derive(md: &Fmi3Description) -> ModelStructure {
    let knowns = Knowns::of(md);
    let continuous_state_derivatives = knowns.at_runtime_where(|_, v| v.derivative().is_some());
    ModelStructure {
        outputs: knowns.at_runtime_where(|_, v| v.causality == Causality::Output),
        initial_unknowns: initial_unknowns(&knowns, &continuous_state_derivatives),
        event_indicators: knowns.at_runtime_where(|vr, _| md.is_event_indicator(vr)),
        continuous_state_derivatives,
    }
}

/// What the dependency lists are completed from (see the module's comment).
struct Knowns<'a> {
    md: &'a Fmi3Description<'a>,
    states: Vec<u32>,
    tunable: Vec<u32>,
    /// The knowns of Initialization Mode that are neither states nor inputs.
    exact_others: Vec<u32>,
}

impl<'a> Knowns<'a> {
    fn of(md: &'a Fmi3Description<'a>) -> Self {
        let states = states(md);
        let tunable = md
            .all()
            .filter(|(_, v)| {
                v.causality == Causality::Parameter && v.variability == Variability::Tunable
            })
            .map(|(vr, _)| vr)
            .collect();
        let exact_others = md
            .all()
            .filter(|&(vr, v)| {
                effective_initial(v) == Some(Initial::Exact)
                    && v.variability != Variability::Constant
                    && !matches!(v.causality, Causality::Input | Causality::Independent)
                    && !states.contains(&vr)
            })
            .map(|(vr, _)| vr)
            .collect();
        Knowns {
            md,
            states,
            tunable,
            exact_others,
        }
    }

    fn is_state(&self, vr: u32) -> bool {
        self.states.contains(&vr)
    }

    /// The value references of the declared dependencies.
    fn declared(&self, v: &ScalarVariable) -> Option<Vec<u32>> {
        v.dependencies.map(|names| -> Vec<u32> {
            names
                .iter()
                .filter_map(|n| self.md.value_reference(n))
                .collect()
        })
    }

    /// The unknowns, in declaration order, of the variables `pick` accepts,
    /// with their dependencies outside Initialization Mode.
    fn at_runtime_where(&self, pick: impl Fn(u32, &ScalarVariable) -> bool) -> Vec<Unknown> {
        self.md
            .all()
            .filter(|&(vr, v)| pick(vr, v))
            .map(|(vr, v)| self.at_runtime(vr, v))
            .collect()
    }

    fn at_runtime(&self, vr: u32, v: &ScalarVariable) -> Unknown {
        Unknown {
            value_reference: vr,
            dependencies: self
                .declared(v)
                .map(|d| sorted(d.into_iter().chain(self.tunable.iter().copied()))),
        }
    }

    fn known_initially(&self, vr: u32) -> bool {
        self.md.variable(vr).is_some_and(|k| {
            k.causality == Causality::Input || effective_initial(k) == Some(Initial::Exact)
        })
    }

    fn initially(&self, vr: u32, v: &ScalarVariable) -> Unknown {
        Unknown {
            value_reference: vr,
            dependencies: self
                .declared(v)
                .filter(|d| d.iter().all(|&k| self.known_initially(k)))
                .map(|d| sorted(d.into_iter().chain(self.exact_others.iter().copied()))),
        }
    }
}

/// `<InitialUnknown>`: ascending by value reference, no event indicator.
fn initial_unknowns(knowns: &Knowns, continuous_state_derivatives: &[Unknown]) -> Vec<Unknown> {
    let md = knowns.md;
    let derivatives: Vec<u32> = continuous_state_derivatives
        .iter()
        .map(|u| u.value_reference)
        .collect();
    md.all()
        .filter(|&(vr, v)| {
            // An input's FMI 3.0 default `initial` (exact) is neither
            // approx nor calculated, as its FMI 2.0 one (none) is not.
            !md.is_event_indicator(vr)
                && is_initial_unknown(v, knowns.is_state(vr) || derivatives.contains(&vr))
        })
        .map(|(vr, v)| knowns.initially(vr, v))
        .collect()
}

fn sorted(vrs: impl Iterator<Item = u32>) -> Vec<u32> {
    let mut v: Vec<u32> = vrs.collect();
    v.sort_unstable();
    v.dedup();
    v
}
