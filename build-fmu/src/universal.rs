//! FMI 2.0 has one folder, `darwin64`, for both kinds of Mac: the libraries
//! of the platforms that share an FMI 2.0 folder (x86_64 and arm64 macOS) go
//! into it as one universal ("fat") Mach-O, whose matching slice macOS's
//! loader picks. FMI 3.0 has a folder per tuple and takes the single ones.

use std::path::{Path, PathBuf};

use fat_macho::FatWriter;

use crate::FmuSpec;
use crate::fmi2;
use crate::platform::Platform;

/// The FMI 2.0 binaries: `binaries` with those of a shared folder merged
/// into one universal library under `target_dir/universal-apple-darwin`.
pub fn merge_shared_folders<'a>(
    target_dir: &Path,
    fmu: &FmuSpec,
    binaries: &[(&'a Platform, PathBuf)],
) -> Result<Vec<(&'a Platform, PathBuf)>, String> {
    let folders = binaries
        .iter()
        .map(|(p, _)| fmi2::folder(p.triple))
        .collect::<Result<Vec<_>, String>>()?;
    let mut merged: Vec<(&'a Platform, PathBuf)> = Vec::new();
    for (i, (platform, lib)) in binaries.iter().enumerate() {
        let folder = folders[i];
        if folders[..i].contains(&folder) {
            continue; // merged with the first of its folder
        }
        let slices: Vec<&PathBuf> = binaries
            .iter()
            .zip(&folders)
            .filter(|(_, f)| **f == folder)
            .map(|((_, lib), _)| lib)
            .collect();
        if slices.len() == 1 {
            merged.push((platform, lib.clone()));
            continue;
        }
        if platform.macos_min.is_none() {
            return Err(format!(
                "{} libraries for binaries/{}, which only macOS can merge",
                slices.len(),
                folder
            ));
        }
        let dir = target_dir.join("universal-apple-darwin").join("release");
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let out = dir.join(format!(
            "{}{}.{}",
            platform.lib_prefix, fmu.lib_name, platform.extension
        ));
        let mut fat = FatWriter::new();
        for slice in &slices {
            fat.add_file(slice)
                .map_err(|e| format!("{}: {e}", slice.display()))?;
        }
        fat.write_to_file(&out)
            .map_err(|e| format!("{}: {e}", out.display()))?;
        merged.push((platform, out));
    }
    Ok(merged)
}
