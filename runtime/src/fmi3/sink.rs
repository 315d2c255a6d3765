//! Where an FMI 3.0 instance's log messages go: the importer's
//! `fmi3LogMessageCallback`, with a finished message (no printf format).
//! `#` is the standard's escape character for value references in
//! messages (`#<vr>#`), so a literal `#` is written `##`.

use std::ffi::CString;

use super::c_types::{fmi3InstanceEnvironment, fmi3LogMessageCallback, fmi3Status};
use crate::logging::{Category, Sink};
use crate::status::Status;

#[derive(Debug)]
pub struct Fmi3Sink {
    pub callback: fmi3LogMessageCallback,
    pub environment: fmi3InstanceEnvironment,
}

impl Sink for Fmi3Sink {
    fn emit(&self, status: Status, category: Category, message: &str) {
        let text = hash_escaped(message);
        // SAFETY: the importer gave this callback to the instantiate function
        // for the life of the instance; both strings are NUL-terminated and
        // live until the call returns.
        unsafe {
            (self.callback)(
                self.environment,
                fmi3Status::from(status),
                category.c_name().as_ptr(),
                text.as_ptr(),
            )
        };
    }

    /// A call that fails "must provide the reason by calling logMessage"
    /// (FMI 3.0.2, 2.3.1), also when logging is off.
    fn unfiltered(&self, category: Category) -> bool {
        category == Category::StatusError
    }
}

/// The message with `#` doubled, NUL bytes dropped, cut to `MAX_MESSAGE`
/// bytes on a character boundary.
pub(crate) fn hash_escaped(message: &str) -> CString {
    crate::logging::doubling(message, '#')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hashes_are_escaped_and_percent_signs_kept() {
        assert_eq!(
            hash_escaped("#1 at 50%\0!").to_str().unwrap(),
            "##1 at 50%!"
        );
    }
}
