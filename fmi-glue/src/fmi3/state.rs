//! The FMI 3.0 life cycle as data: instance states as bit flags and, per function, the mask of
//! states in which it may be called (FMI 3.0 sections 3.2 and 4.2, state machines of Model
//! Exchange and Co-Simulation), the same approach as [`crate::fmi2::state`].
//!
//! Scope: no event mode in Co-Simulation (`hasEventMode="false"`), no clocks, no structural
//! parameters, no intermediate update, no Scheduled Execution. The states those features need
//! exist (so that messages can name them) but are never entered. As in FMI 2, `Error` and `Fatal`
//! are states of their own and `fmi3FreeInstance` is accepted in every state. After a
//! discarded `fmi3DoStep` the instance stays in Step Mode (FMI 3 has no StepFailed state); the
//! master learns the reached time from `lastSuccessfulTime`.

use crate::instance::Interface;
use crate::variables::SetPhase;

/// Life-cycle state of an FMI 3 instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u16)]
pub enum ModelState {
    /// After instantiation / `fmi3Reset`.
    Instantiated = 1 << 0,
    /// Configuration Mode (never entered: no structural parameters).
    ConfigurationMode = 1 << 1,
    /// After `fmi3EnterInitializationMode`.
    InitializationMode = 1 << 2,
    /// Event Mode (Model Exchange after initialization and `fmi3EnterEventMode`).
    EventMode = 1 << 3,
    /// Continuous-Time Mode (Model Exchange).
    ContinuousTimeMode = 1 << 4,
    /// Step Mode (Co-Simulation after initialization).
    StepMode = 1 << 5,
    /// Intermediate Update Mode (never entered).
    IntermediateUpdateMode = 1 << 6,
    /// Clock Activation Mode (never entered).
    ClockActivationMode = 1 << 7,
    /// Reconfiguration Mode (never entered).
    ReconfigurationMode = 1 << 8,
    /// After `fmi3Terminate`.
    Terminated = 1 << 9,
    /// After a call returned `fmi3Error`.
    Error = 1 << 10,
    /// After a call returned `fmi3Fatal`.
    Fatal = 1 << 11,
}

const ALL_STATES: [ModelState; 12] = [
    ModelState::Instantiated,
    ModelState::ConfigurationMode,
    ModelState::InitializationMode,
    ModelState::EventMode,
    ModelState::ContinuousTimeMode,
    ModelState::StepMode,
    ModelState::IntermediateUpdateMode,
    ModelState::ClockActivationMode,
    ModelState::ReconfigurationMode,
    ModelState::Terminated,
    ModelState::Error,
    ModelState::Fatal,
];

impl ModelState {
    /// Name used in messages.
    pub fn name(self) -> &'static str {
        match self {
            ModelState::Instantiated => "Instantiated",
            ModelState::ConfigurationMode => "ConfigurationMode",
            ModelState::InitializationMode => "InitializationMode",
            ModelState::EventMode => "EventMode",
            ModelState::ContinuousTimeMode => "ContinuousTimeMode",
            ModelState::StepMode => "StepMode",
            ModelState::IntermediateUpdateMode => "IntermediateUpdateMode",
            ModelState::ClockActivationMode => "ClockActivationMode",
            ModelState::ReconfigurationMode => "ReconfigurationMode",
            ModelState::Terminated => "Terminated",
            ModelState::Error => "Error",
            ModelState::Fatal => "Fatal",
        }
    }
}

impl crate::instance::Lifecycle for ModelState {
    const MAGIC: u64 = 0x464d_4933_474c_5545; // "FMI3GLUE"
    const INSTANTIATED: Self = ModelState::Instantiated;
    const ERROR: Self = ModelState::Error;
    const FATAL: Self = ModelState::Fatal;
    const INITIALIZATION_MODE: Self = ModelState::InitializationMode;
    const STEPPING: Self = ModelState::StepMode;
    const AFTER_DISCARD: Self = ModelState::StepMode;
    const EVENT_MODE: Self = ModelState::EventMode;
    const CONTINUOUS_TIME_MODE: Self = ModelState::ContinuousTimeMode;
    const TERMINATED: Self = ModelState::Terminated;
    fn name(self) -> &'static str {
        ModelState::name(self)
    }
    fn code(self) -> u16 {
        self as u16
    }
    fn from_code(code: u16) -> Option<ModelState> {
        ALL_STATES.into_iter().find(|s| *s as u16 == code)
    }
    fn all() -> &'static [Self] {
        &ALL_STATES
    }
    fn set_phase(self) -> Option<SetPhase> {
        match self {
            ModelState::Instantiated => Some(SetPhase::Instantiated),
            ModelState::InitializationMode => Some(SetPhase::Initialization),
            ModelState::StepMode | ModelState::EventMode => Some(SetPhase::Stepping),
            ModelState::ContinuousTimeMode => Some(SetPhase::ContinuousTime),
            _ => None,
        }
    }
}

/// A set of [`ModelState`]s.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateMask(u16);

impl StateMask {
    /// Whether `s` is in the set.
    pub const fn contains(self, s: ModelState) -> bool {
        self.0 & (s as u16) != 0
    }
}

macro_rules! mask {
    ($($s:ident)|*) => { StateMask(0 $(| ModelState::$s as u16)*) };
}

/// Every FMI 3.0 function that takes an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum Fmi3Function {
    SetDebugLogging,
    FreeInstance,
    EnterInitializationMode,
    ExitInitializationMode,
    EnterEventMode,
    Terminate,
    Reset,
    /// `fmi3GetFloat64` and the other getters of value types (Float32 … UInt64, Boolean,
    /// String, Binary).
    Get(&'static str),
    /// The setters of value types.
    Set(&'static str),
    GetNumberOfVariableDependencies,
    GetVariableDependencies,
    GetFMUState,
    SetFMUState,
    FreeFMUState,
    SerializedFMUStateSize,
    SerializeFMUState,
    DeserializeFMUState,
    GetDirectionalDerivative,
    GetAdjointDerivative,
    EnterConfigurationMode,
    ExitConfigurationMode,
    /// Clock functions (`fmi3GetClock`, `fmi3SetClock`, intervals, shifts).
    Clock(&'static str),
    EvaluateDiscreteStates,
    UpdateDiscreteStates,
    // Model Exchange
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetContinuousStateDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    GetNumberOfEventIndicators,
    GetNumberOfContinuousStates,
    // Co-Simulation
    EnterStepMode,
    GetOutputDerivatives,
    DoStep,
    // Scheduled Execution
    ActivateModelPartition,
}

const ANY: StateMask = mask!(
    Instantiated
        | ConfigurationMode
        | InitializationMode
        | EventMode
        | ContinuousTimeMode
        | StepMode
        | IntermediateUpdateMode
        | ClockActivationMode
        | ReconfigurationMode
        | Terminated
        | Error
        | Fatal
);
const NOT_FATAL: StateMask = StateMask(ANY.0 & !(ModelState::Fatal as u16));
const GETTERS: StateMask = mask!(
    InitializationMode
        | ConfigurationMode
        | ReconfigurationMode
        | EventMode
        | ContinuousTimeMode
        | StepMode
        | ClockActivationMode
        | IntermediateUpdateMode
        | Terminated
        | Error
);
const SETTERS: StateMask = mask!(
    Instantiated
        | ConfigurationMode
        | ReconfigurationMode
        | InitializationMode
        | EventMode
        | ContinuousTimeMode
        | StepMode
        | ClockActivationMode
        | IntermediateUpdateMode
);

impl Fmi3Function {
    /// The C name, e.g. `fmi3DoStep`.
    pub fn name(self) -> &'static str {
        use Fmi3Function::*;
        match self {
            SetDebugLogging => "fmi3SetDebugLogging",
            FreeInstance => "fmi3FreeInstance",
            EnterInitializationMode => "fmi3EnterInitializationMode",
            ExitInitializationMode => "fmi3ExitInitializationMode",
            EnterEventMode => "fmi3EnterEventMode",
            Terminate => "fmi3Terminate",
            Reset => "fmi3Reset",
            Get(name) | Set(name) | Clock(name) => name,
            GetNumberOfVariableDependencies => "fmi3GetNumberOfVariableDependencies",
            GetVariableDependencies => "fmi3GetVariableDependencies",
            GetFMUState => "fmi3GetFMUState",
            SetFMUState => "fmi3SetFMUState",
            FreeFMUState => "fmi3FreeFMUState",
            SerializedFMUStateSize => "fmi3SerializedFMUStateSize",
            SerializeFMUState => "fmi3SerializeFMUState",
            DeserializeFMUState => "fmi3DeserializeFMUState",
            GetDirectionalDerivative => "fmi3GetDirectionalDerivative",
            GetAdjointDerivative => "fmi3GetAdjointDerivative",
            EnterConfigurationMode => "fmi3EnterConfigurationMode",
            ExitConfigurationMode => "fmi3ExitConfigurationMode",
            EvaluateDiscreteStates => "fmi3EvaluateDiscreteStates",
            UpdateDiscreteStates => "fmi3UpdateDiscreteStates",
            EnterContinuousTimeMode => "fmi3EnterContinuousTimeMode",
            CompletedIntegratorStep => "fmi3CompletedIntegratorStep",
            SetTime => "fmi3SetTime",
            SetContinuousStates => "fmi3SetContinuousStates",
            GetContinuousStateDerivatives => "fmi3GetContinuousStateDerivatives",
            GetEventIndicators => "fmi3GetEventIndicators",
            GetContinuousStates => "fmi3GetContinuousStates",
            GetNominalsOfContinuousStates => "fmi3GetNominalsOfContinuousStates",
            GetNumberOfEventIndicators => "fmi3GetNumberOfEventIndicators",
            GetNumberOfContinuousStates => "fmi3GetNumberOfContinuousStates",
            EnterStepMode => "fmi3EnterStepMode",
            GetOutputDerivatives => "fmi3GetOutputDerivatives",
            DoStep => "fmi3DoStep",
            ActivateModelPartition => "fmi3ActivateModelPartition",
        }
    }

    /// The states in which the function may be called. Functions of features this glue does
    /// not implement (clocks, configuration mode, variable dependencies, output derivatives,
    /// scheduled execution) are "allowed" everywhere but Fatal, so that their call returns
    /// `fmi3Error` with a message that names the missing feature rather than the state.
    pub fn allowed(self) -> StateMask {
        use Fmi3Function::*;
        match self {
            SetDebugLogging => NOT_FATAL,
            FreeInstance => ANY,
            EnterInitializationMode => mask!(Instantiated),
            ExitInitializationMode => mask!(InitializationMode),
            EnterEventMode => mask!(ContinuousTimeMode | StepMode),
            Terminate => mask!(EventMode | ContinuousTimeMode | StepMode | ClockActivationMode),
            Reset => NOT_FATAL,
            Get(_) => GETTERS,
            Set(_) => SETTERS,
            GetFMUState
            | SetFMUState
            | FreeFMUState
            | SerializedFMUStateSize
            | SerializeFMUState
            | DeserializeFMUState => NOT_FATAL,
            GetDirectionalDerivative | GetAdjointDerivative => GETTERS,
            GetNumberOfVariableDependencies
            | GetVariableDependencies
            | EnterConfigurationMode
            | ExitConfigurationMode
            | Clock(_)
            | GetOutputDerivatives
            | ActivateModelPartition => NOT_FATAL,
            EvaluateDiscreteStates => mask!(InitializationMode | EventMode),
            UpdateDiscreteStates => mask!(EventMode),
            EnterContinuousTimeMode => mask!(EventMode),
            CompletedIntegratorStep => mask!(ContinuousTimeMode),
            SetTime => mask!(EventMode | ContinuousTimeMode),
            SetContinuousStates => mask!(EventMode | ContinuousTimeMode),
            GetContinuousStateDerivatives | GetEventIndicators | GetContinuousStates => {
                mask!(InitializationMode | EventMode | ContinuousTimeMode | Terminated | Error)
            }
            GetNominalsOfContinuousStates => mask!(
                Instantiated
                    | InitializationMode
                    | EventMode
                    | ContinuousTimeMode
                    | Terminated
                    | Error
            ),
            GetNumberOfEventIndicators | GetNumberOfContinuousStates => NOT_FATAL,
            EnterStepMode => mask!(EventMode),
            DoStep => mask!(StepMode),
        }
    }
}

impl crate::instance::ApiFunction for Fmi3Function {
    type State = ModelState;
    fn name(self) -> &'static str {
        Fmi3Function::name(self)
    }
    fn allowed_in(self, state: ModelState) -> bool {
        self.allowed().contains(state)
    }
    fn interface_only(self) -> Option<Interface> {
        use Fmi3Function::*;
        match self {
            EnterContinuousTimeMode
            | CompletedIntegratorStep
            | SetTime
            | SetContinuousStates
            | GetContinuousStateDerivatives
            | GetEventIndicators
            | GetContinuousStates
            | GetNominalsOfContinuousStates
            | GetNumberOfEventIndicators
            | GetNumberOfContinuousStates => Some(Interface::ModelExchange),
            EnterStepMode | GetOutputDerivatives | DoStep => Some(Interface::CoSimulation),
            _ => None,
        }
    }
}
