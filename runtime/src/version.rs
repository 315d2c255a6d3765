//! What an FMI version brings to the instance and the C boundary that both
//! versions share: its machine states, its table of allowed calls, and
//! where its log messages go.

use std::fmt;

use crate::logging::Sink;
use crate::model::Phase;
use crate::snapshot::MachineCode;

/// The interface an instance was instantiated for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    /// Model Exchange.
    ModelExchange,
    /// Co-Simulation.
    CoSimulation,
}

impl fmt::Display for Interface {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Interface::ModelExchange => "Model Exchange",
            Interface::CoSimulation => "Co-Simulation",
        })
    }
}

/// Which interface a function belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Belongs {
    /// Either interface.
    Both,
    /// The one interface.
    Only(Interface),
}

/// A machine state of one FMI version.
pub trait State: Copy + Eq + fmt::Display + MachineCode {
    /// Its bit in a call's mask of allowed states.
    fn bit(self) -> u16;
    /// Whether an instance of `interface` can be in this state.
    fn belongs_to(self, interface: Interface) -> bool;
    /// The standard's name, for messages.
    fn name(self) -> &'static str;
}

/// An entry of one FMI version's table of allowed calls.
pub trait Call: Copy {
    /// The C function's name, for log messages.
    fn name(self) -> &'static str;
    /// The states the call is allowed in (a mask of [`State::bit`]s).
    fn allowed(self) -> u16;
    /// The interface the function belongs to.
    fn interface(self) -> Belongs;

    /// Whether the call is allowed in `state`.
    fn is_allowed_in(self, state: impl State) -> bool {
        self.allowed() & state.bit() != 0
    }
}

/// One FMI version.
pub trait Version: Sized + 'static {
    /// The version's states.
    type State: State;
    /// The version's calls that take an instance.
    type Call: Call;
    /// How the version's instance logs.
    type Sink: Sink;
    /// What a Co-Simulation instance of this version keeps of its importer
    /// beyond the logger (FMI 3.0: event mode, early return, the
    /// intermediate-update callback).
    type Importer: fmt::Debug;
    /// The state after instantiation.
    const INSTANTIATED: Self::State;
    /// The state after termination.
    const TERMINATED: Self::State;
    /// Entered after an internal error (a caught panic).
    const ERROR: Self::State;
    /// The prefix of the C API's names ("fmi2", "fmi3"), for the call log's
    /// `fmi2Error` or `fmi3Error`.
    const PREFIX: &'static str;
    /// What a state allows to be set.
    fn phase(state: Self::State) -> Phase;
    /// The state after a call in `state` was refused with an error (FMI
    /// 3.0: Terminated; FMI 2.0 leaves room, and this runtime stays).
    fn refused(state: Self::State) -> Self::State {
        state
    }
    /// The state an instance is in while one of its calls has lent it to
    /// the importer's callback (FMI 3.0: Intermediate Update Mode): what the
    /// table allows there is all a call from that callback may do. `None`:
    /// no callback of this version may call the instance (FMI 2.0).
    const CALLBACK_STATE: Option<Self::State> = None;
    /// `GetFMUstate`: the states it is allowed in are those an FMU state
    /// can hold.
    const GET_FMU_STATE: Self::Call;
    /// Whether an instance of `interface` instantiated with `importer`'s
    /// options can be in `state`.
    fn possible(_state: Self::State, _interface: Interface, _importer: &Self::Importer) -> bool {
        true
    }
}

/// One version's `MachineState` enum with its codes (also the snapshot's
/// codes), `MachineState::ALL`, the standard's names for messages, and its
/// [`MachineCode`]: the generic part of both versions' state machines. Each
/// version lists its own states, which the standards define differently.
macro_rules! machine_states {
    (
        $(#[$doc:meta])*
        pub enum MachineState { $($(#[$sdoc:meta])* $state:ident = $code:expr => $name:literal,)* }
    ) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        #[repr(u8)]
        pub enum MachineState { $($(#[$sdoc])* $state = $code,)* }

        impl MachineState {
            pub const ALL: [MachineState; [$($name),*].len()] = [$(MachineState::$state),*];

            /// The standard's name of the state, for messages.
            fn standard_name(self) -> &'static str {
                match self { $(MachineState::$state => $name),* }
            }
        }

        impl std::fmt::Display for MachineState {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.standard_name())
            }
        }

        impl $crate::snapshot::MachineCode for MachineState {
            fn code(self) -> u8 {
                self as u8
            }

            fn from_code(code: u8) -> Option<Self> {
                Self::ALL.into_iter().find(|s| s.code() == code)
            }

            fn initialized(self) -> bool {
                !matches!(self, MachineState::Instantiated | MachineState::InitializationMode)
            }
        }
    };
}
pub(crate) use machine_states;

/// One version's table of allowed calls: the `Call` enum of every C entry
/// point that takes an instance, [`Call::ALL`](Call), and its [`Call`] impl
/// (`$prefix` makes the C names). Each version's table is its own data.
macro_rules! call_table {
    ($prefix:literal; $($call:ident = $mask:expr, $belongs:expr;)*) => {
        /// Every C entry point that takes an instance.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Call {
            $(
                #[doc = concat!("`", $prefix, stringify!($call), "`.")]
                $call
            ),*
        }

        impl Call {
            /// Every call, in the table's order.
            pub const ALL: &'static [Call] = &[$(Call::$call),*];
        }

        impl $crate::version::Call for Call {
            fn name(self) -> &'static str {
                match self { $(Call::$call => concat!($prefix, stringify!($call))),* }
            }

            fn allowed(self) -> u16 {
                match self { $(Call::$call => $mask),* }
            }

            fn interface(self) -> $crate::version::Belongs {
                match self { $(Call::$call => $belongs),* }
            }
        }
    };
}
pub(crate) use call_table;

/// The items of a [`Version`] impl that both versions spell alike: their
/// `states::MachineState` and `states::Call`, the three states both
/// standards name the same (Instantiated, Terminated, error), and
/// [`Version::phase`], where only the states after initialization in which
/// inputs may be set (`running`) differ; every other state is closed.
macro_rules! version_states {
    (running: $($running:ident)|+) => {
        type State = MachineState;
        type Call = Call;
        const INSTANTIATED: MachineState = MachineState::Instantiated;
        const TERMINATED: MachineState = MachineState::Terminated;
        const ERROR: MachineState = MachineState::Error;

        fn phase(state: MachineState) -> $crate::model::Phase {
            use $crate::model::Phase;
            match state {
                MachineState::Instantiated => Phase::Instantiated,
                MachineState::InitializationMode => Phase::Initialization,
                $(MachineState::$running)|+ => Phase::Running,
                MachineState::ContinuousTimeMode => Phase::ContinuousTime,
                _ => Phase::Closed,
            }
        }
    };
}
pub(crate) use version_states;
