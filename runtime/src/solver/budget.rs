//! What one call may cost: the budget of internal steps, and the time
//! resolution that decides whether a step reaches its end.

use super::Failure;

/// Internal steps (accepted or rejected) allowed per communication step or
/// [`Solver::advance`](super::Solver::advance) call: a bound on the cost of one call (a few ms; a
/// step that plainly cannot be reached is refused much sooner, from the
/// forecast of settled step sizes).
pub const MAX_STEPS_PER_CALL: u32 = 10_000;

/// Relative time resolution: two times closer than this (relative) are one.
pub(crate) const TIME_EPS: f64 = 64.0 * f64::EPSILON;

/// The internal steps one call may still take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Budget {
    pub used: u32,
    pub max: u32,
}

impl Budget {
    pub fn new(max: u32) -> Self {
        Self { used: 0, max }
    }

    /// Counts one trial step at time `t`, if the budget allows it.
    #[inline]
    pub fn spend(&mut self, t: f64) -> Result<(), Failure> {
        if self.used >= self.max {
            return Err(Failure::TooManySteps {
                t,
                steps: self.used,
            });
        }
        self.used += 1;
        Ok(())
    }

    /// Fails early when steps of `h` from `t` cannot reach `end` within
    /// what is left.
    #[inline]
    pub fn check_reach(&self, t: f64, h: f64, end: f64) -> Result<(), Failure> {
        let remaining = end - t;
        if remaining > h * (self.max - self.used) as f64 {
            return Err(Failure::Unreachable {
                t,
                h,
                fixed: false,
                remaining,
                left: self.max - self.used,
                budget: self.max,
            });
        }
        Ok(())
    }
}

/// Whether a step of `h` from `t` reaches `t_end` (up to the time's
/// resolution, so that no sliver of a step is left over).
#[inline]
pub(crate) fn reaches(t: f64, h: f64, t_end: f64) -> bool {
    t + h >= t_end - TIME_EPS * t_end.abs().max(h)
}
