//! Writes the checked-in seed corpus: `cargo run --example make_seeds` (from
//! fuzz/) rewrites seeds/deserialize/*, seeds/call_sequence2/*,
//! seeds/call_sequence3/* and seeds/state_fields/*.

use fmu_fuzz::calls2::Op;
use fmu_fuzz::calls3::{self, Op as Op3, vr3};
use fmu_fuzz::*;
use std::path::Path;

fn write(dir: &Path, name: &str, bytes: &[u8]) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join(format!("seed-{name}")), bytes).unwrap();
}

/// An FMU-state round trip in either version's opcodes: GetFMUState into
/// slot 1, a full serialization of slot 1 into the blob, and the blob
/// deserialized (no flips, length and checksum fixed) into slot 2.
fn round_trip(get: u8, serialize: u8, deserialize: u8) -> Vec<u8> {
    vec![get, 1, serialize, 13, deserialize, 0x42, 0]
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("seeds");
    // deserialize: flags byte + a valid blob of each interface and stage.
    let d = root.join("deserialize");
    for (me, iface) in [(0u8, fmi2CoSimulation), (1, fmi2ModelExchange)] {
        for stage in 0..4u8 {
            let f = instance(iface, false, false);
            let t = 1e-3;
            let force = vr("F");
            // SAFETY: live instance; one-element arrays.
            unsafe {
                if stage >= 1 {
                    api::fmi2SetupExperiment(f.c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
                    api::fmi2EnterInitializationMode(f.c);
                }
                if stage >= 2 {
                    api::fmi2ExitInitializationMode(f.c);
                    if f.is_me() {
                        let mut info = std::mem::zeroed::<fmi2EventInfo>();
                        api::fmi2NewDiscreteStates(f.c, &mut info);
                        api::fmi2EnterContinuousTimeMode(f.c);
                    }
                }
                if stage >= 3 {
                    api::fmi2SetReal(f.c, &force, 1, &1000.0);
                    if f.is_me() {
                        api::fmi2SetTime(f.c, t);
                    } else {
                        api::fmi2DoStep(f.c, 0.0, t, fmi2False);
                    }
                }
            }
            let blob = f.snapshot().unwrap();
            // flags: interface, fix nothing, new state, the same stage.
            let mut seed = vec![me | (stage << 5)];
            seed.extend_from_slice(&blob);
            write(
                &d,
                &format!("{}-stage{stage}", if me == 1 { "me" } else { "cs" }),
                &seed,
            );
        }
    }
    // call_sequence2: a few well-formed runs as op bytes.
    let c = root.join("call_sequence2");
    let op = |o: Op| o as u8;
    // CS: setup, init, a few steps, state round trip, reset.
    let cs = [
        vec![0u8],
        vec![op(Op::SetupExperiment), 0, 0, 0, 0],
        vec![op(Op::EnterInit), op(Op::ExitInit)],
        vec![op(Op::Step), 25, 0, op(Op::Step), 0, 1, op(Op::Step), 0, 2],
        vec![op(Op::GetFMUstate), 0, op(Op::SerializeFMUstate), 12], // slot 0, full serialize
        vec![
            op(Op::Step),
            0,
            3,
            op(Op::DeSerializeFMUstate),
            1,
            0,
            op(Op::SetFMUstate),
            1,
        ],
        vec![op(Op::DoStep), 0, 2, op(Op::DoStep), 1, 15],
        vec![op(Op::Status), 0x21, op(Op::Status), 0x33],
        vec![op(Op::Terminate), op(Op::Reset), op(Op::FreeFMUstate), 0],
    ]
    .concat();
    write(&c, "cs-run", &cs);
    // ME: init, event mode -> continuous time, states and derivatives.
    let me = [
        vec![1u8],
        vec![op(Op::SetupExperiment), 0, 0, 0, 0],
        vec![op(Op::EnterInit), op(Op::ExitInit)],
        vec![
            op(Op::NewDiscreteStates),
            0,
            op(Op::EnterContinuousTimeMode),
        ],
        vec![op(Op::GetContinuousStates), 4, 0],
        vec![op(Op::SetContinuousStates), 4, 0, 0, 2, 21, 0],
        vec![
            op(Op::GetDerivatives),
            4,
            0,
            op(Op::SetTime),
            1,
            op(Op::CompletedIntegratorStep),
            1,
        ],
        vec![op(Op::DirectionalDerivative), 2, 1, 0, 7, 8, 3, 6],
        round_trip(
            op(Op::GetFMUstate),
            op(Op::SerializeFMUstate),
            op(Op::DeSerializeFMUstate),
        ),
        vec![op(Op::EnterEventMode), op(Op::Terminate), op(Op::Reset)],
    ]
    .concat();
    write(&c, "me-run", &me);
    // Misuse: NULLs, bad values, debug logging on with the call log.
    let misuse = [
        vec![4u8],
        vec![op(Op::SetDebugLogging), 1, 3, 0, 6, 5, 0],
        vec![op(Op::SetReal), 3, 0, 1, 2, 3, 15, 16, 11],
        vec![op(Op::SetReal), 0, 0x83],
        vec![op(Op::GetReal), 2, 2, 0, 1],
        vec![op(Op::DoStep), 1, 0],
        vec![op(Op::SetupExperiment), 3, 15, 0, 13],
        vec![
            op(Op::EnterInit),
            op(Op::ExitInit),
            op(Op::DoStep),
            1,
            13,
            op(Op::DoStep),
            1,
            16,
        ],
        vec![
            op(Op::NullInstance),
            0,
            op(Op::SetFMUstate),
            0x80,
            op(Op::SerializeFMUstate),
            0,
        ],
    ]
    .concat();
    write(&c, "misuse", &misuse);
    call_sequence3(&root.join("call_sequence3"));
    state_fields(&root.join("state_fields"));
}

/// The FMI 3.0 seeds: well-formed runs of each interface and option set,
/// and a run of misuse.
fn call_sequence3(c: &Path) {
    let op = |o: Op3| o as u8;
    let v = |name: &str| {
        let r = vr3(name);
        assert!(r < 224 && r < calls3::n_vars3());
        r as u8
    };
    let (f, x, theta, phi) = (v("F"), v("x"), v("theta"), v("phi"));
    let init = vec![op(Op3::EnterInit), 0, 0, 0, 0, op(Op3::ExitInit)];
    // Co-Simulation, logging, the recording intermediate-update callback.
    let cs = [
        vec![0x18u8],
        init.clone(),
        vec![
            op(Op3::Step),
            25,
            0,
            op(Op3::Step),
            0,
            1,
            op(Op3::Step),
            0,
            2,
        ],
        vec![op(Op3::GetFMUState), 0, op(Op3::SerializeFMUState), 12],
        vec![
            op(Op3::Step),
            0,
            3,
            op(Op3::DeserializeFMUState),
            1,
            0,
            op(Op3::SetFMUState),
            1,
        ],
        vec![op(Op3::DoStep), 1, 2, 0, op(Op3::DoStep), 1, 15, 0],
        vec![op(Op3::GetFloat64), 0, 3, x, theta, phi],
        vec![op(Op3::GetInt64), 0, 2, x, f],
        vec![op(Op3::DirectionalDerivative), 2, 1, 0, 0, x, theta, f, 6],
        vec![op(Op3::AdjointDerivative), 1, 1, 0, 0, x, f, 6],
        vec![op(Op3::GetOutputDerivatives), 0, 1, x, 2, 0],
        vec![op(Op3::Terminate), op(Op3::Reset), op(Op3::FreeFMUState), 0],
    ]
    .concat();
    write(c, "cs-run", &cs);
    // Co-Simulation with eventModeUsed, earlyReturnAllowed and the callback.
    let mut events = [
        vec![0x1eu8],
        init.clone(),
        vec![op(Op3::UpdateDiscreteStates), 0, op(Op3::EnterStepMode)],
        vec![op(Op3::Step), 25, 1, op(Op3::Step), 25, 2],
        vec![op(Op3::EnterEventMode), op(Op3::UpdateDiscreteStates), 0],
        vec![op(Op3::EnterStepMode)],
    ]
    .concat();
    for _ in 0..8 {
        events.extend_from_slice(&[op(Op3::Step), 25, 3]);
    }
    events.extend_from_slice(&[op(Op3::EnterEventMode), op(Op3::UpdateDiscreteStates), 0]);
    events.extend_from_slice(&[op(Op3::Terminate), op(Op3::Reset)]);
    write(c, "cs-events", &events);
    // Model Exchange, logging: Event Mode, Continuous-Time Mode, Euler steps.
    let me = [
        vec![0x11u8],
        init.clone(),
        vec![
            op(Op3::UpdateDiscreteStates),
            0,
            op(Op3::EnterContinuousTimeMode),
        ],
        vec![
            op(Op3::Step),
            25,
            0,
            op(Op3::Step),
            25,
            1,
            op(Op3::Step),
            0,
            1,
        ],
        vec![
            op(Op3::GetContinuousStates),
            0,
            4,
            op(Op3::GetDerivatives),
            0,
            4,
        ],
        vec![
            op(Op3::GetEventIndicators),
            0,
            1,
            op(Op3::GetNominals),
            0,
            4,
        ],
        vec![op(Op3::GetNumbers), 0, op(Op3::GetNumbers), 1],
        vec![op(Op3::SetTime), 1, op(Op3::CompletedIntegratorStep), 1],
        vec![op(Op3::SetContinuousStates), 0, 4, 0, 2, 21, 0],
        vec![op(Op3::DirectionalDerivative), 2, 1, 0, 0, x, theta, f, 6],
        vec![op(Op3::EnterEventMode), op(Op3::UpdateDiscreteStates), 0],
        vec![op(Op3::EnterContinuousTimeMode)],
        round_trip(
            op(Op3::GetFMUState),
            op(Op3::SerializeFMUState),
            op(Op3::DeserializeFMUState),
        ),
        vec![op(Op3::Terminate), op(Op3::Reset)],
    ]
    .concat();
    write(c, "me-run", &me);
    // Misuse: out of order, NaN, wrong types, NULLs, what is not offered.
    let misuse = [
        vec![0x10u8],
        vec![op(Op3::DoStep), 1, 2, 0, op(Op3::ExitInit), op(Op3::Reset)],
        vec![op(Op3::SetFloat64), 0, 1, f, 15, op(Op3::Reset)],
        vec![op(Op3::SetDebugLogging), 1, 0, 3, 0, 5, 6],
        vec![op(Op3::GetInt32), 0, 1, x, op(Op3::GetBoolean), 0, 1, x],
        vec![op(Op3::GetString), 0, 1, x, op(Op3::OtherTypes), 6, 0, 1, x],
        vec![
            op(Op3::NotOffered),
            0,
            0,
            op(Op3::Reset),
            op(Op3::NotOffered),
            0,
            11,
        ],
        vec![op(Op3::NullInstance), 0, op(Op3::NullInstance), 4],
        vec![op(Op3::EnterInit), 1, 15, 15, 0, op(Op3::Reset)],
        init,
        vec![op(Op3::SetFloat64), 0x40, 1, 3, f, 25, 25, 25],
        vec![op(Op3::DoStep), 1, 15, 0, op(Op3::SetFMUState), 0x80],
        vec![
            op(Op3::Reset),
            op(Op3::EnterInit),
            0,
            0,
            0,
            0,
            op(Op3::ExitInit),
        ],
        vec![op(Op3::GetFMUState), 0, op(Op3::SerializeFMUState), 12],
        vec![op(Op3::DeserializeFMUState), 0x50, 0, 40],
        vec![op(Op3::DeserializeFMUState), 0x41, 2, 40, 0xff, 3, 0x00],
        vec![op(Op3::SetFMUState), 1, op(Op3::SetFMUState), 0],
    ]
    .concat();
    write(c, "misuse", &misuse);
}

/// state_fields: every base state (version, interface, stage, and Event
/// Mode for FMI 3.0 Co-Simulation), each with one edit and two steps after:
/// the time to -1e300 (field 4, an interesting real), the machine state to
/// 6 (FMI 3.0's Intermediate Update Mode), the last field negated, and
/// field 11 moved by an ulp.
fn state_fields(dir: &Path) {
    let edits: [(&str, &[u8]); 4] = [
        ("time-1e300", &[4, 0, 14]),
        ("machine", &[0, 6]),
        ("last-field-neg", &[255, 2]),
        ("fixed", &[11, 3, 3]),
    ];
    for v3 in [0u8, 1] {
        for me in [0u8, 1] {
            for stage in 0..4u8 {
                let event_modes: &[u8] = if v3 == 1 && me == 0 { &[0, 1] } else { &[0] };
                for &ev in event_modes {
                    let flags = v3 | (me << 1) | (stage << 2) | (ev << 4);
                    for (name, edit) in edits {
                        // One edit (bits 0..1 = 0), two steps (bits 2..3 = 1).
                        let mut seed = vec![flags, 0b0100];
                        seed.extend_from_slice(edit);
                        let base = format!(
                            "v{}-{}-stage{stage}{}",
                            if v3 == 1 { 3 } else { 2 },
                            if me == 1 { "me" } else { "cs" },
                            if ev == 1 { "-ev" } else { "" }
                        );
                        write(dir, &format!("{base}-{name}"), &seed);
                    }
                }
            }
        }
    }
}
