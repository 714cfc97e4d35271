//! The FMI 2.0 functions as generic Rust functions over a [`CoSimModel`]. [`crate::export_fmi2!`]
//! only forwards to these; tests call them directly with raw pointers, exactly as a C master.
//!
//! Every function that takes an `fmi2Component` goes through one entry point, which
//! 1. resolves the handle in the registry (NULL, unknown, freed or wrong-model handles return
//!    `fmi2Error` without logging, since there is no logger to log to),
//! 2. rejects functions of an interface the model or instance lacks (Model Exchange functions
//!    of a Co-Simulation-only model: "Model Exchange is not supported"; `fmi2DoStep` on a Model
//!    Exchange instance, and the reverse: "this is a ... function, but the instance was
//!    instantiated for ..."),
//! 3. checks the life-cycle mask ("Illegal call sequence: fmi2X is not allowed in state Y"),
//! 4. runs the body inside `catch_unwind` (a panic is logged and becomes `fmi2Fatal`),
//! 5. merges the body's status with warnings the model logged (worst wins), and moves the
//!    instance to the Error state on `fmi2Error` and to Fatal on `fmi2Fatal`.
//!
//! Memory: instances use Rust's allocator; `allocateMemory`/`freeMemory` are never called
//! (the XML says `canNotUseMemoryManagementFunctions="true"`). `fmuResourceLocation` and
//! `visible` are ignored (the models need no resource files).
#![allow(non_upper_case_globals)] // the FMI constants keep the standard's names

use std::ffi::{c_char, c_int};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use super::state::{Fmi2Function, ModelState};
use super::types::*;
pub use crate::core::time_tolerance;
use crate::core::{c_str, c_strs, in_slice, out_ref, out_slice};
use crate::instance::{panic_text, Fail, Interface, Res};
use crate::logger::{Logger, Status};
use crate::model::{CoSimModel, ModelExchange};
use crate::variables::{validate_variables_once, VarType};

// The entry points both versions share but for their C types (see `crate::shared_api`).
crate::shared_api::version_api! {
    prefix: "fmi2",
    component: fmi2Component,
    status: fmi2Status,
    boolean: fmi2Boolean,
    true_: fmi2True,
    false_: fmi2False,
    real: fmi2Real,
    byte: fmi2Byte,
    fmu_state: fmi2FMUstate,
    state_word: "FMUstate",
    function: Fmi2Function,
    state: ModelState,
    fmu_state_functions: [
        GetFMUstate,
        SetFMUstate,
        FreeFMUstate,
        SerializedFMUstateSize,
        SerializeFMUstate,
        DeSerializeFMUstate
    ],
    state_names: ["nx", "x[]", "x_nominal[]"],
}

// ---------------------------------------------------------------------------------------------
// Functions without an instance
// ---------------------------------------------------------------------------------------------

/// `fmi2GetTypesPlatform`: `"default"`.
pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`: `"2.0"`.
pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate`.
///
/// Returns NULL (after logging the reason, if a logger was given) when `functions` is NULL,
/// the instance name is NULL or empty, `fmuType` is not `fmi2CoSimulation`, `fmuGUID` differs from
/// [`CoSimModel::INSTANTIATION_TOKEN`], the variable table is invalid, or `M::new` panics. A NULL
/// `functions->logger` is accepted: the instance then logs nothing. `visible` is ignored.
///
/// # Safety
/// String arguments must be NULL or NUL-terminated; `functions` must be NULL or point to an
/// `fmi2CallbackFunctions` (it is copied, it need not outlive the call).
pub unsafe fn instantiate<M: CoSimModel>(
    instance_name: fmi2String,
    fmu_type: c_int,
    fmu_guid: fmi2String,
    _fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() || !functions.is_aligned() {
        return ptr::null_mut();
    }
    // SAFETY: non-null, aligned; the struct is plain data and copied.
    let callbacks = unsafe { *functions };
    // SAFETY: NULL or NUL-terminated by contract.
    let name = unsafe { c_str(instance_name, "instanceName") };
    let shown_name = match &name {
        Ok(Some(n)) => n.to_string(),
        _ => String::new(),
    };
    let logger = Logger::fmi2(
        callbacks.logger,
        callbacks.componentEnvironment,
        &shown_name,
        logging_on != fmi2False,
    );
    // SAFETY: as for the name.
    let interface = match unsafe { check_instantiate::<M>(name, fmu_type, fmu_guid) } {
        Ok(i) => i,
        Err(m) => {
            logger.status(Status::Error, format_args!("fmi2Instantiate: {m}"));
            return ptr::null_mut();
        }
    };
    let model = match catch_unwind(M::new) {
        Ok(m) => m,
        Err(payload) => {
            logger.status(
                Status::Fatal,
                format_args!("fmi2Instantiate: panic: {}", panic_text(&*payload)),
            );
            return ptr::null_mut();
        }
    };
    let inst = Box::new(Inst::new(logger, model, interface, None));
    inst.register() as fmi2Component
}

/// The argument checks of `fmi2Instantiate`.
///
/// # Safety
/// As [`instantiate`].
unsafe fn check_instantiate<M: CoSimModel>(
    name: Result<Option<&str>, String>,
    fmu_type: c_int,
    fmu_guid: fmi2String,
) -> Result<Interface, String> {
    match name? {
        None | Some("") => return Err("missing instance name".into()),
        Some(_) => {}
    }
    let interface = match fmu_type {
        fmi2CoSimulation => Interface::CoSimulation,
        fmi2ModelExchange if M::INFO.model_exchange => Interface::ModelExchange,
        fmi2ModelExchange => {
            return Err(
                "fmuType is fmi2ModelExchange, but this FMU implements Co-Simulation only".into(),
            )
        }
        other => return Err(format!("invalid fmuType {other}")),
    };
    let expected = M::INSTANTIATION_TOKEN;
    // SAFETY: NULL or NUL-terminated by contract.
    match unsafe { c_str(fmu_guid, "fmuGUID")? } {
        None => return Err("fmuGUID is NULL".into()),
        Some(g) if g != expected.as_str() => {
            return Err(format!(
                "fmuGUID {g} does not match this binary's instantiation token {expected} \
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
    Ok(interface)
}

// ---------------------------------------------------------------------------------------------
// Life cycle
// ---------------------------------------------------------------------------------------------

/// `fmi2SetupExperiment`. Checks that the start time is finite and the stop time (if defined)
/// finite and not before it. The tolerance is passed on to the model.
///
/// # Safety
/// `c` may be anything.
pub unsafe fn setup_experiment<M: CoSimModel>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    let tolerance = (tolerance_defined != fmi2False).then_some(tolerance);
    let stop_time = (stop_time_defined != fmi2False).then_some(stop_time);
    unsafe {
        with_instance::<M>(c, Fmi2Function::SetupExperiment, move |inst| {
            inst.setup_experiment(tolerance, start_time, stop_time)
        })
    }
}

/// `fmi2EnterInitializationMode`.
///
/// # Safety
/// `c` may be anything.
pub unsafe fn enter_initialization_mode<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::EnterInitializationMode, move |inst| {
            inst.enter_initialization_mode()
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Get / set
// ---------------------------------------------------------------------------------------------

/// `fmi2GetReal`.
///
/// # Safety
/// `vr` and `value` must point to `nvr` elements (or be anything for `nvr == 0`).
pub unsafe fn get_real<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance_reading::<M>(c, Fmi2Function::GetReal, vr, nvr, move |inst| {
            let vrs = in_slice(vr, nvr, "vr[]")?;
            let out = out_slice(value, nvr, "value[]")?;
            inst.get_reals(vrs, out, None)
        })
    }
}

/// `fmi2GetInteger`.
///
/// # Safety
/// As [`get_real`].
pub unsafe fn get_integer<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe {
        with_instance_reading::<M>(c, Fmi2Function::GetInteger, vr, nvr, move |inst| {
            let vrs = in_slice(vr, nvr, "vr[]")?;
            let out = out_slice(value, nvr, "value[]")?;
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

/// `fmi2GetBoolean` (writes `fmi2True`/`fmi2False`).
///
/// # Safety
/// As [`get_real`].
pub unsafe fn get_boolean<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance_reading::<M>(c, Fmi2Function::GetBoolean, vr, nvr, move |inst| {
            let vrs = in_slice(vr, nvr, "vr[]")?;
            let out = out_slice(value, nvr, "value[]")?;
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

/// `fmi2GetString`. The returned pointers stay valid until the next `fmi2GetString` on this
/// instance (or `fmi2Reset`, `fmi2SetFMUstate`, `fmi2FreeInstance`).
///
/// # Safety
/// As [`get_real`].
pub unsafe fn get_string<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance_reading::<M>(c, Fmi2Function::GetString, vr, nvr, move |inst| {
            let vrs = in_slice(vr, nvr, "vr[]")?;
            let out = out_slice(value, nvr, "value[]")?;
            inst.get_strings(vrs, out)
        })
    }
}

/// `fmi2SetReal`.
///
/// # Safety
/// `vr` and `value` must point to `nvr` elements (or be anything for `nvr == 0`).
pub unsafe fn set_real<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::SetReal, move |inst| {
            let vrs = in_slice(vr, nvr, "vr[]")?;
            let vals = in_slice(value, nvr, "value[]")?;
            inst.set_reals(vrs, vals)
        })
    }
}

/// `fmi2SetInteger`.
///
/// # Safety
/// As [`set_real`].
pub unsafe fn set_integer<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::SetInteger, move |inst| {
            let vrs = in_slice(vr, nvr, "vr[]")?;
            let vals = in_slice(value, nvr, "value[]")?;
            inst.set_values(vrs, vals, VarType::Integer, |m: &mut M, _, r, x| {
                m.set_integer(r, x)
            })
        })
    }
}

/// `fmi2SetBoolean` (any non-zero value is true).
///
/// # Safety
/// As [`set_real`].
pub unsafe fn set_boolean<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::SetBoolean, move |inst| {
            let vrs = in_slice(vr, nvr, "vr[]")?;
            let vals = in_slice(value, nvr, "value[]")?;
            inst.set_values(vrs, vals, VarType::Boolean, |m: &mut M, _, r, b| {
                m.set_boolean(r, b != fmi2False)
            })
        })
    }
}

/// `fmi2SetString` (NULL strings and invalid UTF-8 are errors).
///
/// # Safety
/// As [`set_real`]; each string must be NULL or NUL-terminated.
pub unsafe fn set_string<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::SetString, move |inst| {
            let vrs = in_slice(vr, nvr, "vr[]")?;
            let texts = c_strs(value, nvr, "value[]")?;
            inst.set_values(vrs, &texts, VarType::String, |m: &mut M, _, r, s| {
                m.set_string(r, s)
            })
        })
    }
}

// ---------------------------------------------------------------------------------------------
// FMU state
// ---------------------------------------------------------------------------------------------

// ---------------------------------------------------------------------------------------------
// Derivatives
// ---------------------------------------------------------------------------------------------

/// `fmi2GetDirectionalDerivative`: all references must be Real variables of the table.
///
/// # Safety
/// Arrays must have the stated lengths.
pub unsafe fn get_directional_derivative<M: CoSimModel>(
    c: fmi2Component,
    unknown_refs: *const fmi2ValueReference,
    n_unknown: usize,
    known_refs: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::GetDirectionalDerivative, move |inst| {
            if !M::INFO.capabilities.provides_directional_derivative {
                return Err(
                    "this FMU provides no directional derivatives (providesDirectionalDerivative=\"false\")"
                        .into(),
                );
            }
            let unknowns = in_slice(unknown_refs, n_unknown, "vUnknown_ref[]")?;
            let knowns = in_slice(known_refs, n_known, "vKnown_ref[]")?;
            let seed = in_slice(dv_known, n_known, "dvKnown[]")?;
            let out = out_slice(dv_unknown, n_unknown, "dvUnknown[]")?;
            inst.directional_derivative(unknowns, knowns, seed, out)
        })
    }
}

/// `fmi2SetRealInputDerivatives`: not supported (`canInterpolateInputs="false"`).
///
/// # Safety
/// `c` may be anything; the arrays are not read.
pub unsafe fn set_real_input_derivatives<M: CoSimModel>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::SetRealInputDerivatives, |_| {
            Err("input derivatives are not supported (canInterpolateInputs=\"false\")".into())
        })
    }
}

/// `fmi2GetRealOutputDerivatives`: not supported (`maxOutputDerivativeOrder="0"`).
///
/// # Safety
/// `c` may be anything; the arrays are not touched.
pub unsafe fn get_real_output_derivatives<M: CoSimModel>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::GetRealOutputDerivatives, |_| {
            Err("output derivatives are not supported (maxOutputDerivativeOrder=\"0\")".into())
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Stepping
// ---------------------------------------------------------------------------------------------

/// `fmi2DoStep`. Checks: `step` finite and > 0; `current_time` finite and equal to the
/// instance's time within [`time_tolerance`]; not past a defined stop time; the step size
/// unchanged if the model cannot handle variable steps. A model Discard gives `fmi2Discard` and
/// the StepFailed state. `noSetFMUStatePriorToCurrentPoint` is accepted and ignored (saved states
/// are kept until freed).
///
/// # Safety
/// `c` may be anything.
pub unsafe fn do_step<M: CoSimModel>(
    c: fmi2Component,
    current_time: fmi2Real,
    step: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::DoStep, move |inst| {
            Ok(inst.do_step("fmi2DoStep", current_time, step, || {})?.0)
        })
    }
}

/// `fmi2CancelStep`: steps are synchronous, so this is never allowed (there is no StepInProgress).
///
/// # Safety
/// `c` may be anything.
pub unsafe fn cancel_step<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance::<M>(c, Fmi2Function::CancelStep, |_| Ok(Status::Ok)) }
}

fn check_kind(kind: c_int) -> Result<(), Fail> {
    if (fmi2DoStepStatus..=fmi2Terminated).contains(&kind) {
        Ok(())
    } else {
        Err(format!("invalid fmi2StatusKind {kind}").into())
    }
}

fn not_available<M: CoSimModel>(inst: &Inst<M>, f: Fmi2Function, kind: c_int) -> Res {
    let what = match kind {
        fmi2DoStepStatus => {
            "fmi2DoStepStatus (no asynchronous step: fmi2DoStep never returns fmi2Pending)"
        }
        fmi2PendingStatus => {
            "fmi2PendingStatus (no asynchronous step: fmi2DoStep never returns fmi2Pending)"
        }
        fmi2LastSuccessfulTime => "fmi2LastSuccessfulTime (use fmi2GetRealStatus)",
        _ => "fmi2Terminated (use fmi2GetBooleanStatus)",
    };
    inst.logger.status(
        Status::Discard,
        format_args!("{}: status {what} is not available", f.name()),
    );
    Ok(Status::Discard)
}

/// `fmi2GetStatus`: nothing to report (no asynchronous steps): `fmi2Discard`.
///
/// # Safety
/// `value` must be NULL or point to an `fmi2Status`.
pub unsafe fn get_status<M: CoSimModel>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Status,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::GetStatus, move |inst| {
            check_kind(kind)?;
            out_ref(value, "value")?;
            not_available(inst, Fmi2Function::GetStatus, kind)
        })
    }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` is the end of the last completed step (or where
/// a discarded step got to).
///
/// # Safety
/// `value` must be NULL or point to an `fmi2Real`.
pub unsafe fn get_real_status<M: CoSimModel>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::GetRealStatus, move |inst| {
            check_kind(kind)?;
            let out = out_ref(value, "value")?;
            if kind == fmi2LastSuccessfulTime {
                *out = inst.core.last_successful_time;
                Ok(Status::Ok)
            } else {
                not_available(inst, Fmi2Function::GetRealStatus, kind)
            }
        })
    }
}

/// `fmi2GetIntegerStatus`: FMI 2.0 defines no Integer status: `fmi2Discard`.
///
/// # Safety
/// `value` must be NULL or point to an `fmi2Integer`.
pub unsafe fn get_integer_status<M: CoSimModel>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::GetIntegerStatus, move |inst| {
            check_kind(kind)?;
            out_ref(value, "value")?;
            not_available(inst, Fmi2Function::GetIntegerStatus, kind)
        })
    }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` is true if the model asked to end the simulation in
/// a discarded step.
///
/// # Safety
/// `value` must be NULL or point to an `fmi2Boolean`.
pub unsafe fn get_boolean_status<M: CoSimModel>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::GetBooleanStatus, move |inst| {
            check_kind(kind)?;
            let out = out_ref(value, "value")?;
            if kind == fmi2Terminated {
                *out = if inst.core.terminate_requested {
                    fmi2True
                } else {
                    fmi2False
                };
                Ok(Status::Ok)
            } else {
                not_available(inst, Fmi2Function::GetBooleanStatus, kind)
            }
        })
    }
}

/// `fmi2GetStringStatus`: `fmi2PendingStatus` is never available: `fmi2Discard`.
///
/// # Safety
/// `value` must be NULL or point to an `fmi2String`.
pub unsafe fn get_string_status<M: CoSimModel>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::GetStringStatus, move |inst| {
            check_kind(kind)?;
            out_ref(value, "value")?;
            not_available(inst, Fmi2Function::GetStringStatus, kind)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Model Exchange
// ---------------------------------------------------------------------------------------------

/// Any Model Exchange function of a Co-Simulation-only model: logs "Model Exchange is not
/// supported" and returns `fmi2Error` (the instance moves to the Error state, as for any error).
/// Arguments are never touched.
///
/// # Safety
/// `c` may be anything.
pub unsafe fn model_exchange_unsupported<M: CoSimModel>(
    c: fmi2Component,
    f: Fmi2Function,
) -> fmi2Status {
    let f = if f.is_model_exchange_only() {
        f
    } else {
        Fmi2Function::EnterEventMode
    };
    unsafe {
        with_instance::<M>(c, f, |_| {
            Err("Model Exchange is not supported, this FMU implements Co-Simulation only".into())
        })
    }
}

/// `fmi2EnterEventMode` (Model Exchange).
///
/// # Safety
/// `c` may be anything.
pub unsafe fn enter_event_mode<M: ModelExchange>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::EnterEventMode, move |inst| {
            inst.enter_event_mode()
        })
    }
}

/// `fmi2NewDiscreteStates`: the model has no discrete states and no events, so every flag is
/// false and no next event time is defined.
///
/// # Safety
/// `event_info` must be NULL or point to an `fmi2EventInfo`.
pub unsafe fn new_discrete_states<M: ModelExchange>(
    c: fmi2Component,
    event_info: *mut fmi2EventInfo,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::NewDiscreteStates, move |inst| {
            let out = out_ref(event_info, "fmi2eventInfo")?;
            *out = fmi2EventInfo {
                terminateSimulation: c_bool(inst.core.terminate_requested),
                ..fmi2EventInfo::default()
            };
            Ok(Status::Ok)
        })
    }
}

/// `fmi2GetDerivatives`: the model's derivatives at the current time, states and inputs (a
/// model error, e.g. a state outside its domain, is `fmi2Error` with the reason logged; nothing is
/// written then).
///
/// # Safety
/// `derivatives` must point to `nx` writable values.
pub unsafe fn get_derivatives<M: ModelExchange>(
    c: fmi2Component,
    derivatives: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::GetDerivatives, move |inst| {
            inst.derivatives(derivatives, nx, "nx")
        })
    }
}

/// `fmi2GetEventIndicators`: there are none (`ni` must be 0).
///
/// # Safety
/// `c` may be anything; the array is not touched.
pub unsafe fn get_event_indicators<M: ModelExchange>(
    c: fmi2Component,
    _indicators: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::GetEventIndicators, |_| {
            if ni == 0 {
                Ok(Status::Ok)
            } else {
                Err(format!("ni = {ni}, but the FMU has no event indicators").into())
            }
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Panic guards used by the export macro
// ---------------------------------------------------------------------------------------------

/// Run `f`, turning a panic into `fmi2Fatal` (last line of defence; the functions above already
/// catch and log panics of model code).
#[inline(always)]
pub fn guard_status(f: impl FnOnce() -> fmi2Status) -> fmi2Status {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(fmi2Status::Fatal)
}

/// Run `f`, turning a panic into NULL.
#[inline(always)]
pub fn guard_ptr<T>(f: impl FnOnce() -> *mut T) -> *mut T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(ptr::null_mut())
}

/// Run `f`, turning a panic into NULL.
#[inline(always)]
pub fn guard_const_ptr<T>(f: impl FnOnce() -> *const T) -> *const T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(ptr::null())
}

/// Run `f`, swallowing a panic.
#[inline(always)]
pub fn guard_unit(f: impl FnOnce()) {
    let _ = catch_unwind(AssertUnwindSafe(f));
}

/// `(table position, value reference)` of every Real variable of `M`.
fn real_rows<M: CoSimModel>() -> Vec<(usize, u32)> {
    M::VARIABLES
        .iter()
        .enumerate()
        .filter(|(_, v)| v.var_type() == VarType::Real)
        .map(|(at, v)| (at, v.value_reference))
        .collect()
}

/// Check that the positional Real accessors agree with the by-reference ones for every Real
/// variable of a fresh model: [`CoSimModel::get_real_at`] at the variable's table position,
/// and at a wrong one (which must fall back to the reference), reads what `get_real` reads
/// (bit for bit, or the same error), and [`CoSimModel::set_real_at`] has the result and the
/// effect (every Real read back) of `set_real`, for each of `values`. For the model crates'
/// tests.
pub fn check_positional_access<M: CoSimModel>(values: &[f64]) -> Result<(), Vec<String>> {
    let reals = real_rows::<M>();
    let read_all = |m: &M| -> Vec<Result<u64, String>> {
        reals
            .iter()
            .map(|&(_, vr)| m.get_real(vr).map(f64::to_bits))
            .collect()
    };
    let n = M::VARIABLES.len();
    let fresh = M::new();
    let mut errors = Vec::new();
    for &(at, vr) in &reals {
        let by_reference = fresh.get_real(vr).map(f64::to_bits);
        for position in [at, (at + 1) % n] {
            let by_position = fresh.get_real_at(position, vr).map(f64::to_bits);
            if by_position != by_reference {
                errors.push(format!(
                    "get_real_at({position}, {vr}) = {by_position:?}, get_real({vr}) = {by_reference:?}"
                ));
            }
        }
        for &x in values {
            let (mut by_reference, mut by_position) = (M::new(), M::new());
            let expected = by_reference.set_real(vr, x);
            let got = by_position.set_real_at(at, vr, x);
            if got != expected || read_all(&by_position) != read_all(&by_reference) {
                errors.push(format!(
                    "set_real_at({at}, {vr}, {x}) = {got:?} differs from set_real = {expected:?} \
                     (or in its effect)"
                ));
            }
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

/// Check [`CoSimModel::direct_real`]'s contract for every Real row, on a new instance and on
/// one after `calculate_values`: a row kept in a non-empty bank holds there, bit for bit, what
/// [`CoSimModel::get_real_at`] reads; and for a settable row, storing each finite one of
/// `values` in [`CoSimModel::settable_bank`] and calling
/// [`CoSimModel::settable_bank_written`] succeeds where `set_real_at` does and has its effect
/// (every Real read back, also after `calculate_values`). Returns how many rows are kept in
/// banks. For the model crates' tests.
pub fn check_direct_access<M: CoSimModel>(values: &[f64]) -> Result<usize, Vec<String>> {
    let reals = real_rows::<M>();
    let log = Logger::silent();
    let read_all = |m: &M| -> Vec<Result<u64, String>> {
        let mut m = m.clone();
        let mut all: Vec<_> = reals
            .iter()
            .map(|&(_, vr)| m.get_real(vr).map(f64::to_bits))
            .collect();
        let computed = m.calculate_values(&log).map_err(|e| format!("{e:?}"));
        all.push(computed.map(|()| 0));
        all.extend(
            reals
                .iter()
                .map(|&(_, vr)| m.get_real(vr).map(f64::to_bits)),
        );
        all
    };
    let fresh = M::new();
    let mut computed = M::new();
    let mut errors = Vec::new();
    if let Err(e) = computed.calculate_values(&log) {
        errors.push(format!("calculate_values on a new instance: {e:?}"));
    }
    let mut direct = 0;
    for &(at, vr) in &reals {
        let Some(d) = M::direct_real(at) else {
            continue;
        };
        direct += 1;
        let index = usize::from(d.index);
        for (what, m) in [("new", &fresh), ("computed", &computed)] {
            let bank = m.real_banks().get(usize::from(d.bank)).copied();
            let Some(bank) = bank.filter(|b| !b.is_empty()) else {
                continue;
            };
            let expected = m.get_real_at(at, vr).map(f64::to_bits);
            let got = bank
                .get(index)
                .map(|x| x.to_bits())
                .ok_or("outside the bank".into());
            if got != expected {
                errors.push(format!(
                    "{what}: bank {} [{index}] = {got:?}, get_real_at({at}, {vr}) = {expected:?}",
                    d.bank
                ));
            }
            if d.bank != crate::model::DirectReal::SETTABLE {
                continue;
            }
            for &x in values.iter().filter(|x| x.is_finite()) {
                let (mut by_call, mut by_store) = (m.clone(), m.clone());
                let expected = by_call.set_real_at(at, vr, x);
                let stored = match by_store.settable_bank().get_mut(index) {
                    Some(slot) => {
                        *slot = x;
                        by_store.settable_bank_written();
                        Ok(())
                    }
                    None => Err("outside the bank".to_string()),
                };
                if expected != stored || read_all(&by_call) != read_all(&by_store) {
                    errors.push(format!(
                        "{what}: storing {x} for value reference {vr} = {stored:?}, \
                         set_real_at = {expected:?} (or in its effect)"
                    ));
                }
            }
        }
    }
    if errors.is_empty() {
        Ok(direct)
    } else {
        Err(errors)
    }
}

/// Compare the model's start values (`M::new()`, read through `get_*`) with the table's `start`
/// for every variable whose XML has a start value. For the model crates' tests.
pub fn check_start_values<M: CoSimModel>() -> Result<(), Vec<String>> {
    use crate::variables::VarKind;
    let m = M::new();
    let mut errors = Vec::new();
    for v in M::VARIABLES.iter().filter(|v| v.has_start()) {
        let vr = v.value_reference;
        let mismatch = match v.kind {
            VarKind::Real { start, .. } => match m.get_real(vr) {
                Ok(x) if x == start || (x.is_nan() && start.is_nan()) => None,
                Ok(x) => Some(format!("{x}")),
                Err(e) => Some(e),
            },
            VarKind::Integer { start, .. } => match m.get_integer(vr) {
                Ok(x) if x == start => None,
                Ok(x) => Some(format!("{x}")),
                Err(e) => Some(e),
            },
            VarKind::Boolean { start } => match m.get_boolean(vr) {
                Ok(x) if x == start => None,
                Ok(x) => Some(format!("{x}")),
                Err(e) => Some(e),
            },
            VarKind::String { start } => match m.get_string(vr) {
                Ok(x) if x == start => None,
                Ok(x) => Some(format!("{x:?}")),
                Err(e) => Some(e),
            },
        };
        if let Some(got) = mismatch {
            errors.push(format!(
                "\"{}\" (vr {vr}): table start {:?}, model gives {got}",
                v.name, v.kind
            ));
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}
