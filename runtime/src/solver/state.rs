//! The state vector of an ODE: what the integrators compute with (a small
//! fixed-size vector), and the linear algebra the implicit method needs of
//! it.

use std::fmt::Debug;
use std::ops::{Add, Mul, Sub};

/// The state vector of an ODE: a small fixed-size vector (nalgebra's
/// `SVector<f64, N>` implements this for every `N`).
pub trait StateVector:
    Copy
    + Debug
    + PartialEq
    + Send
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<f64, Output = Self>
{
    /// The number of components.
    const DIM: usize;
    /// A square matrix of this dimension (the Jacobian `df/dy`).
    type Matrix: Copy + Debug + Send;
    /// `I - gamma J`, factorised for solving.
    type Factored;
    /// The zero vector.
    fn zeros() -> Self;
    /// The components.
    fn as_slice(&self) -> &[f64];
    /// The components, writable.
    fn as_mut_slice(&mut self) -> &mut [f64];
    /// Whether every component is finite.
    fn is_finite(&self) -> bool {
        self.as_slice().iter().all(|v| v.is_finite())
    }
    /// The matrix whose row `i` `row(i, ..)` writes.
    fn matrix_from_rows(row: impl FnMut(usize, &mut [f64])) -> Self::Matrix;
    /// Factorises `I - gamma J`; `None` if it is singular or not finite.
    fn factor(jacobian: &Self::Matrix, gamma: f64) -> Option<Self::Factored>;
    /// Solves `(I - gamma J) z = b` with a factorisation.
    fn solve(factored: &Self::Factored, b: &Self) -> Option<Self>;
}

impl<const N: usize> StateVector for nalgebra::SVector<f64, N> {
    const DIM: usize = N;
    type Matrix = nalgebra::SMatrix<f64, N, N>;
    /// LU factors (unit lower and upper triangle in one matrix) and the row
    /// permutation. nalgebra's LU needs type-level dimensions that a generic
    /// `N` cannot name, so the elimination is written here.
    type Factored = (nalgebra::SMatrix<f64, N, N>, [usize; N]);
    fn zeros() -> Self {
        nalgebra::SVector::zeros()
    }
    fn matrix_from_rows(mut row: impl FnMut(usize, &mut [f64])) -> Self::Matrix {
        let mut m = Self::Matrix::zeros();
        let mut buf = [0.0; N];
        for i in 0..N {
            buf.iter_mut().for_each(|v| *v = 0.0);
            row(i, &mut buf);
            for (j, v) in buf.iter().enumerate() {
                m[(i, j)] = *v;
            }
        }
        m
    }
    fn factor(jacobian: &Self::Matrix, gamma: f64) -> Option<Self::Factored> {
        let mut a = Self::Matrix::identity() - jacobian * gamma;
        let mut perm = [0; N];
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        // Gaussian elimination with partial pivoting.
        for k in 0..N {
            let pivot = (k..N).max_by(|&i, &j| a[(i, k)].abs().total_cmp(&a[(j, k)].abs()))?;
            if !(a[(pivot, k)].abs() > 0.0 && a[(pivot, k)].is_finite()) {
                return None;
            }
            a.swap_rows(k, pivot);
            perm.swap(k, pivot);
            for i in k + 1..N {
                let l = a[(i, k)] / a[(k, k)];
                a[(i, k)] = l;
                for j in k + 1..N {
                    a[(i, j)] -= l * a[(k, j)];
                }
            }
        }
        Some((a, perm))
    }
    fn as_slice(&self) -> &[f64] {
        nalgebra::Matrix::as_slice(self)
    }
    fn as_mut_slice(&mut self) -> &mut [f64] {
        nalgebra::Matrix::as_mut_slice(self)
    }
    fn solve((lu, perm): &Self::Factored, b: &Self) -> Option<Self> {
        let mut z = Self::zeros();
        for i in 0..N {
            z[i] = b[perm[i]] - (0..i).map(|j| lu[(i, j)] * z[j]).sum::<f64>();
        }
        for i in (0..N).rev() {
            z[i] = (z[i] - (i + 1..N).map(|j| lu[(i, j)] * z[j]).sum::<f64>()) / lu[(i, i)];
        }
        z.iter().all(|v| v.is_finite()).then_some(z)
    }
}
