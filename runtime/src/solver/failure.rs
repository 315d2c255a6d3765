//! Why an integration stopped short, with the message an FMU logs for it.

/// A state component beyond this magnitude means the run diverged (the
/// states' nominal is 1).
pub const DIVERGED: f64 = 1e12;

/// Why an integration stopped short of where it was asked to go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Failure {
    /// At time `t` (s) the state or its derivative is NaN or infinite: at
    /// the start of a step, or (RK4) after one. The error-controlled
    /// methods reject a non-finite trial step and try a smaller one, which
    /// ends in [`Failure::StepSizeUnderflow`] if that does not help.
    NonFinite {
        /// When, s.
        t: f64,
    },
    /// At time `t` (s) a state component passed [`DIVERGED`] in magnitude:
    /// far beyond any physical meaning of the states (nominal 1).
    Diverged {
        /// When, s.
        t: f64,
        /// The component's value.
        value: f64,
    },
    /// The step size fell below what the time's resolution allows.
    StepSizeUnderflow {
        /// When, s.
        t: f64,
        /// The step size, s.
        h: f64,
    },
    /// The budget of internal steps per call was spent at time `t` (s).
    TooManySteps {
        /// When, s.
        t: f64,
        /// The steps taken.
        steps: u32,
    },
    /// At time `t` (s), with the step size `h` (s) the tolerance needs (or
    /// RK4's `fixedStep`, when `fixed`), the end of the call (`remaining` s
    /// away) is out of reach within the budget of `budget` internal steps.
    Unreachable {
        /// Where the budget ran out, s.
        t: f64,
        /// The step size there, s.
        h: f64,
        /// Whether `h` is RK4's `fixedStep` rather than the tolerance's.
        fixed: bool,
        /// The time still to go, s.
        remaining: f64,
        /// Internal steps still allowed, and allowed per call.
        left: u32,
        /// The internal steps allowed per call.
        budget: u32,
    },
    /// An implicit method was given no Jacobian, or `I - gamma J` is singular.
    Jacobian {
        /// When, s.
        t: f64,
    },
    /// The integrator was asked to step without a position (an internal
    /// error of the caller).
    NoPosition,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Failure::NonFinite { t } => write!(f, "the state became non-finite at t = {t} s"),
            Failure::Diverged { t, value } => write!(
                f,
                "the state diverged: a component reached {value:e} at t = {t} s (beyond {DIVERGED:e})"
            ),
            Failure::StepSizeUnderflow { t, h } => {
                write!(f, "step size underflow at t = {t} s (h = {h:e} s)")
            }
            Failure::Jacobian { t } => {
                write!(
                    f,
                    "no usable Jacobian at t = {t} s (missing, or I - gamma J singular)"
                )
            }
            Failure::TooManySteps { t, steps } => {
                write!(
                    f,
                    "{steps} internal steps did not reach the end of the step (stopped at t = {t} s)"
                )
            }
            Failure::Unreachable {
                t,
                h,
                fixed: true,
                remaining,
                left,
                budget,
            } => write!(
                f,
                "at t = {t} s RK4 takes steps of fixedStep = {h:.3e} s: the {remaining:.3e} s left would take about {:.0} internal steps, more than the {left} left of the budget of {budget} per step (shorter communication steps or a larger fixedStep would do)",
                remaining / h
            ),
            Failure::Unreachable {
                t,
                h,
                fixed: false,
                remaining,
                left,
                budget,
            } => write!(
                f,
                "at t = {t} s the tolerance needs steps of {h:.3e} s: the {remaining:.3e} s left would take about {:.0} internal steps, more than the {left} left of the budget of {budget} per step (shorter communication steps, a looser tolerance, or an L-stable method for a stiff setting would do)",
                remaining / h
            ),
            Failure::NoPosition => write!(f, "the integrator has no position (internal error)"),
        }
    }
}
