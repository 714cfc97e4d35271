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

use std::ffi::{c_char, c_int, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use super::state::{Fmi2Function, ModelState};
use super::types::*;
use crate::instance::{
    dispatch, new_handle, panic_text, Core, Fail, Instance, Interface, Lifecycle, Res,
};
use crate::logger::{Logger, Status};
use crate::model::{CoSimModel, ModelExchange, StepOutcome};
use crate::variables::{validate_variables, ValueReference, VarType};

type Inst<M> = Instance<M, ModelState>;

/// The single entry point for functions that take an instance (see
/// `crate::instance::dispatch`): an invalid handle gives `fmi2Error` without logging.
///
/// # Safety
/// `c` may be anything; it is only dereferenced if it is a live handle of model `M`.
unsafe fn with_instance<M: CoSimModel>(
    c: fmi2Component,
    f: Fmi2Function,
    body: impl FnOnce(&mut Inst<M>) -> Res,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { dispatch::<M, Fmi2Function>(c as usize, f, |_| None, body) }
        .map(Into::into)
        .unwrap_or(fmi2Status::Error)
}

/// [`with_instance`] for a getter: a refused call names the variables asked for.
///
/// # Safety
/// As [`with_instance`]; `vr` is only read as the body reads it.
unsafe fn with_instance_reading<M: CoSimModel>(
    c: fmi2Component,
    f: Fmi2Function,
    vr: *const ValueReference,
    nvr: usize,
    body: impl FnOnce(&mut Inst<M>) -> Res,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    let subject = |inst: &Inst<M>| unsafe { inst.describe_vrs(vr, nvr) };
    // SAFETY: forwarded contract.
    unsafe { dispatch::<M, Fmi2Function>(c as usize, f, subject, body) }
        .map(Into::into)
        .unwrap_or(fmi2Status::Error)
}

/// A checked input array: empty for `n == 0` (the pointer is then not looked at), an error for
/// NULL or misaligned pointers.
///
/// # Safety
/// For `n > 0` a non-NULL `ptr` must point to `n` readable `T`s that stay valid for `'a`.
pub(crate) unsafe fn in_slice<'a, T>(
    ptr: *const T,
    n: usize,
    what: &str,
) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(format!("argument {what} is NULL (n = {n})"));
    }
    if !ptr.is_aligned() || n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return Err(format!(
            "argument {what} is misaligned or n = {n} is too large"
        ));
    }
    // SAFETY: checked non-null and aligned; length and validity are the caller's contract.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// Mutable counterpart of [`in_slice`].
///
/// # Safety
/// As [`in_slice`], for writable memory not aliased by other arguments.
pub(crate) unsafe fn out_slice<'a, T>(
    ptr: *mut T,
    n: usize,
    what: &str,
) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(format!("argument {what} is NULL (n = {n})"));
    }
    if !ptr.is_aligned() || n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return Err(format!(
            "argument {what} is misaligned or n = {n} is too large"
        ));
    }
    // SAFETY: as in `in_slice`.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// A checked output pointer to one value.
///
/// # Safety
/// A non-NULL `ptr` must be valid for writes for `'a`.
pub(crate) unsafe fn out_ref<'a, T>(ptr: *mut T, what: &str) -> Result<&'a mut T, String> {
    if ptr.is_null() || !ptr.is_aligned() {
        return Err(format!("argument {what} is NULL or misaligned"));
    }
    // SAFETY: checked non-null and aligned; validity is the caller's contract.
    Ok(unsafe { &mut *ptr })
}

/// A C string argument as UTF-8 (`None` for NULL).
///
/// # Safety
/// A non-NULL `s` must point to a NUL-terminated string.
pub(crate) unsafe fn c_str<'a>(s: *const c_char, what: &str) -> Result<Option<&'a str>, String> {
    if s.is_null() {
        return Ok(None);
    }
    // SAFETY: non-null, NUL-terminated by contract.
    let cs = unsafe { CStr::from_ptr(s) };
    cs.to_str()
        .map(Some)
        .map_err(|_| format!("argument {what} is not valid UTF-8"))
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
    if let Err(errors) = validate_variables(M::VARIABLES) {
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

/// `fmi2FreeInstance`: accepted in every state; NULL, unknown or already freed handles are
/// ignored. Frees the FMU states still held by the instance too.
///
/// # Safety
/// `c` may be anything (it is only used as a registry key).
pub unsafe fn free_instance<M: CoSimModel>(c: fmi2Component) {
    let _ = catch_unwind(|| drop(Inst::<M>::unregister(c as usize)));
}

// ---------------------------------------------------------------------------------------------
// Life cycle
// ---------------------------------------------------------------------------------------------

/// `fmi2SetDebugLogging`. No categories = all; `logAll` = all; unknown names are a warning.
///
/// # Safety
/// `categories` must point to `n_categories` strings (NULL or NUL-terminated), or be NULL with
/// `n_categories == 0`.
pub unsafe fn set_debug_logging<M: CoSimModel>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::SetDebugLogging, |inst| {
            let list = in_slice(categories, n_categories, "categories[]")?;
            let mut names = Vec::with_capacity(list.len());
            for (i, &p) in list.iter().enumerate() {
                match c_str(p, "categories[]")? {
                    Some(s) => names.push(s),
                    None => return Err(format!("categories[{i}] is NULL").into()),
                }
            }
            let unknown = inst
                .logger
                .set_debug_logging(logging_on != fmi2False, &names);
            if unknown.is_empty() {
                Ok(Status::Ok)
            } else {
                inst.logger.warning(format_args!(
                    "fmi2SetDebugLogging: unknown log categories {unknown:?} ignored (known: {}, {})",
                    crate::logger::Category::ALL.map(|c| c.name()).join(", "),
                    crate::logger::Category::LOG_ALL
                ));
                Ok(Status::Warning)
            }
        })
    }
}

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
    unsafe {
        with_instance::<M>(c, Fmi2Function::SetupExperiment, |inst| {
            if !start_time.is_finite() {
                return Err(format!("startTime {start_time} is not finite").into());
            }
            let stop = (stop_time_defined != fmi2False).then_some(stop_time);
            if let Some(s) = stop {
                if !s.is_finite() || s < start_time {
                    return Err(format!(
                        "stopTime {s} is not finite or before startTime {start_time}"
                    )
                    .into());
                }
            }
            let tol = (tolerance_defined != fmi2False).then_some(tolerance);
            if let Some(t) = tol {
                if !(t.is_finite() && t > 0.0) {
                    return Err(format!("tolerance {t} must be finite and > 0").into());
                }
            }
            inst.core.experiment.start_time = start_time;
            inst.core.experiment.stop_time = stop;
            inst.core.experiment.tolerance = tol;
            inst.core.time = start_time;
            Ok(Status::Ok)
        })
    }
}

/// `fmi2EnterInitializationMode`.
///
/// # Safety
/// `c` may be anything.
pub unsafe fn enter_initialization_mode<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::EnterInitializationMode, |inst| {
            let exp = inst.core.experiment;
            inst.core.model.enter_initialization(&exp, &inst.logger)?;
            inst.core.time = exp.start_time;
            inst.core.state = ModelState::InitializationMode;
            inst.dirty = true;
            Ok(Status::Ok)
        })
    }
}

/// `fmi2ExitInitializationMode`.
///
/// # Safety
/// `c` may be anything.
pub unsafe fn exit_initialization_mode<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::ExitInitializationMode, |inst| {
            inst.core.model.exit_initialization(&inst.logger)?;
            inst.core.state = match inst.core.interface {
                Interface::CoSimulation => ModelState::StepComplete,
                Interface::ModelExchange => ModelState::EventMode,
            };
            inst.core.last_successful_time = inst.core.time;
            inst.dirty = true;
            Ok(Status::Ok)
        })
    }
}

/// `fmi2Terminate`.
///
/// # Safety
/// `c` may be anything.
pub unsafe fn terminate<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::Terminate, |inst| {
            inst.core.model.terminate(&inst.logger)?;
            inst.core.state = ModelState::Terminated;
            Ok(Status::Ok)
        })
    }
}

/// `fmi2Reset`: back to the state after `fmi2Instantiate` (debug-logging settings and saved FMU
/// states are kept).
///
/// # Safety
/// `c` may be anything.
pub unsafe fn reset<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::Reset, |inst| {
            inst.core.model.reset();
            let model = inst.core.model.clone();
            inst.core = Core::fresh(model, inst.core.interface);
            inst.strings.clear();
            inst.dirty = true;
            Ok(Status::Ok)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Get / set
// ---------------------------------------------------------------------------------------------

/// Shared body of the numeric getters.
pub(crate) fn get_values<M: CoSimModel, S: Lifecycle, T: Copy>(
    inst: &mut Instance<M, S>,
    vrs: &[ValueReference],
    out: &mut [T],
    ty: VarType,
    get: impl Fn(&M, ValueReference) -> Result<T, String>,
) -> Res {
    if vrs.is_empty() {
        return Ok(Status::Ok);
    }
    inst.refresh()?;
    for (slot, &vr) in out.iter_mut().zip(vrs) {
        let v = inst.variable(vr, ty)?;
        *slot = get(&inst.core.model, vr).map_err(|e| inst.read_error(vr, v, &e))?;
    }
    Ok(Status::Ok)
}

/// Shared body of the setters: table lookup, type and settability checks, then the model.
pub(crate) fn set_values<M: CoSimModel, S: Lifecycle, T: Copy>(
    inst: &mut Instance<M, S>,
    vrs: &[ValueReference],
    values: &[T],
    ty: VarType,
    set: impl Fn(&mut M, ValueReference, T) -> Result<(), String>,
) -> Res {
    let phase = inst.set_phase()?;
    for (&vr, &x) in vrs.iter().zip(values) {
        let v = inst.variable(vr, ty)?;
        v.settable_in(phase)
            .map_err(|e| format!("value reference {vr}: {e}"))?;
        set(&mut inst.core.model, vr, x)
            .map_err(|e| format!("value reference {vr} (\"{}\"): {e}", v.name))?;
        inst.dirty = true;
    }
    Ok(Status::Ok)
}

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
        with_instance_reading::<M>(c, Fmi2Function::GetReal, vr, nvr, |inst| {
            let vrs = in_slice(vr, nvr, "vr[]")?;
            let out = out_slice(value, nvr, "value[]")?;
            get_values(inst, vrs, out, VarType::Real, M::get_real)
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
        with_instance_reading::<M>(c, Fmi2Function::GetInteger, vr, nvr, |inst| {
            let vrs = in_slice(vr, nvr, "vr[]")?;
            let out = out_slice(value, nvr, "value[]")?;
            get_values(inst, vrs, out, VarType::Integer, M::get_integer)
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
        with_instance_reading::<M>(c, Fmi2Function::GetBoolean, vr, nvr, |inst| {
            let vrs = in_slice(vr, nvr, "vr[]")?;
            let out = out_slice(value, nvr, "value[]")?;
            get_values(inst, vrs, out, VarType::Boolean, |m, r| {
                m.get_boolean(r)
                    .map(|b| if b { fmi2True } else { fmi2False })
            })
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
        with_instance_reading::<M>(c, Fmi2Function::GetString, vr, nvr, |inst| {
            let vrs = in_slice(vr, nvr, "vr[]")?;
            let out = out_slice(value, nvr, "value[]")?;
            if vrs.is_empty() {
                return Ok(Status::Ok);
            }
            inst.refresh()?;
            let mut strings = Vec::with_capacity(vrs.len());
            for &r in vrs {
                let v = inst.variable(r, VarType::String)?;
                let s = inst
                    .core
                    .model
                    .get_string(r)
                    .map_err(|e| inst.read_error(r, v, &e))?;
                strings.push(CString::new(s).map_err(|_| {
                    format!("value reference {r} (\"{}\"): string contains NUL", v.name)
                })?);
            }
            for (slot, s) in out.iter_mut().zip(&strings) {
                *slot = s.as_ptr();
            }
            // Moving the CStrings does not move their heap buffers, so the pointers stay valid.
            inst.strings = strings;
            Ok(Status::Ok)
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
        with_instance::<M>(c, Fmi2Function::SetReal, |inst| {
            let vrs = in_slice(vr, nvr, "vr[]")?;
            let vals = in_slice(value, nvr, "value[]")?;
            set_values(inst, vrs, vals, VarType::Real, M::set_real)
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
        with_instance::<M>(c, Fmi2Function::SetInteger, |inst| {
            let vrs = in_slice(vr, nvr, "vr[]")?;
            let vals = in_slice(value, nvr, "value[]")?;
            set_values(inst, vrs, vals, VarType::Integer, M::set_integer)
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
        with_instance::<M>(c, Fmi2Function::SetBoolean, |inst| {
            let vrs = in_slice(vr, nvr, "vr[]")?;
            let vals = in_slice(value, nvr, "value[]")?;
            set_values(inst, vrs, vals, VarType::Boolean, |m, r, b| {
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
        with_instance::<M>(c, Fmi2Function::SetString, |inst| {
            let vrs = in_slice(vr, nvr, "vr[]")?;
            let vals = in_slice(value, nvr, "value[]")?;
            let mut texts = Vec::with_capacity(nvr);
            for (i, &p) in vals.iter().enumerate() {
                match c_str(p, "value[]")? {
                    Some(s) => texts.push(s),
                    None => return Err(format!("value[{i}] is NULL").into()),
                }
            }
            set_values(inst, vrs, &texts, VarType::String, |m, r, s| {
                m.set_string(r, s)
            })
        })
    }
}

// ---------------------------------------------------------------------------------------------
// FMU state
// ---------------------------------------------------------------------------------------------

pub(crate) fn require_fmu_state<M: CoSimModel>() -> Result<(), Fail> {
    if M::INFO.capabilities.can_get_and_set_fmu_state {
        Ok(())
    } else {
        Err("this FMU cannot get and set its state (canGetAndSetFMUstate=\"false\")".into())
    }
}

pub(crate) fn require_serialize<M: CoSimModel>() -> Result<(), Fail> {
    if M::INFO.capabilities.can_serialize_fmu_state {
        Ok(())
    } else {
        Err("this FMU cannot serialize its state (canSerializeFMUstate=\"false\")".into())
    }
}

/// Store `core` under the handle in `*slot`: a new handle if `*slot` is NULL, else the existing
/// one (which must belong to this instance).
pub(crate) fn store_state<M: CoSimModel, S: Lifecycle>(
    inst: &mut Instance<M, S>,
    slot: &mut *mut std::ffi::c_void,
    core: Core<M, S>,
) -> Res {
    if slot.is_null() {
        let h = new_handle();
        inst.fmu_states.insert(h, core);
        *slot = h as fmi2FMUstate;
    } else {
        let h = *slot as usize;
        match inst.fmu_states.get_mut(&h) {
            Some(s) => *s = core,
            None => {
                return Err("*FMUstate is neither NULL nor an FMU state of this instance".into())
            }
        }
    }
    Ok(Status::Ok)
}

pub(crate) fn saved_state<M: CoSimModel, S: Lifecycle>(
    inst: &Instance<M, S>,
    s: *mut std::ffi::c_void,
) -> Result<&Core<M, S>, Fail> {
    inst.fmu_states.get(&(s as usize)).ok_or_else(|| {
        "FMUstate is not an FMU state of this instance (NULL, freed or foreign)".into()
    })
}

/// `fmi2GetFMUstate`: saves a copy of the instance (model, time, life-cycle state).
///
/// # Safety
/// `state` must be NULL or point to an `fmi2FMUstate`.
pub unsafe fn get_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::GetFMUstate, |inst| {
            require_fmu_state::<M>()?;
            let slot = out_ref(state, "FMUstate")?;
            let core = inst.core.clone();
            store_state(inst, slot, core)
        })
    }
}

/// `fmi2SetFMUstate`: restores a saved state (including its life-cycle state).
///
/// # Safety
/// `c` and `state` may be anything (`state` is only a key).
pub unsafe fn set_fmu_state<M: CoSimModel>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::SetFMUstate, |inst| {
            require_fmu_state::<M>()?;
            let core = saved_state(inst, state)?.clone();
            inst.core = core;
            inst.strings.clear();
            inst.dirty = true;
            Ok(Status::Ok)
        })
    }
}

/// `fmi2FreeFMUstate`: frees `*state` and sets it to NULL (`*state == NULL` is a no-op).
///
/// # Safety
/// `state` must be NULL or point to an `fmi2FMUstate`.
pub unsafe fn free_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::FreeFMUstate, |inst| {
            require_fmu_state::<M>()?;
            let slot = out_ref(state, "FMUstate")?;
            if slot.is_null() {
                return Ok(Status::Ok);
            }
            if inst.fmu_states.remove(&(*slot as usize)).is_none() {
                return Err("*FMUstate is not an FMU state of this instance".into());
            }
            *slot = ptr::null_mut();
            Ok(Status::Ok)
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `size` must be NULL or point to a `size_t`.
pub unsafe fn serialized_fmu_state_size<M: CoSimModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::SerializedFMUstateSize, |inst| {
            require_serialize::<M>()?;
            let out = out_ref(size, "size")?;
            *out = saved_state(inst, state)?.serialize()?.len();
            Ok(Status::Ok)
        })
    }
}

/// `fmi2SerializeFMUstate`: `size` must be at least what `fmi2SerializedFMUstateSize` reported.
///
/// # Safety
/// `bytes` must point to `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::SerializeFMUstate, |inst| {
            require_serialize::<M>()?;
            let data = saved_state(inst, state)?.serialize()?;
            if size < data.len() {
                return Err(format!(
                    "size {size} is smaller than the serialized state ({} bytes)",
                    data.len()
                )
                .into());
            }
            let out = out_slice(bytes.cast::<u8>(), data.len(), "serializedState[]")?;
            out.copy_from_slice(&data);
            Ok(Status::Ok)
        })
    }
}

/// `fmi2DeSerializeFMUstate`: creates (`*state == NULL`) or overwrites an FMU state of this
/// instance from bytes written by `fmi2SerializeFMUstate` of the same FMU (token checked).
///
/// # Safety
/// `bytes` must point to `size` readable bytes; `state` to an `fmi2FMUstate`.
pub unsafe fn deserialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::DeSerializeFMUstate, |inst| {
            require_serialize::<M>()?;
            let data = in_slice(bytes.cast::<u8>(), size, "serializedState[]")?;
            let slot = out_ref(state, "FMUstate")?;
            let core = Core::<M, ModelState>::deserialize(data, inst.core.interface)?;
            store_state(inst, slot, core)
        })
    }
}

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
        with_instance::<M>(c, Fmi2Function::GetDirectionalDerivative, |inst| {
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
            for &r in unknowns.iter().chain(knowns) {
                inst.variable(r, VarType::Real)?;
            }
            if unknowns.is_empty() {
                return Ok(Status::Ok);
            }
            inst.refresh()?;
            inst.core
                .model
                .directional_derivative(unknowns, knowns, seed, out)?;
            Ok(Status::Ok)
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

/// Tolerance for comparing the master's communication point with the instance's clock:
/// `min(1e-9 * max(1, |t|), h / 2)`. It absorbs the round-off of `t += h` versus `t0 + n*h`
/// (about 1e-12 relative after 20 000 steps) but never a whole skipped or repeated step.
pub fn time_tolerance(t: f64, h: f64) -> f64 {
    (1e-9 * t.abs().max(1.0)).min(0.5 * h)
}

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
        with_instance::<M>(c, Fmi2Function::DoStep, |inst| {
            if !(step.is_finite() && step > 0.0) {
                return Err(format!("communicationStepSize {step} must be finite and > 0").into());
            }
            if !current_time.is_finite() {
                return Err(
                    format!("currentCommunicationPoint {current_time} is not finite").into(),
                );
            }
            let now = inst.core.time;
            let tol = time_tolerance(now, step);
            if (current_time - now).abs() > tol {
                return Err(format!(
                    "currentCommunicationPoint {current_time} does not match the FMU's time {now} \
                     (difference {:e}, tolerance {tol:e})",
                    current_time - now
                )
                .into());
            }
            if let Some(stop) = inst.core.experiment.stop_time {
                if current_time + step > stop + time_tolerance(stop, step) {
                    return Err(format!(
                        "a step of {step} from {current_time} passes the stop time {stop}"
                    )
                    .into());
                }
            }
            match inst.core.first_step {
                None => inst.core.first_step = Some(step),
                Some(h0)
                    if !M::INFO
                        .capabilities
                        .can_handle_variable_communication_step_size
                        && (step - h0).abs() > 1e-12 * h0 =>
                {
                    return Err(format!(
                        "communicationStepSize {step} differs from the first one ({h0}), and this \
                         FMU cannot handle variable communication step sizes"
                    )
                    .into());
                }
                Some(_) => {}
            }
            inst.dirty = true;
            match inst.core.model.do_step(current_time, step, &inst.logger)? {
                StepOutcome::Complete => {
                    inst.core.time = current_time + step;
                    inst.core.last_successful_time = inst.core.time;
                    Ok(Status::Ok)
                }
                StepOutcome::Discard {
                    message,
                    reached_time,
                    terminate,
                } => {
                    inst.core.state = ModelState::StepFailed;
                    inst.core.last_successful_time = reached_time;
                    inst.core.terminate_requested = terminate;
                    inst.logger.status(
                        Status::Discard,
                        format_args!(
                            "fmi2DoStep: step from {current_time} to {} discarded: {message}",
                            current_time + step
                        ),
                    );
                    Ok(Status::Discard)
                }
            }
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
        with_instance::<M>(c, Fmi2Function::GetStatus, |inst| {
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
        with_instance::<M>(c, Fmi2Function::GetRealStatus, |inst| {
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
        with_instance::<M>(c, Fmi2Function::GetIntegerStatus, |inst| {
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
        with_instance::<M>(c, Fmi2Function::GetBooleanStatus, |inst| {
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
        with_instance::<M>(c, Fmi2Function::GetStringStatus, |inst| {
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
        with_instance::<M>(c, Fmi2Function::EnterEventMode, |inst| {
            inst.core.state = ModelState::EventMode;
            Ok(Status::Ok)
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
        with_instance::<M>(c, Fmi2Function::NewDiscreteStates, |inst| {
            let out = out_ref(event_info, "fmi2eventInfo")?;
            *out = fmi2EventInfo {
                terminateSimulation: if inst.core.terminate_requested {
                    fmi2True
                } else {
                    fmi2False
                },
                ..fmi2EventInfo::default()
            };
            Ok(Status::Ok)
        })
    }
}

/// `fmi2EnterContinuousTimeMode`.
///
/// # Safety
/// `c` may be anything.
pub unsafe fn enter_continuous_time_mode<M: ModelExchange>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::EnterContinuousTimeMode, |inst| {
            inst.core.state = ModelState::ContinuousTimeMode;
            Ok(Status::Ok)
        })
    }
}

/// `fmi2CompletedIntegratorStep`: never asks for an event or termination.
///
/// # Safety
/// The out pointers must be NULL or valid.
pub unsafe fn completed_integrator_step<M: ModelExchange>(
    c: fmi2Component,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::CompletedIntegratorStep, |_| {
            *out_ref(enter_event_mode, "enterEventMode")? = fmi2False;
            *out_ref(terminate_simulation, "terminateSimulation")? = fmi2False;
            Ok(Status::Ok)
        })
    }
}

/// `fmi2SetTime`: must be finite.
///
/// # Safety
/// `c` may be anything.
pub unsafe fn set_time<M: ModelExchange>(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::SetTime, |inst| {
            if !time.is_finite() {
                return Err(format!("time {time} is not finite").into());
            }
            inst.core.time = time;
            inst.core.model.set_time(time);
            inst.dirty = true;
            Ok(Status::Ok)
        })
    }
}

/// `fmi2SetContinuousStates`: `nx` must be the number of states.
///
/// # Safety
/// `x` must point to `nx` values.
pub unsafe fn set_continuous_states<M: ModelExchange>(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::SetContinuousStates, |inst| {
            inst.check_n_states(nx, "nx")?;
            let x = in_slice(x, nx, "x[]")?;
            inst.core.model.set_continuous_states(x)?;
            inst.dirty = true;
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
        with_instance::<M>(c, Fmi2Function::GetDerivatives, |inst| {
            inst.check_n_states(nx, "nx")?;
            let out = out_slice(derivatives, nx, "derivatives[]")?;
            inst.refresh()?;
            let mut dx = vec![0.0; nx];
            inst.core.model.derivatives(&mut dx)?;
            out.copy_from_slice(&dx);
            Ok(Status::Ok)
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

/// `fmi2GetContinuousStates`.
///
/// # Safety
/// `x` must point to `nx` writable values.
pub unsafe fn get_continuous_states<M: ModelExchange>(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::GetContinuousStates, |inst| {
            inst.check_n_states(nx, "nx")?;
            let out = out_slice(x, nx, "x[]")?;
            inst.core.model.continuous_states(out)?;
            Ok(Status::Ok)
        })
    }
}

/// `fmi2GetNominalsOfContinuousStates`.
///
/// # Safety
/// `x_nominal` must point to `nx` writable values.
pub unsafe fn get_nominals_of_continuous_states<M: ModelExchange>(
    c: fmi2Component,
    x_nominal: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Fmi2Function::GetNominalsOfContinuousStates, |inst| {
            inst.check_n_states(nx, "nx")?;
            let out = out_slice(x_nominal, nx, "x_nominal[]")?;
            inst.core.model.nominals(out);
            Ok(Status::Ok)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Panic guards used by the export macro
// ---------------------------------------------------------------------------------------------

/// Run `f`, turning a panic into `fmi2Fatal` (last line of defence; the functions above already
/// catch and log panics of model code).
pub fn guard_status(f: impl FnOnce() -> fmi2Status) -> fmi2Status {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(fmi2Status::Fatal)
}

/// Run `f`, turning a panic into NULL.
pub fn guard_ptr<T>(f: impl FnOnce() -> *mut T) -> *mut T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(ptr::null_mut())
}

/// Run `f`, turning a panic into NULL.
pub fn guard_const_ptr<T>(f: impl FnOnce() -> *const T) -> *const T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(ptr::null())
}

/// Run `f`, swallowing a panic.
pub fn guard_unit(f: impl FnOnce()) {
    let _ = catch_unwind(AssertUnwindSafe(f));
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
