// The pointer helpers that turn an importer's array into a slice: safe code
// calling one with a made-up pointer must not compile.
#![forbid(unsafe_code)]
use fmu_runtime::__private::fmi2::slice;

fn main() {
    let _ = slice::<f64>(64 as *const f64, 1, "value");
}
