//! Thread stress of independent instances (FMI 2.0.5, 2.1.3: no global
//! mutable state; an instance may be called from any thread, one at a time).
//!
//! 64 pendulum instances — different initial angles, both solvers, every
//! eighth with input derivatives — are stepped concurrently by 8 threads
//! that take instances from one shared work queue. A thread pops an instance,
//! does one to three communication steps, and puts it back at the end of the
//! queue, so an instance migrates between threads between steps while only
//! one thread holds it at a time. The communication step sizes, the inputs
//! and the input derivatives come from a fixed seed. Every trajectory must
//! equal, bit for bit, that of the same instance stepped alone on the main
//! thread.

mod common2;

use std::collections::VecDeque;
use std::f64::consts::PI;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use common2::*;
use fmi2Status::*;

const INSTANCES: usize = 64;
const THREADS: usize = 8;
const STEPS: usize = 150;
const SEED: u64 = 0x5EED_0FF1_2024;
/// Every `DERIV_EVERY`-th instance gets input derivatives.
const DERIV_EVERY: usize = 8;
/// Communication steps from 0.1 ms to 5 ms (log-uniform).
const H_MIN: f64 = 1e-4;
const H_MAX: f64 = 5e-3;
/// A hang guard for the worker loop (the run takes well under a second).
const DEADLINE: Duration = Duration::from_secs(60);

/// What is set before a communication step.
#[derive(Clone, Copy, Debug)]
enum Input {
    /// Nothing: the input keeps its value (and moves along its derivatives,
    /// if it has any).
    Keep,
    /// F only.
    Value(f64),
    /// F and its first and second time derivatives.
    WithDerivatives(f64, f64, f64),
}

#[derive(Clone, Copy, Debug)]
struct Step {
    t: f64,
    h: f64,
    input: Input,
}

struct Plan {
    theta0: f64,
    solver: &'static str,
    steps: Vec<Step>,
}

fn has_derivatives(i: usize) -> bool {
    i % DERIV_EVERY == 3
}

/// The plans of all instances, from one seed.
fn plans() -> Vec<Plan> {
    let mut rng = Rng(SEED);
    (0..INSTANCES)
        .map(|i| {
            let mut t = 0.0;
            let steps = (0..STEPS)
                .map(|k| {
                    let h = H_MIN * (H_MAX / H_MIN).powf(rng.unit());
                    let r = rng.unit();
                    let input = if has_derivatives(i) {
                        if k == 0 || r < 0.3 {
                            Input::WithDerivatives(
                                rng.uniform(-3.0, 3.0),
                                rng.uniform(-40.0, 40.0),
                                rng.uniform(-400.0, 400.0),
                            )
                        } else {
                            Input::Keep
                        }
                    } else if r < 0.5 {
                        Input::Value(rng.uniform(-5.0, 5.0))
                    } else {
                        Input::Keep
                    };
                    let s = Step { t, h, input };
                    t += h;
                    s
                })
                .collect();
            Plan {
                // Around upright, all different: from 0.3 rad to the one
                // side to 0.3 rad to the other.
                theta0: PI + 0.6 * (i as f64 / (INSTANCES - 1) as f64 - 0.5),
                solver: if i % 2 == 0 { "DormandPrince45" } else { "RK4" },
                steps,
            }
        })
        .collect()
}

fn prepared(i: usize, plan: &Plan) -> Fmu {
    let f = pendulum(&format!("stress{i}"));
    f.set_solver(plan.solver);
    assert_eq!(f.set_real(&[vr("theta")], &[plan.theta0]), fmi2OK);
    f.init();
    f
}

/// The bits recorded after each step: the states, phi, time, the
/// accelerations and the output derivatives dx/dt, d2x/dt2, dtheta/dt,
/// d2theta/dt2.
type Sample = [u64; 12];

/// One communication step of `plan` on `c` through the raw C calls, and the
/// sample after it; `Err` names the call that did not return fmi2OK.
fn step(c: SendComponent, s: &Step) -> Result<Sample, String> {
    let c = c.0;
    let f_vr = [vr("F")];
    let d_vr = [vr("F"), vr("F")];
    let d_order = [1, 2];
    let out_vr = [
        vr("x"),
        vr("v"),
        vr("theta"),
        vr("omega"),
        vr("phi"),
        vr("time"),
        vr("a"),
        vr("alpha"),
    ];
    let od_vr = [vr("x"), vr("x"), vr("theta"), vr("theta")];
    let od_order = [1, 2, 1, 2];
    let mut out = [f64::NAN; 12];
    let check = |what: &str, st: fmi2Status| {
        if st == fmi2OK {
            Ok(())
        } else {
            Err(format!("{what} at t = {} returned {st:?}", s.t))
        }
    };
    // SAFETY: `c` is a live instance held by this thread only (see
    // `SendComponent`); every array holds the count passed with it.
    unsafe {
        match s.input {
            Input::Keep => {}
            Input::Value(f) => check(
                "fmi2SetReal",
                api::fmi2SetReal(c, f_vr.as_ptr(), 1, [f].as_ptr()),
            )?,
            Input::WithDerivatives(f, d1, d2) => {
                check(
                    "fmi2SetReal",
                    api::fmi2SetReal(c, f_vr.as_ptr(), 1, [f].as_ptr()),
                )?;
                check(
                    "fmi2SetRealInputDerivatives",
                    api::fmi2SetRealInputDerivatives(
                        c,
                        d_vr.as_ptr(),
                        2,
                        d_order.as_ptr(),
                        [d1, d2].as_ptr(),
                    ),
                )?;
            }
        }
        check("fmi2DoStep", api::fmi2DoStep(c, s.t, s.h, fmi2False))?;
        check(
            "fmi2GetReal",
            api::fmi2GetReal(c, out_vr.as_ptr(), out_vr.len(), out.as_mut_ptr()),
        )?;
        check(
            "fmi2GetRealOutputDerivatives",
            api::fmi2GetRealOutputDerivatives(
                c,
                od_vr.as_ptr(),
                od_vr.len(),
                od_order.as_ptr(),
                out[8..].as_mut_ptr(),
            ),
        )?;
    }
    Ok(out.map(f64::to_bits))
}

/// An instance in the work queue: where it is in its plan, what it has
/// recorded, and which threads stepped it.
struct Task {
    i: usize,
    c: SendComponent,
    k: usize,
    trajectory: Vec<Sample>,
    threads: Vec<usize>,
}

#[test]
fn instances_migrating_between_threads_equal_sequential_ones() {
    let t_start = Instant::now();
    let plans = plans();

    // One by one, on this thread.
    let t0 = Instant::now();
    let sequential: Vec<Vec<Sample>> = plans
        .iter()
        .enumerate()
        .map(|(i, plan)| {
            let f = prepared(i, plan);
            let traj = plan
                .steps
                .iter()
                .map(|s| {
                    step(SendComponent(f.c), s)
                        .unwrap_or_else(|e| panic!("instance {i}: {e}: {:?}", f.records()))
                })
                .collect();
            assert!(f.errors().is_empty(), "instance {i}: {:?}", f.errors());
            traj
        })
        .collect();
    let t_sequential = t0.elapsed();
    // The runs differ from each other, so equality below is not trivial.
    for i in 1..INSTANCES {
        assert!(
            sequential[i] != sequential[i - 1],
            "instances {i} and {}",
            i - 1
        );
    }
    // The communication points are uneven.
    let hs: Vec<f64> = plans[0].steps.iter().map(|s| s.h).collect();
    assert!(hs.iter().any(|&h| h < 5e-4) && hs.iter().any(|&h| h > 3e-3));

    // Concurrently, from a shared work queue.
    let fmus: Vec<Fmu> = plans
        .iter()
        .enumerate()
        .map(|(i, p)| prepared(i, p))
        .collect();
    let queue: Mutex<VecDeque<Task>> = Mutex::new(
        fmus.iter()
            .enumerate()
            .map(|(i, f)| Task {
                i,
                c: SendComponent(f.c),
                k: 0,
                trajectory: Vec::with_capacity(STEPS),
                threads: Vec::with_capacity(STEPS),
            })
            .collect(),
    );
    let done: Mutex<Vec<Task>> = Mutex::new(Vec::with_capacity(INSTANCES));
    let finished = AtomicUsize::new(0);
    let abort = AtomicBool::new(false);
    let failure: Mutex<Option<String>> = Mutex::new(None);
    let t1 = Instant::now();
    std::thread::scope(|scope| {
        for j in 0..THREADS {
            let (queue, done, finished, abort, failure, plans) =
                (&queue, &done, &finished, &abort, &failure, &plans);
            scope.spawn(move || {
                // Each thread its own stream of batch sizes (1 to 3 steps).
                let mut rng = Rng(SEED ^ (0x9E37_79B9_7F4A_7C15u64.wrapping_mul(j as u64 + 1)));
                loop {
                    if abort.load(Ordering::SeqCst) || finished.load(Ordering::SeqCst) == INSTANCES
                    {
                        return;
                    }
                    if t1.elapsed() > DEADLINE {
                        abort.store(true, Ordering::SeqCst);
                        *failure.lock().unwrap() = Some("deadline passed".into());
                        return;
                    }
                    let popped = queue.lock().unwrap().pop_front();
                    let Some(mut task) = popped else {
                        std::thread::yield_now();
                        continue;
                    };
                    let batch = 1 + (rng.next_u64() % 3) as usize;
                    for _ in 0..batch {
                        if task.k == STEPS {
                            break;
                        }
                        match step(task.c, &plans[task.i].steps[task.k]) {
                            Ok(sample) => task.trajectory.push(sample),
                            Err(e) => {
                                *failure.lock().unwrap() =
                                    Some(format!("instance {} step {}: {e}", task.i, task.k));
                                abort.store(true, Ordering::SeqCst);
                                // Keep the task so its instance is not lost.
                                done.lock().unwrap().push(task);
                                return;
                            }
                        }
                        task.threads.push(j);
                        task.k += 1;
                    }
                    if task.k == STEPS {
                        done.lock().unwrap().push(task);
                        finished.fetch_add(1, Ordering::SeqCst);
                    } else {
                        queue.lock().unwrap().push_back(task);
                        // Let another thread take the next one.
                        std::thread::yield_now();
                    }
                }
            });
        }
    });
    let t_concurrent = t1.elapsed();
    if let Some(e) = failure.lock().unwrap().take() {
        let logs: Vec<_> = fmus.iter().flat_map(|f| f.errors()).collect();
        panic!("concurrent run failed: {e}; errors logged: {logs:?}");
    }

    let mut done = done.into_inner().unwrap();
    assert_eq!(done.len(), INSTANCES, "every instance finished");
    done.sort_by_key(|t| t.i);
    // Migration happened: instances were stepped by several threads and
    // changed thread between steps.
    let mut migrations = 0;
    let mut multi_thread = 0;
    let mut threads_used = [false; THREADS];
    for t in &done {
        migrations += t.threads.windows(2).filter(|w| w[0] != w[1]).count();
        let mut seen = [false; THREADS];
        for &j in &t.threads {
            seen[j] = true;
            threads_used[j] = true;
        }
        if seen.iter().filter(|&&s| s).count() >= 2 {
            multi_thread += 1;
        }
    }
    let used = threads_used.iter().filter(|&&u| u).count();
    eprintln!(
        "{INSTANCES} instances x {STEPS} steps: sequential {t_sequential:?}, concurrent on \
         {THREADS} threads {t_concurrent:?}; {used} threads stepped, {migrations} migrations, \
         {multi_thread} instances on >= 2 threads"
    );
    assert!(used >= 2, "only {used} thread(s) took work");
    assert!(
        multi_thread >= INSTANCES / 2,
        "only {multi_thread} instances were stepped by more than one thread"
    );
    assert!(migrations >= INSTANCES, "only {migrations} migrations");

    for (i, (seq, task)) in sequential.iter().zip(&done).enumerate() {
        assert_eq!(task.i, i);
        assert_eq!(task.trajectory.len(), STEPS);
        if let Some(k) = (0..STEPS).find(|&k| seq[k] != task.trajectory[k]) {
            let show = |s: &Sample| s.map(f64::from_bits);
            panic!(
                "instance {i} ({}, derivatives {}): step {k} differs after migrating over threads \
                 {:?}:\nsequential {:?}\nconcurrent {:?}",
                plans[i].solver,
                has_derivatives(i),
                &task.threads[..=k],
                show(&seq[k]),
                show(&task.trajectory[k])
            );
        }
    }
    // The runs went somewhere: time advanced by the planned steps.
    for (i, plan) in plans.iter().enumerate() {
        let last = plan.steps.last().unwrap();
        let t_end = f64::from_bits(sequential[i][STEPS - 1][5]);
        assert!(
            (t_end - (last.t + last.h)).abs() <= 1e-12 * t_end,
            "instance {i}: time {t_end}"
        );
    }
    for (i, f) in fmus.iter().enumerate() {
        assert!(f.errors().is_empty(), "instance {i}: {:?}", f.errors());
    }
    eprintln!("whole test {:?}", t_start.elapsed());
}
