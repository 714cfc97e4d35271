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

crate::instance::life_cycle_states! {
    magic: 0x464d_4933_474c_5545, // "FMI3GLUE"
    states: [
        /// After instantiation / `fmi3Reset`.
        Instantiated = 0,
        /// Configuration Mode (never entered: no structural parameters).
        ConfigurationMode = 1,
        /// After `fmi3EnterInitializationMode`.
        InitializationMode = 2,
        /// Event Mode (Model Exchange after initialization and `fmi3EnterEventMode`).
        EventMode = 3,
        /// Continuous-Time Mode (Model Exchange).
        ContinuousTimeMode = 4,
        /// Step Mode (Co-Simulation after initialization).
        StepMode = 5,
        /// Intermediate Update Mode (never entered).
        IntermediateUpdateMode = 6,
        /// Clock Activation Mode (never entered).
        ClockActivationMode = 7,
        /// Reconfiguration Mode (never entered).
        ReconfigurationMode = 8,
        /// After `fmi3Terminate`.
        Terminated = 9,
        /// After a call returned `fmi3Error`.
        Error = 10,
        /// After a call returned `fmi3Fatal`.
        Fatal = 11,
    ],
    instantiated: Instantiated,
    initialization_mode: InitializationMode,
    stepping: StepMode,
    after_discard: StepMode,
    event_mode: EventMode,
    continuous_time_mode: ContinuousTimeMode,
    terminated: Terminated,
    type_names: ["Float64", "Int32", "Boolean", "String"],
}

macro_rules! mask {
    ($($s:ident)|*) => { StateMask(0 $(| ModelState::$s as u16)*) };
}

/// The one list of FMI 3.0 functions: the instance-less ones, the ones that take an instance
/// (C name `fmi3` + the variant name), the value types (a getter and a setter each) and the
/// clock functions. It generates [`Fmi3Function`], [`Fmi3Function::name`] (used in the
/// state-machine messages) and [`crate::fmi3::EXPORTED_FUNCTIONS`] (which the packager checks
/// built binaries against and the tests check the export macro against).
macro_rules! fmi3_functions {
    (
        without_instance: [$($free:ident),* $(,)?],
        with_instance: [$($variant:ident),* $(,)?],
        value_types: [$($ty:ident),* $(,)?],
        clock: [$($clock:ident),* $(,)?] $(,)?
    ) => {
        /// Every FMI 3.0 function that takes an instance.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[allow(missing_docs)]
        pub enum Fmi3Function {
            $($variant,)*
            /// `fmi3GetFloat64` and the other getters of value types (Float32 … UInt64,
            /// Boolean, String, Binary).
            Get(&'static str),
            /// The setters of value types.
            Set(&'static str),
            /// Clock functions (`fmi3GetClock`, `fmi3SetClock`, intervals, shifts).
            Clock(&'static str),
        }

        impl Fmi3Function {
            /// The C name, e.g. `fmi3DoStep`.
            pub fn name(self) -> &'static str {
                match self {
                    $(Fmi3Function::$variant => concat!("fmi3", stringify!($variant)),)*
                    Fmi3Function::Get(name) | Fmi3Function::Set(name) | Fmi3Function::Clock(name) => name,
                }
            }
        }

        /// The names of every FMI 3.0 function [`crate::export_fmi3!`] exports.
        pub const EXPORTED_FUNCTIONS: &[&str] = &[
            $(concat!("fmi3", stringify!($free)),)*
            $(concat!("fmi3", stringify!($variant)),)*
            $(concat!("fmi3Get", stringify!($ty)), concat!("fmi3Set", stringify!($ty)),)*
            $(concat!("fmi3", stringify!($clock)),)*
        ];
    };
}

fmi3_functions! {
    without_instance: [
        GetVersion,
        InstantiateModelExchange,
        InstantiateCoSimulation,
        InstantiateScheduledExecution,
    ],
    with_instance: [
        SetDebugLogging,
        FreeInstance,
        EnterInitializationMode,
        ExitInitializationMode,
        EnterEventMode,
        Terminate,
        Reset,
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
        EvaluateDiscreteStates,
        UpdateDiscreteStates,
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
        EnterStepMode,
        GetOutputDerivatives,
        DoStep,
        ActivateModelPartition,
    ],
    value_types: [
        Float32, Float64, Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, UInt64, Boolean, String,
        Binary,
    ],
    clock: [
        GetClock,
        SetClock,
        GetIntervalDecimal,
        GetIntervalFraction,
        GetShiftDecimal,
        GetShiftFraction,
        SetIntervalDecimal,
        SetIntervalFraction,
        SetShiftDecimal,
        SetShiftFraction,
    ],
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
