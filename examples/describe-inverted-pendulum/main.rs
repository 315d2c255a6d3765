//! Prints InvertedPendulum.fmu's model description, documentation page,
//! picture and the reference files of the tutorial's experiment (see
//! `fmu_describe`); build-fmu packages what it prints. An example, so that
//! the page's dependencies (plotters, the independent reference) are the
//! crate's dev-dependencies and stay out of the FMU's library.

mod documentation;
mod experiment;

fn main() -> std::process::ExitCode {
    fmu_describe::run::<inverted_pendulum::fmu::InvertedPendulum>(fmu_describe::Documentation {
        html: Some(documentation::html),
        png: Some(documentation::png),
        reference: experiment::REFERENCE_FILES,
    })
}
