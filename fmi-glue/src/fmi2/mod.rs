//! FMI 2.0 Co-Simulation: C types, the life-cycle state machine, the instance registry and the
//! generic implementations of every FMI 2.0 function ([`api`]), exported by
//! [`crate::export_fmi2!`].

pub mod api;
pub mod state;
pub mod types;

pub use api::*;
pub use state::{Fmi2Function, ModelState, StateMask, EXPORTED_FUNCTIONS};

/// Export every FMI 2.0 function (common, Co-Simulation and Model Exchange) for a model type,
/// as `#[unsafe(no_mangle)] extern "C"` symbols of the crate that invokes it (once, in a cdylib).
///
/// ```ignore
/// fmi_glue::export_fmi2!(MyModel);                 // Co-Simulation only: ME functions fail
/// fmi_glue::export_fmi2!(MyModel, model_exchange); // also Model Exchange (M: ModelExchange)
/// ```
///
/// The functions live in a hidden module `__fmi2_exports`; each one only forwards to the
/// generic function of [`crate::fmi2::api`] inside a panic guard. The second form requires
/// `ModelInfo::model_exchange == true`, the first `false` (a compile-time check, so the XML and
/// the binary cannot disagree).
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        $crate::export_fmi2!(@impl $model, cs_only);
    };
    ($model:ty, model_exchange) => {
        $crate::export_fmi2!(@impl $model, model_exchange);
    };
    (@flag cs_only) => { false };
    (@flag model_exchange) => { true };
    (@impl $model:ty, $kind:ident) => {
        const _: () = assert!(
            <$model as $crate::CoSimModel>::INFO.model_exchange == $crate::export_fmi2!(@flag $kind),
            "ModelInfo::model_exchange must match the `model_exchange` argument of export_fmi2!"
        );

        #[doc(hidden)]
        type __Fmi2ExportedModel = $model;

        #[doc(hidden)]
        #[allow(non_snake_case, missing_docs, clippy::missing_safety_doc)]
        pub mod __fmi2_exports {
            use ::std::ffi::{c_char, c_int};
            use $crate::fmi2::api as glue;
            use $crate::fmi2::types::*;
            use $crate::fmi2::Fmi2Function as F;

            type Model = super::__Fmi2ExportedModel;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                glue::guard_const_ptr(glue::get_types_platform)
            }

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                glue::guard_const_ptr(glue::get_version)
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                loggingOn: fmi2Boolean,
                nCategories: usize,
                categories: *const fmi2String,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::set_debug_logging::<Model>(c, loggingOn, nCategories, categories)
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                instanceName: fmi2String,
                fmuType: c_int,
                fmuGUID: fmi2String,
                fmuResourceLocation: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                loggingOn: fmi2Boolean,
            ) -> fmi2Component {
                glue::guard_ptr(|| unsafe {
                    glue::instantiate::<Model>(
                        instanceName,
                        fmuType,
                        fmuGUID,
                        fmuResourceLocation,
                        functions,
                        visible,
                        loggingOn,
                    )
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                glue::guard_unit(|| unsafe { glue::free_instance::<Model>(c) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                toleranceDefined: fmi2Boolean,
                tolerance: fmi2Real,
                startTime: fmi2Real,
                stopTimeDefined: fmi2Boolean,
                stopTime: fmi2Real,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::setup_experiment::<Model>(
                        c,
                        toleranceDefined,
                        tolerance,
                        startTime,
                        stopTimeDefined,
                        stopTime,
                    )
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::enter_initialization_mode::<Model>(c) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::exit_initialization_mode::<Model>(c) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::terminate::<Model>(c) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::reset::<Model>(c) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::get_real::<Model>(c, vr, nvr, value) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Integer,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::get_integer::<Model>(c, vr, nvr, value) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::get_boolean::<Model>(c, vr, nvr, value) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2String,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::get_string::<Model>(c, vr, nvr, value) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Real,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::set_real::<Model>(c, vr, nvr, value) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Integer,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::set_integer::<Model>(c, vr, nvr, value) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Boolean,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::set_boolean::<Model>(c, vr, nvr, value) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2String,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::set_string::<Model>(c, vr, nvr, value) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: fmi2Component,
                state: *mut fmi2FMUstate,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::get_fmu_state::<Model>(c, state) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: fmi2Component,
                state: fmi2FMUstate,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::set_fmu_state::<Model>(c, state) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: fmi2Component,
                state: *mut fmi2FMUstate,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::free_fmu_state::<Model>(c, state) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                state: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::serialized_fmu_state_size::<Model>(c, state, size)
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                state: fmi2FMUstate,
                serializedState: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::serialize_fmu_state::<Model>(c, state, serializedState, size)
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                serializedState: *const fmi2Byte,
                size: usize,
                state: *mut fmi2FMUstate,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::deserialize_fmu_state::<Model>(c, serializedState, size, state)
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                vUnknown_ref: *const fmi2ValueReference,
                nUnknown: usize,
                vKnown_ref: *const fmi2ValueReference,
                nKnown: usize,
                dvKnown: *const fmi2Real,
                dvUnknown: *mut fmi2Real,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::get_directional_derivative::<Model>(
                        c,
                        vUnknown_ref,
                        nUnknown,
                        vKnown_ref,
                        nKnown,
                        dvKnown,
                        dvUnknown,
                    )
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                order: *const fmi2Integer,
                value: *const fmi2Real,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::set_real_input_derivatives::<Model>(c, vr, nvr, order, value)
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                order: *const fmi2Integer,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::get_real_output_derivatives::<Model>(c, vr, nvr, order, value)
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                currentCommunicationPoint: fmi2Real,
                communicationStepSize: fmi2Real,
                noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::do_step::<Model>(
                        c,
                        currentCommunicationPoint,
                        communicationStepSize,
                        noSetFMUStatePriorToCurrentPoint,
                    )
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::cancel_step::<Model>(c) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                s: c_int,
                value: *mut fmi2Status,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::get_status::<Model>(c, s, value) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                s: c_int,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::get_real_status::<Model>(c, s, value) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                s: c_int,
                value: *mut fmi2Integer,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::get_integer_status::<Model>(c, s, value) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                s: c_int,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::get_boolean_status::<Model>(c, s, value) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                s: c_int,
                value: *mut fmi2String,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::get_string_status::<Model>(c, s, value) })
            }

            $crate::export_fmi2!(@me_fns $kind);
        }
    };
    (@me_fns cs_only) => {
            // Model Exchange: exported so no symbol is missing; always fmi2Error.

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::model_exchange_unsupported::<Model>(c, F::EnterEventMode)
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(
                c: fmi2Component,
                _eventInfo: *mut fmi2EventInfo,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::model_exchange_unsupported::<Model>(c, F::NewDiscreteStates)
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::model_exchange_unsupported::<Model>(c, F::EnterContinuousTimeMode)
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: fmi2Component,
                _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
                _enterEventMode: *mut fmi2Boolean,
                _terminateSimulation: *mut fmi2Boolean,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::model_exchange_unsupported::<Model>(c, F::CompletedIntegratorStep)
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, _time: fmi2Real) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::model_exchange_unsupported::<Model>(c, F::SetTime)
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetContinuousStates(
                c: fmi2Component,
                _x: *const fmi2Real,
                _nx: usize,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::model_exchange_unsupported::<Model>(c, F::SetContinuousStates)
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDerivatives(
                c: fmi2Component,
                _derivatives: *mut fmi2Real,
                _nx: usize,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::model_exchange_unsupported::<Model>(c, F::GetDerivatives)
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetEventIndicators(
                c: fmi2Component,
                _eventIndicators: *mut fmi2Real,
                _ni: usize,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::model_exchange_unsupported::<Model>(c, F::GetEventIndicators)
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetContinuousStates(
                c: fmi2Component,
                _x: *mut fmi2Real,
                _nx: usize,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::model_exchange_unsupported::<Model>(c, F::GetContinuousStates)
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
                c: fmi2Component,
                _x_nominal: *mut fmi2Real,
                _nx: usize,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::model_exchange_unsupported::<Model>(c, F::GetNominalsOfContinuousStates)
                })
            }
    };
    (@me_fns model_exchange) => {
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::enter_event_mode::<Model>(c) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(
                c: fmi2Component,
                eventInfo: *mut fmi2EventInfo,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::new_discrete_states::<Model>(c, eventInfo) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::enter_continuous_time_mode::<Model>(c) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: fmi2Component,
                noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
                enterEventMode: *mut fmi2Boolean,
                terminateSimulation: *mut fmi2Boolean,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::completed_integrator_step::<Model>(
                        c,
                        noSetFMUStatePriorToCurrentPoint,
                        enterEventMode,
                        terminateSimulation,
                    )
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::set_time::<Model>(c, time) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetContinuousStates(
                c: fmi2Component,
                x: *const fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::set_continuous_states::<Model>(c, x, nx) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDerivatives(
                c: fmi2Component,
                derivatives: *mut fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::get_derivatives::<Model>(c, derivatives, nx) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetEventIndicators(
                c: fmi2Component,
                eventIndicators: *mut fmi2Real,
                ni: usize,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::get_event_indicators::<Model>(c, eventIndicators, ni)
                })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetContinuousStates(
                c: fmi2Component,
                x: *mut fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe { glue::get_continuous_states::<Model>(c, x, nx) })
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
                c: fmi2Component,
                x_nominal: *mut fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                glue::guard_status(|| unsafe {
                    glue::get_nominals_of_continuous_states::<Model>(c, x_nominal, nx)
                })
            }
    };
}
