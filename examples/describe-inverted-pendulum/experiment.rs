//! The tutorial's open-loop experiment as the files of a reference result
//! (the FMI-LS-REF layered standard inside the FMU, and the cross-check
//! rules beside it): the input, the reference, the options and a read-me.
//! The reference comes from `fmu_test_support::reference`, which integrates
//! the equations written again independently of this crate's physics.

use std::fmt::Write;

use fmu_test_support::reference::{self, PULSE, PULSE_END, STEP, STOP};

/// The files, by the names [`fmu_describe::Documentation::reference`] asks for.
pub const REFERENCE_FILES: &[fmu_describe::ReferenceFile] = &[
    ("ref.csv", reference_csv),
    ("in.csv", input_csv),
    ("ref.opt", options),
    ("ReadMe.md", readme),
];

/// Columns of the reference: every output.
const COLUMNS: [&str; 5] = ["x", "v", "theta", "omega", "phi"];

/// The reference every 20 ms, 501 rows (fmpy's cross-check report warns
/// above 1000 samples; the rules cap the file at 1 MB).
pub fn reference_csv() -> String {
    let mut csv = String::from("\"time\"");
    for c in COLUMNS {
        let _ = write!(csv, ",\"{c}\"");
    }
    csv.push('\n');
    for (t, y) in reference::tutorial(20) {
        let _ = write!(csv, "{t}");
        for v in y.iter().chain([&reference::phi(y[2])]) {
            let _ = write!(csv, ",{v:.15e}");
        }
        csv.push('\n');
    }
    csv
}

/// The pulse, a repeated time stamp marking its edge.
pub fn input_csv() -> String {
    format!("\"time\",\"F\"\n0,{PULSE}\n{PULSE_END},{PULSE}\n{PULSE_END},0\n{STOP},0\n")
}

pub fn options() -> String {
    format!("StartTime, 0.0\nStopTime, {STOP:?}\nStepSize, {STEP:?}\nRelTol, 1e-09\n")
}

pub fn readme() -> String {
    "# InvertedPendulum: the open-loop experiment of the CTMS tutorial\n\n\
     An impulse on the cart, 1000 N for the first 1 ms (1 N s), 10 s, the pendulum starting upright at rest.\n\
     Simulate with the input `InvertedPendulum_in.csv` (the force F; the repeated time stamp at 1 ms is the pulse\n\
     edge, F is piecewise constant over the communication steps of 1 ms) and compare with `InvertedPendulum_ref.csv`.\n\n\
     The reference comes from an integration independent of the FMU (the equations written again, classic\n\
     RK4 at 10 us). It lists the outputs x, v, theta, omega, phi every 20 ms (phi is theta - pi\n\
     wrapped to [-pi, pi): it jumps by 2 pi where the pendulum passes the hanging position).\n"
        .to_owned()
}
