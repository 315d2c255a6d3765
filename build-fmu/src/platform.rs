//! The platforms an FMU can carry a binary for, and the building of their
//! libraries, the same for both FMI versions. Adding one is a row in
//! [`PLATFORMS`], a row in each version's folder table
//! ([`fmi2::FOLDERS`](crate::fmi2::FOLDERS), [`fmi3::TUPLES`](crate::fmi3::TUPLES)),
//! and the Rust target with its linker on the build machine.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::FmuSpec;

/// One binary platform.
pub struct Platform {
    /// Rust target triple.
    pub triple: &'static str,
    /// Cargo's file name prefix and extension of a cdylib on that platform.
    pub lib_prefix: &'static str,
    pub extension: &'static str,
    /// macOS only: the oldest macOS the library loads on (`MACOSX_DEPLOYMENT_TARGET`,
    /// which rustc writes into LC_BUILD_VERSION).
    pub macos_min: Option<&'static str>,
}

pub const PLATFORMS: &[Platform] = &[
    Platform {
        triple: "x86_64-unknown-linux-gnu",
        lib_prefix: "lib",
        extension: "so",
        macos_min: None,
    },
    Platform {
        triple: "x86_64-pc-windows-gnu",
        lib_prefix: "",
        extension: "dll",
        macos_min: None,
    },
    Platform {
        triple: "x86_64-pc-windows-msvc",
        lib_prefix: "",
        extension: "dll",
        macos_min: None,
    },
    Platform {
        triple: "x86_64-apple-darwin",
        lib_prefix: "lib",
        extension: "dylib",
        // macOS 10.13 High Sierra (Rust's std runs on 10.12 and later).
        macos_min: Some("10.13"),
    },
    Platform {
        triple: "aarch64-unknown-linux-gnu",
        lib_prefix: "lib",
        extension: "so",
        macos_min: None,
    },
    Platform {
        triple: "aarch64-apple-darwin",
        lib_prefix: "lib",
        extension: "dylib",
        // macOS 11 Big Sur: the first on Apple Silicon.
        macos_min: Some("11.0"),
    },
];

/// The folder of `triple` in a version's `table` of (Rust target triple,
/// folder under `binaries/`); `what` names the table's folders in the error.
pub fn lookup(
    table: &'static [(&str, &str)],
    triple: &str,
    what: &str,
) -> Result<&'static str, String> {
    table
        .iter()
        .find(|(t, _)| *t == triple)
        .map(|(_, folder)| *folder)
        .ok_or_else(|| {
            let known: Vec<_> = table.iter().map(|(t, _)| *t).collect();
            format!(
                "no {what} is known for target {triple} (known: {})",
                known.join(", ")
            )
        })
}

/// The platform of the Rust target `triple`.
pub fn by_triple(triple: &str) -> Result<&'static Platform, String> {
    PLATFORMS
        .iter()
        .find(|p| p.triple == triple)
        .ok_or_else(|| {
            let known: Vec<_> = PLATFORMS.iter().map(|p| p.triple).collect();
            format!(
                "no FMI platform is known for target {triple} (known: {})",
                known.join(", ")
            )
        })
}

/// The platform of the machine running this.
pub fn host() -> Result<&'static Platform, String> {
    let triple = match (std::env::consts::ARCH, std::env::consts::OS) {
        ("x86_64", "linux") => "x86_64-unknown-linux-gnu",
        ("x86_64", "windows") => "x86_64-pc-windows-msvc",
        ("x86_64", "macos") => "x86_64-apple-darwin",
        ("aarch64", "linux") => "aarch64-unknown-linux-gnu",
        ("aarch64", "macos") => "aarch64-apple-darwin",
        (arch, os) => {
            return Err(format!(
                "no FMI platform is known for {arch}-{os}; pass --target"
            ));
        }
    };
    by_triple(triple)
}

/// Builds the FMU's cdylib for `platform` in release mode and returns its path.
pub fn build_library(
    root: &Path,
    target_dir: &Path,
    fmu: &FmuSpec,
    platform: &Platform,
) -> Result<PathBuf, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let is_host = host().is_ok_and(|h| h.triple == platform.triple);
    let mut cmd = Command::new(cargo);
    // macOS: `cargo rustc`, whose flags after `--` reach the FMU's own crate only.
    let subcommand = if platform.macos_min.is_some() {
        "rustc"
    } else {
        "build"
    };
    cmd.current_dir(root)
        .args([subcommand, "--release", "--lib", "-p", &fmu.package]);
    if !is_host {
        cmd.args(["--target", platform.triple]);
    }
    if let Some(min) = platform.macos_min {
        cmd.env("MACOSX_DEPLOYMENT_TARGET", min)
            .arg("--")
            .args(macos_link_args(fmu, platform));
    }
    let status = cmd.status().map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        let hint = if platform.macos_min.is_some() && !cfg!(target_os = "macos") {
            " (the linker and SDK stub: run scripts/macos-toolchain.sh and export the \
             NAME=value lines it prints)"
        } else {
            ""
        };
        return Err(format!(
            "cargo build of {} for {} failed{hint}",
            fmu.package, platform.triple
        ));
    }
    let dir = if is_host {
        target_dir.join("release")
    } else {
        target_dir.join(platform.triple).join("release")
    };
    let lib = dir.join(format!(
        "{}{}.{}",
        platform.lib_prefix, fmu.lib_name, platform.extension
    ));
    if !lib.is_file() {
        return Err(format!("{} was not built", lib.display()));
    }
    Ok(lib)
}

/// rustc's flags for a macOS library. The install name (LC_ID_DYLIB) is the
/// archive's file name, relative, instead of the build path. Off a Mac,
/// rustc drives LLVM's ld64.lld itself (named by `CARGO_TARGET_<TRIPLE>_LINKER`,
/// the SDK stub in SDKROOT: scripts/macos-toolchain.sh), which, unlike zig's
/// linker, honours the list of exports rustc gives it: the FMI functions only.
/// On a Mac, Apple's linker behind cc does the same (not tried: no Mac here).
fn macos_link_args(fmu: &FmuSpec, platform: &Platform) -> Vec<String> {
    let install_name = format!("@rpath/{}.{}", fmu.model_identifier, platform.extension);
    let args = if cfg!(target_os = "macos") {
        vec![format!("link-arg=-Wl,-install_name,{install_name}")]
    } else {
        vec![
            "linker-flavor=ld64.lld".to_owned(),
            "link-arg=-install_name".to_owned(),
            format!("link-arg={install_name}"),
        ]
    };
    args.into_iter()
        .flat_map(|a| ["-C".to_owned(), a])
        .collect()
}

/// Runs the FMU package's describe example (built for this machine) and
/// returns what it prints, as text.
pub fn describe(root: &Path, fmu: &FmuSpec, args: &[&str]) -> Result<String, String> {
    String::from_utf8(describe_bytes(root, fmu, args)?)
        .map_err(|e| format!("{}: output is not UTF-8: {e}", fmu.describe))
}

/// The same, as bytes. In the dev profile: what it prints does not depend on
/// optimization (Rust does no fast-math: the same bits either way), and it
/// builds much faster than with the release profile's fat LTO.
pub fn describe_bytes(root: &Path, fmu: &FmuSpec, args: &[&str]) -> Result<Vec<u8>, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(root)
        .args([
            "run",
            "--quiet",
            "-p",
            &fmu.package,
            "--example",
            &fmu.describe,
            "--",
        ])
        .args(args)
        .output()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "{} {}: {}",
            fmu.describe,
            args.join(" "),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    Ok(out.stdout)
}
