//! What the FMI 2.0 and FMI 3.0 documents share: the skeleton of
//! `modelDescription.xml` (both schemas order the common elements alike),
//! the root element's attributes, the interface elements' first attributes,
//! the type definitions, and the name-based identity (the FMI 2.0 `guid`,
//! the FMI 3.0 `instantiationToken`).

use crate::ModelInfo;
use crate::writer::{
    Xml, b, default_experiment, enumeration_items, log_categories, s, unit_definitions,
};

/// A standard's view of a model: what its document writes its own way.
pub(crate) trait Standard {
    /// `fmiVersion`.
    const FMI_VERSION: &'static str;
    /// The root attribute that holds the identity.
    const IDENTITY: &'static str;
    /// The root attributes after `variableNamingConvention`.
    const ROOT_TAIL: &'static [(&'static str, &'static str)];
    /// The elements an enumeration type is written in, outermost first.
    const ENUMERATION_ELEMENTS: &'static [&'static str];
    fn info(&self) -> &ModelInfo;
    /// The type definitions written before the enumerations, each as its
    /// element name and attributes (none by default: FMI 2.0 writes units
    /// on the variables).
    fn float_types(&self) -> Vec<(&'static str, Vec<(&'static str, String)>)> {
        Vec::new()
    }
    /// `ModelExchange`, if the model declares it.
    fn model_exchange(&self, x: &mut Xml);
    fn co_simulation(&self, x: &mut Xml);
    fn model_variables(&self, x: &mut Xml);
    /// `ModelStructure`, derived from the variables.
    fn model_structure(&self, x: &mut Xml);
}

/// The XML text; `date` `None` leaves out `generationDateAndTime`.
pub(crate) fn write<S: Standard>(md: &S, identity: &str, date: Option<&str>) -> String {
    let info = md.info();
    let mut x = Xml::document();
    root_start::<S>(&mut x, info, identity, date);
    md.model_exchange(&mut x);
    md.co_simulation(&mut x);
    unit_definitions(&mut x, info);
    type_definitions(&mut x, info, &md.float_types(), S::ENUMERATION_ELEMENTS);
    log_categories(&mut x, info);
    default_experiment(&mut x, info);
    md.model_variables(&mut x);
    md.model_structure(&mut x);
    x.end("fmiModelDescription");
    x.finish()
}

/// The `fmiModelDescription` start tag with its attributes.
fn root_start<S: Standard>(x: &mut Xml, info: &ModelInfo, identity: &str, date: Option<&str>) {
    let attrs: Vec<(&str, String)> = [
        ("fmiVersion", s(S::FMI_VERSION)),
        ("modelName", s(info.model_name)),
        (S::IDENTITY, s(identity)),
        ("description", s(info.description)),
        ("author", s(info.author)),
        ("version", s(info.version)),
        ("copyright", s(info.copyright)),
        ("license", s(info.license)),
        ("generationTool", s(info.generation_tool)),
        ("generationDateAndTime", s(date.unwrap_or(""))),
        ("variableNamingConvention", s("flat")),
    ]
    .into_iter()
    .chain(S::ROOT_TAIL.iter().map(|&(key, value)| (key, s(value))))
    .collect();
    x.start("fmiModelDescription", &attrs);
}

/// An interface element (`ModelExchange`, `CoSimulation`): the attributes
/// every one starts with, then `rest`.
pub(crate) fn interface(
    x: &mut Xml,
    name: &str,
    info: &ModelInfo,
    needs_execution_tool: bool,
    rest: impl IntoIterator<Item = (&'static str, String)>,
) {
    let attrs: Vec<(&str, String)> = [
        ("modelIdentifier", s(info.model_identifier)),
        ("needsExecutionTool", b(needs_execution_tool)),
    ]
    .into_iter()
    .chain(rest)
    .collect();
    x.empty(name, &attrs);
}

/// `TypeDefinitions`, if there are types: the `float_types` (element and
/// attributes), then each enumeration in `elements` (outermost first, which
/// carries name and description) around its items.
fn type_definitions(
    x: &mut Xml,
    info: &ModelInfo,
    float_types: &[(&str, Vec<(&str, String)>)],
    elements: &[&str],
) {
    if float_types.is_empty() && info.enumeration_types.is_empty() {
        return;
    }
    x.start("TypeDefinitions", &[]);
    for (element, attrs) in float_types {
        x.empty(element, attrs);
    }
    for t in info.enumeration_types {
        for (depth, e) in elements.iter().enumerate() {
            let named = [("name", s(t.name)), ("description", s(t.description))];
            x.start(e, if depth == 0 { &named } else { &[] });
        }
        enumeration_items(x, t);
        elements.iter().rev().for_each(|e| x.end(e));
    }
    x.end("TypeDefinitions");
}

/// The document without identity and date, which the identity is derived from.
pub(crate) fn interface_text<S: Standard>(md: &S) -> String {
    write(md, "", None)
}

/// The identity: a version-5 (SHA-1, name-based) UUID of the interface text
/// in the standard's `namespace`.
pub(crate) fn identity<S: Standard>(md: &S, namespace: &uuid::Uuid) -> uuid::Uuid {
    uuid::Uuid::new_v5(namespace, interface_text(md).as_bytes())
}

/// The identity in the `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` form.
pub(crate) fn identity_text<S: Standard>(md: &S, namespace: &uuid::Uuid) -> String {
    format!("{{{}}}", identity(md, namespace).hyphenated())
}

/// `modelDescription.xml` with its identity and `date`.
pub(crate) fn to_xml<S: Standard>(md: &S, namespace: &uuid::Uuid, date: &str) -> String {
    write(md, &identity_text(md, namespace), Some(date))
}
