//! One FMU instance of either FMI version: the simulation it carries, its
//! machine state, and what the calls both versions share do to it. Safe
//! Rust; the C layer ([`crate::boundary`]) has already checked the pointers
//! and the call's state against the version's table.
//!
//! Every method either succeeds or returns a refusal and leaves the
//! instance exactly as it was. The calls of one version only are in
//! `fmi2::instance` and `fmi3::instance`.

use crate::logging::Logger;
use crate::model::FmuModel;
use crate::model::Phase;
use crate::simulation::Simulation;
use crate::simulation::values::Scalar;
use crate::status::{CallResult, Refusal, Status};
use crate::version::{Interface, State, Version};

/// An FMU instance: the simulation, and what it needs to talk to its importer.
pub struct Instance<M: FmuModel, V: Version> {
    pub(crate) logger: Logger<V::Sink>,
    /// What it was instantiated for.
    pub(crate) interface: Interface,
    /// The GUID's (FMI 2.0) or instantiation token's (FMI 3.0) bytes: tags
    /// FMU states so that a foreign one is refused.
    pub(crate) id: [u8; 16],
    pub(crate) state: V::State,
    pub(crate) sim: Simulation<M>,
    pub(crate) importer: V::Importer,
}

impl<M: FmuModel, V: Version> Instance<M, V> {
    pub(crate) fn new(
        logger: Logger<V::Sink>,
        interface: Interface,
        id: [u8; 16],
        importer: V::Importer,
    ) -> Self {
        Self {
            logger,
            interface,
            id,
            state: V::INSTANTIATED,
            sim: Simulation::new(),
            importer,
        }
    }

    pub(crate) fn log(&self, status: Status, message: &str) {
        self.logger.problem(status, message);
    }

    /// `SetDebugLogging`: the categories by name.
    pub fn set_debug_logging(&mut self, logging_on: bool, categories: &[&str]) -> CallResult {
        self.logger
            .set_debug_logging(logging_on, categories)
            .map_err(Refusal::error)?;
        Ok(Status::Ok)
    }

    /// What the machine state allows to be set, and its name.
    pub(crate) fn phase(&self) -> (Phase, &'static str) {
        (V::phase(self.state), self.state.name())
    }

    /// `fmi2Terminate` / `fmi3Terminate`.
    pub fn terminate(&mut self) -> CallResult {
        self.state = V::TERMINATED;
        let (t, work) = (self.sim.time, self.sim.work);
        self.logger
            .event(|| format!("terminated at t = {t} s; the integrator's work: {work}"));
        Ok(Status::Ok)
    }

    /// `fmi2Reset` / `fmi3Reset`: back to the start values.
    pub fn reset(&mut self) -> CallResult {
        self.state = V::INSTANTIATED;
        self.sim = Simulation::new();
        self.logger
            .event(|| "reset to the start values (state instantiated)".into());
        Ok(Status::Ok)
    }

    /// The experiment (`fmi2SetupExperiment`, `fmi3EnterInitializationMode`),
    /// a warning logged under `function` when the tolerance was raised.
    pub(crate) fn experiment(
        &mut self,
        function: &str,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> CallResult {
        let warning = self.sim.set_experiment(tolerance, start_time, stop_time)?;
        if let Some(why) = &warning {
            self.log(Status::Warning, &format!("{function}: {why}"));
        }
        let tolerance = self.sim.tolerance;
        self.logger.event(|| {
            format!(
                "experiment: start {start_time} s, stop {stop_time:?} s, tolerance {tolerance:e}"
            )
        });
        Ok(match warning {
            Some(_) => Status::Warning,
            None => Status::Ok,
        })
    }

    /// Leaving initialization mode for `next`.
    pub(crate) fn initialized(&mut self, next: V::State) -> CallResult {
        self.sim.initialize()?;
        self.state = next;
        let sim = &self.sim;
        self.logger.event(|| {
            format!(
                "initialized at t = {} s (tolerance {:e})",
                sim.time, sim.tolerance
            )
        });
        Ok(Status::Ok)
    }

    /// `Get{Real,Integer,Float64,Int32}`.
    pub fn get<T: Scalar>(&self, vrs: &[u32], values: &mut [T]) -> CallResult {
        self.sim.get(vrs, values)?;
        Ok(Status::Ok)
    }

    /// `Set{Real,Integer,Float64,Int32}` (see `Simulation::set`).
    pub fn set<T: Scalar>(&mut self, vrs: &[u32], values: &[T]) -> CallResult {
        self.sim.set(self.phase(), vrs, values)?;
        Ok(Status::Ok)
    }

    /// Get/Set of a type the model has no variables of.
    pub fn no_variables(&self, vrs: &[u32], kind: &str) -> CallResult {
        Simulation::<M>::no_variables(vrs, kind)?;
        Ok(Status::Ok)
    }

    /// `fmi2GetDirectionalDerivative` / `fmi3GetDirectionalDerivative`:
    /// `dv_unknown` = the Jacobian of `unknowns` by `knowns` times `dv_known`.
    pub fn directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> CallResult {
        let product = crate::simulation::derivatives::Product::Directional;
        self.sim
            .jacobian_product(product, (unknowns, knowns), dv_known, dv_unknown)?;
        Ok(Status::Ok)
    }

    /// `fmi2GetRealOutputDerivatives`, `fmi3GetOutputDerivatives`: the time
    /// derivative of order `orders[i]` of output `vrs[i]`.
    pub fn get_output_derivatives(
        &self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> CallResult {
        self.sim.output_derivatives(vrs, orders, values)?;
        Ok(Status::Ok)
    }

    // Model Exchange: the importer's integrator owns time and the states.

    /// `fmi2SetTime` / `fmi3SetTime` (Model Exchange).
    pub fn set_time(&mut self, t: f64) -> CallResult {
        self.sim.set_time(t)?;
        Ok(Status::Ok)
    }

    /// Sets the continuous states (Model Exchange).
    pub fn set_continuous_states(&mut self, x: &[f64]) -> CallResult {
        self.sim.set_continuous_states(x)?;
        Ok(Status::Ok)
    }

    /// Reads the continuous states (Model Exchange).
    pub fn get_continuous_states(&self, x: &mut [f64]) -> CallResult {
        self.sim.get_continuous_states(x)?;
        Ok(Status::Ok)
    }

    /// Reads the state derivatives (Model Exchange).
    pub fn get_derivatives(&self, dx: &mut [f64]) -> CallResult {
        self.sim.get_derivatives(dx)?;
        Ok(Status::Ok)
    }

    /// Reads the states' nominal values (all 1).
    pub fn get_nominals(&self, nominals: &mut [f64]) -> CallResult {
        self.sim.get_nominals(nominals)?;
        Ok(Status::Ok)
    }
}
