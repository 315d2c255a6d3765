//! Writes what the FMI 3.0 `modelDescription.xml` writes its own way; the
//! skeleton, in the element order of `fmi3ModelDescription.xsd`
//! (`ModelExchange`, `CoSimulation`, `UnitDefinitions`, `TypeDefinitions`,
//! `LogCategories`, `DefaultExperiment`, `ModelVariables`,
//! `ModelStructure`), is [`crate::document`]'s.

use quick_xml::events::Event;

use super::description::{Float64Type, Fmi3Description};
use super::structure::{self, Unknown};
use crate::document::{Standard, interface};
use crate::writer::{Xml, b, f, opt, s, variable_attributes, with_dependencies};
use crate::{Causality, Fmi3CoSimulationCapabilities, ModelInfo, ScalarVariable, Type};

/// The flags both FMI 3.0 interface elements have after
/// `needsExecutionTool`; a macro because their capabilities are two types
/// that have these fields in common.
macro_rules! common_flags {
    ($c:expr) => {
        [
            (
                "canBeInstantiatedOnlyOncePerProcess",
                b($c.can_be_instantiated_only_once_per_process),
            ),
            ("canGetAndSetFMUState", b($c.can_get_and_set_fmu_state)),
            ("canSerializeFMUState", b($c.can_serialize_fmu_state)),
            (
                "providesDirectionalDerivatives",
                b($c.provides_directional_derivatives),
            ),
            (
                "providesAdjointDerivatives",
                b($c.provides_adjoint_derivatives),
            ),
            (
                "providesPerElementDependencies",
                b($c.provides_per_element_dependencies),
            ),
        ]
    };
}

impl Standard for Fmi3Description<'_> {
    const FMI_VERSION: &'static str = "3.0";
    const IDENTITY: &'static str = "instantiationToken";
    const ROOT_TAIL: &'static [(&'static str, &'static str)] = &[];
    const ENUMERATION_ELEMENTS: &'static [&'static str] = &["EnumerationType"];

    fn model_exchange(&self, x: &mut Xml) {
        let Some(me) = self.info.fmi3_model_exchange else {
            return;
        };
        let own = [
            (
                "needsCompletedIntegratorStep",
                b(me.needs_completed_integrator_step),
            ),
            (
                "providesEvaluateDiscreteStates",
                b(me.provides_evaluate_discrete_states),
            ),
        ];
        let rest = common_flags!(me).into_iter().chain(own);
        interface(x, "ModelExchange", self.info, me.needs_execution_tool, rest);
    }

    fn co_simulation(&self, x: &mut Xml) {
        let cs = self.info.fmi3_co_simulation;
        let own = [
            (
                "canHandleVariableCommunicationStepSize",
                b(cs.can_handle_variable_communication_step_size),
            ),
            (
                "maxOutputDerivativeOrder",
                cs.max_output_derivative_order.to_string(),
            ),
            (
                "recommendedIntermediateInputSmoothness",
                cs.recommended_intermediate_input_smoothness.to_string(),
            ),
        ];
        let rest = common_flags!(cs)
            .into_iter()
            .chain(own)
            .chain(intermediate_update_and_events(cs));
        interface(x, "CoSimulation", self.info, cs.needs_execution_tool, rest);
    }

    /// One typed element (`Float64`, ...) per variable.
    fn model_variables(&self, x: &mut Xml) {
        // Outputs may be read inside the intermediate-update callback.
        let intermediate = self.info.fmi3_co_simulation.provides_intermediate_update;
        let types = self.float64_types();
        x.start("ModelVariables", &[]);
        for (vr, v) in self.all() {
            let intermediate_update = if intermediate && v.causality == Causality::Output {
                b(true)
            } else {
                String::new()
            };
            let (element, specific) = type_attributes(self, &types, v);
            let attrs: Vec<(&str, String)> = variable_attributes(vr, v)
                .into_iter()
                .chain(specific)
                .chain([("intermediateUpdate", intermediate_update)])
                .collect();
            x.empty(element, &attrs);
        }
        x.end("ModelVariables");
    }

    /// One element per unknown, in the schema's order of their kinds.
    fn model_structure(&self, x: &mut Xml) {
        let ms = structure::derive(self);
        x.start("ModelStructure", &[]);
        unknowns(x, "Output", &ms.outputs);
        unknowns(
            x,
            "ContinuousStateDerivative",
            &ms.continuous_state_derivatives,
        );
        unknowns(x, "InitialUnknown", &ms.initial_unknowns);
        unknowns(x, "EventIndicator", &ms.event_indicators);
        x.end("ModelStructure");
    }

    fn info(&self) -> &ModelInfo {
        self.info
    }

    /// One `<Float64Type>` per (unit, display unit) pair; see the module
    /// documentation of [`super`] for why units live there.
    fn float_types(&self) -> Vec<(&'static str, Vec<(&'static str, String)>)> {
        self.float64_types()
            .into_iter()
            .map(|t| {
                let attrs = vec![
                    ("name", t.name),
                    ("unit", s(t.unit)),
                    ("displayUnit", opt(t.display_unit)),
                ];
                ("Float64Type", attrs)
            })
            .collect()
    }
}

/// The `CoSimulation` flags of intermediate update, early return and Event Mode.
fn intermediate_update_and_events(cs: Fmi3CoSimulationCapabilities) -> [(&'static str, String); 5] {
    [
        (
            "providesIntermediateUpdate",
            b(cs.provides_intermediate_update),
        ),
        (
            "mightReturnEarlyFromDoStep",
            b(cs.might_return_early_from_do_step),
        ),
        (
            "canReturnEarlyAfterIntermediateUpdate",
            b(cs.can_return_early_after_intermediate_update),
        ),
        ("hasEventMode", b(cs.has_event_mode)),
        (
            "providesEvaluateDiscreteStates",
            b(cs.provides_evaluate_discrete_states),
        ),
    ]
}

/// The element name and the type-specific attributes of a variable.
fn type_attributes(
    md: &Fmi3Description,
    types: &[Float64Type],
    v: &ScalarVariable,
) -> (&'static str, Vec<(&'static str, String)>) {
    match v.ty {
        Type::Real {
            start,
            min,
            max,
            derivative,
            ..
        } => (
            "Float64",
            vec![
                // The unit and display unit are the declared type's.
                (
                    "declaredType",
                    opt(Float64Type::declared(types, v).map(|t| t.name.as_str())),
                ),
                ("start", start.map(f).unwrap_or_default()),
                ("min", min.map(f).unwrap_or_default()),
                ("max", max.map(f).unwrap_or_default()),
                (
                    "derivative",
                    opt(derivative.and_then(|d| md.value_reference(d))),
                ),
            ],
        ),
        Type::Integer { start, min, max } => (
            "Int32",
            vec![("start", opt(start)), ("min", opt(min)), ("max", opt(max))],
        ),
        Type::Enumeration {
            declared_type,
            start,
        } => (
            "Enumeration",
            vec![("declaredType", s(declared_type)), ("start", opt(start))],
        ),
    }
}

/// One element called `name` per unknown (FMI 3.0 has no list elements).
fn unknowns(x: &mut Xml, name: &str, list: &[Unknown]) {
    for u in list {
        let e = Xml::element(name, &[("valueReference", u.value_reference.to_string())]);
        x.event(Event::Empty(with_dependencies(e, &u.dependencies)));
    }
}
