//! The outcome of a call, in the terms both FMI versions share.

/// A call's status (`fmi2Status`/`fmi3Status` without `fmi2Pending`, which
/// only asynchronous steps would need).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    /// Success.
    Ok,
    /// Success, with something the importer should know.
    Warning,
    /// The call could not do what was asked (a failed step); the instance stays usable.
    Discard,
    /// The call was refused or failed; the instance is as it was, unless the error was internal.
    Error,
    /// The instance cannot be used any more.
    Fatal,
}

impl Status {
    /// The name after the C API's prefix: `OK` as in `fmi2OK` and `fmi3OK`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ok => "OK",
            Self::Warning => "Warning",
            Self::Discard => "Discard",
            Self::Error => "Error",
            Self::Fatal => "Fatal",
        }
    }
}

/// A refused call: its status (`Error` for misuse) and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Refusal {
    pub status: Status,
    pub message: String,
}

impl Refusal {
    pub fn error(message: impl Into<String>) -> Self {
        Self {
            status: Status::Error,
            message: message.into(),
        }
    }
}

/// What a call did: a status, or a refusal that changed nothing.
pub type CallResult = Result<Status, Refusal>;
