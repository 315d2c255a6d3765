// Freeing an instance from a pointer is for the exported fmi2FreeInstance
// and fmi3FreeInstance only: safe code calling it must not compile.
#![forbid(unsafe_code)]
use fmu_runtime::FmuModel;
use fmu_runtime::__private::fmi2::{Fmi2, free_instance};

fn free<M: FmuModel>() {
    free_instance::<M, Fmi2>(64 as *mut std::ffi::c_void);
}

fn main() {}
