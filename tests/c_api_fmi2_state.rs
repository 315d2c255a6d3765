//! FMU states through the C API: get/set, serialize/deserialize (also into
//! a second instance), refusal of corrupt blobs without any effect, reuse of
//! an existing state, and FreeFMUstate.

mod common2;

use std::ptr;

use blob::{HEADER, fnv1a, reseal};
use common2::*;
use fmi2Status::*;

/// 2 s and 4 s, in communication steps.
const T2: usize = 2000;
const T4: usize = 4000;

/// An instance with `solver`, initialized and stepped through the pulse run to 2 s.
fn at_two_seconds(name: &str, solver: &str) -> Fmu {
    let f = pendulum(name);
    f.set_solver(solver);
    f.init();
    f.pulse_run(0, T2);
    f
}

#[test]
fn get_set_and_serialized_states_replay_bit_identically() {
    // Automatic: at 2 s it steps across with DOP853, which its parameters
    // select for that (it lands with Dormand-Prince 5(4)).
    for solver in ["DormandPrince45", "RK4", "DOP853", "Automatic"] {
        let f = at_two_seconds("first", solver);
        let mut s: fmi2FMUstate = ptr::null_mut();
        assert_eq!(f.get_state(&mut s), fmi2OK);
        assert!(!s.is_null());
        let bytes = f.serialize(s);
        let original = f.pulse_run(T2, T4 - T2);

        // SetFMUstate and replay.
        assert_eq!(f.set_state(s), fmi2OK);
        assert_eq!(
            f.real("time"),
            (T2 - 1) as f64 * H + H,
            "{solver}: time restored"
        );
        let replay = f.pulse_run(T2, T4 - T2);
        assert!(
            replay == original,
            "{solver}: replay after SetFMUstate differs"
        );

        // The state survived its use, and again.
        assert_eq!(f.set_state(s), fmi2OK);
        assert!(
            f.pulse_run(T2, T4 - T2) == original,
            "{solver}: second replay"
        );

        // Serialized, deserialized by a second, fresh instance, continued there.
        let g = pendulum("second");
        let mut s2: fmi2FMUstate = ptr::null_mut();
        assert_eq!(g.deserialize(&bytes, &mut s2), fmi2OK);
        assert!(!s2.is_null());
        assert_eq!(
            g.serialize(s2),
            bytes,
            "{solver}: serialize(deserialize(b)) = b"
        );
        assert_eq!(g.set_state(s2), fmi2OK);
        let other = g.pulse_run(T2, T4 - T2);
        assert!(
            other == original,
            "{solver}: the second instance's continuation differs"
        );

        // The fresh instance's state was replaced completely: a state of the
        // first, set on the second, continues bit-identically too.
        let h = pendulum("third");
        assert_eq!(h.set_state(s), fmi2OK);
        assert!(
            h.pulse_run(T2, T4 - T2) == original,
            "{solver}: state of another instance"
        );

        assert_eq!(g.free_state(&mut s2), fmi2OK);
        assert!(s2.is_null(), "FreeFMUstate sets the pointer to NULL");
        assert_eq!(f.free_state(&mut s), fmi2OK);
        assert!(s.is_null(), "FreeFMUstate sets the pointer to NULL");
        for x in [&f, &g, &h] {
            assert!(x.errors().is_empty(), "{solver}: {:?}", x.errors());
        }
    }
}

#[test]
fn get_fmu_state_reuses_an_existing_state() {
    let f = at_two_seconds("reuse", "DormandPrince45");
    let mut s: fmi2FMUstate = ptr::null_mut();
    assert_eq!(f.get_state(&mut s), fmi2OK);
    let first = s;
    let at2 = f.serialize(s);
    f.pulse_run(T2, 1000);
    let at3_now = f.serialize_now();
    // *state is not NULL: it is overwritten in place (FMI 2.0.5, 2.1.8).
    assert_eq!(f.get_state(&mut s), fmi2OK);
    assert_eq!(s, first, "the existing state was not reused");
    assert_eq!(f.serialize(s), at3_now);
    assert_ne!(at2, at3_now);
    let from3 = f.pulse_run(3000, 500);
    assert_eq!(f.set_state(s), fmi2OK);
    assert!(
        f.pulse_run(3000, 500) == from3,
        "the reused state holds t = 3 s"
    );
    assert_eq!(f.free_state(&mut s), fmi2OK);
    assert!(s.is_null());
    // Freeing a NULL state again is harmless.
    assert_eq!(f.free_state(&mut s), fmi2OK);
    assert!(f.errors().is_empty(), "{:?}", f.errors());
}

/// The byte offset of the value of the variable `vr` in the payload's
/// variable list, walking the documented layout.
fn value_offset(blob: &[u8], vr_wanted: u32) -> usize {
    let mut o = HEADER + 4 + 5 * 8; // machine state, 3 flags, 5 times
    o += 1 + solver_memory_len(blob, o);
    let count = u32::from_le_bytes(blob[o..o + 4].try_into().unwrap());
    o += 4;
    for _ in 0..count {
        let vr = u32::from_le_bytes(blob[o..o + 4].try_into().unwrap());
        let kind = blob[o + 4];
        o += 5;
        if vr == vr_wanted {
            return o;
        }
        o += if kind == 1 { 8 } else { 4 };
    }
    panic!("value reference {vr_wanted} is not in the blob");
}

/// The length of the solver's memory after its kind at `o`, walking the
/// documented layout: the error-controlled methods' four numbers, a flag,
/// the position (flag; time, the 4 states, flag, the 4 derivatives), the
/// last step (flag; start, size, its extension: 5 vectors for
/// Dormand-Prince, 3 for Rosenbrock, 8 for DOP853); RK4's step and position.
fn solver_memory_len(blob: &[u8], o: usize) -> usize {
    let flag = |at: usize| match blob[at] {
        0 => false,
        1 => true,
        b => panic!("flag {b} at {at}"),
    };
    let start = o + 1;
    let mut p = start;
    let extension = match blob[o] {
        1 => 5,
        3 => 3,
        4 => 8,
        2 => {
            p += 8;
            if flag(p) {
                p += 5 * 8;
            }
            return p + 1 - start;
        }
        k => panic!("solver kind {k}"),
    };
    p += 4 * 8 + 1;
    if flag(p) {
        p += 5 * 8;
        if flag(p + 1) {
            p += 4 * 8;
        }
        p += 1;
    }
    p += 1;
    if flag(p) {
        p += 2 * 8 + extension * 4 * 8;
    }
    p + 1 - start
}

#[test]
fn corrupt_blobs_are_refused_and_change_nothing() {
    let f = at_two_seconds("subject", "DormandPrince45");
    let twin = at_two_seconds("twin", "DormandPrince45");
    let good = f.serialize_now();
    assert_eq!(good, twin.serialize_now());
    let total = good.len();
    assert_eq!(
        u32::from_le_bytes(good[26..30].try_into().unwrap()) as usize,
        total - HEADER - 8,
        "the header's payload length"
    );
    assert_eq!(
        fnv1a(&good[..total - 8]).to_le_bytes(),
        good[total - 8..],
        "checksum"
    );

    // An existing state, to check that a refused blob does not overwrite it.
    let mut existing: fmi2FMUstate = ptr::null_mut();
    assert_eq!(f.get_state(&mut existing), fmi2OK);

    let mut blobs: Vec<(String, Vec<u8>)> = vec![
        ("truncated by one byte".into(), good[..total - 1].to_vec()),
        ("one byte too many".into(), [&good[..], &[0]].concat()),
        ("empty".into(), vec![]),
        ("header only".into(), good[..HEADER].to_vec()),
    ];
    for i in 0..HEADER {
        let mut b = good.clone();
        b[i] ^= 0xff;
        blobs.push((format!("header byte {i} inverted"), b));
        for bit in 0..8 {
            let mut b = good.clone();
            b[i] ^= 1 << bit;
            blobs.push((format!("header byte {i} bit {bit} flipped"), b));
        }
    }
    for i in [HEADER, HEADER + 10, total / 2, total - 9, total - 1] {
        let mut b = good.clone();
        b[i] ^= 0x01;
        blobs.push((format!("byte {i} flipped (checksum catches it)"), b));
    }
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for n in [1, 7, 38, 100, total, 4 * total] {
        blobs.push((format!("{n} random bytes"), rng.bytes(n)));
    }
    // Random payloads inside a valid frame (right magic, version, GUID and
    // length, a correct checksum): the field checks must refuse them.
    for k in 0..20 {
        let mut b = good.clone();
        let r = rng.bytes(total - HEADER - 8);
        b[HEADER..total - 8].copy_from_slice(&r);
        reseal(&mut b);
        blobs.push((format!("random sealed payload {k}"), b));
    }
    // Correct layout and checksum, one NaN inside: only the finiteness
    // check can refuse these.
    let time_at = HEADER + 4; // after the machine state and 3 flags
    for (what, at) in [
        ("time", time_at),
        ("tolerance", time_at + 3 * 8),
        ("x", value_offset(&good, vr("x"))),
        ("theta", value_offset(&good, vr("theta"))),
        ("M", value_offset(&good, vr("M"))),
        ("F", value_offset(&good, vr("F"))),
    ] {
        for bad in [f64::NAN, f64::INFINITY] {
            let mut b = good.clone();
            b[at..at + 8].copy_from_slice(&bad.to_le_bytes());
            reseal(&mut b);
            blobs.push((format!("{what} = {bad} (resealed)"), b));
        }
    }
    // A non-physical parameter, resealed: the model's own check refuses it.
    let mut b = good.clone();
    let at = value_offset(&good, vr("M"));
    b[at..at + 8].copy_from_slice(&(-1.0f64).to_le_bytes());
    reseal(&mut b);
    blobs.push(("M = -1 (resealed)".into(), b));

    // The control: the re-sealing and the offsets are right, since an edit
    // to a legal value is accepted and takes effect.
    let mut edited = good.clone();
    let at = value_offset(&good, vr("x"));
    edited[at..at + 8].copy_from_slice(&12.5f64.to_le_bytes());
    reseal(&mut edited);
    let mut resealed_good = good.clone();
    reseal(&mut resealed_good);
    assert_eq!(resealed_good, good);

    let mut failures = vec![];
    for (label, blob) in &blobs {
        let mut fresh: fmi2FMUstate = ptr::null_mut();
        let s = f.deserialize(blob, &mut fresh);
        if s != fmi2Error {
            failures.push(format!("{label}: {s:?}"));
        }
        if !fresh.is_null() {
            failures.push(format!("{label}: a state was returned"));
            f.free_state(&mut fresh);
        }
        let recs = f.records();
        f.clear_log();
        if !(recs.len() == 1
            && recs[0].status == fmi2Error
            && recs[0].message.contains("fmi2DeSerializeFMUstate"))
        {
            failures.push(format!("{label}: log {recs:?}"));
        }
        let mut kept = existing;
        let s = f.deserialize(blob, &mut kept);
        f.clear_log();
        if s != fmi2Error || kept != existing {
            failures.push(format!("{label}: into an existing state: {s:?}"));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} corrupt blobs not refused cleanly:\n{}",
        failures.len(),
        blobs.len(),
        failures.join("\n")
    );
    // NaN blobs were refused for the NaN, not the checksum.
    let mut b = good.clone();
    b[time_at..time_at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    reseal(&mut b);
    let mut st: fmi2FMUstate = ptr::null_mut();
    assert_eq!(f.deserialize(&b, &mut st), fmi2Error);
    let msg = f.errors().pop().unwrap();
    f.clear_log();
    assert!(msg.contains("non-finite"), "{msg}");

    // Nothing changed: the existing state and the instance are as before ...
    assert_eq!(
        f.serialize(existing),
        good,
        "the existing state was modified"
    );
    assert_eq!(f.serialize_now(), good, "the instance was modified");
    // ... and the instance continues exactly like the twin.
    let a = f.pulse_run(T2, 500);
    let b = twin.pulse_run(T2, 500);
    assert!(a == b, "the continuation differs after the refusals");

    // The control, applied: the edited blob is accepted and holds x = 12.5.
    let mut st = f.restore(&edited);
    assert_eq!(f.real("x"), 12.5);
    assert_eq!(f.free_state(&mut st), fmi2OK);
    assert_eq!(f.free_state(&mut existing), fmi2OK);
    assert!(existing.is_null());
    assert!(f.errors().is_empty(), "{:?}", f.errors());
}

/// A state of another FMU (a different GUID, resealed) is refused.
#[test]
fn a_state_of_another_fmu_is_refused() {
    let f = at_two_seconds("guid", "RK4");
    let mut b = f.serialize_now();
    b[10] ^= 0x5a; // first GUID byte
    reseal(&mut b);
    let mut st: fmi2FMUstate = ptr::null_mut();
    assert_eq!(f.deserialize(&b, &mut st), fmi2Error);
    assert!(st.is_null());
    let msg = f.errors().pop().unwrap();
    assert!(msg.contains("GUID"), "{msg}");
}

/// Communication steps of 250 ms, so that Dormand-Prince takes several
/// internal steps per communication step and its memory (step size,
/// controller history) shapes the result; the 1 ms runs above are single
/// internal steps. From t0 = 1 ms (after the pulse), `n` steps, the bits
/// of x, v, theta, omega after each.
fn coarse_run(f: &Fmu, from: usize, n: usize) -> Vec<[u64; 4]> {
    const HC: f64 = 0.25;
    let vrs = [vr("x"), vr("v"), vr("theta"), vr("omega")];
    (from..from + n)
        .map(|k| {
            let t = PULSE_END + k as f64 * HC;
            assert_eq!(f.do_step(t, HC), fmi2OK, "coarse step {k}");
            let v = f.get_real(&vrs);
            [v[0], v[1], v[2], v[3]].map(f64::to_bits)
        })
        .collect()
}

#[test]
fn solver_memory_is_part_of_the_state() {
    // Automatic: at 2 s it steps across with DOP853, which its parameters
    // select for that (it lands with Dormand-Prince 5(4)).
    for solver in ["DormandPrince45", "RK4", "DOP853", "Automatic"] {
        let f = pendulum("coarse");
        f.set_solver(solver);
        f.init_with(Some(1e-12), 0.0, None);
        assert_eq!(f.pulse_step(0), fmi2OK);
        assert_eq!(f.set_real(&[vr("F")], &[0.0]), fmi2OK);
        coarse_run(&f, 0, 5);
        let mut s: fmi2FMUstate = ptr::null_mut();
        assert_eq!(f.get_state(&mut s), fmi2OK);
        let bytes = f.serialize(s);
        if solver == "DormandPrince45" {
            // The point is chosen so that the controller's memory is not
            // its initial value (a landing step with a tiny error leaves
            // 1e-4): the layout's rtol, atol, h, previous error.
            let at = HEADER + 4 + 5 * 8;
            assert_eq!(bytes[at], 1, "Dormand-Prince");
            let field =
                |i: usize| f64::from_le_bytes(bytes[at + 1 + 8 * i..][..8].try_into().unwrap());
            assert!(
                field(2) > 0.0 && field(3) != 1e-4,
                "h {}, error {}",
                field(2),
                field(3)
            );
        }
        let original = coarse_run(&f, 5, 7);

        assert_eq!(f.set_state(s), fmi2OK);
        assert!(
            coarse_run(&f, 5, 7) == original,
            "{solver}: SetFMUstate replay"
        );

        let g = pendulum("coarse2");
        let mut s2 = g.restore(&bytes);
        assert!(
            coarse_run(&g, 5, 7) == original,
            "{solver}: deserialized replay"
        );
        assert_eq!(f.free_state(&mut s), fmi2OK);
        assert_eq!(g.free_state(&mut s2), fmi2OK);
        assert!(f.errors().is_empty() && g.errors().is_empty());
    }
}
