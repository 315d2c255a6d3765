//! The calls of the Co-Simulation interface (FMI 2.0.5, section 4).

use crate::fmi2::Instance;
use crate::fmi2::c_types as c;
use crate::fmi2::states::MachineState;
use crate::model::FmuModel;
use crate::simulation::stepping::StepEnd;
use crate::status::{CallResult, Refusal, Status};

/// `fmi2StatusKind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum StatusKind {
    DoStepStatus,
    PendingStatus,
    LastSuccessfulTime,
    Terminated,
}

impl StatusKind {
    fn from_c(kind: i32) -> Result<Self, Refusal> {
        match kind {
            c::fmi2DoStepStatus => Ok(Self::DoStepStatus),
            c::fmi2PendingStatus => Ok(Self::PendingStatus),
            c::fmi2LastSuccessfulTime => Ok(Self::LastSuccessfulTime),
            c::fmi2Terminated => Ok(Self::Terminated),
            _ => Err(Refusal::error(format!(
                "status kind {kind} is not an fmi2StatusKind"
            ))),
        }
    }
}

impl<M: FmuModel> Instance<M> {
    /// `fmi2DoStep`: check the step, integrate, settle what the master is
    /// told. A failure or the model's bound inside the step is `fmi2Discard`
    /// (the slave computed only a subinterval), with the FMU at
    /// `fmi2LastSuccessfulTime` and terminated.
    pub fn do_step(&mut self, t: f64, h: f64) -> CallResult {
        let t_end = self.sim.check_step(t, h)?;
        let (why, time) = match self.sim.integrate(t_end) {
            StepEnd::Reached => return Ok(Status::Ok),
            StepEnd::Failed { time, why } | StepEnd::Bound { time, why } => (why, time),
        };
        self.state = MachineState::StepFailed;
        self.log(
            Status::Discard,
            &format!("fmi2DoStep from {t} s to {t_end} s: {why}; the FMU stopped at {time} s"),
        );
        Ok(Status::Discard)
    }

    /// `fmi2SetRealInputDerivatives`.
    pub fn set_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> CallResult {
        self.sim.set_input_derivatives(vrs, orders, values)?;
        Ok(Status::Ok)
    }

    /// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`.
    pub fn get_real_status(&self, kind: i32, value: &mut f64) -> CallResult {
        match StatusKind::from_c(kind)? {
            StatusKind::LastSuccessfulTime => {
                *value = self.sim.last_successful_time;
                Ok(Status::Ok)
            }
            other => Ok(self.no_status("fmi2GetRealStatus", other)),
        }
    }

    /// `fmi2GetBooleanStatus`: `fmi2Terminated`.
    pub fn get_boolean_status(&self, kind: i32, value: &mut i32) -> CallResult {
        match StatusKind::from_c(kind)? {
            StatusKind::Terminated => {
                *value = self.sim.terminated as i32;
                Ok(Status::Ok)
            }
            other => Ok(self.no_status("fmi2GetBooleanStatus", other)),
        }
    }

    /// `fmi2GetStatus`, `fmi2GetIntegerStatus`, `fmi2GetStringStatus`: what
    /// they report exists only for asynchronous steps.
    pub fn status_not_available(&self, function: &str, kind: i32) -> CallResult {
        Ok(self.no_status(function, StatusKind::from_c(kind)?))
    }

    /// A status this function cannot report: `fmi2Discard`, as the standard asks.
    fn no_status(&self, function: &str, kind: StatusKind) -> Status {
        self.log(
            Status::Discard,
            &format!(
                "{function}: {kind:?} is not available from this function (no asynchronous steps)"
            ),
        );
        Status::Discard
    }
}
