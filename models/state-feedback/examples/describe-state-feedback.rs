//! Prints StateFeedback.fmu's model description and documentation page
//! (generated from its declarations, see `fmu_describe`); build-fmu
//! packages what it prints.

use state_feedback::fmu::StateFeedback;

/// What the generated page says of the law, before the variables.
const ABOUT: &str = "<p><code>F = Nbar r - (K1 x + K2 v + K3 phi + K4 omega)</code>, limited to |F| &lt;= Fmax \
when Fmax &gt; 0. The defaults are the CTMS LQR design for the tutorial's pendulum (Q = diag(5000, 0, 100, 0), R = 1). \
The output follows the inputs at every instant (direct feedthrough, no states); it provides directional derivatives, \
input derivatives (the inputs as polynomials over a step) and output derivatives of order 1 and 2.</p>";

fn main() -> std::process::ExitCode {
    fmu_describe::run::<StateFeedback>(fmu_describe::Documentation {
        html: Some(|| fmu_describe::page::default_page::<StateFeedback>(ABOUT)),
        ..fmu_describe::Documentation::GENERATED
    })
}
