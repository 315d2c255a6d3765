//! The simulation an instance carries, in the terms both FMI versions share:
//! the model, time, the experiment's settings, the integrator and the
//! inputs' motion. Everything an FMU state holds is here (but the machine
//! state, which each FMI version names in its own terms).
//!
//! - [`values`]: getting and setting variables;
//! - [`derivatives`]: directional and output derivatives from the declared
//!   partials;
//! - [`stepping`]: the Co-Simulation step (check, integrate, settle);
//! - [`crossing`]: where the bound is reached inside a step.

pub(crate) mod crossing;
pub(crate) mod derivatives;
pub(crate) mod stepping;
pub(crate) mod values;

use crate::declarations::{input_vrs, variable};
use crate::input::MovingInput;
use crate::model::{Access, FmuModel};
use crate::solver::{Solver, StateVector};
use crate::status::{Refusal, Status};

/// Everything an FMU state holds: what is needed to continue bit for bit.
#[derive(Debug, Clone)]
pub(crate) struct Simulation<M: FmuModel> {
    pub model: M,
    /// s
    pub time: f64,
    /// s
    pub start_time: f64,
    /// s, when defined
    pub stop_time: Option<f64>,
    /// Relative tolerance of the error-controlled integrator.
    pub tolerance: f64,
    pub solver: Solver<M::State>,
    /// s, where the last step got to.
    pub last_successful_time: f64,
    /// Whether the FMU cannot go on (after a failed step).
    pub terminated: bool,
    /// The continuous Real inputs in declaration order, with their
    /// derivatives.
    pub inputs: Vec<MovingInput<M>>,
    /// Whether an input changed since the last communication point (or the
    /// end of initialization): the next step then lands on its end.
    pub inputs_changed: bool,
    /// What the integrator did since instantiation or reset. Not part of
    /// an FMU state: restoring one keeps the instance's counts.
    pub work: Work,
}

/// The integrator's work, logged at termination.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Work {
    /// Internal steps, accepted or rejected.
    pub steps: u64,
    /// Evaluations of the model's right-hand side.
    pub right_hand_sides: u64,
    /// Evaluations of its Jacobian (implicit methods).
    pub jacobians: u64,
    /// Starts of the integrator from the state at a communication point.
    pub restarts: u64,
    /// Of the internal steps, the trials that were not accepted (error
    /// control, failures): the rest are the accepted steps, each reported
    /// to an FMI 3.0 intermediate-update callback.
    pub rejected: u64,
}

impl std::fmt::Display for Work {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} internal steps, {} right-hand sides, {} Jacobians, {} restarts, {} of the internal steps rejected",
            self.steps, self.right_hand_sides, self.jacobians, self.restarts, self.rejected
        )
    }
}

/// The smallest relative tolerance the integrator is given: below it the
/// error control asks for more than f64 arithmetic can deliver.
pub const MIN_TOLERANCE: f64 = 1e-14;

/// Values the FMU computed are handed out only when finite: finite but
/// absurd states (set by the importer, or restored) can overflow them. The
/// refusal has `status` (Model Exchange derivatives: Discard, the FMI way
/// to ask the importer's integrator for a smaller step) and names `what`.
pub(crate) fn computed(values: &[f64], what: &str, status: Status) -> Result<(), Refusal> {
    match values.iter().find(|v| !v.is_finite()) {
        None => Ok(()),
        Some(v) => Err(Refusal {
            status,
            message: format!("{what}: a value computed at these states is {v} (not finite)"),
        }),
    }
}

/// Two times that differ by rounding only (relative 1e-12, absolute near 0).
pub fn same_time(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}

impl<M: FmuModel> Simulation<M> {
    /// A freshly instantiated simulation at its start values.
    pub fn new() -> Self {
        let model = M::new();
        let de = M::INFO.default_experiment;
        let solver = model.solver(de.tolerance);
        let inputs = input_vrs::<M>()
            .into_iter()
            .filter_map(|vr| match variable::<M>(vr)?.access {
                Access::Real {
                    get,
                    set: Some(set),
                } => Some(MovingInput::new(vr, get, set)),
                _ => None,
            })
            .collect();
        Self {
            model,
            time: de.start_time,
            start_time: de.start_time,
            stop_time: None,
            tolerance: de.tolerance,
            solver,
            last_successful_time: de.start_time,
            terminated: false,
            inputs,
            inputs_changed: false,
            work: Work::default(),
        }
    }

    /// The experiment's tolerance and times (`fmi2SetupExperiment`,
    /// `fmi3EnterInitializationMode`). `Ok(Some(why))`: accepted with a
    /// warning.
    pub fn set_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<Option<String>, Refusal> {
        let mut warning = None;
        let tolerance = match tolerance {
            Some(tol) if !(tol > 0.0 && tol < 1.0) => {
                return Err(Refusal::error(format!(
                    "tolerance = {tol} must be a relative tolerance in (0, 1)"
                )));
            }
            Some(tol) if tol < MIN_TOLERANCE => {
                warning = Some(format!(
                    "the tolerance {tol:e} is below what f64 resolves; using {MIN_TOLERANCE:e}"
                ));
                Some(MIN_TOLERANCE)
            }
            other => other,
        };
        if !start_time.is_finite() {
            return Err(Refusal::error(format!(
                "startTime = {start_time} is not finite"
            )));
        }
        if let Some(stop) = stop_time {
            if !(stop.is_finite() && stop >= start_time) {
                return Err(Refusal::error(format!(
                    "stopTime = {stop} must be finite and >= startTime = {start_time}"
                )));
            }
        }
        self.tolerance = tolerance.unwrap_or(M::INFO.default_experiment.tolerance);
        self.start_time = start_time;
        self.time = start_time;
        self.last_successful_time = start_time;
        self.stop_time = stop_time;
        Ok(warning)
    }

    /// Leaving initialization: the parameters are checked once more and the
    /// integrator they select is built.
    pub fn initialize(&mut self) -> Result<(), Refusal> {
        self.model.check().map_err(Refusal::error)?;
        self.solver = self.model.solver(self.tolerance);
        // The values set until now are where the run starts from.
        self.inputs_changed = false;
        Ok(())
    }

    /// Whether any input moves over a step.
    pub fn inputs_move(&self) -> bool {
        self.inputs.iter().any(MovingInput::moves)
    }

    // Model Exchange: the importer's integrator owns time and states.

    pub fn set_time(&mut self, t: f64) -> Result<(), Refusal> {
        if !t.is_finite() {
            return Err(Refusal::error(format!("time = {t} is not finite")));
        }
        self.time = t;
        Ok(())
    }

    fn check_nx(nx: usize) -> Result<(), Refusal> {
        let n = <M::State as StateVector>::DIM;
        if nx == n {
            Ok(())
        } else {
            Err(Refusal::error(format!(
                "nx = {nx}, but the model has {n} continuous states"
            )))
        }
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), Refusal> {
        Self::check_nx(x.len())?;
        if let Some(v) = x.iter().find(|v| !v.is_finite()) {
            return Err(Refusal::error(format!("state value {v} is not finite")));
        }
        let mut states = self.model.states();
        states.as_mut_slice().copy_from_slice(x);
        self.model.set_states(&states);
        Ok(())
    }

    pub fn get_continuous_states(&self, x: &mut [f64]) -> Result<(), Refusal> {
        Self::check_nx(x.len())?;
        x.copy_from_slice(self.model.states().as_slice());
        Ok(())
    }

    pub fn get_derivatives(&self, dx: &mut [f64]) -> Result<(), Refusal> {
        Self::check_nx(dx.len())?;
        let m = &self.model;
        dx.copy_from_slice(m.derivatives(self.time, &m.states()).as_slice());
        computed(dx, "the state derivatives", Status::Discard)
    }

    /// Every state has nominal 1 (the tolerance is absolute and relative alike).
    pub fn get_nominals(&self, nominals: &mut [f64]) -> Result<(), Refusal> {
        Self::check_nx(nominals.len())?;
        nominals.iter_mut().for_each(|v| *v = 1.0);
        Ok(())
    }
}

impl<M: FmuModel> Default for Simulation<M> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_model::Oscillator;

    #[test]
    fn tolerances_outside_zero_one_are_refused_and_tiny_ones_clamped() {
        let mut sim = Simulation::<Oscillator>::new();
        let default = Oscillator::INFO.default_experiment.tolerance;
        for bad in [0.0, -1e-6, 1.0, 10.0, f64::NAN, f64::INFINITY] {
            assert!(sim.set_experiment(Some(bad), 0.0, None).is_err(), "{bad}");
            assert_eq!(sim.tolerance, default);
        }
        assert!(matches!(
            sim.set_experiment(Some(1e-20), 0.0, None),
            Ok(Some(_))
        ));
        assert_eq!(sim.tolerance, MIN_TOLERANCE);
        assert_eq!(sim.set_experiment(Some(1e-6), 0.0, None), Ok(None));
        assert_eq!(sim.tolerance, 1e-6);
    }

    #[test]
    fn bad_times_are_refused() {
        let mut sim = Simulation::<Oscillator>::new();
        assert!(sim.set_experiment(None, f64::NAN, None).is_err());
        assert!(sim.set_experiment(None, 1.0, Some(0.5)).is_err());
        assert!(sim.set_experiment(None, 1.0, Some(f64::INFINITY)).is_err());
        assert_eq!(sim.time, 0.0, "a refused call changes nothing");
    }

    #[test]
    fn same_time_allows_rounding_only() {
        assert!(same_time(10.0, 10.0 + 1e-14));
        assert!(same_time(0.0, 1e-13));
        assert!(!same_time(10.0, 10.0 + 1e-9));
        assert!(!same_time(0.0, 1e-9));
    }
}
