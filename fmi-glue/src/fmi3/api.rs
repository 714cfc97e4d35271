//! The FMI 3.0 functions as generic Rust functions over a [`CoSimModel`] (and, for Model
//! Exchange, a [`ModelExchange`]). [`crate::export_fmi3!`] only forwards to these.
//!
//! Same rules as [`crate::fmi2::api`]: every instance function goes through one dispatch
//! (handle lookup in the registry, interface and life-cycle checks, `catch_unwind`, status
//! merge, Error/Fatal states); errors are logged with the function's name through the master's
//! `logMessage` callback (Error and Fatal always, the rest when their category is on).
//!
//! Types: the tables have Real (→ `Float64`), Integer (→ `Int32`), Boolean and String variables.
//! The getters and setters of the other FMI 3 types (Float32, Int8 … UInt64, Binary) are
//! exported and behave as the standard says for a model without variables of that type: with no
//! value references they succeed, any value reference is an error naming its real type. Arrays
//! are not used: `nValues` must equal `nValueReferences`.
#![allow(non_upper_case_globals, clippy::too_many_arguments)]

use std::ffi::c_char;
use std::panic::catch_unwind;
use std::ptr;

use super::state::{Fmi3Function, ModelState};
use super::types::*;
use crate::core::{c_str, c_strs, in_slice, out_ref, out_slice, write_opt};
use crate::instance::{panic_text, Fail, Interface};
use crate::logger::{Logger, Status};
use crate::model::{CoSimModel, ModelExchange};
use crate::variables::{implicit_time_vr, validate_variables_once, VarType};

type F = Fmi3Function;

// The entry points both versions share but for their C types (see `crate::shared_api`).
crate::shared_api::version_api! {
    prefix: "fmi3",
    component: fmi3Instance,
    status: fmi3Status,
    boolean: fmi3Boolean,
    true_: fmi3True,
    false_: fmi3False,
    real: fmi3Float64,
    byte: fmi3Byte,
    fmu_state: fmi3FMUState,
    state_word: "FMUState",
    function: F,
    state: ModelState,
    fmu_state_functions: [
        GetFMUState,
        SetFMUState,
        FreeFMUState,
        SerializedFMUStateSize,
        SerializeFMUState,
        DeserializeFMUState
    ],
    state_names: ["nContinuousStates", "continuousStates[]", "nominals[]"],
}

fn check_n_values(n_vr: usize, n_values: usize) -> Result<(), Fail> {
    if n_vr == n_values {
        Ok(())
    } else {
        Err(format!(
            "nValues = {n_values} differs from nValueReferences = {n_vr} (this FMU has no array \
             variables)"
        )
        .into())
    }
}

// ---------------------------------------------------------------------------------------------
// Functions without an instance
// ---------------------------------------------------------------------------------------------

/// `fmi3GetVersion`: `"3.0"`.
pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// The argument checks shared by the instantiate functions.
///
/// # Safety
/// String arguments must be NULL or NUL-terminated.
unsafe fn check_instantiate<M: CoSimModel>(
    name: Result<Option<&str>, String>,
    token: fmi3String,
) -> Result<(), String> {
    match name? {
        None | Some("") => return Err("missing instance name".into()),
        Some(_) => {}
    }
    let expected = M::INSTANTIATION_TOKEN;
    // SAFETY: NULL or NUL-terminated by contract.
    match unsafe { c_str(token, "instantiationToken")? } {
        None => return Err("instantiationToken is NULL".into()),
        Some(g) if g != expected.as_str() => {
            return Err(format!(
                "instantiationToken {g} does not match this binary's token {expected} \
                 (modelDescription.xml and binary are from different builds)"
            ))
        }
        Some(_) => {}
    }
    if let Err(errors) = validate_variables_once(M::VARIABLES) {
        return Err(format!(
            "the model's variable table is invalid: {}",
            errors.join("; ")
        ));
    }
    if M::INFO
        .capabilities
        .can_be_instantiated_only_once_per_process
        && Inst::<M>::live_count() > 0
    {
        return Err("this FMU can be instantiated only once per process".into());
    }
    Ok(())
}

/// Shared body of the instantiate functions: checks, logger, model, registry.
///
/// # Safety
/// As [`instantiate_co_simulation`].
unsafe fn instantiate<M: CoSimModel>(
    function: &str,
    interface: Interface,
    instance_name: fmi3String,
    token: fmi3String,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    extra_check: impl FnOnce() -> Result<(), String>,
) -> fmi3Instance {
    let logger = Logger::fmi3(log_message, environment, logging_on != fmi3False);
    // SAFETY: NULL or NUL-terminated by contract.
    let name = unsafe { c_str(instance_name, "instanceName") };
    // SAFETY: as for the name.
    let checked = unsafe { check_instantiate::<M>(name, token) }.and_then(|()| extra_check());
    if let Err(m) = checked {
        logger.status(Status::Error, format_args!("{function}: {m}"));
        return ptr::null_mut();
    }
    let model = match catch_unwind(M::new) {
        Ok(m) => m,
        Err(payload) => {
            logger.status(
                Status::Fatal,
                format_args!("{function}: panic: {}", panic_text(&*payload)),
            );
            return ptr::null_mut();
        }
    };
    let inst = Box::new(Inst::new(
        logger,
        model,
        interface,
        implicit_time_vr(M::VARIABLES),
    ));
    inst.register() as fmi3Instance
}

/// `fmi3InstantiateModelExchange` (NULL with a logged reason if the model has no Model
/// Exchange, the token differs, or the name is missing). `resourcePath` and `visible` are
/// ignored.
///
/// # Safety
/// String arguments must be NULL or NUL-terminated; the callback must be NULL or valid for the
/// lifetime of the instance.
pub unsafe fn instantiate_model_exchange<M: CoSimModel>(
    instance_name: fmi3String,
    token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    unsafe {
        instantiate::<M>(
            "fmi3InstantiateModelExchange",
            Interface::ModelExchange,
            instance_name,
            token,
            logging_on,
            environment,
            log_message,
            || {
                if M::INFO.model_exchange {
                    Ok(())
                } else {
                    Err(
                        "Model Exchange is not supported, this FMU implements Co-Simulation only"
                            .into(),
                    )
                }
            },
        )
    }
}

/// `fmi3InstantiateCoSimulation`. `eventModeUsed` must be false (`hasEventMode="false"`) and
/// no intermediate variables can be required (`providesIntermediateUpdate="false"`);
/// `earlyReturnAllowed` is accepted (steps never return early).
///
/// # Safety
/// As [`instantiate_model_exchange`]; `required` must point to `n_required` value references.
pub unsafe fn instantiate_co_simulation<M: CoSimModel>(
    instance_name: fmi3String,
    token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required: *const fmi3ValueReference,
    n_required: usize,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    unsafe {
        instantiate::<M>(
            "fmi3InstantiateCoSimulation",
            Interface::CoSimulation,
            instance_name,
            token,
            logging_on,
            environment,
            log_message,
            || {
                if event_mode_used != fmi3False {
                    Err(
                        "eventModeUsed = true, but this FMU has no event mode in Co-Simulation \
                         (hasEventMode=\"false\")"
                            .into(),
                    )
                } else if n_required > 0 {
                    Err(format!(
                        "{n_required} required intermediate variables, but this FMU provides no \
                         intermediate update"
                    ))
                } else {
                    Ok(())
                }
            },
        )
    }
}

/// `fmi3InstantiateScheduledExecution`: not supported; logs why and returns NULL.
///
/// # Safety
/// As [`instantiate_model_exchange`].
pub unsafe fn instantiate_scheduled_execution<M: CoSimModel>(
    _instance_name: fmi3String,
    _token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    _logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _clock_update: fmi3ClockUpdateCallback,
    _lock_preemption: fmi3LockPreemptionCallback,
    _unlock_preemption: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    let logger = Logger::fmi3(log_message, environment, true);
    logger.status(
        Status::Error,
        "fmi3InstantiateScheduledExecution: Scheduled Execution is not supported by this FMU",
    );
    ptr::null_mut()
}

// ---------------------------------------------------------------------------------------------
// Life cycle
// ---------------------------------------------------------------------------------------------

/// `fmi3EnterInitializationMode`: the experiment (tolerance, start, stop) arrives here in FMI 3.
///
/// # Safety
/// `c` may be anything.
pub unsafe fn enter_initialization_mode<M: CoSimModel>(
    c: fmi3Instance,
    tolerance_defined: fmi3Boolean,
    tolerance: fmi3Float64,
    start_time: fmi3Float64,
    stop_time_defined: fmi3Boolean,
    stop_time: fmi3Float64,
) -> fmi3Status {
    let tolerance = (tolerance_defined != fmi3False).then_some(tolerance);
    let stop_time = (stop_time_defined != fmi3False).then_some(stop_time);
    unsafe {
        with_instance::<M>(c, F::EnterInitializationMode, move |inst| {
            inst.setup_experiment(tolerance, start_time, stop_time)?;
            inst.enter_initialization_mode()
        })
    }
}

/// `fmi3EnterEventMode`: Model Exchange from Continuous-Time Mode; in Co-Simulation an error
/// (no event mode).
///
/// # Safety
/// `c` may be anything.
pub unsafe fn enter_event_mode<M: CoSimModel>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, F::EnterEventMode, move |inst| {
            if inst.core.interface == Interface::CoSimulation {
                return Err(
                    "this FMU has no event mode in Co-Simulation (hasEventMode=\"false\")".into(),
                );
            }
            inst.core.state = ModelState::EventMode;
            Ok(Status::Ok)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Get / set
// ---------------------------------------------------------------------------------------------

/// `fmi3GetFloat64` (Real variables, plus the implicit independent variable `time`).
///
/// # Safety
/// `vr` must point to `nvr` value references and `values` to `n_values` writable values.
pub unsafe fn get_float64<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        with_instance_reading::<M>(c, F::Get("fmi3GetFloat64"), vr, nvr, move |inst| {
            check_n_values(nvr, n_values)?;
            let vrs = in_slice(vr, nvr, "valueReferences[]")?;
            let out = out_slice(values, nvr, "values[]")?;
            inst.get_reals(vrs, out, Some(|t| t))
        })
    }
}

/// `fmi3GetInt32` (Integer variables).
///
/// # Safety
/// As [`get_float64`].
pub unsafe fn get_int32<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        with_instance_reading::<M>(c, F::Get("fmi3GetInt32"), vr, nvr, move |inst| {
            check_n_values(nvr, n_values)?;
            let vrs = in_slice(vr, nvr, "valueReferences[]")?;
            let out = out_slice(values, nvr, "values[]")?;
            inst.get_values(
                vrs,
                out,
                VarType::Integer,
                |m: &M, _, r| m.get_integer(r),
                None,
            )
        })
    }
}

/// `fmi3GetBoolean`.
///
/// # Safety
/// As [`get_float64`].
pub unsafe fn get_boolean<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        with_instance_reading::<M>(c, F::Get("fmi3GetBoolean"), vr, nvr, move |inst| {
            check_n_values(nvr, n_values)?;
            let vrs = in_slice(vr, nvr, "valueReferences[]")?;
            let out = out_slice(values, nvr, "values[]")?;
            inst.get_values(
                vrs,
                out,
                VarType::Boolean,
                |m: &M, _, r| m.get_boolean(r).map(c_bool),
                None,
            )
        })
    }
}

/// `fmi3GetString`. The returned pointers stay valid until the next `fmi3GetString` on this
/// instance (or `fmi3Reset`, `fmi3SetFMUState`, `fmi3FreeInstance`).
///
/// # Safety
/// As [`get_float64`].
pub unsafe fn get_string<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3String,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        with_instance_reading::<M>(c, F::Get("fmi3GetString"), vr, nvr, move |inst| {
            check_n_values(nvr, n_values)?;
            let vrs = in_slice(vr, nvr, "valueReferences[]")?;
            let out = out_slice(values, nvr, "values[]")?;
            inst.get_strings(vrs, out)
        })
    }
}

/// `fmi3SetFloat64`.
///
/// # Safety
/// `vr` must point to `nvr` value references and `values` to `n_values` values.
pub unsafe fn set_float64<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, F::Set("fmi3SetFloat64"), move |inst| {
            check_n_values(nvr, n_values)?;
            let vrs = in_slice(vr, nvr, "valueReferences[]")?;
            let vals = in_slice(values, nvr, "values[]")?;
            inst.set_reals(vrs, vals)
        })
    }
}

/// `fmi3SetInt32`.
///
/// # Safety
/// As [`set_float64`].
pub unsafe fn set_int32<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, F::Set("fmi3SetInt32"), move |inst| {
            check_n_values(nvr, n_values)?;
            let vrs = in_slice(vr, nvr, "valueReferences[]")?;
            let vals = in_slice(values, nvr, "values[]")?;
            inst.set_values(vrs, vals, VarType::Integer, |m: &mut M, _, r, x| {
                m.set_integer(r, x)
            })
        })
    }
}

/// `fmi3SetBoolean` (any non-zero byte is true).
///
/// # Safety
/// As [`set_float64`].
pub unsafe fn set_boolean<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, F::Set("fmi3SetBoolean"), move |inst| {
            check_n_values(nvr, n_values)?;
            let vrs = in_slice(vr, nvr, "valueReferences[]")?;
            let vals = in_slice(values, nvr, "values[]")?;
            inst.set_values(vrs, vals, VarType::Boolean, |m: &mut M, _, r, x| {
                m.set_boolean(r, x != fmi3False)
            })
        })
    }
}

/// `fmi3SetString` (NULL strings and invalid UTF-8 are errors).
///
/// # Safety
/// As [`set_float64`]; each string must be NULL or NUL-terminated.
pub unsafe fn set_string<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3String,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, F::Set("fmi3SetString"), move |inst| {
            check_n_values(nvr, n_values)?;
            let vrs = in_slice(vr, nvr, "valueReferences[]")?;
            let texts = c_strs(values, nvr, "values[]")?;
            inst.set_values(vrs, &texts, VarType::String, |m: &mut M, _, r, s| {
                m.set_string(r, s)
            })
        })
    }
}

/// The getters and setters of types the tables never use (Float32, Int8 … UInt64 except Int32,
/// Binary): nothing to do for no value references, else an error naming the variable's real
/// type. The value arrays are never touched.
///
/// # Safety
/// `vr` must point to `nvr` value references (or be anything for `nvr == 0`).
pub unsafe fn unused_type<M: CoSimModel>(
    c: fmi3Instance,
    f: Fmi3Function,
    fmi3_type: &'static str,
    vr: *const fmi3ValueReference,
    nvr: usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, f, move |inst| {
            let vrs = in_slice(vr, nvr, "valueReferences[]")?;
            match vrs.first() {
                None => Ok(Status::Ok),
                Some(&r) => {
                    let what = match M::VARIABLES.iter().find(|v| v.value_reference == r) {
                        Some(v) => format!(
                            "value reference {r} is the {} variable \"{}\"",
                            fmi3_type_name(v.var_type()),
                            v.name
                        ),
                        None if Some(r) == inst.implicit_time => {
                            format!("value reference {r} is the Float64 variable \"time\"")
                        }
                        None => format!("unknown value reference {r}"),
                    };
                    Err(format!("{what}; this FMU has no {fmi3_type} variables").into())
                }
            }
        })
    }
}

/// The FMI 3 type name of a table type.
pub fn fmi3_type_name(t: VarType) -> &'static str {
    match t {
        VarType::Real => "Float64",
        VarType::Integer => "Int32",
        VarType::Boolean => "Boolean",
        VarType::String => "String",
    }
}

/// A function of a feature this FMU does not have: `fmi3Error` with `why` logged; arguments
/// are never touched.
///
/// # Safety
/// `c` may be anything.
pub unsafe fn unsupported<M: CoSimModel>(
    c: fmi3Instance,
    f: Fmi3Function,
    why: &'static str,
) -> fmi3Status {
    unsafe { with_instance::<M>(c, f, |_| Err(why.into())) }
}

// ---------------------------------------------------------------------------------------------
// FMU state
// ---------------------------------------------------------------------------------------------

// ---------------------------------------------------------------------------------------------
// Derivatives
// ---------------------------------------------------------------------------------------------

/// Shared checks of the two derivative functions: the capability, Float64 references, and the
/// seed/sensitivity lengths.
fn require_derivatives<M: CoSimModel>() -> Result<(), Fail> {
    if !M::INFO.capabilities.provides_directional_derivative {
        return Err("this FMU provides no directional or adjoint derivatives \
                    (providesDirectionalDerivatives=\"false\")"
            .into());
    }
    Ok(())
}

/// `fmi3GetDirectionalDerivative`: `sensitivity = J seed` (`nSeed` = `nKnowns`,
/// `nSensitivity` = `nUnknowns`: scalar variables only).
///
/// # Safety
/// Arrays must have the stated lengths.
pub unsafe fn get_directional_derivative<M: CoSimModel>(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, F::GetDirectionalDerivative, move |inst| {
            if n_seed != n_knowns || n_sensitivity != n_unknowns {
                return Err(format!(
                    "nSeed = {n_seed} must equal nKnowns = {n_knowns} and nSensitivity = \
                     {n_sensitivity} nUnknowns = {n_unknowns} (scalar variables only)"
                )
                .into());
            }
            let unknowns = in_slice(unknowns, n_unknowns, "unknowns[]")?;
            let knowns = in_slice(knowns, n_knowns, "knowns[]")?;
            let seed = in_slice(seed, n_seed, "seed[]")?;
            let out = out_slice(sensitivity, n_sensitivity, "sensitivity[]")?;
            require_derivatives::<M>()?;
            inst.directional_derivative(unknowns, knowns, seed, out)
        })
    }
}

/// `fmi3GetAdjointDerivative`: `sensitivity = Jᵀ seed` (`nSeed` = `nUnknowns`,
/// `nSensitivity` = `nKnowns`).
///
/// # Safety
/// Arrays must have the stated lengths.
pub unsafe fn get_adjoint_derivative<M: CoSimModel>(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, F::GetAdjointDerivative, move |inst| {
            if n_seed != n_unknowns || n_sensitivity != n_knowns {
                return Err(format!(
                    "nSeed = {n_seed} must equal nUnknowns = {n_unknowns} and nSensitivity = \
                     {n_sensitivity} nKnowns = {n_knowns} (scalar variables only)"
                )
                .into());
            }
            let unknowns = in_slice(unknowns, n_unknowns, "unknowns[]")?;
            let knowns = in_slice(knowns, n_knowns, "knowns[]")?;
            let seed = in_slice(seed, n_seed, "seed[]")?;
            let out = out_slice(sensitivity, n_sensitivity, "sensitivity[]")?;
            require_derivatives::<M>()?;
            inst.adjoint_derivative(unknowns, knowns, seed, out)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Discrete states (no discrete states, no events)
// ---------------------------------------------------------------------------------------------

/// `fmi3EvaluateDiscreteStates`: nothing to evaluate.
///
/// # Safety
/// `c` may be anything.
pub unsafe fn evaluate_discrete_states<M: CoSimModel>(c: fmi3Instance) -> fmi3Status {
    unsafe { with_instance::<M>(c, F::EvaluateDiscreteStates, |_| Ok(Status::Ok)) }
}

/// `fmi3UpdateDiscreteStates`: no discrete states, no events, no next event time; every flag is
/// false (`terminateSimulation` true only if a step asked to terminate). NULL out-pointers are
/// skipped.
///
/// # Safety
/// The out pointers must be NULL or valid for writes.
pub unsafe fn update_discrete_states<M: CoSimModel>(
    c: fmi3Instance,
    discrete_states_need_update: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    nominals_changed: *mut fmi3Boolean,
    values_changed: *mut fmi3Boolean,
    next_event_time_defined: *mut fmi3Boolean,
    next_event_time: *mut fmi3Float64,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, F::UpdateDiscreteStates, move |inst| {
            write_opt(discrete_states_need_update, fmi3False);
            write_opt(terminate_simulation, c_bool(inst.core.terminate_requested));
            write_opt(nominals_changed, fmi3False);
            write_opt(values_changed, fmi3False);
            write_opt(next_event_time_defined, fmi3False);
            write_opt(next_event_time, 0.0);
            Ok(Status::Ok)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Model Exchange
// ---------------------------------------------------------------------------------------------

/// `fmi3GetContinuousStateDerivatives` (a model error is `fmi3Error` with the reason logged;
/// nothing is written then).
///
/// # Safety
/// `dx` must point to `nx` writable values.
pub unsafe fn get_continuous_state_derivatives<M: ModelExchange>(
    c: fmi3Instance,
    dx: *mut fmi3Float64,
    nx: usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, F::GetContinuousStateDerivatives, move |inst| {
            inst.derivatives(dx, nx, "nContinuousStates")
        })
    }
}

/// `fmi3GetEventIndicators`: there are none (`nEventIndicators` must be 0).
///
/// # Safety
/// `c` may be anything; the array is not touched.
pub unsafe fn get_event_indicators<M: ModelExchange>(
    c: fmi3Instance,
    _indicators: *mut fmi3Float64,
    ni: usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, F::GetEventIndicators, |_| {
            if ni == 0 {
                Ok(Status::Ok)
            } else {
                Err(format!("nEventIndicators = {ni}, but the FMU has none").into())
            }
        })
    }
}

/// `fmi3GetNumberOfEventIndicators`: 0.
///
/// # Safety
/// `n` must be NULL or point to a `size_t`.
pub unsafe fn get_number_of_event_indicators<M: ModelExchange>(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, F::GetNumberOfEventIndicators, |_| {
            *out_ref(n, "nEventIndicators")? = 0;
            Ok(Status::Ok)
        })
    }
}

/// `fmi3GetNumberOfContinuousStates`.
///
/// # Safety
/// `n` must be NULL or point to a `size_t`.
pub unsafe fn get_number_of_continuous_states<M: ModelExchange>(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, F::GetNumberOfContinuousStates, move |inst| {
            *out_ref(n, "nContinuousStates")? = inst.n_states;
            Ok(Status::Ok)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Co-Simulation
// ---------------------------------------------------------------------------------------------

/// `fmi3EnterStepMode` (only reachable from Event Mode, which Co-Simulation instances of this
/// FMU never enter).
///
/// # Safety
/// `c` may be anything.
pub unsafe fn enter_step_mode<M: CoSimModel>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, F::EnterStepMode, move |inst| {
            inst.core.state = ModelState::StepMode;
            Ok(Status::Ok)
        })
    }
}

/// `fmi3DoStep`. The same checks as `fmi2DoStep` (step finite and > 0, communication point =
/// the FMU's time within `time_tolerance`, not past the stop time, fixed step if required).
/// Out-arguments: `eventHandlingNeeded` and `earlyReturn` are false; `terminateSimulation` is
/// what the model asked for; `lastSuccessfulTime` is the end of the step (or, after a discard,
/// where the model got to). A discard leaves the instance in Step Mode at the old time. NULL
/// out-pointers are skipped.
///
/// # Safety
/// The out pointers must be NULL or valid for writes.
pub unsafe fn do_step<M: CoSimModel>(
    c: fmi3Instance,
    current_time: fmi3Float64,
    step: fmi3Float64,
    _no_set_fmu_state_prior_to_current_point: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, F::DoStep, move |inst| {
            let (status, report) = inst.do_step("fmi3DoStep", current_time, step, || {
                write_opt(event_handling_needed, fmi3False);
                write_opt(early_return, fmi3False);
            })?;
            write_opt(terminate_simulation, c_bool(report.terminate));
            write_opt(last_successful_time, report.last_successful_time);
            Ok(status)
        })
    }
}
