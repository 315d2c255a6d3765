//! The calls of FMI 3.0 Model Exchange alone (FMI 3.0.2, 3.2): the bound as
//! the one event indicator.

use crate::fmi3::Instance;
use crate::fmi3::c_types::fmi3Boolean;
use crate::fmi3::instance::bound_indicator_vr;
use crate::fmi3::states::MachineState;
use crate::model::FmuModel;
use crate::solver::StateVector;
use crate::status::{CallResult, Refusal, Status};

/// How many event indicators the model has: its bound's, if any.
pub(crate) fn event_indicators<M: FmuModel>() -> usize {
    (bound_indicator_vr::<M>() != u32::MAX) as usize
}

impl<M: FmuModel> Instance<M> {
    /// `fmi3EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self) -> CallResult {
        self.state = MachineState::ContinuousTimeMode;
        Ok(Status::Ok)
    }

    /// `fmi3CompletedIntegratorStep`: no step event, never a request to stop.
    pub fn completed_integrator_step3(
        &mut self,
        enter_event_mode: &mut fmi3Boolean,
        terminate: &mut fmi3Boolean,
    ) -> CallResult {
        *enter_event_mode = 0;
        *terminate = 0;
        Ok(Status::Ok)
    }

    /// `fmi3GetEventIndicators`: the bound's indicator, if any.
    pub fn get_event_indicators3(&self, z: &mut [f64]) -> CallResult {
        let n = event_indicators::<M>();
        if z.len() != n {
            return Err(Refusal::error(format!(
                "nEventIndicators = {}, but the model has {n}",
                z.len()
            )));
        }
        if let Some(z) = z.first_mut() {
            *z = self.bound_indicator();
        }
        Ok(Status::Ok)
    }

    /// `fmi3GetNumberOfEventIndicators`.
    pub fn number_of_event_indicators(&self, n: &mut usize) -> CallResult {
        *n = event_indicators::<M>();
        Ok(Status::Ok)
    }

    /// `fmi3GetNumberOfContinuousStates`.
    pub fn number_of_continuous_states(&self, n: &mut usize) -> CallResult {
        *n = <M::State as StateVector>::DIM;
        Ok(Status::Ok)
    }
}
