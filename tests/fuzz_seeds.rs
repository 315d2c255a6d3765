//! The fuzz targets' seeds (fuzz/seeds/<target>/*) replayed through the
//! same harness functions the libFuzzer targets call (fuzz/src/), on the
//! stable toolchain: each seed runs the target's invariants (no panic, no
//! non-finite value with OK, no Fatal or Pending, a refusal changes
//! nothing). The fuzzing itself needs nightly (scripts/hardening).

use std::path::Path;

fn replay(target: &str, run: fn(&[u8])) {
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
        .filter(|seed| {
            let data = std::fs::read(seed).unwrap();
            std::panic::catch_unwind(|| run(&data)).is_err()
        })
        .map(|seed| seed.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert!(
        failing.is_empty(),
        "{target}: {} of {} seeds fail (the panics are printed above): {failing:?}",
        failing.len(),
        seeds.len()
    );
}

/// One test a fuzz target: its seeds' folder and the harness function it runs.
macro_rules! seed_tests {
    ($($test:ident: $target:literal => $run:path;)*) => {
        $(
            #[test]
            fn $test() {
                replay($target, $run);
            }
        )*
    };
}

seed_tests! {
    deserialize_seeds: "deserialize" => fmu_fuzz::deser::run;
    call_sequence2_seeds: "call_sequence2" => fmu_fuzz::calls2::run;
    call_sequence3_seeds: "call_sequence3" => fmu_fuzz::calls3::run;
    state_fields_seeds: "state_fields" => fmu_fuzz::fields::run;
}
