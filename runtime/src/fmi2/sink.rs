//! Where an FMI 2.0 instance's log messages go: a copy of the importer's
//! C-variadic `fmi2CallbackLogger` (the pointers passed to
//! `fmi2Instantiate` are only valid during that call), with each message
//! made a printf format that prints it verbatim.

use std::ffi::CString;

use super::c_types::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};
use crate::logging::{Category, Sink};
use crate::status::Status;

#[derive(Debug)]
pub struct Fmi2Sink {
    pub callback: fmi2CallbackLogger,
    pub environment: fmi2ComponentEnvironment,
    pub instance_name: CString,
}

impl Sink for Fmi2Sink {
    fn emit(&self, status: Status, category: Category, message: &str) {
        let text = printf_safe(message);
        // SAFETY: the importer gave this callback to fmi2Instantiate for the
        // life of the instance; every pointer passed is a NUL-terminated
        // string that lives until the call returns, and the message has no
        // conversion specifications left, so no variadic argument is read.
        unsafe {
            (self.callback)(
                self.environment,
                self.instance_name.as_ptr(),
                fmi2Status::from(status),
                category.c_name().as_ptr(),
                text.as_ptr(),
            )
        };
    }
}

/// The message as a printf format that prints it verbatim: `%` doubled,
/// NUL bytes dropped, cut to `MAX_MESSAGE` bytes on a character boundary.
pub(crate) fn printf_safe(message: &str) -> CString {
    crate::logging::doubling(message, '%')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_signs_are_escaped_and_nuls_dropped() {
        assert_eq!(
            printf_safe("50% of %s\0x").to_str().unwrap(),
            "50%% of %%sx"
        );
    }
}
