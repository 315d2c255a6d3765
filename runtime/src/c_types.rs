//! The C types of the FMI headers, for importers written in Rust (this
//! workspace's tests): each version's own under its name ([`fmi2`]: those of
//! `fmi2TypesPlatform.h` and `fmi2FunctionTypes.h`; [`fmi3`]: those of
//! `fmi3PlatformTypes.h` and `fmi3FunctionTypes.h`), and here what the two
//! declare alike: `size_t` for the array lengths, and (for the two
//! versions' modules) the shape of the status enum, whose first five values
//! and their meaning the two standards share (`fmi2Status`, `fmi3Status`),
//! and of the typedef lists of the platform headers.

pub use crate::fmi2::c_types as fmi2;
pub use crate::fmi3::c_types as fmi3;
/// The array lengths' type: libc's `size_t`, as both versions' headers
/// declare them.
pub use libc::size_t;

/// A C typedef list, written as the header's table: `name = type`.
macro_rules! c_typedefs {
    ($($name:ident = $ty:ty),* $(,)?) => {
        $(
            #[doc = concat!("`", stringify!($name), "` of the standard's headers.")]
            pub type $name = $ty;
        )*
    };
}
pub(crate) use c_typedefs;

/// A version's status enum, returned to C as an `int`-sized enum: OK,
/// Warning, Discard, Error and Fatal are 0 to 4 in both standards (FMI 2.0
/// adds Pending), and [`Status`](crate::status::Status) maps onto them.
macro_rules! c_status {
    (
        $(#[$doc:meta])*
        $name:ident { $ok:ident, $warning:ident, $discard:ident, $error:ident, $fatal:ident $(, $extra:ident)* $(,)? }
    ) => {
        $(#[$doc])*
        #[repr(C)]
        #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
        pub enum $name {
            #[doc = concat!("`", stringify!($ok), "`.")]
            $ok = 0,
            #[doc = concat!("`", stringify!($warning), "`.")]
            $warning = 1,
            #[doc = concat!("`", stringify!($discard), "`.")]
            $discard = 2,
            #[doc = concat!("`", stringify!($error), "`.")]
            $error = 3,
            #[doc = concat!("`", stringify!($fatal), "`.")]
            $fatal = 4,
            $(
                #[doc = concat!("`", stringify!($extra), "`.")]
                $extra,
            )*
        }

        impl From<$crate::status::Status> for $name {
            fn from(status: $crate::status::Status) -> Self {
                use $crate::status::Status;
                match status {
                    Status::Ok => $name::$ok,
                    Status::Warning => $name::$warning,
                    Status::Discard => $name::$discard,
                    Status::Error => $name::$error,
                    Status::Fatal => $name::$fatal,
                }
            }
        }
    };
}
pub(crate) use c_status;
