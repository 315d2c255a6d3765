//! What the two FMI versions' archives share: the `.fmu` archive, a zip as
//! FMI 2.0 section 2.3 and FMI 3.0 section 2.5.1 require (deflate only, no
//! Zip64, forward slashes, `modelDescription.xml` at the root), its
//! `generationDateAndTime`, and the SSP archive.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;

use zip::CompressionMethod;
use zip::write::{SimpleFileOptions, ZipWriter};

use crate::FmuSpec;
use crate::platform::Platform;

/// `generationDateAndTime` as an `xs:dateTime` in UTC: `SOURCE_DATE_EPOCH`
/// when set (reproducible builds), else now.
pub fn generation_date_and_time() -> Result<String, String> {
    let now = match std::env::var("SOURCE_DATE_EPOCH") {
        Ok(secs) => {
            let secs: i64 = secs
                .parse()
                .map_err(|e| format!("SOURCE_DATE_EPOCH = {secs:?}: {e}"))?;
            OffsetDateTime::from_unix_timestamp(secs)
                .map_err(|e| format!("SOURCE_DATE_EPOCH = {secs}: {e}"))?
        }
        Err(_) => OffsetDateTime::now_utc(),
    };
    xs_date_time(now)
}

/// `2026-12-15T10:00:00Z`: whole seconds, UTC.
fn xs_date_time(t: OffsetDateTime) -> Result<String, String> {
    t.replace_nanosecond(0)
        .map_err(|e| e.to_string())?
        .format(&Rfc3339)
        .map_err(|e| e.to_string())
}

/// What an FMU archive holds besides its model description, the same for
/// either FMI version: the FMU, the files of `extra` (archive path, bytes)
/// and the libraries of `binaries`.
pub struct Contents<'a> {
    pub fmu: &'a FmuSpec,
    pub extra: Vec<(String, Vec<u8>)>,
    pub binaries: Vec<(&'a Platform, PathBuf)>,
}

/// Writes the FMU archive `<dir>/<modelIdentifier>.fmu` with
/// `model_description` and `contents`, each library in `binaries/<folder>/`,
/// `folder` being the version's folder of a Rust target triple
/// ([`fmi2::folder`](crate::fmi2::folder), [`fmi3::tuple`](crate::fmi3::tuple)),
/// and returns its path.
pub fn write_fmu(
    dir: &Path,
    model_description: &str,
    contents: &Contents,
    folder: fn(&str) -> Result<&'static str, String>,
) -> Result<PathBuf, String> {
    let Contents {
        fmu,
        extra,
        binaries,
    } = contents;
    // Every folder known before the file is created.
    let libraries = binaries
        .iter()
        .map(|(platform, lib)| {
            let name = format!(
                "binaries/{}/{}.{}",
                folder(platform.triple)?,
                fmu.model_identifier,
                platform.extension
            );
            Ok((name, lib))
        })
        .collect::<Result<Vec<_>, String>>()?;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let path = dir.join(format!("{}.fmu", fmu.model_identifier));
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let file = File::create(&path).map_err(|e| err(&e))?;
    let mut zip = ZipWriter::new(file);
    let text = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .large_file(false)
        .unix_permissions(0o644);
    let mut add = |name: &str, bytes: &[u8], options: SimpleFileOptions| -> Result<(), String> {
        zip.start_file(name, options).map_err(|e| err(&e))?;
        zip.write_all(bytes).map_err(|e| err(&e))
    };
    add("modelDescription.xml", model_description.as_bytes(), text)?;
    for (name, lib) in libraries {
        let bytes = std::fs::read(lib).map_err(|e| format!("{}: {e}", lib.display()))?;
        add(&name, &bytes, text.unix_permissions(0o755))?;
    }
    for (name, bytes) in extra {
        add(name, bytes, text)?;
    }
    zip.finish().map_err(|e| err(&e))?;
    Ok(path)
}

/// Writes an SSP archive: `SystemStructure.ssd` from `folder` and the FMUs
/// (already built into `fmu_dir`) under `resources/`, where the SSD's
/// `source` attributes point.
pub fn write_ssp(path: &Path, folder: &Path, fmu_dir: &Path, fmus: &[&str]) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let read = |p: PathBuf| std::fs::read(&p).map_err(|e| format!("{}: {e}", p.display()));
    let mut zip = ZipWriter::new(File::create(path).map_err(|e| err(&e))?);
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .large_file(false)
        .unix_permissions(0o644);
    let mut entries = vec![(
        "SystemStructure.ssd".to_owned(),
        read(folder.join("SystemStructure.ssd"))?,
    )];
    for id in fmus {
        entries.push((
            format!("resources/{id}.fmu"),
            read(fmu_dir.join(format!("{id}.fmu")))?,
        ));
    }
    for (name, bytes) in entries {
        zip.start_file(name, options).map_err(|e| err(&e))?;
        zip.write_all(&bytes).map_err(|e| err(&e))?;
    }
    zip.finish().map_err(|e| err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_are_xs_date_times_in_utc() {
        let at = |secs| xs_date_time(OffsetDateTime::from_unix_timestamp(secs).unwrap()).unwrap();
        assert_eq!(at(0), "1970-01-01T00:00:00Z");
        assert_eq!(at(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(at(1_797_330_610), "2026-12-15T10:30:10Z");
    }
}
