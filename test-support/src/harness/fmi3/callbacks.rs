//! The importer's side of an FMI 3.0 instance: the recording
//! `fmi3LogMessageCallback` (a finished message, no printf format, no
//! varargs: plain Rust), and the `fmi3IntermediateUpdateCallback`, which
//! records each call and may read the instance's outputs or ask for an
//! early return through a closure of the test. Both get the [`Env3`] as
//! their `instanceEnvironment`, and neither lets a panic out into the FMU.

use std::ffi::{CStr, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard, PoisonError};

use fmu_runtime::c_types::fmi3::*;

/// One `logMessage` call.
#[derive(Debug, Clone, PartialEq)]
pub struct Record3 {
    pub status: fmi3Status,
    pub category: String,
    pub message: String,
}

/// The arguments of one intermediate-update call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpdateArgs {
    /// s
    pub time: f64,
    pub set_requested: bool,
    pub get_allowed: bool,
    pub step_finished: bool,
    pub can_return_early: bool,
}

/// What the test's closure answers: the values it read, and an early
/// return it asks for (`earlyReturnTime`, s).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Reply {
    pub values: Vec<f64>,
    pub early_return: Option<f64>,
}

/// One intermediate-update call and the closure's reply.
#[derive(Debug, Clone, PartialEq)]
pub struct Update {
    pub args: UpdateArgs,
    pub reply: Reply,
}

/// What the test does inside the callback, given the instance.
pub type OnUpdate = Box<dyn FnMut(fmi3Instance, &UpdateArgs) -> Reply + Send>;

/// The instance environment: what the callbacks record into.
#[derive(Default)]
pub struct Env3 {
    log: Mutex<Vec<Record3>>,
    updates: Mutex<Vec<Update>>,
    on_update: Mutex<Option<OnUpdate>>,
    /// The instance, once instantiated (the closure's first argument).
    instance: AtomicUsize,
    /// A callback panicked (it was caught): the test fails on it.
    pub panicked: AtomicBool,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Env3 {
    pub fn records(&self) -> Vec<Record3> {
        lock(&self.log).clone()
    }

    /// The records so far, leaving the log empty.
    pub fn take(&self) -> Vec<Record3> {
        std::mem::take(&mut *lock(&self.log))
    }

    /// The intermediate updates so far, leaving the list empty.
    pub fn take_updates(&self) -> Vec<Update> {
        std::mem::take(&mut *lock(&self.updates))
    }

    pub fn on_update(&self, f: Option<OnUpdate>) {
        *lock(&self.on_update) = f;
    }

    pub(crate) fn set_instance(&self, instance: fmi3Instance) {
        self.instance.store(instance as usize, Ordering::SeqCst);
    }

    /// As the `instanceEnvironment` argument.
    pub fn as_environment(&self) -> fmi3InstanceEnvironment {
        std::ptr::from_ref(self).cast_mut().cast()
    }

    fn update(&self, args: UpdateArgs) -> Reply {
        let instance = self.instance.load(Ordering::SeqCst) as fmi3Instance;
        // The closure may call the FMU, which may log: the log has its own
        // lock, and the list below is locked only after the closure.
        let reply = lock(&self.on_update)
            .as_mut()
            .map(|f| f(instance, &args))
            .unwrap_or_default();
        lock(&self.updates).push(Update {
            args,
            reply: reply.clone(),
        });
        reply
    }
}

/// The string behind `p`, or `<NULL>`.
///
/// # Safety
/// `p` is NULL or a NUL-terminated string valid for the call.
unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        return "<NULL>".into();
    }
    // SAFETY: the caller's contract.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

/// The recording `fmi3LogMessageCallback`.
///
/// # Safety
/// `env` is NULL (nothing is recorded) or an [`Env3`] that outlives the
/// instance; the strings are NULL or NUL-terminated.
pub unsafe extern "C" fn log_message(
    env: *mut c_void,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: the caller's contract.
    let env = unsafe { &*env.cast::<Env3>() };
    // SAFETY: the caller's contract, for both strings.
    let (category, message) = unsafe { (text(category), text(message)) };
    lock(&env.log).push(Record3 {
        status,
        category,
        message,
    });
}

/// The `fmi3IntermediateUpdateCallback`: records the call, runs the
/// test's closure, and answers its early-return request.
///
/// # Safety
/// `env` is an [`Env3`] that outlives the instance; the two outputs are
/// writable.
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn intermediate_update(
    env: *mut c_void,
    time: f64,
    set_requested: fmi3Boolean,
    get_allowed: fmi3Boolean,
    step_finished: fmi3Boolean,
    can_return_early: fmi3Boolean,
    early_return_requested: *mut fmi3Boolean,
    early_return_time: *mut f64,
) {
    if env.is_null() || early_return_requested.is_null() || early_return_time.is_null() {
        return;
    }
    // SAFETY: the caller's contract.
    let env = unsafe { &*env.cast::<Env3>() };
    let args = UpdateArgs {
        time,
        set_requested: set_requested != 0,
        get_allowed: get_allowed != 0,
        step_finished: step_finished != 0,
        can_return_early: can_return_early != 0,
    };
    let reply = catch_unwind(AssertUnwindSafe(|| env.update(args))).unwrap_or_else(|_| {
        env.panicked.store(true, Ordering::SeqCst);
        Reply::default()
    });
    // SAFETY: the caller's contract: both are writable.
    unsafe {
        *early_return_requested = reply.early_return.is_some() as fmi3Boolean;
        *early_return_time = reply.early_return.unwrap_or(time);
    }
}
