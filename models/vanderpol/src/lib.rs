//! The Van der Pol oscillator of the Modelica Reference FMUs, with their
//! variable names and value references, as an FMU of FMI 2.0 and 3.0
//! (Co-Simulation and Model Exchange): the whole of a model written on
//! `fmu-runtime`, which gives everything else (the C API, the integrator,
//! FMU states, directional derivatives, the model description).
//!
//! `der(x0) = x1`, `der(x1) = mu (1 - x0^2) x1 - x0`, from `x0 = 2`, `x1 = 0`.

use fmu_model_description::{DefaultExperiment, ModelInfo, ScalarVariable as Sv};
use fmu_runtime::{FmuModel, Variable};
use nalgebra::Vector2;

/// The model's state: the oscillator's states and its parameter.
#[derive(Debug, Clone)]
pub struct VanDerPol {
    /// `(x0, x1)`.
    x: Vector2<f64>,
    /// The damping.
    mu: f64,
}

type V = Variable<VanDerPol>;

impl FmuModel for VanDerPol {
    type State = Vector2<f64>;

    const INFO: ModelInfo = ModelInfo {
        default_experiment: DefaultExperiment::new(0.0, 20.0, 1e-6, 1e-2),
        ..fmu_runtime::model_info!("VanDerPol", "Van der Pol oscillator")
    };

    // Value reference = position + 1 (0 is time), as in the Reference FMUs.
    // The partials are with respect to the states, in state order (x0, x1).
    const VARIABLES: &'static [V] = &[
        V::state::<0>(Sv::real("x0", "the first state").start(2.0)),
        V::derivative::<0>(Sv::real("der(x0)", "").derivative_of("x0"))
            .with_partials(|_, d| d[1] = 1.0),
        V::state::<1>(Sv::real("x1", "the second state").start(0.0)),
        V::derivative::<1>(Sv::real("der(x1)", "").derivative_of("x1")).with_partials(|s, d| {
            d[0] = -2.0 * s.mu * s.x[0] * s.x[1] - 1.0;
            d[1] = s.mu * (1.0 - s.x[0] * s.x[0]);
        }),
        V::real(
            Sv::real("mu", "").fixed_parameter().start(1.0),
            |s| s.mu,
            Some(|s, v| s.mu = v),
        ),
    ];

    /// The equations (autonomous: `t` is not used).
    fn derivatives(&self, _t: f64, x: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(x[1], self.mu * (1.0 - x[0] * x[0]) * x[1] - x[0])
    }

    fn new() -> Self {
        Self {
            x: Vector2::new(2.0, 0.0),
            mu: 1.0,
        }
    }

    fn set_states(&mut self, x: &Vector2<f64>) {
        self.x = *x;
    }

    fn states(&self) -> Vector2<f64> {
        self.x
    }
}

fmu_runtime::export_fmi2!(VanDerPol);
fmu_runtime::export_fmi3!(VanDerPol);
