//! The FMI 2 oracle: every function that takes an instance, the states in which the standard
//! allows it, and a plausible call of each (the state matrix and the fuzzer use all three).

use std::ffi::{c_char, c_int};
use std::ptr;

use super::states::St;
use crate::abi::{self, kind, Handle, Unit};

/// Declares [`Func`] and its list [`Func::ALL`] from one list of names (each written once).
macro_rules! functions {
    ($($f:ident),* $(,)?) => {
        /// Every FMI 2.0 function that takes an instance (`fmi2FreeInstance` is treated
        /// separately).
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[allow(missing_docs)]
        pub enum Func {
            $($f,)*
        }

        impl Func {
            /// All of them.
            pub const ALL: [Func; [$(Func::$f),*].len()] = [$(Func::$f),*];
        }
    };
}

// The C names without their `fmi2` prefix ([`Func::name`] adds it).
functions! {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
}

impl Func {
    /// C name.
    pub fn name(self) -> String {
        format!("fmi2{self:?}")
    }

    /// A Model Exchange function (always `fmi2Error` on a Co-Simulation instance).
    pub fn is_model_exchange(self) -> bool {
        use Func::*;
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

    /// Whether FMI 2.0 Co-Simulation allows the function in `st` (the standard's table of
    /// section 4.2.4, written down here independently of the units' own masks).
    pub fn allowed_in(self, st: St) -> bool {
        use Func::*;
        use St::*;
        if self.is_model_exchange() {
            return false;
        }
        match self {
            SetDebugLogging
            | Reset
            | GetFMUstate
            | SetFMUstate
            | FreeFMUstate
            | SerializedFMUstateSize
            | SerializeFMUstate
            | DeSerializeFMUstate => true,
            SetupExperiment | EnterInitializationMode => st == Instantiated,
            ExitInitializationMode => st == InitializationMode,
            Terminate => matches!(st, StepComplete | StepFailed),
            GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => {
                st != Instantiated
            }
            SetReal | SetInteger | SetBoolean | SetString | SetRealInputDerivatives => {
                matches!(st, Instantiated | InitializationMode | StepComplete)
            }
            GetRealOutputDerivatives => {
                matches!(st, StepComplete | StepFailed | Terminated | Error)
            }
            DoStep => st == StepComplete,
            CancelStep => false, // only in StepInProgress, which synchronous steps never enter
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                matches!(st, StepComplete | StepFailed | Terminated)
            }
            _ => false,
        }
    }
}

/// Call `f` on handle `c` of unit `u` with plausible arguments (valid buffers and a value
/// reference of the right kind), as a master would.
pub fn call_plausible(u: &Unit, c: Handle, f: Func) -> c_int {
    let a = &u.api;
    let vr = u.outputs()[0];
    let input = u
        .vars
        .iter()
        .find(|v| v.causality == "input")
        .map_or(0, |v| v.vr);
    let mut real = [0.0f64; 4];
    let mut int = [0 as c_int; 4];
    let mut text: [*const c_char; 1] = [ptr::null()];
    let hello = c"0,0,5;100,0,5";
    let mut state: Handle = ptr::null_mut();
    let mut size = 0usize;
    let mut bytes = [0 as c_char; 8];
    let mut event = abi::EventInfo::default();
    let mut flags = [0 as c_int; 2];
    // SAFETY: every pointer passed points to a live buffer at least as long as the count passed.
    unsafe {
        use Func::*;
        match f {
            SetDebugLogging => (a.set_debug_logging)(c, 1, 0, ptr::null()),
            SetupExperiment => (a.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0),
            EnterInitializationMode => (a.enter_initialization_mode)(c),
            ExitInitializationMode => (a.exit_initialization_mode)(c),
            Terminate => (a.terminate)(c),
            Reset => (a.reset)(c),
            GetReal => (a.get_real)(c, &vr, 1, real.as_mut_ptr()),
            GetInteger => (a.get_integer)(c, &vr, 1, int.as_mut_ptr()),
            GetBoolean => (a.get_boolean)(c, &vr, 1, int.as_mut_ptr()),
            GetString => (a.get_string)(c, &vr, 1, text.as_mut_ptr()),
            SetReal => (a.set_real)(c, &input, 1, real.as_ptr()),
            SetInteger => (a.set_integer)(c, &input, 1, int.as_ptr()),
            SetBoolean => (a.set_boolean)(c, &input, 1, int.as_ptr()),
            SetString => {
                text[0] = hello.as_ptr();
                (a.set_string)(c, &input, 1, text.as_ptr())
            }
            GetFMUstate => {
                let s = (a.get_fmu_state)(c, &mut state);
                if !state.is_null() {
                    (a.free_fmu_state)(c, &mut state);
                }
                s
            }
            SetFMUstate => (a.set_fmu_state)(c, ptr::null_mut()),
            FreeFMUstate => (a.free_fmu_state)(c, &mut state),
            SerializedFMUstateSize => (a.serialized_fmu_state_size)(c, state, &mut size),
            SerializeFMUstate => (a.serialize_fmu_state)(c, state, bytes.as_mut_ptr(), bytes.len()),
            DeSerializeFMUstate => {
                (a.deserialize_fmu_state)(c, bytes.as_ptr(), bytes.len(), &mut state)
            }
            GetDirectionalDerivative => (a.get_directional_derivative)(
                c,
                &vr,
                1,
                &input,
                1,
                real.as_ptr(),
                real.as_mut_ptr().add(1),
            ),
            SetRealInputDerivatives => {
                (a.set_real_input_derivatives)(c, &input, 1, int.as_ptr(), real.as_ptr())
            }
            GetRealOutputDerivatives => {
                int[0] = 1;
                (a.get_real_output_derivatives)(c, &vr, 1, int.as_ptr(), real.as_mut_ptr())
            }
            DoStep => (a.do_step)(c, 0.0, 0.02, 0),
            CancelStep => (a.cancel_step)(c),
            GetStatus => (a.get_status)(c, kind::DO_STEP_STATUS, int.as_mut_ptr()),
            GetRealStatus => (a.get_real_status)(c, kind::LAST_SUCCESSFUL_TIME, real.as_mut_ptr()),
            GetIntegerStatus => (a.get_integer_status)(c, kind::DO_STEP_STATUS, int.as_mut_ptr()),
            GetBooleanStatus => (a.get_boolean_status)(c, kind::TERMINATED, int.as_mut_ptr()),
            GetStringStatus => (a.get_string_status)(c, kind::PENDING_STATUS, text.as_mut_ptr()),
            EnterEventMode => (a.enter_event_mode)(c),
            NewDiscreteStates => (a.new_discrete_states)(c, &mut event),
            EnterContinuousTimeMode => (a.enter_continuous_time_mode)(c),
            CompletedIntegratorStep => {
                let (p0, p1) = flags.split_at_mut(1);
                (a.completed_integrator_step)(c, 1, p0.as_mut_ptr(), p1.as_mut_ptr())
            }
            SetTime => (a.set_time)(c, 0.0),
            SetContinuousStates => (a.set_continuous_states)(c, real.as_ptr(), 4),
            GetDerivatives => (a.get_derivatives)(c, real.as_mut_ptr(), 4),
            GetEventIndicators => (a.get_event_indicators)(c, real.as_mut_ptr(), 0),
            GetContinuousStates => (a.get_continuous_states)(c, real.as_mut_ptr(), 4),
            GetNominalsOfContinuousStates => {
                (a.get_nominals_of_continuous_states)(c, real.as_mut_ptr(), 4)
            }
        }
    }
}
