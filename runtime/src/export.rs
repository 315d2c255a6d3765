//! What the `extern "C"` layers of both versions expand alike: the
//! entry-point macro behind `fmi2_entry!` and `fmi3_entry!`, and the
//! lifecycle entries whose C signatures the two versions spell alike. Each
//! version's own functions are in its `export.rs` (`export_fmi2!`,
//! `export_fmi3!`).

/// The entry points both versions' lifecycles spell alike, for
/// `export_fmi2!` and `export_fmi3!` (each passes its own C names and
/// types): freeing, debug logging, the experiment's setup (FMI 2.0's
/// `fmi2SetupExperiment`, FMI 3.0's `fmi3EnterInitializationMode`: the same
/// arguments), leaving Initialization Mode, Terminate and Reset. Expanded
/// inside a version's export module, where `entry!` and `boundary` are that
/// version's.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi_lifecycle_entries {
    ($model:ty; $version:ident; $instance:ty, $boolean:ty, $real:ty, $string:ty, $false:ident;
     $free:ident, $debug:ident, $setup:ident = $setup_call:ident => $setup_method:ident,
     $exit:ident, $terminate:ident, $reset:ident) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $free(c: $instance) {
            // SAFETY: the FMI contract: an instance of this FMU (or NULL),
            // freed once and not used afterwards.
            unsafe { boundary::free_instance::<$model, $version>(c) }
        }

        entry!($model; $debug(c, logging_on: $boolean, n: size_t, categories: *const $string) = SetDebugLogging,
            log("logging_on={logging_on:?}, categories={categories:p}"),
            |i| i.set_debug_logging(logging_on != $false, &boundary::strings(categories, n, "categories")?));
        entry!($model; $setup(c, tolerance_defined: $boolean, tolerance: $real, start_time: $real, stop_time_defined: $boolean, stop_time: $real) = $setup_call,
            log("tolerance_defined={tolerance_defined:?}, tolerance={tolerance:?}, start_time={start_time:?}, stop_time_defined={stop_time_defined:?}, stop_time={stop_time:?}"),
            |i| i.$setup_method(
                (tolerance_defined != $false).then_some(tolerance),
                start_time,
                (stop_time_defined != $false).then_some(stop_time),
            ));
        entry!($model; $exit(c) = ExitInitializationMode, log(""), |i| i.exit_initialization_mode());
        entry!($model; $terminate(c) = Terminate, log(""), |i| i.terminate());
        entry!($model; $reset(c) = Reset, log(""), |i| i.reset());
    };
}

/// One `extern "C"` entry point that takes an instance, behind both
/// versions' `entry!`: the panic barrier, the state table, the call log and
/// the pointer checks of `boundary::call` (or `boundary::call_reentrant`,
/// whose body gets a handle instead of a borrow) around `body`.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi_entry {
    ($version:ident, $instance:ty, $status:ident, $barrier:ident;
     $model:ty; $name:ident($c:ident $(, $arg:ident: $ty:ty)*) = $call:ident,
     log($($log:tt)*), |$i:pat_param| $body:expr) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name($c: $instance $(, $arg: $ty)*) -> $status {
            // SAFETY: the FMI contract of this function: the instance is an
            // instance of this FMU (or NULL), used by one thread at a time,
            // and every pointer argument is NULL or valid for the call. The
            // helpers in the log and the body check NULL, alignment and
            // length before anything is read or written; a reentrant body
            // borrows the instance only through its handle, never across a
            // call into the importer.
            $status::from(unsafe {
                $barrier::<$model, $version>($c, Call::$call, || format!($($log)*), |$i| $body)
            })
        }
    };
}
