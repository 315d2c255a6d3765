//! The FMUs to build: the workspace's packages whose `Cargo.toml` has a
//! table `[package.metadata.fmu]`, read with `cargo metadata`.
//!
//! ```toml
//! [package.metadata.fmu]
//! # The package's example that prints the model description (see
//! # fmu-describe); the default is describe-<package>.
//! describe = "describe-vanderpol"
//! ```
//!
//! The package builds a `cdylib` (the FMU's binary) and that example, which
//! links what only describing needs (`fmu-describe`, a documentation page's
//! plotting) as dev-dependencies, so that none of it reaches the FMU's
//! library. The `modelIdentifier` is not written here: the example prints it
//! (`identifier`), from the model's own `ModelInfo`.

use std::path::Path;

use cargo_metadata::{MetadataCommand, Package, TargetKind};

use crate::platform;

/// One FMU of the workspace.
pub struct FmuSpec {
    /// Cargo package of the cdylib.
    pub package: String,
    /// Cargo's library name (`lib<name>.so`, `<name>.dll`).
    pub lib_name: String,
    /// The model's `modelIdentifier`: the archive's and the binary's name.
    pub model_identifier: String,
    /// The package's example that prints `identifier` / `xml <date>` /
    /// `xml3 <date>` / `html` / `png` / `reference [<name>]`.
    pub describe: String,
}

/// The FMUs of the workspace at `root`, in the order of its members.
pub fn fmus(root: &Path) -> Result<Vec<FmuSpec>, String> {
    let metadata = MetadataCommand::new()
        .manifest_path(root.join("Cargo.toml"))
        .no_deps()
        .exec()
        .map_err(|e| format!("cargo metadata: {e}"))?;
    let mut fmus = Vec::new();
    for package in metadata.workspace_packages() {
        if let Some(mut fmu) = spec(package)? {
            let id = platform::describe(root, &fmu, &["identifier"])?;
            fmu.model_identifier = id.trim().to_owned();
            fmus.push(fmu);
        }
    }
    if fmus.is_empty() {
        return Err("no package of the workspace has a [package.metadata.fmu] table".into());
    }
    Ok(fmus)
}

/// The FMU `package` declares, if any (its `model_identifier` still empty).
fn spec(package: &Package) -> Result<Option<FmuSpec>, String> {
    let Some(table) = package.metadata.get("fmu") else {
        return Ok(None);
    };
    let name = &package.name;
    let table = table
        .as_object()
        .ok_or_else(|| format!("{name}: [package.metadata.fmu] is not a table"))?;
    if let Some(key) = table.keys().find(|k| *k != "describe") {
        return Err(format!(
            "{name}: [package.metadata.fmu] has an unknown key {key:?} (known: describe)"
        ));
    }
    let describe = match table.get("describe") {
        None => format!("describe-{name}"),
        Some(v) => v
            .as_str()
            .ok_or_else(|| format!("{name}: [package.metadata.fmu] describe is not a string"))?
            .to_owned(),
    };
    let has = |kind: TargetKind, target: Option<&str>| {
        package
            .targets
            .iter()
            .find(|t| t.kind.contains(&kind) && target.is_none_or(|n| t.name == n))
    };
    let lib = has(TargetKind::CDyLib, None)
        .ok_or_else(|| format!("{name}: an FMU package needs a cdylib (crate-type \"cdylib\")"))?;
    if has(TargetKind::Example, Some(&describe)).is_none() {
        return Err(format!(
            "{name}: an FMU package needs the example {describe:?} (examples/{describe}.rs) \
             that prints its model description (fmu_describe::run)"
        ));
    }
    Ok(Some(FmuSpec {
        package: name.clone(),
        lib_name: lib.name.replace('-', "_"),
        model_identifier: String::new(),
        describe,
    }))
}
