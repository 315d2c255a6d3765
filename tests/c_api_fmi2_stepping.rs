//! The integrator steps across communication points (through the exported C
//! API): with the inputs unchanged, results do not depend on the
//! communication grid; FMU states carry the look-ahead and replay bit for
//! bit; an FMU state of the older format is refused with a message that
//! says why; the bound is located inside a step; a step that cannot be
//! finished ends after a bounded amount of work, saying why.

mod common2;

use std::f64::consts::PI;
use std::ptr;

use common2::*;
use fmu_runtime::c_types::fmi2::fmi2FMUstate;
use fmu_runtime::c_types::fmi2::fmi2Status::*;

/// The published state just after the tutorial's pulse (model.md): the
/// free motion starts from here.
const AFTER_PULSE: [f64; 4] = [0.0, 1.8180, PI, 4.5451];

/// The messages the instance logged with status fmi2Discard.
fn discard_messages(f: &Fmu) -> Vec<String> {
    f.records()
        .into_iter()
        .filter(|r| r.status == fmi2Discard)
        .map(|r| r.message)
        .collect()
}

/// The error-controlled explicit solvers, which step across communication
/// points.
const ACROSS: [&str; 2] = ["DormandPrince45", "DOP853"];

/// An instance at `AFTER_PULSE` with F = 0 and `solver`, initialized with
/// `stop` as stopTime.
fn free_motion(solver: &str, stop: Option<f64>) -> Fmu {
    let f = pendulum("free");
    f.set_solver(solver);
    let states: Vec<u32> = STATES.iter().map(|s| vr(s)).collect();
    assert_eq!(f.set_real(&states, &AFTER_PULSE), fmi2OK);
    assert_eq!(f.setup(None, 0.0, stop), fmi2OK);
    assert_eq!(f.enter_init(), fmi2OK);
    assert_eq!(f.exit_init(), fmi2OK);
    f
}

/// x, v, theta, omega at t = 1 s, reached by steps of `h`, F set (to the
/// same 0) before every step as a master does.
fn at_one_second(solver: &str, h: f64, stop: Option<f64>) -> [f64; 4] {
    let f = free_motion(solver, stop);
    let n = (1.0 / h).round() as usize;
    for k in 0..n {
        assert_eq!(f.set_real(&[vr("F")], &[0.0]), fmi2OK);
        assert_eq!(f.do_step(k as f64 * h, h), fmi2OK, "step {k} of {h}");
    }
    let v = f.get_real(&[vr("x"), vr("v"), vr("theta"), vr("omega")]);
    [v[0], v[1], v[2], v[3]]
}

#[test]
fn free_motion_does_not_depend_on_the_communication_grid() {
    ACROSS.into_iter().for_each(grid_independence);
}

fn grid_independence(solver: &str) {
    let grids = [1e-4, 1e-3, 1e-2, 1e-1];
    // With stopTime = 1 s the last natural step lands there: the same steps
    // whatever the grid, to the last bit.
    let stopped: Vec<_> = grids
        .iter()
        .map(|&h| at_one_second(solver, h, Some(1.0)))
        .collect();
    for (h, r) in grids.iter().zip(&stopped) {
        assert_eq!(
            r.map(f64::to_bits),
            stopped[0].map(f64::to_bits),
            "{solver}, h = {h}: {r:?} vs {:?}",
            stopped[0]
        );
    }
    // Without one, the point 1 s is read off the continuous extension of
    // the same natural steps (the grids reach it as k h, within rounding
    // of 1).
    let across: Vec<_> = grids
        .iter()
        .map(|&h| at_one_second(solver, h, None))
        .collect();
    for (h, r) in grids.iter().zip(&across) {
        for i in 0..4 {
            let d = (r[i] - across[0][i]).abs();
            assert!(
                d <= 1e-13 * across[0][i].abs().max(1.0),
                "{solver}, h = {h}, state {i}: {} vs {} (grid 1e-4)",
                r[i],
                across[0][i]
            );
        }
    }
}

/// The bits of x, v, theta, omega and time after each of the steps `k0 ..
/// k0 + n` of `h` (from `k h`).
fn run(f: &Fmu, k0: usize, h: f64, n: usize) -> Vec<[u64; 5]> {
    let vrs = [vr("x"), vr("v"), vr("theta"), vr("omega"), vr("time")];
    (k0..k0 + n)
        .map(|k| {
            assert_eq!(f.set_real(&[vr("F")], &[0.0]), fmi2OK);
            assert_eq!(f.do_step(k as f64 * h, h), fmi2OK);
            let v = f.get_real(&vrs);
            [v[0], v[1], v[2], v[3], v[4]].map(f64::to_bits)
        })
        .collect()
}

#[test]
fn fmu_states_carry_the_look_ahead_and_replay_bit_for_bit() {
    ACROSS.into_iter().for_each(look_ahead_replays);
}

fn look_ahead_replays(solver: &str) {
    let h = 1e-3;
    let f = free_motion(solver, None);
    run(&f, 0, h, 7); // the integrator now stands past t = 7 ms
    let mut state: fmi2FMUstate = ptr::null_mut();
    assert_eq!(f.get_state(&mut state), fmi2OK);
    let bytes = f.serialize(state);
    let first = run(&f, 7, h, 400);
    // Restored in the same instance ...
    assert_eq!(f.set_state(state), fmi2OK);
    assert_eq!(run(&f, 7, h, 400), first);
    // ... and, serialized, in a fresh one.
    let g = pendulum("fresh");
    g.set_solver(solver);
    let mut restored: fmi2FMUstate = ptr::null_mut();
    assert_eq!(g.deserialize(&bytes, &mut restored), fmi2OK);
    assert_eq!(g.set_state(restored), fmi2OK);
    assert_eq!(run(&g, 7, h, 400), first);
    // Against an uninterrupted run: the same bits.
    let plain = free_motion(solver, None);
    assert_eq!(run(&plain, 0, h, 407)[7..], first[..]);
    assert_eq!(f.free_state(&mut state), fmi2OK);
    assert_eq!(g.free_state(&mut restored), fmi2OK);
}

/// FNV-1a 64, as the format's description gives it (written again here).
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// `bytes` relabelled as format `version`, with a checksum that fits.
fn relabelled(mut bytes: Vec<u8>, version: u16) -> Vec<u8> {
    bytes[8..10].copy_from_slice(&version.to_le_bytes());
    let n = bytes.len() - 8;
    let sum = fnv1a(&bytes[..n]);
    bytes[n..].copy_from_slice(&sum.to_le_bytes());
    bytes
}

/// Version 2 is version 3 without DOP853: a state written before DOP853
/// (which this one, of Dormand-Prince, is byte for byte but the version)
/// restores and replays.
#[test]
fn a_state_of_format_version_2_is_read() {
    let f = free_motion("DormandPrince45", None);
    run(&f, 0, 1e-3, 3);
    let bytes = relabelled(f.serialize_now(), 2);
    let first = run(&f, 3, 1e-3, 50);
    let g = pendulum("v2");
    g.set_solver("DormandPrince45");
    let mut state: fmi2FMUstate = ptr::null_mut();
    assert_eq!(
        g.deserialize(&bytes, &mut state),
        fmi2OK,
        "{:?}",
        g.errors()
    );
    assert_eq!(g.set_state(state), fmi2OK);
    assert_eq!(run(&g, 3, 1e-3, 50), first);
    assert_eq!(g.free_state(&mut state), fmi2OK);
}

#[test]
fn a_state_of_the_older_format_is_refused_with_a_message() {
    let f = free_motion("DormandPrince45", None);
    run(&f, 0, 1e-3, 3);
    // Version 1, with a checksum that fits: only the version is wrong.
    let bytes = relabelled(f.serialize_now(), 1);
    f.clear_log();
    let mut state: fmi2FMUstate = ptr::null_mut();
    assert_eq!(f.deserialize(&bytes, &mut state), fmi2Error);
    assert!(state.is_null());
    let errors = f.errors();
    assert!(
        errors
            .iter()
            .any(|e| e.contains("version 1") && e.contains("older")),
        "{errors:?}"
    );
}

/// Falls from slightly off upright past phiMax = 0.5 with steps of `h`:
/// the status of the failing step, the last successful time, |phi| there.
fn fall(solver: &str, h: f64) -> (fmi2Status, f64, f64) {
    let f = pendulum("fall");
    f.set_solver(solver);
    assert_eq!(f.set_real(&[vr("phiMax")], &[0.5]), fmi2OK);
    assert_eq!(f.set_real(&[vr("theta")], &[PI + 0.05]), fmi2OK);
    f.init();
    let mut t = 0.0;
    loop {
        let s = f.do_step(t, h);
        if s != fmi2OK {
            let (_, last) = f.real_status(fmi2LastSuccessfulTime);
            return (s, last, f.real("phi").abs());
        }
        t += h;
        assert!(t < 5.0, "never fell");
    }
}

#[test]
fn the_bound_is_located_inside_the_step_whatever_the_grid() {
    ACROSS.into_iter().for_each(bound_located);
}

fn bound_located(solver: &str) {
    let (s1, t1, phi1) = fall(solver, 1e-3);
    let (s2, t2, phi2) = fall(solver, 0.1);
    assert_eq!((s1, s2), (fmi2Discard, fmi2Discard));
    // Where the extension reaches |phi| = phiMax: the same instant for
    // both grids, not the end of a step.
    assert!((t1 - t2).abs() < 1e-10, "{t1} vs {t2}");
    assert!((t2 / 0.1).fract() > 1e-6, "at a communication point: {t2}");
    assert!(
        (phi1 - 0.5).abs() < 1e-9 && (phi2 - 0.5).abs() < 1e-9,
        "{phi1} {phi2}"
    );
}

#[test]
fn a_step_out_of_reach_ends_at_once_and_says_why() {
    // Rigid friction for the explicit method: its stable step is about
    // 2 (M + m) / b = 1.4e-6 s, so a 10 s step would take millions.
    let f = pendulum("stiff");
    // Dormand-Prince 5(4) (Automatic takes DOP853 where it steps across,
    // whose stiff steps do not settle for the forecast: it ends at the
    // budget, without the hint).
    assert_eq!(f.set_integer(&[vr("solver")], &[1]), fmi2OK);
    assert_eq!(f.set_real(&[vr("b")], &[1e6]), fmi2OK);
    assert_eq!(f.set_real(&[vr("v")], &[1.0]), fmi2OK);
    assert_eq!(f.setup(Some(1e-6), 0.0, None), fmi2OK);
    assert_eq!(f.enter_init(), fmi2OK);
    assert_eq!(f.exit_init(), fmi2OK);
    assert_eq!(f.do_step(0.0, 10.0), fmi2Discard);
    let (_, last) = f.real_status(fmi2LastSuccessfulTime);
    // It stopped long before the end: well under the 10^4 steps of the
    // budget (at about 1.4e-6 s a step).
    assert!(last < 0.0145, "got to {last} s");
    let discards = discard_messages(&f);
    assert!(
        discards
            .iter()
            .any(|m| m.contains("budget") && m.contains("L-stable method")),
        "{discards:?}"
    );
}

#[test]
fn a_diverging_state_ends_the_step() {
    // A force beyond any physical meaning on a cart without its pendulum
    // (m = 0, which leaves the cart alone): v passes 1e12 m/s within 0.1 s,
    // with steps as large as the tolerance allows.
    let f = pendulum("diverge");
    assert_eq!(f.set_real(&[vr("m")], &[0.0]), fmi2OK);
    f.init();
    assert_eq!(f.set_real(&[vr("F")], &[1e13]), fmi2OK);
    let s = f.do_step(0.0, 10.0);
    assert_eq!(s, fmi2Discard);
    let discards = discard_messages(&f);
    assert!(
        discards.iter().any(|m| m.contains("diverged")),
        "{discards:?}"
    );
    let (_, last) = f.real_status(fmi2LastSuccessfulTime);
    // v = F t / M reaches 1e12 m/s at t = 0.05 s.
    assert!(last > 0.04 && last < 0.5, "stopped at {last} s");
    assert!(f.real("v").is_finite());
}

/// RK4 lands on every communication point with its fixed steps; a long
/// communication step adds up many of them, and its end may differ from
/// the communication point by their rounding. The states must move on all
/// the same: against the reference (RK4 at 10 us), with 1 s steps as with
/// 10 ms steps.
#[test]
fn rk4_moves_on_over_long_communication_steps() {
    let start = [0.0, 0.3, 2.0, 1.0];
    let run = |h: f64| -> Vec<[f64; 4]> {
        let f = pendulum("rk4");
        let states: Vec<u32> = STATES.iter().map(|s| vr(s)).collect();
        assert_eq!(f.set_real(&[vr("solver")], &[2.0]), fmi2Error, "an Integer");
        assert_eq!(f.set_integer(&[vr("solver")], &[2]), fmi2OK);
        assert_eq!(f.set_real(&states, &start), fmi2OK);
        f.init();
        let n = (5.0 / h).round() as usize;
        let per_second = (1.0 / h).round() as usize;
        let mut out = Vec::new();
        for k in 0..n {
            assert_eq!(f.do_step(k as f64 * h, h), fmi2OK, "step {k} of {h}");
            if (k + 1) % per_second == 0 {
                let v = f.get_real(&states);
                out.push([v[0], v[1], v[2], v[3]]);
            }
        }
        out
    };
    let mut expected = vec![start];
    for s in 1..=5 {
        let y = reference::rk4(
            &reference::TUTORIAL,
            expected[s - 1],
            0.0,
            1e-5,
            100_000,
            |_| 0.0,
        );
        expected.push(y);
    }
    expected.remove(0);
    for h in [1e-2, 1.0] {
        for (s, (y, r)) in run(h).iter().zip(&expected).enumerate() {
            for i in 0..4 {
                assert!(
                    (y[i] - r[i]).abs() < 1e-6,
                    "h = {h}, t = {} s, state {i}: {} vs {}",
                    s + 1,
                    y[i],
                    r[i]
                );
            }
        }
    }
}
