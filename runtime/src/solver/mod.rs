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
//!
//! One job a file: [`StateVector`] (`state.rs`); [`Failure`] and its
//! message (`failure.rs`); the step budget of one call and the time
//! resolution (`budget.rs`); [`Solver`], the configured method behind one
//! interface (`integrator.rs`); the step loop of the error-controlled
//! methods (`driver.rs`), with the controller's fast `pow` (`fast.rs`) and
//! the continuous extension as numbers (`dense.rs`); one file per method
//! (`dopri5.rs`, `dop853.rs`, `rosenbrock.rs`, `rk4.rs`); what an FMU state
//! keeps of them (`memory.rs`).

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

/// In an [`Embedded`] impl of an explicit pair: nothing is prepared beyond
/// `f`, and `trial` is the closure-like body given, with the system, the
/// tolerance, and the [`TrialStep`]'s `t`, `y`, `f0`, `h` and `t_new` bound
/// to the names it gives them.
macro_rules! explicit_pair {
    (|$sys:ident, $tol:ident, ($t:ident, $y:ident, $f0:ident, $h:ident, $t_new:ident)| $body:expr) => {
        type Prepared = ();

        #[inline]
        fn prepare<O: OdeSystem<S>>(_: &mut O, _: f64, _: &S, _: f64) -> Result<(), Unprepared> {
            Ok(())
        }

        #[inline]
        fn trial<O: OdeSystem<S>>(
            $sys: &mut O,
            _: &(),
            $tol: &Tolerance,
            step: TrialStep<'_, S>,
        ) -> Trial<S, Self::Stages> {
            let TrialStep {
                t: $t,
                y: $y,
                f0: $f0,
                h: $h,
                t_new: $t_new,
            } = step;
            $body
        }
    };
}

mod budget;
mod dense;
mod dop853;
mod dopri5;
mod driver;
mod failure;
mod fast;
mod integrator;
pub(crate) mod memory;
mod rk4;
mod rosenbrock;
mod state;

pub use budget::MAX_STEPS_PER_CALL;
pub(crate) use budget::{Budget, TIME_EPS, reaches};
pub(crate) use dense::DenseStates;
pub use dop853::{Dop853, step_with_extension as dop853_step_with_extension};
pub use dopri5::DormandPrince45;
pub(crate) use driver::{
    Control, Embedded, ErrorControlled, Tolerance, Trial, TrialStep, Unprepared,
};
pub use failure::{DIVERGED, Failure};
pub use integrator::Solver;
pub use rk4::Rk4;
pub use rosenbrock::Rosenbrock23;
pub use state::StateVector;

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

#[cfg(test)]
pub(crate) mod test_problems;
