//! `modelDescription.xml` read as an importer reads it (with quick-xml):
//! the GUID, the variables with their value references, the enumeration
//! items, the log categories and the ModelStructure. The tests find
//! variables by name here, never through the model's Rust declarations.

use std::collections::HashMap;

use crate::harness::xml;

/// One `ScalarVariable`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    /// The attributes as written (`causality`, `variability`, `initial`, ...).
    pub attributes: HashMap<String, String>,
    /// The type element: `Real`, `Integer`, `Boolean`, `String` or `Enumeration`.
    pub type_name: String,
    /// The type element's attributes (`start`, `declaredType`, `unit`, ...).
    pub type_attributes: HashMap<String, String>,
}

impl ScalarVariable {
    pub fn attribute(&self, name: &str) -> Option<&str> {
        self.attributes.get(name).map(String::as_str)
    }
}

pub use crate::harness::xml::Unknown;

/// What the tests read of a model description.
#[derive(Debug, Clone, Default)]
pub struct ModelDescription {
    pub guid: String,
    /// In document order: variable `i` has ModelStructure index `i + 1`.
    pub variables: Vec<ScalarVariable>,
    /// `(SimpleType name, item name, value)` of every enumeration item.
    pub items: Vec<(String, String, i32)>,
    pub log_categories: Vec<String>,
    /// The ModelStructure lists, their indices resolved to value references.
    pub outputs: Vec<Unknown>,
    pub derivatives: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
}

impl ModelDescription {
    /// Parses `xml`; panics where it is not a model description.
    pub fn parse(xml: &str) -> Self {
        let mut md = ModelDescription::default();
        let mut simple_type = String::new();
        xml::for_each_element(xml, |parent, name, mut attrs| match (parent, name) {
            (None, "fmiModelDescription") => {
                md.guid = attrs.remove("guid").expect("a guid attribute");
            }
            (Some("ModelVariables"), "ScalarVariable") => {
                let (name, value_reference) = xml::name_and_value_reference(&mut attrs);
                md.variables.push(ScalarVariable {
                    name,
                    value_reference,
                    attributes: attrs,
                    type_name: String::new(),
                    type_attributes: HashMap::new(),
                });
            }
            (Some("ScalarVariable"), _) => {
                let v = md.variables.last_mut().expect("inside a ScalarVariable");
                v.type_name = name.to_owned();
                v.type_attributes = attrs;
            }
            (Some("TypeDefinitions"), "SimpleType") => {
                simple_type = attrs.remove("name").expect("a SimpleType name");
            }
            (Some("Enumeration"), "Item") => {
                let (item, value) = xml::item(&mut attrs);
                md.items.push((simple_type.clone(), item, value));
            }
            (Some("LogCategories"), "Category") => {
                md.log_categories
                    .push(attrs.remove("name").expect("a Category name"));
            }
            (Some(list @ ("Outputs" | "Derivatives" | "InitialUnknowns")), "Unknown") => {
                // The index is the 1-based position in ModelVariables,
                // which precedes the ModelStructure.
                let variables = &md.variables;
                let unknown = Unknown::take(&mut attrs, "index", |index: usize| {
                    variables
                        .get(index.wrapping_sub(1))
                        .unwrap_or_else(|| panic!("no ScalarVariable of index {index}"))
                        .value_reference
                });
                match list {
                    "Outputs" => md.outputs.push(unknown),
                    "Derivatives" => md.derivatives.push(unknown),
                    _ => md.initial_unknowns.push(unknown),
                }
            }
            _ => {}
        });
        assert!(!md.guid.is_empty(), "no fmiModelDescription element");
        md
    }

    /// The variable called `name`; panics if there is none.
    pub fn variable(&self, name: &str) -> &ScalarVariable {
        xml::named(&self.variables, name, |v| &v.name)
    }

    /// The variable with value reference `vr`; panics if there is none.
    pub fn by_vr(&self, vr: u32) -> &ScalarVariable {
        xml::by_vr(&self.variables, vr, |v| v.value_reference)
    }

    /// The value of the item `item` of the enumeration type of `variable`.
    pub fn item_value(&self, variable: &str, item: &str) -> i32 {
        let declared = self
            .variable(variable)
            .type_attributes
            .get("declaredType")
            .unwrap_or_else(|| panic!("{variable} has no declaredType"));
        xml::item_value(&self.items, declared, item)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="T" guid="{1234}">
  <TypeDefinitions>
    <SimpleType name="Kind"><Enumeration><Item name="A" value="1"/><Item name="B" value="7"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <LogCategories><Category name="logEvents"/><Category name="log&amp;more"/></LogCategories>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent"><Real/></ScalarVariable>
    <ScalarVariable name="x" valueReference="5" causality="output" description="a &lt;b&gt;"><Real start="1.5"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="3" causality="parameter"><Enumeration declaredType="Kind" start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies="1 3"/></Outputs>
    <InitialUnknowns><Unknown index="2"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn reads_what_an_importer_reads() {
        let md = ModelDescription::parse(XML);
        assert_eq!(md.guid, "{1234}");
        let names: Vec<_> = md.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, ["time", "x", "k"]);
        let x = md.variable("x");
        assert_eq!(x.value_reference, 5);
        assert_eq!(x.attribute("causality"), Some("output"));
        assert_eq!(x.attribute("description"), Some("a <b>"));
        assert_eq!(
            (x.type_name.as_str(), x.type_attributes["start"].as_str()),
            ("Real", "1.5")
        );
        assert_eq!(md.item_value("k", "B"), 7);
        assert_eq!(md.log_categories, ["logEvents", "log&more"]);
        // Indices 2, 1 and 3 are the variables of value references 5, 0 and 3.
        let output = Unknown {
            value_reference: 5,
            dependencies: Some(vec![0, 3]),
        };
        assert_eq!(md.outputs, [output]);
        assert_eq!(md.by_vr(5).name, "x");
        assert!(md.derivatives.is_empty());
        assert_eq!(md.initial_unknowns[0].dependencies, None);
    }
}
