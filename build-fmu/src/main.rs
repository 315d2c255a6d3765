//! `build-fmu`: builds each FMU's shared library and packages it with its
//! `modelDescription.xml` and documentation into `target/fmu/<id>.fmu`
//! ([`fmi2`]) and `target/fmu/fmi3/<id>.fmu` ([`fmi3`], the same binary), then
//! packs the closed-loop system (`systems/ClosedLoop/SystemStructure.ssd`
//! with both FMUs) into `target/fmu/ClosedLoop.ssp`.
//!
//! ```text
//! cargo run --release -p build-fmu [-- --target <rust-triple>]... [--out DIR]
//! ```
//!
//! Without `--target` the binary for this machine is built. Each `--target`
//! adds that platform's binary to the same archive (see [`platform::PLATFORMS`]).
//!
//! The FMUs are the workspace's packages with a `[package.metadata.fmu]`
//! table ([`workspace`]); adding a model adds no line here.

mod cross_check;
mod fmi2;
mod fmi3;
mod package;
mod platform;
mod universal;
mod workspace;

use std::path::PathBuf;
use std::process::ExitCode;

pub use workspace::FmuSpec;

/// SSP systems: (name, folder with `SystemStructure.ssd`, FMUs it uses).
const SYSTEMS: &[(&str, &str, &[&str])] = &[(
    "ClosedLoop",
    "systems/ClosedLoop",
    &["InvertedPendulum", "StateFeedback"],
)];

fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(PathBuf::from)
        .unwrap_or_default()
}

const USAGE: &str = "usage: build-fmu [--target <rust-triple>]... [--out DIR]";

/// The command line.
#[derive(Default)]
struct Args {
    /// Rust target triples; none: this machine's.
    targets: Vec<String>,
    /// Where the FMUs go; default `target/fmu`.
    out: Option<PathBuf>,
    help: bool,
}

fn parse_args() -> Result<Args, lexopt::Error> {
    use lexopt::prelude::*;
    let mut args = Args::default();
    let mut parser = lexopt::Parser::from_env();
    while let Some(arg) = parser.next()? {
        match arg {
            Long("target") => args.targets.push(parser.value()?.string()?),
            Long("out") => args.out = Some(PathBuf::from(parser.value()?)),
            Short('h') | Long("help") => args.help = true,
            _ => return Err(arg.unexpected()),
        }
    }
    Ok(args)
}

fn run() -> Result<(), String> {
    let Args { targets, out, help } = parse_args().map_err(|e| format!("{e} ({USAGE})"))?;
    if help {
        println!("{USAGE}");
        return Ok(());
    }
    let root = workspace_root();
    let target_dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let out_dir = out.unwrap_or_else(|| target_dir.join("fmu"));
    let platforms = if targets.is_empty() {
        vec![platform::host()?]
    } else {
        targets
            .iter()
            .map(|t| platform::by_triple(t))
            .collect::<Result<_, _>>()?
    };
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let date = package::generation_date_and_time()?;
    for fmu in &workspace::fmus(&root)? {
        let xml = platform::describe(&root, fmu, &["xml", &date])?;
        let html = platform::describe(&root, fmu, &["html"])?;
        let mut extra = vec![("documentation/index.html".to_owned(), html.into_bytes())];
        // A model without a picture prints none.
        let png = platform::describe_bytes(&root, fmu, &["png"])?;
        if !png.is_empty() {
            extra.push(("model.png".to_owned(), png));
        }
        let reference = reference_files(&root, fmu)?;
        if !reference.is_empty() {
            extra.extend(cross_check::fmi_ls_ref(&fmu.model_identifier, &reference));
        }
        let mut binaries = Vec::new();
        for &p in &platforms {
            let lib = platform::build_library(&root, &target_dir, fmu, p)?;
            binaries.push((p, lib));
        }
        let contents = package::Contents {
            fmu,
            extra,
            binaries,
        };
        let path = fmi2::write(&out_dir, &target_dir, &xml, &contents)?;
        println!("wrote {}", path.display());
        let xml3 = platform::describe(&root, fmu, &["xml3", &date])?;
        let path3 = fmi3::write(&out_dir, &xml3, &contents)?;
        println!("wrote {}", path3.display());
        if !reference.is_empty() {
            let mut folders = platforms
                .iter()
                .map(|p| fmi2::folder(p.triple))
                .collect::<Result<Vec<_>, _>>()?;
            folders.sort_unstable();
            folders.dedup(); // the macOS platforms share darwin64
            cross_check::write(&out_dir, &fmu.model_identifier, &path, &folders, &reference)?;
            println!("wrote {}", out_dir.join("cross-check").display());
        }
    }
    for (name, folder, fmus) in SYSTEMS {
        let path = out_dir.join(format!("{name}.ssp"));
        package::write_ssp(&path, &root.join(folder), &fmi2::dir(&out_dir), fmus)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// The model's reference files, as its describe example lists and prints them.
fn reference_files(
    root: &std::path::Path,
    fmu: &FmuSpec,
) -> Result<cross_check::ReferenceFiles, String> {
    platform::describe(root, fmu, &["reference"])?
        .lines()
        .map(|name| {
            Ok((
                name.to_owned(),
                platform::describe(root, fmu, &["reference", name])?,
            ))
        })
        .collect()
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("build-fmu: {e}");
            ExitCode::FAILURE
        }
    }
}
