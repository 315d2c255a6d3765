//! A continuous extension as numbers, for FMU states.

use super::StateVector;

/// A continuous extension as numbers (for FMU states): the states it is
/// made of, one after another; any array of states is one.
pub(crate) trait DenseStates<S>: Sized {
    /// How many numbers it holds.
    const LEN: usize;
    fn to_values(&self, out: &mut Vec<f64>);
    /// From [`DenseStates::to_values`]'s numbers (`LEN` of them).
    fn from_values(values: &[f64]) -> Self;
}

impl<S: StateVector, const N: usize> DenseStates<S> for [S; N] {
    const LEN: usize = N * S::DIM;

    fn to_values(&self, out: &mut Vec<f64>) {
        self.iter()
            .for_each(|r| out.extend_from_slice(r.as_slice()));
    }

    fn from_values(values: &[f64]) -> Self {
        std::array::from_fn(|i| {
            let mut r = S::zeros();
            r.as_mut_slice()
                .copy_from_slice(&values[i * S::DIM..(i + 1) * S::DIM]);
            r
        })
    }
}
