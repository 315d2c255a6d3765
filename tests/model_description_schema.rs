//! A second opinion on the pendulum's `modelDescription.xml` of both
//! versions: rust-fmi's `fmi-schema`, a parser written from the standards'
//! schemas independently of this workspace, reads every variable with the
//! name, value reference and causality of the declarations, and the
//! ModelStructure lists the declared outputs, state derivatives and (FMI
//! 3.0) the bound's event indicator.
//!
//! fmi-schema 0.8 does not read FMI 3.0 `<Enumeration>` variables (its
//! `ModelVariables` has no such child and skips them), so the FMI 3.0
//! comparison leaves out the enumeration `solver`; this gap is also why it
//! does not replace the tests' own reader (test-support), which the tests
//! use to find that variable and its items.

use fmi_schema::fmi2::Fmi2ModelDescription;
use fmi_schema::fmi3::Fmi3ModelDescription;
use fmu_model_description::{Causality, Type};
use fmu_runtime::{FmuModel, scalar_variables, with_fmi3_model_description};
use inverted_pendulum::fmu::InvertedPendulum as M;

const DATE: &str = "2026-01-01T00:00:00Z";

/// `(name, value reference, causality)` of each declared variable; FMI 3.0
/// appends the event indicator and, as fmi-schema reads it, has no
/// enumerations.
fn declared(fmi3: bool) -> Vec<(String, u32, String)> {
    let mut vars = scalar_variables::<M>();
    if fmi3 {
        vars.extend(M::BOUND_INDICATOR);
    }
    vars.iter()
        .enumerate()
        .filter(|(_, v)| !(fmi3 && matches!(v.ty, Type::Enumeration { .. })))
        .map(|(vr, v)| (v.name.to_owned(), vr as u32, format!("{:?}", v.causality)))
        .collect()
}

fn declared_outputs() -> usize {
    scalar_variables::<M>()
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .count()
}

#[test]
fn fmi_schema_reads_the_fmi2_description_as_declared() {
    let xml = M::model_description_xml(DATE);
    let md: Fmi2ModelDescription = xml.parse().expect("fmi-schema reads the FMI 2.0 XML");
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, M::INFO.model_name);
    let read: Vec<_> = md
        .model_variables
        .variables
        .iter()
        .map(|v| {
            (
                v.name.clone(),
                v.value_reference,
                format!("{:?}", v.causality),
            )
        })
        .collect();
    assert_eq!(read, declared(false));
    assert_eq!(md.num_states(), 4);
    assert_eq!(
        md.model_structure.outputs.unknowns.len(),
        declared_outputs()
    );
}

#[test]
fn fmi_schema_reads_the_fmi3_description_as_declared() {
    let xml = with_fmi3_model_description::<M, _>(|md| md.to_xml(DATE));
    let md: Fmi3ModelDescription =
        fmi_schema::deserialize(&xml).expect("fmi-schema reads the FMI 3.0 XML");
    assert_eq!(md.fmi_version, "3.0");
    let read: Vec<_> = md
        .model_variables
        .iter_abstract()
        .map(|v| {
            (
                v.name().to_owned(),
                v.value_reference(),
                format!("{:?}", v.causality()),
            )
        })
        .collect();
    assert_eq!(read, declared(true));
    let ms = &md.model_structure;
    assert_eq!(ms.continuous_state_derivatives().count(), 4);
    assert_eq!(ms.outputs().count(), declared_outputs());
    let indicators: Vec<u32> = ms.event_indicators().map(|u| u.value_reference).collect();
    assert_eq!(indicators, [M::VARIABLES.len() as u32 + 1]);
}
