//! Test problems with known solutions, and the checks of order the
//! methods' tests share.

use nalgebra::Vector2;

use super::{Ode, Solver, Tolerance};

/// y'' = -y, y(0) = (1, 0): exact solution (cos t, -sin t).
pub fn oscillator(_t: f64, y: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(y[1], -y[0])
}

pub fn oscillator_exact(t: f64) -> Vector2<f64> {
    Vector2::new(t.cos(), -t.sin())
}

/// The oscillator with `solver` from t = 0, asked to land on t = 1, 2, ..
/// 10 s in turn (asserting that it does each time): the max error at the end.
pub fn oscillator_error_landing_each_second(mut solver: Solver<Vector2<f64>>) -> f64 {
    let (mut t, mut y) = (0.0, Vector2::new(1.0, 0.0));
    for i in 1..=10 {
        let t_end = i as f64;
        solver
            .advance(&mut Ode(oscillator), &mut t, &mut y, t_end)
            .unwrap();
        assert_eq!(t, t_end);
    }
    (y - oscillator_exact(t)).amax()
}

/// A non-autonomous, nonlinear scalar problem in two components:
/// y1' = -2 t y1^2 (y1 = 1/(1+t^2)), y2' = cos(t) y2 (y2 = exp(sin t)).
pub fn nonlinear(t: f64, y: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-2.0 * t * y[0] * y[0], t.cos() * y[1])
}

pub fn nonlinear_exact(t: f64) -> Vector2<f64> {
    Vector2::new(1.0 / (1.0 + t * t), t.sin().exp())
}

/// Observed order from errors at step sizes h and h/2.
pub fn order(e_h: f64, e_half: f64) -> f64 {
    (e_h / e_half).log2()
}

/// Asserts that `error(h)` falls as `h^p`, within `slack`, from each of
/// the step sizes `hs` (each half the one before) to the next.
pub fn assert_order(error: impl Fn(f64) -> f64, hs: [f64; 3], p: f64, slack: f64, what: &str) {
    let e = hs.map(error);
    for observed in [order(e[0], e[1]), order(e[1], e[2])] {
        assert!(
            (observed - p).abs() < slack,
            "{what} order {observed} (errors {e:?})"
        );
    }
}

/// Global error at t = 2 on the oscillator of fixed steps of size `h`,
/// each `step(t, y, f(t, y))` (no error control).
pub fn fixed_step_error(
    h: f64,
    mut step: impl FnMut(f64, &Vector2<f64>, &Vector2<f64>) -> Vector2<f64>,
) -> f64 {
    let (mut t, mut y) = (0.0, Vector2::new(1.0, 0.0));
    for _ in 0..(2.0 / h).round() as usize {
        y = step(t, &y, &oscillator(t, &y));
        t += h;
    }
    (y - oscillator_exact(2.0)).amax()
}

/// For trial steps whose error estimate is not looked at.
pub const ANY_TOLERANCE: Tolerance = Tolerance {
    rtol: 1.0,
    atol: 1.0,
};

/// The largest error of the continuous extension `at(theta)` of the
/// step of `h` from `t0` against the exact solution `exact`, at nine
/// points inside the step.
pub fn error_inside_step(
    at: impl Fn(f64) -> Vector2<f64>,
    exact: fn(f64) -> Vector2<f64>,
    t0: f64,
    h: f64,
) -> f64 {
    (1..10)
        .map(|i| {
            let theta = i as f64 / 10.0;
            (at(theta) - exact(t0 + theta * h)).amax()
        })
        .fold(0.0, f64::max)
}

/// One step of method `P` (prepared as `prepared`) of `h` from `t0` on
/// `exact`'s solution, and its continuous extension: both ends must be
/// the step's own (to rounding); gives the extension's
/// [`error_inside_step`].
pub fn extension_error<P: super::driver::Embedded<Vector2<f64>>>(
    sys: &mut impl super::OdeSystem<Vector2<f64>>,
    prepared: &P::Prepared,
    exact: fn(f64) -> Vector2<f64>,
    t0: f64,
    h: f64,
) -> f64 {
    let y0 = exact(t0);
    let f0 = sys.f(t0, &y0);
    let step = super::driver::TrialStep::full(t0, &y0, &f0, h);
    let trial = P::trial(sys, prepared, &ANY_TOLERANCE, step);
    let dense = P::dense(sys, t0, &trial.stages, &y0, &trial.y, h);
    assert_eq!(P::interpolate(&dense, 0.0), y0);
    assert!((P::interpolate(&dense, 1.0) - trial.y).amax() < 1e-15);
    error_inside_step(|theta| P::interpolate(&dense, theta), exact, t0, h)
}
