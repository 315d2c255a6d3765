//! The embedded Runge-Kutta pair of Dormand and Prince, order 5(4), with
//! FSAL, local extrapolation and a PI step-size controller (the scheme of
//! Hairer, Norsett & Wanner, "Solving ODEs I", section II.4 and DOPRI5).

use super::{
    Control, Embedded, ErrorControlled, OdeSystem, StateVector, Tolerance, Trial, TrialStep,
    Unprepared,
};

// Butcher tableau (c_i, a_ij); the 5th-order weights are the last row (FSAL).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error weights: 5th-order minus 4th-order solution.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// The continuous extension (Hairer's CONTD5, after Shampine 1986): the
// fourth-order interpolant's last coefficient.
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Dormand-Prince 5(4) as an [`Embedded`] pair for the step loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Dopri5;

error_controlled!(
    /// Error-controlled Dormand-Prince 5(4) integrator.
    DormandPrince45,
    Dopri5
);

impl<S: StateVector> Embedded<S> for Dopri5 {
    // Hairer's DOPRI5 defaults: safety 0.9, the step shrinks at most 5x and
    // grows at most 10x per step, PI (Lund) stabilisation beta = 0.04.
    const CONTROL: Control = Control {
        safety: 0.9,
        fac_min: 0.2,
        fac_max: 10.0,
        expo: 0.2 - 0.04 * 0.75,
        beta: 0.04,
        reject_max: 1.0,
    };
    const ORDER: f64 = 5.0;
    /// k1, k3, k4, k5, k6, k7 (k2 has no weight in the extension).
    type Stages = [S; 6];
    /// Hairer's rcont1 .. rcont5.
    type Dense = [S; 5];
    explicit_pair!(|sys, tol, (t, y, k1, h, t_new)| {
        let k2 = sys.f(t + C2 * h, &(*y + *k1 * (A21 * h)));
        let k3 = sys.f(t + C3 * h, &(*y + (*k1 * A31 + k2 * A32) * h));
        let k4 = sys.f(t + C4 * h, &(*y + (*k1 * A41 + k2 * A42 + k3 * A43) * h));
        let k5 = sys.f(
            t + C5 * h,
            &(*y + (*k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h),
        );
        let k6 = sys.f(
            t_new,
            &(*y + (*k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h),
        );
        let y_new = *y + (*k1 * A71 + k3 * A73 + k4 * A74 + k5 * A75 + k6 * A76) * h;
        let k7 = sys.f(t_new, &y_new);
        let e = (*k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
        let err = tol.norm(&e, y, &y_new);
        Trial {
            y: y_new,
            dy: k7,
            // A NaN anywhere makes the step a rejection.
            err: if err.is_finite() { err } else { f64::INFINITY },
            stages: [*k1, k3, k4, k5, k6, k7],
        }
    });

    #[inline]
    fn dense<O: OdeSystem<S>>(_: &mut O, _: f64, k: &[S; 6], y0: &S, y1: &S, h: f64) -> [S; 5] {
        let [k1, k3, k4, k5, k6, k7] = *k;
        let dy = *y1 - *y0;
        let bspl = k1 * h - dy;
        [
            *y0,
            dy,
            bspl,
            dy - k7 * h - bspl,
            (k1 * D1 + k3 * D3 + k4 * D4 + k5 * D5 + k6 * D6 + k7 * D7) * h,
        ]
    }

    #[inline]
    fn interpolate(r: &[S; 5], theta: f64) -> S {
        let s1 = 1.0 - theta;
        r[0] + (r[1] + (r[2] + (r[3] + r[4] * s1) * theta) * s1) * theta
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::test_problems::*;
    use crate::solver::{Failure, Ode, Solver};
    use nalgebra::Vector2;

    /// The 5th-order solution of fixed steps (no error control).
    #[test]
    fn observed_order_is_five() {
        let error = |h| {
            let mut sys = Ode(oscillator);
            fixed_step_error(h, |t, y, k1| {
                Dopri5::trial(&mut sys, &(), &ANY_TOLERANCE, TrialStep::full(t, y, k1, h)).y
            })
        };
        assert_order(error, [0.1, 0.05, 0.025], 5.0, 0.2, "observed");
    }

    /// The embedded error estimate is the local error of the 4th-order
    /// solution: it scales as h^5.
    #[test]
    fn error_estimate_scales_as_h5() {
        let tol = Tolerance {
            rtol: 0.0,
            atol: 1.0,
        }; // err = RMS of the raw estimate
        let y = Vector2::new(1.0, 1.0);
        let k1 = nonlinear(0.3, &y);
        let est = |h: f64| {
            Dopri5::trial(
                &mut Ode(nonlinear),
                &(),
                &tol,
                TrialStep::full(0.3, &y, &k1, h),
            )
            .err
        };
        let p = (est(0.02) / est(0.01)).log2();
        assert!((p - 5.0).abs() < 0.3, "estimate order {p}");
    }

    #[test]
    fn tolerance_is_honoured_and_steps_land_exactly() {
        let mut errors = vec![];
        for tol in [1e-4, 1e-7, 1e-10] {
            let e = oscillator_error_landing_each_second(Solver::DormandPrince45(
                DormandPrince45::new(tol, tol),
            ));
            errors.push(e);
            assert!(e < 1e3 * tol, "tol {tol}: error {e}");
        }
        assert!(
            errors[0] > 100.0 * errors[1] && errors[1] > 100.0 * errors[2],
            "{errors:?}"
        );
    }

    #[test]
    fn step_size_is_kept_across_calls() {
        let mut dp = Solver::DormandPrince45(DormandPrince45::new(1e-8, 1e-8));
        let (mut t, mut y) = (0.0, Vector2::new(1.0, 0.0));
        dp.advance(&mut Ode(oscillator), &mut t, &mut y, 5.0)
            .unwrap();
        let h = dp.next_step_size();
        assert!(h > 0.01, "{h}");
        // A short call that shortens its step does not forget the step size.
        dp.advance(&mut Ode(oscillator), &mut t, &mut y, 5.0 + 1e-6)
            .unwrap();
        assert!(dp.next_step_size() >= h, "{} < {h}", dp.next_step_size());
    }

    #[test]
    fn non_finite_derivative_is_a_failure_with_the_last_good_state() {
        // Finite-time blow-up: y' = y^2, y(0) = 1 explodes at t = 1.
        let f = |_t: f64, y: &Vector2<f64>| Vector2::new(y[0] * y[0], 0.0);
        let mut dp = Solver::DormandPrince45(DormandPrince45::new(1e-8, 1e-8));
        let (mut t, mut y) = (0.0, Vector2::new(1.0, 0.0));
        let err = dp.advance(&mut Ode(f), &mut t, &mut y, 2.0).unwrap_err();
        assert!(
            matches!(
                err,
                Failure::StepSizeUnderflow { .. }
                    | Failure::NonFinite { .. }
                    | Failure::TooManySteps { .. }
            ),
            "{err:?}"
        );
        // It stops at the singularity, with a finite last state.
        assert!(
            (t - 1.0).abs() < 1e-3 && y[0].is_finite() && y[0] > 1e6,
            "t = {t}, y = {y:?}"
        );
    }

    /// Hairer's continuous extension of one step of `h` from t = 0.3 on the
    /// nonlinear problem: its largest error against the exact solution at
    /// nine points inside the step.
    fn extension_error(h: f64) -> f64 {
        let sys = &mut Ode(nonlinear);
        crate::solver::test_problems::extension_error::<Dopri5>(sys, &(), nonlinear_exact, 0.3, h)
    }

    /// A fourth-order interpolant: its error inside a step scales as h^5.
    #[test]
    fn continuous_extension_is_of_order_four() {
        let hs = [0.1, 0.05, 0.025];
        assert_order(extension_error, hs, 5.0, 0.3, "interpolation error");
    }
}
