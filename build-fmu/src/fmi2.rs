//! The FMI 2.0 archives: each FMU's libraries with the FMI 2.0 model
//! description, in `<out>/<modelIdentifier>.fmu` (the root of the output
//! folder, where the SSP and the cross-check tree take them from), the
//! libraries in FMI 2.0's platform folders (FMI 2.0.5, 2.3). Where two
//! platforms share a folder (the Macs' `darwin64`), their libraries are merged
//! into one ([`universal`]). Adding a platform is a row in
//! [`FOLDERS`].

use std::path::{Path, PathBuf};

use crate::package::{self, Contents};
use crate::platform;
use crate::universal;

/// The folder under `binaries/` of each Rust target triple.
pub const FOLDERS: &[(&str, &str)] = &[
    ("x86_64-unknown-linux-gnu", "linux64"),
    ("x86_64-pc-windows-gnu", "win64"),
    ("x86_64-pc-windows-msvc", "win64"),
    ("x86_64-apple-darwin", "darwin64"),
    // FMI 2.0.5 (section 2.3) defines linux64 and darwin64 as 64-bit x86 and
    // names the FMI 3.0 platform tuples for every other platform, so aarch64
    // Linux gets `aarch64-linux`. The FMI 2.0 loaders checked
    // (fmpy 0.3.32, FMI Library 2.0.3 in the FMU Compliance Checker, rust-fmi
    // 0.7 in fmi-sim) instead look in `linux64` on an aarch64 host, where a
    // multi-platform FMU must keep its x86_64 library; FMPy's pending PR 884
    // adds the tuple. fmpy users on aarch64 pass the library themselves:
    // FMU2Slave(..., libraryPath=".../binaries/aarch64-linux/<id>.so").
    ("aarch64-unknown-linux-gnu", "aarch64-linux"),
    // FMI 2.0 has no folder for Apple Silicon: like the Reference FMUs, the
    // arm64 library goes into darwin64 beside the x86_64 one, both slices of one
    // universal library, which macOS's dlopen picks the host's slice of. FMI 3.0
    // keeps aarch64-darwin.
    ("aarch64-apple-darwin", "darwin64"),
];

/// The folder under `binaries/` of the Rust target `triple`.
pub fn folder(triple: &str) -> Result<&'static str, String> {
    platform::lookup(FOLDERS, triple, "FMI 2.0 platform folder")
}

/// The folder that holds the FMI 2.0 FMUs: the output folder itself.
pub fn dir(out_dir: &Path) -> PathBuf {
    out_dir.to_path_buf()
}

/// Writes `<out_dir>/<modelIdentifier>.fmu` with the FMI 2.0 model
/// description `xml` and `contents` (the libraries of a shared folder merged
/// under `target_dir`), and returns its path.
pub fn write(
    out_dir: &Path,
    target_dir: &Path,
    xml: &str,
    contents: &Contents,
) -> Result<PathBuf, String> {
    let merged = Contents {
        fmu: contents.fmu,
        extra: contents.extra.clone(),
        binaries: universal::merge_shared_folders(target_dir, contents.fmu, &contents.binaries)?,
    };
    package::write_fmu(&dir(out_dir), xml, &merged, folder)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::platform::PLATFORMS;

    #[test]
    fn every_platform_has_its_folder() {
        for p in PLATFORMS {
            folder(p.triple).unwrap();
        }
        // FMI 2.0.5, 2.3: the 64-bit x86 names, and the tuple for the others.
        assert_eq!(folder("x86_64-unknown-linux-gnu").unwrap(), "linux64");
        assert_eq!(folder("x86_64-pc-windows-gnu").unwrap(), "win64");
        assert_eq!(
            folder("aarch64-unknown-linux-gnu").unwrap(),
            "aarch64-linux"
        );
        assert_eq!(folder("aarch64-apple-darwin").unwrap(), "darwin64");
        assert!(folder("riscv64gc-unknown-linux-gnu").is_err());
    }
}
