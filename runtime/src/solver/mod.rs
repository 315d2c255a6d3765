//! The integrators the FMU steps itself with. Pure Rust; knows nothing of FMI.
//!
//! - [`DormandPrince45`]: explicit, error-controlled, 5th order;
//! - [`Dop853`]: explicit, error-controlled, 8th order with a continuous
//!   extension of order 7: for tight tolerances;
//! - [`Rk4`]: explicit, fixed step;
//! - [`Rosenbrock23`]: linearly implicit and L-stable, error-controlled, with
//!   the model's Jacobian: for stiff settings, where the explicit pair's step
//!   is limited by stability rather than accuracy.
//!
//! Each integrator is a stepper: it takes one step at a time from where it
//! stands, never past a limit, and keeps its memory (the step size, the
//! step-size controller's history, the derivative where it stands) from one
//! step to the next. The error-controlled ones keep the continuous extension
//! of their last step, so a Co-Simulation slave can step past a
//! communication point and read the solution there. [`Solver::advance`]
//! lands exactly on an end point instead. A failure leaves the integrator
//! at the last accepted point.

/// The public integrator `$name`: the step loop [`ErrorControlled`] around
/// the embedded pair `$pair`, with its tolerances.
macro_rules! error_controlled {
    ($(#[$doc:meta])* $name:ident, $pair:ty) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $name<S: StateVector>(pub(crate) ErrorControlled<S, $pair>);

        impl<S: StateVector> $name<S> {
            /// With relative tolerance `rtol` and absolute tolerance `atol` (state units).
            pub fn new(rtol: f64, atol: f64) -> Self {
                Self(ErrorControlled::new(rtol, atol))
            }
        }
    };
}

/// In an [`Embedded`] impl: the method needs nothing prepared beyond `f`
/// (an explicit pair).
macro_rules! explicit_pair {
    () => {
        type Prepared = ();

        #[inline]
        fn prepare<O: OdeSystem<S>>(_: &mut O, _: f64, _: &S, _: f64) -> Result<(), Unprepared> {
            Ok(())
        }
    };
}

mod dop853;
mod dopri5;
mod driver;
pub(crate) mod memory;
mod rk4;
mod rosenbrock;

use std::fmt::Debug;
use std::ops::{Add, Mul, Sub};

pub use dop853::{Dop853, step_with_extension as dop853_step_with_extension};
pub use dopri5::DormandPrince45;
pub(crate) use driver::{
    Control, Embedded, ErrorControlled, Tolerance, Trial, TrialStep, Unprepared,
};
pub use rk4::Rk4;
pub use rosenbrock::Rosenbrock23;

/// An ODE `y' = f(t, y)`, with the Jacobian `df/dy` where an implicit
/// method needs it.
pub trait OdeSystem<S: StateVector> {
    /// `dy/dt` at time `t` and state `y`.
    fn f(&mut self, t: f64, y: &S) -> S;
    /// `df/dy` at `(t, y)`; `None` where the system has none (an implicit
    /// method then fails with [`Failure::Jacobian`]).
    fn jacobian(&mut self, _t: f64, _y: &S) -> Option<S::Matrix> {
        None
    }
}

/// A closure as an [`OdeSystem`] without a Jacobian.
pub struct Ode<F>(pub F);

impl<S: StateVector, F: FnMut(f64, &S) -> S> OdeSystem<S> for Ode<F> {
    // Always inlined into the stages, as the FMU's own system is.
    #[inline(always)]
    fn f(&mut self, t: f64, y: &S) -> S {
        (self.0)(t, y)
    }
}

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

/// Why an integration stopped short of where it was asked to go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Failure {
    /// At time `t` (s) the state or its derivative is NaN or infinite: at
    /// the start of a step, or (RK4) after one. The error-controlled
    /// methods reject a non-finite trial step and try a smaller one, which
    /// ends in [`Failure::StepSizeUnderflow`] if that does not help.
    NonFinite {
        /// When, s.
        t: f64,
    },
    /// At time `t` (s) a state component passed [`DIVERGED`] in magnitude:
    /// far beyond any physical meaning of the states (nominal 1).
    Diverged {
        /// When, s.
        t: f64,
        /// The component's value.
        value: f64,
    },
    /// The step size fell below what the time's resolution allows.
    StepSizeUnderflow {
        /// When, s.
        t: f64,
        /// The step size, s.
        h: f64,
    },
    /// The budget of internal steps per call was spent at time `t` (s).
    TooManySteps {
        /// When, s.
        t: f64,
        /// The steps taken.
        steps: u32,
    },
    /// At time `t` (s), with the step size `h` (s) the tolerance needs (or
    /// RK4's `fixedStep`, when `fixed`), the end of the call (`remaining` s
    /// away) is out of reach within the budget of `budget` internal steps.
    Unreachable {
        /// Where the budget ran out, s.
        t: f64,
        /// The step size there, s.
        h: f64,
        /// Whether `h` is RK4's `fixedStep` rather than the tolerance's.
        fixed: bool,
        /// The time still to go, s.
        remaining: f64,
        /// Internal steps still allowed, and allowed per call.
        left: u32,
        /// The internal steps allowed per call.
        budget: u32,
    },
    /// An implicit method was given no Jacobian, or `I - gamma J` is singular.
    Jacobian {
        /// When, s.
        t: f64,
    },
    /// The integrator was asked to step without a position (an internal
    /// error of the caller).
    NoPosition,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Failure::NonFinite { t } => write!(f, "the state became non-finite at t = {t} s"),
            Failure::Diverged { t, value } => write!(
                f,
                "the state diverged: a component reached {value:e} at t = {t} s (beyond {DIVERGED:e})"
            ),
            Failure::StepSizeUnderflow { t, h } => {
                write!(f, "step size underflow at t = {t} s (h = {h:e} s)")
            }
            Failure::Jacobian { t } => {
                write!(
                    f,
                    "no usable Jacobian at t = {t} s (missing, or I - gamma J singular)"
                )
            }
            Failure::TooManySteps { t, steps } => {
                write!(
                    f,
                    "{steps} internal steps did not reach the end of the step (stopped at t = {t} s)"
                )
            }
            Failure::Unreachable {
                t,
                h,
                fixed: true,
                remaining,
                left,
                budget,
            } => write!(
                f,
                "at t = {t} s RK4 takes steps of fixedStep = {h:.3e} s: the {remaining:.3e} s left would take about {:.0} internal steps, more than the {left} left of the budget of {budget} per step (shorter communication steps or a larger fixedStep would do)",
                remaining / h
            ),
            Failure::Unreachable {
                t,
                h,
                fixed: false,
                remaining,
                left,
                budget,
            } => write!(
                f,
                "at t = {t} s the tolerance needs steps of {h:.3e} s: the {remaining:.3e} s left would take about {:.0} internal steps, more than the {left} left of the budget of {budget} per step (shorter communication steps, a looser tolerance, or an L-stable method for a stiff setting would do)",
                remaining / h
            ),
            Failure::NoPosition => write!(f, "the integrator has no position (internal error)"),
        }
    }
}

/// Internal steps (accepted or rejected) allowed per communication step or
/// [`Solver::advance`] call: a bound on the cost of one call (a few ms; a
/// step that plainly cannot be reached is refused much sooner, from the
/// forecast of settled step sizes).
pub const MAX_STEPS_PER_CALL: u32 = 10_000;

/// A state component beyond this magnitude means the run diverged (the
/// states' nominal is 1).
pub const DIVERGED: f64 = 1e12;

/// Relative time resolution: two times closer than this (relative) are one.
pub(crate) const TIME_EPS: f64 = 64.0 * f64::EPSILON;

/// The internal steps one call may still take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Budget {
    pub used: u32,
    pub max: u32,
}

impl Budget {
    pub fn new(max: u32) -> Self {
        Self { used: 0, max }
    }

    /// Counts one trial step at time `t`, if the budget allows it.
    #[inline]
    pub fn spend(&mut self, t: f64) -> Result<(), Failure> {
        if self.used >= self.max {
            return Err(Failure::TooManySteps {
                t,
                steps: self.used,
            });
        }
        self.used += 1;
        Ok(())
    }

    /// Fails early when steps of `h` from `t` cannot reach `end` within
    /// what is left.
    #[inline]
    pub fn check_reach(&self, t: f64, h: f64, end: f64) -> Result<(), Failure> {
        let remaining = end - t;
        if remaining > h * (self.max - self.used) as f64 {
            return Err(Failure::Unreachable {
                t,
                h,
                fixed: false,
                remaining,
                left: self.max - self.used,
                budget: self.max,
            });
        }
        Ok(())
    }
}

/// The integrator an FMU is configured with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solver<S: StateVector> {
    /// Embedded Dormand-Prince 5(4) with step-size control.
    DormandPrince45(DormandPrince45<S>),
    /// Classic Runge-Kutta 4 with a fixed step.
    Rk4(Rk4<S>),
    /// Linearly implicit Rosenbrock 2(3), for stiff models.
    Rosenbrock23(Rosenbrock23<S>),
    /// Hairer's DOP853: explicit Runge-Kutta of order 8, for tight tolerances.
    Dop853(Dop853<S>),
}

impl<S: StateVector> Solver<S> {
    /// Advances `y` from `*t` to exactly `t_end` (`*t = t_end` on success),
    /// within [`MAX_STEPS_PER_CALL`] internal steps; after a failure `*t`
    /// and `*y` are the last point reached.
    #[inline]
    pub fn advance<O: OdeSystem<S>>(
        &mut self,
        sys: &mut O,
        t: &mut f64,
        y: &mut S,
        t_end: f64,
    ) -> Result<(), Failure> {
        let mut budget = Budget::new(MAX_STEPS_PER_CALL);
        // RK4 starts over at `(*t, *y)` on every call; the error-controlled
        // methods reuse the derivative at the start when they stand there.
        let there = matches!(self.position(), Some((p, _)) if p == *t);
        if matches!(self, Solver::Rk4(_)) || !there {
            self.restart(*t, y);
        }
        // Each step lands on `t_end` at the latest; `(*t, *y)` follows the
        // position, also when a step fails (the last point reached).
        while *t < t_end {
            let result = self.step(sys, t_end, t_end, &mut budget);
            if let Some(p) = self.position() {
                (*t, *y) = p;
            }
            result?;
        }
        Ok(())
    }

    /// Whether the method has a continuous extension, so that it can step
    /// past a communication point and be read back there (RK4 lands).
    pub(crate) fn has_extension(&self) -> bool {
        !matches!(self, Solver::Rk4(_))
    }

    /// Puts the integrator at `(t, y)`, forgetting any look-ahead.
    #[inline]
    pub(crate) fn restart(&mut self, t: f64, y: &S) {
        match self {
            Solver::DormandPrince45(s) => s.0.restart(t, y),
            Solver::Dop853(s) => s.0.restart(t, y),
            Solver::Rk4(s) => s.restart(t, y),
            Solver::Rosenbrock23(s) => s.0.restart(t, y),
        }
    }

    /// Where the integrator stands (the end of its last step), if anywhere.
    #[inline]
    pub(crate) fn position(&self) -> Option<(f64, S)> {
        match self {
            Solver::DormandPrince45(s) => s.0.position.map(|p| (p.t, p.y)),
            Solver::Dop853(s) => s.0.position.map(|p| (p.t, p.y)),
            Solver::Rk4(s) => s.position,
            Solver::Rosenbrock23(s) => s.0.position.map(|p| (p.t, p.y)),
        }
    }

    /// One step from the position toward `target`, never past `limit`.
    #[inline]
    pub(crate) fn step<O: OdeSystem<S>>(
        &mut self,
        sys: &mut O,
        target: f64,
        limit: f64,
        budget: &mut Budget,
    ) -> Result<(), Failure> {
        match self {
            Solver::DormandPrince45(s) => s.0.step(sys, target, limit, budget),
            Solver::Dop853(s) => s.0.step(sys, target, limit, budget),
            Solver::Rk4(s) => s.step(sys, limit, budget),
            Solver::Rosenbrock23(s) => s.0.step(sys, target, limit, budget),
        }
    }

    /// The step size the next step will try, s (0 before the first).
    #[inline]
    pub(crate) fn next_step_size(&self) -> f64 {
        match self {
            Solver::DormandPrince45(s) => s.0.h,
            Solver::Dop853(s) => s.0.h,
            Solver::Rk4(s) => s.h,
            Solver::Rosenbrock23(s) => s.0.h,
        }
    }

    /// Takes `h` (s) as the next step size to try, if positive (RK4 keeps
    /// its fixed step): for a method that takes over from another.
    #[inline]
    pub(crate) fn take_step_size(&mut self, h: f64) {
        if h > 0.0 {
            match self {
                Solver::DormandPrince45(s) => s.0.h = h,
                Solver::Dop853(s) => s.0.h = h,
                Solver::Rosenbrock23(s) => s.0.h = h,
                Solver::Rk4(_) => {}
            }
        }
    }

    /// The size of the last accepted step, s; `None` without one (RK4:
    /// its fixed step).
    #[inline]
    pub(crate) fn last_step_size(&self) -> Option<f64> {
        match self {
            Solver::DormandPrince45(s) => s.0.last.map(|l| l.h),
            Solver::Dop853(s) => s.0.last.map(|l| l.h),
            Solver::Rk4(s) => Some(s.h),
            Solver::Rosenbrock23(s) => s.0.last.map(|l| l.h),
        }
    }

    /// The solution at `t` within the last step (its continuous extension,
    /// evaluated with `sys`, the system the step integrated, the first time
    /// it is needed); `None` without one.
    #[inline]
    pub(crate) fn interpolate<O: OdeSystem<S>>(&mut self, sys: &mut O, t: f64) -> Option<S> {
        match self {
            Solver::DormandPrince45(s) => s.0.interpolate(sys, t),
            Solver::Dop853(s) => s.0.interpolate(sys, t),
            Solver::Rk4(s) => s.position.filter(|p| p.0 == t).map(|p| p.1),
            Solver::Rosenbrock23(s) => s.0.interpolate(sys, t),
        }
    }

    /// The solution at `t_end` when the last step covers `[t0, t_end]`
    /// (the integrator stands at or past `t_end`), from its extension.
    #[inline]
    pub(crate) fn covering<O: OdeSystem<S>>(
        &mut self,
        sys: &mut O,
        t0: f64,
        t_end: f64,
    ) -> Option<S> {
        match self {
            Solver::DormandPrince45(s) => s.0.covering(sys, t0, t_end),
            Solver::Dop853(s) => s.0.covering(sys, t0, t_end),
            Solver::Rosenbrock23(s) => s.0.covering(sys, t0, t_end),
            Solver::Rk4(_) => None,
        }
    }

    /// Evaluates the last step's continuous extension now, with `sys`, the
    /// system the step integrated (before an FMU state keeps it).
    pub(crate) fn complete_extension<O: OdeSystem<S>>(&mut self, sys: &mut O) {
        match self {
            Solver::DormandPrince45(s) => s.0.complete(sys),
            Solver::Dop853(s) => s.0.complete(sys),
            Solver::Rosenbrock23(s) => s.0.complete(sys),
            Solver::Rk4(_) => {}
        }
    }

    /// Whether the method needs a Jacobian.
    pub fn needs_jacobian(&self) -> bool {
        matches!(self, Solver::Rosenbrock23(_))
    }

    /// Whether `other` is the same method with the same settings (tolerances,
    /// fixed step), whatever the memory of either.
    pub fn same_configuration(&self, other: &Self) -> bool {
        match (self, other) {
            (Solver::DormandPrince45(a), Solver::DormandPrince45(b)) => a.0.tol == b.0.tol,
            (Solver::Dop853(a), Solver::Dop853(b)) => a.0.tol == b.0.tol,
            (Solver::Rk4(a), Solver::Rk4(b)) => a.h == b.h,
            (Solver::Rosenbrock23(a), Solver::Rosenbrock23(b)) => a.0.tol == b.0.tol,
            _ => false,
        }
    }

    /// Forgets where the integrator stands: call after anything the
    /// right-hand side depends on (inputs, parameters, the state) changed.
    #[inline]
    pub fn invalidate(&mut self) {
        match self {
            Solver::DormandPrince45(s) => s.0.invalidate(),
            Solver::Dop853(s) => s.0.invalidate(),
            Solver::Rosenbrock23(s) => s.0.invalidate(),
            Solver::Rk4(s) => s.position = None,
        }
    }
}

/// The error norm of the error-controlled methods: the RMS of `e` weighted
/// by `atol + rtol max(|y0|, |y1|)` (Hairer, Norsett & Wanner, II.4).
#[inline]
pub(crate) fn error_norm<S: StateVector>(rtol: f64, atol: f64, e: &S, y0: &S, y1: &S) -> f64 {
    let sum: f64 = e
        .as_slice()
        .iter()
        .zip(y0.as_slice().iter().zip(y1.as_slice()))
        .map(|(e, (a, b))| {
            let r = e / (atol + rtol * a.abs().max(b.abs()));
            r * r
        })
        .sum();
    (sum / S::DIM.max(1) as f64).sqrt()
}

/// Whether a step of `h` from `t` reaches `t_end` (up to the time's
/// resolution, so that no sliver of a step is left over).
#[inline]
pub(crate) fn reaches(t: f64, h: f64, t_end: f64) -> bool {
    t + h >= t_end - TIME_EPS * t_end.abs().max(h)
}

#[cfg(test)]
pub(crate) mod test_problems;
