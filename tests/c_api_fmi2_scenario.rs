//! The whole C-API scenario in one binary, for the sanitizer and leak runs
//! of scripts/hardening (AddressSanitizer + LeakSanitizer, valgrind
//! memcheck): the tutorial's pulse run through the C API in both
//! interfaces, FMU states (get/set/serialize/deserialize, into new and
//! existing states), misuse with NULLs and bad values, reset, many
//! instances alive at once; and a memory-flatness check over 10,000
//! instance lifecycles.

mod common2;

use common2::*;
use fmi2Status::*;
use std::ptr;

/// The pulse run through Co-Simulation with a state round trip on the way.
fn cs_run(name: &str) -> Vec<[u64; 5]> {
    let f = PENDULUM.instance(name, fmi2CoSimulation, true);
    f.init();
    let first = f.pulse_run(0, 50);
    let mut st: fmi2FMUstate = ptr::null_mut();
    assert_eq!(f.get_state(&mut st), fmi2OK);
    let blob = f.serialize(st);
    let tail = f.pulse_run(50, 50);
    // Back to step 50 via the state, then via the deserialized blob.
    assert_eq!(f.set_state(st), fmi2OK);
    assert_eq!(f.pulse_run(50, 50), tail);
    let mut st2 = f.restore(&blob);
    assert_eq!(f.pulse_run(50, 50), tail);
    // Deserialize into an existing state, and get into an existing one.
    assert_eq!(f.deserialize(&blob, &mut st), fmi2OK);
    assert_eq!(f.get_state(&mut st2), fmi2OK);
    assert_eq!(f.free_state(&mut st), fmi2OK);
    assert_eq!(f.free_state(&mut st2), fmi2OK);
    assert!(st.is_null() && st2.is_null());
    let mut all = first;
    all.extend(tail);
    assert_eq!(f.terminate(), fmi2OK);
    all
}

#[test]
#[cfg_attr(miri, ignore)] // the recording logger is C, which Miri cannot run
fn tutorial_run_and_fmu_states_co_simulation() {
    let a = cs_run("cs-a");
    let b = cs_run("cs-b");
    assert_eq!(a, b, "two runs differ");
    let x = f64::from_bits(a[99][0]);
    assert!(x.is_finite() && x > 0.0, "x = {x}");
}

#[test]
#[cfg_attr(miri, ignore)] // the recording logger is C, which Miri cannot run
fn model_exchange_run_with_states() {
    let f = PENDULUM.instance("me", fmi2ModelExchange, true);
    f.init_with(None, 0.0, Some(1.0));
    assert_eq!(f.new_discrete_states().0, fmi2OK);
    assert_eq!(f.enter_continuous_time_mode(), fmi2OK);
    assert_eq!(f.set_real(&[vr("F")], &[PULSE]), fmi2OK);
    // Explicit Euler at 10 us through the C API for 10 ms.
    let dt = 1e-5;
    let mut st: fmi2FMUstate = ptr::null_mut();
    for k in 0..1000 {
        if k == 100 {
            assert_eq!(f.set_real(&[vr("F")], &[0.0]), fmi2OK);
        }
        if k == 500 {
            assert_eq!(f.get_state(&mut st), fmi2OK);
        }
        let x = f.continuous_states();
        let dx = f.derivatives();
        let next: Vec<f64> = x.iter().zip(dx).map(|(x, d)| x + dt * d).collect();
        assert_eq!(f.set_time((k + 1) as f64 * dt), fmi2OK);
        assert_eq!(f.set_continuous_states(&next), fmi2OK);
        let (s, event, term) = f.completed_integrator_step();
        assert_eq!((s, event, term), (fmi2OK, fmi2False, fmi2False));
    }
    let end = f.continuous_states();
    assert!(end.iter().all(|v| v.is_finite()));
    assert!(end[1] > 1.0, "v = {}", end[1]);
    let blob = f.serialize(st);
    let mut st2 = f.restore(&blob);
    assert_eq!(f.serialize_now(), blob);
    let dd = f.directional_derivative(&[vr("a")], &[vr("F")], &[1.0]);
    assert!(dd[0].is_finite() && dd[0] > 0.0);
    // A Co-Simulation step state is refused by an ME instance and changes nothing.
    let cs = pendulum("cs-for-me");
    cs.init();
    cs.pulse_run(0, 1); // stepComplete: a Co-Simulation state
    let cs_blob = cs.serialize_now();
    let before = f.serialize_now();
    let mut st3: fmi2FMUstate = ptr::null_mut();
    assert_eq!(f.deserialize(&cs_blob, &mut st3), fmi2Error);
    assert!(st3.is_null());
    assert_eq!(f.serialize_now(), before);
    assert_eq!(f.enter_event_mode(), fmi2OK);
    assert_eq!(f.terminate(), fmi2OK);
    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(f.free_state(&mut st), fmi2OK);
    assert_eq!(f.free_state(&mut st2), fmi2OK);
}

#[test]
#[cfg_attr(miri, ignore)] // the recording logger is C, which Miri cannot run
fn misuse_is_refused_and_changes_nothing() {
    let f = pendulum("misuse");
    f.init();
    f.pulse_run(0, 5);
    let before = f.serialize_now();
    let x = vr("x");
    let mut v = 0.0;
    // SAFETY (all calls): NULL or valid pointers with matching counts.
    unsafe {
        assert_eq!(api::fmi2GetReal(f.c, ptr::null(), 1, &mut v), fmi2Error);
        assert_eq!(api::fmi2GetReal(f.c, &x, 1, ptr::null_mut()), fmi2Error);
        assert_eq!(
            api::fmi2GetReal(f.c, ptr::null(), usize::MAX, ptr::null_mut()),
            fmi2Error
        );
        assert_eq!(api::fmi2SetReal(f.c, &x, 1, ptr::null()), fmi2Error);
        assert_eq!(
            api::fmi2SetReal(f.c, ptr::null(), 1 << 40, ptr::null()),
            fmi2Error
        );
        assert_eq!(api::fmi2GetFMUstate(f.c, ptr::null_mut()), fmi2Error);
        assert_eq!(api::fmi2SetFMUstate(f.c, ptr::null_mut()), fmi2Error);
        assert_eq!(api::fmi2FreeFMUstate(f.c, ptr::null_mut()), fmi2OK);
        let mut size = 0;
        assert_eq!(
            api::fmi2SerializedFMUstateSize(f.c, ptr::null_mut(), &mut size),
            fmi2Error
        );
        let mut st: fmi2FMUstate = ptr::null_mut();
        assert_eq!(
            api::fmi2DeSerializeFMUstate(f.c, ptr::null(), 100, &mut st),
            fmi2Error
        );
        assert_eq!(
            api::fmi2DeSerializeFMUstate(f.c, ptr::null(), 0, &mut st),
            fmi2Error
        );
        assert!(st.is_null());
        assert_eq!(
            api::fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, ptr::null_mut()),
            fmi2Error
        );
        assert_eq!(
            api::fmi2SetDebugLogging(f.c, fmi2True, 1, ptr::null()),
            fmi2Error
        );
        let bogus = [c"logNothing".as_ptr()];
        assert_eq!(
            api::fmi2SetDebugLogging(f.c, fmi2True, 1, bogus.as_ptr()),
            fmi2Error
        );
        // NULL instance everywhere it matters.
        assert_eq!(
            api::fmi2DoStep(ptr::null_mut(), 0.0, H, fmi2False),
            fmi2Error
        );
        assert_eq!(api::fmi2Reset(ptr::null_mut()), fmi2Error);
        api::fmi2FreeInstance(ptr::null_mut());
        // Instantiate refusals return NULL and leak nothing.
        let guid = PENDULUM.guid();
        let log = Box::new(Log::default());
        let cb = callbacks(&log);
        assert!(
            api::fmi2Instantiate(
                ptr::null(),
                fmi2CoSimulation,
                guid.as_ptr(),
                ptr::null(),
                &cb,
                0,
                0
            )
            .is_null()
        );
        assert!(
            api::fmi2Instantiate(c"n".as_ptr(), 7, guid.as_ptr(), ptr::null(), &cb, 0, 0).is_null()
        );
        assert!(
            api::fmi2Instantiate(
                c"n".as_ptr(),
                fmi2CoSimulation,
                c"{bad}".as_ptr(),
                ptr::null(),
                &cb,
                0,
                0
            )
            .is_null()
        );
        assert!(
            api::fmi2Instantiate(
                c"n".as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                ptr::null(),
                ptr::null(),
                0,
                0
            )
            .is_null()
        );
    }
    // Bad values.
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(f.set_real(&[vr("F")], &[bad]), fmi2Error);
        assert_eq!(f.set_real(&[vr("F"), vr("F")], &[1.0, bad]), fmi2Error);
    }
    assert_eq!(f.set_real(&[9999], &[1.0]), fmi2Error);
    assert_eq!(f.set_real(&[vr("M")], &[1.0]), fmi2Error); // fixed after init
    let t = f.real("time");
    for h in [0.0, -H, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(f.do_step(t, h), fmi2Error, "h = {h}");
    }
    assert_eq!(f.do_step(t + 1.0, H), fmi2Error);
    assert_eq!(f.do_step(f64::NAN, H), fmi2Error);
    assert_eq!(f.enter_init(), fmi2Error);
    assert_eq!(f.set_continuous_states(&[0.0; 4]), fmi2Error); // ME function on CS
    // Corrupt blobs: every truncation and some bit flips of a valid one.
    let mut rng = Rng(0x1234_5678);
    for n in 0..before.len() {
        let mut st: fmi2FMUstate = ptr::null_mut();
        assert_eq!(f.deserialize(&before[..n], &mut st), fmi2Error);
        assert!(st.is_null());
    }
    for _ in 0..200 {
        let mut b = before.clone();
        let i = rng.next_u64() as usize % b.len();
        b[i] ^= 1 << (rng.next_u64() % 8);
        let mut st: fmi2FMUstate = ptr::null_mut();
        assert_eq!(f.deserialize(&b, &mut st), fmi2Error);
    }
    assert_eq!(
        f.serialize_now(),
        before,
        "a refused call changed the instance"
    );
    assert!(!f.errors().is_empty());
    // Reset, and run again from scratch.
    assert_eq!(f.reset(), fmi2OK);
    f.init();
    f.pulse_run(0, 5);
    assert_eq!(f.serialize_now(), before);
}

#[test]
#[cfg_attr(miri, ignore)] // the recording logger is C, which Miri cannot run
fn many_instances_alive_at_once() {
    let n = 64;
    let fmus: Vec<Fmu> = (0..n)
        .map(|i| {
            if i % 3 == 0 {
                pendulum_me(&format!("me{i}"))
            } else {
                pendulum(&format!("cs{i}"))
            }
        })
        .collect();
    let mut states = Vec::new();
    for (i, f) in fmus.iter().enumerate() {
        f.init();
        if i % 3 != 0 {
            f.pulse_run(0, 20);
        }
        let mut st: fmi2FMUstate = ptr::null_mut();
        assert_eq!(f.get_state(&mut st), fmi2OK);
        states.push(st);
    }
    // Every second instance is freed while the others live on.
    let (keep, drop_): (Vec<_>, Vec<_>) = fmus
        .into_iter()
        .zip(states)
        .enumerate()
        .partition(|(i, _)| i % 2 == 0);
    for (_, (f, mut st)) in drop_ {
        assert_eq!(f.free_state(&mut st), fmi2OK);
    }
    for (i, (f, mut st)) in keep {
        if i % 3 != 0 {
            f.pulse_run(20, 20);
            assert_eq!(f.set_state(st), fmi2OK);
        }
        assert_eq!(f.free_state(&mut st), fmi2OK);
    }
}

/// Resident set size in bytes, from /proc/self/statm.
fn rss() -> usize {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: usize = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4096
}

fn lifecycle(i: usize) {
    let f = pendulum(if i % 2 == 0 { "cycle-a" } else { "cycle-b" });
    f.init_with(Some(1e-6), 0.0, Some(1.0));
    for k in 0..3 {
        assert_eq!(f.pulse_step(k), fmi2OK);
    }
    if i % 10 == 0 {
        let blob = f.serialize_now();
        let mut st: fmi2FMUstate = ptr::null_mut();
        assert_eq!(f.deserialize(&blob, &mut st), fmi2OK);
        assert_eq!(f.free_state(&mut st), fmi2OK);
        assert_eq!(f.do_step(f.real("time") + 1.0, H), fmi2Error); // logs
    }
}

/// 10,000 instantiate/setup/init/step/free cycles leave the memory flat.
/// (Not meaningful under a sanitizer or valgrind, which keep freed memory in
/// quarantine: scripts/hardening skips it there by its exact name, and runs
/// it alone, requiring that exactly this test ran.)
#[test]
#[cfg_attr(miri, ignore)]
fn ten_thousand_lifecycles_leave_memory_flat() {
    for i in 0..1000 {
        lifecycle(i);
    }
    let after_1k = rss();
    for i in 1000..10_000 {
        lifecycle(i);
    }
    let after_10k = rss();
    let growth = after_10k.saturating_sub(after_1k);
    eprintln!("RSS after 1,000 cycles {after_1k} B, after 10,000 {after_10k} B, growth {growth} B");
    assert!(
        growth < 256 * 1024,
        "RSS grew by {growth} bytes over 9,000 cycles"
    );
}

/// The FFI layer under Miri: the exported functions called through the
/// rlib with a NULL logger (Miri cannot run the harness's logger, which is
/// C): instantiate, setup, init, a few steps, FMU state get/set,
/// serialize/deserialize, misuse with NULLs, free. Also runs natively.
#[test]
fn ffi_smoke_null_logger() {
    let guid = PENDULUM.guid();
    let cb = fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: ptr::null_mut(),
    };
    for fmu_type in [fmi2CoSimulation, fmi2ModelExchange] {
        // SAFETY (all calls): valid or NULL pointers with matching counts;
        // states passed back are live.
        unsafe {
            let c = api::fmi2Instantiate(
                c"miri".as_ptr(),
                fmu_type,
                guid.as_ptr(),
                ptr::null(),
                &cb,
                fmi2False,
                fmi2True,
            );
            assert!(!c.is_null());
            assert_eq!(
                api::fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                fmi2OK
            );
            assert_eq!(api::fmi2EnterInitializationMode(c), fmi2OK);
            assert_eq!(api::fmi2ExitInitializationMode(c), fmi2OK);
            let force = vr("F");
            assert_eq!(api::fmi2SetReal(c, &force, 1, &PULSE), fmi2OK);
            if fmu_type == fmi2CoSimulation {
                for k in 0..3 {
                    assert_eq!(api::fmi2DoStep(c, k as f64 * H, H, fmi2False), fmi2OK);
                }
            } else {
                let mut info = poisoned_event_info();
                assert_eq!(api::fmi2NewDiscreteStates(c, &mut info), fmi2OK);
                assert_eq!(api::fmi2EnterContinuousTimeMode(c), fmi2OK);
                let mut dx = [0.0; 4];
                assert_eq!(api::fmi2GetDerivatives(c, dx.as_mut_ptr(), 4), fmi2OK);
                assert!(dx[1] > 0.0);
                assert_eq!(api::fmi2SetTime(c, H), fmi2OK);
            }
            let vrs = [vr("x"), vr("v"), vr("theta"), vr("omega"), vr("phi")];
            let mut out = [f64::NAN; 5];
            assert_eq!(
                api::fmi2GetReal(c, vrs.as_ptr(), 5, out.as_mut_ptr()),
                fmi2OK
            );
            assert!(out.iter().all(|v| v.is_finite()));
            let mut st: fmi2FMUstate = ptr::null_mut();
            assert_eq!(api::fmi2GetFMUstate(c, &mut st), fmi2OK);
            let mut size = 0;
            assert_eq!(api::fmi2SerializedFMUstateSize(c, st, &mut size), fmi2OK);
            let mut blob = vec![0u8; size];
            assert_eq!(
                api::fmi2SerializeFMUstate(c, st, blob.as_mut_ptr().cast(), size),
                fmi2OK
            );
            let mut st2: fmi2FMUstate = ptr::null_mut();
            assert_eq!(
                api::fmi2DeSerializeFMUstate(c, blob.as_ptr().cast(), size, &mut st2),
                fmi2OK
            );
            assert_eq!(
                api::fmi2DeSerializeFMUstate(c, blob.as_ptr().cast(), size, &mut st),
                fmi2OK
            );
            blob[40] ^= 1;
            let mut st3: fmi2FMUstate = ptr::null_mut();
            assert_eq!(
                api::fmi2DeSerializeFMUstate(c, blob.as_ptr().cast(), size, &mut st3),
                fmi2Error
            );
            assert!(st3.is_null());
            assert_eq!(api::fmi2SetFMUstate(c, st2), fmi2OK);
            assert_eq!(
                api::fmi2GetReal(c, ptr::null(), 5, out.as_mut_ptr()),
                fmi2Error
            );
            assert_eq!(api::fmi2GetFMUstate(c, ptr::null_mut()), fmi2Error);
            assert_eq!(api::fmi2FreeFMUstate(c, &mut st), fmi2OK);
            assert_eq!(api::fmi2FreeFMUstate(c, &mut st2), fmi2OK);
            assert_eq!(api::fmi2Reset(c), fmi2OK);
            api::fmi2FreeInstance(c);
        }
    }
}
