//! Instances are independent (FMI 2.0.5, 2.1.3: no global mutable state):
//! 16 instances stepped concurrently from 8 threads give the trajectories
//! they give stepped one by one, and interleaving two instances in one
//! thread changes neither.

mod common2;

use common2::*;
use fmi2Status::*;

const INSTANCES: usize = 16;
const THREADS: usize = 8;
const STEPS: usize = 1500;

/// The initial angle of instance `i`: around upright, all different.
fn theta0(i: usize) -> f64 {
    std::f64::consts::PI + 0.02 * (i as f64 - 7.5)
}

fn prepared(i: usize) -> Fmu {
    let f = pendulum(&format!("pendulum{i}"));
    // Half the instances with each solver.
    f.set_solver(if i % 2 == 0 { "DormandPrince45" } else { "RK4" });
    assert_eq!(f.set_real(&[vr("theta")], &[theta0(i)]), fmi2OK);
    f.init();
    f
}

/// The pulse run of `STEPS` steps through the raw C calls (so that it can run
/// on a thread that only has the component pointer).
fn run(c: SendComponent) -> Vec<[u64; 3]> {
    let c = c.0;
    let f_vr = [vr("F")];
    let out_vr = [vr("x"), vr("theta"), vr("omega")];
    let mut out = [0.0; 3];
    let mut traj = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        let f = [if k == 0 { PULSE } else { 0.0 }];
        // SAFETY: `c` is a live instance used by this thread only; the
        // arrays hold the counts passed.
        let (s1, s2, s3) = unsafe {
            (
                api::fmi2SetReal(c, f_vr.as_ptr(), 1, f.as_ptr()),
                api::fmi2DoStep(c, k as f64 * H, H, fmi2False),
                api::fmi2GetReal(c, out_vr.as_ptr(), 3, out.as_mut_ptr()),
            )
        };
        assert_eq!((s1, s2, s3), (fmi2OK, fmi2OK, fmi2OK), "step {k}");
        traj.push(out.map(f64::to_bits));
    }
    traj
}

#[test]
fn concurrent_instances_equal_sequential_ones() {
    // One by one.
    let sequential: Vec<_> = (0..INSTANCES)
        .map(|i| {
            let f = prepared(i);
            run(SendComponent(f.c))
        })
        .collect();
    // The runs differ from each other (so equality below is not trivial).
    for i in 1..INSTANCES {
        assert!(
            sequential[i] != sequential[i - 1],
            "instances {i} and {}",
            i - 1
        );
    }

    // Concurrently: thread j steps instances j and j + 8.
    let fmus: Vec<Fmu> = (0..INSTANCES).map(prepared).collect();
    let mut concurrent: Vec<Option<Vec<[u64; 3]>>> = vec![None; INSTANCES];
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..THREADS)
            .map(|j| {
                let mine: Vec<(usize, SendComponent)> = (j..INSTANCES)
                    .step_by(THREADS)
                    .map(|i| (i, SendComponent(fmus[i].c)))
                    .collect();
                scope.spawn(move || {
                    mine.into_iter()
                        .map(|(i, c)| (i, run(c)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for (i, traj) in h.join().unwrap() {
                concurrent[i] = Some(traj);
            }
        }
    });
    for (i, (seq, con)) in sequential.iter().zip(&concurrent).enumerate() {
        let con = con.as_ref().expect("every instance ran");
        assert!(
            seq == con,
            "instance {i}: concurrent run differs from the sequential one"
        );
    }
    for f in &fmus {
        assert!(f.errors().is_empty(), "{:?}", f.errors());
    }
}

#[test]
fn interleaved_instances_equal_each_alone() {
    let alone_a = prepared(3).pulse_run(0, STEPS);
    let alone_b = prepared(12).pulse_run(0, STEPS);
    let (a, b) = (prepared(3), prepared(12));
    let mut ta = vec![];
    let mut tb = vec![];
    for k in 0..STEPS {
        ta.extend(a.pulse_run(k, 1));
        tb.extend(b.pulse_run(k, 1));
    }
    assert!(ta == alone_a, "interleaved instance A differs");
    assert!(tb == alone_b, "interleaved instance B differs");
    assert!(alone_a != alone_b);
}
