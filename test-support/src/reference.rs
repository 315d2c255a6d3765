//! The pendulum's equations written again, independently of the FMU's code
//! (`inverted_pendulum::pendulum` is not used), and what the tests compare
//! the FMU with: the right-hand side, its Jacobian by central differences,
//! the tutorial's linear model, a classic RK4 integrator and the tutorial's
//! experiment integrated with it. The experiment is also the reference
//! result shipped inside the FMU (`examples/describe-inverted-pendulum/experiment.rs`).
//!
//! The equations are model.md's mass-matrix form
//!
//! ```text
//! [ M + m           m l cos(theta) ] [ xdd  ]   [ F - b xd + m l thd^2 sin(theta) ]
//! [ m l cos(theta)  I + m l^2      ] [ thdd ] = [ -m g l sin(theta)               ]
//! ```
//!
//! solved by Cramer's rule. States are `[x, xd, theta, thd]` (m, m/s, rad,
//! rad/s), theta from the downward vertical (pi is upright).

use std::f64::consts::PI;

/// The physical parameters, named and ordered as in model.md's table: the
/// masses of the cart `M` and of the pendulum `m` (kg), the cart's viscous
/// friction `b` (N s/m), the pin to the pendulum's centre of mass `l` (m),
/// the pendulum's moment of inertia about that centre `I` (kg m^2), and
/// gravity `g` (m/s^2).
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[rustfmt::skip]
pub struct Params { pub M: f64, pub m: f64, pub b: f64, pub l: f64, pub I: f64, pub g: f64 }

/// model.md's parameter table.
#[rustfmt::skip]
pub const TUTORIAL: Params = Params { M: 0.5, m: 0.2, b: 0.1, l: 0.3, I: 0.006, g: 9.8 };

impl Params {
    /// `(name, value)` of the six, by the FMU's variable names.
    pub fn named(&self) -> [(&'static str, f64); 6] {
        let Params { M, m, b, l, I, g } = *self;
        [("M", M), ("m", m), ("b", b), ("l", l), ("I", I), ("g", g)]
    }

    /// The mass matrix at `theta`: `(a11, a12, a22)` (it is symmetric).
    fn mass_matrix(&self, theta: f64) -> (f64, f64, f64) {
        let Params { M, m, l, I, .. } = *self;
        (M + m, m * l * theta.cos(), I + m * l * l)
    }
}

/// The tutorial's force pulse: 1000 N on [0, 1 ms), then 0.
pub const PULSE: f64 = 1000.0;
pub const PULSE_END: f64 = 1e-3;
pub const STOP: f64 = 10.0;
/// Communication step of the experiment, s.
pub const STEP: f64 = 1e-3;

/// `d/dt [x, xd, theta, thd]` with force `f` (N).
pub fn rhs(p: &Params, s: [f64; 4], f: f64) -> [f64; 4] {
    let [_, xd, th, thd] = s;
    let (a11, a12, a22) = p.mass_matrix(th);
    let r1 = f - p.b * xd + p.m * p.l * thd * thd * th.sin();
    let r2 = -p.m * p.g * p.l * th.sin();
    let det = a11 * a22 - a12 * a12;
    [
        xd,
        (a22 * r1 - a12 * r2) / det,
        thd,
        (a11 * r2 - a12 * r1) / det,
    ]
}

/// `[d xdd / dF, d thdd / dF]` at `theta`: the first column of the inverse
/// mass matrix (the input column of the linearisation at any state).
pub fn force_gain(p: &Params, theta: f64) -> [f64; 2] {
    let (a11, a12, a22) = p.mass_matrix(theta);
    let det = a11 * a22 - a12 * a12;
    [a22 / det, -a12 / det]
}

/// The Jacobian of [`rhs`] with respect to `(x, xd, theta, thd, F)` by
/// central differences (relative step 1e-5).
pub fn jacobian_by_differences(p: &Params, s: [f64; 4], f: f64) -> [[f64; 5]; 4] {
    let knowns = [s[0], s[1], s[2], s[3], f];
    let at = |k: [f64; 5]| rhs(p, [k[0], k[1], k[2], k[3]], k[4]);
    let mut jacobian = [[0.0; 5]; 4];
    for (column, &known) in knowns.iter().enumerate() {
        let h = 1e-5 * known.abs().max(1.0);
        let (mut up, mut down) = (knowns, knowns);
        up[column] += h;
        down[column] -= h;
        let (up, down) = (at(up), at(down));
        for (row, entry) in jacobian.iter_mut().enumerate() {
            entry[column] = (up[row] - down[row]) / (2.0 * h);
        }
    }
    jacobian
}

/// The tutorial's linear model about upright (model.md, with
/// `q = I (M+m) + M m l^2`): `A` (4 x 4) with `B` as its fifth column.
#[allow(non_snake_case)]
pub fn linear_model(p: &Params) -> [[f64; 5]; 4] {
    let Params { M, m, b, l, I, g } = *p;
    let q = I * (M + m) + M * m * l * l;
    [
        [0.0, 1.0, 0.0, 0.0, 0.0],
        [
            0.0,
            -(I + m * l * l) * b / q,
            m * m * g * l * l / q,
            0.0,
            (I + m * l * l) / q,
        ],
        [0.0, 0.0, 0.0, 1.0, 0.0],
        [0.0, -m * l * b / q, m * g * l * (M + m) / q, 0.0, m * l / q],
    ]
}

/// model.md's figures of the linear model (4 decimals): `((row, column),
/// value)` of [`linear_model`]'s entries that depend on the parameters.
pub const PUBLISHED_LINEAR_MODEL: [((usize, usize), f64); 6] = [
    ((1, 1), -0.1818),
    ((1, 2), 2.6727),
    ((3, 1), -0.4545),
    ((3, 2), 31.1818),
    ((1, 4), 1.8182),
    ((3, 4), 4.5455),
];

/// `n` classic RK4 steps of `h` from `(t0, s)` with the force `f(t)`.
pub fn rk4(
    p: &Params,
    mut s: [f64; 4],
    t0: f64,
    h: f64,
    n: usize,
    f: impl Fn(f64) -> f64,
) -> [f64; 4] {
    let add = |s: [f64; 4], k: [f64; 4], c: f64| std::array::from_fn(|i| s[i] + c * k[i]);
    for i in 0..n {
        let t = t0 + i as f64 * h;
        let k1 = rhs(p, s, f(t));
        let k2 = rhs(p, add(s, k1, h / 2.0), f(t + h / 2.0));
        let k3 = rhs(p, add(s, k2, h / 2.0), f(t + h / 2.0));
        let k4 = rhs(p, add(s, k3, h), f(t + h));
        s = std::array::from_fn(|j| s[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]));
    }
    s
}

/// phi = theta - pi wrapped to [-pi, pi).
pub fn phi(theta: f64) -> f64 {
    let w = (theta - PI) - 2.0 * PI * ((theta - PI + PI) / (2.0 * PI)).floor();
    if w >= PI { w - 2.0 * PI } else { w }
}

/// The tutorial's experiment from upright at rest, with `sub` RK4 steps per
/// communication step of [`STEP`]: the state after each of the first `n`
/// communication steps. The force is constant over each communication step
/// (the pulse in the first), as the FMU sees it.
pub fn pulse_response(n: usize, sub: usize) -> Vec<[f64; 4]> {
    let mut s = [0.0, 0.0, PI, 0.0];
    (0..n)
        .map(|k| {
            let t = k as f64 * STEP;
            let force = if t < PULSE_END * (1.0 - 1e-9) {
                PULSE
            } else {
                0.0
            };
            s = rk4(&TUTORIAL, s, t, STEP / sub as f64, sub, |_| force);
            s
        })
        .collect()
}

/// `(t, [x, v, theta, omega])` every `every` communication steps to
/// [`STOP`], from upright at rest (RK4 at 10 us).
pub fn tutorial(every: usize) -> Vec<(f64, [f64; 4])> {
    let n = (STOP / STEP).round() as usize;
    let run = pulse_response(n, 100);
    let mut out = vec![(0.0, [0.0, 0.0, PI, 0.0])];
    out.extend(
        (every..=n)
            .step_by(every)
            .map(|k| (k as f64 * STEP, run[k - 1])),
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference reproduces model.md's figures: after the pulse
    /// xd = 1.8180 m/s, thd = 4.5451 rad/s; at 10 s about ten revolutions
    /// and x ~ 7.6 m.
    #[test]
    fn reproduces_the_published_figures() {
        let r = tutorial(1);
        let after = r[1].1;
        assert!(
            (after[1] - 1.8180).abs() < 5e-5 && (after[3] - 4.5451).abs() < 5e-5,
            "{after:?}"
        );
        let end = r.last().unwrap().1;
        let turns = (end[2] - PI) / std::f64::consts::TAU;
        assert!(
            (turns - 10.0).abs() < 0.5 && (end[0] - 7.6).abs() < 0.05,
            "{end:?}"
        );
    }

    /// RK4 at 10 us is accurate: Richardson's estimate (error(h) ~ C h^4,
    /// so error(fine) ~ |fine - coarse| / 15) over the first 2 s.
    #[test]
    fn the_reference_is_accurate() {
        let (fine, coarse) = (pulse_response(2000, 100), pulse_response(2000, 50));
        for (i, name) in ["x", "xd", "theta", "thd"].iter().enumerate() {
            let d = fine
                .iter()
                .zip(&coarse)
                .map(|(a, b)| (a[i] - b[i]).abs())
                .fold(0.0, f64::max);
            assert!(d < 1.5e-10, "{name}: |h - 2h| = {d:e}");
        }
        // The pendulum falls over: theta leaves upright within 2 s.
        assert!((fine[1999][2] - PI).abs() > 1.0);
    }

    /// The published linear model (4 decimals), and the Jacobian by
    /// differences agrees with it at upright.
    #[test]
    fn the_linear_model_is_the_published_one() {
        let a = linear_model(&TUTORIAL);
        for ((r, c), v) in PUBLISHED_LINEAR_MODEL {
            assert!((a[r][c] - v).abs() < 0.5e-4, "A[{r}][{c}] = {}", a[r][c]);
        }
        let fd = jacobian_by_differences(&TUTORIAL, [0.0, 0.0, PI, 0.0], 0.0);
        for r in 0..4 {
            for c in 0..5 {
                assert!((fd[r][c] - a[r][c]).abs() < 1e-6, "[{r}][{c}]");
            }
        }
        // Upright, the force gain is B's column; at rest sin(theta) = 0.
        let b = force_gain(&TUTORIAL, PI);
        assert!((b[0] - a[1][4]).abs() < 1e-12 && (b[1] - a[3][4]).abs() < 1e-12);
    }

    #[test]
    fn phi_wraps_to_half_open_interval() {
        assert_eq!(phi(PI), 0.0);
        assert_eq!(phi(0.0), -PI);
        assert!((phi(3.0 * PI + 0.2) - 0.2).abs() < 1e-14);
        assert!((phi(-PI + 0.2) - 0.2).abs() < 1e-14);
        for k in -50..50 {
            assert!((-PI..PI).contains(&phi(k as f64 * 0.37)));
        }
    }
}
