//! `documentation/index.html`: the control law and the variables.

use std::fmt::Write;

use fmu_model_description::Type;
use fmu_runtime::{FmuModel, scalar_variables};

use crate::fmu::StateFeedback;

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `documentation/index.html` of StateFeedback.fmu.
pub fn html() -> String {
    let info = StateFeedback::INFO;
    let mut rows = String::new();
    for (vr, v) in scalar_variables::<StateFeedback>().iter().enumerate() {
        let (unit, start) = match v.ty {
            Type::Real { unit, start, .. } => (unit.unwrap_or(""), start.map(|s| s.to_string())),
            _ => ("", None),
        };
        let _ = writeln!(
            rows,
            "<tr><td><code>{}</code></td><td>{vr}</td><td>{:?}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(v.name),
            v.causality,
            start.unwrap_or_default(),
            escape(unit),
            escape(v.description)
        );
    }
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{name}</title></head><body>
<h1>{name}</h1>
<p>{description}.</p>
<p><code>F = Nbar r - (K1 x + K2 v + K3 phi + K4 omega)</code>, limited to |F| &lt;= Fmax when Fmax &gt; 0. The
defaults are the CTMS LQR design for the tutorial's pendulum (Q = diag(5000, 0, 100, 0), R = 1). The output follows
the inputs at every instant (direct feedthrough, no states); it provides directional derivatives, input derivatives
(the inputs as polynomials over a step) and output derivatives of order 1 and 2.</p>
<table><tr><th>name</th><th>value reference</th><th>causality</th><th>start</th><th>unit</th><th>description</th></tr>
{rows}</table>
</body></html>
"#,
        name = escape(info.model_name),
        description = escape(info.description),
    )
}

/// `model.png`: a gain block between the measured state and the force.
pub fn png() -> Vec<u8> {
    use fmu_describe::Canvas;
    let (ink, block) = ([40, 40, 40], [70, 130, 180]);
    let mut c = Canvas::new(200, 120, [255, 255, 255]);
    c.rect(70.0, 30.0, 130.0, 90.0, block);
    for y in [40.0, 52.0, 64.0, 76.0] {
        c.line((15.0, y), (68.0, y), 3.0, ink); // x, v, phi, omega in
    }
    c.line((132.0, 60.0), (185.0, 60.0), 3.0, ink); // F out
    c.line((185.0, 60.0), (177.0, 54.0), 3.0, ink);
    c.line((185.0, 60.0), (177.0, 66.0), 3.0, ink);
    c.png()
}
