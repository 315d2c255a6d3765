//! One DOP853 step of this crate, for a cross-check against scipy's own
//! implementation of the same tableau (`tests/test_dop853_scipy.py`).
//!
//! Run: `cargo run -p fmu-runtime --example dop853_step -- T H Y1 Y2 Y3 THETA...`
//! Prints the state at `T + H`, then the continuous extension at each
//! `THETA` (a fraction of the step), one state per line, each number in
//! Rust's shortest round-trip form.

use fmu_runtime::solver::{Ode, dop853_step_with_extension};
use nalgebra::Vector3;

/// The test's system (the Python side writes the same): a forced,
/// nonlinear, non-autonomous oscillator with a third component driven by
/// the other two.
fn system(t: f64, y: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(y[1], -y[0].sin() + 0.5 * t.cos(), 0.5 * y[0] * y[2] - t)
}

fn main() {
    let numbers: Result<Vec<f64>, _> = std::env::args().skip(1).map(|a| a.parse()).collect();
    let numbers = match numbers {
        Ok(n) if n.len() >= 5 => n,
        _ => {
            eprintln!("usage: dop853_step T H Y1 Y2 Y3 [THETA...] (numbers)");
            std::process::exit(2);
        }
    };
    let (t, h) = (numbers[0], numbers[1]);
    let y = Vector3::new(numbers[2], numbers[3], numbers[4]);
    let (y1, dense) = dop853_step_with_extension(&mut Ode(system), t, &y, h, &numbers[5..]);
    for v in std::iter::once(y1).chain(dense) {
        println!("{:?} {:?} {:?}", v[0], v[1], v[2]);
    }
}
