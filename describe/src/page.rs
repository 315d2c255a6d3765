//! `documentation/index.html` from a model's declarations: the page every
//! FMU gets unless it writes its own ([`default_page`]), and its pieces for
//! a model that writes its own ([`head`], [`variables`], [`escape`]).

use std::fmt::Write;

use fmu_model_description::Type;
use fmu_runtime::{FmuModel, scalar_variables};

/// `s` with the characters HTML gives a meaning escaped, for text and
/// attribute values.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page of model `M`: its name, description, `about` (HTML, may be
/// empty), the interfaces it offers and its variables.
pub fn default_page<M: FmuModel>(about: &str) -> String {
    let info = M::INFO;
    let interfaces = match (info.model_exchange, info.fmi3_model_exchange) {
        (Some(_), Some(_)) => "Co-Simulation and Model Exchange, in FMI 2.0 and FMI 3.0",
        (Some(_), None) => "Co-Simulation in FMI 2.0 and 3.0, Model Exchange in FMI 2.0",
        (None, Some(_)) => "Co-Simulation in FMI 2.0 and 3.0, Model Exchange in FMI 3.0",
        (None, None) => "Co-Simulation, in FMI 2.0 and FMI 3.0",
    };
    let de = info.default_experiment;
    format!(
        "{head}{about}\n<p>Interfaces: {interfaces}, from one binary. Default experiment: {start} s to \
         {stop} s, tolerance {tol:e}, communication step {step} s.</p>\n{variables}",
        head = head(info.model_name, info.description),
        start = de.start_time,
        stop = de.stop_time,
        tol = de.tolerance,
        step = de.step_size,
        variables = variables::<M>(),
    )
}

/// The document's head, title and one-line description.
pub fn head(name: &str, description: &str) -> String {
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{name}</title>
<style>body{{font-family:sans-serif;max-width:900px;margin:2em auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px;font-size:13px}}</style>
</head><body>
<h1>{name}</h1>
<p>{description}.</p>
"#,
        name = escape(name),
        description = escape(description),
    )
}

/// The table of `M`'s variables by value reference, and the end of the
/// document.
pub fn variables<M: FmuModel>() -> String {
    let mut rows = String::new();
    for (vr, v) in scalar_variables::<M>().iter().enumerate() {
        let (unit, start) = match v.ty {
            Type::Real { unit, start, .. } => (unit.unwrap_or(""), start.map(|s| s.to_string())),
            Type::Integer { start, .. } | Type::Enumeration { start, .. } => {
                ("", start.map(|s| s.to_string()))
            }
        };
        let _ = writeln!(
            rows,
            "<tr><td><code>{}</code></td><td>{vr}</td><td>{:?}</td><td>{:?}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(v.name),
            v.causality,
            v.variability,
            start.unwrap_or_default(),
            escape(unit),
            escape(v.description)
        );
    }
    format!(
        r#"<h2>Variables</h2>
<table><tr><th>name</th><th>value reference</th><th>causality</th><th>variability</th><th>start</th><th>unit</th><th>description</th></tr>
{rows}</table>
</body></html>
"#
    )
}
