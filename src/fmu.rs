//! The InvertedPendulum FMU: its variables, each declared once, bound to
//! the physics of [`crate::pendulum`]. This is the whole per-model part;
//! everything FMI is in the runtime (crate `fmu-runtime`).

use std::f64::consts::PI;

use fmu_model_description::{
    BaseUnit, DefaultExperiment, DisplayUnit, EnumerationItem, EnumerationType, ModelInfo,
    ScalarVariable as Sv, UnitDefinition, si,
};

use fmu_runtime::solver::{Dop853, DormandPrince45, Rk4, Rosenbrock23, Solver};
use fmu_runtime::{FmuModel, Variable};

use crate::pendulum::{self, Parameters, State};

/// The experiment's tolerance (`fmi2SetupExperiment`,
/// `fmi3EnterInitializationMode`) is what a run should achieve; each
/// Dormand-Prince step is held to this fraction of it. The pendulum
/// amplifies local errors strongly: the tutorial's 10 s run passes the
/// unstable upright position ten times and turns its local errors into a
/// global error about 1,700 times larger. Held to tolerance / 300, that run
/// stays within ten times the tolerance (measured 7e-9 at 1e-9, 7e-10 at
/// 1e-10), in about 2,500 steps.
pub const LOCAL_TOLERANCE: f64 = 1.0 / 300.0;

/// Values of the `solver` parameter (enumeration type `Solver`).
pub const DORMAND_PRINCE_45: i32 = 1;
pub const RK4: i32 = 2;
pub const ROSENBROCK_23: i32 = 3;
pub const DOP853: i32 = 4;
/// The default: the cheapest of the explicit pairs at the tolerance (see
/// [`AUTOMATIC_DOP853_BELOW`]).
pub const AUTOMATIC: i32 = 5;

/// With `solver = Automatic`, tolerances below this take DOP853, the others
/// Dormand-Prince 5(4). Measured (`cargo bench --bench work_precision`):
/// below it Dormand-Prince stepping across costs the tutorial more than the
/// landing scheme did and DOP853 two to three times less; from it up
/// Dormand-Prince is the cheaper in the closed loop with StateFeedback
/// (which lands every 1 ms: one step either way, 6 stages against 12), and
/// the default must not make that loop slower. So from it up Automatic
/// lands with Dormand-Prince 5(4) and steps across with DOP853
/// ([`FmuModel::switch_solver`]): the tutorial at the default tolerance
/// 1240 -> 932 instructions per 1 ms call (callgrind), error 7.1e-9 ->
/// 2.3e-9; F = sin(2 pi t) 2824 -> 2825.
pub const AUTOMATIC_DOP853_BELOW: f64 = 1e-11;

/// DOP853's steps are held to this fraction of the tolerance, so that the
/// tutorial stays within the tolerance's promise (about what Dormand-Prince
/// reaches there, see [`LOCAL_TOLERANCE`]; measured by `cargo bench --bench
/// work_precision`).
pub const DOP853_LOCAL_TOLERANCE: f64 = 1.0 / 100.0;

/// The model as the FMU sees it: parameters, input, states, solver options.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq)]
pub struct InvertedPendulum {
    pub p: Parameters,
    /// `[x, v, theta, omega]`.
    pub x: State,
    /// Force on the cart, N.
    pub F: f64,
    /// [`DORMAND_PRINCE_45`], [`RK4`], [`ROSENBROCK_23`], [`DOP853`] or
    /// [`AUTOMATIC`].
    pub solver: i32,
    /// RK4's internal step, s.
    pub fixed_step: f64,
    /// Bound on |phi|, rad: a step that ends beyond it fails (the pendulum
    /// fell). The default, pi, is no bound.
    pub phi_max: f64,
}

/// DOP853 held to [`DOP853_LOCAL_TOLERANCE`] of `tolerance`.
fn dop853(tolerance: f64) -> Solver<State> {
    let local = tolerance * DOP853_LOCAL_TOLERANCE;
    Solver::Dop853(Dop853::new(local, local))
}

const DEG: f64 = 180.0 / PI;

const ONE: BaseUnit = BaseUnit::ONE;

/// A display unit in degrees of a unit in radians.
const fn deg(name: &'static str) -> DisplayUnit {
    DisplayUnit {
        name,
        factor: DEG,
        offset: 0.0,
    }
}

const UNITS: &[UnitDefinition] = &[
    si::S,
    si::M,
    si::M_PER_S,
    si::M_PER_S2,
    UnitDefinition::with_display("rad", BaseUnit { rad: 1, ..ONE }, &[deg("deg")]),
    UnitDefinition::with_display(
        "rad/s",
        BaseUnit {
            rad: 1,
            s: -1,
            ..ONE
        },
        &[deg("deg/s")],
    ),
    UnitDefinition::with_display(
        "rad/s2",
        BaseUnit {
            rad: 1,
            s: -2,
            ..ONE
        },
        &[deg("deg/s2")],
    ),
    si::N,
    si::KG,
    si::N_S_PER_M,
    si::KG_M2,
];

const SOLVER_TYPE: EnumerationType = EnumerationType {
    name: "Solver",
    description: "the FMU's internal integrator",
    items: &[
        EnumerationItem {
            name: "DormandPrince45",
            value: DORMAND_PRINCE_45,
            description: "embedded Dormand-Prince 5(4) pair, error-controlled by the experiment's tolerance",
        },
        EnumerationItem {
            name: "RK4",
            value: RK4,
            description: "classic Runge-Kutta 4 with the fixed step fixedStep, shortened to land on communication points",
        },
        EnumerationItem {
            name: "Rosenbrock23",
            value: ROSENBROCK_23,
            description: "L-stable Rosenbrock 2(3) with the analytic Jacobian, error-controlled by the tolerance: for stiff settings (large friction b, tiny inertia)",
        },
        EnumerationItem {
            name: "DOP853",
            value: DOP853,
            description: "Hairer's DOP853, order 8 with a continuous extension of order 7, error-controlled by the tolerance: cheapest at tight tolerances",
        },
        EnumerationItem {
            name: "Automatic",
            value: AUTOMATIC,
            description: "DormandPrince45 or DOP853, whichever is cheaper at the experiment's tolerance (DOP853 below 1e-11)",
        },
    ],
};

type V = Variable<InvertedPendulum>;

// Positions of the knowns in a row of partials.
const X: usize = 0;
const XD: usize = 1;
const THETA: usize = 2;
const THD: usize = 3;
const FORCE: usize = 4;

/// Row `i` of the exact Jacobian of the state derivatives: d/dx, d/dF.
fn jacobian_row(s: &InvertedPendulum, i: usize, d: &mut [f64]) {
    let (a, b) = pendulum::jacobian(&s.p, &s.x, s.F);
    for (j, v) in a.row(i).iter().enumerate() {
        d[j] = *v;
    }
    d[FORCE] = b[i];
}

/// The derivative of state `I`: its value component `I` of the model's
/// derivatives, its partials row `I` of the exact Jacobian (both written
/// once, in [`pendulum`]).
const fn derivative<const I: usize>(meta: Sv) -> V {
    V::derivative::<I>(meta).with_partials(|s, d| jacobian_row(s, I, d))
}

/// A fixed physical parameter read and written through `Parameters`.
const fn parameter(
    meta: Sv,
    get: fn(&InvertedPendulum) -> f64,
    set: fn(&mut InvertedPendulum, f64),
) -> V {
    V::real(meta.fixed_parameter(), get, Some(set))
}

impl FmuModel for InvertedPendulum {
    type State = State;

    const INFO: ModelInfo = ModelInfo {
        units: UNITS,
        enumeration_types: &[SOLVER_TYPE],
        default_experiment: DefaultExperiment::new(0.0, 10.0, 1e-9, 1e-3),
        ..fmu_runtime::model_info!(
            "InvertedPendulum",
            "Nonlinear inverted pendulum on a cart (CTMS tutorial \"Inverted Pendulum: Simulink Modeling\"), integrated inside the FMU",
        )
    };

    // The derivative declarations come in the order of the state vector
    // (der(x), a = der(v), der(theta), alpha = der(omega)): that order is the
    // order of the continuous states in Model Exchange. Each derivative is a
    // variable of its own (initial calculated), not the state v or omega it
    // equals: every importer's rule for InitialUnknowns then gives the same
    // set (fmusim's counts every derivative, fmpy's and the standard's only
    // the calculated ones), as in the Reference FMUs.
    // Knowns of the partials: the states x, v, theta, omega, then the input F.
    const VARIABLES: &'static [V] = &[
        V::real(
            Sv::real("F", "force on the cart").input().start(0.0).unit("N"),
            |s| s.F,
            Some(|s, v| s.F = v),
        ),
        V::state::<X>(
            Sv::real("x", "cart position (state)")
                .start(0.0)
                .unit("m")
                .depends_on(&["x"]),
        ),
        derivative::<X>(
            Sv::real("der(x)", "derivative of x: the cart velocity v")
                .unit("m/s")
                .derivative_of("x")
                .depends_on(&["v"]),
        ),
        V::state::<XD>(
            Sv::real("v", "cart velocity (state)")
                .start(0.0)
                .unit("m/s")
                .depends_on(&["v"]),
        ),
        derivative::<XD>(
            Sv::real("a", "cart acceleration (derivative of v)")
                .unit("m/s2")
                .derivative_of("v")
                .depends_on(&["F", "v", "theta", "omega"]),
        ),
        V::state::<THETA>(
            Sv::real("theta", "pendulum angle from the downward vertical (state, unwrapped; pi is upright)")
                .start(PI)
                .unit("rad")
                .display_unit("deg")
                .depends_on(&["theta"]),
        ),
        derivative::<THETA>(
            Sv::real("der(theta)", "derivative of theta: the angular velocity omega")
                .unit("rad/s")
                .display_unit("deg/s")
                .derivative_of("theta")
                .depends_on(&["omega"]),
        ),
        V::state::<THD>(
            Sv::real("omega", "angular velocity (state)")
                .start(0.0)
                .unit("rad/s")
                .display_unit("deg/s")
                .depends_on(&["omega"]),
        ),
        derivative::<THD>(
            Sv::real("alpha", "angular acceleration (derivative of omega)")
                .unit("rad/s2")
                .display_unit("deg/s2")
                .derivative_of("omega")
                .depends_on(&["F", "v", "theta", "omega"]),
        ),
        V::real(
            Sv::real("phi", "deviation from upright, theta - pi wrapped to [-pi, pi) (the Simscape sensor's angle)")
                .output()
                .calculated()
                .unit("rad")
                .display_unit("deg")
                .depends_on(&["theta"]),
            |s| pendulum::phi(s.x[2]),
            None,
        )
        // The wrap is a jump of 2 pi at the seam, a derivative of 1 elsewhere.
        .with_partials(|_, d| d[THETA] = 1.0),
        V::real(
            Sv::real("N", "horizontal interaction force between cart and pendulum").calculated().unit("N"),
            |s| pendulum::dynamics(&s.p, &s.x, s.F).N,
            None,
        ),
        V::real(
            Sv::real("P", "vertical interaction force between cart and pendulum").calculated().unit("N"),
            |s| pendulum::dynamics(&s.p, &s.x, s.F).P,
            None,
        ),
        parameter(Sv::real("M", "mass of the cart (> 0)").start(0.5).unit("kg"), |s| s.p.M, |s, v| s.p.M = v),
        parameter(
            Sv::real("m", "mass of the pendulum").start(0.2).unit("kg").min(0.0),
            |s| s.p.m,
            |s, v| s.p.m = v,
        ),
        parameter(
            Sv::real("b", "coefficient of viscous friction of the cart").start(0.1).unit("N.s/m"),
            |s| s.p.b,
            |s, v| s.p.b = v,
        ),
        parameter(
            Sv::real("l", "length from the pin to the pendulum's centre of mass (> 0)").start(0.3).unit("m"),
            |s| s.p.l,
            |s, v| s.p.l = v,
        ),
        parameter(
            Sv::real("I", "moment of inertia of the pendulum about its centre of mass").start(0.006).unit("kg.m2").min(0.0),
            |s| s.p.I,
            |s, v| s.p.I = v,
        ),
        parameter(Sv::real("g", "gravity").start(9.8).unit("m/s2"), |s| s.p.g, |s, v| s.p.g = v),
        V::integer(
            Sv::enumeration("solver", "Solver", "the internal integrator")
                .fixed_parameter()
                .start_int(AUTOMATIC),
            |s| s.solver,
            Some(|s, v| s.solver = v),
        ),
        parameter(
            Sv::real("fixedStep", "internal step of the RK4 solver (> 0)").start(1e-3).unit("s"),
            |s| s.fixed_step,
            |s, v| s.fixed_step = v,
        ),
        parameter(
            Sv::real("phiMax", "bound on |phi|: a step stops where |phi| reaches it, and the simulation ends there (pi: no bound)")
                .start(PI)
                .unit("rad")
                .display_unit("deg")
                .min(0.0),
            |s| s.phi_max,
            |s, v| s.phi_max = v,
        ),
    ];

    const BOUND_INDICATOR: Option<Sv> = Some(
        Sv::real(
            "phiMargin",
            "phiMax - |phi|, the event indicator of the bound (1 while phiMax = pi: no bound)",
        )
        .calculated()
        .unit("rad")
        .display_unit("deg")
        .depends_on(&["theta"]),
    );

    fn new() -> Self {
        Self {
            p: Parameters::default(),
            x: State::new(0.0, 0.0, PI, 0.0),
            F: 0.0,
            solver: AUTOMATIC,
            fixed_step: 1e-3,
            phi_max: PI,
        }
    }

    fn states(&self) -> State {
        self.x
    }

    fn set_states(&mut self, x: &State) {
        self.x = *x;
    }

    #[inline]
    fn derivatives(&self, _t: f64, x: &State) -> State {
        pendulum::derivatives(&self.p, x, self.F)
    }

    // The solver needs no check here: the runtime refuses a value that is
    // not an item of its enumeration, set or restored from an FMU state.
    fn check(&self) -> Result<(), String> {
        self.p.check()?;
        if !(self.fixed_step > 0.0 && self.fixed_step.is_finite()) {
            return Err(format!("fixedStep = {} must be > 0", self.fixed_step));
        }
        Ok(())
    }

    /// `phiMax - |phi|`: the pendulum must not fall further from upright.
    fn bound(&self, x: &State) -> Option<f64> {
        // With the default pi there is no bound (|phi| <= pi always), and
        // no wrap to compute per step.
        (self.phi_max < PI).then(|| self.phi_max - pendulum::phi(x[2]).abs())
    }

    fn bound_reached(&self) -> String {
        format!(
            "the pendulum fell past its bound: |phi| reached phiMax = {} rad",
            self.phi_max
        )
    }

    fn solver(&self, tolerance: f64) -> Solver<State> {
        match self.solver {
            RK4 => Solver::Rk4(Rk4::new(self.fixed_step)),
            ROSENBROCK_23 => Solver::Rosenbrock23(Rosenbrock23::new(tolerance, tolerance)),
            DOP853 => dop853(tolerance),
            AUTOMATIC if tolerance < AUTOMATIC_DOP853_BELOW => dop853(tolerance),
            _ => {
                let local = tolerance * LOCAL_TOLERANCE;
                Solver::DormandPrince45(DormandPrince45::new(local, local))
            }
        }
    }

    fn switch_solver(
        &self,
        tolerance: f64,
        across: bool,
        current: &Solver<State>,
    ) -> Option<Solver<State>> {
        // Automatic from AUTOMATIC_DOP853_BELOW up: DOP853 where the
        // integrator steps across (its longer steps pay off over several
        // calls), Dormand-Prince 5(4) where every step lands (one step per
        // call either way, 6 stages against 12).
        if self.solver != AUTOMATIC || tolerance < AUTOMATIC_DOP853_BELOW {
            return None;
        }
        match (across, current) {
            (true, Solver::Dop853(_)) | (false, Solver::DormandPrince45(_)) => None,
            (true, _) => Some(dop853(tolerance)),
            (false, _) => Some(self.solver(tolerance)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_runtime::{Access, check_declarations, scalar_variables};

    #[test]
    fn declarations_follow_the_standard() {
        check_declarations::<InvertedPendulum>().unwrap();
    }

    /// The start values the XML declares are the values a new model has.
    #[test]
    fn start_values_are_the_model_defaults() {
        let model = InvertedPendulum::new();
        for v in InvertedPendulum::VARIABLES {
            match (v.meta.ty, v.access) {
                (
                    fmu_model_description::Type::Real { start: Some(s), .. },
                    Access::Real { get, .. },
                ) => {
                    assert_eq!(get(&model).to_bits(), s.to_bits(), "{}", v.meta.name)
                }
                (
                    fmu_model_description::Type::Enumeration { start: Some(s), .. },
                    Access::Integer { get, .. },
                ) => assert_eq!(get(&model), s, "{}", v.meta.name),
                _ => {}
            }
        }
        assert_eq!(scalar_variables::<InvertedPendulum>()[0].name, "time");
    }

    #[test]
    fn names_the_tests_outside_rely_on() {
        let names: Vec<_> = scalar_variables::<InvertedPendulum>()
            .iter()
            .map(|v| v.name)
            .collect();
        for n in [
            "time",
            "F",
            "x",
            "v",
            "theta",
            "omega",
            "phi",
            "a",
            "alpha",
            "N",
            "P",
            "M",
            "m",
            "b",
            "l",
            "I",
            "g",
            "der(x)",
            "der(theta)",
        ] {
            assert!(names.contains(&n), "{n}");
        }
    }

    /// FMI 3.0 from the same declarations: the FMI 2.0 value references,
    /// the bound's event indicator after them (depending on theta), a token
    /// that is not the GUID; FMI 2.0 does not see the indicator.
    #[test]
    fn fmi3_adds_the_bound_indicator_and_keeps_the_numbering() {
        let guid = fmu_runtime::with_model_description::<InvertedPendulum, _>(|md| md.guid());
        fmu_runtime::with_fmi3_model_description::<InvertedPendulum, _>(|md| {
            for (vr, v) in scalar_variables::<InvertedPendulum>().iter().enumerate() {
                assert_eq!(md.value_reference(v.name), Some(vr as u32), "{}", v.name);
            }
            let margin = InvertedPendulum::VARIABLES.len() as u32 + 1;
            assert_eq!(md.value_reference("phiMargin"), Some(margin));
            let ms = md.structure();
            assert_eq!(ms.event_indicators.len(), 1);
            assert_eq!(ms.event_indicators[0].value_reference, margin);
            assert_eq!(
                ms.event_indicators[0].dependencies,
                Some(vec![md.value_reference("theta").unwrap()])
            );
            assert_ne!(md.instantiation_token(), guid);
        });
        let fmi2 = InvertedPendulum::model_description_xml("2026-01-01T00:00:00Z");
        assert!(!fmi2.contains("phiMargin"));
        assert!(fmi2.contains("numberOfEventIndicators=\"0\""));
    }

    #[test]
    fn guid_changes_with_the_interface() {
        let info = InvertedPendulum::INFO;
        let mut vars = scalar_variables::<InvertedPendulum>();
        let md = |vars: &[Sv]| {
            fmu_model_description::ModelDescription {
                info: &info,
                variables: vars,
            }
            .guid()
        };
        let original = md(&vars);
        assert_eq!(original, md(&vars), "deterministic");
        vars[1] = vars[1].unit("m");
        assert_ne!(original, md(&vars), "a unit change is an interface change");
        let mut vars = scalar_variables::<InvertedPendulum>();
        vars.swap(2, 3);
        assert_ne!(original, md(&vars), "value references moved");
    }
}
