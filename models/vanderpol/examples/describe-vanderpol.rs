//! Prints VanDerPol.fmu's model description and its generated
//! documentation page for build-fmu.

fn main() -> std::process::ExitCode {
    fmu_describe::run::<vanderpol::VanDerPol>(fmu_describe::Documentation::GENERATED)
}
