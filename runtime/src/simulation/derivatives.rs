//! Directional derivatives and output derivatives, from the partials each
//! unknown declares (no finite differences).

use fmu_model_description::{Causality, Variability};

use super::Simulation;
use super::values::name_of;
use crate::declarations::{MAX_KNOWNS, derivative_vrs, knowns, variable};
use crate::input::MAX_INPUT_ORDER;
use crate::model::FmuModel;
use crate::solver::StateVector;
use crate::status::{Refusal, Status};

/// The partials of unknown `vr` with respect to the knowns, into `row`
/// (zeros for a variable without partials).
fn partials<M: FmuModel>(model: &M, vr: u32, row: &mut [f64]) {
    row.iter_mut().for_each(|r| *r = 0.0);
    if let Some(p) = variable::<M>(vr).and_then(|v| v.partials) {
        p(model, row);
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

/// Which product of the Jacobian a call asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Product {
    /// Jacobian times a seed (forward mode).
    Directional,
    /// Transposed Jacobian times a seed (reverse mode, FMI 3.0).
    Adjoint,
}

impl Product {
    /// The seed's name in messages.
    fn seed_name(self) -> &'static str {
        match self {
            Product::Directional => "dvKnown",
            Product::Adjoint => "seed",
        }
    }

    /// Adds the part of unknown `k`, whose row of `J` over all knowns is
    /// `row`, to `sensitivity`; `columns` are the requested knowns' columns.
    fn add_row(
        self,
        k: usize,
        row: &[f64],
        columns: &[usize],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) {
        match self {
            Product::Directional => {
                if let Some(out) = sensitivity.get_mut(k) {
                    *out = columns.iter().zip(seed).map(|(&c, dv)| row[c] * dv).sum();
                }
            }
            Product::Adjoint => {
                let Some(w) = seed.get(k) else { return };
                for (s, &c) in sensitivity.iter_mut().zip(columns) {
                    *s += w * row[c];
                }
            }
        }
    }
}

impl<M: FmuModel> Simulation<M> {
    /// The Jacobian's columns of `known_vrs` (positions among the knowns)
    /// and the partials of each of `unknowns`, checked: knowns are the
    /// states and inputs, unknowns the outputs and state derivatives.
    #[allow(clippy::type_complexity)]
    fn jacobian_of(
        unknowns: &[u32],
        known_vrs: &[u32],
    ) -> Result<(Vec<usize>, Vec<fn(&M, &mut [f64])>), Refusal> {
        let all_knowns = knowns::<M>();
        let columns = known_vrs
            .iter()
            .map(|&vr| {
                all_knowns.iter().position(|&k| k == vr).ok_or_else(|| {
                    Refusal::error(format!(
                        "value reference {vr} ({}) is not a known: knowns are the inputs and the continuous states",
                        name_of::<M>(vr)
                    ))
                })
            })
            .collect::<Result<_, _>>()?;
        let rows = unknowns
            .iter()
            .map(|&vr| {
                variable::<M>(vr).and_then(|v| v.partials).ok_or_else(|| {
                    Refusal::error(format!(
                        "value reference {vr} ({}) is not an unknown: unknowns are the outputs and the state derivatives",
                        name_of::<M>(vr)
                    ))
                })
            })
            .collect::<Result<_, _>>()?;
        Ok((columns, rows))
    }

    fn finite(seed: &[f64], name: &str) -> Result<(), Refusal> {
        match seed.iter().find(|v| !v.is_finite()) {
            None => Ok(()),
            Some(v) => Err(Refusal::error(format!(
                "{name} holds {v}, which is not finite"
            ))),
        }
    }

    /// A product of the Jacobian `J` of the unknowns (outputs, state
    /// derivatives) with respect to the knowns (states, inputs), from the
    /// analytic partials. [`Product::Directional`]
    /// (`fmi2GetDirectionalDerivative`, `fmi3GetDirectionalDerivative`):
    /// `sensitivity = J seed`; [`Product::Adjoint`]
    /// (`fmi3GetAdjointDerivative`): `sensitivity^T = seed^T J` (the seed
    /// runs over the unknowns, the sensitivity over the knowns).
    pub fn jacobian_product(
        &self,
        product: Product,
        (unknowns, known_vrs): (&[u32], &[u32]),
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Result<(), Refusal> {
        let (columns, rows) = Self::jacobian_of(unknowns, known_vrs)?;
        Self::finite(seed, product.seed_name())?;
        let n = knowns::<M>().len();
        let mut row = [0.0; MAX_KNOWNS];
        if product == Product::Adjoint {
            sensitivity.iter_mut().for_each(|s| *s = 0.0);
        }
        for (k, f) in rows.into_iter().enumerate() {
            row[..n].iter_mut().for_each(|r| *r = 0.0);
            f(&self.model, &mut row[..n]);
            product.add_row(k, &row[..n], &columns, seed, sensitivity);
        }
        let what = match product {
            Product::Directional => "the directional derivatives",
            Product::Adjoint => "the adjoint derivatives",
        };
        super::computed(sensitivity, what, Status::Error)
    }

    /// `fmi2SetRealInputDerivatives`: derivatives of continuous Real inputs,
    /// order 1 or 2 (see [`crate::input::MovingInput`]).
    pub fn set_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), Refusal> {
        let mut slots = Vec::with_capacity(vrs.len());
        for ((&vr, &order), &value) in vrs.iter().zip(orders).zip(values) {
            let continuous =
                variable::<M>(vr).is_some_and(|v| v.meta.variability == Variability::Continuous);
            let i = self
                .inputs
                .iter()
                .position(|input| input.vr == vr)
                .filter(|_| continuous)
                .ok_or_else(|| {
                    Refusal::error(format!(
                        "value reference {vr} ({}) is not a continuous Real input",
                        name_of::<M>(vr)
                    ))
                })?;
            if !(1..=MAX_INPUT_ORDER as i32).contains(&order) {
                return Err(Refusal::error(format!(
                    "order {order} for {}: orders 1 to {MAX_INPUT_ORDER} are supported",
                    name_of::<M>(vr)
                )));
            }
            if !value.is_finite() {
                return Err(Refusal::error(format!(
                    "derivative {value} of {} is not finite",
                    name_of::<M>(vr)
                )));
            }
            slots.push((i, order as usize - 1, value));
        }
        for (i, k, value) in slots {
            self.inputs[i].derivatives[k] = value;
        }
        self.solver.invalidate();
        Ok(())
    }

    /// `fmi2GetRealOutputDerivatives` and `fmi3GetOutputDerivatives` at the
    /// current communication point, from the model's own equations:
    /// `dy/dt = dy/dx f + dy/du u'` and
    /// `d2y/dt2 = dy/dx (df/dx f + df/du u') + dy/du u''` (exact for outputs
    /// linear in the knowns, which the declarations check where order 2 is
    /// declared). `u'`, `u''` are the inputs' derivatives.
    pub fn output_derivatives(
        &self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<(), Refusal> {
        let max = M::INFO.co_simulation.max_output_derivative_order as i32;
        for (&vr, &order) in vrs.iter().zip(orders) {
            let output = variable::<M>(vr)
                .is_some_and(|v| v.meta.causality == Causality::Output && v.partials.is_some());
            if !output {
                return Err(Refusal::error(format!(
                    "value reference {vr} ({}) is not an output",
                    name_of::<M>(vr)
                )));
            }
            if !(1..=max).contains(&order) {
                return Err(Refusal::error(format!(
                    "order {order} for {}: orders 1 to {max} are provided",
                    name_of::<M>(vr)
                )));
            }
        }
        let m = &self.model;
        let n = knowns::<M>().len();
        let n_states = <M::State as StateVector>::DIM;
        // The knowns' first derivatives: f, then the inputs' u'.
        let mut d1 = [0.0; MAX_KNOWNS];
        d1[..n_states].copy_from_slice(m.derivatives(self.time, &m.states()).as_slice());
        for (d, input) in d1[n_states..n].iter_mut().zip(&self.inputs) {
            *d = input.derivatives[0];
        }
        let mut row = [0.0; MAX_KNOWNS];
        // Their second derivatives (only when asked): df/dt, then u''.
        let d2 = orders.contains(&2).then(|| {
            let mut d2 = [0.0; MAX_KNOWNS];
            for (d, vr) in d2.iter_mut().zip(derivative_vrs::<M>()) {
                partials(m, vr, &mut row[..n]);
                *d = dot(&row[..n], &d1[..n]);
            }
            for (d, input) in d2[n_states..n].iter_mut().zip(&self.inputs) {
                *d = input.derivatives[1];
            }
            d2
        });
        for ((&vr, &order), out) in vrs.iter().zip(orders).zip(values.iter_mut()) {
            partials(m, vr, &mut row[..n]);
            *out = match (order, &d2) {
                (2, Some(d2)) => dot(&row[..n], &d2[..n]),
                _ => dot(&row[..n], &d1[..n]),
            };
        }
        super::computed(values, "the output derivatives", Status::Error)
    }
}
