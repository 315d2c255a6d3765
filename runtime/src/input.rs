//! An input that moves over a step: the one model of
//! `fmi2SetRealInputDerivatives` (FMI 3.0 has no input derivatives) for the
//! step, its epilogue and the output derivatives of both versions
//! (`fmi2GetRealOutputDerivatives`, `fmi3GetOutputDerivatives`).

/// The highest input derivative order `fmi2SetRealInputDerivatives` takes.
pub const MAX_INPUT_ORDER: usize = 2;

/// A continuous Real input of model `M` and its time derivatives `u'`,
/// `u''` (input units per s and per s²). Over a step from `t0` the input is
/// the polynomial `u(t0 + dt) = u + u' dt + u'' dt² / 2`.
#[derive(Debug)]
pub struct MovingInput<M> {
    /// Its value reference.
    pub vr: u32,
    get: fn(&M) -> f64,
    set: fn(&mut M, f64),
    /// `[u', u'']`, 0 until the master sets them.
    pub derivatives: [f64; MAX_INPUT_ORDER],
}

// Derived Clone/Copy would demand M: Clone; fn pointers are always Copy.
impl<M> Clone for MovingInput<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M> Copy for MovingInput<M> {}

impl<M> MovingInput<M> {
    pub fn new(vr: u32, get: fn(&M) -> f64, set: fn(&mut M, f64)) -> Self {
        Self {
            vr,
            get,
            set,
            derivatives: [0.0; MAX_INPUT_ORDER],
        }
    }

    /// Whether the input changes over a step.
    #[inline]
    pub fn moves(&self) -> bool {
        self.derivatives.iter().any(|d| *d != 0.0)
    }

    /// The input `dt` after the start of the step, whose value at the start
    /// `start` holds.
    #[inline]
    pub fn value_at(&self, start: &M, dt: f64) -> f64 {
        let [d1, d2] = self.derivatives;
        (self.get)(start) + d1 * dt + 0.5 * d2 * dt * dt
    }

    /// Sets the input of `model` to its value `dt` after the start of the
    /// step, as `start` holds it there.
    #[inline]
    pub fn apply(&self, start: &M, model: &mut M, dt: f64) {
        (self.set)(model, self.value_at(start, dt));
    }

    /// The step's epilogue: the input and its first derivative move `dt`
    /// along the polynomial (`u''` stays), so that an input set once with
    /// its derivatives goes on as that polynomial until the master sets it
    /// again.
    pub fn advance(&mut self, model: &mut M, dt: f64) {
        let u = self.value_at(model, dt);
        (self.set)(model, u);
        self.derivatives[0] += self.derivatives[1] * dt;
    }
}
