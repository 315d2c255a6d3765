//! FMI 3.0 intermediate update (FMI 3.0.2, 4.2.2) through the exported C
//! API: with the importer's callback, `fmi3DoStep` calls it after each
//! accepted internal step, in Intermediate Update Mode:
//!
//! - the times are strictly increasing and within the communication step,
//!   the last one its end; Get is allowed, Set is never requested, every
//!   step is finished; their number is the accepted internal steps the FMU
//!   reports at termination (its work: internal steps less the rejected);
//! - the outputs read inside (`fmi3GetFloat64`, `fmi3GetOutputDerivatives`)
//!   are the continuous solution: an independent RK4 integration of the
//!   reference equations, and `dx/dt = v`;
//! - an early return the callback asks for happens there (or at
//!   `earlyReturnTime` inside the step just taken), only with
//!   `earlyReturnAllowed`;
//! - a call the state does not allow inside the callback (an unregistered
//!   variable, `fmi3DoStep`, `fmi3FreeInstance`) is refused, and the step
//!   ends with `fmi3Error`: the FMU is as before the step, but Terminated
//!   (the full matrix of functions is in c_api_fmi3_reentry.rs).

mod common3;

use std::f64::consts::PI;
use std::sync::{Arc, Mutex};

use common3::*;
use fmi3Status::*;
use fmu_test_support::reference::{self, TUTORIAL};

/// The outputs read inside the callback.
const READ: [&str; 5] = ["x", "v", "theta", "omega", "phi"];

/// `fmi3GetFloat64` of `vrs` on the instance `c`, inside its callback.
fn read(c: fmi3Instance, vrs: &[u32]) -> (fmi3Status, Vec<f64>) {
    let mut v = vec![f64::NAN; vrs.len()];
    // SAFETY: `c` is the live instance calling back; both arrays hold
    // `vrs.len()` elements.
    let s = unsafe {
        (PENDULUM3.functions.fmi3GetFloat64)(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), v.len())
    };
    (s, v)
}

/// An instance that reads [`READ`] in every intermediate update; `ask`
/// says, from the call's arguments and its number (from 0), when to ask for
/// an early return (at which time).
fn reading(
    early_return_allowed: bool,
    ask: impl Fn(&UpdateArgs, usize) -> Option<f64> + Send + 'static,
) -> Fmu3 {
    let vrs = vrs3(&READ);
    let mut n = 0;
    let on_update: OnUpdate = Box::new(move |c, args| {
        n += 1;
        let (s, values) = read(c, &vrs);
        assert_eq!(s, fmi3OK);
        Reply {
            values,
            early_return: ask(args, n - 1),
        }
    });
    let f = pendulum3_with(
        "reading",
        CsOptions {
            logging_on: true,
            early_return_allowed,
            required: vrs3(&READ),
            on_update: Some(on_update),
            ..CsOptions::default()
        },
    );
    f.init();
    f
}

/// The integrator's work the FMU logs at termination: (internal steps,
/// rejected ones).
fn logged_work(f: &Fmu3) -> (u64, u64) {
    assert_eq!(f.terminate(), fmi3OK);
    let recs = f.records();
    let line = recs
        .iter()
        .rev()
        .find_map(|r| {
            r.message
                .split_once("the integrator's work: ")
                .map(|(_, w)| w.to_owned())
        })
        .unwrap_or_else(|| panic!("no work logged at termination: {recs:?}"));
    let number = |after: &str| -> u64 {
        let (head, _) = line.split_once(after).expect(after);
        head.rsplit(|c: char| !c.is_ascii_digit())
            .find(|s| !s.is_empty())
            .unwrap()
            .parse()
            .unwrap()
    };
    (
        number(" internal steps"),
        number(" of the internal steps rejected"),
    )
}

/// The reference solution from `s` over `[t0, t1]` with the force `force`:
/// RK4 with steps of at most 20 us.
fn reference_from(s: [f64; 4], t0: f64, t1: f64, force: f64) -> [f64; 4] {
    let n = ((t1 - t0) / 2e-5).ceil().max(1.0) as usize;
    reference::rk4(&TUTORIAL, s, t0, (t1 - t0) / n as f64, n, |_| force)
}

#[test]
fn updates_follow_every_accepted_internal_step_with_the_solution() {
    let f = reading(false, |_, _| None);
    let (mut s, mut worst, mut count) = ([0.0, 0.0, PI, 0.0], 0.0f64, 0u64);
    let mut t_ref = 0.0;
    for k in 0..1000 {
        let (t, force) = (k as f64 * H, pulse_force(k));
        f.set(&["F"], &[force]);
        let (st, out) = f.do_step(t, H);
        assert_eq!(st, fmi3OK, "{:?}", f.records());
        assert_eq!(out.unwrap().last_successful_time, t + H);
        let updates = f.env.take_updates();
        assert!(!updates.is_empty(), "step {k}: no intermediate update");
        let mut previous = t;
        for u in &updates {
            let a = u.args;
            assert!(
                a.time > previous && a.time <= t + H,
                "step {k}: {} after {previous}",
                a.time
            );
            assert!(
                a.get_allowed && !a.set_requested && a.step_finished && !a.can_return_early,
                "{a:?}"
            );
            s = reference_from(s, t_ref, a.time, force);
            t_ref = a.time;
            for (i, name) in READ[..4].iter().enumerate() {
                let d = (u.reply.values[i] - s[i]).abs();
                assert!(
                    d < 1e-10,
                    "{name} at {}: {} vs {}",
                    a.time,
                    u.reply.values[i],
                    s[i]
                );
                worst = worst.max(d);
            }
            assert_eq!(u.reply.values[4], reference::phi(u.reply.values[2]));
            previous = a.time;
        }
        assert_eq!(previous, t + H, "the last update is at the step's end");
        count += updates.len() as u64;
    }
    assert!(!f.env.panicked.load(std::sync::atomic::Ordering::SeqCst));
    let (steps, rejected) = logged_work(&f);
    assert_eq!(
        count,
        steps - rejected,
        "{count} updates, {steps} steps of which {rejected} rejected"
    );
    println!(
        "{count} updates over 1 s ({rejected} rejected trials); worst |FMU - RK4| = {worst:.2e}"
    );
}

#[test]
fn output_derivatives_can_be_read_inside() {
    let vrs = vrs3(&["x", "theta"]);
    let seen = Arc::new(Mutex::new(vec![]));
    let kept = Arc::clone(&seen);
    let on_update: OnUpdate = Box::new(move |c, _| {
        let mut d = [f64::NAN; 2];
        // SAFETY: the live instance calling back; arrays of two.
        let s = unsafe {
            (PENDULUM3.functions.fmi3GetOutputDerivatives)(
                c,
                vrs.as_ptr(),
                2,
                [1, 1].as_ptr(),
                d.as_mut_ptr(),
                2,
            )
        };
        let (sv, v) = read(c, &vrs3(&["v", "omega"]));
        kept.lock().unwrap().push((s, sv, d, v));
        Reply::default()
    });
    let f = pendulum3_with(
        "derivatives",
        CsOptions {
            logging_on: true,
            required: vrs3(&["x", "theta", "v", "omega"]),
            on_update: Some(on_update),
            ..CsOptions::default()
        },
    );
    f.init();
    pulse_run3(&f, 0, 20);
    let seen = seen.lock().unwrap();
    assert!(!seen.is_empty());
    for (s, sv, d, v) in seen.iter() {
        assert_eq!((*s, *sv), (fmi3OK, fmi3OK));
        assert_eq!(d, &[v[0], v[1]], "dx/dt = v and dtheta/dt = omega");
    }
}

/// Ask at the third update of each step for a return at `at(update time,
/// previous update time)`.
fn asking(allowed: bool, at: fn(f64, f64) -> f64) -> Fmu3 {
    let previous = Mutex::new(0.0);
    reading(allowed, move |a, n| {
        let mut p = previous.lock().unwrap();
        let asked = (n == 2).then(|| at(a.time, *p));
        *p = a.time;
        asked
    })
}

#[test]
fn an_early_return_is_honoured_where_asked() {
    for (label, at) in [
        ("at the update", (|t, _| t) as fn(f64, f64) -> f64),
        ("inside the last internal step", |t, p| 0.5 * (t + p)),
    ] {
        let f = asking(true, at);
        f.set(&["F"], &[PULSE]);
        let (s, out) = f.do_step(0.0, PULSE_END);
        assert_eq!(s, fmi3OK);
        let updates = f.env.take_updates();
        let out = out.unwrap();
        assert!(out.early_return, "{label}: {out:?}");
        assert!(updates.iter().all(|u| u.args.can_return_early));
        let asked = updates
            .iter()
            .find_map(|u| u.reply.early_return)
            .expect("asked");
        assert_eq!(updates.len(), 3, "{label}: no update after the request");
        assert_eq!(out.last_successful_time, asked, "{label}");
        assert_eq!(f.real("time"), asked);
        // The run goes on from there.
        let rest = PULSE_END - asked;
        let (s, out) = f.do_step(asked, rest);
        assert_eq!(s, fmi3OK);
        assert!(out.unwrap().last_successful_time <= PULSE_END);
    }
}

#[test]
fn without_early_return_allowed_a_request_is_not_honoured() {
    let f = asking(false, |t, _| t);
    f.set(&["F"], &[PULSE]);
    let (s, out) = f.do_step(0.0, PULSE_END);
    assert_eq!(s, fmi3OK);
    let out = out.unwrap();
    assert!(
        !out.early_return && out.last_successful_time == PULSE_END,
        "{out:?}"
    );
    assert!(f.env.take_updates().len() > 3);
}

/// The statuses of the misuses made, and whether the next update makes one.
type Misuses = Arc<Mutex<(Vec<fmi3Status>, bool)>>;

/// An instance whose callback makes `misuse` at the first update after it
/// is armed (the second field of [`Misuses`]), then disarms.
fn misusing(misuse: fn(fmi3Instance) -> fmi3Status) -> (Fmu3, Misuses) {
    let statuses: Misuses = Arc::default();
    let kept = Arc::clone(&statuses);
    let on_update: OnUpdate = Box::new(move |c, _| {
        let mut k = kept.lock().unwrap();
        if k.1 {
            k.1 = false;
            k.0.push(misuse(c));
        }
        Reply::default()
    });
    let f = pendulum3_with(
        "misusing",
        CsOptions {
            logging_on: true,
            required: vrs3(&["x"]),
            on_update: Some(on_update),
            ..CsOptions::default()
        },
    );
    f.init();
    (f, statuses)
}

#[test]
fn a_refused_call_inside_the_callback_ends_the_step_with_an_error() {
    type Misuse = (&'static str, &'static str, fn(fmi3Instance) -> fmi3Status);
    let misuses: [Misuse; 3] = [
        ("fmi3GetFloat64", "requiredIntermediateVariables", |c| {
            read(c, &vrs3(&["phi"])).0
        }),
        ("fmi3DoStep", "Intermediate Update Mode", |c| {
            let (mut a, mut b, mut e, mut t) = (0, 0, 0, 0.0);
            // SAFETY: the live instance calling back; writable outputs.
            unsafe {
                (PENDULUM3.functions.fmi3DoStep)(c, 0.0, 1e-4, 1, &mut a, &mut b, &mut e, &mut t)
            }
        }),
        ("fmi3Terminate", "Intermediate Update Mode", |c| {
            // SAFETY: the live instance calling back.
            unsafe { (PENDULUM3.functions.fmi3Terminate)(c) }
        }),
    ];
    for (function, reason, misuse) in misuses {
        let (f, statuses) = misusing(misuse);
        pulse_run3(&f, 0, 2);
        let before = f.serialize_now();
        f.env.take();
        statuses.lock().unwrap().1 = true;
        let (s, _) = f.do_step(2.0 * H, H);
        assert_eq!(s, fmi3Error, "{function}");
        assert_eq!(statuses.lock().unwrap().0, [fmi3Error], "{function}");
        let recs = f.env.take();
        assert_eq!(recs.len(), 2, "{function}: {recs:#?}");
        assert!(recs[0].message.contains(function), "{:?}", recs[0]);
        assert!(recs[0].message.contains(reason), "{:?}", recs[0]);
        assert!(recs[1].message.contains("fmi3DoStep"), "{:?}", recs[1]);
        assert!(
            f.serialize_now() == with_machine_state(&before, TERMINATED),
            "{function}: the FMU is not as before the step, Terminated"
        );
    }
}

#[test]
fn free_instance_inside_the_callback_is_refused() {
    let (f, statuses) = misusing(|c| {
        // SAFETY: the live instance calling back; the FMU refuses to free
        // it now (the test checks that it is still usable).
        unsafe { (PENDULUM3.functions.fmi3FreeInstance)(c) };
        fmi3OK
    });
    pulse_run3(&f, 0, 2);
    let before = f.serialize_now();
    f.env.take();
    statuses.lock().unwrap().1 = true;
    // Refused like any call inside: the step ends with the error (the only
    // way the importer learns of it), the FMU as before, Terminated.
    let (s, _) = f.do_step(2.0 * H, H);
    assert_eq!(s, fmi3Error);
    assert_eq!(statuses.lock().unwrap().0, [fmi3OK]);
    let errors = f.errors();
    assert_eq!(errors.len(), 2, "{errors:?}");
    assert!(
        errors[0].contains("fmi3FreeInstance") && errors[0].contains("not freed"),
        "{errors:?}"
    );
    assert!(f.serialize_now() == with_machine_state(&before, TERMINATED));
}
