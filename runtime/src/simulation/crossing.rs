//! Locating where the model's bound function reaches 0 inside a step: the
//! root finder, on any function of time (the continuous extension gives it
//! between the integrator's points).

/// Where the bound function may be 0: within the tolerance of time
/// (relative, and absolute below 1 s).
pub(crate) const EVENT_TIME_TOL: f64 = 1e-12;

/// The first time in `(a, b]` where `g` reaches 0, `g(a) = ga > 0 >= g(b) =
/// gb`: Illinois regula falsi (a bisection every third step), to
/// [`EVENT_TIME_TOL`]. Where `g` gives `None` the point counts as reached.
pub(crate) fn locate(
    mut a: f64,
    mut ga: f64,
    mut b: f64,
    mut gb: f64,
    mut g: impl FnMut(f64) -> Option<f64>,
) -> f64 {
    let mut side = 0;
    for i in 0..100 {
        if b - a <= EVENT_TIME_TOL * b.abs().max(1.0) {
            break;
        }
        let secant = b - gb * (b - a) / (gb - ga);
        let t = if i % 3 == 2 || !(secant > a && secant < b) {
            0.5 * (a + b)
        } else {
            secant
        };
        let gt = g(t).unwrap_or(gb);
        if gt > 0.0 {
            (a, ga) = (t, gt);
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        } else {
            (b, gb) = (t, gt);
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    /// cos t - 0.5 falls through 0 at pi/3; a flat-topped function (the
    /// secant alone would crawl) is found as well, both to the tolerance.
    #[test]
    fn finds_the_crossing_to_the_time_tolerance() {
        let exact = std::f64::consts::FRAC_PI_3;
        let g = |t: f64| Some(t.cos() - 0.5);
        let t = locate(0.0, g(0.0).unwrap(), 2.0, g(2.0).unwrap(), g);
        assert!(t >= exact && t - exact < 2e-12, "{t} vs {exact}");
        let flat = |t: f64| Some(1e-3 - (t - 0.2).powi(9).max(0.0) * 1e3 - 1e-3 * t);
        let t = locate(0.0, flat(0.0).unwrap(), 1.0, flat(1.0).unwrap(), flat);
        assert!(
            flat(t).unwrap() <= 0.0 && flat(t - 2e-12).unwrap() > 0.0,
            "{t}"
        );
    }
}
