//! The FMI 2.0 life cycle as data: instance states as bit flags and, per function, the mask of
//! states in which it may be called (FMI 2.0 sections 3.2.3 and 4.2.4, as in the Reference-FMUs).
//!
//! Deviations, on purpose: `fmi2FreeInstance` is accepted in every state (also Fatal), since
//! releasing memory is always safe; `Error` and `Fatal` are states of their own (the
//! Reference-FMUs fold them into Terminated/StartAndEnd).

use crate::instance::Interface;

crate::instance::life_cycle_states! {
    magic: 0x464d_4932_474c_5545, // "FMI2GLUE"
    states: [
        /// After `fmi2Instantiate` / `fmi2Reset`.
        Instantiated = 0,
        /// After `fmi2EnterInitializationMode`.
        InitializationMode = 1,
        /// Model Exchange event mode (after `fmi2ExitInitializationMode` / `fmi2EnterEventMode`).
        EventMode = 2,
        /// Model Exchange continuous-time mode (after `fmi2EnterContinuousTimeMode`).
        ContinuousTimeMode = 3,
        /// After `fmi2ExitInitializationMode` or a successful `fmi2DoStep`.
        StepComplete = 4,
        /// Asynchronous step running (never entered: steps are synchronous).
        StepInProgress = 5,
        /// After `fmi2DoStep` returned `fmi2Discard`.
        StepFailed = 6,
        /// After `fmi2CancelStep` (never entered).
        StepCanceled = 7,
        /// After `fmi2Terminate`.
        Terminated = 8,
        /// After a call returned `fmi2Error`.
        Error = 9,
        /// After a call returned `fmi2Fatal`.
        Fatal = 10,
    ],
    instantiated: Instantiated,
    initialization_mode: InitializationMode,
    stepping: StepComplete,
    after_discard: StepFailed,
    event_mode: EventMode,
    continuous_time_mode: ContinuousTimeMode,
    terminated: Terminated,
    type_names: ["Real", "Integer", "Boolean", "String"],
}

impl crate::instance::ApiFunction for Fmi2Function {
    type State = ModelState;
    fn name(self) -> &'static str {
        Fmi2Function::name(self)
    }
    #[inline]
    fn allowed_in(self, state: ModelState) -> bool {
        self.allowed().contains(state)
    }
    #[inline]
    fn interface_only(self) -> Option<Interface> {
        use Fmi2Function::*;
        if self.is_model_exchange_only() {
            Some(Interface::ModelExchange)
        } else if matches!(
            self,
            SetRealInputDerivatives
                | GetRealOutputDerivatives
                | DoStep
                | CancelStep
                | GetStatus
                | GetRealStatus
                | GetIntegerStatus
                | GetBooleanStatus
                | GetStringStatus
        ) {
            Some(Interface::CoSimulation)
        } else {
            None
        }
    }
}

macro_rules! mask {
    ($($s:ident)|*) => { StateMask(0 $(| ModelState::$s as u16)*) };
}

/// Builds [`Fmi2Function`], its names ([`Fmi2Function::name`], used in the state-machine
/// messages), [`Fmi2Function::ALL`] and [`crate::fmi2::EXPORTED_FUNCTIONS`] (which the packager
/// checks built binaries against and the tests check the exports against) from the one
/// function table, `fmi2/functions.rs`.
macro_rules! fmi2_functions {
    (
        {}
        free: [$($ftag:ident $free:ident ($($fp:ident : $ft:ty),* $(,)?) -> $fret:ty => $ftarget:ident;)*],
        with_instance: [$($tag:ident $variant:ident = $cname:ident ($($p:ident : $t:ty),* $(,)?) -> $ret:ty => $target:ident;)*] $(,)?
    ) => {
        /// Every FMI 2.0 function that takes an instance.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[allow(missing_docs)]
        pub enum Fmi2Function {
            $($variant),*
        }

        impl Fmi2Function {
            /// Every function that takes an instance, in the standard's order.
            pub const ALL: &'static [Fmi2Function] = &[$(Fmi2Function::$variant),*];

            /// The C name, e.g. `fmi2DoStep`.
            pub fn name(self) -> &'static str {
                match self {
                    $(Fmi2Function::$variant => stringify!($cname)),*
                }
            }
        }

        /// The names of every FMI 2.0 function [`crate::export_fmi2!`] exports.
        pub const EXPORTED_FUNCTIONS: &[&str] = &[
            $(stringify!($free),)*
            $(stringify!($cname)),*
        ];
    };
}

pub(crate) use fmi2_functions;

crate::__fmi2_function_table!(crate::fmi2::state::fmi2_functions {});

const ANY: StateMask = mask!(
    Instantiated
        | InitializationMode
        | EventMode
        | ContinuousTimeMode
        | StepComplete
        | StepInProgress
        | StepFailed
        | StepCanceled
        | Terminated
        | Error
        | Fatal
);
const NOT_FATAL_OR_RUNNING: StateMask = mask!(
    Instantiated
        | InitializationMode
        | EventMode
        | ContinuousTimeMode
        | StepComplete
        | StepFailed
        | StepCanceled
        | Terminated
        | Error
);
const GETTERS: StateMask = mask!(
    InitializationMode
        | EventMode
        | ContinuousTimeMode
        | StepComplete
        | StepFailed
        | StepCanceled
        | Terminated
        | Error
);
const CS_STATUS: StateMask = mask!(StepComplete | StepInProgress | StepFailed | Terminated);

impl Fmi2Function {
    /// The states in which the function may be called.
    #[inline]
    pub fn allowed(self) -> StateMask {
        use Fmi2Function::*;
        match self {
            SetDebugLogging => mask!(
                Instantiated
                    | InitializationMode
                    | EventMode
                    | ContinuousTimeMode
                    | StepComplete
                    | StepInProgress
                    | StepFailed
                    | StepCanceled
                    | Terminated
                    | Error
            ),
            FreeInstance => ANY,
            SetupExperiment | EnterInitializationMode => mask!(Instantiated),
            ExitInitializationMode => mask!(InitializationMode),
            Terminate => mask!(EventMode | ContinuousTimeMode | StepComplete | StepFailed),
            Reset => NOT_FATAL_OR_RUNNING,
            GetReal | GetInteger | GetBoolean | GetString => GETTERS,
            SetReal => mask!(
                Instantiated | InitializationMode | EventMode | ContinuousTimeMode | StepComplete
            ),
            SetInteger | SetBoolean | SetString => {
                mask!(Instantiated | InitializationMode | EventMode | StepComplete)
            }
            GetFMUstate
            | SetFMUstate
            | FreeFMUstate
            | SerializedFMUstateSize
            | SerializeFMUstate
            | DeSerializeFMUstate => NOT_FATAL_OR_RUNNING,
            GetDirectionalDerivative => GETTERS,
            SetRealInputDerivatives => mask!(Instantiated | InitializationMode | StepComplete),
            GetRealOutputDerivatives => {
                mask!(StepComplete | StepFailed | StepCanceled | Terminated | Error)
            }
            DoStep => mask!(StepComplete),
            CancelStep => mask!(StepInProgress),
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                CS_STATUS
            }
            EnterEventMode => mask!(EventMode | ContinuousTimeMode),
            NewDiscreteStates | EnterContinuousTimeMode => mask!(EventMode),
            CompletedIntegratorStep | SetContinuousStates => mask!(ContinuousTimeMode),
            SetTime => mask!(EventMode | ContinuousTimeMode),
            GetEventIndicators | GetContinuousStates => {
                mask!(InitializationMode | EventMode | ContinuousTimeMode | Terminated | Error)
            }
            GetDerivatives => mask!(EventMode | ContinuousTimeMode | Terminated | Error),
            GetNominalsOfContinuousStates => {
                mask!(Instantiated | EventMode | ContinuousTimeMode | Terminated | Error)
            }
        }
    }

    /// Whether the function belongs to the Model Exchange interface only.
    #[inline]
    pub fn is_model_exchange_only(self) -> bool {
        use Fmi2Function::*;
        matches!(
            self,
            EnterEventMode
                | NewDiscreteStates
                | EnterContinuousTimeMode
                | CompletedIntegratorStep
                | SetTime
                | SetContinuousStates
                | GetDerivatives
                | GetEventIndicators
                | GetContinuousStates
                | GetNominalsOfContinuousStates
        )
    }
}
