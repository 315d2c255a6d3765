//! The two builds the benchmark compares, each packaged by its own
//! build-fmu and loaded from its `.fmu` as an importer loads it (the
//! shared library `dlopen`ed from `binaries/linux64`, the model description
//! read from the archive):
//!
//! - this tree, built into `target/bench/current`;
//! - the baseline, [`COMMIT`], the last commit with the landing scheme,
//!   unpacked from git into `target/bench/<commit>/src` and built there
//!   once (its own lock file), with a program that counts its right-hand
//!   sides.
//!
//! Each is built by a cargo of its own, in its own target directory, so that
//! the cargo running the benchmark keeps its lock.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use fmu_test_support::harness::SharedLibrary;
use fmu_test_support::harness::fmi2::{Fmi2Functions, LoadedFmu};

/// The last commit with the landing scheme (every step shortened to land on
/// the communication point).
pub const COMMIT: &str = "3f09d6f";

/// One build's two FMUs.
#[derive(Clone, Copy)]
pub struct Build {
    pub name: &'static str,
    pub pendulum: &'static LoadedFmu,
    pub controller: &'static LoadedFmu,
}

/// Runs `cmd`; its stdout, or an error naming it.
fn run(cmd: &mut Command) -> Result<Vec<u8>, String> {
    let out = cmd
        .stderr(Stdio::inherit())
        .output()
        .map_err(|e| format!("{cmd:?}: {e}"))?;
    if !out.status.success() {
        return Err(format!("{cmd:?}: {}", out.status));
    }
    Ok(out.stdout)
}

fn io(what: &Path) -> impl Fn(std::io::Error) -> String + '_ {
    move |e| format!("{}: {e}", what.display())
}

/// Packages the FMUs of the tree `src` with its build-fmu into
/// `target/fmu`, `target` its own; with `examples`, builds those too.
fn package(src: &Path, target: &Path, examples: &[&str]) -> Result<(), String> {
    eprintln!(
        "building the FMUs of {} into {}",
        src.display(),
        target.display()
    );
    run(Command::new(env!("CARGO"))
        .current_dir(src)
        .env("CARGO_TARGET_DIR", target)
        .args(["run", "--release", "--quiet", "-p", "build-fmu"]))?;
    for example in examples {
        run(Command::new(env!("CARGO"))
            .current_dir(src)
            .env("CARGO_TARGET_DIR", target)
            .args(["build", "--release", "--quiet", "--example", example]))?;
    }
    Ok(())
}

/// The baseline's sources, unpacked from git once, with the counting
/// program added.
fn unpack_baseline(repo: &Path, src: &Path) -> Result<(), String> {
    unpack(repo, COMMIT, src)?;
    let examples = src.join("examples");
    std::fs::create_dir_all(&examples).map_err(io(&examples))?;
    let path = examples.join("rhs_count.rs");
    std::fs::write(&path, include_str!("baseline_rhs_count.rs")).map_err(io(&path))
}

/// The sources of `commit`, unpacked from git into `src` once.
fn unpack(repo: &Path, commit: &str, src: &Path) -> Result<(), String> {
    if src.join("Cargo.toml").exists() {
        return Ok(());
    }
    std::fs::create_dir_all(src).map_err(io(src))?;
    let tar =
        run(Command::new("git")
            .arg("-C")
            .arg(repo)
            .args(["archive", "--format=tar", commit]))?;
    let mut untar = Command::new("tar")
        .arg("-x")
        .arg("-C")
        .arg(src)
        .stdin(Stdio::piped())
        .spawn()
        .map_err(|e| format!("tar: {e}"))?;
    let mut stdin = untar.stdin.take().expect("piped");
    stdin.write_all(&tar).map_err(|e| format!("tar: {e}"))?;
    drop(stdin);
    if !untar.wait().map_err(|e| format!("tar: {e}"))?.success() {
        return Err("tar -x failed".into());
    }
    Ok(())
}

/// The FMU `fmu` as an importer loads it: its Linux binary extracted to
/// `unpacked` and `dlopen`ed, its model description.
fn load(fmu: &Path, unpacked: &Path) -> Result<&'static LoadedFmu, String> {
    let file = std::fs::File::open(fmu).map_err(io(fmu))?;
    let mut archive = zip::ZipArchive::new(file).map_err(|e| format!("{}: {e}", fmu.display()))?;
    let mut read = |name: &str| -> Result<Vec<u8>, String> {
        let mut entry = archive
            .by_name(name)
            .map_err(|e| format!("{}: {name}: {e}", fmu.display()))?;
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).map_err(io(fmu))?;
        Ok(bytes)
    };
    let xml = String::from_utf8(read("modelDescription.xml")?).map_err(|e| e.to_string())?;
    let id = fmu.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
    let binary = read(&format!("binaries/linux64/{id}.so"))?;
    std::fs::create_dir_all(unpacked).map_err(io(unpacked))?;
    let so = unpacked.join(format!("{id}.so"));
    std::fs::write(&so, binary).map_err(io(&so))?;
    let library = Box::leak(Box::new(SharedLibrary::open(&so)?));
    let functions = Fmi2Functions::of_library(library)?;
    Ok(Box::leak(Box::new(LoadedFmu::new(functions, &xml))))
}

/// A build's two FMUs, loaded from `target/fmu`.
fn loaded(name: &'static str, target: &Path) -> Result<Build, String> {
    let (fmus, unpacked) = (target.join("fmu"), target.join("unpacked"));
    Ok(Build {
        name,
        pendulum: load(&fmus.join("InvertedPendulum.fmu"), &unpacked)?,
        controller: load(&fmus.join("StateFeedback.fmu"), &unpacked)?,
    })
}

fn bench_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench")
}

/// This tree's FMUs, built afresh (incrementally).
pub fn current() -> Result<Build, String> {
    let target = bench_dir().join("current");
    package(Path::new(env!("CARGO_MANIFEST_DIR")), &target, &[])?;
    loaded("stepping across (this tree)", &target)
}

/// The FMUs of this repository's commit `commit` (unpacked from git and
/// built once, into `target/bench/<commit>`), named `name` (for the
/// work-precision benchmark).
#[allow(dead_code)]
pub fn at_commit(commit: &str, name: &'static str) -> Result<Build, String> {
    let dir = bench_dir().join(commit);
    let (src, target) = (dir.join("src"), dir.join("target"));
    unpack(Path::new(env!("CARGO_MANIFEST_DIR")), commit, &src)?;
    package(&src, &target, &[])?;
    loaded(name, &target)
}

/// The baseline's FMUs and its counter of right-hand sides (built once;
/// later runs find cargo's work done).
pub struct Baseline {
    pub build: Build,
    rhs_count: PathBuf,
}

impl Baseline {
    /// Builds (once) and loads the baseline; `Err` when git, the commit or
    /// the build is not there (a shallow clone).
    pub fn load() -> Result<Self, String> {
        let dir = bench_dir().join(COMMIT);
        let (src, target) = (dir.join("src"), dir.join("target"));
        unpack_baseline(Path::new(env!("CARGO_MANIFEST_DIR")), &src)?;
        package(&src, &target, &["rhs_count"])?;
        Ok(Self {
            build: loaded("landing (baseline)", &target)?,
            rhs_count: target.join("release/examples/rhs_count"),
        })
    }

    /// The baseline's right-hand sides for a run of one step of `h0` s with
    /// F = `f0`, then `n` steps of `h` s with F = `f1`, and the bits of x and
    /// theta at its end.
    pub fn rhs_count(
        &self,
        f0: f64,
        h0: f64,
        f1: f64,
        h: f64,
        n: usize,
    ) -> Result<(u64, [u64; 2]), String> {
        let args = [f0, h0, f1, h, n as f64].map(|v| v.to_string());
        let out = run(Command::new(&self.rhs_count).args(args))?;
        let out = String::from_utf8_lossy(&out);
        let w: Vec<&str> = out.split_whitespace().collect();
        let num = |i: usize| -> Result<u64, String> {
            w.get(i)
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| format!("rhs_count printed {out:?}"))
        };
        Ok((num(1)?, [num(3)?, num(5)?]))
    }
}
