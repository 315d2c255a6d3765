//! The artifacts of the FMI cross-check rules for the tutorial's experiment
//! (`fmus/2.0/cs/<platform>/<tool>/<version>/<model>/`), and the same
//! reference as the FMI-LS-REF layered standard ships it inside the FMU
//! (`extra/org.fmi-standard.fmi-ls-ref/`, as the Reference FMUs do).

use std::path::Path;

/// The exporting tool's name and version in the cross-check tree.
pub const TOOL: &str = "fmu-runtime-rs";
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The files of a model's reference experiment, as its describe example
/// names them (`ref.csv`, `in.csv`, `ref.opt`, `ReadMe.md`), with their
/// contents.
pub type ReferenceFiles = Vec<(String, String)>;

fn contents<'a>(files: &'a ReferenceFiles, name: &str) -> &'a str {
    files
        .iter()
        .find(|(n, _)| n == name)
        .map_or("", |(_, text)| text.as_str())
}

/// The FMI-LS-REF manifest and its files, as (path in the FMU, bytes).
pub fn fmi_ls_ref(model: &str, files: &ReferenceFiles) -> Vec<(String, Vec<u8>)> {
    let dir = "extra/org.fmi-standard.fmi-ls-ref";
    let manifest = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiReferences
    xmlns:fmi-ls="http://fmi-standard.org/fmi-ls-manifest"
    fmi-ls:fmi-ls-name="org.fmi-standard.fmi-ls-ref"
    fmi-ls:fmi-ls-version="1.0.0-alpha.1"
    fmi-ls:fmi-ls-description="Reference result of the model's reference experiment">
    <Related type="text/csv" source="{model}_ref.csv" role="result" description="Reference result of the default experiment driven by {model}_in.csv (independent integration)"/>
    <Related type="text/csv" source="{model}_in.csv" role="other" description="Input of that experiment"/>
</fmiReferences>
"#
    );
    vec![
        (format!("{dir}/fmi-ls-manifest.xml"), manifest.into_bytes()),
        (
            format!("{dir}/{model}_ref.csv"),
            contents(files, "ref.csv").as_bytes().to_vec(),
        ),
        (
            format!("{dir}/{model}_in.csv"),
            contents(files, "in.csv").as_bytes().to_vec(),
        ),
    ]
}

/// The platform folders of the FMI 2.0 cross-check rules; fmpy's
/// `validate_vendor_repo` refuses any other (aarch64-linux among them).
const XC_PLATFORMS: &[&str] = &["c-code", "darwin64", "linux32", "linux64", "win32", "win64"];

/// Writes the cross-check folder of `model` for each platform folder that the
/// cross-check rules know.
pub fn write(
    out_dir: &Path,
    model: &str,
    fmu: &Path,
    platforms: &[&str],
    reference: &ReferenceFiles,
) -> Result<(), String> {
    // ReadMe.md keeps its name; the others are prefixed with the model.
    let files: Vec<(String, &str)> = reference
        .iter()
        .map(|(name, text)| match name.as_str() {
            "ReadMe.md" => (name.clone(), text.as_str()),
            _ => (format!("{model}_{name}"), text.as_str()),
        })
        .collect();
    for platform in platforms.iter().filter(|p| XC_PLATFORMS.contains(p)) {
        let dir = out_dir
            .join("cross-check/fmus/2.0/cs")
            .join(platform)
            .join(TOOL)
            .join(VERSION)
            .join(model);
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        std::fs::copy(fmu, dir.join(format!("{model}.fmu")))
            .map_err(|e| format!("{}: {e}", fmu.display()))?;
        for (name, text) in &files {
            std::fs::write(dir.join(name), text).map_err(|e| format!("{name}: {e}"))?;
        }
    }
    Ok(())
}
