//! The closed loop both benchmarks time: the pendulum and StateFeedback
//! coupled through the C API, one communication step each per step.

use fmu_test_support::harness::fmi2::{Fmu, fmi2Status};

/// Steps `pendulum` and `controller` together `steps` times by `h` (s) from
/// t = 0: the pendulum's outputs to the controller, its F to the pendulum.
pub fn step_closed_loop(pendulum: &Fmu, controller: &Fmu, steps: usize, h: f64) {
    let (p, c) = (pendulum, controller);
    let measured = ["x", "v", "phi", "omega"];
    let (from, to) = (measured.map(|n| p.vr(n)), measured.map(|n| c.vr(n)));
    let (f_out, f_in) = ([c.vr("F")], [p.vr("F")]);
    let (mut y, mut force) = ([0.0; 4], [0.0]);
    for k in 0..steps {
        let t = k as f64 * h;
        p.get_real_into(&from, &mut y);
        c.set_real(&to, &y);
        assert_eq!(c.do_step(t, h), fmi2Status::fmi2OK);
        c.get_real_into(&f_out, &mut force);
        p.set_real(&f_in, &force);
        assert_eq!(p.do_step(t, h), fmi2Status::fmi2OK, "{:?}", p.records());
    }
}
