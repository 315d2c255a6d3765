//! An instance as the importer holds it: the allocation behind its
//! `fmi2Component`/`fmi3Instance` pointer, from instantiation to
//! `FreeInstance`, and the re-entrancy guard beside the instance.
//!
//! An importer's callback may call this FMU again while one of its calls is
//! running: the logger in any call of either version, FMI 3.0's
//! intermediate-update callback during `fmi3DoStep`. The guard says which
//! of these is happening, whatever the machine state says ([`Inside`]):
//!
//! - no call is running: any call is checked as usual;
//! - `fmi3DoStep` has lent the instance to its intermediate-update callback:
//!   only what Intermediate Update Mode allows is accepted (FMI 3.0.2,
//!   4.2.1: `fmi3Get{VariableType}` and `fmi3GetOutputDerivatives` of the
//!   registered intermediate variables, `fmi3Set{VariableType}` of
//!   intermediate inputs). `FreeInstance`, `Reset`, `Terminate`, a nested
//!   `fmi3DoStep`, the FMU-state functions and the mode changes are
//!   refused there; a refused call leaves the machine state as it was and
//!   ends the step with `fmi3Error` when the callback returns;
//! - a call holds the instance (the logger's callback calls again): the
//!   call is refused with `Error` and nothing is logged, since the
//!   instance is in use and the logger is the one calling.
//!
//! The guard lives beside the instance, not in it: it is read while a
//! running call still borrows the instance.

use std::cell::{Cell, UnsafeCell};
use std::ffi::c_void;
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::instance::Instance;
use crate::model::FmuModel;
use crate::status::Status;
use crate::version::Version;

/// Where the instance stands with respect to its own calls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Inside {
    /// No call of this instance is running.
    Idle,
    /// A call is running and holds the instance.
    Running,
    /// A running call (`fmi3DoStep`) has lent the instance to the importer's
    /// callback: calls that callback may make are accepted.
    CallingBack,
    /// A call made from inside that callback is running.
    Nested,
}

/// The re-entrancy guard of one instance.
#[derive(Debug)]
pub(crate) struct Guard {
    inside: Cell<Inside>,
    /// A call made from inside the callback was refused (since the callback
    /// began).
    refused: Cell<bool>,
}

/// Puts the guard back when dropped, also when a panic unwinds.
pub(crate) struct Restore<'a> {
    cell: &'a Cell<Inside>,
    to: Inside,
}

impl Drop for Restore<'_> {
    fn drop(&mut self) {
        self.cell.set(self.to);
    }
}

impl Guard {
    pub fn inside(&self) -> Inside {
        self.inside.get()
    }

    /// Enters a call made in state `now` (not [`Inside::Running`] or
    /// [`Inside::Nested`], which refuse every call); the guard returns to
    /// `now` when the result is dropped.
    pub fn enter(&self, now: Inside) -> Restore<'_> {
        let running = match now {
            Inside::CallingBack => Inside::Nested,
            _ => Inside::Running,
        };
        self.inside.set(running);
        Restore {
            cell: &self.inside,
            to: now,
        }
    }

    /// Records that a call from inside the callback was refused.
    pub fn refuse(&self) {
        self.refused.set(true);
    }

    /// Runs the importer's callback with the instance lent to it; whether a
    /// call it made was refused.
    pub fn calling_back(&self, callback: impl FnOnce()) -> bool {
        self.refused.set(false);
        let outer = self.inside.replace(Inside::CallingBack);
        let _restore = Restore {
            cell: &self.inside,
            to: outer,
        };
        callback();
        self.refused.get()
    }
}

/// What the importer's instance pointer points to.
pub(crate) struct Shell<M: FmuModel, V: Version> {
    guard: Guard,
    /// Borrowed mutably by the running call only: the guard is read beside
    /// that borrow, never through it.
    instance: UnsafeCell<Instance<M, V>>,
}

impl<M: FmuModel, V: Version> Shell<M, V> {
    /// The shell behind a pointer the importer passed, if it can be one.
    pub fn from_ptr(c: *mut c_void) -> Option<*mut Self> {
        let shell = c.cast::<Self>();
        (!shell.is_null() && shell.is_aligned()).then_some(shell)
    }

    /// The guard.
    ///
    /// # Safety
    /// `shell` is a live shell made by [`leak`], used by this thread only.
    pub unsafe fn guard<'a>(shell: *const Self) -> &'a Guard {
        // SAFETY: the caller's contract; the guard is a field of its own,
        // never borrowed mutably, so this shared borrow aliases nothing.
        unsafe { &(*shell).guard }
    }

    /// The instance.
    ///
    /// # Safety
    /// As for [`Shell::guard`], and no other borrow of the instance is live.
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn instance<'a>(shell: *const Self) -> &'a mut Instance<M, V> {
        // SAFETY: the caller's contract; the UnsafeCell allows the unique
        // borrow through a shared path.
        unsafe { &mut *(*shell).instance.get() }
    }
}

/// A new instance, as the pointer the importer receives.
pub(crate) fn leak<M: FmuModel, V: Version>(instance: Instance<M, V>) -> *mut c_void {
    let shell = Shell {
        guard: Guard {
            inside: Cell::new(Inside::Idle),
            refused: Cell::new(false),
        },
        instance: UnsafeCell::new(instance),
    };
    Box::into_raw(Box::new(shell)).cast()
}

/// `FreeInstance`: NULL is ignored, and so is a call while a call of this
/// instance is running (from one of the importer's callbacks), which still
/// uses it: refused like any call when the instance is lent to the
/// intermediate-update callback (logged, and the step ends with the error),
/// silent when a running call holds it.
///
/// # Safety
/// `c` is NULL or an instance this FMU's instantiate function of version
/// `V` returned for model `M`, not freed before and not used after, and in
/// use by no other thread.
pub unsafe fn free_instance<M: FmuModel, V: Version>(c: *mut c_void) {
    let Some(shell) = Shell::<M, V>::from_ptr(c) else {
        return;
    };
    // SAFETY: the caller's contract: a live shell.
    let guard = unsafe { Shell::guard(shell) };
    match guard.inside() {
        Inside::Idle => {}
        Inside::CallingBack => {
            // Refused like any call there: the running call ends with the
            // error (the importer learns of it only so: the function is void).
            guard.refuse();
            // SAFETY: lent to the callback, the instance is not borrowed.
            let instance = unsafe { Shell::instance(shell) };
            instance.log(
                Status::Error,
                &format!(
                    "{}FreeInstance: not allowed inside the importer's callback during a call of \
                     this instance (state {}); the instance is not freed",
                    V::PREFIX,
                    instance.state
                ),
            );
            return;
        }
        Inside::Running | Inside::Nested => return,
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract: a Box<Shell<M, V>> leaked by
        // `leak`, freed once, with no call running.
        drop(unsafe { Box::from_raw(shell) });
    }));
}
