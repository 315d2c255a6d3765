//! Writes what FMI 2.0's `modelDescription.xml` writes its own way; the
//! skeleton is [`crate::document`]'s, the pieces both versions write alike
//! are [`crate::writer`]'s.

use quick_xml::events::Event;

use super::structure::{self, Unknown};
use crate::document::{Standard, interface};
use crate::writer::{Xml, b, f, opt, s, variable_attributes, with_dependencies};
use crate::{ModelDescription, ModelInfo, Type};

/// The flags both FMI 2.0 interface elements end with; a macro because
/// their capabilities are two types that have these fields in common.
macro_rules! common_flags {
    ($c:expr) => {
        [
            (
                "canBeInstantiatedOnlyOncePerProcess",
                b($c.can_be_instantiated_only_once_per_process),
            ),
            (
                "canNotUseMemoryManagementFunctions",
                b($c.can_not_use_memory_management_functions),
            ),
            ("canGetAndSetFMUstate", b($c.can_get_and_set_fmu_state)),
            ("canSerializeFMUstate", b($c.can_serialize_fmu_state)),
            (
                "providesDirectionalDerivative",
                b($c.provides_directional_derivative),
            ),
        ]
    };
}

impl Standard for ModelDescription<'_> {
    const FMI_VERSION: &'static str = "2.0";
    const IDENTITY: &'static str = "guid";
    const ROOT_TAIL: &'static [(&'static str, &'static str)] = &[("numberOfEventIndicators", "0")];
    const ENUMERATION_ELEMENTS: &'static [&'static str] = &["SimpleType", "Enumeration"];

    fn model_exchange(&self, x: &mut Xml) {
        let Some(me) = self.info.model_exchange else {
            return;
        };
        let own = [(
            "completedIntegratorStepNotNeeded",
            b(me.completed_integrator_step_not_needed),
        )];
        let rest = own.into_iter().chain(common_flags!(me));
        interface(x, "ModelExchange", self.info, me.needs_execution_tool, rest);
    }

    fn co_simulation(&self, x: &mut Xml) {
        let cs = self.info.co_simulation;
        let own = [
            (
                "canHandleVariableCommunicationStepSize",
                b(cs.can_handle_variable_communication_step_size),
            ),
            ("canInterpolateInputs", b(cs.can_interpolate_inputs)),
            (
                "maxOutputDerivativeOrder",
                cs.max_output_derivative_order.to_string(),
            ),
            ("canRunAsynchronuously", b(cs.can_run_asynchronuously)),
        ];
        let rest = own.into_iter().chain(common_flags!(cs));
        interface(x, "CoSimulation", self.info, cs.needs_execution_tool, rest);
    }

    /// One `ScalarVariable` per declaration, in value-reference order.
    fn model_variables(&self, x: &mut Xml) {
        x.start("ModelVariables", &[]);
        for (vr, v) in self.variables.iter().enumerate() {
            x.start("ScalarVariable", &variable_attributes(vr, v));
            type_element(x, self, v.ty);
            x.end("ScalarVariable");
        }
        x.end("ModelVariables");
    }

    /// `Outputs`, `Derivatives` and `InitialUnknowns`, each if not empty.
    fn model_structure(&self, x: &mut Xml) {
        let ms = structure::derive(self);
        x.start("ModelStructure", &[]);
        unknowns(x, "Outputs", &ms.outputs);
        unknowns(x, "Derivatives", &ms.derivatives);
        unknowns(x, "InitialUnknowns", &ms.initial_unknowns);
        x.end("ModelStructure");
    }

    fn info(&self) -> &ModelInfo {
        self.info
    }
}

/// The `Real`, `Integer` or `Enumeration` element inside a `ScalarVariable`.
fn type_element(x: &mut Xml, md: &ModelDescription, ty: Type) {
    match ty {
        Type::Real {
            start,
            unit,
            display_unit,
            min,
            max,
            derivative,
        } => x.empty(
            "Real",
            &[
                ("unit", opt(unit)),
                ("displayUnit", opt(display_unit)),
                ("min", min.map(f).unwrap_or_default()),
                ("max", max.map(f).unwrap_or_default()),
                ("start", start.map(f).unwrap_or_default()),
                (
                    "derivative",
                    opt(derivative.and_then(|d| structure::index_of(md, d))),
                ),
            ],
        ),
        Type::Integer { start, min, max } => x.empty(
            "Integer",
            &[("min", opt(min)), ("max", opt(max)), ("start", opt(start))],
        ),
        Type::Enumeration {
            declared_type,
            start,
        } => x.empty(
            "Enumeration",
            &[("declaredType", s(declared_type)), ("start", opt(start))],
        ),
    }
}

/// One `ModelStructure` list (`Outputs`, ...), left out when empty.
fn unknowns(x: &mut Xml, name: &str, list: &[Unknown]) {
    if list.is_empty() {
        return;
    }
    x.start(name, &[]);
    for u in list {
        let e = Xml::element("Unknown", &[("index", u.index.to_string())]);
        x.event(Event::Empty(with_dependencies(e, &u.dependencies)));
    }
    x.end(name);
}
