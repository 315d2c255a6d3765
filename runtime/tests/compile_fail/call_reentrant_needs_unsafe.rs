// The barrier of FMI 3.0's entries that call back into the importer (the
// intermediate update): safe code calling it with a made-up pointer must
// not compile.
#![forbid(unsafe_code)]
use fmu_runtime::FmuModel;
use fmu_runtime::__private::fmi3::{Call, Fmi3, Status, call_reentrant};

fn do_step<M: FmuModel>() {
    call_reentrant::<M, Fmi3>(64 as *mut std::ffi::c_void, Call::DoStep, String::new, |_| {
        Ok(Status::Ok)
    });
}

fn main() {}
