//! FMI 3.0 (Co-Simulation and Model Exchange): C types, the life-cycle state machine as data,
//! and the generic implementations of every FMI 3.0 function ([`api`]), exported by
//! [`crate::export_fmi3!`].
//!
//! The same instance type, registry, dispatch, logging policy and model traits as FMI 2
//! ([`crate::fmi2`]); only the C signatures, the states and the masks differ. One cdylib may
//! invoke both `export_fmi2!` and `export_fmi3!` (the symbol names do not overlap), which is what
//! this project's FMU crates do: the same `.so` goes into the FMI 2 and the FMI 3 archive.

pub mod api;
pub mod state;
pub mod types;

pub use state::{Fmi3Function, ModelState, StateMask, EXPORTED_FUNCTIONS};

/// Export every FMI 3.0 function for a model type, as `#[unsafe(no_mangle)] extern "C"`
/// symbols of the crate that invokes it (once, in a cdylib).
///
/// ```ignore
/// fmi_glue::export_fmi3!(MyModel);                 // Co-Simulation only: ME functions fail
/// fmi_glue::export_fmi3!(MyModel, model_exchange); // also Model Exchange (M: ModelExchange)
/// ```
///
/// Functions of features the glue does not implement (Scheduled Execution, clocks, configuration
/// mode, per-element dependencies, output derivatives, value types the table does not use) are
/// exported too and return `fmi3Error` with a logged message (or, for getters/setters of unused
/// types called with no value references, `fmi3OK`).
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        $crate::export_fmi3!(@impl $model, cs_only);
    };
    ($model:ty, model_exchange) => {
        $crate::export_fmi3!(@impl $model, model_exchange);
    };
    (@flag cs_only) => { false };
    (@flag model_exchange) => { true };
    (@impl $model:ty, $kind:ident) => {
        const _: () = assert!(
            <$model as $crate::CoSimModel>::INFO.model_exchange == $crate::export_fmi3!(@flag $kind),
            "ModelInfo::model_exchange must match the `model_exchange` argument of export_fmi3!"
        );

        #[doc(hidden)]
        type __Fmi3ExportedModel = $model;

        #[doc(hidden)]
        #[allow(non_snake_case, missing_docs, clippy::missing_safety_doc, clippy::too_many_arguments)]
        pub mod __fmi3_exports {
            use ::std::ffi::c_char;
            use $crate::fmi3::types::*;
            use $crate::fmi3::Fmi3Function as F;

            type Model = super::__Fmi3ExportedModel;

            mod glue {
                pub use $crate::fmi2::api::{guard_ptr, guard_unit};
                pub use $crate::fmi3::api::*;
                pub use $crate::fmi3::{guard_const_ptr, guard_status};
            }

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const c_char {
                glue::guard_const_ptr(glue::get_version)
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                instance: fmi3Instance,
                loggingOn: fmi3Boolean,
                nCategories: usize,
                categories: *const fmi3String
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::set_debug_logging::<Model>(instance, loggingOn, nCategories, categories) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                instanceName: fmi3String,
                instantiationToken: fmi3String,
                resourcePath: fmi3String,
                visible: fmi3Boolean,
                loggingOn: fmi3Boolean,
                instanceEnvironment: fmi3InstanceEnvironment,
                logMessage: fmi3LogMessageCallback
            ) -> fmi3Instance {
                glue::guard_ptr(|| unsafe { glue::instantiate_model_exchange::<Model>(instanceName, instantiationToken, resourcePath, visible, loggingOn, instanceEnvironment, logMessage) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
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
                intermediateUpdate: fmi3IntermediateUpdateCallback
            ) -> fmi3Instance {
                glue::guard_ptr(|| unsafe { glue::instantiate_co_simulation::<Model>(instanceName, instantiationToken, resourcePath, visible, loggingOn, eventModeUsed, earlyReturnAllowed, requiredIntermediateVariables, nRequiredIntermediateVariables, instanceEnvironment, logMessage, intermediateUpdate) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                instanceName: fmi3String,
                instantiationToken: fmi3String,
                resourcePath: fmi3String,
                visible: fmi3Boolean,
                loggingOn: fmi3Boolean,
                instanceEnvironment: fmi3InstanceEnvironment,
                logMessage: fmi3LogMessageCallback,
                _clockUpdate: fmi3ClockUpdateCallback,
                _lockPreemption: fmi3LockPreemptionCallback,
                _unlockPreemption: fmi3UnlockPreemptionCallback
            ) -> fmi3Instance {
                glue::guard_ptr(|| unsafe { glue::instantiate_scheduled_execution::<Model>(instanceName, instantiationToken, resourcePath, visible, loggingOn, instanceEnvironment, logMessage) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
                glue::guard_unit(|| unsafe { glue::free_instance::<Model>(instance) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                instance: fmi3Instance,
                toleranceDefined: fmi3Boolean,
                tolerance: fmi3Float64,
                startTime: fmi3Float64,
                stopTimeDefined: fmi3Boolean,
                stopTime: fmi3Float64
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::enter_initialization_mode::<Model>(instance, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(
                instance: fmi3Instance
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::exit_initialization_mode::<Model>(instance) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(
                instance: fmi3Instance
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::enter_event_mode::<Model>(instance) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(
                instance: fmi3Instance
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::terminate::<Model>(instance) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(
                instance: fmi3Instance
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::reset::<Model>(instance) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(
                instance: fmi3Instance
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::evaluate_discrete_states::<Model>(instance) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                values: *mut fmi3Float64,
                nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::get_float64::<Model>(instance, valueReferences, nValueReferences, values, nValues) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                values: *const fmi3Float64,
                nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::set_float64::<Model>(instance, valueReferences, nValueReferences, values, nValues) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                values: *mut fmi3Int32,
                nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::get_int32::<Model>(instance, valueReferences, nValueReferences, values, nValues) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                values: *const fmi3Int32,
                nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::set_int32::<Model>(instance, valueReferences, nValueReferences, values, nValues) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBoolean(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                values: *mut fmi3Boolean,
                nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::get_boolean::<Model>(instance, valueReferences, nValueReferences, values, nValues) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBoolean(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                values: *const fmi3Boolean,
                nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::set_boolean::<Model>(instance, valueReferences, nValueReferences, values, nValues) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetString(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                values: *mut fmi3String,
                nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::get_string::<Model>(instance, valueReferences, nValueReferences, values, nValues) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetString(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                values: *const fmi3String,
                nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::set_string::<Model>(instance, valueReferences, nValueReferences, values, nValues) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat32(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _values: *mut fmi3Float32,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Get("fmi3GetFloat32"), "Float32", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat32(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _values: *const fmi3Float32,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Set("fmi3SetFloat32"), "Float32", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt8(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _values: *mut fmi3Int8,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Get("fmi3GetInt8"), "Int8", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt8(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _values: *const fmi3Int8,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Set("fmi3SetInt8"), "Int8", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt8(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _values: *mut fmi3UInt8,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Get("fmi3GetUInt8"), "UInt8", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt8(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _values: *const fmi3UInt8,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Set("fmi3SetUInt8"), "UInt8", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt16(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _values: *mut fmi3Int16,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Get("fmi3GetInt16"), "Int16", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt16(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _values: *const fmi3Int16,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Set("fmi3SetInt16"), "Int16", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt16(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _values: *mut fmi3UInt16,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Get("fmi3GetUInt16"), "UInt16", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt16(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _values: *const fmi3UInt16,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Set("fmi3SetUInt16"), "UInt16", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt32(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _values: *mut fmi3UInt32,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Get("fmi3GetUInt32"), "UInt32", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt32(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _values: *const fmi3UInt32,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Set("fmi3SetUInt32"), "UInt32", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt64(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _values: *mut fmi3Int64,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Get("fmi3GetInt64"), "Int64", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt64(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _values: *const fmi3Int64,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Set("fmi3SetInt64"), "Int64", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt64(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _values: *mut fmi3UInt64,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Get("fmi3GetUInt64"), "UInt64", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt64(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _values: *const fmi3UInt64,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Set("fmi3SetUInt64"), "UInt64", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _valueSizes: *mut usize,
                _values: *mut fmi3Binary,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Get("fmi3GetBinary"), "Binary", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                _valueSizes: *const usize,
                _values: *const fmi3Binary,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unused_type::<Model>(instance, F::Set("fmi3SetBinary"), "Binary", valueReferences, nValueReferences) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(
                instance: fmi3Instance,
                _valueReferences: *const fmi3ValueReference,
                _nValueReferences: usize,
                _values: *mut fmi3Clock
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::Clock("fmi3GetClock"), "this FMU has no clocks") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(
                instance: fmi3Instance,
                _valueReferences: *const fmi3ValueReference,
                _nValueReferences: usize,
                _values: *const fmi3Clock
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::Clock("fmi3SetClock"), "this FMU has no clocks") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
                instance: fmi3Instance,
                _valueReference: fmi3ValueReference,
                _nDependencies: *mut usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::GetNumberOfVariableDependencies, "per-element dependencies are not provided (providesPerElementDependencies=\"false\"); see <ModelStructure> in modelDescription.xml") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(
                instance: fmi3Instance,
                _dependent: fmi3ValueReference,
                _elementIndicesOfDependent: *mut usize,
                _independents: *mut fmi3ValueReference,
                _elementIndicesOfIndependents: *mut usize,
                _dependencyKinds: *mut fmi3DependencyKind,
                _nDependencies: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::GetVariableDependencies, "per-element dependencies are not provided (providesPerElementDependencies=\"false\"); see <ModelStructure> in modelDescription.xml") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(
                instance: fmi3Instance,
                FMUState: *mut fmi3FMUState
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::get_fmu_state::<Model>(instance, FMUState) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(
                instance: fmi3Instance,
                FMUState: fmi3FMUState
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::set_fmu_state::<Model>(instance, FMUState) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(
                instance: fmi3Instance,
                FMUState: *mut fmi3FMUState
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::free_fmu_state::<Model>(instance, FMUState) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                instance: fmi3Instance,
                FMUState: fmi3FMUState,
                size: *mut usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::serialized_fmu_state_size::<Model>(instance, FMUState, size) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                instance: fmi3Instance,
                FMUState: fmi3FMUState,
                serializedState: *mut fmi3Byte,
                size: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::serialize_fmu_state::<Model>(instance, FMUState, serializedState, size) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                instance: fmi3Instance,
                serializedState: *const fmi3Byte,
                size: usize,
                FMUState: *mut fmi3FMUState
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::deserialize_fmu_state::<Model>(instance, serializedState, size, FMUState) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
                instance: fmi3Instance,
                unknowns: *const fmi3ValueReference,
                nUnknowns: usize,
                knowns: *const fmi3ValueReference,
                nKnowns: usize,
                seed: *const fmi3Float64,
                nSeed: usize,
                sensitivity: *mut fmi3Float64,
                nSensitivity: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::get_directional_derivative::<Model>(instance, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity, nSensitivity) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(
                instance: fmi3Instance,
                unknowns: *const fmi3ValueReference,
                nUnknowns: usize,
                knowns: *const fmi3ValueReference,
                nKnowns: usize,
                seed: *const fmi3Float64,
                nSeed: usize,
                sensitivity: *mut fmi3Float64,
                nSensitivity: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::get_adjoint_derivative::<Model>(instance, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity, nSensitivity) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(
                instance: fmi3Instance
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::EnterConfigurationMode, "this FMU has no structural parameters (no Configuration Mode)") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(
                instance: fmi3Instance
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::ExitConfigurationMode, "this FMU has no structural parameters (no Configuration Mode)") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(
                instance: fmi3Instance,
                _valueReferences: *const fmi3ValueReference,
                _nValueReferences: usize,
                _intervals: *mut fmi3Float64,
                _qualifiers: *mut fmi3IntervalQualifier
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::Clock("fmi3GetIntervalDecimal"), "this FMU has no clocks") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(
                instance: fmi3Instance,
                _valueReferences: *const fmi3ValueReference,
                _nValueReferences: usize,
                _counters: *mut fmi3UInt64,
                _resolutions: *mut fmi3UInt64,
                _qualifiers: *mut fmi3IntervalQualifier
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::Clock("fmi3GetIntervalFraction"), "this FMU has no clocks") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(
                instance: fmi3Instance,
                _valueReferences: *const fmi3ValueReference,
                _nValueReferences: usize,
                _shifts: *mut fmi3Float64
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::Clock("fmi3GetShiftDecimal"), "this FMU has no clocks") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftFraction(
                instance: fmi3Instance,
                _valueReferences: *const fmi3ValueReference,
                _nValueReferences: usize,
                _counters: *mut fmi3UInt64,
                _resolutions: *mut fmi3UInt64
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::Clock("fmi3GetShiftFraction"), "this FMU has no clocks") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(
                instance: fmi3Instance,
                _valueReferences: *const fmi3ValueReference,
                _nValueReferences: usize,
                _intervals: *const fmi3Float64
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::Clock("fmi3SetIntervalDecimal"), "this FMU has no clocks") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(
                instance: fmi3Instance,
                _valueReferences: *const fmi3ValueReference,
                _nValueReferences: usize,
                _counters: *const fmi3UInt64,
                _resolutions: *const fmi3UInt64
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::Clock("fmi3SetIntervalFraction"), "this FMU has no clocks") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(
                instance: fmi3Instance,
                _valueReferences: *const fmi3ValueReference,
                _nValueReferences: usize,
                _shifts: *const fmi3Float64
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::Clock("fmi3SetShiftDecimal"), "this FMU has no clocks") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftFraction(
                instance: fmi3Instance,
                _valueReferences: *const fmi3ValueReference,
                _nValueReferences: usize,
                _counters: *const fmi3UInt64,
                _resolutions: *const fmi3UInt64
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::Clock("fmi3SetShiftFraction"), "this FMU has no clocks") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
                instance: fmi3Instance,
                discreteStatesNeedUpdate: *mut fmi3Boolean,
                terminateSimulation: *mut fmi3Boolean,
                nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
                valuesOfContinuousStatesChanged: *mut fmi3Boolean,
                nextEventTimeDefined: *mut fmi3Boolean,
                nextEventTime: *mut fmi3Float64
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::update_discrete_states::<Model>(instance, discreteStatesNeedUpdate, terminateSimulation, nominalsOfContinuousStatesChanged, valuesOfContinuousStatesChanged, nextEventTimeDefined, nextEventTime) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterStepMode(
                instance: fmi3Instance
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::enter_step_mode::<Model>(instance) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(
                instance: fmi3Instance,
                _valueReferences: *const fmi3ValueReference,
                _nValueReferences: usize,
                _orders: *const fmi3Int32,
                _values: *mut fmi3Float64,
                _nValues: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::GetOutputDerivatives, "output derivatives are not provided (maxOutputDerivativeOrder=\"0\")") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(
                instance: fmi3Instance,
                currentCommunicationPoint: fmi3Float64,
                communicationStepSize: fmi3Float64,
                noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
                eventHandlingNeeded: *mut fmi3Boolean,
                terminateSimulation: *mut fmi3Boolean,
                earlyReturn: *mut fmi3Boolean,
                lastSuccessfulTime: *mut fmi3Float64
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::do_step::<Model>(instance, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint, eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(
                instance: fmi3Instance,
                _clockReference: fmi3ValueReference,
                _activationTime: fmi3Float64
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::ActivateModelPartition, "Scheduled Execution is not supported by this FMU") })
            }

            $crate::export_fmi3!(@me_fns $kind);
        }
    };
    (@me_fns cs_only) => {
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(
                instance: fmi3Instance
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::EnterContinuousTimeMode, "Model Exchange is not supported, this FMU implements Co-Simulation only") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
                instance: fmi3Instance,
                _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
                _enterEventMode: *mut fmi3Boolean,
                _terminateSimulation: *mut fmi3Boolean
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::CompletedIntegratorStep, "Model Exchange is not supported, this FMU implements Co-Simulation only") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(
                instance: fmi3Instance,
                _time: fmi3Float64
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::SetTime, "Model Exchange is not supported, this FMU implements Co-Simulation only") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(
                instance: fmi3Instance,
                _continuousStates: *const fmi3Float64,
                _nContinuousStates: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::SetContinuousStates, "Model Exchange is not supported, this FMU implements Co-Simulation only") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
                instance: fmi3Instance,
                _derivatives: *mut fmi3Float64,
                _nContinuousStates: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::GetContinuousStateDerivatives, "Model Exchange is not supported, this FMU implements Co-Simulation only") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(
                instance: fmi3Instance,
                _eventIndicators: *mut fmi3Float64,
                _nEventIndicators: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::GetEventIndicators, "Model Exchange is not supported, this FMU implements Co-Simulation only") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(
                instance: fmi3Instance,
                _continuousStates: *mut fmi3Float64,
                _nContinuousStates: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::GetContinuousStates, "Model Exchange is not supported, this FMU implements Co-Simulation only") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
                instance: fmi3Instance,
                _nominals: *mut fmi3Float64,
                _nContinuousStates: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::GetNominalsOfContinuousStates, "Model Exchange is not supported, this FMU implements Co-Simulation only") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
                instance: fmi3Instance,
                _nEventIndicators: *mut usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::GetNumberOfEventIndicators, "Model Exchange is not supported, this FMU implements Co-Simulation only") })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
                instance: fmi3Instance,
                _nContinuousStates: *mut usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::unsupported::<Model>(instance, F::GetNumberOfContinuousStates, "Model Exchange is not supported, this FMU implements Co-Simulation only") })
            }

    };
    (@me_fns model_exchange) => {
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(
                instance: fmi3Instance
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::enter_continuous_time_mode::<Model>(instance) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
                instance: fmi3Instance,
                noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
                enterEventMode: *mut fmi3Boolean,
                terminateSimulation: *mut fmi3Boolean
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::completed_integrator_step::<Model>(instance, noSetFMUStatePriorToCurrentPoint, enterEventMode, terminateSimulation) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(
                instance: fmi3Instance,
                time: fmi3Float64
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::set_time::<Model>(instance, time) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(
                instance: fmi3Instance,
                continuousStates: *const fmi3Float64,
                nContinuousStates: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::set_continuous_states::<Model>(instance, continuousStates, nContinuousStates) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
                instance: fmi3Instance,
                derivatives: *mut fmi3Float64,
                nContinuousStates: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::get_continuous_state_derivatives::<Model>(instance, derivatives, nContinuousStates) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(
                instance: fmi3Instance,
                eventIndicators: *mut fmi3Float64,
                nEventIndicators: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::get_event_indicators::<Model>(instance, eventIndicators, nEventIndicators) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(
                instance: fmi3Instance,
                continuousStates: *mut fmi3Float64,
                nContinuousStates: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::get_continuous_states::<Model>(instance, continuousStates, nContinuousStates) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
                instance: fmi3Instance,
                nominals: *mut fmi3Float64,
                nContinuousStates: usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::get_nominals_of_continuous_states::<Model>(instance, nominals, nContinuousStates) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
                instance: fmi3Instance,
                nEventIndicators: *mut usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::get_number_of_event_indicators::<Model>(instance, nEventIndicators) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
                instance: fmi3Instance,
                nContinuousStates: *mut usize
            ) -> fmi3Status {
                glue::guard_status(|| unsafe { glue::get_number_of_continuous_states::<Model>(instance, nContinuousStates) })
            }

    };
}

/// Run `f`, turning a panic into `fmi3Fatal` (last line of defence; the functions of [`api`]
/// already catch and log panics of model code).
pub fn guard_status(f: impl FnOnce() -> types::fmi3Status) -> types::fmi3Status {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or(types::fmi3Status::Fatal)
}

/// Run `f`, turning a panic into NULL.
pub fn guard_const_ptr<T>(f: impl FnOnce() -> *const T) -> *const T {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or(std::ptr::null())
}
