//! The one list of FMI 2.0 functions, with their C signatures and what each export does: it
//! generates [`crate::fmi2::Fmi2Function`] (with [`Fmi2Function::ALL`] in the standard's order
//! and the names used in messages), [`crate::fmi2::EXPORTED_FUNCTIONS`] ([`crate::fmi2::state`])
//! and every exported symbol ([`crate::export_fmi2!`]).
//!
//! Each entry is one C function. `free` functions have no instance argument (`const` returns a
//! static string, `instance` creates an instance). In `with_instance`, `call` forwards every
//! argument to the function of that name in [`crate::fmi2::api`] inside a panic guard, `unit`
//! does the same for a function without status, and `me` forwards for a unit exported with
//! `model_exchange` and refuses (Model Exchange not supported) for a Co-Simulation-only one.
//!
//! [`Fmi2Function::ALL`]: crate::fmi2::Fmi2Function::ALL

/// Calls `$callback! { { $extra } free: [...], with_instance: [...] }` with the table.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_function_table {
    ($callback:path { $($extra:tt)* }) => {
        $callback! { { $($extra)* }
            free: [
                const fmi2GetTypesPlatform() -> *const c_char => get_types_platform;
                const fmi2GetVersion() -> *const c_char => get_version;
                instance fmi2Instantiate(
                    instanceName: fmi2String,
                    fmuType: c_int,
                    fmuGUID: fmi2String,
                    fmuResourceLocation: fmi2String,
                    functions: *const fmi2CallbackFunctions,
                    visible: fmi2Boolean,
                    loggingOn: fmi2Boolean,
                ) -> fmi2Component => instantiate;
            ],
            with_instance: [
                call SetDebugLogging = fmi2SetDebugLogging(
                    c: fmi2Component,
                    loggingOn: fmi2Boolean,
                    nCategories: usize,
                    categories: *const fmi2String,
                ) -> fmi2Status => set_debug_logging;
                unit FreeInstance = fmi2FreeInstance(c: fmi2Component) -> () => free_instance;
                call SetupExperiment = fmi2SetupExperiment(
                    c: fmi2Component,
                    toleranceDefined: fmi2Boolean,
                    tolerance: fmi2Real,
                    startTime: fmi2Real,
                    stopTimeDefined: fmi2Boolean,
                    stopTime: fmi2Real,
                ) -> fmi2Status => setup_experiment;
                call EnterInitializationMode = fmi2EnterInitializationMode(
                    c: fmi2Component,
                ) -> fmi2Status => enter_initialization_mode;
                call ExitInitializationMode = fmi2ExitInitializationMode(
                    c: fmi2Component,
                ) -> fmi2Status => exit_initialization_mode;
                call Terminate = fmi2Terminate(c: fmi2Component) -> fmi2Status => terminate;
                call Reset = fmi2Reset(c: fmi2Component) -> fmi2Status => reset;
                call GetReal = fmi2GetReal(
                    c: fmi2Component,
                    vr: *const fmi2ValueReference,
                    nvr: usize,
                    value: *mut fmi2Real,
                ) -> fmi2Status => get_real;
                call GetInteger = fmi2GetInteger(
                    c: fmi2Component,
                    vr: *const fmi2ValueReference,
                    nvr: usize,
                    value: *mut fmi2Integer,
                ) -> fmi2Status => get_integer;
                call GetBoolean = fmi2GetBoolean(
                    c: fmi2Component,
                    vr: *const fmi2ValueReference,
                    nvr: usize,
                    value: *mut fmi2Boolean,
                ) -> fmi2Status => get_boolean;
                call GetString = fmi2GetString(
                    c: fmi2Component,
                    vr: *const fmi2ValueReference,
                    nvr: usize,
                    value: *mut fmi2String,
                ) -> fmi2Status => get_string;
                call SetReal = fmi2SetReal(
                    c: fmi2Component,
                    vr: *const fmi2ValueReference,
                    nvr: usize,
                    value: *const fmi2Real,
                ) -> fmi2Status => set_real;
                call SetInteger = fmi2SetInteger(
                    c: fmi2Component,
                    vr: *const fmi2ValueReference,
                    nvr: usize,
                    value: *const fmi2Integer,
                ) -> fmi2Status => set_integer;
                call SetBoolean = fmi2SetBoolean(
                    c: fmi2Component,
                    vr: *const fmi2ValueReference,
                    nvr: usize,
                    value: *const fmi2Boolean,
                ) -> fmi2Status => set_boolean;
                call SetString = fmi2SetString(
                    c: fmi2Component,
                    vr: *const fmi2ValueReference,
                    nvr: usize,
                    value: *const fmi2String,
                ) -> fmi2Status => set_string;
                call GetFMUstate = fmi2GetFMUstate(
                    c: fmi2Component,
                    state: *mut fmi2FMUstate,
                ) -> fmi2Status => get_fmu_state;
                call SetFMUstate = fmi2SetFMUstate(
                    c: fmi2Component,
                    state: fmi2FMUstate,
                ) -> fmi2Status => set_fmu_state;
                call FreeFMUstate = fmi2FreeFMUstate(
                    c: fmi2Component,
                    state: *mut fmi2FMUstate,
                ) -> fmi2Status => free_fmu_state;
                call SerializedFMUstateSize = fmi2SerializedFMUstateSize(
                    c: fmi2Component,
                    state: fmi2FMUstate,
                    size: *mut usize,
                ) -> fmi2Status => serialized_fmu_state_size;
                call SerializeFMUstate = fmi2SerializeFMUstate(
                    c: fmi2Component,
                    state: fmi2FMUstate,
                    serializedState: *mut fmi2Byte,
                    size: usize,
                ) -> fmi2Status => serialize_fmu_state;
                call DeSerializeFMUstate = fmi2DeSerializeFMUstate(
                    c: fmi2Component,
                    serializedState: *const fmi2Byte,
                    size: usize,
                    state: *mut fmi2FMUstate,
                ) -> fmi2Status => deserialize_fmu_state;
                call GetDirectionalDerivative = fmi2GetDirectionalDerivative(
                    c: fmi2Component,
                    vUnknown_ref: *const fmi2ValueReference,
                    nUnknown: usize,
                    vKnown_ref: *const fmi2ValueReference,
                    nKnown: usize,
                    dvKnown: *const fmi2Real,
                    dvUnknown: *mut fmi2Real,
                ) -> fmi2Status => get_directional_derivative;
                call SetRealInputDerivatives = fmi2SetRealInputDerivatives(
                    c: fmi2Component,
                    vr: *const fmi2ValueReference,
                    nvr: usize,
                    order: *const fmi2Integer,
                    value: *const fmi2Real,
                ) -> fmi2Status => set_real_input_derivatives;
                call GetRealOutputDerivatives = fmi2GetRealOutputDerivatives(
                    c: fmi2Component,
                    vr: *const fmi2ValueReference,
                    nvr: usize,
                    order: *const fmi2Integer,
                    value: *mut fmi2Real,
                ) -> fmi2Status => get_real_output_derivatives;
                call DoStep = fmi2DoStep(
                    c: fmi2Component,
                    currentCommunicationPoint: fmi2Real,
                    communicationStepSize: fmi2Real,
                    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
                ) -> fmi2Status => do_step;
                call CancelStep = fmi2CancelStep(c: fmi2Component) -> fmi2Status => cancel_step;
                call GetStatus = fmi2GetStatus(
                    c: fmi2Component,
                    s: c_int,
                    value: *mut fmi2Status,
                ) -> fmi2Status => get_status;
                call GetRealStatus = fmi2GetRealStatus(
                    c: fmi2Component,
                    s: c_int,
                    value: *mut fmi2Real,
                ) -> fmi2Status => get_real_status;
                call GetIntegerStatus = fmi2GetIntegerStatus(
                    c: fmi2Component,
                    s: c_int,
                    value: *mut fmi2Integer,
                ) -> fmi2Status => get_integer_status;
                call GetBooleanStatus = fmi2GetBooleanStatus(
                    c: fmi2Component,
                    s: c_int,
                    value: *mut fmi2Boolean,
                ) -> fmi2Status => get_boolean_status;
                call GetStringStatus = fmi2GetStringStatus(
                    c: fmi2Component,
                    s: c_int,
                    value: *mut fmi2String,
                ) -> fmi2Status => get_string_status;
                me EnterEventMode = fmi2EnterEventMode(
                    c: fmi2Component,
                ) -> fmi2Status => enter_event_mode;
                me NewDiscreteStates = fmi2NewDiscreteStates(
                    c: fmi2Component,
                    eventInfo: *mut fmi2EventInfo,
                ) -> fmi2Status => new_discrete_states;
                me EnterContinuousTimeMode = fmi2EnterContinuousTimeMode(
                    c: fmi2Component,
                ) -> fmi2Status => enter_continuous_time_mode;
                me CompletedIntegratorStep = fmi2CompletedIntegratorStep(
                    c: fmi2Component,
                    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
                    enterEventMode: *mut fmi2Boolean,
                    terminateSimulation: *mut fmi2Boolean,
                ) -> fmi2Status => completed_integrator_step;
                me SetTime = fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status => set_time;
                me SetContinuousStates = fmi2SetContinuousStates(
                    c: fmi2Component,
                    x: *const fmi2Real,
                    nx: usize,
                ) -> fmi2Status => set_continuous_states;
                me GetDerivatives = fmi2GetDerivatives(
                    c: fmi2Component,
                    derivatives: *mut fmi2Real,
                    nx: usize,
                ) -> fmi2Status => get_derivatives;
                me GetEventIndicators = fmi2GetEventIndicators(
                    c: fmi2Component,
                    eventIndicators: *mut fmi2Real,
                    ni: usize,
                ) -> fmi2Status => get_event_indicators;
                me GetContinuousStates = fmi2GetContinuousStates(
                    c: fmi2Component,
                    x: *mut fmi2Real,
                    nx: usize,
                ) -> fmi2Status => get_continuous_states;
                me GetNominalsOfContinuousStates = fmi2GetNominalsOfContinuousStates(
                    c: fmi2Component,
                    x_nominal: *mut fmi2Real,
                    nx: usize,
                ) -> fmi2Status => get_nominals_of_continuous_states;
            ],
        }
    };
}

/// Writes the exported symbols from the table (see [`crate::export_fmi2!`]); `$kind` is
/// `cs_only` or `model_exchange`.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_exports_from_table {
    (
        { $kind:ident }
        free: [$($ftag:ident $free:ident ($($fp:ident : $ft:ty),* $(,)?) -> $fret:ty => $ftarget:ident;)*],
        with_instance: [$($tag:ident $variant:ident = $cname:ident ($($p:ident : $t:ty),* $(,)?) -> $ret:ty => $target:ident;)*] $(,)?
    ) => {
        $($crate::__fmi_export_one!($ftag $free ($($fp: $ft),*) $fret => $ftarget);)*
        $($crate::__fmi2_export_entry!($kind $tag $variant $cname ($($p: $t),*) $ret => $target);)*
    };
}

/// Which body an FMI 2 table entry gets.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_export_entry {
    (cs_only me $v:ident $c:ident $params:tt $ret:ty => $target:ident) => {
        $crate::__fmi_export_one!(refuse_me $c $params $ret => F::$v);
    };
    ($kind:ident me $v:ident $c:ident $params:tt $ret:ty => $target:ident) => {
        $crate::__fmi_export_one!(call $c $params $ret => $target);
    };
    ($kind:ident $tag:ident $v:ident $c:ident $params:tt $ret:ty => $target:ident) => {
        $crate::__fmi_export_one!($tag $c $params $ret => $target);
    };
}
