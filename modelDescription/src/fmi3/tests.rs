//! The FMI 3.0 view against the standard's text: each rule of
//! [`Fmi3Description::check`] caught on a description that breaks only it,
//! `<ModelStructure>` against the sets section 2.4.8 defines, the token, and
//! the XML read back with an XML parser.

use quick_xml::Reader;
use quick_xml::XmlVersion;
use quick_xml::events::Event;

use super::Fmi3Description;
use crate::{
    BaseUnit, Causality, DefaultExperiment, DisplayUnit, EnumerationItem, EnumerationType,
    Fmi3CoSimulationCapabilities, Fmi3ModelExchangeCapabilities, LogCategory, ModelDescription,
    ModelInfo, ScalarVariable as Sv, UnitDefinition, Variability,
};

const ONE: BaseUnit = BaseUnit::ONE;

const UNITS: &[UnitDefinition] = &[
    UnitDefinition::new("s", BaseUnit { s: 1, ..ONE }),
    UnitDefinition::new("m", BaseUnit { m: 1, ..ONE }),
    UnitDefinition::with_display(
        "rad",
        BaseUnit { rad: 1, ..ONE },
        &[DisplayUnit {
            name: "deg",
            factor: 57.29577951308232,
            offset: 0.0,
        }],
    ),
];

const MODE: EnumerationType = EnumerationType {
    name: "Mode",
    description: "a mode",
    items: &[
        EnumerationItem {
            name: "A",
            value: 1,
            description: "",
        },
        EnumerationItem {
            name: "B",
            value: 2,
            description: "",
        },
    ],
};

/// The fixture's Co-Simulation: everything on that the rules allow
/// together, per-element dependencies and discrete states off.
fn cs() -> Fmi3CoSimulationCapabilities {
    Fmi3CoSimulationCapabilities {
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivatives: true,
        provides_adjoint_derivatives: true,
        can_handle_variable_communication_step_size: true,
        max_output_derivative_order: 2,
        provides_intermediate_update: true,
        might_return_early_from_do_step: true,
        can_return_early_after_intermediate_update: true,
        has_event_mode: true,
        ..Default::default()
    }
}

/// The fixture's Model Exchange: FMU states and both kinds of derivatives,
/// as its Co-Simulation offers them.
fn me() -> Fmi3ModelExchangeCapabilities {
    let cs = cs();
    Fmi3ModelExchangeCapabilities {
        can_get_and_set_fmu_state: cs.can_get_and_set_fmu_state,
        can_serialize_fmu_state: cs.can_serialize_fmu_state,
        provides_directional_derivatives: cs.provides_directional_derivatives,
        provides_adjoint_derivatives: cs.provides_adjoint_derivatives,
        ..Default::default()
    }
}

/// The fixture's model info.
fn fixture() -> ModelInfo {
    ModelInfo {
        model_name: "Fixture",
        model_identifier: "Fixture",
        description: "a model description that follows every rule",
        author: "",
        version: "1",
        copyright: "",
        license: "MIT",
        generation_tool: "tests",
        // The FMI 2.0 elements are no business of the FMI 3.0 rules.
        model_exchange: Some(Default::default()),
        co_simulation: Default::default(),
        fmi3_model_exchange: Some(me()),
        fmi3_co_simulation: cs(),
        units: UNITS,
        enumeration_types: &[MODE],
        log_categories: &[
            LogCategory {
                name: "logEvents",
                description: "events",
            },
            LogCategory {
                name: "logStatusError",
                description: "errors",
            },
        ],
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            tolerance: 1e-6,
            step_size: 1e-3,
        },
    }
}

// Value references of the fixture.
const U: u32 = 1;
const X: u32 = 2;
const DX: u32 = 3;
const V: u32 = 4;
const A: u32 = 5;
const Y: u32 = 6;
const K: u32 = 7;
const KT: u32 = 8;
const MODE_VR: u32 = 9;
const N: u32 = 10;
const MARGIN: u32 = 11;

/// A description that follows every rule: two states (x, v) and their
/// derivatives (der(x), a), an input, outputs, a fixed and a tunable
/// parameter, an enumeration, an integer, and one event indicator.
fn variables() -> Vec<Sv> {
    vec![
        Sv::time(),
        Sv::real("u", "input").input().start(0.0).unit("m"),
        Sv::real("x", "position")
            .output()
            .exact()
            .start(1.0)
            .unit("m")
            .depends_on(&["x"]),
        Sv::real("der(x)", "velocity")
            .calculated()
            .derivative_of("x")
            .depends_on(&["v"]),
        Sv::real("v", "velocity")
            .output()
            .exact()
            .start(0.0)
            .depends_on(&["v"]),
        Sv::real("a", "acceleration")
            .calculated()
            .derivative_of("v")
            .depends_on(&["x", "u"]),
        Sv::real("y", "an angle")
            .unit("rad")
            .display_unit("deg")
            .output()
            .calculated()
            .depends_on(&["x"]),
        Sv::real("k", "a gain")
            .fixed_parameter()
            .start(2.0)
            .min(0.0),
        Sv::real("kt", "a tunable gain")
            .causality(Causality::Parameter)
            .variability(Variability::Tunable)
            .start(1.0),
        Sv::enumeration("mode", "Mode", "a mode")
            .fixed_parameter()
            .start_int(2),
        Sv::integer("n", "a count").fixed_parameter().start_int(3),
    ]
}

fn indicators() -> Vec<Sv> {
    vec![
        Sv::real("margin", "1 - |x|")
            .calculated()
            .depends_on(&["x"]),
    ]
}

/// A `'static` slice for a `ModelInfo` built in a test.
fn leak<T>(v: Vec<T>) -> &'static [T] {
    v.leak()
}

fn with<R>(info: &ModelInfo, vars: &[Sv], ind: &[Sv], f: impl FnOnce(&Fmi3Description) -> R) -> R {
    let md = ModelDescription {
        info,
        variables: vars,
    };
    f(&md.fmi3(ind))
}

fn check(info: &ModelInfo, vars: &[Sv], ind: &[Sv]) -> Result<(), String> {
    with(info, vars, ind, |md| md.check())
}

/// The check fails, and says `needle`.
#[track_caller]
fn fails(info: &ModelInfo, vars: &[Sv], ind: &[Sv], needle: &str) {
    match check(info, vars, ind) {
        Ok(()) => panic!("accepted; expected a problem saying {needle:?}"),
        Err(e) => assert!(e.contains(needle), "{e:?} does not say {needle:?}"),
    }
}

/// The fixture with variable `vr` replaced.
fn replaced(vr: u32, v: Sv) -> Vec<Sv> {
    let mut vars = variables();
    vars[vr as usize] = v;
    vars
}

/// The fixture with one `change` to its model info fails, saying `needle`.
#[track_caller]
fn info_fails(change: impl FnOnce(&mut ModelInfo), needle: &str) {
    let mut info = fixture();
    change(&mut info);
    fails(&info, &variables(), &indicators(), needle);
}

/// The fixture with `vars` for its variables fails, saying `needle`.
#[track_caller]
fn vars_fails(vars: &[Sv], needle: &str) {
    fails(&fixture(), vars, &indicators(), needle);
}

/// The fixture with variable `vr` replaced by `v` fails, saying `needle`.
#[track_caller]
fn replaced_fails(vr: u32, v: Sv, needle: &str) {
    vars_fails(&replaced(vr, v), needle);
}

/// The fixture with `ind` for its event indicators fails, saying `needle`.
#[track_caller]
fn indicators_fail(ind: &[Sv], needle: &str) {
    fails(&fixture(), &variables(), ind, needle);
}

#[test]
fn the_fixture_follows_every_rule() {
    check(&fixture(), &variables(), &indicators()).unwrap();
    // And the FMI 2.0 rules, on the same declarations.
    ModelDescription {
        info: &fixture(),
        variables: &variables(),
    }
    .check()
    .unwrap();
}

// ---- the interface: identifier, capabilities, names of lists (2.4.1-2.4.6)

#[test]
fn model_identifier_is_a_c_identifier() {
    info_fails(
        |info| info.model_identifier = "2 pendulums",
        "not a C identifier",
    );
}

#[test]
fn serializing_fmu_states_needs_getting_and_setting_them() {
    info_fails(
        |info| info.fmi3_co_simulation.can_get_and_set_fmu_state = false,
        "CoSimulation: canSerializeFMUState",
    );
    info_fails(
        |info| {
            let me = info.fmi3_model_exchange.as_mut().unwrap();
            me.can_get_and_set_fmu_state = false;
        },
        "ModelExchange: canSerializeFMUState",
    );
}

#[test]
fn early_return_after_intermediate_update_needs_intermediate_update() {
    info_fails(
        |info| info.fmi3_co_simulation.provides_intermediate_update = false,
        "needs providesIntermediateUpdate",
    );
}

#[test]
fn unit_and_display_unit_names_are_unique() {
    info_fails(
        |info| info.units = leak(vec![UNITS[0], UNITS[1], UNITS[2], UNITS[1]]),
        "unit name \"m\"",
    );
    let deg = UNITS[2].display_units[0];
    let units = vec![
        UNITS[0],
        UNITS[1],
        UnitDefinition::with_display("rad", UNITS[2].base, leak(vec![deg, deg])),
    ];
    info_fails(
        |info| info.units = leak(units),
        "display unit of rad name \"deg\"",
    );
}

#[test]
fn enumeration_types_are_unique_and_well_formed() {
    info_fails(
        |info| info.enumeration_types = &[MODE, MODE],
        "type name \"Mode\"",
    );
    // The fixture with the items of its one enumeration type replaced.
    let fails_with_items = |items: Vec<EnumerationItem>, needle| {
        let mode = EnumerationType {
            items: leak(items),
            ..MODE
        };
        info_fails(|info| info.enumeration_types = leak(vec![mode]), needle);
    };
    fails_with_items(vec![], "an enumeration needs items");
    let a = MODE.items[0];
    let same_name = EnumerationItem { value: 3, ..a };
    fails_with_items(vec![a, same_name], "item of Mode name \"A\"");
    let same_value = EnumerationItem { name: "C", ..a };
    fails_with_items(vec![a, same_value], "item value 1 is not unique");
}

#[test]
fn a_type_name_is_no_variable_name() {
    replaced_fails(
        N,
        Sv::integer("Mode", "a count")
            .fixed_parameter()
            .start_int(3),
        "type \"Mode\" has the name of a variable",
    );
}

#[test]
fn log_category_names_are_unique() {
    let c = fixture().log_categories[0];
    info_fails(
        |info| info.log_categories = leak(vec![c, c]),
        "log category name \"logEvents\"",
    );
}

#[test]
fn the_default_experiment_is_usable() {
    info_fails(
        |info| info.default_experiment.stop_time = 0.0,
        "DefaultExperiment",
    );
}

// ---- variables (2.4.7)

#[test]
fn names_are_unique_across_variables_and_event_indicators() {
    let ind = [Sv::real("y", "clash").calculated()];
    indicators_fail(&ind, "variable name \"y\"");
    replaced_fails(
        N,
        Sv::integer("", "nameless").fixed_parameter().start_int(3),
        "variable name \"\"",
    );
}

#[test]
fn flat_names_have_no_line_breaks_or_tabs() {
    replaced_fails(
        N,
        Sv::integer("n\tm", "a count")
            .fixed_parameter()
            .start_int(3),
        "a flat name",
    );
}

#[test]
fn exactly_one_independent_variable() {
    let mut vars = variables();
    vars.remove(0);
    fails(&fixture(), &vars, &[], "0 independent variables");
    let mut vars = variables();
    vars.push(Sv::time().causality(Causality::Independent));
    vars[10].name = "time2";
    fails(&fixture(), &vars, &[], "2 independent variables");
}

#[test]
fn the_independent_variable_is_a_float64_without_start_or_initial() {
    replaced_fails(
        0,
        Sv::time().start(0.0),
        "time: a start value is not allowed",
    );
    replaced_fails(
        0,
        Sv::time().calculated(),
        "time: initial Calculated is not allowed",
    );
    replaced_fails(
        0,
        Sv::integer("time", "ticks")
            .causality(Causality::Independent)
            .variability(Variability::Discrete),
        "the independent variable must be a Float64",
    );
}

#[test]
fn causality_and_variability_combine_as_the_table_allows() {
    replaced_fails(
        U,
        Sv::real("u", "input")
            .input()
            .variability(Variability::Fixed)
            .start(0.0),
        "u: causality Input with variability Fixed",
    );
    replaced_fails(
        K,
        Sv::real("k", "a gain")
            .causality(Causality::Parameter)
            .start(2.0),
        "k: causality Parameter with variability Continuous",
    );
}

#[test]
fn only_float64_is_continuous() {
    replaced_fails(
        N,
        Sv::integer("n", "a count").output().exact().start_int(3),
        "n: only Float64 variables can be continuous",
    );
}

#[test]
fn initial_as_the_table_allows() {
    let cases = [
        (
            K,
            Sv::real("k", "").fixed_parameter().calculated(),
            "k: initial Calculated",
        ),
        (
            U,
            Sv::real("u", "").input().calculated(),
            "u: initial Calculated",
        ),
        (
            N,
            Sv::integer("n", "")
                .causality(Causality::CalculatedParameter)
                .variability(Variability::Fixed)
                .exact()
                .start_int(3),
            "n: initial Exact",
        ),
        (
            N,
            Sv::integer("n", "")
                .variability(Variability::Fixed)
                .exact()
                .start_int(3),
            "n: initial Exact",
        ),
    ];
    for (vr, v, needle) in cases {
        replaced_fails(vr, v, needle);
    }
    // FMI 3.0 (unlike 2.0) lets an input say initial="exact".
    check(
        &fixture(),
        &replaced(U, Sv::real("u", "").input().exact().start(0.0)),
        &indicators(),
    )
    .unwrap();
}

#[test]
fn start_values_where_required_and_only_there() {
    let cases = [
        (
            X,
            Sv::real("x", "").output().exact(),
            "x: a start value is required",
        ),
        (U, Sv::real("u", "").input(), "u: a start value is required"),
        (
            K,
            Sv::real("k", "").fixed_parameter(),
            "k: a start value is required",
        ),
        (
            N,
            Sv::integer("n", "").variability(Variability::Constant),
            "n: a start value is required",
        ),
        (
            Y,
            Sv::real("y", "").output().calculated().start(1.0),
            "y: a start value is not allowed",
        ),
    ];
    for (vr, v, needle) in cases {
        replaced_fails(vr, v, needle);
    }
}

#[test]
fn units_and_display_units_are_defined() {
    replaced_fails(
        X,
        variables()[X as usize].unit("km"),
        "x: unit Some(\"km\") is not defined",
    );
    replaced_fails(
        X,
        variables()[X as usize].display_unit("deg"),
        "x: display unit \"deg\" is not defined",
    );
    replaced_fails(
        K,
        Sv::real("k", "")
            .fixed_parameter()
            .start(2.0)
            .display_unit("deg"),
        "k: display unit \"deg\" is not defined",
    );
}

#[test]
fn a_declared_type_names_a_defined_float64_type() {
    let (info, vars, ind) = (fixture(), variables(), indicators());
    with(&info, &vars, &ind, |md| {
        let types = md.float64_types();
        super::rules::check_with_types(md, &types).unwrap();
        // x's type (unit m) left out: its declaredType dangles.
        let dangling: Vec<_> = types.iter().filter(|t| t.unit != "m").cloned().collect();
        assert!(dangling.len() < types.len());
        let e = super::rules::check_with_types(md, &dangling).unwrap_err();
        assert!(
            e.contains("x: declaredType of unit \"m\"") && e.contains("not a defined Float64Type"),
            "{e}"
        );
        // A type whose unit is not in UnitDefinitions.
        let mut undefined = types.clone();
        undefined.push(super::Float64Type {
            name: "Float64[km]".into(),
            unit: "km",
            display_unit: None,
        });
        let e = super::rules::check_with_types(md, &undefined).unwrap_err();
        assert!(
            e.contains("type Float64[km]: unit \"km\" is not defined"),
            "{e}"
        );
        // A display unit not under the type's unit.
        let mut wrong = types.clone();
        wrong.push(super::Float64Type {
            name: "Float64[m as deg]".into(),
            unit: "m",
            display_unit: Some("deg"),
        });
        let e = super::rules::check_with_types(md, &wrong).unwrap_err();
        assert!(
            e.contains("type Float64[m as deg]: display unit \"deg\" is not defined"),
            "{e}"
        );
    });
}

#[test]
fn float64_types_are_one_per_unit_and_display_unit() {
    let (info, vars, ind) = (fixture(), variables(), indicators());
    with(&info, &vars, &ind, |md| {
        let types = md.float64_types();
        let mut pairs: Vec<_> = types.iter().map(|t| (t.unit, t.display_unit)).collect();
        let n = pairs.len();
        pairs.sort();
        pairs.dedup();
        assert_eq!(pairs.len(), n, "one type per pair");
        for (_, v) in md.all() {
            if let crate::Type::Real {
                unit: Some(unit),
                display_unit,
                ..
            } = v.ty
            {
                let t = super::Float64Type::declared(&types, v).unwrap();
                assert_eq!((t.unit, t.display_unit), (unit, display_unit), "{}", v.name);
            }
        }
    });
}

#[test]
fn a_float64_type_name_is_no_variable_name() {
    replaced_fails(
        N,
        Sv::integer("Float64[m]", "a count")
            .fixed_parameter()
            .start_int(3),
        "type \"Float64[m]\" has the name of a variable",
    );
}

#[test]
fn enumerations_name_a_type_and_start_at_an_item() {
    replaced_fails(
        MODE_VR,
        Sv::enumeration("mode", "Gear", "")
            .fixed_parameter()
            .start_int(1),
        "mode: type \"Gear\" is not defined",
    );
    replaced_fails(
        MODE_VR,
        Sv::enumeration("mode", "Mode", "")
            .fixed_parameter()
            .start_int(7),
        "mode: start 7 is not an item of Mode",
    );
}

#[test]
fn start_values_lie_within_min_and_max() {
    replaced_fails(
        K,
        Sv::real("k", "").fixed_parameter().start(-1.0).min(0.0),
        "k: start -1 is outside [min, max]",
    );
    let mut k = Sv::real("k", "").fixed_parameter().start(1.0).min(2.0);
    if let crate::Type::Real { max, .. } = &mut k.ty {
        *max = Some(1.0);
    }
    replaced_fails(K, k, "k: min 2 > max 1");
}

#[test]
fn derivatives_name_another_continuous_float64_state() {
    replaced_fails(
        A,
        Sv::real("a", "").calculated().derivative_of("k"),
        "a: derivative of \"k\", which is not another continuous Float64",
    );
    replaced_fails(
        A,
        Sv::real("a", "").calculated().derivative_of("a"),
        "a: derivative of \"a\"",
    );
    replaced_fails(
        A,
        Sv::real("a", "").calculated().derivative_of("nothing"),
        "a: derivative of \"nothing\"",
    );
    replaced_fails(
        A,
        Sv::real("a", "")
            .variability(Variability::Discrete)
            .calculated()
            .derivative_of("v"),
        "a: a state derivative must be continuous",
    );
}

/// The project's rule (rules::calculated_derivative_problems): a state
/// derivative is no exact state, in FMI 3.0 and FMI 2.0 alike, so that
/// fmusim's and the standard's initial unknowns agree.
#[test]
fn a_state_derivative_is_calculated_never_an_exact_state() {
    let exact = Sv::real("der(x)", "")
        .output()
        .exact()
        .start(0.0)
        .derivative_of("x")
        .depends_on(&["v"]);
    let needle = "der(x): a state derivative must have initial approx or calculated";
    replaced_fails(DX, exact, needle);
    let vars = replaced(DX, exact);
    let fmi2 = ModelDescription {
        info: &fixture(),
        variables: &vars,
    };
    let e = fmi2.check().unwrap_err();
    assert!(e.contains(needle), "{e}");
}

#[test]
fn a_state_has_one_derivative_and_is_a_local_or_an_output() {
    replaced_fails(
        Y,
        Sv::real("y", "").output().calculated().derivative_of("v"),
        "v: more than one variable is its derivative",
    );
    replaced_fails(
        Y,
        Sv::real("y", "").output().calculated().derivative_of("u"),
        "u: a continuous state must be a local or an output",
    );
}

#[test]
fn dependencies_name_inputs_and_states() {
    replaced_fails(
        Y,
        Sv::real("y", "").output().calculated().depends_on(&["kt"]),
        "y: dependency \"kt\" is not an input or a continuous state",
    );
    let ind = [Sv::real("margin", "").calculated().depends_on(&["nothing"])];
    indicators_fail(&ind, "margin: dependency \"nothing\"");
}

#[test]
fn event_indicators_are_continuous_float64_locals_or_outputs() {
    let ind = [Sv::integer("margin", "").variability(Variability::Discrete)];
    indicators_fail(
        &ind,
        "margin: an event indicator must be a continuous Float64",
    );
    let ind = [Sv::real("margin", "").variability(Variability::Discrete)];
    indicators_fail(
        &ind,
        "margin: an event indicator must be a continuous Float64",
    );
    let ind = [Sv::real("margin", "").input().start(0.0)];
    indicators_fail(
        &ind,
        "margin: an event indicator must be a local or an output",
    );
    let ind = [Sv::real("margin", "").output().calculated()];
    indicators_fail(
        &ind,
        "margin: an event indicator must not be an initial unknown",
    );
    // An exact output is no initial unknown.
    let ind = [Sv::real("margin", "").output().exact().start(1.0)];
    check(&fixture(), &variables(), &ind).unwrap();
}

// ---- ModelStructure (2.4.8), against the sets the standard defines

fn structure(vars: &[Sv], ind: &[Sv]) -> super::structure::ModelStructure {
    with(&fixture(), vars, ind, |md| md.structure())
}

fn vrs(list: &[super::structure::Unknown]) -> Vec<u32> {
    list.iter().map(|u| u.value_reference).collect()
}

fn deps(list: &[super::structure::Unknown], vr: u32) -> Option<Vec<u32>> {
    list.iter()
        .find(|u| u.value_reference == vr)
        .and_then(|u| u.dependencies.clone())
}

#[test]
fn outputs_derivatives_and_event_indicators_are_listed_by_value_reference() {
    let ms = structure(&variables(), &indicators());
    assert_eq!(vrs(&ms.outputs), [X, V, Y], "every output, only outputs");
    assert_eq!(
        vrs(&ms.continuous_state_derivatives),
        [DX, A],
        "every derivative"
    );
    assert_eq!(
        with(
            &fixture(),
            &variables(),
            &indicators(),
            super::structure::states
        ),
        [X, V],
        "the states, in the order of their derivatives"
    );
    assert_eq!(vrs(&ms.event_indicators), [MARGIN]);
}

#[test]
fn initial_unknowns_are_the_sets_of_the_standard() {
    // Calculated outputs (y), calculated parameters (none here), states and
    // derivatives that are approx or calculated (der(x), a); never an event
    // indicator.
    let ms = structure(&variables(), &indicators());
    assert_eq!(vrs(&ms.initial_unknowns), [DX, A, Y]);
    let mut vars = variables();
    vars[N as usize] = Sv::integer("n", "")
        .causality(Causality::CalculatedParameter)
        .variability(Variability::Fixed);
    vars[X as usize] = Sv::real("x", "").output().depends_on(&["x"]).calculated();
    let ms = structure(&vars, &indicators());
    assert_eq!(vrs(&ms.initial_unknowns), [X, DX, A, Y, N]);
}

#[test]
fn runtime_dependencies_add_the_tunable_parameters() {
    // Knowns at communication points and in event mode: inputs, states,
    // parameters (the fixed ones are frozen there), the independent variable.
    let ms = structure(&variables(), &indicators());
    assert_eq!(deps(&ms.outputs, Y), Some(vec![X, KT]));
    assert_eq!(
        deps(&ms.continuous_state_derivatives, A),
        Some(vec![U, X, KT])
    );
    assert_eq!(deps(&ms.event_indicators, MARGIN), Some(vec![X, KT]));
    // Nothing declared: depends on every known.
    let vars = replaced(Y, Sv::real("y", "").output().calculated());
    assert_eq!(deps(&structure(&vars, &indicators()).outputs, Y), None);
}

#[test]
fn initial_dependencies_are_knowns_of_initialization_mode() {
    // Knowns in Initialization Mode: inputs, initial="exact" variables (the
    // exact states x and v, the parameters), the independent variable.
    let ms = structure(&variables(), &indicators());
    assert_eq!(
        deps(&ms.initial_unknowns, A),
        Some(vec![U, X, K, KT, MODE_VR, N])
    );
    assert_eq!(
        deps(&ms.initial_unknowns, Y),
        Some(vec![X, K, KT, MODE_VR, N])
    );
    // A state that is not exact is no known there: the attribute goes.
    let vars = replaced(
        X,
        Sv::real("x", "")
            .output()
            .initial(crate::Initial::Approx)
            .start(1.0)
            .depends_on(&["x"]),
    );
    let ms = structure(&vars, &indicators());
    assert_eq!(vrs(&ms.initial_unknowns), [X, DX, A, Y]);
    for vr in [X, A, Y] {
        assert_eq!(deps(&ms.initial_unknowns, vr), None, "{vr}");
    }
    assert_eq!(
        deps(&ms.initial_unknowns, DX),
        Some(vec![V, K, KT, MODE_VR, N]),
        "v and the parameters are still exact"
    );
}

// ---- the token

fn token(info: &ModelInfo, vars: &[Sv], ind: &[Sv]) -> String {
    with(info, vars, ind, |md| md.instantiation_token())
}

#[test]
fn the_token_is_a_version_5_uuid_of_the_interface() {
    let t = token(&fixture(), &variables(), &indicators());
    assert_eq!(
        t,
        token(&fixture(), &variables(), &indicators()),
        "deterministic"
    );
    let inner = t
        .strip_prefix('{')
        .and_then(|t| t.strip_suffix('}'))
        .unwrap();
    let u = uuid::Uuid::parse_str(inner).unwrap();
    assert_eq!(u.get_version_num(), 5);
    assert_eq!(inner, u.hyphenated().to_string(), "lower case, hyphenated");
    let bytes = with(&fixture(), &variables(), &indicators(), |md| {
        md.token_bytes()
    });
    assert_eq!(&bytes, u.as_bytes());
}

#[test]
fn the_token_changes_with_the_interface_and_only_with_it() {
    let t = token(&fixture(), &variables(), &indicators());
    let vars = replaced(X, variables()[X as usize].unit("rad"));
    assert_ne!(t, token(&fixture(), &vars, &indicators()), "a unit");
    assert_ne!(
        t,
        token(&fixture(), &variables(), &[]),
        "an event indicator"
    );
    let mut swapped = variables();
    swapped.swap(K as usize, KT as usize);
    assert_ne!(
        t,
        token(&fixture(), &swapped, &indicators()),
        "value references"
    );
    let info = ModelInfo {
        fmi3_co_simulation: Fmi3CoSimulationCapabilities {
            has_event_mode: false,
            ..cs()
        },
        ..fixture()
    };
    assert_ne!(t, token(&info, &variables(), &indicators()), "a capability");
    let (a, b) = with(&fixture(), &variables(), &indicators(), |md| {
        (
            md.to_xml("2026-01-01T00:00:00Z"),
            md.to_xml("2027-06-30T12:00:00Z"),
        )
    });
    assert_eq!(root_attr(&a, "instantiationToken"), Some(t.clone()));
    assert_eq!(root_attr(&b, "instantiationToken"), Some(t), "not the date");
}

#[test]
fn the_token_is_never_the_fmi2_guid() {
    let vars = variables();
    let md = ModelDescription {
        info: &fixture(),
        variables: &vars,
    };
    assert_ne!(md.fmi3(&[]).instantiation_token(), md.guid());
    assert_ne!(md.fmi3(&indicators()).instantiation_token(), md.guid());
}

#[test]
fn fmi2_does_not_see_what_only_fmi3_declares() {
    let vars = variables();
    let fmi2 = |info: &ModelInfo| {
        let md = ModelDescription {
            info,
            variables: &vars,
        };
        (md.to_xml("2026-01-01T00:00:00Z"), md.guid())
    };
    let base = fmi2(&fixture());
    let other = ModelInfo {
        fmi3_model_exchange: None,
        fmi3_co_simulation: Fmi3CoSimulationCapabilities {
            has_event_mode: false,
            provides_adjoint_derivatives: false,
            max_output_derivative_order: 0,
            ..cs()
        },
        ..fixture()
    };
    assert_eq!(base, fmi2(&other));
    for word in [
        "instantiationToken",
        "Float64",
        "margin",
        "hasEventMode",
        "<EventIndicator",
    ] {
        assert!(!base.0.contains(word), "{word} in the FMI 2.0 XML");
    }
    assert!(base.0.contains("numberOfEventIndicators=\"0\""));
}

// ---- the XML, read back

/// One element read back: its depth, name and attributes.
type Element = (usize, String, Vec<(String, String)>);

/// The elements of an XML text in document order.
fn elements(xml: &str) -> Vec<Element> {
    let mut reader = Reader::from_str(xml);
    let mut out = Vec::new();
    let mut depth = 0;
    loop {
        let (e, empty) = match reader.read_event().unwrap() {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                depth -= 1;
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let attrs = e
            .attributes()
            .map(|a| {
                let a = a.unwrap();
                (
                    a.key.as_ref().to_owned(),
                    a.normalized_value(XmlVersion::Implicit1_0)
                        .unwrap()
                        .into_owned(),
                )
            })
            .collect();
        out.push((depth, e.name().as_ref().to_owned(), attrs));
        if !empty {
            depth += 1;
        }
    }
    out
}

fn attr<'a>(attrs: &'a [(String, String)], key: &str) -> Option<&'a str> {
    attrs
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
}

fn root_attr(xml: &str, key: &str) -> Option<String> {
    elements(xml)
        .first()
        .and_then(|(_, _, a)| attr(a, key).map(str::to_owned))
}

fn xml() -> String {
    with(&fixture(), &variables(), &indicators(), |md| {
        md.to_xml("2026-01-01T00:00:00Z")
    })
}

#[test]
fn the_root_is_fmi_3_0() {
    let x = xml();
    let root = &elements(&x)[0];
    assert_eq!(root.1, "fmiModelDescription");
    assert_eq!(attr(&root.2, "fmiVersion"), Some("3.0"));
    assert_eq!(attr(&root.2, "variableNamingConvention"), Some("flat"));
    assert_eq!(
        attr(&root.2, "generationDateAndTime"),
        Some("2026-01-01T00:00:00Z")
    );
    assert_eq!(attr(&root.2, "guid"), None);
    assert_eq!(attr(&root.2, "numberOfEventIndicators"), None);
    let text = with(&fixture(), &variables(), &indicators(), |md| {
        md.interface_text()
    });
    let root = &elements(&text)[0];
    assert_eq!(
        attr(&root.2, "instantiationToken"),
        None,
        "not in the interface text"
    );
    assert_eq!(attr(&root.2, "generationDateAndTime"), None);
}

#[test]
fn the_elements_come_in_the_schema_order() {
    // fmi3ModelDescription.xsd: the children of fmiModelDescription.
    let order = [
        "ModelExchange",
        "CoSimulation",
        "UnitDefinitions",
        "TypeDefinitions",
        "LogCategories",
        "DefaultExperiment",
        "ModelVariables",
        "ModelStructure",
    ];
    let x = xml();
    let children: Vec<String> = elements(&x)
        .into_iter()
        .filter(|(d, _, _)| *d == 1)
        .map(|(_, n, _)| n)
        .collect();
    assert_eq!(children, order);
    let structure: Vec<String> = elements(&x)
        .into_iter()
        .skip_while(|(_, n, _)| n != "ModelStructure")
        .skip(1)
        .map(|(_, n, _)| n)
        .collect();
    let rank = |n: &str| {
        [
            "Output",
            "ContinuousStateDerivative",
            "InitialUnknown",
            "EventIndicator",
        ]
        .iter()
        .position(|x| *x == n)
        .unwrap()
    };
    assert!(
        structure.windows(2).all(|w| rank(&w[0]) <= rank(&w[1])),
        "{structure:?}"
    );
}

#[test]
fn variables_are_written_as_fmi3_types() {
    let x = xml();
    let vars: Vec<_> = elements(&x)
        .into_iter()
        .skip_while(|(_, n, _)| n != "ModelVariables")
        .skip(1)
        .take_while(|(_, n, _)| n != "ModelStructure")
        .collect();
    let by_name = |name: &str| {
        vars.iter()
            .find(|(_, _, a)| attr(a, "name") == Some(name))
            .unwrap()
    };
    assert_eq!(vars.len(), 12);
    for (i, (_, _, a)) in vars.iter().enumerate() {
        assert_eq!(attr(a, "valueReference"), Some(i.to_string().as_str()));
    }
    let time = by_name("time");
    assert_eq!(time.1, "Float64");
    assert_eq!(attr(&time.2, "causality"), Some("independent"));
    assert_eq!(attr(&time.2, "start"), None);
    assert_eq!(by_name("n").1, "Int32");
    let mode = by_name("mode");
    assert_eq!(mode.1, "Enumeration");
    assert_eq!(attr(&mode.2, "declaredType"), Some("Mode"));
    // derivative: the value reference of the state.
    assert_eq!(
        attr(&by_name("der(x)").2, "derivative"),
        Some(X.to_string().as_str())
    );
    assert_eq!(
        attr(&by_name("a").2, "derivative"),
        Some(V.to_string().as_str())
    );
    // Units only through the declared type (fmi-sim 0.7.0 reads no other).
    for (_, n, a) in &vars {
        assert_eq!(attr(a, "unit"), None, "{n} {a:?}");
        assert_eq!(attr(a, "displayUnit"), None, "{n} {a:?}");
    }
    let y_type = attr(&by_name("y").2, "declaredType").unwrap();
    let float_types: Vec<_> = elements(&x)
        .into_iter()
        .filter(|(_, n, _)| n == "Float64Type")
        .collect();
    let y_def = float_types
        .iter()
        .find(|(_, _, a)| attr(a, "name") == Some(y_type))
        .unwrap();
    assert_eq!(attr(&y_def.2, "unit"), Some("rad"));
    assert_eq!(attr(&y_def.2, "displayUnit"), Some("deg"));
    // The enumeration type, its items inside.
    let items: Vec<_> = elements(&x)
        .into_iter()
        .skip_while(|(_, n, _)| n != "EnumerationType")
        .take(3)
        .map(|(_, n, a)| (n, attr(&a, "name").map(str::to_owned)))
        .collect();
    assert_eq!(items[0], ("EnumerationType".into(), Some("Mode".into())));
    assert_eq!(items[1], ("Item".into(), Some("A".into())));
}

#[test]
fn intermediate_update_marks_the_outputs_when_offered() {
    let marked = |info: &ModelInfo| -> Vec<String> {
        let x = with(info, &variables(), &indicators(), |md| {
            md.to_xml("2026-01-01T00:00:00Z")
        });
        elements(&x)
            .into_iter()
            .filter(|(_, _, a)| attr(a, "intermediateUpdate") == Some("true"))
            .map(|(_, _, a)| attr(&a, "name").unwrap().to_owned())
            .collect()
    };
    assert_eq!(marked(&fixture()), ["x", "v", "y"]);
    let info = ModelInfo {
        fmi3_co_simulation: Fmi3CoSimulationCapabilities {
            provides_intermediate_update: false,
            can_return_early_after_intermediate_update: false,
            ..cs()
        },
        ..fixture()
    };
    assert!(marked(&info).is_empty());
}

#[test]
fn model_structure_entries_carry_value_references() {
    let x = xml();
    let entries: Vec<(String, String, Option<String>)> = elements(&x)
        .into_iter()
        .skip_while(|(_, n, _)| n != "ModelStructure")
        .skip(1)
        .map(|(_, n, a)| {
            (
                n,
                attr(&a, "valueReference").unwrap().to_owned(),
                attr(&a, "dependencies").map(str::to_owned),
            )
        })
        .collect();
    let event: Vec<_> = entries.iter().filter(|e| e.0 == "EventIndicator").collect();
    assert_eq!(event.len(), 1);
    assert_eq!(event[0].1, MARGIN.to_string());
    assert_eq!(event[0].2.as_deref(), Some(format!("{X} {KT}").as_str()));
    assert!(entries.iter().all(|e| e.0 != "Unknown"));
}
