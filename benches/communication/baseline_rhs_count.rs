//! Copied into the baseline commit's tree and built there by the
//! `communication` benchmark (it is written against that commit's API, not
//! compiled here): the baseline FMU's fmi2DoStep, reproduced outside the
//! FMU to count right-hand-side evaluations. Each communication step is
//! one `Solver::advance` to its end, and the integrator is invalidated when
//! F changes, as that commit's fmi2SetReal does.
//!
//! Usage: `rhs_count <first F> <first step s> <then F> <step s> <steps>`.
//! Prints `rhs <count> x <bits> theta <bits>`: the benchmark checks the bits
//! against the FMU's own run, so that the count is of the FMU's work.

// The runtime crate as that commit names it.
use fmi2_runtime::{Access, FmuModel};
use inverted_pendulum::fmu::InvertedPendulum as M;

fn set(model: &mut M, name: &str, value: f64) {
    let v = M::VARIABLES
        .iter()
        .find(|v| v.meta.name == name)
        .expect("a variable of the model");
    match v.access {
        Access::Real { set: Some(set), .. } => set(model, value),
        _ => panic!("{name} is not a settable Real"),
    }
}

fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().expect("a number"))
        .collect();
    let [f0, h0, f1, h, n] = a[..] else {
        panic!("usage: rhs_count <first F> <first step> <then F> <step> <steps>")
    };
    let mut model = M::new();
    let mut solver = model.solver(M::INFO.default_experiment.tolerance);
    let mut count = 0u64;
    let (mut t, mut x) = (0.0, model.states());
    let mut force = 0.0_f64;
    for k in 0..=(n as usize) {
        let (f, step) = if k == 0 { (f0, h0) } else { (f1, h) };
        if f.to_bits() != force.to_bits() {
            solver.invalidate();
            force = f;
        }
        set(&mut model, "F", f);
        let t_end = t + step;
        let m = model.clone();
        let mut rhs = |t: f64, x: &_| {
            count += 1;
            m.derivatives(t, x)
        };
        solver.advance(&mut rhs, &mut t, &mut x, t_end).expect("the step");
        t = t_end;
        model.set_states(&x);
    }
    println!("rhs {count} x {} theta {}", x[0].to_bits(), x[2].to_bits());
}
