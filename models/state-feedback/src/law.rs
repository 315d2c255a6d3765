//! The control law `F = Nbar r - K (x, v, phi, omega)`, optionally saturated.

/// Gains of the CTMS LQR design for the tutorial's pendulum,
/// `Q = diag(5000, 0, 100, 0)`, `R = 1` (the tests recompute them).
pub const K_LQR: [f64; 4] = [-70.7107, -37.8345, 105.5298, 20.9238];
/// Precompensation for a unit reference in cart position.
pub const NBAR_LQR: f64 = -70.7107;

/// Controller parameters.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// State-feedback gains for `(x, v, phi, omega)`: N/m, N.s/m, N/rad, N.s/rad.
    pub K: [f64; 4],
    /// Reference gain, N/m.
    pub Nbar: f64,
    /// Force limit, N; 0 means no limit.
    pub Fmax: f64,
}

impl Default for Gains {
    fn default() -> Self {
        Self {
            K: K_LQR,
            Nbar: NBAR_LQR,
            Fmax: 0.0,
        }
    }
}

impl Gains {
    /// The unsaturated force for the measured state `y = (x, v, phi, omega)`
    /// and reference `r` (m), N.
    pub fn linear(&self, y: &[f64; 4], r: f64) -> f64 {
        self.Nbar * r - self.K.iter().zip(y).map(|(k, y)| k * y).sum::<f64>()
    }

    /// Whether the limit is active for this unsaturated force.
    pub fn saturated(&self, force: f64) -> bool {
        self.Fmax > 0.0 && force.abs() > self.Fmax
    }

    /// The force the controller outputs, N.
    #[allow(non_snake_case)]
    pub fn force(&self, y: &[f64; 4], r: f64) -> f64 {
        let F = self.linear(y, r);
        if self.saturated(F) {
            F.signum() * self.Fmax
        } else {
            F
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn law_and_saturation() {
        let g = Gains::default();
        let y = [0.1, -0.2, 0.05, 0.3];
        let expect =
            NBAR_LQR * 0.2 - (K_LQR[0] * 0.1 + K_LQR[1] * -0.2 + K_LQR[2] * 0.05 + K_LQR[3] * 0.3);
        assert!((g.force(&y, 0.2) - expect).abs() < 1e-12);
        let limited = Gains { Fmax: 1.0, ..g };
        assert_eq!(limited.force(&y, 0.2), expect.signum());
        assert_eq!(limited.force(&[0.0; 4], 0.001), g.force(&[0.0; 4], 0.001));
    }
}
