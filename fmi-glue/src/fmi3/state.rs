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

/// Builds [`Fmi3Function`], [`Fmi3Function::name`] (used in the state-machine messages) and
/// [`crate::fmi3::EXPORTED_FUNCTIONS`] (which the packager checks built binaries against and the
/// tests check the exports against) from the one function table, `fmi3/functions.rs`.
macro_rules! fmi3_functions {
    (
        {}
        free: [$($ftag:ident $free:ident ($($fp:ident : $ft:ty),* $(,)?) -> $fret:ty => $ftarget:ident;)*],
        with_instance: [$($tag:ident $variant:ident = $cname:ident ($($p:ident : $t:ty),* $(,)?) -> $ret:ty => $how:tt;)*],
        values: [$($vtag:ident $vname:ident ($($vp:ident : $vt:ty),* $(,)?) => $vhow:tt;)*],
        clock: [$($clock:ident ($($cp:ident : $ct:ty),* $(,)?);)*] $(,)?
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
                    $(Fmi3Function::$variant => stringify!($cname),)*
                    Fmi3Function::Get(name) | Fmi3Function::Set(name) | Fmi3Function::Clock(name) => name,
                }
            }
        }

        /// The names of every FMI 3.0 function [`crate::export_fmi3!`] exports.
        pub const EXPORTED_FUNCTIONS: &[&str] = &[
            $(stringify!($free),)*
            $(stringify!($cname),)*
            $(stringify!($vname),)*
            $(stringify!($clock),)*
        ];
    };
}

pub(crate) use fmi3_functions;

crate::__fmi3_function_table!(crate::fmi3::state::fmi3_functions {});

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
    #[inline]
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
    #[inline]
    fn allowed_in(self, state: ModelState) -> bool {
        self.allowed().contains(state)
    }
    #[inline]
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
