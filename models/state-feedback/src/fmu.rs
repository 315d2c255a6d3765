//! The StateFeedback FMU: its variables, each declared once, bound to the
//! control law. It has no continuous states: the output follows the inputs
//! at every instant (direct feedthrough).

use fmu_model_description::{DefaultExperiment, ModelInfo, ScalarVariable as Sv, si};
use fmu_runtime::{FmuModel, NoStates, Variable};

use crate::law::Gains;

/// The controller as the FMU sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct StateFeedback {
    pub gains: Gains,
    /// Measured `(x, v, phi, omega)`: m, m/s, rad, rad/s.
    pub y: [f64; 4],
    /// Reference cart position, m.
    pub r: f64,
}

type V = Variable<StateFeedback>;

/// A measured-state input (index `i` of `y`).
macro_rules! measured {
    ($name:literal, $i:literal, $unit:literal, $desc:literal) => {
        V::real(
            Sv::real($name, $desc).input().start(0.0).unit($unit),
            |s| s.y[$i],
            Some(|s, v| s.y[$i] = v),
        )
    };
}

/// A tunable gain of the state feedback (index `i` of `K`), starting at the
/// LQR design.
macro_rules! gain {
    ($name:literal, $i:literal, $unit:literal, $desc:literal) => {
        tunable(
            Sv::real($name, $desc)
                .start(crate::law::K_LQR[$i])
                .unit($unit),
            |s| s.gains.K[$i],
            |s, v| s.gains.K[$i] = v,
        )
    };
}

/// A tunable parameter.
const fn tunable(meta: Sv, get: fn(&StateFeedback) -> f64, set: fn(&mut StateFeedback, f64)) -> V {
    V::real(meta.tunable_parameter(), get, Some(set))
}

/// The partials of F with respect to the knowns `(x, v, phi, omega, r)`.
fn force_partials(s: &StateFeedback, d: &mut [f64]) {
    if s.gains.saturated(s.gains.linear(&s.y, s.r)) {
        return; // flat: all zero
    }
    for (d, k) in d.iter_mut().zip(s.gains.K) {
        *d = -k;
    }
    d[4] = s.gains.Nbar;
}

impl FmuModel for StateFeedback {
    type State = NoStates;

    const INFO: ModelInfo = ModelInfo {
        model_exchange: None,
        fmi3_model_exchange: None,
        units: &[
            si::S,
            si::M,
            si::M_PER_S,
            si::RAD,
            si::RAD_PER_S,
            si::N,
            si::N_PER_M,
            si::N_S_PER_M,
            si::N_PER_RAD,
            si::N_S_PER_RAD,
        ],
        default_experiment: DefaultExperiment::new(0.0, 10.0, 1e-9, 1e-3),
        ..fmu_runtime::model_info!(
            "StateFeedback",
            "State-feedback controller F = Nbar r - K (x, v, phi, omega) of the CTMS inverted pendulum (LQR design), optionally saturated",
        )
    };

    // Knowns of the partials (no states): the inputs x, v, phi, omega, r.
    const VARIABLES: &'static [V] = &[
        measured!("x", 0, "m", "measured cart position"),
        measured!("v", 1, "m/s", "measured cart velocity"),
        measured!(
            "phi",
            2,
            "rad",
            "measured deviation of the pendulum from upright"
        ),
        measured!("omega", 3, "rad/s", "measured angular velocity"),
        V::real(
            Sv::real("r", "reference cart position")
                .input()
                .start(0.0)
                .unit("m"),
            |s| s.r,
            Some(|s, v| s.r = v),
        ),
        V::real(
            Sv::real("F", "force on the cart")
                .output()
                .calculated()
                .unit("N")
                .depends_on(&["x", "v", "phi", "omega", "r"]),
            |s| s.gains.force(&s.y, s.r),
            None,
        )
        .with_partials(force_partials),
        gain!("K1", 0, "N/m", "gain on x"),
        gain!("K2", 1, "N.s/m", "gain on v"),
        gain!("K3", 2, "N/rad", "gain on phi"),
        gain!("K4", 3, "N.s/rad", "gain on omega"),
        tunable(
            Sv::real("Nbar", "reference gain")
                .start(crate::law::NBAR_LQR)
                .unit("N/m"),
            |s| s.gains.Nbar,
            |s, v| s.gains.Nbar = v,
        ),
        tunable(
            Sv::real("Fmax", "force limit (0: no limit)")
                .start(0.0)
                .unit("N")
                .min(0.0),
            |s| s.gains.Fmax,
            |s, v| s.gains.Fmax = v,
        ),
    ];

    fn new() -> Self {
        Self {
            gains: Gains::default(),
            y: [0.0; 4],
            r: 0.0,
        }
    }
    // No check: the runtime refuses a value that is not finite or below
    // its declared min (Fmax >= 0), and every finite gain is a valid law.
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declarations_follow_the_standard() {
        fmu_runtime::check_declarations::<StateFeedback>().unwrap();
    }

    /// FMI 3.0 counts tunable parameters among the knowns of an output
    /// (FMI 3.0.2, section 2.4.8): F depends on the gains as well as on the
    /// inputs. No Model Exchange, no event indicator.
    #[test]
    fn fmi3_force_depends_on_inputs_and_gains() {
        fmu_runtime::with_fmi3_model_description::<StateFeedback, _>(|md| {
            let vr = |n| md.value_reference(n).unwrap();
            let ms = md.structure();
            assert_eq!(ms.outputs.len(), 1);
            assert_eq!(ms.outputs[0].value_reference, vr("F"));
            let mut expected: Vec<u32> = ["x", "v", "phi", "omega", "r"]
                .into_iter()
                .chain(["K1", "K2", "K3", "K4", "Nbar", "Fmax"])
                .map(vr)
                .collect();
            expected.sort_unstable();
            assert_eq!(ms.outputs[0].dependencies, Some(expected));
            assert!(ms.event_indicators.is_empty());
            let xml = md.to_xml("2026-01-01T00:00:00Z");
            assert!(!xml.contains("<ModelExchange"));
        });
    }
}
