//! Two tiny models for the runtime's own unit tests, so that they need no
//! model crate: a driven harmonic oscillator (two states, an input, a
//! bound) and a stateless gain (the outputs follow the inputs, everything
//! else the trait's defaults).

use fmu_model_description::{ModelInfo, ScalarVariable as Sv};
use nalgebra::Vector2;

use crate::model::{FmuModel, Variable};

const fn info(name: &'static str) -> ModelInfo {
    ModelInfo {
        default_experiment: fmu_model_description::DefaultExperiment::new(0.0, 10.0, 1e-9, 1e-3),
        ..crate::model_info(name, "a test model of the runtime")
    }
}

/// `x'' = -x + F` from `x = 1`, at rest; a step fails once `|v| > bound`.
#[derive(Debug, Clone, PartialEq)]
#[allow(non_snake_case)]
pub struct Oscillator {
    pub x: Vector2<f64>,
    pub F: f64,
    pub bound: f64,
}

type V = Variable<Oscillator>;

impl FmuModel for Oscillator {
    type State = Vector2<f64>;
    const INFO: ModelInfo = info("Oscillator");
    const VARIABLES: &'static [Variable<Self>] = &[
        V::real(
            Sv::real("F", "force").input().start(0.0),
            |s| s.F,
            Some(|s, v| s.F = v),
        ),
        V::state::<0>(Sv::real("x", "position").start(1.0).depends_on(&["x"])),
        V::real(
            Sv::real("der(x)", "velocity")
                .calculated()
                .derivative_of("x")
                .depends_on(&["v"]),
            |s| s.x[1],
            None,
        )
        .with_partials(|_, d| d[1] = 1.0),
        V::state::<1>(Sv::real("v", "velocity").start(0.0).depends_on(&["v"])),
        V::real(
            Sv::real("a", "acceleration")
                .calculated()
                .derivative_of("v")
                .depends_on(&["x", "F"]),
            |s| s.F - s.x[0],
            None,
        )
        .with_partials(|_, d| {
            d[0] = -1.0;
            d[2] = 1.0;
        }),
        V::real(
            Sv::real("bound", "bound on |v|")
                .fixed_parameter()
                .start(10.0)
                .min(0.0),
            |s| s.bound,
            Some(|s, v| s.bound = v),
        ),
    ];

    fn new() -> Self {
        Self {
            x: Vector2::new(1.0, 0.0),
            F: 0.0,
            bound: 10.0,
        }
    }

    fn states(&self) -> Vector2<f64> {
        self.x
    }

    fn set_states(&mut self, x: &Vector2<f64>) {
        self.x = *x;
    }

    fn derivatives(&self, _t: f64, x: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(x[1], self.F - x[0])
    }

    const BOUND_INDICATOR: Option<Sv> = Some(
        Sv::real("vMargin", "bound - |v|: the event indicator of the bound")
            .calculated()
            .depends_on(&["v"]),
    );

    fn bound(&self, x: &Vector2<f64>) -> Option<f64> {
        Some(self.bound - x[1].abs())
    }

    fn bound_reached(&self) -> String {
        format!("|v| reached its bound {}", self.bound)
    }
}

/// `y = u`, no states.
#[derive(Debug, Clone, PartialEq)]
pub struct Gain {
    pub u: f64,
}

impl FmuModel for Gain {
    type State = crate::NoStates;
    const INFO: ModelInfo = info("Gain");
    const VARIABLES: &'static [Variable<Self>] = &[
        Variable::<Gain>::real(
            Sv::real("u", "input").input().start(0.0),
            |s| s.u,
            Some(|s, v| s.u = v),
        ),
        Variable::<Gain>::real(
            Sv::real("y", "output")
                .output()
                .calculated()
                .depends_on(&["u"]),
            |s| s.u,
            None,
        )
        .with_partials(|_, d| d[0] = 1.0),
    ];

    fn new() -> Self {
        Self { u: 0.0 }
    }
}

#[test]
fn the_test_models_follow_the_standard() {
    crate::check_declarations::<Oscillator>().unwrap();
    crate::check_declarations::<Gain>().unwrap();
}
