//! The one step loop of the error-controlled integrators: the step-size
//! controller, accept/reject, step-size underflow, the step budget,
//! landing on a limit, and the continuous extension of the last step. A
//! method ([`Embedded`]) only says how to take one trial step, how large its
//! first step should be, and how its continuous extension reads.
//!
//! The integrator is a stepper (the shape of diffsol's `OdeSolverMethod` and
//! of CVODE's one-step mode): [`ErrorControlled::step`] takes one natural
//! step from where the integrator stands, never past a limit;
//! [`ErrorControlled::interpolate`] reads the solution anywhere in the last
//! step; [`ErrorControlled::restart`] puts it somewhere else.

use super::fast::{pow, pow_ratio};
use super::{Budget, DenseStates, Failure, OdeSystem, StateVector, TIME_EPS, reaches};

/// The step-size controller's constants (Hairer, Norsett & Wanner I, II.4):
/// after an accepted step of size `h` with error norm `err` the next one is
/// `h / fac`, `fac = err^expo / err_prev^beta / safety`, kept within
/// `[1 / fac_max, 1 / fac_min]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Control {
    pub safety: f64,
    /// The step shrinks at most `1 / fac_min` times per step ...
    pub fac_min: f64,
    /// ... and grows at most `fac_max` times.
    pub fac_max: f64,
    /// `1 / (q + 1)` for an error estimate of order `q`, less the PI term.
    pub expo: f64,
    /// The PI (Lund) stabilisation; 0 for a plain I controller.
    pub beta: f64,
    /// After a rejection the step shrinks at least `1 / reject_max` times.
    pub reject_max: f64,
}

/// One trial step: the solution at its end, the derivative there, the error
/// norm (infinite when anything was not finite), and what the continuous
/// extension needs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Trial<S, K> {
    pub y: S,
    pub dy: S,
    pub err: f64,
    pub stages: K,
}

/// Why a method could not even try a step of this size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Unprepared {
    /// Try a smaller step (`h` times this factor).
    Shrink(f64),
    /// The method cannot go on at all.
    Fail(Failure),
}

/// An embedded pair the step loop drives.
pub(crate) trait Embedded<S: StateVector>: Copy {
    const CONTROL: Control;
    /// What a step needs beyond `f` (the Rosenbrock method's factorised
    /// `I - gamma h J`).
    type Prepared;
    /// What a trial step keeps for the continuous extension.
    type Stages: Copy + std::fmt::Debug + PartialEq;
    /// The continuous extension of one step, ready to evaluate.
    type Dense: Copy + std::fmt::Debug + PartialEq + DenseStates<S>;

    fn prepare<O: OdeSystem<S>>(
        sys: &mut O,
        t: f64,
        y: &S,
        h: f64,
    ) -> Result<Self::Prepared, Unprepared>;

    /// One trial step (see [`TrialStep`]).
    fn trial<O: OdeSystem<S>>(
        sys: &mut O,
        prepared: &Self::Prepared,
        tol: &Tolerance,
        step: TrialStep<'_, S>,
    ) -> Trial<S, Self::Stages>;

    /// The order `initial_step` sizes the first step for.
    const ORDER: f64;

    /// The first step size from `(t, y)` with `k1 = f(t, y)` toward `t_end`:
    /// Hairer's HINIT for a method of order [`Embedded::ORDER`].
    fn initial_step<O: OdeSystem<S>>(
        sys: &mut O,
        tol: &Tolerance,
        t: f64,
        y: &S,
        k1: &S,
        t_end: f64,
    ) -> f64 {
        let span = t_end - t;
        let d0 = tol.norm(y, y, y);
        let d1 = tol.norm(k1, y, y);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        let h0 = h0.min(span);
        let k2 = sys.f(t + h0, &(*y + *k1 * h0));
        let d2 = tol.norm(&(k2 - *k1), y, y) / h0;
        let dmax = d1.max(d2);
        let h1 = if dmax <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / dmax).powf(1.0 / Self::ORDER)
        };
        let h = (100.0 * h0).min(h1);
        match h.is_finite() && h > 0.0 {
            true => h,
            // Without a usable estimate: the whole span, if it has an end.
            false if span.is_finite() => span,
            false => 1e-6,
        }
    }

    /// The continuous extension of an accepted step of size `h` from
    /// `(t0, y0)` to `y1` (DOP853 evaluates `sys` for it; the system must be
    /// the one the step integrated).
    fn dense<O: OdeSystem<S>>(
        sys: &mut O,
        t0: f64,
        stages: &Self::Stages,
        y0: &S,
        y1: &S,
        h: f64,
    ) -> Self::Dense;

    /// The extension at `theta = (t - t0) / h` in `[0, 1]`.
    fn interpolate(dense: &Self::Dense, theta: f64) -> S;
}

/// A trial step of size `h` from `(t, y)` with `f0 = f(t, y)`, ending at
/// `t_new` (`t + h`, or exactly the landing point).
#[derive(Debug, Clone, Copy)]
pub(crate) struct TrialStep<'a, S> {
    pub t: f64,
    pub y: &'a S,
    pub f0: &'a S,
    pub h: f64,
    pub t_new: f64,
}

impl<'a, S> TrialStep<'a, S> {
    /// The full step of size `h` from `(t, y)`, ending at `t + h`.
    #[cfg(test)]
    pub fn full(t: f64, y: &'a S, f0: &'a S, h: f64) -> Self {
        let t_new = t + h;
        Self { t, y, f0, h, t_new }
    }
}

/// Relative and absolute tolerance (state units) of the error control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Tolerance {
    pub rtol: f64,
    pub atol: f64,
}

impl Tolerance {
    /// The weighted RMS norm of `e` (see [`error_norm`]).
    #[inline]
    pub fn norm<S: StateVector>(&self, e: &S, y0: &S, y1: &S) -> f64 {
        error_norm(self.rtol, self.atol, e, y0, y1)
    }
}

/// The error norm of the error-controlled methods: the RMS of `e` weighted
/// by `atol + rtol max(|y0|, |y1|)` (Hairer, Norsett & Wanner, II.4).
#[inline]
fn error_norm<S: StateVector>(rtol: f64, atol: f64, e: &S, y0: &S, y1: &S) -> f64 {
    let sum: f64 = e
        .as_slice()
        .iter()
        .zip(y0.as_slice().iter().zip(y1.as_slice()))
        .map(|(e, (a, b))| {
            let r = e / (atol + rtol * a.abs().max(b.abs()));
            r * r
        })
        .sum();
    (sum / S::DIM.max(1) as f64).sqrt()
}

/// Where the integrator stands: the end of its last accepted step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Position<S> {
    /// s
    pub t: f64,
    pub y: S,
    /// `f(t, y)`, reused as the next step's first stage (first same as
    /// last) while nothing changed; `None` until computed.
    pub f: Option<S>,
}

/// The continuous extension of the step that ended at the position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Extension<S, K, D> {
    /// The stages as the step left them, and the state it started from.
    Stages { y0: S, stages: K },
    /// Evaluated once it was needed (and what an FMU state keeps).
    Dense(D),
}

/// The last accepted step: `[t0, t0 + h]`, ending at the position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LastStep<S, K, D> {
    pub t0: f64,
    pub h: f64,
    pub extension: Extension<S, K, D>,
}

/// An error-controlled integrator: the method `P`, its tolerance and its
/// memory across calls (step size, the controller's last error, where it
/// stands, the last step's continuous extension).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ErrorControlled<S: StateVector, P: Embedded<S>> {
    pub tol: Tolerance,
    /// The next step size to try, s; 0 until the first step chooses one.
    pub h: f64,
    /// The previous accepted step's error norm (the controller's memory).
    pub err_prev: f64,
    /// Whether the step before was rejected (the next may not grow).
    pub rejected: bool,
    pub position: Option<Position<S>>,
    pub last: Option<LastStep<S, P::Stages, P::Dense>>,
}

impl<S: StateVector, P: Embedded<S>> ErrorControlled<S, P> {
    pub fn new(rtol: f64, atol: f64) -> Self {
        Self {
            tol: Tolerance { rtol, atol },
            h: 0.0,
            err_prev: 1e-4,
            rejected: false,
            position: None,
            last: None,
        }
    }

    /// Puts the integrator at `(t, y)`: the look-ahead is forgotten, the
    /// step size and the controller's memory are kept.
    #[inline]
    pub fn restart(&mut self, t: f64, y: &S) {
        self.position = Some(Position { t, y: *y, f: None });
        self.last = None;
    }

    /// Forgets where the integrator stands (something the right-hand side
    /// depends on changed): the next step starts from where it is told to.
    #[inline]
    pub fn invalidate(&mut self) {
        self.position = None;
        self.last = None;
    }

    /// One accepted step from the position (see [`ErrorControlled::restart`]),
    /// as long as the tolerance allows but not past `limit`: a step that
    /// would pass it is shortened to land on it exactly. Every trial,
    /// accepted or rejected, counts against `budget`.
    ///
    /// `target` is where the caller is heading: the first step ever is sized
    /// for the span up to it.
    pub fn step<O: OdeSystem<S>>(
        &mut self,
        sys: &mut O,
        target: f64,
        limit: f64,
        budget: &mut Budget,
    ) -> Result<(), Failure> {
        let Some(Position { t, y, f }) = self.position else {
            return Err(Failure::NoPosition);
        };
        let f0 = match f {
            Some(f) => f,
            None => sys.f(t, &y),
        };
        if !f0.is_finite() || !y.is_finite() {
            return Err(Failure::NonFinite { t });
        }
        self.position = Some(Position { t, y, f: Some(f0) });
        if self.h <= 0.0 || self.h.is_nan() {
            self.h = P::initial_step(sys, &self.tol, t, &y, &f0, target.min(limit));
        }
        loop {
            let last = reaches(t, self.h, limit);
            let h = if last { limit - t } else { self.h };
            if h <= TIME_EPS * t.abs().max(1e-3) {
                return Err(Failure::StepSizeUnderflow { t, h });
            }
            budget.spend(t)?;
            let prepared = match P::prepare(sys, t, &y, h) {
                Ok(p) => p,
                Err(Unprepared::Shrink(factor)) => {
                    self.h = h * factor;
                    continue;
                }
                Err(Unprepared::Fail(failure)) => return Err(failure),
            };
            let t_new = if last { limit } else { t + h };
            let step = TrialStep {
                t,
                y: &y,
                f0: &f0,
                h,
                t_new,
            };
            let trial = P::trial(sys, &prepared, &self.tol, step);
            if trial.err <= 1.0 {
                self.accepted(h, last, trial.err);
                self.position = Some(Position {
                    t: t_new,
                    y: trial.y,
                    f: Some(trial.dy),
                });
                self.last = Some(LastStep {
                    t0: t,
                    h,
                    extension: Extension::Stages {
                        y0: y,
                        stages: trial.stages,
                    },
                });
                return Ok(());
            }
            let c = P::CONTROL;
            self.h =
                h / (pow(trial.err, c.expo) / c.safety).clamp(1.0 / c.reject_max, 1.0 / c.fac_min);
            self.rejected = true;
        }
    }

    /// The controller after an accepted step of size `h`. A step shortened
    /// to land (`last`) says little about the natural step size: the next
    /// one keeps the larger of the two. When the controller could not
    /// propose more than the current step size anyway, it is not consulted
    /// (saves two `pow`).
    #[inline]
    fn accepted(&mut self, h: f64, last: bool, err: f64) {
        let c = P::CONTROL;
        let shortened = last && h < self.h;
        if !(shortened && h * c.fac_max <= self.h) {
            let fac = (pow_ratio(err, c.expo, self.err_prev, c.beta) / c.safety)
                .clamp(1.0 / c.fac_max, 1.0 / c.fac_min);
            let mut h_new = h / fac;
            if self.rejected {
                h_new = h_new.min(h);
            }
            self.h = if shortened { h_new.max(self.h) } else { h_new };
        }
        self.err_prev = err.max(1e-4);
        self.rejected = false;
    }

    /// The solution at `t` in the last accepted step, from its continuous
    /// extension (evaluated the first time it is needed, with `sys`, the
    /// system the step integrated). `None` without a last step.
    #[inline]
    pub fn interpolate<O: OdeSystem<S>>(&mut self, sys: &mut O, t: f64) -> Option<S> {
        let end = self.position.as_ref()?;
        let step = self.last.as_mut()?;
        if t == end.t {
            return Some(end.y);
        }
        Some(Self::evaluate(sys, step, &end.y, t))
    }

    /// The solution at `t_end` when the last step covers `[t0, t_end]`.
    #[inline]
    pub fn covering<O: OdeSystem<S>>(&mut self, sys: &mut O, t0: f64, t_end: f64) -> Option<S> {
        let end = self.position.as_ref()?;
        let step = self.last.as_mut()?;
        if !(end.t >= t_end && step.t0 <= t0) {
            return None;
        }
        Some(if t_end == end.t {
            end.y
        } else {
            Self::evaluate(sys, step, &end.y, t_end)
        })
    }

    #[inline]
    fn evaluate<O: OdeSystem<S>>(
        sys: &mut O,
        step: &mut LastStep<S, P::Stages, P::Dense>,
        y1: &S,
        t: f64,
    ) -> S {
        let theta = (t - step.t0) / step.h;
        // Read in place: a copy of the extension (DOP853's 8 states) would
        // cost more than the polynomial on every call that is covered.
        match &step.extension {
            Extension::Dense(d) => P::interpolate(d, theta),
            Extension::Stages { y0, stages } => {
                let d = P::dense(sys, step.t0, stages, y0, y1, step.h);
                step.extension = Extension::Dense(d);
                P::interpolate(&d, theta)
            }
        }
    }

    /// Evaluates the last step's continuous extension now (with `sys`, the
    /// system the step integrated), if there is one.
    pub fn complete<O: OdeSystem<S>>(&mut self, sys: &mut O) {
        if let (Some(end), Some(step)) = (self.position.as_ref(), self.last.as_mut()) {
            if step.h > 0.0 {
                Self::evaluate(sys, step, &end.y, step.t0);
            }
        }
    }

    /// The last step's continuous extension, if evaluated (see
    /// [`ErrorControlled::complete`]; for FMU states).
    pub fn dense(&self) -> Option<(f64, f64, P::Dense)> {
        match self.last? {
            LastStep {
                t0,
                h,
                extension: Extension::Dense(d),
            } => Some((t0, h, d)),
            _ => None,
        }
    }
}
