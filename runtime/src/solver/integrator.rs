//! The integrator an FMU is configured with: one of the methods, behind
//! one interface (where it stands, one step, its continuous extension).

use super::{
    Budget, Dop853, DormandPrince45, Failure, MAX_STEPS_PER_CALL, OdeSystem, Rk4, Rosenbrock23,
    StateVector,
};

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

/// `$ec` for the error-controlled methods, with `$s` bound to their step
/// loop ([`ErrorControlled`](super::ErrorControlled): all three are one
/// loop around their pair), and `$rk` for RK4, with `$r` bound to it: the
/// one place that lists the methods.
macro_rules! by_method {
    ($solver:expr, $s:ident => $ec:expr, $r:pat => $rk:expr) => {
        match $solver {
            Solver::DormandPrince45(DormandPrince45($s)) => $ec,
            Solver::Dop853(Dop853($s)) => $ec,
            Solver::Rosenbrock23(Rosenbrock23($s)) => $ec,
            Solver::Rk4($r) => $rk,
        }
    };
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
            let result = self.step(sys, (t_end, t_end), &mut budget);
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
        by_method!(self, s => s.restart(t, y), r => r.restart(t, y))
    }

    /// Where the integrator stands (the end of its last step), if anywhere.
    #[inline]
    pub(crate) fn position(&self) -> Option<(f64, S)> {
        by_method!(self, s => s.position.map(|p| (p.t, p.y)), r => r.position)
    }

    /// One step from the position, never past `limit`; `target`, where the
    /// caller is heading, sizes the first step ever (RK4 takes its fixed
    /// step).
    #[inline]
    pub(crate) fn step<O: OdeSystem<S>>(
        &mut self,
        sys: &mut O,
        (target, limit): (f64, f64),
        budget: &mut Budget,
    ) -> Result<(), Failure> {
        by_method!(self, s => s.step(sys, target, limit, budget), r => r.step(sys, limit, budget))
    }

    /// The step size the next step will try, s (0 before the first).
    #[inline]
    pub(crate) fn next_step_size(&self) -> f64 {
        by_method!(self, s => s.h, r => r.h)
    }

    /// Takes `h` (s) as the next step size to try, if positive (RK4 keeps
    /// its fixed step): for a method that takes over from another.
    #[inline]
    pub(crate) fn take_step_size(&mut self, h: f64) {
        if h > 0.0 {
            by_method!(self, s => s.h = h, _ => {})
        }
    }

    /// The size of the last accepted step, s; `None` without one (RK4:
    /// its fixed step).
    #[inline]
    pub(crate) fn last_step_size(&self) -> Option<f64> {
        by_method!(self, s => s.last.map(|l| l.h), r => Some(r.h))
    }

    /// The solution at `t` within the last step (its continuous extension,
    /// evaluated with `sys`, the system the step integrated, the first time
    /// it is needed); `None` without one.
    #[inline]
    pub(crate) fn interpolate<O: OdeSystem<S>>(&mut self, sys: &mut O, t: f64) -> Option<S> {
        by_method!(self, s => s.interpolate(sys, t),
            r => r.position.filter(|p| p.0 == t).map(|p| p.1))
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
        by_method!(self, s => s.covering(sys, t0, t_end), _ => None)
    }

    /// Evaluates the last step's continuous extension now, with `sys`, the
    /// system the step integrated (before an FMU state keeps it).
    pub(crate) fn complete_extension<O: OdeSystem<S>>(&mut self, sys: &mut O) {
        by_method!(self, s => s.complete(sys), _ => {})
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
        by_method!(self, s => s.invalidate(), r => r.position = None)
    }
}
