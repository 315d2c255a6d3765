//! The state machines of Co-Simulation and Model Exchange and the one table
//! of which call is allowed in which state (FMI 2.0.5, sections 4.2.4 and
//! 3.2.3). An instance only ever enters the states of its own interface, so
//! one table serves both; [`interface`](version::Call::interface) says which functions belong to
//! one interface only.

use crate::version::{self, Belongs, Interface};

version::machine_states! {
    /// The states an instance can be in.
    ///
    /// `stepInProgress` and `stepCanceled` need asynchronous stepping, which this
    /// FMU does not offer (`canRunAsynchronuously="false"`), and `fatal` is never
    /// entered: nothing in one instance can damage another.
    pub enum MachineState {
        Instantiated = 1 << 0 => "instantiated",
        InitializationMode = 1 << 1 => "initializationMode",
        /// Co-Simulation: at a communication point.
        StepComplete = 1 << 2 => "stepComplete",
        /// Co-Simulation: after a step returned `fmi2Discard`.
        StepFailed = 1 << 3 => "stepFailed",
        Terminated = 1 << 4 => "terminated",
        /// Entered only after an internal error (a caught panic): the instance
        /// may be inconsistent, so only `fmi2Reset`, `fmi2FreeInstance` and
        /// `fmi2SetFMUstate` are allowed.
        Error = 1 << 5 => "error",
        /// Model Exchange: event mode.
        EventMode = 1 << 6 => "eventMode",
        /// Model Exchange: continuous-time mode.
        ContinuousTimeMode = 1 << 7 => "continuousTimeMode",
    }
}

impl version::State for MachineState {
    fn bit(self) -> u16 {
        self as u16
    }
    fn belongs_to(self, interface: Interface) -> bool {
        match self {
            MachineState::StepComplete | MachineState::StepFailed => {
                interface == Interface::CoSimulation
            }
            MachineState::EventMode | MachineState::ContinuousTimeMode => {
                interface == Interface::ModelExchange
            }
            _ => true,
        }
    }
    fn name(self) -> &'static str {
        self.standard_name()
    }
}

const INST: u16 = MachineState::Instantiated as u16;
const INIT: u16 = MachineState::InitializationMode as u16;
const DONE: u16 = MachineState::StepComplete as u16;
const FAIL: u16 = MachineState::StepFailed as u16;
const TERM: u16 = MachineState::Terminated as u16;
const ERR: u16 = MachineState::Error as u16;
const EVENT: u16 = MachineState::EventMode as u16;
const CONT: u16 = MachineState::ContinuousTimeMode as u16;
/// The initialized states of both interfaces.
const RUN: u16 = DONE | FAIL | EVENT | CONT;

use Interface::{CoSimulation as CS, ModelExchange as ME};

// The table. Set* is further restricted per variable (see `Instance::check_settable`).
version::call_table! {
    "fmi2";
    SetDebugLogging = INST | INIT | RUN | TERM | ERR, Belongs::Both;
    FreeInstance = INST | INIT | RUN | TERM | ERR, Belongs::Both;
    SetupExperiment = INST, Belongs::Both;
    EnterInitializationMode = INST, Belongs::Both;
    ExitInitializationMode = INIT, Belongs::Both;
    Terminate = DONE | FAIL | EVENT | CONT, Belongs::Both;
    Reset = INST | INIT | RUN | TERM | ERR, Belongs::Both;
    GetReal = INIT | RUN | TERM | ERR, Belongs::Both;
    GetInteger = INIT | RUN | TERM | ERR, Belongs::Both;
    GetBoolean = INIT | RUN | TERM | ERR, Belongs::Both;
    GetString = INIT | RUN | TERM | ERR, Belongs::Both;
    SetReal = INST | INIT | DONE | EVENT | CONT, Belongs::Both;
    SetInteger = INST | INIT | DONE | EVENT | CONT, Belongs::Both;
    SetBoolean = INST | INIT | DONE | EVENT | CONT, Belongs::Both;
    SetString = INST | INIT | DONE | EVENT | CONT, Belongs::Both;
    GetFMUstate = INST | INIT | RUN | TERM | ERR, Belongs::Both;
    SetFMUstate = INST | INIT | RUN | TERM | ERR, Belongs::Both;
    FreeFMUstate = INST | INIT | RUN | TERM | ERR, Belongs::Both;
    SerializedFMUstateSize = INST | INIT | RUN | TERM | ERR, Belongs::Both;
    SerializeFMUstate = INST | INIT | RUN | TERM | ERR, Belongs::Both;
    DeSerializeFMUstate = INST | INIT | RUN | TERM | ERR, Belongs::Both;
    GetDirectionalDerivative = INIT | RUN | TERM | ERR, Belongs::Both;
    // Model Exchange (3.2.3).
    EnterEventMode = EVENT | CONT, Belongs::Only(ME);
    NewDiscreteStates = EVENT, Belongs::Only(ME);
    EnterContinuousTimeMode = EVENT, Belongs::Only(ME);
    CompletedIntegratorStep = CONT, Belongs::Only(ME);
    SetTime = EVENT | CONT, Belongs::Only(ME);
    SetContinuousStates = CONT, Belongs::Only(ME);
    GetDerivatives = EVENT | CONT | TERM | ERR, Belongs::Only(ME);
    GetEventIndicators = INIT | EVENT | CONT | TERM | ERR, Belongs::Only(ME);
    GetContinuousStates = INIT | EVENT | CONT | TERM | ERR, Belongs::Only(ME);
    GetNominalsOfContinuousStates = INST | EVENT | CONT | TERM | ERR, Belongs::Only(ME);
    // Co-Simulation (4.2.4).
    SetRealInputDerivatives = INST | INIT | DONE, Belongs::Only(CS);
    GetRealOutputDerivatives = DONE | FAIL | TERM | ERR, Belongs::Only(CS);
    DoStep = DONE, Belongs::Only(CS);
    CancelStep = 0, Belongs::Only(CS);
    GetStatus = DONE | FAIL | TERM, Belongs::Only(CS);
    GetRealStatus = DONE | FAIL | TERM, Belongs::Only(CS);
    GetIntegerStatus = DONE | FAIL | TERM, Belongs::Only(CS);
    GetBooleanStatus = DONE | FAIL | TERM, Belongs::Only(CS);
    GetStringStatus = DONE | FAIL | TERM, Belongs::Only(CS);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::snapshot::MachineCode;
    use crate::version::{Call as _, State as _};

    #[test]
    fn every_state_code_round_trips() {
        assert!(!MachineState::StepComplete.belongs_to(Interface::ModelExchange));
        assert!(!MachineState::EventMode.belongs_to(Interface::CoSimulation));
        for s in MachineState::ALL {
            assert_eq!(MachineState::from_code(s.code()), Some(s));
        }
        assert_eq!(MachineState::from_code(0), None);
        assert_eq!(MachineState::from_code(3), None);
    }

    /// Spot checks against the standard's table (FMI 2.0.5, 4.2.4).
    #[test]
    fn table_matches_the_standard() {
        use MachineState::*;
        assert!(Call::DoStep.is_allowed_in(StepComplete));
        assert!(!Call::DoStep.is_allowed_in(InitializationMode));
        assert!(!Call::DoStep.is_allowed_in(StepFailed));
        assert!(!Call::GetReal.is_allowed_in(Instantiated));
        assert!(Call::SetReal.is_allowed_in(Instantiated));
        assert!(!Call::SetReal.is_allowed_in(Terminated));
        assert!(Call::Terminate.is_allowed_in(StepFailed));
        assert!(!Call::EnterInitializationMode.is_allowed_in(InitializationMode));
        assert!(Call::Reset.is_allowed_in(Error));
        assert!(Call::SetFMUstate.is_allowed_in(Error));
        assert!(!Call::GetRealStatus.is_allowed_in(Instantiated));
        assert!(Call::Terminate.is_allowed_in(EventMode));
        assert!(Call::SetContinuousStates.is_allowed_in(ContinuousTimeMode));
        assert!(!Call::SetContinuousStates.is_allowed_in(EventMode));
        assert!(Call::NewDiscreteStates.is_allowed_in(EventMode));
        assert!(!Call::NewDiscreteStates.is_allowed_in(ContinuousTimeMode));
        assert!(Call::GetDirectionalDerivative.is_allowed_in(InitializationMode));
        assert!(!Call::GetDirectionalDerivative.is_allowed_in(Instantiated));
        // 31 instance functions of the common and CS API (the other three
        // take no instance), and the 10 of Model Exchange.
        assert_eq!(Call::ALL.len(), 41);
        let me = Call::ALL
            .iter()
            .filter(|c| c.interface() == Belongs::Only(ME))
            .count();
        assert_eq!(me, 10);
    }
}
