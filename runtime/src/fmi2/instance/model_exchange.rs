//! The calls of the Model Exchange interface (FMI 2.0.5, section 3): the
//! importer's integrator owns time and the continuous states.

use crate::fmi2::Instance;
use crate::fmi2::c_types::fmi2EventInfo;
use crate::fmi2::states::MachineState;
use crate::model::FmuModel;
use crate::status::{CallResult, Refusal, Status};

impl<M: FmuModel> Instance<M> {
    /// `fmi2EnterEventMode`.
    pub fn enter_event_mode(&mut self) -> CallResult {
        self.state = MachineState::EventMode;
        Ok(Status::Ok)
    }

    /// `fmi2NewDiscreteStates`: this model has no discrete states, no state
    /// events and no time events.
    pub fn new_discrete_states(&mut self, info: &mut fmi2EventInfo) -> CallResult {
        *info = fmi2EventInfo {
            new_discrete_states_needed: 0,
            terminate_simulation: 0,
            nominals_of_continuous_states_changed: 0,
            values_of_continuous_states_changed: 0,
            next_event_time_defined: 0,
            next_event_time: 0.0,
        };
        Ok(Status::Ok)
    }

    /// `fmi2EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self) -> CallResult {
        self.state = MachineState::ContinuousTimeMode;
        Ok(Status::Ok)
    }

    /// `fmi2CompletedIntegratorStep`: no step event, never a request to stop.
    pub fn completed_integrator_step(
        &mut self,
        enter_event_mode: &mut i32,
        terminate: &mut i32,
    ) -> CallResult {
        *enter_event_mode = 0;
        *terminate = 0;
        Ok(Status::Ok)
    }

    /// `fmi2GetEventIndicators` (the model has none).
    pub fn get_event_indicators(&self, indicators: &[f64]) -> CallResult {
        match indicators.len() {
            0 => Ok(Status::Ok),
            n => Err(Refusal::error(format!(
                "ni = {n}, but the model has no event indicators"
            ))),
        }
    }
}
