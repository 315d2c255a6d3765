//! The fuzz targets' seeds (fuzz/seeds/<target>/*) replayed through the
//! same harness functions the libFuzzer targets call (fuzz-harness/src/),
//! on the stable toolchain: each seed runs the target's invariants (no
//! panic, no non-finite value with OK, no Fatal or Pending, a refusal
//! changes nothing), and does what its name says it was written for
//! (fuzz/examples/make_seeds.rs): a valid state or a well-formed run is
//! accepted, misuse is refused. Without that, a change of the GUID or of the
//! state format would turn every seed into a refusal with the invariants
//! still holding. The fuzzing itself needs nightly (scripts/hardening).

use std::path::Path;

use fmu_fuzz::Outcome;

/// What a seed called `name` must have done, or why it did not.
type Expect = fn(&str, &Outcome) -> Result<(), String>;

fn replay(target: &str, run: fn(&[u8]) -> Outcome, expect: Expect) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/seeds")
        .join(target);
    let mut seeds: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    seeds.sort();
    assert!(!seeds.is_empty(), "no seeds in {}", dir.display());
    let failing: Vec<String> = seeds
        .iter()
        .filter_map(|seed| {
            let name = seed.file_name().unwrap().to_string_lossy().into_owned();
            let data = std::fs::read(seed).unwrap();
            match std::panic::catch_unwind(|| run(&data)) {
                Err(_) => Some(format!("{name}: panicked (printed above)")),
                Ok(outcome) => expect(&name, &outcome)
                    .err()
                    .map(|why| format!("{name}: {why}: {outcome:?}")),
            }
        })
        .collect();
    assert!(
        failing.is_empty(),
        "{target}: {} of {} seeds fail:\n{}",
        failing.len(),
        seeds.len(),
        failing.join("\n")
    );
}

/// `call` is among the accepted calls.
fn accepted(outcome: &Outcome, call: &str) -> Result<(), String> {
    match outcome.accepted.iter().any(|c| c == call) {
        true => Ok(()),
        false => Err(format!("{call} was not accepted")),
    }
}

/// A deserialize seed is a valid serialized state of each interface and
/// stage, fixed up in nothing: accepted.
fn valid_blob(_: &str, outcome: &Outcome) -> Result<(), String> {
    accepted(outcome, "fmi2DeSerializeFMUstate")?;
    match outcome.refused.is_empty() {
        true => Ok(()),
        false => Err("a refusal".into()),
    }
}

/// A call-sequence seed: a run (`*-run`, `*-events`) initializes and takes
/// its FMU-state round trip, if it has one, without a refusal of the
/// deserialization; `*-misuse` is refused somewhere.
fn call_sequence(name: &str, outcome: &Outcome) -> Result<(), String> {
    if name.ends_with("-misuse") {
        return match outcome.refused.is_empty() {
            true => Err("misuse, nothing refused".into()),
            false => Ok(()),
        };
    }
    accepted(outcome, "EnterInit")?;
    accepted(outcome, "ExitInit")?;
    let deserialize = |c: &String| c.eq_ignore_ascii_case("DeserializeFMUState");
    match outcome.refused.iter().find(|c| deserialize(c)) {
        Some(c) => Err(format!("{c} of the run's own state was refused")),
        None => Ok(()),
    }
}

/// A state_fields seed: the valid state it edits is accepted before the
/// edit; an FMI 3.0 state edited to Intermediate Update Mode (`-machine`),
/// where no FMU state can be taken (FMI 3.0.2, 4.2.1), is refused.
fn state_fields(name: &str, outcome: &Outcome) -> Result<(), String> {
    accepted(outcome, "state")?;
    let in_update_mode = name.starts_with("seed-v3-") && name.ends_with("-machine");
    if in_update_mode && outcome.accepted.iter().any(|c| c == "edited state") {
        return Err("a state in Intermediate Update Mode was accepted".into());
    }
    Ok(())
}

/// One test a fuzz target: its seeds' folder, the harness function it runs
/// and what each seed must do.
macro_rules! seed_tests {
    ($($test:ident: $target:literal => $run:path, $expect:expr;)*) => {
        $(
            #[test]
            fn $test() {
                replay($target, $run, $expect);
            }
        )*
    };
}

seed_tests! {
    deserialize_seeds: "deserialize" => fmu_fuzz::deser::run, valid_blob;
    call_sequence2_seeds: "call_sequence2" => fmu_fuzz::calls2::run, call_sequence;
    call_sequence3_seeds: "call_sequence3" => fmu_fuzz::calls3::run, call_sequence;
    state_fields_seeds: "state_fields" => fmu_fuzz::fields::run, state_fields;
}
