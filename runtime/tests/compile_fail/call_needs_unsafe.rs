// The barrier of every exported function that takes an instance: safe code
// calling it with a made-up pointer must not compile.
#![forbid(unsafe_code)]
use fmu_runtime::FmuModel;
use fmu_runtime::__private::fmi2::{Call, Fmi2, Status, call};

fn reset<M: FmuModel>() {
    call::<M, Fmi2>(64 as *mut std::ffi::c_void, Call::Reset, String::new, |_| {
        Ok(Status::Ok)
    });
}

fn main() {}
