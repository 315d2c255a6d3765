//! The one macro that declares a table of the functions of an FMI C API,
//! for either FMI version: the struct of function pointers, its filling
//! from a shared library by symbol name (as an importer does, `dlsym`),
//! and a macro that fills it from the module `export_fmi2!` or
//! `export_fmi3!` wrote.

/// `function_table! { $; Table, fill_macro, path::to::Table, "version";
/// name: fn(args) -> ret; ... @ Get / Set { get / set: T; ... } }`
/// declares the struct `Table`, its `of_library` and the exported macro
/// `fill_macro!` from one list of the functions and their C types (the
/// header's order), then the getters and setters of each value type `T`
/// in pairs, typed `Get<T>` and `Set<T>` (generic aliases of the caller's
/// C function types, so each signature is written once).
macro_rules! function_table {
    (
        $d:tt; $table:ident, $fill:ident, $($path:ident)::+, $version:literal;
        $($name:ident: fn($($arg:ty),*) $(-> $ret:ty)?;)*
        @ $get_ty:ident / $set_ty:ident { $($get:ident / $set:ident: $value:ty;)* }
    ) => {
        #[doc = concat!("The FMI ", $version, " functions of one FMU; fill it with [`",
            stringify!($fill), "!`](crate::", stringify!($fill), ").")]
        #[allow(non_snake_case)]
        #[derive(Clone, Copy)]
        pub struct $table {
            $(pub $name: unsafe extern "C" fn($($arg),*) $(-> $ret)?,)*
            $(pub $get: $get_ty<$value>, pub $set: $set_ty<$value>,)*
        }

        impl $table {
            /// How many functions the table holds.
            pub const COUNT: usize = size_of::<Self>() / size_of::<unsafe extern "C" fn()>();

            /// The names of the functions, as the header spells them (the
            /// getters and setters in pairs, after the other functions).
            pub const NAMES: &'static [&'static str] = &[
                $(stringify!($name),)*
                $(stringify!($get), stringify!($set),)*
            ];

            /// The functions a shared library exports, looked up by name
            /// as an importer does (`dlsym`); an error names the first
            /// one missing.
            pub fn of_library(
                library: &$crate::harness::SharedLibrary,
            ) -> Result<Self, String> {
                Ok(Self {
                    // SAFETY: each symbol is the FMI function of that
                    // name, whose C type the header gives as declared here.
                    $($name: unsafe {
                        std::mem::transmute::<*mut std::ffi::c_void, unsafe extern "C" fn($($arg),*) $(-> $ret)?>(
                            library.symbol(concat!(stringify!($name), "\0"))?,
                        )
                    },)*
                    // SAFETY: as above, with the C types `Get<T>`/`Set<T>`.
                    $($get: unsafe {
                        std::mem::transmute::<*mut std::ffi::c_void, $get_ty<$value>>(
                            library.symbol(concat!(stringify!($get), "\0"))?,
                        )
                    },
                    $set: unsafe {
                        std::mem::transmute::<*mut std::ffi::c_void, $set_ty<$value>>(
                            library.symbol(concat!(stringify!($set), "\0"))?,
                        )
                    },)*
                })
            }
        }

        #[doc = concat!("The [`", stringify!($table), "`] of the module `$api` that ",
            "`fmu_runtime`'s export macro wrote, e.g. `", stringify!($fill),
            "!(inverted_pendulum::fmi", $version, "_api)`.")]
        #[macro_export]
        macro_rules! $fill {
            ($d($d api:ident)::+) => {
                $crate::$($path)::+ {
                    $($name: $d($d api)::+::$name,)*
                    $($get: $d($d api)::+::$get, $set: $d($d api)::+::$set,)*
                }
            };
        }
    };
}

pub(crate) use function_table;
