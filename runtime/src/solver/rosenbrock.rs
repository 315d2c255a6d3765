//! The Rosenbrock 2(3) pair of Shampine and Reichelt (MATLAB's ode23s,
//! "The MATLAB ODE Suite", SIAM J. Sci. Comput. 18, 1997): linearly
//! implicit, L-stable, with an embedded third-order error estimate. Each
//! step solves three linear systems with one factorisation of `I - d h J`.
//! The time derivative of `f` is neglected (the models here are autonomous
//! over a step but for input derivatives, where it costs accuracy only).

use super::{
    Control, Embedded, ErrorControlled, Failure, OdeSystem, StateVector, Tolerance, Trial,
    TrialStep, Unprepared,
};

const D: f64 = 0.292_893_218_813_452_5; // 1 / (2 + sqrt 2)
const E32: f64 = 7.414_213_562_373_095; // 6 + sqrt 2

/// The Rosenbrock 2(3) pair as an [`Embedded`] method for the step loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Ros23;

error_controlled!(
    /// Error-controlled, L-stable Rosenbrock 2(3).
    Rosenbrock23,
    Ros23
);

impl<S: StateVector> Embedded<S> for Ros23 {
    // Order 2 with a third-order estimate: the error scales as h^3. A plain
    // I controller; a rejected step shrinks at least 2x.
    const CONTROL: Control = Control {
        safety: 0.9,
        fac_min: 0.2,
        fac_max: 5.0,
        expo: 1.0 / 3.0,
        beta: 0.0,
        reject_max: 0.5,
    };
    const ORDER: f64 = 2.0;
    type Prepared = S::Factored;
    /// k1, k2.
    type Stages = [S; 2];
    /// y0, h k1, h k2 (MATLAB's ntrp23s).
    type Dense = [S; 3];
    /// Factorises `I - d h J` with the Jacobian at the start of the step.
    fn prepare<O: OdeSystem<S>>(
        sys: &mut O,
        t: f64,
        y: &S,
        h: f64,
    ) -> Result<S::Factored, Unprepared> {
        let jac = sys
            .jacobian(t, y)
            .ok_or(Unprepared::Fail(Failure::Jacobian { t }))?;
        // Singular W: a smaller step makes it closer to I.
        S::factor(&jac, D * h).ok_or(Unprepared::Shrink(0.25))
    }

    /// One step of size `h`: the new state, its derivative, the error norm.
    fn trial<O: OdeSystem<S>>(
        sys: &mut O,
        w: &S::Factored,
        tol: &Tolerance,
        step: TrialStep<'_, S>,
    ) -> Trial<S, Self::Stages> {
        let TrialStep { t, y, f0, h, t_new } = step;
        let solved = (|| {
            let k1 = S::solve(w, f0)?;
            let f1 = sys.f(t + 0.5 * h, &(*y + k1 * (0.5 * h)));
            let k2 = S::solve(w, &(f1 - k1))? + k1;
            let y_new = *y + k2 * h;
            let f2 = sys.f(t_new, &y_new);
            let k3 = S::solve(w, &(f2 - (k2 - f1) * E32 - (k1 - *f0) * 2.0))?;
            let err = tol.norm(&((k1 - k2 * 2.0 + k3) * (h / 6.0)), y, &y_new);
            Some(Trial {
                y: y_new,
                dy: f2,
                err: if err.is_finite() { err } else { f64::INFINITY },
                stages: [k1, k2],
            })
        })();
        solved.unwrap_or(Trial {
            y: *y,
            dy: *f0,
            err: f64::INFINITY,
            stages: [*f0; 2],
        })
    }

    fn dense<O: OdeSystem<S>>(_: &mut O, _: f64, k: &[S; 2], y0: &S, _: &S, h: f64) -> [S; 3] {
        [*y0, k[0] * h, k[1] * h]
    }

    /// Shampine and Reichelt's interpolant: `y0 + h (s1 k1 + s2 k2)` with
    /// `s1 = theta (1 - theta) / (1 - 2d)`, `s2 = theta (theta - 2d) / (1 - 2d)`;
    /// second order, and exact at both ends.
    fn interpolate(r: &[S; 3], theta: f64) -> S {
        let s1 = theta * (1.0 - theta) / (1.0 - 2.0 * D);
        let s2 = theta * (theta - 2.0 * D) / (1.0 - 2.0 * D);
        r[0] + r[1] * s1 + r[2] * s2
    }

    /// A cautious first step: a small fraction of the span.
    fn initial_step<O: OdeSystem<S>>(
        _: &mut O,
        _: &Tolerance,
        t: f64,
        _: &S,
        _: &S,
        t_end: f64,
    ) -> f64 {
        let span = t_end - t;
        if span.is_finite() {
            (span * 1e-3).max(1e-9)
        } else {
            1e-3
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::Solver;
    use crate::solver::test_problems::*;
    use nalgebra::{Matrix2, Vector2};

    /// A closure system with a closure Jacobian.
    struct WithJacobian<F, J>(F, J);
    impl<F, J> OdeSystem<Vector2<f64>> for WithJacobian<F, J>
    where
        F: FnMut(f64, &Vector2<f64>) -> Vector2<f64>,
        J: FnMut(f64, &Vector2<f64>) -> Option<Matrix2<f64>>,
    {
        fn f(&mut self, t: f64, y: &Vector2<f64>) -> Vector2<f64> {
            (self.0)(t, y)
        }
        fn jacobian(&mut self, t: f64, y: &Vector2<f64>) -> Option<Matrix2<f64>> {
            (self.1)(t, y)
        }
    }

    fn oscillator_jacobian(_t: f64, _y: &Vector2<f64>) -> Option<Matrix2<f64>> {
        Some(Matrix2::new(0.0, 1.0, -1.0, 0.0))
    }

    /// Fixed steps (no error control): order 2.
    #[test]
    fn observed_order_is_two() {
        let error = |h| {
            let y0 = Vector2::new(1.0, 0.0);
            let w = Vector2::<f64>::factor(&oscillator_jacobian(0.0, &y0).unwrap(), D * h).unwrap();
            let mut sys = WithJacobian(oscillator, oscillator_jacobian);
            fixed_step_error(h, |t, y, f0| {
                Ros23::trial(&mut sys, &w, &ANY_TOLERANCE, TrialStep::full(t, y, f0, h)).y
            })
        };
        assert_order(error, [0.02, 0.01, 0.005], 2.0, 0.15, "observed");
    }

    #[test]
    fn tolerance_is_honoured_and_steps_land_exactly() {
        let mut errors = vec![];
        for tol in [1e-4, 1e-7] {
            let mut rb = Solver::Rosenbrock23(Rosenbrock23::new(tol, tol));
            let (mut t, mut y) = (0.0, Vector2::new(1.0, 0.0));
            for i in 1..=10 {
                rb.advance(
                    &mut WithJacobian(oscillator, oscillator_jacobian),
                    &mut t,
                    &mut y,
                    i as f64,
                )
                .unwrap();
                assert_eq!(t, i as f64);
            }
            errors.push((y - oscillator_exact(10.0)).amax());
        }
        // A second-order method: the global error over ten periods is some
        // hundred local tolerances, and follows the tolerance as tol^(2/3)
        // (x100 for tol / 1000).
        assert!(
            errors[1] < 1e3 * 1e-7 && errors[0] > 30.0 * errors[1],
            "{errors:?}"
        );
    }

    /// A very stiff autonomous problem, y1' = -1e6 (y1 - y2), y2' = -y2:
    /// after a fast transient y1 follows y2 = exp(-t). The L-stable method
    /// follows it with large steps (an explicit method would need h < 3e-6,
    /// over a million steps to t = 5).
    #[test]
    fn stiff_problem_with_large_steps() {
        let lambda = 1e6;
        let f = |_t: f64, y: &Vector2<f64>| Vector2::new(-lambda * (y[0] - y[1]), -y[1]);
        let jac = |_t: f64, _y: &Vector2<f64>| Some(Matrix2::new(-lambda, lambda, 0.0, -1.0));
        let mut rb = Solver::Rosenbrock23(Rosenbrock23::new(1e-6, 1e-6));
        let (mut t, mut y) = (0.0, Vector2::new(0.0, 1.0));
        let mut calls = 0;
        let counted = |t: f64, y: &Vector2<f64>| {
            calls += 1;
            f(t, y)
        };
        rb.advance(&mut WithJacobian(counted, jac), &mut t, &mut y, 5.0)
            .unwrap();
        let y2 = (-5f64).exp();
        let y1 = y2 * lambda / (lambda - 1.0);
        // Second order: the global error is a few tolerances.
        assert!(
            (y[0] - y1).abs() < 2e-5 && (y[1] - y2).abs() < 2e-5,
            "{y:?}"
        );
        assert!(calls < 5_000, "{calls} right-hand sides");
    }

    #[test]
    fn without_a_jacobian_it_fails_cleanly() {
        let mut rb = Solver::Rosenbrock23(Rosenbrock23::new(1e-6, 1e-6));
        let (mut t, mut y) = (0.0, Vector2::new(1.0, 0.0));
        let err = rb
            .advance(&mut crate::solver::Ode(oscillator), &mut t, &mut y, 1.0)
            .unwrap_err();
        assert!(matches!(err, Failure::Jacobian { .. }));
        assert_eq!((t, y), (0.0, Vector2::new(1.0, 0.0)));
    }

    /// Shampine and Reichelt's extension of one step of `h` from t = 0.5 on
    /// the oscillator: its largest error against the exact solution at nine
    /// points inside the step.
    fn extension_error(h: f64) -> f64 {
        let t0 = 0.5;
        let jacobian = oscillator_jacobian(t0, &oscillator_exact(t0)).unwrap();
        let w = Vector2::<f64>::factor(&jacobian, D * h).unwrap();
        let sys = &mut WithJacobian(oscillator, oscillator_jacobian);
        crate::solver::test_problems::extension_error::<Ros23>(sys, &w, oscillator_exact, t0, h)
    }

    /// A second-order interpolant: its error inside a step scales as h^3.
    #[test]
    fn continuous_extension_is_of_order_two() {
        let hs = [0.04, 0.02, 0.01];
        assert_order(extension_error, hs, 3.0, 0.2, "interpolation error");
    }
}
