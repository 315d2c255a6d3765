//! The XML writer both FMI versions share: the element and attribute
//! helpers, the attribute texts of the shared declarations, and the pieces
//! both `modelDescription.xml`s write alike (units, log categories, the
//! default experiment, enumeration items, a variable's first attributes,
//! dependencies). The skeleton is [`crate::document`]'s; what each version
//! writes its own way is in [`crate::fmi2`] and [`crate::fmi3`].

use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};

use crate::{
    BaseUnit, Causality, EnumerationType, Initial, ModelInfo, ScalarVariable, Variability,
};

/// An element's attributes, written in this order; empty values are left out.
pub(crate) type Attrs<'a> = &'a [(&'a str, String)];

pub(crate) struct Xml(pub(crate) Writer<Vec<u8>>);

impl Xml {
    /// An empty document with its XML declaration, indented by two spaces.
    pub(crate) fn document() -> Self {
        let mut x = Xml(Writer::new_with_indent(Vec::new(), b' ', 2));
        x.event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
        x
    }
    /// The document's text, ending in a newline.
    pub(crate) fn finish(self) -> String {
        let mut text = String::from_utf8(self.0.into_inner()).unwrap_or_default();
        text.push('\n');
        text
    }
    pub(crate) fn event(&mut self, event: Event) {
        // Writing into a Vec<u8> cannot fail.
        let _ = self.0.write_event(event);
    }
    pub(crate) fn element(name: &str, attrs: Attrs) -> BytesStart<'static> {
        let mut e = BytesStart::new(name.to_owned());
        for (key, value) in attrs.iter().filter(|(_, v)| !v.is_empty()) {
            e.push_attribute((*key, value.as_str()));
        }
        e
    }
    pub(crate) fn start(&mut self, name: &str, attrs: Attrs) {
        self.event(Event::Start(Self::element(name, attrs)));
    }
    pub(crate) fn empty(&mut self, name: &str, attrs: Attrs) {
        self.event(Event::Empty(Self::element(name, attrs)));
    }
    pub(crate) fn end(&mut self, name: &str) {
        self.event(Event::End(BytesEnd::new(name)));
    }
}

pub(crate) fn b(v: bool) -> String {
    if v { "true" } else { "false" }.to_owned()
}

pub(crate) fn s(v: &str) -> String {
    v.to_owned()
}

/// Shortest text that reads back as the same f64.
pub(crate) fn f(v: f64) -> String {
    format!("{v:?}")
}

pub(crate) fn opt<T: ToString>(v: Option<T>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

pub(crate) fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

pub(crate) fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

pub(crate) fn initial(i: Initial) -> &'static str {
    match i {
        Initial::Exact => "exact",
        Initial::Approx => "approx",
        Initial::Calculated => "calculated",
    }
}

/// An enumeration's `Item`s (the same in FMI 2.0 and 3.0).
pub(crate) fn enumeration_items(x: &mut Xml, t: &EnumerationType) {
    for item in t.items {
        x.empty(
            "Item",
            &[
                ("name", s(item.name)),
                ("value", item.value.to_string()),
                ("description", s(item.description)),
            ],
        );
    }
}

/// The attributes every variable starts with (the same in FMI 2.0 and 3.0).
pub(crate) fn variable_attributes(
    vr: impl ToString,
    v: &ScalarVariable,
) -> [(&'static str, String); 6] {
    [
        ("name", s(v.name)),
        ("valueReference", vr.to_string()),
        ("description", s(v.description)),
        ("causality", s(causality(v.causality))),
        ("variability", s(variability(v.variability))),
        ("initial", s(v.initial.map(initial).unwrap_or(""))),
    ]
}

/// Adds `dependencies` when known (both FMI versions write it alike).
pub(crate) fn with_dependencies<T: ToString>(
    mut e: BytesStart<'static>,
    dependencies: &Option<Vec<T>>,
) -> BytesStart<'static> {
    if let Some(d) = dependencies {
        let text: Vec<String> = d.iter().map(|i| i.to_string()).collect();
        // An empty list is meaningful ("depends on no known").
        e.push_attribute(("dependencies", text.join(" ").as_str()));
    }
    e
}

/// `UnitDefinitions`, if there are units (the same in FMI 2.0 and 3.0).
pub(crate) fn unit_definitions(x: &mut Xml, info: &ModelInfo) {
    if info.units.is_empty() {
        return;
    }
    x.start("UnitDefinitions", &[]);
    for unit in info.units {
        x.start("Unit", &[("name", s(unit.name))]);
        base_unit(x, &unit.base);
        for du in unit.display_units {
            x.empty(
                "DisplayUnit",
                &[
                    ("name", s(du.name)),
                    ("factor", f(du.factor)),
                    ("offset", unless(du.offset, 0.0)),
                ],
            );
        }
        x.end("Unit");
    }
    x.end("UnitDefinitions");
}

/// The `BaseUnit` attributes of the SI exponents, in the schema's order.
const SI_EXPONENTS: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];

/// `BaseUnit`: the SI exponents, factor and offset that differ from the defaults.
fn base_unit(x: &mut Xml, u: &BaseUnit) {
    let exponents = [u.kg, u.m, u.s, u.a, u.k, u.mol, u.cd, u.rad];
    let exp = |e: i32| if e == 0 { String::new() } else { e.to_string() };
    let attrs: Vec<(&str, String)> = SI_EXPONENTS
        .into_iter()
        .zip(exponents.map(exp))
        .chain([
            ("factor", unless(u.factor, 1.0)),
            ("offset", unless(u.offset, 0.0)),
        ])
        .collect();
    x.empty("BaseUnit", &attrs);
}

/// `v`'s text, empty (left out) when it is the schema's default.
fn unless(v: f64, default: f64) -> String {
    if v == default { String::new() } else { f(v) }
}

/// `LogCategories`, if there are any (the same in FMI 2.0 and 3.0).
pub(crate) fn log_categories(x: &mut Xml, info: &ModelInfo) {
    if !info.log_categories.is_empty() {
        x.start("LogCategories", &[]);
        for c in info.log_categories {
            x.empty(
                "Category",
                &[("name", s(c.name)), ("description", s(c.description))],
            );
        }
        x.end("LogCategories");
    }
}

/// `DefaultExperiment` (the same in FMI 2.0 and 3.0).
pub(crate) fn default_experiment(x: &mut Xml, info: &ModelInfo) {
    let de = info.default_experiment;
    x.empty(
        "DefaultExperiment",
        &[
            ("startTime", f(de.start_time)),
            ("stopTime", f(de.stop_time)),
            ("tolerance", f(de.tolerance)),
            ("stepSize", f(de.step_size)),
        ],
    );
}
