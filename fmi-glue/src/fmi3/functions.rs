//! The one list of FMI 3.0 functions, with their C signatures and what each does: it generates
//! the function enum, the names used in messages and [`crate::fmi3::EXPORTED_FUNCTIONS`]
//! ([`crate::fmi3::state`]) and every exported symbol ([`crate::export_fmi3!`]).
//!
//! Each line is one C function. In `with_instance`, the first word says how its export works:
//! `call` forwards every argument to the function of that name in [`crate::fmi3::api`] inside a
//! panic guard; `unit` does the same for a function without status; `unsupported` logs the
//! given reason and returns `fmi3Error`; `me` forwards for a unit exported with
//! `model_exchange` and refuses (Model Exchange not supported) for a Co-Simulation-only one.
//! In `values`, `get`/`set` forward to the named function, or, given a type name, refuse with
//! "this FMU has no `<type>` variables" (unless no value reference is passed). `clock` functions
//! are refused (no clocks). `free` functions have no instance argument: `const` returns a static string, `instance`
//! creates an instance (NULL on failure).

/// Calls `$callback! { { $extra } free: [...], with_instance: [...], values: [...], clock: [...] }`
/// with the table.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_function_table {
    ($callback:path { $($extra:tt)* }) => {
        $callback! { { $($extra)* }
        free: [
            const fmi3GetVersion() -> *const c_char => get_version;
            instance fmi3InstantiateModelExchange(
                instanceName: fmi3String,
                instantiationToken: fmi3String,
                resourcePath: fmi3String,
                visible: fmi3Boolean,
                loggingOn: fmi3Boolean,
                instanceEnvironment: fmi3InstanceEnvironment,
                logMessage: fmi3LogMessageCallback,
            ) -> fmi3Instance => instantiate_model_exchange;
            instance fmi3InstantiateCoSimulation(
                instanceName: fmi3String,
                instantiationToken: fmi3String,
                resourcePath: fmi3String,
                visible: fmi3Boolean,
                loggingOn: fmi3Boolean,
                eventModeUsed: fmi3Boolean,
                earlyReturnAllowed: fmi3Boolean,
                requiredIntermediateVariables: *const fmi3ValueReference,
                nRequiredIntermediateVariables: usize,
                instanceEnvironment: fmi3InstanceEnvironment,
                logMessage: fmi3LogMessageCallback,
                intermediateUpdate: fmi3IntermediateUpdateCallback,
            ) -> fmi3Instance => instantiate_co_simulation;
            instance fmi3InstantiateScheduledExecution(
                instanceName: fmi3String,
                instantiationToken: fmi3String,
                resourcePath: fmi3String,
                visible: fmi3Boolean,
                loggingOn: fmi3Boolean,
                instanceEnvironment: fmi3InstanceEnvironment,
                logMessage: fmi3LogMessageCallback,
                clockUpdate: fmi3ClockUpdateCallback,
                lockPreemption: fmi3LockPreemptionCallback,
                unlockPreemption: fmi3UnlockPreemptionCallback,
            ) -> fmi3Instance => instantiate_scheduled_execution;
        ],
            with_instance: [
                call SetDebugLogging = fmi3SetDebugLogging(
                    instance: fmi3Instance,
                    loggingOn: fmi3Boolean,
                    nCategories: usize,
                    categories: *const fmi3String,
                ) -> fmi3Status => set_debug_logging;
                unit FreeInstance = fmi3FreeInstance(instance: fmi3Instance) -> () => free_instance;
                call EnterInitializationMode = fmi3EnterInitializationMode(
                    instance: fmi3Instance,
                    toleranceDefined: fmi3Boolean,
                    tolerance: fmi3Float64,
                    startTime: fmi3Float64,
                    stopTimeDefined: fmi3Boolean,
                    stopTime: fmi3Float64,
                ) -> fmi3Status => enter_initialization_mode;
                call ExitInitializationMode = fmi3ExitInitializationMode(
                    instance: fmi3Instance,
                ) -> fmi3Status => exit_initialization_mode;
                call EnterEventMode = fmi3EnterEventMode(
                    instance: fmi3Instance,
                ) -> fmi3Status => enter_event_mode;
                call Terminate = fmi3Terminate(instance: fmi3Instance) -> fmi3Status => terminate;
                call Reset = fmi3Reset(instance: fmi3Instance) -> fmi3Status => reset;
                call EvaluateDiscreteStates = fmi3EvaluateDiscreteStates(
                    instance: fmi3Instance,
                ) -> fmi3Status => evaluate_discrete_states;
                unsupported GetNumberOfVariableDependencies = fmi3GetNumberOfVariableDependencies(
                    instance: fmi3Instance,
                    _valueReference: fmi3ValueReference,
                    _nDependencies: *mut usize,
                ) -> fmi3Status
                    => "per-element dependencies are not provided (providesPerElementDependencies=\"false\"); see <ModelStructure> in modelDescription.xml";
                unsupported GetVariableDependencies = fmi3GetVariableDependencies(
                    instance: fmi3Instance,
                    _dependent: fmi3ValueReference,
                    _elementIndicesOfDependent: *mut usize,
                    _independents: *mut fmi3ValueReference,
                    _elementIndicesOfIndependents: *mut usize,
                    _dependencyKinds: *mut fmi3DependencyKind,
                    _nDependencies: usize,
                ) -> fmi3Status
                    => "per-element dependencies are not provided (providesPerElementDependencies=\"false\"); see <ModelStructure> in modelDescription.xml";
                call GetFMUState = fmi3GetFMUState(
                    instance: fmi3Instance,
                    FMUState: *mut fmi3FMUState,
                ) -> fmi3Status => get_fmu_state;
                call SetFMUState = fmi3SetFMUState(
                    instance: fmi3Instance,
                    FMUState: fmi3FMUState,
                ) -> fmi3Status => set_fmu_state;
                call FreeFMUState = fmi3FreeFMUState(
                    instance: fmi3Instance,
                    FMUState: *mut fmi3FMUState,
                ) -> fmi3Status => free_fmu_state;
                call SerializedFMUStateSize = fmi3SerializedFMUStateSize(
                    instance: fmi3Instance,
                    FMUState: fmi3FMUState,
                    size: *mut usize,
                ) -> fmi3Status => serialized_fmu_state_size;
                call SerializeFMUState = fmi3SerializeFMUState(
                    instance: fmi3Instance,
                    FMUState: fmi3FMUState,
                    serializedState: *mut fmi3Byte,
                    size: usize,
                ) -> fmi3Status => serialize_fmu_state;
                call DeserializeFMUState = fmi3DeserializeFMUState(
                    instance: fmi3Instance,
                    serializedState: *const fmi3Byte,
                    size: usize,
                    FMUState: *mut fmi3FMUState,
                ) -> fmi3Status => deserialize_fmu_state;
                call GetDirectionalDerivative = fmi3GetDirectionalDerivative(
                    instance: fmi3Instance,
                    unknowns: *const fmi3ValueReference,
                    nUnknowns: usize,
                    knowns: *const fmi3ValueReference,
                    nKnowns: usize,
                    seed: *const fmi3Float64,
                    nSeed: usize,
                    sensitivity: *mut fmi3Float64,
                    nSensitivity: usize,
                ) -> fmi3Status => get_directional_derivative;
                call GetAdjointDerivative = fmi3GetAdjointDerivative(
                    instance: fmi3Instance,
                    unknowns: *const fmi3ValueReference,
                    nUnknowns: usize,
                    knowns: *const fmi3ValueReference,
                    nKnowns: usize,
                    seed: *const fmi3Float64,
                    nSeed: usize,
                    sensitivity: *mut fmi3Float64,
                    nSensitivity: usize,
                ) -> fmi3Status => get_adjoint_derivative;
                unsupported EnterConfigurationMode = fmi3EnterConfigurationMode(
                    instance: fmi3Instance,
                ) -> fmi3Status => "this FMU has no structural parameters (no Configuration Mode)";
                unsupported ExitConfigurationMode = fmi3ExitConfigurationMode(
                    instance: fmi3Instance,
                ) -> fmi3Status => "this FMU has no structural parameters (no Configuration Mode)";
                call UpdateDiscreteStates = fmi3UpdateDiscreteStates(
                    instance: fmi3Instance,
                    discreteStatesNeedUpdate: *mut fmi3Boolean,
                    terminateSimulation: *mut fmi3Boolean,
                    nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
                    valuesOfContinuousStatesChanged: *mut fmi3Boolean,
                    nextEventTimeDefined: *mut fmi3Boolean,
                    nextEventTime: *mut fmi3Float64,
                ) -> fmi3Status => update_discrete_states;
                call EnterStepMode = fmi3EnterStepMode(
                    instance: fmi3Instance,
                ) -> fmi3Status => enter_step_mode;
                unsupported GetOutputDerivatives = fmi3GetOutputDerivatives(
                    instance: fmi3Instance,
                    _valueReferences: *const fmi3ValueReference,
                    _nValueReferences: usize,
                    _orders: *const fmi3Int32,
                    _values: *mut fmi3Float64,
                    _nValues: usize,
                ) -> fmi3Status
                    => "output derivatives are not provided (maxOutputDerivativeOrder=\"0\")";
                call DoStep = fmi3DoStep(
                    instance: fmi3Instance,
                    currentCommunicationPoint: fmi3Float64,
                    communicationStepSize: fmi3Float64,
                    noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
                    eventHandlingNeeded: *mut fmi3Boolean,
                    terminateSimulation: *mut fmi3Boolean,
                    earlyReturn: *mut fmi3Boolean,
                    lastSuccessfulTime: *mut fmi3Float64,
                ) -> fmi3Status => do_step;
                unsupported ActivateModelPartition = fmi3ActivateModelPartition(
                    instance: fmi3Instance,
                    _clockReference: fmi3ValueReference,
                    _activationTime: fmi3Float64,
                ) -> fmi3Status => "Scheduled Execution is not supported by this FMU";
                me EnterContinuousTimeMode = fmi3EnterContinuousTimeMode(
                    instance: fmi3Instance,
                ) -> fmi3Status => enter_continuous_time_mode;
                me CompletedIntegratorStep = fmi3CompletedIntegratorStep(
                    instance: fmi3Instance,
                    noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
                    enterEventMode: *mut fmi3Boolean,
                    terminateSimulation: *mut fmi3Boolean,
                ) -> fmi3Status => completed_integrator_step;
                me SetTime = fmi3SetTime(
                    instance: fmi3Instance,
                    time: fmi3Float64,
                ) -> fmi3Status => set_time;
                me SetContinuousStates = fmi3SetContinuousStates(
                    instance: fmi3Instance,
                    continuousStates: *const fmi3Float64,
                    nContinuousStates: usize,
                ) -> fmi3Status => set_continuous_states;
                me GetContinuousStateDerivatives = fmi3GetContinuousStateDerivatives(
                    instance: fmi3Instance,
                    derivatives: *mut fmi3Float64,
                    nContinuousStates: usize,
                ) -> fmi3Status => get_continuous_state_derivatives;
                me GetEventIndicators = fmi3GetEventIndicators(
                    instance: fmi3Instance,
                    eventIndicators: *mut fmi3Float64,
                    nEventIndicators: usize,
                ) -> fmi3Status => get_event_indicators;
                me GetContinuousStates = fmi3GetContinuousStates(
                    instance: fmi3Instance,
                    continuousStates: *mut fmi3Float64,
                    nContinuousStates: usize,
                ) -> fmi3Status => get_continuous_states;
                me GetNominalsOfContinuousStates = fmi3GetNominalsOfContinuousStates(
                    instance: fmi3Instance,
                    nominals: *mut fmi3Float64,
                    nContinuousStates: usize,
                ) -> fmi3Status => get_nominals_of_continuous_states;
                me GetNumberOfEventIndicators = fmi3GetNumberOfEventIndicators(
                    instance: fmi3Instance,
                    nEventIndicators: *mut usize,
                ) -> fmi3Status => get_number_of_event_indicators;
                me GetNumberOfContinuousStates = fmi3GetNumberOfContinuousStates(
                    instance: fmi3Instance,
                    nContinuousStates: *mut usize,
                ) -> fmi3Status => get_number_of_continuous_states;
            ],
            values: [
                get fmi3GetFloat64(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    values: *mut fmi3Float64,
                    nValues: usize,
                ) => get_float64;
                set fmi3SetFloat64(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    values: *const fmi3Float64,
                    nValues: usize,
                ) => set_float64;
                get fmi3GetInt32(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    values: *mut fmi3Int32,
                    nValues: usize,
                ) => get_int32;
                set fmi3SetInt32(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    values: *const fmi3Int32,
                    nValues: usize,
                ) => set_int32;
                get fmi3GetBoolean(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    values: *mut fmi3Boolean,
                    nValues: usize,
                ) => get_boolean;
                set fmi3SetBoolean(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    values: *const fmi3Boolean,
                    nValues: usize,
                ) => set_boolean;
                get fmi3GetString(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    values: *mut fmi3String,
                    nValues: usize,
                ) => get_string;
                set fmi3SetString(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    values: *const fmi3String,
                    nValues: usize,
                ) => set_string;
                get fmi3GetFloat32(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _values: *mut fmi3Float32,
                    _nValues: usize,
                ) => "Float32";
                set fmi3SetFloat32(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _values: *const fmi3Float32,
                    _nValues: usize,
                ) => "Float32";
                get fmi3GetInt8(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _values: *mut fmi3Int8,
                    _nValues: usize,
                ) => "Int8";
                set fmi3SetInt8(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _values: *const fmi3Int8,
                    _nValues: usize,
                ) => "Int8";
                get fmi3GetUInt8(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _values: *mut fmi3UInt8,
                    _nValues: usize,
                ) => "UInt8";
                set fmi3SetUInt8(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _values: *const fmi3UInt8,
                    _nValues: usize,
                ) => "UInt8";
                get fmi3GetInt16(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _values: *mut fmi3Int16,
                    _nValues: usize,
                ) => "Int16";
                set fmi3SetInt16(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _values: *const fmi3Int16,
                    _nValues: usize,
                ) => "Int16";
                get fmi3GetUInt16(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _values: *mut fmi3UInt16,
                    _nValues: usize,
                ) => "UInt16";
                set fmi3SetUInt16(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _values: *const fmi3UInt16,
                    _nValues: usize,
                ) => "UInt16";
                get fmi3GetUInt32(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _values: *mut fmi3UInt32,
                    _nValues: usize,
                ) => "UInt32";
                set fmi3SetUInt32(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _values: *const fmi3UInt32,
                    _nValues: usize,
                ) => "UInt32";
                get fmi3GetInt64(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _values: *mut fmi3Int64,
                    _nValues: usize,
                ) => "Int64";
                set fmi3SetInt64(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _values: *const fmi3Int64,
                    _nValues: usize,
                ) => "Int64";
                get fmi3GetUInt64(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _values: *mut fmi3UInt64,
                    _nValues: usize,
                ) => "UInt64";
                set fmi3SetUInt64(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _values: *const fmi3UInt64,
                    _nValues: usize,
                ) => "UInt64";
                get fmi3GetBinary(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _valueSizes: *mut usize,
                    _values: *mut fmi3Binary,
                    _nValues: usize,
                ) => "Binary";
                set fmi3SetBinary(
                    instance: fmi3Instance,
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    _valueSizes: *const usize,
                    _values: *const fmi3Binary,
                    _nValues: usize,
                ) => "Binary";
            ],
            clock: [
                fmi3GetClock(
                    instance: fmi3Instance,
                    _valueReferences: *const fmi3ValueReference,
                    _nValueReferences: usize,
                    _values: *mut fmi3Clock,
                ) ;
                fmi3SetClock(
                    instance: fmi3Instance,
                    _valueReferences: *const fmi3ValueReference,
                    _nValueReferences: usize,
                    _values: *const fmi3Clock,
                ) ;
                fmi3GetIntervalDecimal(
                    instance: fmi3Instance,
                    _valueReferences: *const fmi3ValueReference,
                    _nValueReferences: usize,
                    _intervals: *mut fmi3Float64,
                    _qualifiers: *mut fmi3IntervalQualifier,
                ) ;
                fmi3GetIntervalFraction(
                    instance: fmi3Instance,
                    _valueReferences: *const fmi3ValueReference,
                    _nValueReferences: usize,
                    _counters: *mut fmi3UInt64,
                    _resolutions: *mut fmi3UInt64,
                    _qualifiers: *mut fmi3IntervalQualifier,
                ) ;
                fmi3GetShiftDecimal(
                    instance: fmi3Instance,
                    _valueReferences: *const fmi3ValueReference,
                    _nValueReferences: usize,
                    _shifts: *mut fmi3Float64,
                ) ;
                fmi3GetShiftFraction(
                    instance: fmi3Instance,
                    _valueReferences: *const fmi3ValueReference,
                    _nValueReferences: usize,
                    _counters: *mut fmi3UInt64,
                    _resolutions: *mut fmi3UInt64,
                ) ;
                fmi3SetIntervalDecimal(
                    instance: fmi3Instance,
                    _valueReferences: *const fmi3ValueReference,
                    _nValueReferences: usize,
                    _intervals: *const fmi3Float64,
                ) ;
                fmi3SetIntervalFraction(
                    instance: fmi3Instance,
                    _valueReferences: *const fmi3ValueReference,
                    _nValueReferences: usize,
                    _counters: *const fmi3UInt64,
                    _resolutions: *const fmi3UInt64,
                ) ;
                fmi3SetShiftDecimal(
                    instance: fmi3Instance,
                    _valueReferences: *const fmi3ValueReference,
                    _nValueReferences: usize,
                    _shifts: *const fmi3Float64,
                ) ;
                fmi3SetShiftFraction(
                    instance: fmi3Instance,
                    _valueReferences: *const fmi3ValueReference,
                    _nValueReferences: usize,
                    _counters: *const fmi3UInt64,
                    _resolutions: *const fmi3UInt64,
                ) ;
            ],
        }
    };
}

/// Writes the exported symbols from the table (see [`crate::export_fmi3!`]); `$kind` is
/// `cs_only` or `model_exchange`.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_exports_from_table {
    (
        { $kind:ident }
        free: [$($ftag:ident $free:ident ($($fp:ident : $ft:ty),* $(,)?) -> $fret:ty => $ftarget:ident;)*],
        with_instance: [$($tag:ident $variant:ident = $cname:ident ($($p:ident : $t:ty),* $(,)?) -> $ret:ty => $how:tt;)*],
        values: [$($vtag:ident $vname:ident ($($vp:ident : $vt:ty),* $(,)?) => $vhow:tt;)*],
        clock: [$($clock:ident ($($cp:ident : $ct:ty),* $(,)?);)*] $(,)?
    ) => {
        $($crate::__fmi_export_one!($ftag $free ($($fp: $ft),*) $fret => $ftarget);)*
        $($crate::__fmi3_export_entry!($kind $tag $variant $cname ($($p: $t),*) $ret => $how);)*
        $($crate::__fmi3_export_entry!(@value $vtag $vname ($($vp: $vt),*) => $vhow);)*
        $($crate::__fmi_export_one!(refuse $clock ($($cp: $ct),*) fmi3Status
            => F::Clock(stringify!($clock)), "this FMU has no clocks");)*
    };
}

/// Which body an FMI 3 table entry gets.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_export_entry {
    ($kind:ident call $v:ident $c:ident $params:tt $ret:ty => $target:ident) => {
        $crate::__fmi_export_one!(call $c $params $ret => $target);
    };
    ($kind:ident unit $v:ident $c:ident $params:tt $ret:ty => $target:ident) => {
        $crate::__fmi_export_one!(unit $c $params $ret => $target);
    };
    ($kind:ident unsupported $v:ident $c:ident $params:tt $ret:ty => $why:literal) => {
        $crate::__fmi_export_one!(refuse $c $params $ret => F::$v, $why);
    };
    (model_exchange me $v:ident $c:ident $params:tt $ret:ty => $target:ident) => {
        $crate::__fmi_export_one!(call $c $params $ret => $target);
    };
    (cs_only me $v:ident $c:ident $params:tt $ret:ty => $target:ident) => {
        $crate::__fmi_export_one!(refuse $c $params $ret
            => F::$v, "Model Exchange is not supported, this FMU implements Co-Simulation only");
    };
    (@value $tag:ident $c:ident ($p0:ident : $t0:ty, $p1:ident : $t1:ty, $p2:ident : $t2:ty $(, $p:ident : $t:ty)*) => $type_name:literal) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $c($p0: $t0, $p1: $t1, $p2: $t2 $(, $p: $t)*) -> fmi3Status {
            // SAFETY: the header's signature gives `unused_type` its contract: the handle is only
            // a registry key, the value references `$p1` (`$p2` of them) are checked before use and
            // the value array is never touched.
            glue::guard_status(|| unsafe {
                glue::unused_type::<Model>($p0, $crate::__fmi3_export_entry!(@fn $tag $c), $type_name, $p1, $p2)
            })
        }
    };
    (@fn get $c:ident) => { F::Get(stringify!($c)) };
    (@fn set $c:ident) => { F::Set(stringify!($c)) };
    (@value $tag:ident $c:ident $params:tt => $target:ident) => {
        $crate::__fmi_export_one!(call $c $params fmi3Status => $target);
    };
}
