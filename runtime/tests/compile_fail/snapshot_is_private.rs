// The instance, the FMU-state format and the state table are not public.
use fmu_runtime::snapshot;

fn main() {}
