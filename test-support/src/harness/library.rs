//! A shared library loaded the way an importer loads an FMU's binary
//! (`dlopen`, through libloading), so that the benchmarks can drive two
//! builds side by side.

use std::ffi::c_void;
use std::path::Path;

use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};

/// A loaded shared library, closed on drop.
pub struct SharedLibrary {
    library: Library,
    path: String,
}

impl SharedLibrary {
    /// Loads `path` with its own symbols (RTLD_LOCAL), so that two builds of
    /// one FMU can be loaded at once.
    pub fn open(path: &Path) -> Result<Self, String> {
        // SAFETY: loading runs the library's initialisers; the libraries
        // loaded here are this workspace's FMU binaries, whose Rust
        // initialisers do nothing unsound.
        let library = unsafe { Library::open(Some(path), RTLD_NOW | RTLD_LOCAL) }
            .map_err(|e| format!("dlopen {}: {e}", path.display()))?;
        Ok(Self {
            library,
            path: path.display().to_string(),
        })
    }

    /// The address of the symbol `name` (NUL-terminated). What is looked up
    /// must not be used after the library is dropped (the owner's duty).
    pub fn symbol(&self, name: &str) -> Result<*mut c_void, String> {
        if !name.ends_with('\0') || name[..name.len() - 1].contains('\0') {
            return Err(format!("{name:?}: not a NUL-terminated name"));
        }
        // SAFETY: the symbol is read as an address, not called or
        // dereferenced here; its type is the caller's to know.
        let symbol = unsafe { self.library.get::<*mut c_void>(name.as_bytes()) };
        match symbol.map(|s| *s) {
            Ok(address) if !address.is_null() => Ok(address),
            _ => Err(format!(
                "{}: no symbol {}",
                self.path,
                name.trim_end_matches('\0')
            )),
        }
    }
}
