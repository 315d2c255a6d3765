//! The recording logger: `fmi2CallbackLogger` is C-variadic, so the logger
//! itself is C (`src/logger.c`). It formats the message with `vsnprintf`
//! as a printf-formatting importer does and hands the text to
//! [`fmu_test_support_record`], which appends it to the [`Log`] the
//! component environment points to.

use std::ffi::{CStr, c_char, c_int, c_void};
use std::sync::{Mutex, PoisonError};

use fmu_runtime::c_types::fmi2::{fmi2CallbackFunctions, fmi2CallbackLogger, fmi2Status};

/// One logger call.
#[derive(Debug, Clone, PartialEq)]
pub struct LogRecord {
    pub instance: String,
    pub status: fmi2Status,
    pub category: String,
    /// The text as a printf-formatting importer shows it: the message
    /// formatted by `vsnprintf`.
    pub message: String,
    /// The message argument exactly as passed (a printf format).
    pub raw: String,
}

/// What a NULL string argument is recorded as.
pub const NULL: &str = "<NULL>";

/// What [`LogRecord::message`] holds when the format needed arguments: the
/// FMUs here pass none, so the logger does not format it (that would read
/// arguments that are not there); [`LogRecord::raw`] has the format.
pub const UNFORMATTED: &str = "<not formatted: the format has a conversion and no argument>";

/// What the logger records into; the component environment points to it.
#[derive(Debug, Default)]
pub struct Log {
    records: Mutex<Vec<LogRecord>>,
}

impl Log {
    pub fn records(&self) -> Vec<LogRecord> {
        self.lock().clone()
    }

    pub fn clear(&self) {
        self.lock().clear();
    }

    /// The records so far, leaving the log empty.
    pub fn take(&self) -> Vec<LogRecord> {
        std::mem::take(&mut *self.lock())
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<LogRecord>> {
        // A test that panicked while holding the lock leaves it poisoned; the
        // records themselves are still whole.
        self.records.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

unsafe extern "C" {
    /// `src/logger.c`: formats and hands on to [`fmu_test_support_record`].
    fn fmu_test_support_logger(
        env: *mut c_void,
        instance: *const c_char,
        status: fmi2Status,
        category: *const c_char,
        message: *const c_char,
        ...
    );
}

/// The recording logger (a C-variadic function).
pub fn logger() -> fmi2CallbackLogger {
    fmu_test_support_logger
}

/// Callbacks with the recording logger writing to `log`, no memory
/// functions, no stepFinished.
pub fn callbacks(log: &Log) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: Some(logger()),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::from_ref(log).cast_mut().cast(),
    }
}

/// The string behind `p`, or [`NULL`].
///
/// # Safety
/// `p` is NULL or a NUL-terminated string valid for the call.
unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        return NULL.into();
    }
    // SAFETY: the caller's contract.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

fn status_of(status: c_int) -> Option<fmi2Status> {
    use fmi2Status::*;
    [
        fmi2OK,
        fmi2Warning,
        fmi2Discard,
        fmi2Error,
        fmi2Fatal,
        fmi2Pending,
    ]
    .into_iter()
    .find(|s| *s as c_int == status)
}

/// Records one logger call; called by the C logger only. Never panics (it
/// is called from C): an invalid status is recorded as fmi2Fatal, with the
/// number in the message.
///
/// # Safety
/// `env` is NULL (nothing is recorded) or points to a live [`Log`]; the
/// strings are NULL or NUL-terminated and valid for the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmu_test_support_record(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    formatted: *const c_char,
) {
    // SAFETY: the caller's contract, for each string.
    let (instance, category, raw) = unsafe { (text(instance), text(category), text(format)) };
    let message = if formatted.is_null() {
        UNFORMATTED.to_owned()
    } else {
        // SAFETY: as above.
        unsafe { text(formatted) }
    };
    let (status, message) = match status_of(status) {
        Some(s) => (s, message),
        None => (
            fmi2Status::fmi2Fatal,
            format!("<invalid fmi2Status {status}> {message}"),
        ),
    };
    if env.is_null() {
        return;
    }
    // SAFETY: the caller's contract: `env` is a live `Log` (the component
    // environment of [`callbacks`], which outlives the instance).
    let log = unsafe { &*env.cast::<Log>() };
    log.lock().push(LogRecord {
        instance,
        status,
        category,
        message,
        raw,
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi2Status::*;

    /// Calls the logger as an FMU does, with `message` and the one
    /// argument `arg`, and returns what it recorded.
    fn log_once(category: Option<&CStr>, message: Option<&CStr>, arg: &CStr) -> Vec<LogRecord> {
        let log = Log::default();
        let env = std::ptr::from_ref(&log).cast_mut().cast();
        let category = category.map_or(std::ptr::null(), CStr::as_ptr);
        let message = message.map_or(std::ptr::null(), CStr::as_ptr);
        // SAFETY: `env` is a live Log; the strings are NULL or NUL-terminated.
        unsafe {
            logger()(
                env,
                c"i".as_ptr(),
                fmi2Warning,
                category,
                message,
                arg.as_ptr(),
            )
        };
        log.take()
    }

    #[test]
    fn formats_as_printf_does() {
        let recs = log_once(Some(c"logEvents"), Some(c"100%% of %%s"), c"unused");
        assert_eq!(recs.len(), 1);
        let r = &recs[0];
        assert_eq!(
            (r.instance.as_str(), r.status, r.category.as_str()),
            ("i", fmi2Warning, "logEvents")
        );
        assert_eq!(r.message, "100% of %s");
        assert_eq!(r.raw, "100%% of %%s");
    }

    /// A conversion is not formatted (the FMUs here pass no arguments), nor
    /// a NULL message; NULL strings are recorded as such.
    #[test]
    fn conversions_and_nulls_are_recorded_unformatted() {
        for format in [c"%s", c"a %d b", c"trailing %"] {
            let r = log_once(Some(c"c"), Some(format), c"x").remove(0);
            assert_eq!(r.message, UNFORMATTED, "{format:?}");
            assert_eq!(r.raw, format.to_str().unwrap());
        }
        let r = log_once(None, None, c"x").remove(0);
        assert_eq!((r.category.as_str(), r.raw.as_str()), (NULL, NULL));
        assert_eq!(r.message, UNFORMATTED);
    }

    #[test]
    fn long_messages_are_whole() {
        let long = std::ffi::CString::new("y".repeat(5000)).unwrap();
        let r = log_once(Some(c"c"), Some(&long), c"x").remove(0);
        assert_eq!(r.message.len(), 5000);
    }

    #[test]
    fn a_null_environment_records_nothing() {
        // SAFETY: a NULL environment is allowed; the strings are literals.
        unsafe {
            logger()(
                std::ptr::null_mut(),
                c"i".as_ptr(),
                fmi2OK,
                c"c".as_ptr(),
                c"m".as_ptr(),
            )
        };
    }
}
