//! The version-neutral FMI core: every body that FMI 2.0 and FMI 3.0 share, as methods on
//! [`Instance`]. `fmi2::api` and `fmi3::api` only unpack C arguments (pointers → checked
//! slices, C booleans → `bool`, strings → `&str`), call one of these inside the dispatch
//! ([`crate::instance::dispatch`]) and write C out-arguments.
//!
//! Version differences are data on [`Lifecycle`] (which state follows initialization, a
//! discarded step, ...) and the function name passed in for messages.

use std::ffi::{c_char, CStr, CString};
use std::ptr;

use crate::instance::{new_handle, Core, Fail, Instance, Interface, Lifecycle, Res};
use crate::logger::Status;
use crate::model::{CoSimModel, DirectReal, ModelExchange, StepOutcome};
use crate::requests::copy_values;
use crate::variables::{validate_variables_once, SetPhase, ValueReference, VarType};

/// An FMU state handle (`fmi2FMUstate`, `fmi3FMUState`): a key into the instance's saved states.
type State = *mut std::ffi::c_void;

// ---------------------------------------------------------------------------------------------
// Argument checks
// ---------------------------------------------------------------------------------------------

/// A checked input array: empty for `n == 0` (the pointer is then not looked at), an error for
/// NULL or misaligned pointers.
///
/// # Safety
/// For `n > 0` a non-NULL `ptr` must point to `n` readable `T`s that stay valid for `'a`.
#[inline]
pub(crate) unsafe fn in_slice<'a, T>(
    ptr: *const T,
    n: usize,
    what: &str,
) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(null_array(what, n));
    }
    if !ptr.is_aligned() || n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return Err(unusable_array(what, n));
    }
    // SAFETY: checked non-null and aligned; length and validity are the caller's contract.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

// The messages of refused arrays, out of line: the checks that pass stay a few compares.
#[cold]
#[inline(never)]
fn null_array(what: &str, n: usize) -> String {
    format!("argument {what} is NULL (n = {n})")
}

#[cold]
#[inline(never)]
fn unusable_array(what: &str, n: usize) -> String {
    format!("argument {what} is misaligned or n = {n} is too large")
}

/// Mutable counterpart of [`in_slice`].
///
/// # Safety
/// As [`in_slice`], for writable memory not aliased by other arguments.
#[inline]
pub(crate) unsafe fn out_slice<'a, T>(
    ptr: *mut T,
    n: usize,
    what: &str,
) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(null_array(what, n));
    }
    if !ptr.is_aligned() || n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return Err(unusable_array(what, n));
    }
    // SAFETY: as in `in_slice`.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// A checked output pointer to one value.
///
/// # Safety
/// A non-NULL `ptr` must be valid for writes for `'a`.
#[inline]
pub(crate) unsafe fn out_ref<'a, T>(ptr: *mut T, what: &str) -> Result<&'a mut T, String> {
    if ptr.is_null() || !ptr.is_aligned() {
        return Err(format!("argument {what} is NULL or misaligned"));
    }
    // SAFETY: checked non-null and aligned; validity is the caller's contract.
    Ok(unsafe { &mut *ptr })
}

/// Write `value` through `ptr` if it is not NULL (optional out-arguments).
///
/// # Safety
/// A non-NULL `ptr` must be valid for writes.
pub(crate) unsafe fn write_opt<T>(ptr: *mut T, value: T) {
    if !ptr.is_null() && ptr.is_aligned() {
        // SAFETY: non-null, aligned, valid by contract.
        unsafe { ptr.write(value) }
    }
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

/// An array of C strings, none of them NULL (`what` names the argument, e.g. `value[]`).
///
/// # Safety
/// As [`in_slice`]; each string NULL or NUL-terminated.
pub(crate) unsafe fn c_strs<'a>(
    ptr: *const *const c_char,
    n: usize,
    what: &str,
) -> Result<Vec<&'a str>, String> {
    // SAFETY: `ptr` holds `n` string pointers (this function's contract); `in_slice` refuses
    // it NULL or misaligned.
    let list = unsafe { in_slice(ptr, n, what)? };
    let mut texts = Vec::with_capacity(list.len());
    for (i, &p) in list.iter().enumerate() {
        // SAFETY: each string is NULL or NUL-terminated (contract); NULL is refused below.
        match unsafe { c_str(p, what)? } {
            Some(s) => texts.push(s),
            None => return Err(format!("{}[{i}] is NULL", what.trim_end_matches("[]"))),
        }
    }
    Ok(texts)
}

/// Tolerance for comparing the master's communication point with the instance's clock:
/// `min(1e-9 * max(1, |t|), h / 2)`. It absorbs the round-off of `t += h` versus `t0 + n*h`
/// (about 1e-12 relative after 20 000 steps) but never a whole skipped or repeated step.
#[inline]
pub fn time_tolerance(t: f64, h: f64) -> f64 {
    (1e-9 * t.abs().max(1.0)).min(0.5 * h)
}

/// [`time_tolerance`] with plain comparisons, for a step size that is a number (`DoStep` has
/// checked it): `f64::max` and `min` also order NaNs, a blend on every step. The same value
/// for every `t`, NaN included (`NaN.max(1.0)` is 1, and so is the comparison's choice).
#[inline(always)]
fn step_time_tolerance(t: f64, h: f64) -> f64 {
    let scale = if t.abs() > 1.0 { t.abs() } else { 1.0 };
    let tolerance = 1e-9 * scale;
    if tolerance < 0.5 * h {
        tolerance
    } else {
        0.5 * h
    }
}

/// What a finished `DoStep` tells the master beside its status.
pub(crate) struct StepReport {
    /// The model asked to end the simulation.
    pub terminate: bool,
    /// Where the model got to.
    pub last_successful_time: f64,
}

/// `canGetAndSetFMUstate`, or the error.
pub(crate) fn require_fmu_state<M: CoSimModel>() -> Result<(), Fail> {
    if M::INFO.capabilities.can_get_and_set_fmu_state {
        Ok(())
    } else {
        Err("this FMU cannot get and set its state (canGetAndSetFMUstate=\"false\")".into())
    }
}

/// `canSerializeFMUstate`, or the error.
pub(crate) fn require_serialize<M: CoSimModel>() -> Result<(), Fail> {
    if M::INFO.capabilities.can_serialize_fmu_state {
        Ok(())
    } else {
        Err("this FMU cannot serialize its state (canSerializeFMUstate=\"false\")".into())
    }
}

/// The argument checks every instantiate function makes, in this order: the instance name
/// (`name`, as [`c_str`] read it), the version's own check of the requested interface
/// (`interface`), the instantiation token (the argument `token_name`, compared with what the
/// messages call `binary_token`), the model's variable table, and a second instance of a model
/// that can be instantiated only once per process (of FMI version `S`).
///
/// # Safety
/// `token` must be NULL or NUL-terminated.
pub(crate) unsafe fn check_instantiate<M: CoSimModel, S: Lifecycle, I>(
    name: Result<Option<&str>, String>,
    interface: impl FnOnce() -> Result<I, String>,
    token: *const c_char,
    token_name: &str,
    binary_token: &str,
) -> Result<I, String> {
    match name? {
        None | Some("") => return Err("missing instance name".into()),
        Some(_) => {}
    }
    let interface = interface()?;
    let expected = M::INSTANTIATION_TOKEN;
    // SAFETY: NULL or NUL-terminated by contract.
    match unsafe { c_str(token, token_name)? } {
        None => return Err(format!("{token_name} is NULL")),
        Some(g) if g != expected.as_str() => {
            return Err(format!(
                "{token_name} {g} does not match this binary's {binary_token} {expected} \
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
        && Instance::<M, S>::live_count() > 0
    {
        return Err("this FMU can be instantiated only once per process".into());
    }
    Ok(interface)
}

/// How a getter reads one value of the model (a closure, or [`RealValues`]).
pub(crate) trait Getter<M, T> {
    /// The value of the variable at table position `at` (value reference `vr`).
    fn get(&self, m: &M, at: usize, vr: ValueReference) -> Result<T, String>;
}

impl<M, T, F: Fn(&M, usize, ValueReference) -> Result<T, String>> Getter<M, T> for F {
    #[inline(always)]
    fn get(&self, m: &M, at: usize, vr: ValueReference) -> Result<T, String> {
        self(m, at, vr)
    }
}

/// How a setter stores one value in the model (a closure, or [`RealValues`]).
pub(crate) trait Setter<M, T> {
    /// Set the variable at table position `at` (value reference `vr`) to `x`.
    fn set(&self, m: &mut M, at: usize, vr: ValueReference, x: T) -> Result<(), String>;
}

impl<M, T, F: Fn(&mut M, usize, ValueReference, T) -> Result<(), String>> Setter<M, T> for F {
    #[inline(always)]
    fn set(&self, m: &mut M, at: usize, vr: ValueReference, x: T) -> Result<(), String> {
        self(m, at, vr, x)
    }
}

/// The Real values, through [`CoSimModel::get_real_at`] / [`CoSimModel::set_real_at`] called
/// from always-inlined methods: the get/set loops of a step then hold the model's own access
/// (a closure would stay a call of its own there).
pub(crate) struct RealValues;

impl<M: CoSimModel> Getter<M, f64> for RealValues {
    #[inline(always)]
    fn get(&self, m: &M, at: usize, vr: ValueReference) -> Result<f64, String> {
        m.get_real_at(at, vr)
    }
}

impl<M: CoSimModel> Setter<M, f64> for RealValues {
    #[inline(always)]
    fn set(&self, m: &mut M, at: usize, vr: ValueReference, x: f64) -> Result<(), String> {
        m.set_real_at(at, vr, x)
    }
}

impl<M: CoSimModel, S: Lifecycle> Instance<M, S> {
    // -----------------------------------------------------------------------------------------
    // Life cycle
    // -----------------------------------------------------------------------------------------

    /// `SetDebugLogging`: no categories = all; `logAll` = all; unknown names are a warning.
    pub(crate) fn set_debug_logging(&mut self, function: &str, on: bool, names: &[&str]) -> Res {
        let unknown = self.logger.set_debug_logging(on, names);
        if unknown.is_empty() {
            Ok(Status::Ok)
        } else {
            self.logger.warning(format_args!(
                "{function}: unknown log categories {unknown:?} ignored (known: {}, {})",
                crate::logger::Category::ALL.map(|c| c.name()).join(", "),
                crate::logger::Category::LOG_ALL
            ));
            Ok(Status::Warning)
        }
    }

    /// The experiment (`fmi2SetupExperiment`, the arguments of `fmi3EnterInitializationMode`):
    /// the start time finite, the stop time (if defined) finite and not before it, the
    /// tolerance finite and positive.
    pub(crate) fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Res {
        if !start_time.is_finite() {
            return Err(format!("startTime {start_time} is not finite").into());
        }
        if let Some(s) = stop_time {
            if !s.is_finite() || s < start_time {
                return Err(
                    format!("stopTime {s} is not finite or before startTime {start_time}").into(),
                );
            }
        }
        if let Some(t) = tolerance {
            if !(t.is_finite() && t > 0.0) {
                return Err(format!("tolerance {t} must be finite and > 0").into());
            }
        }
        self.core.experiment.start_time = start_time;
        self.core.experiment.stop_time = stop_time;
        self.core.experiment.tolerance = tolerance;
        self.core.time = start_time;
        Ok(Status::Ok)
    }

    /// `EnterInitializationMode` with the experiment set up.
    pub(crate) fn enter_initialization_mode(&mut self) -> Res {
        let exp = self.core.experiment;
        self.core.model.enter_initialization(&exp, &self.logger)?;
        self.core.time = exp.start_time;
        self.core.state = S::INITIALIZATION_MODE;
        self.dirty = true;
        Ok(Status::Ok)
    }

    /// `ExitInitializationMode`: Model Exchange goes to Event Mode, Co-Simulation to the
    /// version's stepping state.
    pub(crate) fn exit_initialization_mode(&mut self) -> Res {
        if self.core.interface == Interface::ModelExchange {
            self.core.model.check_model_exchange()?;
        }
        self.core.model.exit_initialization(&self.logger)?;
        self.core.state = match self.core.interface {
            Interface::CoSimulation => S::STEPPING,
            Interface::ModelExchange => S::EVENT_MODE,
        };
        self.core.last_successful_time = self.core.time;
        self.dirty = true;
        Ok(Status::Ok)
    }

    /// `Terminate`.
    pub(crate) fn terminate(&mut self) -> Res {
        self.core.model.terminate(&self.logger)?;
        self.core.state = S::TERMINATED;
        Ok(Status::Ok)
    }

    /// `Reset`: back to the state after instantiation (debug-logging settings and saved FMU
    /// states are kept).
    pub(crate) fn reset(&mut self) -> Res {
        self.core.model.reset();
        self.core.refresh();
        self.strings.clear();
        self.dirty = true;
        Ok(Status::Ok)
    }

    // -----------------------------------------------------------------------------------------
    // Values
    // -----------------------------------------------------------------------------------------

    /// The numeric getters: table lookup and type check, then the model. `time` converts the
    /// instance's clock for the implicit independent variable of FMI 3 tables (Float64 only).
    ///
    /// Each value reference is looked up once ([`Instance::fitting`]: its table position, if
    /// it is a variable of type `ty`), and the model reads it at that position; at the first
    /// one that does not fit, the rest of the request goes value by value through the checks
    /// that build the messages ([`Instance::get_values_checked`]). So a call reports the
    /// first failure in `vrs` order (a read error of an earlier value, else the check of the
    /// failing one), with the same message, as a value-by-value loop; only the values that
    /// pass cost no message work.
    pub(crate) fn get_values<T: Copy>(
        &mut self,
        vrs: &[ValueReference],
        out: &mut [T],
        ty: VarType,
        get: impl Getter<M, T>,
        time: Option<fn(f64) -> T>,
    ) -> Res {
        if vrs.is_empty() {
            return Ok(Status::Ok);
        }
        self.refresh()?;
        match self.read_fitting(vrs, out, Self::need(ty, None), &get) {
            Ok(()) => Ok(Status::Ok),
            Err((i, None)) => self.get_values_checked(&vrs[i..], &mut out[i..], ty, get, time),
            Err((i, Some(e))) => {
                let vr = vrs[i];
                Err(self.read_error(vr, self.variable(vr, ty)?, &e).into())
            }
        }
    }

    /// The loop of [`Instance::get_values`], a function of its own so that the model's read
    /// is inlined into it: every value read until one does not fit (`Err((i, None))`) or the
    /// model refuses one (`Err((i, Some(why)))`).
    #[inline(never)]
    fn read_fitting<T: Copy>(
        &self,
        vrs: &[ValueReference],
        out: &mut [T],
        need: u8,
        get: &impl Getter<M, T>,
    ) -> Result<(), (usize, Option<String>)> {
        for (i, (slot, &vr)) in out.iter_mut().zip(vrs).enumerate() {
            let Some(at) = self.fitting(vr, need) else {
                return Err((i, None));
            };
            *slot = get
                .get(&self.core.model, at, vr)
                .map_err(|e| (i, Some(e)))?;
        }
        Ok(())
    }

    /// The rest of a get from a value reference that failed the quick check on: each value
    /// checked with its message, then read.
    #[cold]
    #[inline(never)]
    fn get_values_checked<T: Copy>(
        &mut self,
        vrs: &[ValueReference],
        out: &mut [T],
        ty: VarType,
        get: impl Getter<M, T>,
        time: Option<fn(f64) -> T>,
    ) -> Res {
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            if let Some(time) = time.filter(|_| Some(vr) == self.implicit_time) {
                *slot = time(self.core.time);
                continue;
            }
            let (at, v) = self.variable_at(vr, ty)?;
            *slot = get
                .get(&self.core.model, at, vr)
                .map_err(|e| self.read_error(vr, v, &e))?;
        }
        Ok(Status::Ok)
    }

    /// The Real getter (`fmi2GetReal`, `fmi3GetFloat64`): [`Instance::get_values`], with the
    /// values the model keeps as plain values ([`CoSimModel::direct_real`]) copied from its
    /// banks. The copy runs until the first value that is not such a value (or whose bank is
    /// empty now), and [`Instance::get_values`] does the rest, so the first failure and its
    /// message are those of the value-by-value loop (a direct read cannot fail). A request
    /// whose every value was copied so is remembered, and the same request again is a copy
    /// from where it resolved to ([`crate::requests`]).
    pub(crate) fn get_reals(
        &mut self,
        vrs: &[ValueReference],
        out: &mut [f64],
        time: Option<fn(f64) -> f64>,
    ) -> Res {
        if vrs.is_empty() {
            return Ok(Status::Ok);
        }
        self.refresh()?;
        let need = Self::need(VarType::Real, None);
        if self.read_resolved(vrs, out, need) {
            return Ok(Status::Ok);
        }
        let done = self.read_direct(vrs, out);
        if done == vrs.len() {
            self.resolved_gets
                .insert(vrs, need, self.index.places(vrs, need));
            return Ok(Status::Ok);
        }
        self.get_values(
            &vrs[done..],
            &mut out[done..],
            VarType::Real,
            RealValues,
            time,
        )
    }

    /// A get of a request resolved before: whether it copied every value (false: the request
    /// is new, or a bank it reads is shorter now; nothing is reported, the full path runs and
    /// writes the same values where this one did).
    #[inline(always)]
    fn read_resolved(&self, vrs: &[ValueReference], out: &mut [f64], need: u8) -> bool {
        let Some(segments) = self.resolved_gets.find(vrs, need) else {
            return false;
        };
        if out.len() != vrs.len() {
            return false;
        }
        let banks = self.core.model.real_banks();
        if let [s] = segments {
            // One stretch (a unit's outputs read as one block): the whole request.
            return match banks
                .get(s.bank)
                .and_then(|b| b.get(s.start..s.start + out.len()))
            {
                Some(values) => {
                    copy_values(out, values);
                    true
                }
                None => false,
            };
        }
        for s in segments {
            let source = banks
                .get(s.bank)
                .and_then(|b| b.get(s.start..s.start + s.len));
            match (out.get_mut(s.at..s.at + s.len), source) {
                (Some(slots), Some(values)) => copy_values(slots, values),
                _ => return false,
            }
        }
        true
    }

    /// The copy loop of [`Instance::get_reals`]: how many values it copied.
    #[inline(never)]
    fn read_direct(&self, vrs: &[ValueReference], out: &mut [f64]) -> usize {
        let need = Self::need(VarType::Real, None);
        let banks = self.core.model.real_banks();
        for (i, (slot, &vr)) in out.iter_mut().zip(vrs).enumerate() {
            let Some(&x) = self
                .index
                .direct(vr, need)
                .and_then(|(bank, at)| banks.get(bank)?.get(at))
            else {
                return i;
            };
            *slot = x;
        }
        vrs.len().min(out.len())
    }

    /// The Real setter (`fmi2SetReal`, `fmi3SetFloat64`): the checks of
    /// [`Instance::set_values`] on the whole request, then finite values of variables the
    /// model keeps as settable plain values stored in its bank until the first other one,
    /// and from there [`Instance::set_values`]' loop (so a non-finite value, or any other
    /// failure, gets the model's own message). A request stored wholly so is remembered with
    /// its set phase, and the same request in the same phase again, with finite values, is a
    /// store to where it resolved to ([`crate::requests`]).
    pub(crate) fn set_reals(&mut self, vrs: &[ValueReference], values: &[f64]) -> Res {
        // A step loop's sets come in the stepping state, whose set phase is `Stepping`: its
        // `need` is a constant.
        let need = if self.core.state == S::STEPPING {
            Some(Self::need(VarType::Real, Some(SetPhase::Stepping)))
        } else {
            self.core
                .state
                .set_phase()
                .map(|phase| Self::need(VarType::Real, Some(phase)))
        };
        if let Some(need) = need {
            if self.write_resolved(vrs, values, need) {
                return Ok(Status::Ok);
            }
        }
        if let Some(t) = self.implicit_time.filter(|t| vrs.contains(t)) {
            return Err(format!(
                "value reference {t} is the independent variable time, which cannot be set"
            )
            .into());
        }
        let phase = self.set_phase()?;
        let need = Self::need(VarType::Real, Some(phase));
        let done = self.write_direct(vrs, values, need);
        if done == vrs.len() {
            if done > 0 {
                self.resolved_sets
                    .insert(vrs, need, self.index.places(vrs, need));
            }
            return Ok(Status::Ok);
        }
        self.set_values_in(
            &vrs[done..],
            &values[done..],
            VarType::Real,
            phase,
            RealValues,
        )
    }

    /// A set of a request resolved before in this phase (`need`): whether it stored every
    /// value (false: the request is new, a value is not finite or the bank is shorter now;
    /// nothing is stored then, the full path runs).
    #[inline(always)]
    fn write_resolved(&mut self, vrs: &[ValueReference], values: &[f64], need: u8) -> bool {
        let Some(segments) = self.resolved_sets.find(vrs, need) else {
            return false;
        };
        // `x - x` is 0 exactly for a finite `x` and NaN for the others; one pass without early
        // exit, so that it vectorises.
        #[allow(clippy::eq_op)]
        let finite = values.iter().fold(true, |ok, &x| ok & (x - x == 0.0));
        if values.len() != vrs.len() || !finite {
            return false;
        }
        let settable = usize::from(DirectReal::SETTABLE);
        let bank = self.core.model.settable_bank();
        if let [s] = segments {
            // One stretch (a unit's inputs set as one block): the whole request.
            match bank.get_mut(s.start..s.start + values.len()) {
                Some(slots) if s.bank == settable => copy_values(slots, values),
                _ => return false,
            }
            self.core.model.settable_bank_written();
            self.dirty = true;
            return true;
        }
        if segments
            .iter()
            .any(|s| s.bank != settable || s.start + s.len > bank.len())
        {
            return false;
        }
        for s in segments {
            if let (Some(slots), Some(x)) = (
                bank.get_mut(s.start..s.start + s.len),
                values.get(s.at..s.at + s.len),
            ) {
                copy_values(slots, x);
            }
        }
        self.core.model.settable_bank_written();
        self.dirty = true;
        true
    }

    /// The store loop of [`Instance::set_reals`]: how many values it stored.
    #[inline(never)]
    fn write_direct(&mut self, vrs: &[ValueReference], values: &[f64], need: u8) -> usize {
        let bank = self.core.model.settable_bank();
        let mut done = 0;
        for (&vr, &x) in vrs.iter().zip(values) {
            let Some(slot) = self
                .index
                .direct(vr, need)
                .filter(|&(b, _)| b == usize::from(DirectReal::SETTABLE) && x.is_finite())
                .and_then(|(_, at)| bank.get_mut(at))
            else {
                break;
            };
            *slot = x;
            done += 1;
        }
        if done > 0 {
            self.core.model.settable_bank_written();
            self.dirty = true;
        }
        done
    }

    /// The string getter: the pointers written to `out` stay valid until the next string
    /// getter on this instance (or `Reset`, `SetFMUState`, `FreeInstance`).
    pub(crate) fn get_strings(&mut self, vrs: &[ValueReference], out: &mut [*const c_char]) -> Res {
        if vrs.is_empty() {
            return Ok(Status::Ok);
        }
        self.refresh()?;
        let mut strings = Vec::with_capacity(vrs.len());
        for &r in vrs {
            let v = self.variable(r, VarType::String)?;
            let s = self
                .core
                .model
                .get_string(r)
                .map_err(|e| self.read_error(r, v, &e))?;
            strings.push(CString::new(s).map_err(|_| {
                format!("value reference {r} (\"{}\"): string contains NUL", v.name)
            })?);
        }
        for (slot, s) in out.iter_mut().zip(&strings) {
            *slot = s.as_ptr();
        }
        // Moving the CStrings does not move their heap buffers, so the pointers stay valid.
        self.strings = strings;
        Ok(Status::Ok)
    }

    /// The setters: table lookup, type and settability checks, then the model. As in
    /// [`Instance::get_values`], each value reference is looked up once, the values are set
    /// in order at their table positions, and from the first that does not fit on each is
    /// checked with its message and set alone ([`Instance::set_values_checked`]).
    pub(crate) fn set_values<T: Copy>(
        &mut self,
        vrs: &[ValueReference],
        values: &[T],
        ty: VarType,
        set: impl Setter<M, T>,
    ) -> Res {
        if let Some(t) = self
            .implicit_time
            .filter(|t| ty == VarType::Real && vrs.contains(t))
        {
            return Err(format!(
                "value reference {t} is the independent variable time, which cannot be set"
            )
            .into());
        }
        let phase = self.set_phase()?;
        self.set_values_in(vrs, values, ty, phase, set)
    }

    /// [`Instance::set_values`] after its checks of the whole request, in `phase`.
    #[inline(always)]
    fn set_values_in<T: Copy>(
        &mut self,
        vrs: &[ValueReference],
        values: &[T],
        ty: VarType,
        phase: SetPhase,
        set: impl Setter<M, T>,
    ) -> Res {
        match self.write_fitting(vrs, values, Self::need(ty, Some(phase)), &set) {
            Ok(()) => Ok(Status::Ok),
            Err((i, None)) => self.set_values_checked(&vrs[i..], &values[i..], ty, phase, set),
            Err((i, Some(e))) => {
                let vr = vrs[i];
                let v = self.variable(vr, ty)?;
                Err(format!("value reference {vr} (\"{}\"): {e}", v.name).into())
            }
        }
    }

    /// The loop of [`Instance::set_values`] (see [`Instance::read_fitting`]): every value set
    /// in order until one does not fit or the model refuses one.
    #[inline(never)]
    fn write_fitting<T: Copy>(
        &mut self,
        vrs: &[ValueReference],
        values: &[T],
        need: u8,
        set: &impl Setter<M, T>,
    ) -> Result<(), (usize, Option<String>)> {
        for (i, (&vr, &x)) in vrs.iter().zip(values).enumerate() {
            let Some(at) = self.index.fitting(vr, need) else {
                return Err((i, None));
            };
            set.set(&mut self.core.model, at, vr, x)
                .map_err(|e| (i, Some(e)))?;
            self.dirty = true;
        }
        Ok(())
    }

    /// The rest of a set from a value reference that failed the quick check on: each value
    /// checked with its message, then set.
    #[cold]
    #[inline(never)]
    fn set_values_checked<T: Copy>(
        &mut self,
        vrs: &[ValueReference],
        values: &[T],
        ty: VarType,
        phase: SetPhase,
        set: impl Setter<M, T>,
    ) -> Res {
        for (&vr, &x) in vrs.iter().zip(values) {
            let (at, v) = self.variable_at(vr, ty)?;
            v.settable_in(phase)
                .map_err(|e| format!("value reference {vr}: {e}"))?;
            set.set(&mut self.core.model, at, vr, x)
                .map_err(|e| format!("value reference {vr} (\"{}\"): {e}", v.name))?;
            self.dirty = true;
        }
        Ok(Status::Ok)
    }

    // -----------------------------------------------------------------------------------------
    // FMU state
    // -----------------------------------------------------------------------------------------

    /// Store `core` under the handle in `*slot`: a new handle if `*slot` is NULL, else the
    /// existing one (which must belong to this instance).
    fn store_state(&mut self, slot: &mut State, core: Core<M, S>) -> Res {
        if slot.is_null() {
            let h = new_handle();
            self.fmu_states.insert(h, core);
            *slot = h as State;
        } else {
            let h = *slot as usize;
            match self.fmu_states.get_mut(&h) {
                Some(s) => *s = core,
                None => {
                    return Err(
                        "*FMUstate is neither NULL nor an FMU state of this instance".into(),
                    )
                }
            }
        }
        Ok(Status::Ok)
    }

    fn saved_state(&self, s: State) -> Result<&Core<M, S>, Fail> {
        self.fmu_states.get(&(s as usize)).ok_or_else(|| {
            "FMUstate is not an FMU state of this instance (NULL, freed or foreign)".into()
        })
    }

    /// `GetFMUState`: saves a copy of the instance (model, time, life-cycle state).
    ///
    /// # Safety
    /// `state` must be NULL or point to an FMU state handle.
    pub(crate) unsafe fn get_fmu_state(&mut self, state: *mut State, what: &str) -> Res {
        require_fmu_state::<M>()?;
        // SAFETY: `state` is NULL (refused by `out_ref`) or points to a handle (contract).
        let slot = unsafe { out_ref(state, what)? };
        let core = self.core.clone();
        self.store_state(slot, core)
    }

    /// `SetFMUState`: restores a saved state (including its life-cycle state).
    pub(crate) fn set_fmu_state(&mut self, state: State) -> Res {
        require_fmu_state::<M>()?;
        let core = self.saved_state(state)?.clone();
        self.core = core;
        self.strings.clear();
        self.dirty = true;
        Ok(Status::Ok)
    }

    /// `FreeFMUState`: frees `*slot` and sets it to NULL (`*slot == NULL` is a no-op).
    ///
    /// # Safety
    /// As [`Instance::get_fmu_state`].
    pub(crate) unsafe fn free_fmu_state(&mut self, state: *mut State, what: &str) -> Res {
        require_fmu_state::<M>()?;
        // SAFETY: `state` is NULL (refused by `out_ref`) or points to a handle (contract).
        let slot = unsafe { out_ref(state, what)? };
        if slot.is_null() {
            return Ok(Status::Ok);
        }
        if self.fmu_states.remove(&(*slot as usize)).is_none() {
            return Err(format!("*{what} is not an FMU state of this instance").into());
        }
        *slot = ptr::null_mut();
        Ok(Status::Ok)
    }

    /// `SerializedFMUStateSize`.
    ///
    /// # Safety
    /// `size` must be NULL or point to a `size_t`.
    pub(crate) unsafe fn serialized_fmu_state_size(
        &mut self,
        state: State,
        size: *mut usize,
    ) -> Res {
        require_serialize::<M>()?;
        // SAFETY: `size` is NULL (refused by `out_ref`) or points to a `size_t` (contract).
        let out = unsafe { out_ref(size, "size")? };
        *out = self.saved_state(state)?.serialize()?.len();
        Ok(Status::Ok)
    }

    /// `SerializeFMUState`: `size` must be at least what `SerializedFMUStateSize` reported.
    ///
    /// # Safety
    /// `bytes` must point to `size` writable bytes.
    pub(crate) unsafe fn serialize_fmu_state(
        &mut self,
        state: State,
        bytes: *mut u8,
        size: usize,
    ) -> Res {
        require_serialize::<M>()?;
        let data = self.saved_state(state)?.serialize()?;
        if size < data.len() {
            return Err(format!(
                "size {size} is smaller than the serialized state ({} bytes)",
                data.len()
            )
            .into());
        }
        // SAFETY: `bytes` holds `size` writable bytes (contract) and `size >= data.len()` was
        // checked above; `out_slice` refuses NULL.
        let out = unsafe { out_slice(bytes, data.len(), "serializedState[]")? };
        out.copy_from_slice(&data);
        Ok(Status::Ok)
    }

    /// `DeserializeFMUState`: creates (`*slot == NULL`) or overwrites an FMU state of this
    /// instance from bytes of `SerializeFMUState` of the same FMU, version and interface.
    ///
    /// # Safety
    /// `bytes` must point to `size` readable bytes; `state` as in [`Instance::get_fmu_state`].
    pub(crate) unsafe fn deserialize_fmu_state(
        &mut self,
        bytes: *const u8,
        size: usize,
        state: *mut State,
        what: &str,
    ) -> Res {
        require_serialize::<M>()?;
        // SAFETY: `bytes` holds `size` readable bytes (contract); `in_slice` refuses NULL.
        let data = unsafe { in_slice(bytes, size, "serializedState[]")? };
        // SAFETY: `state` is NULL (refused by `out_ref`) or points to a handle (contract).
        let slot = unsafe { out_ref(state, what)? };
        let core = Core::<M, S>::deserialize(data, self.core.interface)?;
        self.store_state(slot, core)
    }

    // -----------------------------------------------------------------------------------------
    // Derivatives
    // -----------------------------------------------------------------------------------------

    /// The capability and that all references are Real variables of the table.
    fn derivative_refs(&self, unknowns: &[ValueReference], knowns: &[ValueReference]) -> Res {
        for &r in unknowns.iter().chain(knowns) {
            self.variable(r, VarType::Real)?;
        }
        Ok(Status::Ok)
    }

    /// `GetDirectionalDerivative`: `out = J seed`.
    pub(crate) fn directional_derivative(
        &mut self,
        unknowns: &[ValueReference],
        knowns: &[ValueReference],
        seed: &[f64],
        out: &mut [f64],
    ) -> Res {
        self.derivative(unknowns, knowns, !unknowns.is_empty(), |m| {
            m.directional_derivative(unknowns, knowns, seed, out)
        })
    }

    /// `fmi3GetAdjointDerivative`: `out = Jᵀ seed`.
    pub(crate) fn adjoint_derivative(
        &mut self,
        unknowns: &[ValueReference],
        knowns: &[ValueReference],
        seed: &[f64],
        out: &mut [f64],
    ) -> Res {
        self.derivative(unknowns, knowns, !knowns.is_empty(), |m| {
            m.adjoint_derivative(unknowns, knowns, seed, out)
        })
    }

    /// Shared body of the two: Real references, then (if there is anything to compute) the
    /// model at up-to-date values.
    fn derivative(
        &mut self,
        unknowns: &[ValueReference],
        knowns: &[ValueReference],
        anything: bool,
        compute: impl FnOnce(&mut M) -> Result<(), String>,
    ) -> Res {
        self.derivative_refs(unknowns, knowns)?;
        if !anything {
            return Ok(Status::Ok);
        }
        self.refresh()?;
        compute(&mut self.core.model)?;
        Ok(Status::Ok)
    }

    // -----------------------------------------------------------------------------------------
    // Stepping
    // -----------------------------------------------------------------------------------------

    /// `DoStep`. Checks: `step` finite and > 0; `current_time` finite and equal to the
    /// instance's time within [`time_tolerance`]; not past a defined stop time; the step size
    /// unchanged if the model cannot handle variable steps. A model Discard gives Discard (and
    /// the version's state after a discarded step), with the reason logged.
    pub(crate) fn do_step(
        &mut self,
        function: &str,
        current_time: f64,
        step: f64,
        before_model: impl FnOnce(),
    ) -> Result<(Status, StepReport), Fail> {
        // Finite and > 0, in two compares (NaN fails both).
        if !(step > 0.0 && step < f64::INFINITY) {
            return Err(format!("communicationStepSize {step} must be finite and > 0").into());
        }
        if !current_time.is_finite() {
            return Err(format!("currentCommunicationPoint {current_time} is not finite").into());
        }
        let now = self.core.time;
        // The tolerances are >= 0, so the exact match and a step ending at or before the stop
        // time pass without computing them (the same outcome, a shorter common path).
        if current_time != now {
            let tol = step_time_tolerance(now, step);
            if (current_time - now).abs() > tol {
                return Err(format!(
                    "currentCommunicationPoint {current_time} does not match the FMU's time {now} \
                     (difference {:e}, tolerance {tol:e})",
                    current_time - now
                )
                .into());
            }
        }
        if let Some(stop) = self.core.experiment.stop_time {
            let end = current_time + step;
            if end > stop && end > stop + step_time_tolerance(stop, step) {
                return Err(format!(
                    "a step of {step} from {current_time} passes the stop time {stop}"
                )
                .into());
            }
        }
        match self.core.first_step {
            None => self.core.first_step = Some(step),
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
        self.dirty = true;
        before_model();
        let status = match self.core.model.do_step(current_time, step, &self.logger)? {
            StepOutcome::Complete => {
                self.core.time = current_time + step;
                self.core.last_successful_time = self.core.time;
                Status::Ok
            }
            StepOutcome::Discard {
                message,
                reached_time,
                terminate,
            } => {
                self.core.state = S::AFTER_DISCARD;
                self.core.last_successful_time = reached_time;
                self.core.terminate_requested = terminate;
                self.logger.status(
                    Status::Discard,
                    format_args!(
                        "{function}: step from {current_time} to {} discarded: {message}",
                        current_time + step
                    ),
                );
                Status::Discard
            }
        };
        Ok((
            status,
            StepReport {
                terminate: self.core.terminate_requested,
                last_successful_time: self.core.last_successful_time,
            },
        ))
    }
}

impl<M: ModelExchange, S: Lifecycle> Instance<M, S> {
    /// `EnterEventMode` (Model Exchange).
    pub(crate) fn enter_event_mode(&mut self) -> Res {
        self.core.state = S::EVENT_MODE;
        Ok(Status::Ok)
    }

    /// `EnterContinuousTimeMode`.
    pub(crate) fn enter_continuous_time_mode(&mut self) -> Res {
        self.core.state = S::CONTINUOUS_TIME_MODE;
        Ok(Status::Ok)
    }

    /// `SetTime`: must be finite.
    pub(crate) fn set_time(&mut self, time: f64) -> Res {
        if !time.is_finite() {
            return Err(format!("time {time} is not finite").into());
        }
        self.core.time = time;
        self.core.model.set_time(time);
        self.dirty = true;
        Ok(Status::Ok)
    }

    /// `SetContinuousStates`: `n` must be the number of states (`count` and `array` name the
    /// arguments in messages).
    ///
    /// # Safety
    /// As [`in_slice`].
    pub(crate) unsafe fn set_continuous_states(
        &mut self,
        x: *const f64,
        n: usize,
        count: &str,
        array: &str,
    ) -> Res {
        self.check_n_states(n, count)?;
        // SAFETY: `x` holds `n` values (contract), `n` was checked against the model's states,
        // and `in_slice` refuses NULL or misaligned pointers.
        let x = unsafe { in_slice(x, n, array)? };
        self.core.model.set_continuous_states(x)?;
        self.dirty = true;
        Ok(Status::Ok)
    }

    /// The state derivatives (a model error, e.g. a state outside its domain, is Error with
    /// the reason logged; nothing is written then).
    ///
    /// # Safety
    /// As [`out_slice`].
    pub(crate) unsafe fn derivatives(&mut self, dx: *mut f64, n: usize, count: &str) -> Res {
        self.check_n_states(n, count)?;
        // SAFETY: `dx` holds `n` writable values (contract), `n` was checked against the model's
        // states, and `out_slice` refuses NULL or misaligned pointers.
        let out = unsafe { out_slice(dx, n, "derivatives[]")? };
        self.refresh()?;
        let mut d = vec![0.0; n];
        self.core.model.derivatives(&mut d)?;
        out.copy_from_slice(&d);
        Ok(Status::Ok)
    }

    /// `GetContinuousStates`.
    ///
    /// # Safety
    /// As [`out_slice`].
    pub(crate) unsafe fn continuous_states(
        &mut self,
        x: *mut f64,
        n: usize,
        count: &str,
        array: &str,
    ) -> Res {
        self.check_n_states(n, count)?;
        // SAFETY: `x` holds `n` writable values (contract), `n` was checked against the model's
        // states, and `out_slice` refuses NULL or misaligned pointers.
        let out = unsafe { out_slice(x, n, array)? };
        self.core.model.continuous_states(out)?;
        Ok(Status::Ok)
    }

    /// `GetNominalsOfContinuousStates`.
    ///
    /// # Safety
    /// As [`out_slice`].
    pub(crate) unsafe fn nominals(
        &mut self,
        nominals: *mut f64,
        n: usize,
        count: &str,
        array: &str,
    ) -> Res {
        self.check_n_states(n, count)?;
        // SAFETY: `nominals` holds `n` writable values (contract), `n` was checked against the
        // model's states, and `out_slice` refuses NULL or misaligned pointers.
        let out = unsafe { out_slice(nominals, n, array)? };
        self.core.model.nominals(out);
        Ok(Status::Ok)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_step_tolerance_is_the_time_tolerance() {
        let times = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            1.5,
            400.0,
            -7e3,
            1e12,
            1e300,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let steps = [
            1e-300,
            1e-12,
            2e-9,
            1e-3,
            0.02,
            1.0,
            1e9,
            f64::MAX,
            f64::INFINITY,
        ];
        for t in times {
            for h in steps {
                assert_eq!(
                    step_time_tolerance(t, h).to_bits(),
                    time_tolerance(t, h).to_bits(),
                    "t = {t}, h = {h}"
                );
            }
        }
    }
}
