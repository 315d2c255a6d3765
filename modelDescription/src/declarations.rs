//! The pieces of a model description, as `const`-constructible Rust values,
//! shared by FMI 2.0 and FMI 3.0.

/// A model's complete interface: its description and its variables.
///
/// The value reference of `variables[i]` is `i`.
#[derive(Debug, Clone, Copy)]
pub struct ModelDescription<'a> {
    /// Everything but the variables.
    pub info: &'a ModelInfo,
    /// The variables, `time` first.
    pub variables: &'a [ScalarVariable],
}

/// FMI 2.0 `causality` of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// `parameter`: set by the user, constant during the simulation.
    Parameter,
    /// `calculatedParameter`: computed from the parameters.
    CalculatedParameter,
    /// `input`: set by the importer from outside.
    Input,
    /// `output`: read by the importer.
    Output,
    /// `local`: internal, readable but not connected.
    Local,
    /// `independent`: the independent variable, `time`.
    Independent,
}

/// FMI 2.0 `variability` of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// `constant`: never changes.
    Constant,
    /// `fixed`: fixed after initialization.
    Fixed,
    /// `tunable`: may change at communication points and in event mode.
    Tunable,
    /// `discrete`: changes only at events.
    Discrete,
    /// `continuous`: may change at any time (Real only).
    Continuous,
}

/// FMI 2.0 `initial` attribute.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    /// `exact`: the start value is the value.
    Exact,
    /// `approx`: the start value is an iteration start.
    Approx,
    /// `calculated`: computed by the FMU; no start value.
    Calculated,
}

/// The type element of a variable, with its type-specific attributes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Type {
    /// A Real (FMI 3.0: `Float64`).
    Real {
        /// The start value, if the variable has one.
        start: Option<f64>,
        /// The unit, one of [`ModelInfo::units`].
        unit: Option<&'static str>,
        /// The display unit, one of the unit's.
        display_unit: Option<&'static str>,
        /// The inclusive lower bound.
        min: Option<f64>,
        /// The inclusive upper bound.
        max: Option<f64>,
        /// The name of the continuous state this variable is the time
        /// derivative of (written as its index, `derivative="..."`).
        derivative: Option<&'static str>,
    },
    /// An Integer (FMI 3.0: `Int32`).
    Integer {
        /// The start value, if the variable has one.
        start: Option<i32>,
        /// The inclusive lower bound.
        min: Option<i32>,
        /// The inclusive upper bound.
        max: Option<i32>,
    },
    /// Accessed through `fmi2GetInteger`/`fmi2SetInteger`.
    Enumeration {
        /// The name of its [`EnumerationType`].
        declared_type: &'static str,
        /// The start value (an item's value), if the variable has one.
        start: Option<i32>,
    },
}

/// The scalar types of the C API a variable is read and written through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseType {
    /// Real.
    Real,
    /// Integer or Enumeration.
    Integer,
}

impl Type {
    /// The base type a value of this type is read and written as.
    pub const fn base_type(&self) -> BaseType {
        match self {
            Type::Real { .. } => BaseType::Real,
            Type::Integer { .. } | Type::Enumeration { .. } => BaseType::Integer,
        }
    }

    /// Whether a start value is given.
    pub const fn has_start(&self) -> bool {
        match self {
            Type::Real { start, .. } => start.is_some(),
            Type::Integer { start, .. } | Type::Enumeration { start, .. } => start.is_some(),
        }
    }
}

/// One `ScalarVariable`. Built with the `const` methods below, e.g.
/// `ScalarVariable::real("x", "cart position").output().exact().start(0.0).unit("m")`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScalarVariable {
    /// The variable's name, unique in the model.
    pub name: &'static str,
    /// What the variable is, in a few words.
    pub description: &'static str,
    /// Its causality.
    pub causality: Causality,
    /// Its variability.
    pub variability: Variability,
    /// `None`: the attribute is not written, the standard's default applies.
    pub initial: Option<Initial>,
    /// Its type and type attributes.
    pub ty: Type,
    /// For an output or a state derivative: the knowns (inputs, continuous
    /// states) it depends on, by name (`ModelStructure` `dependencies`).
    /// `None` leaves the attribute out: the unknown depends on every known.
    pub dependencies: Option<&'static [&'static str]>,
}

/// A builder method of [`ScalarVariable`] that sets one optional attribute
/// of a Real, panicking (at compile time, in a constant) on any other type.
macro_rules! real_attribute {
    ($(#[$doc:meta])* $name:ident($arg:ident: $ty:ty) sets $field:ident, else $what:literal) => {
        $(#[$doc])*
        pub const fn $name(mut self, $arg: $ty) -> Self {
            match &mut self.ty {
                Type::Real { $field, .. } => *$field = Some($arg),
                _ => panic!(concat!($what, " on a variable that is not Real")),
            }
            self
        }
    };
}

impl ScalarVariable {
    /// A continuous local Real (change causality etc. with the methods below).
    pub const fn real(name: &'static str, description: &'static str) -> Self {
        Self::new(
            name,
            description,
            Type::Real {
                start: None,
                unit: None,
                display_unit: None,
                min: None,
                max: None,
                derivative: None,
            },
        )
    }

    /// An Integer, local and discrete, without start value (set it with
    /// [`ScalarVariable::start_int`]).
    pub const fn integer(name: &'static str, description: &'static str) -> Self {
        Self::new(
            name,
            description,
            Type::Integer {
                start: None,
                min: None,
                max: None,
            },
        )
    }

    /// An Enumeration of the type `declared_type`, local and discrete, starting at item value
    /// `start`.
    pub const fn enumeration(
        name: &'static str,
        declared_type: &'static str,
        description: &'static str,
    ) -> Self {
        Self::new(
            name,
            description,
            Type::Enumeration {
                declared_type,
                start: None,
            },
        )
    }

    const fn new(name: &'static str, description: &'static str, ty: Type) -> Self {
        Self {
            name,
            description,
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: None,
            ty,
            dependencies: None,
        }
    }

    /// The independent variable `time`, in seconds.
    pub const fn time() -> Self {
        Self::real("time", "simulation time")
            .causality(Causality::Independent)
            .unit("s")
    }

    /// Sets the causality.
    pub const fn causality(mut self, causality: Causality) -> Self {
        self.causality = causality;
        self
    }

    /// Sets the variability.
    pub const fn variability(mut self, variability: Variability) -> Self {
        self.variability = variability;
        self
    }

    /// Sets `initial`.
    pub const fn initial(mut self, initial: Initial) -> Self {
        self.initial = Some(initial);
        self
    }

    /// `causality="input"`.
    pub const fn input(self) -> Self {
        self.causality(Causality::Input)
    }

    /// `causality="output"`.
    pub const fn output(self) -> Self {
        self.causality(Causality::Output)
    }

    /// `causality="parameter" variability="fixed"`.
    pub const fn fixed_parameter(self) -> Self {
        self.causality(Causality::Parameter)
            .variability(Variability::Fixed)
    }

    /// `causality="parameter" variability="tunable"`: settable between
    /// communication steps and in event mode too.
    pub const fn tunable_parameter(self) -> Self {
        self.causality(Causality::Parameter)
            .variability(Variability::Tunable)
    }

    /// `initial="exact"`.
    pub const fn exact(self) -> Self {
        self.initial(Initial::Exact)
    }

    /// `initial="calculated"`.
    pub const fn calculated(self) -> Self {
        self.initial(Initial::Calculated)
    }

    real_attribute! {
        /// Sets the Real start value.
        start(value: f64) sets start, else "start(f64)"
    }

    /// Sets the Integer or Enumeration start value.
    pub const fn start_int(mut self, value: i32) -> Self {
        match &mut self.ty {
            Type::Integer { start, .. } | Type::Enumeration { start, .. } => *start = Some(value),
            Type::Real { .. } => panic!("start_int on a Real variable"),
        }
        self
    }

    real_attribute! {
        /// Sets the unit of a Real (a `Unit` of [`ModelInfo::units`]).
        unit(name: &'static str) sets unit, else "unit"
    }

    real_attribute! {
        /// Sets the display unit of a Real (a `DisplayUnit` of its unit).
        display_unit(name: &'static str) sets display_unit, else "display_unit"
    }

    real_attribute! {
        /// Declares this Real the time derivative of the continuous state `state`.
        derivative_of(state: &'static str) sets derivative, else "derivative_of"
    }

    /// Declares the knowns this output or derivative depends on.
    pub const fn depends_on(mut self, knowns: &'static [&'static str]) -> Self {
        self.dependencies = Some(knowns);
        self
    }

    /// The state this variable is the derivative of, if any.
    pub const fn derivative(&self) -> Option<&'static str> {
        match self.ty {
            Type::Real { derivative, .. } => derivative,
            _ => None,
        }
    }

    real_attribute! {
        /// Sets the inclusive lower bound of a Real.
        min(value: f64) sets min, else "min"
    }

    /// The `initial` that applies: the declared one, or the standard's
    /// default for this causality and variability (FMI 2.0, section 2.2.7).
    pub const fn effective_initial(&self) -> Option<Initial> {
        if let Some(initial) = self.initial {
            return Some(initial);
        }
        use Causality as C;
        use Variability as V;
        match (self.causality, self.variability) {
            (C::Input | C::Independent, _) => None,
            (C::Parameter, _) => Some(Initial::Exact),
            (_, V::Constant) => Some(Initial::Exact),
            _ => Some(Initial::Calculated),
        }
    }
}

/// An SI unit as exponents of the base units, `value_SI = factor * value_unit + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseUnit {
    /// Exponent of kilogram.
    pub kg: i32,
    /// Exponent of metre.
    pub m: i32,
    /// Exponent of second.
    pub s: i32,
    /// Exponent of ampere.
    pub a: i32,
    /// Exponent of kelvin.
    pub k: i32,
    /// Exponent of mole.
    pub mol: i32,
    /// Exponent of candela.
    pub cd: i32,
    /// Exponent of radian.
    pub rad: i32,
    /// Value in SI units = `factor` * value + `offset`: the factor.
    pub factor: f64,
    /// The offset (see `factor`).
    pub offset: f64,
}

impl BaseUnit {
    /// A dimensionless unit with factor 1: start from this and set exponents.
    pub const ONE: BaseUnit = BaseUnit {
        kg: 0,
        m: 0,
        s: 0,
        a: 0,
        k: 0,
        mol: 0,
        cd: 0,
        rad: 0,
        factor: 1.0,
        offset: 0.0,
    };
}

/// A display unit: `value_display = factor * value_unit + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplayUnit {
    /// The display unit's name.
    pub name: &'static str,
    /// Display value = `factor` * value + `offset`: the factor.
    pub factor: f64,
    /// The offset (see `factor`).
    pub offset: f64,
}

/// One `Unit` of `UnitDefinitions`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitDefinition {
    /// The unit's name, as the variables' `unit` names it.
    pub name: &'static str,
    /// Its SI base units.
    pub base: BaseUnit,
    /// Its display units.
    pub display_units: &'static [DisplayUnit],
}

impl UnitDefinition {
    /// A unit without display units.
    pub const fn new(name: &'static str, base: BaseUnit) -> Self {
        Self {
            name,
            base,
            display_units: &[],
        }
    }

    /// A unit with one display unit, `value_display = factor * value_unit`.
    pub const fn with_display(
        name: &'static str,
        base: BaseUnit,
        display_units: &'static [DisplayUnit],
    ) -> Self {
        Self {
            name,
            base,
            display_units,
        }
    }
}

/// One item of an enumeration type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EnumerationItem {
    /// The item's name.
    pub name: &'static str,
    /// Its value (what an Enumeration variable holds).
    pub value: i32,
    /// What it means.
    pub description: &'static str,
}

/// A `SimpleType` of `TypeDefinitions` (only enumerations are needed so far).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EnumerationType {
    /// The type's name, as a variable's `declared_type` names it.
    pub name: &'static str,
    /// What the type is.
    pub description: &'static str,
    /// Its items.
    pub items: &'static [EnumerationItem],
}

/// One `Category` of `LogCategories`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogCategory {
    /// The category's name (what `fmi2SetDebugLogging` takes).
    pub name: &'static str,
    /// What the category logs.
    pub description: &'static str,
}

/// `DefaultExperiment`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperiment {
    /// s
    pub start_time: f64,
    /// s
    pub stop_time: f64,
    /// relative tolerance of the internal integrator
    pub tolerance: f64,
    /// s, the communication step size importers use by default
    pub step_size: f64,
}

impl DefaultExperiment {
    /// From `start_time` to `stop_time` (s) at `tolerance`, in communication
    /// steps of `step_size` (s).
    pub const fn new(start_time: f64, stop_time: f64, tolerance: f64, step_size: f64) -> Self {
        Self {
            start_time,
            stop_time,
            tolerance,
            step_size,
        }
    }
}

/// Declares the capability structs of an FMI version's `<ModelExchange>`
/// and `<CoSimulation>` elements: the attributes both elements share, written
/// once in `{ ... }`, then each struct's own. The fields stay plain named
/// fields, so the structs are built with struct literals as before.
macro_rules! interface_capabilities {
    ({ $($shared:tt)* }) => {};
    (
        { $($shared:tt)* }
        $(#[$meta:meta])* $name:ident { $($own:tt)* }
        $($rest:tt)*
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
        pub struct $name {
            $($shared)*
            $($own)*
        }

        interface_capabilities! { { $($shared)* } $($rest)* }
    };
}

interface_capabilities! {
    {
        /// `needsExecutionTool`.
        pub needs_execution_tool: bool,
        /// `canBeInstantiatedOnlyOncePerProcess`.
        pub can_be_instantiated_only_once_per_process: bool,
        /// `canNotUseMemoryManagementFunctions` (FMI 2.0 only).
        pub can_not_use_memory_management_functions: bool,
        /// `canGetAndSetFMUstate`.
        pub can_get_and_set_fmu_state: bool,
        /// `canSerializeFMUstate`.
        pub can_serialize_fmu_state: bool,
        /// `providesDirectionalDerivative`.
        pub provides_directional_derivative: bool,
    }

    /// The capability flags of the `CoSimulation` element. The default is
    /// the standard's: every flag false, no output derivatives.
    CoSimulationCapabilities {
        /// `canHandleVariableCommunicationStepSize`.
        pub can_handle_variable_communication_step_size: bool,
        /// `canInterpolateInputs`.
        pub can_interpolate_inputs: bool,
        /// `maxOutputDerivativeOrder`.
        pub max_output_derivative_order: u32,
        /// `canRunAsynchronuously` (the standard's spelling).
        pub can_run_asynchronuously: bool,
    }

    /// The capability flags of the `ModelExchange` element. The default is
    /// the standard's: every flag false.
    ModelExchangeCapabilities {
        /// `completedIntegratorStepNotNeeded`.
        pub completed_integrator_step_not_needed: bool,
    }
}

interface_capabilities! {
    // The attributes of fmi3InterfaceType (FMI 3.0.2, section 2.4.2).
    {
        /// `needsExecutionTool`.
        pub needs_execution_tool: bool,
        /// `canBeInstantiatedOnlyOncePerProcess`.
        pub can_be_instantiated_only_once_per_process: bool,
        /// `canGetAndSetFMUState`.
        pub can_get_and_set_fmu_state: bool,
        /// Requires `can_get_and_set_fmu_state`.
        pub can_serialize_fmu_state: bool,
        /// `providesDirectionalDerivatives`.
        pub provides_directional_derivatives: bool,
        /// `providesAdjointDerivatives`.
        pub provides_adjoint_derivatives: bool,
        /// `providesPerElementDependencies`.
        pub provides_per_element_dependencies: bool,
        /// `providesEvaluateDiscreteStates`.
        pub provides_evaluate_discrete_states: bool,
    }

    /// The capability flags of the FMI 3.0 `CoSimulation` element (FMI 3.0.2,
    /// sections 2.4.2 and 4.4; `modelIdentifier` is [`ModelInfo::model_identifier`]).
    /// The default is the standard's: every flag false, both numbers 0.
    Fmi3CoSimulationCapabilities {
        /// `canHandleVariableCommunicationStepSize`.
        pub can_handle_variable_communication_step_size: bool,
        /// `maxOutputDerivativeOrder`.
        pub max_output_derivative_order: u32,
        /// `k`: intermediate inputs that are `C^k` help the FMU's solver.
        pub recommended_intermediate_input_smoothness: i32,
        /// The FMU calls the intermediate-update callback; its outputs are
        /// then marked `intermediateUpdate="true"`.
        pub provides_intermediate_update: bool,
        /// `mightReturnEarlyFromDoStep`.
        pub might_return_early_from_do_step: bool,
        /// Requires `provides_intermediate_update`.
        pub can_return_early_after_intermediate_update: bool,
        /// `hasEventMode`.
        pub has_event_mode: bool,
    }

    /// The capability flags of the FMI 3.0 `ModelExchange` element (FMI 3.0.2,
    /// sections 2.4.2 and 3.4). The default is the standard's: every flag false.
    Fmi3ModelExchangeCapabilities {
        /// `needsCompletedIntegratorStep`.
        pub needs_completed_integrator_step: bool,
    }
}

/// Everything of a model description but its variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelInfo {
    /// `modelName`.
    pub model_name: &'static str,
    /// A C identifier: the binary's file name and the `modelIdentifier`.
    pub model_identifier: &'static str,
    /// `description`.
    pub description: &'static str,
    /// `author` (empty: left out).
    pub author: &'static str,
    /// `version` of the model (empty: left out).
    pub version: &'static str,
    /// `copyright` (empty: left out).
    pub copyright: &'static str,
    /// `license` (empty: left out).
    pub license: &'static str,
    /// `generationTool`.
    pub generation_tool: &'static str,
    /// `Some` when the FMU also offers Model Exchange.
    pub model_exchange: Option<ModelExchangeCapabilities>,
    /// FMI 2.0 Co-Simulation (always offered).
    pub co_simulation: CoSimulationCapabilities,
    /// FMI 3.0: `Some` when the FMU also offers Model Exchange.
    pub fmi3_model_exchange: Option<Fmi3ModelExchangeCapabilities>,
    /// FMI 3.0 Co-Simulation.
    pub fmi3_co_simulation: Fmi3CoSimulationCapabilities,
    /// The units the variables use, `s` of `time` included.
    pub units: &'static [UnitDefinition],
    /// The enumeration types the variables declare.
    pub enumeration_types: &'static [EnumerationType],
    /// The log categories of `fmi2SetDebugLogging` / `fmi3SetDebugLogging`.
    pub log_categories: &'static [LogCategory],
    /// `DefaultExperiment`.
    pub default_experiment: DefaultExperiment,
}
