//! The instance's logger, shared by both FMI versions: the log categories,
//! the filter that `fmi2SetDebugLogging`/`fmi3SetDebugLogging` set, and a
//! [`Sink`] per version that hands a finished message to the importer's
//! callback (FMI 2.0: a printf format; FMI 3.0: a plain string).

use std::ffi::{CStr, CString};

use fmu_model_description::LogCategory;

use crate::status::Status;

/// The log categories of every FMU built on this runtime (declared in the
/// model description's `LogCategories`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Category {
    /// Instantiation, initialization, termination, reset, FMU states.
    Events,
    StatusWarning,
    StatusDiscard,
    StatusError,
    /// Every FMI call with its arguments and status (for debugging a master).
    Calls,
}

pub const CATEGORIES: [Category; 5] = [
    Category::Events,
    Category::StatusWarning,
    Category::StatusDiscard,
    Category::StatusError,
    Category::Calls,
];

/// The name that switches every category at once in `SetDebugLogging`
/// (the standard's `logAll`); no message is logged under it.
const ALL: &str = "logAll";

/// The declarations for the model description: every category in order,
/// then `logAll`, which switches them all.
pub const LOG_CATEGORIES: &[LogCategory] = &[
    LogCategory {
        name: "logEvents",
        description: "instantiation, initialization, termination, reset and FMU-state events",
    },
    LogCategory {
        name: "logStatusWarning",
        description: "calls that return a warning",
    },
    LogCategory {
        name: "logStatusDiscard",
        description: "steps that return discard (integration failures, the bound reached)",
    },
    LogCategory {
        name: "logStatusError",
        description: "calls refused with an error (misuse, bad arguments)",
    },
    LogCategory {
        name: "logCalls",
        description: "every FMI call with its arguments and status (switched on by SetDebugLogging only)",
    },
    LogCategory {
        name: ALL,
        description: "all of the above (a name for SetDebugLogging)",
    },
];

impl Category {
    pub fn name(self) -> &'static str {
        LOG_CATEGORIES[self as usize].name
    }

    /// The name as a C string (static, never NULL).
    pub fn c_name(self) -> &'static CStr {
        match self {
            Category::Events => c"logEvents",
            Category::StatusWarning => c"logStatusWarning",
            Category::StatusDiscard => c"logStatusDiscard",
            Category::StatusError => c"logStatusError",
            Category::Calls => c"logCalls",
        }
    }

    fn bit(self) -> u8 {
        1 << self as u8
    }

    /// The category a message of this status goes to (nothing is ever
    /// fatal: no instance can damage another).
    pub fn for_status(status: Status) -> Category {
        match status {
            Status::Ok => Category::Events,
            Status::Warning => Category::StatusWarning,
            Status::Discard => Category::StatusDiscard,
            Status::Error | Status::Fatal => Category::StatusError,
        }
    }
}

/// Where a message goes: the importer's callback, in the form its FMI
/// version wants.
pub trait Sink {
    /// Passes one message to the importer's logger.
    fn emit(&self, status: Status, category: Category, message: &str);

    /// Whether messages of `category` reach the importer whatever the
    /// logging settings (FMI 3.0: the reason of an error).
    fn unfiltered(&self, _category: Category) -> bool {
        false
    }
}

/// The logger of one instance.
#[derive(Debug)]
pub(crate) struct Logger<S> {
    /// `None`: the importer gave no callback, and nothing is logged.
    sink: Option<S>,
    /// A bit per [`Category`].
    enabled: u8,
}

const PROBLEMS: u8 = (1 << Category::StatusWarning as u8)
    | (1 << Category::StatusDiscard as u8)
    | (1 << Category::StatusError as u8);

impl<S: Sink> Logger<S> {
    /// Warnings, discards and errors are logged from the start; events only
    /// with `logging_on` (or after `SetDebugLogging`); the call log only
    /// when `SetDebugLogging` switches it on.
    pub fn new(sink: Option<S>, logging_on: bool) -> Self {
        Self {
            sink,
            enabled: if logging_on {
                !Category::Calls.bit()
            } else {
                PROBLEMS
            },
        }
    }

    pub fn is_enabled(&self, category: Category) -> bool {
        self.sink.is_some() && self.enabled & category.bit() != 0
    }

    /// `SetDebugLogging`: switches the named categories (all of them when
    /// `names` is empty or names `logAll`). An unknown name refuses the
    /// whole call.
    pub fn set_debug_logging(&mut self, on: bool, names: &[&str]) -> Result<(), String> {
        let mut mask = 0u8;
        if names.is_empty() {
            mask = u8::MAX;
        }
        for name in names {
            match CATEGORIES.iter().find(|c| c.name() == *name) {
                Some(c) => mask |= c.bit(),
                None if *name == ALL => mask = u8::MAX,
                None => {
                    let known: Vec<_> = LOG_CATEGORIES.iter().map(|c| c.name).collect();
                    return Err(format!(
                        "unknown log category {name:?} (known: {})",
                        known.join(", ")
                    ));
                }
            }
        }
        if on {
            self.enabled |= mask;
        } else {
            self.enabled &= !mask;
        }
        Ok(())
    }

    /// Logs an event (`logEvents`); the message is only formatted when that
    /// category is enabled.
    pub fn event(&self, message: impl FnOnce() -> String) {
        if self.is_enabled(Category::Events) {
            self.log(Status::Ok, Category::Events, &message());
        }
    }

    /// Logs `message` if its category is enabled.
    pub fn log(&self, status: Status, category: Category, message: &str) {
        let shown = |sink: &&S| self.is_enabled(category) || sink.unfiltered(category);
        if let Some(sink) = self.sink.as_ref().filter(shown) {
            sink.emit(status, category, message);
        }
    }

    /// Logs a problem under the category of its status.
    pub fn problem(&self, status: Status, message: &str) {
        self.log(status, Category::for_status(status), message);
    }
}

/// Longest message passed on: importers format into fixed buffers (fmpy's
/// holds 2048 bytes).
pub(crate) const MAX_MESSAGE: usize = 1000;

/// `message` cut to [`MAX_MESSAGE`] bytes on a character boundary, each
/// character passed through `escape` (which appends its bytes), NUL bytes
/// dropped.
pub(crate) fn escaped(message: &str, escape: impl Fn(char, &mut Vec<u8>)) -> Vec<u8> {
    let mut out = Vec::with_capacity(message.len() + 8);
    for ch in message.chars().filter(|&c| c != '\0') {
        let before = out.len();
        escape(ch, &mut out);
        if out.len() > MAX_MESSAGE {
            out.truncate(before);
            out.extend_from_slice(b"...");
            break;
        }
    }
    out
}

/// Appends a character's UTF-8 bytes.
pub(crate) fn push_char(ch: char, out: &mut Vec<u8>) {
    let mut buf = [0; 4];
    out.extend_from_slice(ch.encode_utf8(&mut buf).as_bytes());
}

/// `message` as a C string for an importer's logger with `special` doubled
/// (`%` for FMI 2.0's printf format, `#` for FMI 3.0's value-reference
/// escape), NUL bytes dropped, cut to [`MAX_MESSAGE`] bytes on a
/// character boundary.
pub(crate) fn doubling(message: &str, special: char) -> CString {
    let bytes = escaped(message, |ch, out| {
        if ch == special {
            push_char(ch, out);
        }
        push_char(ch, out);
    });
    // `escaped` leaves no NUL.
    CString::new(bytes).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::RefCell;

    /// A sink that keeps what it is given.
    #[derive(Default)]
    struct Kept(RefCell<Vec<(Status, Category, String)>>);

    impl Sink for &Kept {
        fn emit(&self, status: Status, category: Category, message: &str) {
            self.0.borrow_mut().push((status, category, message.into()));
        }
    }

    #[test]
    fn long_messages_are_cut_on_a_character_boundary() {
        let long = "é".repeat(2000);
        let cut = escaped(&long, push_char);
        assert!(cut.len() <= MAX_MESSAGE + 3);
        assert!(std::str::from_utf8(&cut).is_ok());
        assert_eq!(escaped("a\0b", push_char), b"ab");
    }

    #[test]
    fn categories_match_their_declarations() {
        for (c, decl) in CATEGORIES.iter().zip(LOG_CATEGORIES) {
            assert_eq!(c.name(), decl.name);
            assert_eq!(c.c_name().to_str().unwrap(), decl.name);
        }
        assert_eq!(LOG_CATEGORIES.len(), CATEGORIES.len() + 1);
    }

    #[test]
    fn debug_logging_filters_and_refuses_unknown_names() {
        let kept = Kept::default();
        let mut l = Logger::new(Some(&kept), false);
        assert_eq!(l.enabled, PROBLEMS);
        l.event(|| "not logged".into());
        l.set_debug_logging(true, &["logEvents"]).unwrap();
        l.event(|| "logged".into());
        assert_eq!(kept.0.borrow().len(), 1);
        let before = l.enabled;
        assert!(
            l.set_debug_logging(false, &["logEvents", "nonsense"])
                .is_err()
        );
        assert_eq!(l.enabled, before, "a refused call changes nothing");
        l.set_debug_logging(false, &[]).unwrap();
        assert_eq!(l.enabled, 0);
        l.set_debug_logging(true, &["logAll"]).unwrap();
        assert!(CATEGORIES.iter().all(|c| l.is_enabled(*c)));
    }
}
