//! `documentation/index.html`: what the FMU models, its variables, its
//! solver options, and a plot of the tutorial's open-loop response,
//! simulated here with the FMU's own model and integrator.

use fmu_describe::page;
use fmu_model_description::{Causality, DefaultExperiment, Type};
use fmu_runtime::solver::{DormandPrince45, Ode, Solver};
use fmu_runtime::{FmuModel, scalar_variables};
use plotters::prelude::*;

use inverted_pendulum::fmu::InvertedPendulum;
use inverted_pendulum::pendulum::{self, Parameters, State};

/// The tutorial's experiment: 1000 N for 1 ms, 10 s, from upright at rest;
/// samples `(t, x, theta)` every 10 ms.
fn open_loop() -> Vec<(f64, f64, f64)> {
    let p = Parameters::default();
    let mut solver = Solver::DormandPrince45(DormandPrince45::new(1e-9, 1e-9));
    let (mut t, mut y) = (0.0, State::new(0.0, 0.0, std::f64::consts::PI, 0.0));
    let mut out = vec![(t, y[0], y[2])];
    let pulse = |t: f64| if t < 1e-3 { 1000.0 } else { 0.0 };
    let mut t_next = 1e-3;
    while t < 10.0 {
        let force = pulse(t);
        let mut f = Ode(|_t: f64, y: &State| pendulum::derivatives(&p, y, force));
        if solver.advance(&mut f, &mut t, &mut y, t_next).is_err() {
            break;
        }
        solver.invalidate();
        out.push((t, y[0], y[2]));
        t_next = ((t / 0.01).round() + 1.0) * 0.01;
    }
    out
}

/// Samples `(t, value)` of a signal.
type Trace = Vec<(f64, f64)>;

/// One curve of a chart: label, colour, `(t, value)` points.
type Series<'a> = (&'a str, RGBColor, &'a [(f64, f64)]);

/// The curves' colours.
const BLUE: RGBColor = RGBColor(0x1f, 0x77, 0xb4);
const RED: RGBColor = RGBColor(0xd6, 0x27, 0x28);

/// An SVG line chart of signals over time (plotters), the first curve
/// solid, the others dashed.
fn svg_plot(title: &str, unit: &str, series: &[Series]) -> String {
    let all = || series.iter().flat_map(|s| s.2.iter());
    let t_max = all().map(|p| p.0).fold(0.0, f64::max).max(1e-12);
    let (lo, hi) = all().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
        (lo.min(p.1), hi.max(p.1))
    });
    let mut svg = String::new();
    let drawn = (|| {
        let root = SVGBackend::with_string(&mut svg, (640, 240)).into_drawing_area();
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 14))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_max, lo..hi.max(lo + 1e-12))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("t (s)")
            .y_desc(unit)
            .draw()?;
        for (k, &(label, colour, points)) in series.iter().enumerate() {
            let style = colour.stroke_width(2);
            let points = points.iter().copied();
            if k == 0 {
                chart.draw_series(LineSeries::new(points, style))?
            } else {
                chart.draw_series(DashedLineSeries::new(points, 6, 3, style))?
            }
            .label(label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], style));
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE)
            .draw()?;
        root.present()
    })();
    // Drawing into a String fails only on a plotters bug.
    drawn.expect("an SVG chart drawn into memory");
    svg
}

/// The tutorial's comparison: the deviation phi after a small impulse
/// (`J` N s, as a 1 ms pulse), nonlinear beside the linear model
/// `x' = A x` from `x(0) = B J` (A, B: the exact Jacobian at upright).
fn impulse_response(j: f64, duration: f64) -> (Trace, Trace) {
    let p = Parameters::default();
    let upright = State::new(0.0, 0.0, std::f64::consts::PI, 0.0);
    let (a, b) = pendulum::jacobian(&p, &upright, 0.0);
    let h = 1e-3;
    let n = (duration / h).round() as usize;
    let mut linear = vec![(0.0, 0.0)];
    let mut z = b * j;
    for k in 1..=n {
        let f = |z: &State| a * z;
        let (k1, k2) = (f(&z), f(&(z + f(&z) * (h / 2.0))));
        let k3 = f(&(z + k2 * (h / 2.0)));
        let k4 = f(&(z + k3 * h));
        z += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        linear.push((k as f64 * h, z[2]));
    }
    let mut nonlinear = vec![(0.0, 0.0)];
    let mut solver = Solver::DormandPrince45(DormandPrince45::new(1e-10, 1e-10));
    let (mut t, mut y) = (0.0, upright);
    for k in 1..=n {
        let force = if k == 1 { j / h } else { 0.0 };
        let mut f = Ode(|_t: f64, y: &State| pendulum::derivatives(&p, y, force));
        if solver
            .advance(&mut f, &mut t, &mut y, k as f64 * h)
            .is_err()
        {
            break;
        }
        solver.invalidate();
        nonlinear.push((t, pendulum::phi(y[2])));
    }
    (nonlinear, linear)
}

/// `documentation/index.html` of InvertedPendulum.fmu.
pub fn html() -> String {
    let info = InvertedPendulum::INFO;
    [
        page::head(info.model_name, info.description),
        model_section(),
        INTERFACES_SECTION.to_owned(),
        solver_section(&info.default_experiment),
        response_sections(),
        page::variables::<InvertedPendulum>(),
    ]
    .concat()
}

/// What the model is: the cart, the pendulum and their equations.
fn model_section() -> String {
    let inputs = scalar_variables::<InvertedPendulum>()
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .count();
    format!(
        r#"<p>A cart of mass <i>M</i> moves on a horizontal track with viscous friction <i>b</i>, pushed by the force <i>F</i>
({inputs} input). A pendulum of mass <i>m</i>, inertia <i>I</i> about its centre of mass and pin-to-centre length <i>l</i>
swings on it. The angle <i>theta</i> is measured from the downward vertical (<i>theta</i> = pi is upright) and is not
wrapped; <i>phi</i> = <i>theta</i> - pi wrapped to [-pi, pi) is the deviation from upright. The equations are Newton's
laws for cart and pendulum with the interaction forces <i>N</i>, <i>P</i>; their algebraic loop is solved exactly as the
2x2 mass-matrix system at every evaluation.</p>
"#
    )
}

/// Co-Simulation and Model Exchange in one binary.
const INTERFACES_SECTION: &str = r#"<h2>Interfaces</h2>
<p>One binary offers both interfaces of FMI 2.0 and of FMI 3.0: <b>Co-Simulation</b>, where the FMU integrates itself
(below), and <b>Model Exchange</b>, where the importer's solver integrates the four continuous states x, v, theta, omega
(in that order; their derivatives are v, a, omega, alpha). Both provide directional derivatives
(<code>fmi2GetDirectionalDerivative</code>, <code>fmi3GetDirectionalDerivative</code>) from the exact Jacobian of the
mass-matrix form: unknowns are the outputs and the state derivatives, knowns the input F and the states. At the upright
equilibrium it is the tutorial's linear model.</p>
"#;

/// The Co-Simulation solvers (the items of the enumeration `Solver`, as
/// declared), failure handling and the default experiment.
fn solver_section(de: &DefaultExperiment) -> String {
    let default = InvertedPendulum::VARIABLES
        .iter()
        .find_map(|v| match v.meta.ty {
            Type::Enumeration { start, .. } if v.meta.name == "solver" => start,
            _ => None,
        });
    let items: String = InvertedPendulum::INFO
        .enumeration_types
        .iter()
        .filter(|t| t.name == "Solver")
        .flat_map(|t| t.items)
        .map(|i| {
            let default = if Some(i.value) == default {
                ", the default"
            } else {
                ""
            };
            format!(
                "<li><code>solver = {}</code> ({}{default}): {}.</li>\n",
                i.value, i.name, i.description
            )
        })
        .collect();
    format!(
        r#"<h2>Solver (Co-Simulation)</h2>
<p>The FMU integrates itself between communication points, to the tolerance of the experiment (default {tol:e}); an
error-controlled method's step size carries over from one communication step to the next.</p>
<ul>
{items}</ul>
<p>A step whose integration fails (a non-finite state, a step-size underflow) returns <code>fmi2Discard</code>
(<code>fmi3Discard</code>), keeps the last good state and reports its time (<code>fmi2GetRealStatus</code> with
<code>fmi2LastSuccessfulTime</code>; <code>fmi3DoStep</code>'s <code>lastSuccessfulTime</code>). FMU states can be saved,
restored and serialized. Default experiment: {start} s to {stop} s, communication step {step} s.</p>
"#,
        tol = de.tolerance,
        start = de.start_time,
        stop = de.stop_time,
        step = de.step_size,
    )
}

/// The open-loop and the linearised impulse response, each with its plots.
fn response_sections() -> String {
    let traj = open_loop();
    let x: Vec<_> = traj.iter().map(|p| (p.0, p.1)).collect();
    let theta: Vec<_> = traj.iter().map(|p| (p.0, p.2)).collect();
    let (nl, lin) = impulse_response(1e-3, 0.5);
    format!(
        r#"<h2>Open-loop response (the tutorial's experiment)</h2>
<p>1000 N for the first 1 ms (an impulse of 1 N s), starting upright at rest:</p>
{plot_x}
{plot_theta}
<h2>Linearised impulse response</h2>
<p>The tutorial's last step: the linear model about the upright position (the exact Jacobian, as
<code>fmi2GetDirectionalDerivative</code> gives it: poles 0, -0.1428, -5.6041, 5.5651) against the nonlinear model
for a small impulse.</p>
{plot_impulse}
"#,
        plot_x = svg_plot("cart position x", "m", &[("x", BLUE, &x)]),
        plot_theta = svg_plot(
            "pendulum angle theta (from the downward vertical)",
            "rad",
            &[("theta", BLUE, &theta)]
        ),
        plot_impulse = svg_plot(
            "phi after a 0.001 N s impulse, about upright",
            "rad",
            &[
                ("nonlinear (the FMU's equations)", BLUE, &nl),
                ("linear model (A, B at upright)", RED, &lin)
            ]
        ),
    )
}

/// `model.png`: the cart on its track and the pendulum, 20 degrees off
/// upright, with the force arrow.
pub fn png() -> Vec<u8> {
    use fmu_describe::Canvas;
    let (ink, cart, rod, force) = ([40, 40, 40], [70, 130, 180], [200, 90, 40], [30, 150, 60]);
    let mut c = Canvas::new(200, 160, [255, 255, 255]);
    c.rect(10.0, 132.0, 190.0, 135.0, ink); // track
    c.rect(65.0, 100.0, 135.0, 122.0, cart); // cart
    c.disc(80.0, 124.0, 8.0, ink);
    c.disc(120.0, 124.0, 8.0, ink);
    let pivot = (100.0, 100.0);
    let a = 20f64.to_radians();
    let tip = (pivot.0 + 75.0 * a.sin(), pivot.1 - 75.0 * a.cos());
    c.line(pivot, tip, 5.0, rod);
    c.disc(tip.0, tip.1, 9.0, rod);
    c.disc(pivot.0, pivot.1, 4.0, ink);
    c.line((20.0, 111.0), (58.0, 111.0), 3.0, force); // F
    c.line((58.0, 111.0), (50.0, 105.0), 3.0, force);
    c.line((58.0, 111.0), (50.0, 117.0), 3.0, force);
    c.png()
}
