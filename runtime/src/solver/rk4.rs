//! The classic fixed-step Runge-Kutta method of order 4.

use super::{Budget, Failure, OdeSystem, StateVector, reaches};

/// Classic RK4 with a fixed internal step, shortened where needed to land on
/// the limit of a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk4<S> {
    /// Internal step, s.
    pub h: f64,
    /// Where it stands: time (s) and state.
    pub(crate) position: Option<(f64, S)>,
}

impl<S: StateVector> Rk4<S> {
    /// `h` > 0, s.
    pub fn new(h: f64) -> Self {
        Self { h, position: None }
    }

    /// One RK4 step of size `h`.
    #[inline]
    pub fn step_from<O: OdeSystem<S>>(sys: &mut O, t: f64, y: &S, h: f64) -> S {
        let k1 = sys.f(t, y);
        let k2 = sys.f(t + 0.5 * h, &(*y + k1 * (0.5 * h)));
        let k3 = sys.f(t + 0.5 * h, &(*y + k2 * (0.5 * h)));
        let k4 = sys.f(t + h, &(*y + k3 * h));
        *y + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
    }

    pub(crate) fn restart(&mut self, t: f64, y: &S) {
        self.position = Some((t, *y));
    }

    /// One step from the position, shortened to land on `limit`.
    pub(crate) fn step<O: OdeSystem<S>>(
        &mut self,
        sys: &mut O,
        limit: f64,
        budget: &mut Budget,
    ) -> Result<(), Failure> {
        let (t, y) = self.position.ok_or(Failure::NoPosition)?;
        // The fixed step makes the forecast exact from the first step; the
        // message then names fixedStep, not the tolerance.
        budget
            .check_reach(t, self.h, limit)
            .map_err(|mut failure| {
                if let Failure::Unreachable { fixed, .. } = &mut failure {
                    *fixed = true;
                }
                failure
            })?;
        budget.spend(t)?;
        let last = reaches(t, self.h, limit);
        let h = if last { limit - t } else { self.h };
        let y_new = Self::step_from(sys, t, &y, h);
        if !y_new.is_finite() {
            return Err(Failure::NonFinite { t });
        }
        self.position = Some((if last { limit } else { t + h }, y_new));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::test_problems::*;
    use crate::solver::{Ode, Solver};
    use nalgebra::Vector2;

    fn global_error(h: f64) -> f64 {
        let mut rk = Solver::Rk4(Rk4::new(h));
        let (mut t, mut y) = (0.0, Vector2::new(1.0, 1.0));
        rk.advance(&mut Ode(nonlinear), &mut t, &mut y, 2.0)
            .unwrap();
        assert_eq!(t, 2.0);
        (y - nonlinear_exact(2.0)).amax()
    }

    #[test]
    fn observed_order_is_four() {
        assert_order(global_error, [0.1, 0.05, 0.025], 4.0, 0.15, "observed");
    }

    #[test]
    fn lands_exactly_with_a_shortened_last_step() {
        let mut rk = Solver::Rk4(Rk4::new(0.3));
        let (mut t, mut y) = (0.0, Vector2::new(1.0, 0.0));
        rk.advance(&mut Ode(oscillator), &mut t, &mut y, 1.0)
            .unwrap();
        assert_eq!(t, 1.0);
        assert!((y - oscillator_exact(1.0)).amax() < 1e-3);
    }

    #[test]
    fn non_finite_state_keeps_the_last_good_point() {
        let blow_up = |_t: f64, y: &Vector2<f64>| Vector2::new(y[0] * y[0] * 1e300, 0.0);
        let mut rk = Solver::Rk4(Rk4::new(0.1));
        let (mut t, mut y) = (0.0, Vector2::new(1.0, 0.0));
        let err = rk
            .advance(&mut Ode(blow_up), &mut t, &mut y, 1.0)
            .unwrap_err();
        assert!(matches!(err, Failure::NonFinite { .. }));
        assert!(y.iter().all(|v| v.is_finite()));
        assert!(t < 1.0);
    }
}
