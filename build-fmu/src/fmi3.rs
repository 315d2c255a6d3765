//! The FMI 3.0 archives: the same binaries (each cdylib exports both APIs;
//! their function names do not clash) with the FMI 3.0 model description,
//! in `<out>/fmi3/<modelIdentifier>.fmu`, the libraries in the folders of
//! FMI 3.0's platform tuples (FMI 3.0.2, 2.5.1.4.1), a folder per platform, so
//! the single libraries. Adding a platform is a row in [`TUPLES`].

use std::path::{Path, PathBuf};

use crate::package::{self, Contents};
use crate::platform;

/// The folder under the output folder that holds the FMI 3.0 FMUs.
pub const FOLDER: &str = "fmi3";

/// The platform tuple (`<arch>-<sys>`) of each Rust target triple.
pub const TUPLES: &[(&str, &str)] = &[
    ("x86_64-unknown-linux-gnu", "x86_64-linux"),
    ("x86_64-pc-windows-gnu", "x86_64-windows"),
    ("x86_64-pc-windows-msvc", "x86_64-windows"),
    ("x86_64-apple-darwin", "x86_64-darwin"),
    ("aarch64-unknown-linux-gnu", "aarch64-linux"),
    ("aarch64-apple-darwin", "aarch64-darwin"),
];

/// Where an FMI 2.0 archive file goes in the FMI 3.0 archive: the icon
/// `model.png` of FMI 2.0 (2.3) is `terminalsAndIcons/icon.png` in FMI 3.0
/// (3.0.2, 2.5.1); everything else keeps its path.
fn fmi3_path(name: &str) -> &str {
    match name {
        "model.png" => "terminalsAndIcons/icon.png",
        other => other,
    }
}

/// The platform tuple of the Rust target `triple`.
pub fn tuple(triple: &str) -> Result<&'static str, String> {
    platform::lookup(TUPLES, triple, "FMI 3.0 platform tuple")
}

/// The folder that holds the FMI 3.0 FMUs: [`FOLDER`] in the output folder.
pub fn dir(out_dir: &Path) -> PathBuf {
    out_dir.join(FOLDER)
}

/// Writes `<out_dir>/fmi3/<modelIdentifier>.fmu` with the FMI 3.0 model
/// description `xml` and `contents` (moved to the FMI 3.0 layout), and
/// returns its path.
pub fn write(out_dir: &Path, xml: &str, contents: &Contents) -> Result<PathBuf, String> {
    let moved = Contents {
        fmu: contents.fmu,
        extra: contents
            .extra
            .iter()
            .map(|(name, bytes)| (fmi3_path(name).to_owned(), bytes.clone()))
            .collect(),
        binaries: contents.binaries.clone(),
    };
    package::write_fmu(&dir(out_dir), xml, &moved, tuple)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::platform::PLATFORMS;

    #[test]
    fn every_platform_has_its_tuple() {
        for p in PLATFORMS {
            let t = tuple(p.triple).unwrap();
            let arch = p.triple.split('-').next().unwrap();
            assert!(t.starts_with(&format!("{arch}-")), "{t}");
        }
        assert_eq!(tuple("aarch64-unknown-linux-gnu").unwrap(), "aarch64-linux");
        assert_eq!(tuple("x86_64-pc-windows-gnu").unwrap(), "x86_64-windows");
        assert!(tuple("riscv64gc-unknown-linux-gnu").is_err());
    }

    #[test]
    fn the_icon_moves_to_terminals_and_icons() {
        assert_eq!(fmi3_path("model.png"), "terminalsAndIcons/icon.png");
        assert_eq!(
            fmi3_path("documentation/index.html"),
            "documentation/index.html"
        );
    }
}
