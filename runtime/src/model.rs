//! What a model gives the FMI runtime: the small trait [`FmuModel`] and its
//! variable list, each variable declared once with its accessors.
//! [`crate::declarations`] derives everything else from the list.

use fmu_model_description::{Causality, Initial, ModelInfo, ScalarVariable, Variability};

use crate::solver::{DormandPrince45, Solver, StateVector};

/// How the runtime reads and writes one variable of a model `M`.
#[derive(Debug)]
pub enum Access<M> {
    /// A Real (FMI 3.0: `Float64`).
    Real {
        /// Reads the value.
        get: fn(&M) -> f64,
        /// `None` for variables that can never be set (calculated ones).
        set: Option<fn(&mut M, f64)>,
    },
    /// An Integer or Enumeration (FMI 3.0: `Int32`).
    Integer {
        /// Reads the value.
        get: fn(&M) -> i32,
        /// `None` for variables that can never be set.
        set: Option<fn(&mut M, i32)>,
    },
}

// Derived Clone/Copy would demand M: Clone; fn pointers are always Copy.
impl<M> Clone for Access<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M> Copy for Access<M> {}

/// One variable: its model-description declaration and its accessors.
/// The value reference is not written anywhere: it is the position in the
/// model's list (plus one; value reference 0 is `time`).
#[derive(Debug)]
pub struct Variable<M> {
    /// The declaration in the model description.
    pub meta: ScalarVariable,
    /// How the runtime reads and writes it.
    pub access: Access<M>,
    /// For an unknown of `fmi2GetDirectionalDerivative` (an output or a state
    /// derivative): writes its partial derivatives with respect to the
    /// knowns, the continuous states in state order and then the inputs in
    /// declaration order.
    pub partials: Option<fn(&M, &mut [f64])>,
    /// Where the standard lets it be set: a bit per [`Phase`], worked out
    /// once, here.
    pub(crate) settable: u8,
}

/// A constructor of [`Variable`] for the [`Access`] variant `$variant`,
/// read (and written, if `set` is given) as `$ty`.
macro_rules! variable_constructor {
    ($(#[$doc:meta])* $name:ident, $ty:ty, $variant:ident) => {
        $(#[$doc])*
        pub const fn $name(
            meta: ScalarVariable,
            get: fn(&M) -> $ty,
            set: Option<fn(&mut M, $ty)>,
        ) -> Self {
            Self::with_access(meta, Access::$variant { get, set })
        }
    };
}

impl<M> Variable<M> {
    variable_constructor!(
        /// A Real variable that can be read and, if `set` is given, written.
        real, f64, Real
    );

    /// A Real calculated from the others (initial calculated, never set):
    /// a state derivative, or an output that is not a state.
    pub const fn calculated(meta: ScalarVariable, get: fn(&M) -> f64) -> Self {
        Self::real(meta.calculated(), get, None)
    }

    /// Adds the partial derivatives of this unknown (see [`Variable::partials`]).
    pub const fn with_partials(mut self, partials: fn(&M, &mut [f64])) -> Self {
        self.partials = Some(partials);
        self
    }

    variable_constructor!(
        /// An Integer or Enumeration variable.
        integer, i32, Integer
    );

    /// Continuous state `I` (its index in [`FmuModel::State`] and among the
    /// knowns of the partials): an output with initial exact, read and
    /// written through the state vector, whose partial is 1 with respect to
    /// itself.
    pub const fn state<const I: usize>(meta: ScalarVariable) -> Self
    where
        M: FmuModel,
    {
        Self::real(
            meta.output().exact(),
            |s| s.states().as_slice()[I],
            Some(|s, v| {
                let mut x = s.states();
                x.as_mut_slice()[I] = v;
                s.set_states(&x);
            }),
        )
        .with_partials(|_, d| d[I] = 1.0)
    }

    /// The derivative of continuous state `I` (`meta` names the state with
    /// `derivative_of`): initial calculated, read as component `I` of
    /// [`FmuModel::derivatives`] at the model's states, so that the
    /// equations are written once, there. Its partials are the model's to
    /// give ([`Variable::with_partials`]). Accessors see no time, so the
    /// right-hand side is evaluated at `t = 0`: for autonomous equations
    /// only (those that do not read `t`).
    pub const fn derivative<const I: usize>(meta: ScalarVariable) -> Self
    where
        M: FmuModel,
    {
        Self::calculated(meta, |s| s.derivatives(0.0, &s.states()).as_slice()[I])
    }

    /// A variable without partials; where it is settable follows from `meta`.
    const fn with_access(meta: ScalarVariable, access: Access<M>) -> Self {
        Self {
            meta,
            access,
            partials: None,
            settable: settable_in(&meta),
        }
    }

    /// Whether the standard lets this variable be set at all (FMI 2.0.5,
    /// 4.2.4 footnotes: initial exact/approx before and during
    /// initialization, inputs, tunable parameters).
    pub fn is_settable_somewhere(&self) -> bool {
        self.settable != 0
    }
}

/// Where an instance is, as far as setting variables goes: the footnotes of
/// FMI 2.0.5, 4.2.4 and 3.2.3 (FMI 3.0 keeps the same rules).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Phase {
    /// After instantiation, before initialization.
    Instantiated,
    /// Initialization mode.
    Initialization,
    /// Co-Simulation at a communication point, Model Exchange in event mode.
    Running,
    /// Model Exchange between events.
    ContinuousTime,
    /// Nothing can be set (terminated, after an error or a failed step).
    Closed,
}

impl Phase {
    /// Its bit in [`Variable`]'s settable phases (none for `Closed`).
    pub const fn bit(self) -> u8 {
        match self {
            Phase::Closed => 0,
            other => 1 << other as u8,
        }
    }
}

/// The phases in which the standard lets a variable be set (FMI 2.0.5,
/// 4.2.4 and 3.2.3 footnotes; FMI 3.0 keeps the rules): before
/// initialization initial exact and approx; during it initial exact; at a
/// communication point or in event mode tunable parameters; in
/// continuous-time mode continuous inputs; and inputs throughout (also
/// before initialization, their start value, as fmpy sets them).
const fn settable_in(m: &ScalarVariable) -> u8 {
    let initial = m.effective_initial();
    let input = matches!(m.causality, Causality::Input);
    let exact = matches!(initial, Some(Initial::Exact));
    let approx = matches!(initial, Some(Initial::Approx));
    if matches!(m.variability, Variability::Constant) || !(input || exact || approx) {
        return 0;
    }
    let tunable = matches!(m.causality, Causality::Parameter)
        && matches!(m.variability, Variability::Tunable);
    let continuous = matches!(m.variability, Variability::Continuous);
    let mut bits = Phase::Instantiated.bit();
    if input || exact {
        bits |= Phase::Initialization.bit();
    }
    if input || tunable {
        bits |= Phase::Running.bit();
    }
    if input && continuous {
        bits |= Phase::ContinuousTime.bit();
    }
    bits
}

/// A model the runtime can turn into an FMU (Co-Simulation, where the FMU
/// integrates itself, and Model Exchange, where the importer does).
///
/// The value of `Self` is everything that defines the model's state:
/// parameters, inputs and continuous states. It must be reachable through
/// the settable variables, which is what FMU states are serialized from.
pub trait FmuModel: Clone + Send + 'static {
    /// The continuous state vector: an `SVector<f64, N>` of nalgebra, or
    /// [`NoStates`](crate::NoStates).
    type State: StateVector;

    /// Model name, identifier, capabilities, units, default experiment.
    const INFO: ModelInfo;

    /// The variables, without `time` (the runtime declares it, with value
    /// reference 0).
    const VARIABLES: &'static [Variable<Self>];

    /// The model at its start values.
    fn new() -> Self;

    /// The continuous states. The default, zeros, is for a model without
    /// states ([`NoStates`](crate::NoStates)); a model with states overrides
    /// it with [`FmuModel::set_states`] and [`FmuModel::derivatives`]
    /// ([`check_declarations`](crate::check_declarations) catches one left
    /// out: the declared states would not read the model's).
    fn states(&self) -> Self::State {
        Self::State::zeros()
    }

    /// Sets the continuous states (the default does nothing: no states).
    fn set_states(&mut self, _x: &Self::State) {}

    /// `dx/dt` at time `t` (s) and state `x`, with the current inputs and
    /// parameters (the default, zeros: no states).
    fn derivatives(&self, _t: f64, _x: &Self::State) -> Self::State {
        Self::State::zeros()
    }

    /// Checks the parameters after they changed, beyond what the runtime
    /// checks of each value set (finite, not below its declared `min`, an
    /// item of its enumeration); the message says what is wrong. The
    /// default accepts every value within those limits.
    fn check(&self) -> Result<(), String> {
        Ok(())
    }

    /// The integrator the model's parameters select, for relative tolerance
    /// `tolerance`. The default: Dormand-Prince 4(5) with `tolerance` as
    /// both relative and absolute tolerance.
    fn solver(&self, tolerance: f64) -> Solver<Self::State> {
        Solver::DormandPrince45(DormandPrince45::new(tolerance, tolerance))
    }

    /// The integrator a Co-Simulation step needs instead of `current` when
    /// the model takes another method for stepping across communication
    /// points (`across`) than for landing ([`FmuModel::solver`]'s); `None`
    /// (the default): keep `current`. It runs on every step that is not
    /// covered by the last one: decide without building a solver.
    fn switch_solver(
        &self,
        _tolerance: f64,
        _across: bool,
        _current: &Solver<Self::State>,
    ) -> Option<Solver<Self::State>> {
        None
    }

    /// A bound the state must stay within in Co-Simulation, as a function
    /// of the state that is positive inside: the FMU stops where it reaches
    /// 0, located on the integrator's continuous extension (FMI 2.0: the
    /// step returns `fmi2Discard` there). `None`: no bound (the default).
    fn bound(&self, _x: &Self::State) -> Option<f64> {
        None
    }

    /// FMI 3.0 only: the declaration of the event indicator that carries
    /// [`FmuModel::bound`], a local continuous Real with initial
    /// calculated, positive inside, with the states it depends on (e.g.
    /// `ScalarVariable::real("phiMargin", "...").calculated().depends_on(&["theta"])`).
    /// The runtime appends it after [`FmuModel::VARIABLES`], with value
    /// reference `VARIABLES.len() + 1`, and lists it as `<EventIndicator>`;
    /// FMI 2.0 does not see it. `None` (the default): no event indicator.
    const BOUND_INDICATOR: Option<ScalarVariable> = None;

    /// What reaching the bound means, for the log.
    fn bound_reached(&self) -> String {
        "the state reached its bound".into()
    }

    /// The FMI 2.0 `modelDescription.xml` of this model.
    fn model_description_xml(generation_date_and_time: &str) -> String {
        crate::with_model_description::<Self, _>(|md| md.to_xml(generation_date_and_time))
    }
}
