//! Test model and a minimal "C master" harness shared by the integration tests.
//!
//! The model is a first-order lag `x' = (u - x) / tau` (exact per step for constant input:
//! `x(t+h) = u + (x - u) exp(-h/tau)`), plus a direct feed-through output `y = k u`, an Integer
//! step counter, a String, an Integer and a Boolean parameter, and a calculated parameter.
//!
//! **The logger.** `fmi2CallbackLogger` is a C variadic function pointer; stable Rust cannot
//! define a variadic function. The test logger is an ordinary `extern "C"` function with the
//! fixed signature `(env, instanceName, status, category, format, arg1)` cast to the variadic
//! pointer type. The glue always calls the logger with format `"%s"` and exactly one string
//! argument, and on x86_64 System V (and AArch64 Linux) a variadic call with these argument types
//! passes them in the same registers as the non-variadic call, so the test logger receives the
//! message as its sixth argument. It records the format too, so the tests check it is `"%s"`.
#![allow(dead_code)]

use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;

use fmi_glue::fmi2::api;
use fmi_glue::fmi2::types::*;
use fmi_glue::fmi3::api as api3;
use fmi_glue::fmi3::types as fmi3;
use fmi_glue::state_bytes::{StateReader, StateWriter};
use fmi_glue::{
    Capabilities, CoSimModel, DefaultExperiment, Experiment, Logger, ModelError, ModelInfo,
    StepOutcome, Variable,
};

pub mod vr {
    pub const TIME: u32 = 0;
    pub const U: u32 = 1;
    pub const X: u32 = 2;
    pub const TAU: u32 = 3;
    pub const X0: u32 = 4;
    pub const K: u32 = 5;
    pub const Y: u32 = 6;
    pub const STEPS: u32 = 7;
    pub const LABEL: u32 = 8;
    pub const MODE: u32 = 9;
    pub const ENABLED: u32 = 10;
    pub const RATE: u32 = 11;
}

pub const LABEL_START: &str = "lag <&> \"one\" 100%";

pub const VARIABLES: &[Variable] = &[
    Variable::independent_time("time", vr::TIME).description("simulation time"),
    Variable::real_input("u", vr::U, 0.0).description("input"),
    Variable::real_output("x", vr::X, 0.0)
        .depends_on(&[])
        .initial_depends_on(&[vr::X0])
        .description("lag state"),
    Variable::real_parameter("tau", vr::TAU, 2.0)
        .unit("s")
        .min(1e-9)
        .description("time constant"),
    Variable::real_parameter("x0", vr::X0, 0.5).description("initial state"),
    Variable::real_parameter("k", vr::K, 3.0)
        .tunable()
        .description("feed-through gain"),
    Variable::real_output("y", vr::Y, 0.0)
        .depends_on(&[vr::U])
        .description("k * u"),
    Variable::integer_output("steps", vr::STEPS, 0)
        .depends_on(&[])
        .description("completed steps"),
    Variable::string_parameter("label", vr::LABEL, LABEL_START)
        .description("free text with XML special characters"),
    Variable::integer_parameter("mode", vr::MODE, 1)
        .range(1, 4)
        .tunable()
        .description("1 normal, 2 discard+terminate, 3 panic, 4 model error"),
    Variable::boolean_parameter("enabled", vr::ENABLED, true)
        .tunable()
        .description("integrate when true, hold when false"),
    Variable::real_calculated_parameter("rate", vr::RATE)
        .unit("1/s")
        .initial_depends_on(&[vr::TAU])
        .description("1 / tau"),
];

#[derive(Clone, Debug, PartialEq)]
pub struct Lag {
    pub t: f64,
    pub u: f64,
    pub x: f64,
    pub tau: f64,
    pub x0: f64,
    pub k: f64,
    pub y: f64,
    pub steps: i32,
    pub label: String,
    pub mode: i32,
    pub enabled: bool,
    pub rate: f64,
    pub initialized: bool,
}

impl CoSimModel for Lag {
    const INFO: ModelInfo = ModelInfo {
        default_experiment: Some(DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 0.01,
            tolerance: None,
        }),
        capabilities: Capabilities::ALL,
        author: "tests",
        ..ModelInfo::new("lag", "First-order lag test model", "1.0")
    };
    const VARIABLES: &'static [Variable] = VARIABLES;

    fn new() -> Self {
        Lag {
            t: 0.0,
            u: 0.0,
            x: 0.0,
            tau: 2.0,
            x0: 0.5,
            k: 3.0,
            y: 0.0,
            steps: 0,
            label: LABEL_START.to_string(),
            mode: 1,
            enabled: true,
            rate: 0.5,
            initialized: false,
        }
    }

    fn get_real(&self, vr: u32) -> Result<f64, String> {
        Ok(match vr {
            vr::TIME => self.t,
            vr::U => self.u,
            vr::X => self.x,
            vr::TAU => self.tau,
            vr::X0 => self.x0,
            vr::K => self.k,
            vr::Y => self.y,
            vr::RATE => self.rate,
            _ => return Err(fmi_glue::no_such_variable(vr)),
        })
    }

    fn set_real(&mut self, vr: u32, v: f64) -> Result<(), String> {
        match vr {
            vr::U => self.u = v,
            vr::TAU if v > 0.0 => self.tau = v,
            vr::TAU => return Err(format!("tau must be > 0, got {v}")),
            vr::X0 => self.x0 = v,
            vr::K => self.k = v,
            _ => return Err(fmi_glue::no_such_variable(vr)),
        }
        Ok(())
    }

    fn get_integer(&self, vr: u32) -> Result<i32, String> {
        match vr {
            vr::STEPS => Ok(self.steps),
            vr::MODE => Ok(self.mode),
            _ => Err(fmi_glue::no_such_variable(vr)),
        }
    }

    fn set_integer(&mut self, vr: u32, v: i32) -> Result<(), String> {
        match vr {
            vr::MODE if (1..=4).contains(&v) => self.mode = v,
            vr::MODE => return Err(format!("mode {v} not in 1..=4")),
            _ => return Err(fmi_glue::no_such_variable(vr)),
        }
        Ok(())
    }

    fn get_boolean(&self, vr: u32) -> Result<bool, String> {
        match vr {
            vr::ENABLED => Ok(self.enabled),
            _ => Err(fmi_glue::no_such_variable(vr)),
        }
    }

    fn set_boolean(&mut self, vr: u32, v: bool) -> Result<(), String> {
        match vr {
            vr::ENABLED => self.enabled = v,
            _ => return Err(fmi_glue::no_such_variable(vr)),
        }
        Ok(())
    }

    fn get_string(&self, vr: u32) -> Result<String, String> {
        match vr {
            vr::LABEL => Ok(self.label.clone()),
            _ => Err(fmi_glue::no_such_variable(vr)),
        }
    }

    fn set_string(&mut self, vr: u32, v: &str) -> Result<(), String> {
        match vr {
            vr::LABEL => self.label = v.to_string(),
            _ => return Err(fmi_glue::no_such_variable(vr)),
        }
        Ok(())
    }

    fn enter_initialization(&mut self, e: &Experiment, log: &Logger) -> Result<(), ModelError> {
        self.t = e.start_time;
        log.event(format_args!(
            "entering initialization at t = {} (100% sure)",
            e.start_time
        ));
        Ok(())
    }

    fn exit_initialization(&mut self, _log: &Logger) -> Result<(), ModelError> {
        self.x = self.x0;
        self.rate = 1.0 / self.tau;
        self.initialized = true;
        Ok(())
    }

    fn calculate_values(&mut self, _log: &Logger) -> Result<(), ModelError> {
        if !self.initialized {
            self.x = self.x0;
            self.rate = 1.0 / self.tau;
        }
        self.y = self.k * self.u;
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, log: &Logger) -> Result<StepOutcome, ModelError> {
        match self.mode {
            2 => {
                return Ok(StepOutcome::Discard {
                    message: "mode 2 asks to stop".into(),
                    reached_time: t,
                    terminate: true,
                })
            }
            3 => panic!("deliberate panic in do_step"),
            4 => return Err(ModelError::Error("mode 4 is a model error".into())),
            _ => {}
        }
        if self.u.is_nan() {
            return Ok(StepOutcome::Discard {
                message: "input u is NaN".into(),
                reached_time: t,
                terminate: false,
            });
        }
        if self.u.abs() > 1e6 {
            log.warning("input u is very large");
        }
        if self.enabled {
            self.x = self.u + (self.x - self.u) * (-h / self.tau).exp();
        }
        self.t = t + h;
        self.steps += 1;
        Ok(StepOutcome::Complete)
    }

    fn serialize_state(&self) -> Result<Vec<u8>, String> {
        let mut w = StateWriter::new();
        w.f64(self.t)
            .f64(self.u)
            .f64(self.x)
            .f64(self.tau)
            .f64(self.x0)
            .f64(self.k)
            .f64(self.y)
            .i32(self.steps)
            .str(&self.label)
            .i32(self.mode)
            .bool(self.enabled)
            .f64(self.rate)
            .bool(self.initialized);
        Ok(w.finish())
    }

    fn deserialize_state(bytes: &[u8]) -> Result<Self, String> {
        let mut r = StateReader::new(bytes);
        let m = Lag {
            t: r.f64()?,
            u: r.f64()?,
            x: r.f64()?,
            tau: r.f64()?,
            x0: r.f64()?,
            k: r.f64()?,
            y: r.f64()?,
            steps: r.i32()?,
            label: r.string()?,
            mode: r.i32()?,
            enabled: r.bool()?,
            rate: r.f64()?,
            initialized: r.bool()?,
        };
        r.finish()?;
        Ok(m)
    }

    fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), String> {
        for (out, &unk) in dv_unknown.iter_mut().zip(unknowns) {
            *out = 0.0;
            for (&kn, &seed) in knowns.iter().zip(dv_known) {
                let d = match (unk, kn) {
                    (vr::Y, vr::U) => self.k,
                    (vr::Y, vr::K) => self.u,
                    _ => 0.0,
                };
                *out += d * seed;
            }
        }
        Ok(())
    }
}

/// A second model type, to check that a handle of one model is rejected by another.
#[derive(Clone)]
pub struct Other;

impl CoSimModel for Other {
    const INFO: ModelInfo = ModelInfo::new("other", "", "1");
    const VARIABLES: &'static [Variable] = &[Variable::real_input("v", 0, 0.0)];
    fn new() -> Self {
        Other
    }
    fn do_step(&mut self, _t: f64, _h: f64, _l: &Logger) -> Result<StepOutcome, ModelError> {
        Ok(StepOutcome::Complete)
    }
}

// ---------------------------------------------------------------------------------------------
// Logger and master harness
// ---------------------------------------------------------------------------------------------

#[derive(Clone, Debug)]
pub struct Record {
    pub instance: String,
    pub status: i32,
    pub category: String,
    pub format: String,
    pub message: String,
}

#[derive(Default)]
pub struct Log {
    pub records: Mutex<Vec<Record>>,
}

fn lossy(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        // SAFETY: the glue passes NUL-terminated strings.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

extern "C" fn test_logger(
    env: *mut c_void,
    instance: *const c_char,
    status: i32,
    category: *const c_char,
    format: *const c_char,
    arg: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: env is the address of a Log owned by the test for the instance's lifetime.
    let log = unsafe { &*(env as *const Log) };
    let rec = Record {
        instance: lossy(instance),
        status,
        category: lossy(category),
        format: lossy(format),
        message: lossy(arg),
    };
    if let Ok(mut v) = log.records.lock() {
        v.push(rec);
    }
}

type FixedLogger =
    extern "C" fn(*mut c_void, *const c_char, i32, *const c_char, *const c_char, *const c_char);

/// The test logger as the variadic `fmi2CallbackLogger` pointer type (see module docs).
pub fn variadic_logger() -> fmi2CallbackLogger {
    let f: FixedLogger = test_logger;
    // SAFETY: same size; calling convention compatible for the "%s" + one pointer call the glue
    // makes (see module docs).
    Some(unsafe {
        std::mem::transmute::<
            FixedLogger,
            unsafe extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                ...
            ),
        >(f)
    })
}

pub fn token() -> CString {
    CString::new(Lag::INSTANTIATION_TOKEN.as_str()).unwrap()
}

pub fn callbacks(log: &Log) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: variadic_logger(),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: log as *const Log as *mut c_void,
    }
}

pub const OK: fmi2Status = fmi2Status::OK;
pub const ERROR: fmi2Status = fmi2Status::Error;
pub const DISCARD: fmi2Status = fmi2Status::Discard;
pub const WARNING: fmi2Status = fmi2Status::Warning;
pub const FATAL: fmi2Status = fmi2Status::Fatal;

/// One instance of `Lag`, driven through the generic FMI functions with raw pointers.
pub struct Master {
    pub log: Box<Log>,
    pub c: fmi2Component,
}

impl Master {
    pub fn new(name: &str) -> Master {
        Self::with_logging(name, true)
    }

    pub fn with_logging(name: &str, logging_on: bool) -> Master {
        let log = Box::<Log>::default();
        let cb = callbacks(&log);
        let n = CString::new(name).unwrap();
        let g = token();
        // SAFETY: the name and token are live CStrings and `cb` a live callback struct, all
        // outliving the call (the glue copies the struct).
        let c = unsafe {
            api::instantiate::<Lag>(
                n.as_ptr(),
                fmi2CoSimulation,
                g.as_ptr(),
                std::ptr::null(),
                &cb,
                fmi2False,
                if logging_on { fmi2True } else { fmi2False },
            )
        };
        assert!(
            !c.is_null(),
            "instantiate failed: {:?}",
            log.records.lock().unwrap()
        );
        Master { log, c }
    }

    pub fn records(&self) -> Vec<Record> {
        self.log.records.lock().unwrap().clone()
    }

    pub fn messages(&self) -> Vec<String> {
        self.records().into_iter().map(|r| r.message).collect()
    }

    pub fn logged(&self, needle: &str) -> bool {
        self.messages().iter().any(|m| m.contains(needle))
    }

    pub fn clear_log(&self) {
        self.log.records.lock().unwrap().clear();
    }

    pub fn errors(&self) -> Vec<String> {
        self.records()
            .into_iter()
            .filter(|r| r.status >= fmi2Status::Error as i32)
            .map(|r| r.message)
            .collect()
    }

    pub fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; the other
        // arguments are plain numbers.
        unsafe {
            api::setup_experiment::<Lag>(
                self.c,
                fmi2False,
                0.0,
                start,
                stop.is_some() as i32,
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn enter_init(&self) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound.
        unsafe { api::enter_initialization_mode::<Lag>(self.c) }
    }

    pub fn exit_init(&self) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound.
        unsafe { api::exit_initialization_mode::<Lag>(self.c) }
    }

    /// Setup, enter and exit initialization, asserting OK.
    pub fn init(&self, start: f64, stop: Option<f64>) {
        assert_eq!(self.setup(start, stop), OK);
        assert_eq!(self.enter_init(), OK);
        assert_eq!(self.exit_init(), OK, "{:?}", self.messages());
    }

    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; the other
        // arguments are plain numbers.
        unsafe { api::do_step::<Lag>(self.c, t, h, fmi2False) }
    }

    pub fn terminate(&self) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound.
        unsafe { api::terminate::<Lag>(self.c) }
    }

    pub fn reset(&self) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound.
        unsafe { api::reset::<Lag>(self.c) }
    }

    pub fn set_real(&self, vrs: &[u32], vals: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), vals.len());
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `vrs` and `vals`
        // are live slices of the length passed (asserted equal).
        unsafe { api::set_real::<Lag>(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }

    pub fn get_real(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `vrs` and `out`
        // are live buffers of `vrs.len()` elements.
        let s = unsafe { api::get_real::<Lag>(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    pub fn real(&self, vr: u32) -> f64 {
        let (s, v) = self.get_real(&[vr]);
        assert_eq!(s, OK, "get_real({vr}): {:?}", self.messages());
        v[0]
    }

    pub fn set_integer(&self, vrs: &[u32], vals: &[i32]) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `vrs` and
        // `vals` are live slices, and callers pass one value per reference.
        unsafe { api::set_integer::<Lag>(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }

    pub fn get_integer(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>) {
        let mut out = vec![-999; vrs.len()];
        let s =
            // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `vrs` and
            // `out` are live buffers of `vrs.len()` elements.
            unsafe { api::get_integer::<Lag>(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    pub fn set_boolean(&self, vrs: &[u32], vals: &[i32]) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `vrs` and
        // `vals` are live slices, and callers pass one value per reference.
        unsafe { api::set_boolean::<Lag>(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }

    pub fn get_boolean(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>) {
        let mut out = vec![-999; vrs.len()];
        let s =
            // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `vrs` and
            // `out` are live buffers of `vrs.len()` elements.
            unsafe { api::get_boolean::<Lag>(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    pub fn set_string(&self, vrs: &[u32], vals: &[&str]) -> fmi2Status {
        let owned: Vec<CString> = vals.iter().map(|s| CString::new(*s).unwrap()).collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `ptrs` point into
        // `owned`, NUL-terminated CStrings alive until after the call.
        unsafe { api::set_string::<Lag>(self.c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()) }
    }

    /// Raw pointers as returned by fmi2GetString.
    pub fn get_string_raw(&self, vrs: &[u32]) -> (fmi2Status, Vec<fmi2String>) {
        let mut out = vec![std::ptr::null(); vrs.len()];
        let s =
            // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `vrs` and
            // `out` are live buffers of `vrs.len()` elements.
            unsafe { api::get_string::<Lag>(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    pub fn get_string(&self, vrs: &[u32]) -> (fmi2Status, Vec<String>) {
        let (s, ptrs) = self.get_string_raw(vrs);
        (s, ptrs.into_iter().map(lossy).collect())
    }

    pub fn get_fmu_state(&self, state: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `state` is a live
        // `&mut` to a handle slot.
        unsafe { api::get_fmu_state::<Lag>(self.c, state) }
    }

    pub fn set_fmu_state(&self, state: fmi2FMUstate) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; the state handle
        // is only a key into the instance's saved states.
        unsafe { api::set_fmu_state::<Lag>(self.c, state) }
    }

    pub fn free_fmu_state(&self, state: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `state` is a live
        // `&mut` to a handle slot.
        unsafe { api::free_fmu_state::<Lag>(self.c, state) }
    }

    pub fn serialize(&self, state: fmi2FMUstate) -> (fmi2Status, Vec<u8>) {
        let mut size = 0usize;
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `size` is a live
        // local.
        let s = unsafe { api::serialized_fmu_state_size::<Lag>(self.c, state, &mut size) };
        if s != OK {
            return (s, Vec::new());
        }
        let mut buf = vec![0u8; size];
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `buf` holds
        // exactly the `buf.len()` bytes passed.
        let s = unsafe {
            api::serialize_fmu_state::<Lag>(self.c, state, buf.as_mut_ptr().cast(), buf.len())
        };
        (s, buf)
    }

    pub fn deserialize(&self, bytes: &[u8], state: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `bytes` is a live
        // slice of the length passed and `state` a live `&mut`.
        unsafe {
            api::deserialize_fmu_state::<Lag>(self.c, bytes.as_ptr().cast(), bytes.len(), state)
        }
    }

    pub fn real_status(&self, kind: i32) -> (fmi2Status, f64) {
        let mut v = f64::NAN;
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `v` is a live
        // local.
        let s = unsafe { api::get_real_status::<Lag>(self.c, kind, &mut v) };
        (s, v)
    }

    pub fn boolean_status(&self, kind: i32) -> (fmi2Status, i32) {
        let mut v = -1;
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `v` is a live
        // local.
        let s = unsafe { api::get_boolean_status::<Lag>(self.c, kind, &mut v) };
        (s, v)
    }

    pub fn free(&self) {
        // SAFETY: the glue frees only a live handle of `Lag` and ignores any other value (also a
        // second free).
        unsafe { api::free_instance::<Lag>(self.c) }
    }
}

impl Drop for Master {
    fn drop(&mut self) {
        // Freeing twice is harmless: the second call finds no live handle.
        self.free();
    }
}

/// Analytic lag response from x0 with constant input u after time t.
pub fn lag(x0: f64, u: f64, tau: f64, t: f64) -> f64 {
    u + (x0 - u) * (-t / tau).exp()
}

// ---------------------------------------------------------------------------------------------
// One harness trait over both FMI versions
// ---------------------------------------------------------------------------------------------

/// What a test does with an instance of `Lag`, for either FMI version (statuses as
/// `fmi2Status`: both versions use the codes 0–4; booleans as 0/1 `i32`).
pub trait Fmi: Sized {
    /// `"2.0"` or `"3.0"`.
    const VERSION: &'static str;
    /// `"fmi2"` or `"fmi3"` (function names in messages).
    const PREFIX: &'static str;
    /// The Real getter's C name.
    const GET_REAL: &'static str;
    fn new(name: &str) -> Self;
    fn records(&self) -> Vec<Record>;
    /// FMI 2: `fmi2SetupExperiment`; FMI 3: remembered for `fmi3EnterInitializationMode`.
    fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status;
    fn enter_init(&self) -> fmi2Status;
    fn exit_init(&self) -> fmi2Status;
    fn step(&self, t: f64, h: f64) -> fmi2Status;
    fn terminate(&self) -> fmi2Status;
    fn reset(&self) -> fmi2Status;
    fn set_real(&self, vrs: &[u32], vals: &[f64]) -> fmi2Status;
    fn get_real(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>);
    fn set_integer(&self, vrs: &[u32], vals: &[i32]) -> fmi2Status;
    fn get_integer(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>);
    fn set_boolean(&self, vrs: &[u32], vals: &[i32]) -> fmi2Status;
    fn get_boolean(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>);
    fn set_string(&self, vrs: &[u32], vals: &[&str]) -> fmi2Status;
    fn get_string_raw(&self, vrs: &[u32]) -> (fmi2Status, Vec<*const c_char>);
    fn get_fmu_state(&self, state: &mut *mut c_void) -> fmi2Status;
    fn set_fmu_state(&self, state: *mut c_void) -> fmi2Status;
    fn free_fmu_state(&self, state: &mut *mut c_void) -> fmi2Status;
    /// The size function, then serialization into a buffer of `size + extra` bytes
    /// (`extra = -1`: one byte too small).
    fn serialize_sized(&self, state: *mut c_void, extra: isize) -> (fmi2Status, Vec<u8>);
    fn deserialize(&self, bytes: &[u8], state: &mut *mut c_void) -> fmi2Status;
    /// `lastSuccessfulTime` after the last step (FMI 2: `fmi2GetRealStatus`; FMI 3: the
    /// out-argument of `fmi3DoStep`).
    fn last_successful_time(&self) -> f64;
    /// Whether the model asked to terminate (FMI 2: `fmi2GetBooleanStatus`; FMI 3: the
    /// out-argument of `fmi3DoStep`).
    fn terminate_requested(&self) -> bool;
    fn free(&self);

    fn messages(&self) -> Vec<String> {
        self.records().into_iter().map(|r| r.message).collect()
    }
    fn logged(&self, needle: &str) -> bool {
        self.messages().iter().any(|m| m.contains(needle))
    }
    fn errors(&self) -> Vec<String> {
        self.records()
            .into_iter()
            .filter(|r| r.status >= fmi2Status::Error as i32)
            .map(|r| r.message)
            .collect()
    }
    /// Setup, enter and exit initialization, asserting OK.
    fn init(&self, start: f64, stop: Option<f64>) {
        assert_eq!(self.setup(start, stop), OK);
        assert_eq!(self.enter_init(), OK);
        assert_eq!(self.exit_init(), OK, "{:?}", self.messages());
    }
    fn real(&self, vr: u32) -> f64 {
        let (s, v) = self.get_real(&[vr]);
        assert_eq!(s, OK, "get_real({vr}): {:?}", self.messages());
        v[0]
    }
    fn get_string(&self, vrs: &[u32]) -> (fmi2Status, Vec<String>) {
        let (s, ptrs) = self.get_string_raw(vrs);
        (s, ptrs.into_iter().map(lossy).collect())
    }
    fn serialize(&self, state: *mut c_void) -> (fmi2Status, Vec<u8>) {
        self.serialize_sized(state, 0)
    }
}

/// A fresh instance in initialization mode (start 0, no stop time).
pub fn initializing<M: Fmi>() -> M {
    let m = M::new("initializing");
    assert_eq!(m.setup(0.0, None), OK);
    assert_eq!(m.enter_init(), OK);
    m
}

/// A fresh instance after initialization (FMI 2: StepComplete, FMI 3: Step Mode).
pub fn stepping<M: Fmi>() -> M {
    let m = M::new("stepping");
    m.init(0.0, None);
    m
}

impl Fmi for Master {
    const VERSION: &'static str = "2.0";
    const PREFIX: &'static str = "fmi2";
    const GET_REAL: &'static str = "fmi2GetReal";
    fn new(name: &str) -> Self {
        Master::new(name)
    }
    fn records(&self) -> Vec<Record> {
        Master::records(self)
    }
    fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        Master::setup(self, start, stop)
    }
    fn enter_init(&self) -> fmi2Status {
        Master::enter_init(self)
    }
    fn exit_init(&self) -> fmi2Status {
        Master::exit_init(self)
    }
    fn step(&self, t: f64, h: f64) -> fmi2Status {
        Master::step(self, t, h)
    }
    fn terminate(&self) -> fmi2Status {
        Master::terminate(self)
    }
    fn reset(&self) -> fmi2Status {
        Master::reset(self)
    }
    fn set_real(&self, vrs: &[u32], vals: &[f64]) -> fmi2Status {
        Master::set_real(self, vrs, vals)
    }
    fn get_real(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        Master::get_real(self, vrs)
    }
    fn set_integer(&self, vrs: &[u32], vals: &[i32]) -> fmi2Status {
        Master::set_integer(self, vrs, vals)
    }
    fn get_integer(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>) {
        Master::get_integer(self, vrs)
    }
    fn set_boolean(&self, vrs: &[u32], vals: &[i32]) -> fmi2Status {
        Master::set_boolean(self, vrs, vals)
    }
    fn get_boolean(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>) {
        Master::get_boolean(self, vrs)
    }
    fn set_string(&self, vrs: &[u32], vals: &[&str]) -> fmi2Status {
        Master::set_string(self, vrs, vals)
    }
    fn get_string_raw(&self, vrs: &[u32]) -> (fmi2Status, Vec<*const c_char>) {
        Master::get_string_raw(self, vrs)
    }
    fn get_fmu_state(&self, state: &mut *mut c_void) -> fmi2Status {
        Master::get_fmu_state(self, state)
    }
    fn set_fmu_state(&self, state: *mut c_void) -> fmi2Status {
        Master::set_fmu_state(self, state)
    }
    fn free_fmu_state(&self, state: &mut *mut c_void) -> fmi2Status {
        Master::free_fmu_state(self, state)
    }
    fn serialize_sized(&self, state: *mut c_void, extra: isize) -> (fmi2Status, Vec<u8>) {
        let mut size = 0usize;
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `size` is a live
        // local.
        let s = unsafe { api::serialized_fmu_state_size::<Lag>(self.c, state, &mut size) };
        if s != OK {
            return (s, Vec::new());
        }
        let mut buf = vec![0u8; size.saturating_add_signed(extra)];
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `buf` holds
        // exactly the `buf.len()` bytes passed.
        let s = unsafe {
            api::serialize_fmu_state::<Lag>(self.c, state, buf.as_mut_ptr().cast(), buf.len())
        };
        (s, buf)
    }
    fn deserialize(&self, bytes: &[u8], state: &mut *mut c_void) -> fmi2Status {
        Master::deserialize(self, bytes, state)
    }
    fn last_successful_time(&self) -> f64 {
        let (s, t) = self.real_status(fmi2LastSuccessfulTime);
        assert_eq!(s, OK);
        t
    }
    fn terminate_requested(&self) -> bool {
        let (s, b) = self.boolean_status(fmi2Terminated);
        assert_eq!(s, OK);
        b != fmi2False
    }
    fn free(&self) {
        Master::free(self)
    }
}

/// One instance of `Lag`, driven through the generic FMI 3.0 functions with raw pointers.
pub struct Master3 {
    pub log: Box<Log>,
    pub c: fmi3::fmi3Instance,
    experiment: std::cell::Cell<(f64, Option<f64>)>,
    /// `terminateSimulation` and `lastSuccessfulTime` of the last `fmi3DoStep`.
    last_step: std::cell::Cell<(bool, f64)>,
}

unsafe extern "C" fn log3(
    env: *mut c_void,
    status: fmi3::fmi3Status,
    category: *const c_char,
    message: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: env is the address of a Log owned by the test for the instance's lifetime.
    let log = unsafe { &*(env as *const Log) };
    if let Ok(mut v) = log.records.lock() {
        v.push(Record {
            instance: String::new(),
            status: status as i32,
            category: lossy(category),
            format: "%s".into(),
            message: lossy(message),
        });
    }
}

/// An FMI 3 status as the FMI 2 status of the same code.
pub fn status3(s: fmi3::fmi3Status) -> fmi2Status {
    match s {
        fmi3::fmi3Status::OK => fmi2Status::OK,
        fmi3::fmi3Status::Warning => fmi2Status::Warning,
        fmi3::fmi3Status::Discard => fmi2Status::Discard,
        fmi3::fmi3Status::Error => fmi2Status::Error,
        fmi3::fmi3Status::Fatal => fmi2Status::Fatal,
    }
}

impl Master3 {
    fn n(vrs: &[u32]) -> usize {
        vrs.len()
    }
}

impl Fmi for Master3 {
    const VERSION: &'static str = "3.0";
    const PREFIX: &'static str = "fmi3";
    const GET_REAL: &'static str = "fmi3GetFloat64";
    fn new(name: &str) -> Self {
        let log = Box::<Log>::default();
        let n = CString::new(name).unwrap();
        let g = token();
        // SAFETY: the name and token are live CStrings, `required` is NULL with count 0, and the
        // logger's environment is `log`, boxed in the returned Master for the instance's lifetime.
        let c = unsafe {
            api3::instantiate_co_simulation::<Lag>(
                n.as_ptr(),
                g.as_ptr(),
                std::ptr::null(),
                0,
                1,
                0,
                0,
                std::ptr::null(),
                0,
                &*log as *const Log as *mut c_void,
                Some(log3),
                None,
            )
        };
        assert!(
            !c.is_null(),
            "instantiate failed: {:?}",
            log.records.lock().unwrap()
        );
        Master3 {
            log,
            c,
            experiment: std::cell::Cell::new((0.0, None)),
            last_step: std::cell::Cell::new((false, f64::NAN)),
        }
    }
    fn records(&self) -> Vec<Record> {
        self.log.records.lock().unwrap().clone()
    }
    fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        self.experiment.set((start, stop));
        OK
    }
    fn enter_init(&self) -> fmi2Status {
        let (start, stop) = self.experiment.get();
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; the other
        // arguments are plain numbers.
        status3(unsafe {
            api3::enter_initialization_mode::<Lag>(
                self.c,
                0,
                0.0,
                start,
                u8::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        })
    }
    fn exit_init(&self) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound.
        status3(unsafe { api3::exit_initialization_mode::<Lag>(self.c) })
    }
    fn step(&self, t: f64, h: f64) -> fmi2Status {
        let (mut event, mut terminate, mut early, mut last) = (9u8, 9u8, 9u8, f64::NAN);
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; the four out
        // pointers are live locals.
        let s = unsafe {
            api3::do_step::<Lag>(
                self.c,
                t,
                h,
                0,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        if s != fmi3::fmi3Status::Error && s != fmi3::fmi3Status::Fatal {
            assert_eq!((event, early), (0, 0), "no events, no early return");
            self.last_step.set((terminate != 0, last));
        }
        status3(s)
    }
    fn terminate(&self) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound.
        status3(unsafe { api3::terminate::<Lag>(self.c) })
    }
    fn reset(&self) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound.
        status3(unsafe { api3::reset::<Lag>(self.c) })
    }
    fn set_real(&self, vrs: &[u32], vals: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), vals.len());
        let n = Self::n(vrs);
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `vrs` and `vals`
        // are live slices of the length `n` passed (asserted equal).
        status3(unsafe { api3::set_float64::<Lag>(self.c, vrs.as_ptr(), n, vals.as_ptr(), n) })
    }
    fn get_real(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        let n = Self::n(vrs);
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `vrs` and `out`
        // are live buffers of `n` elements.
        let s = unsafe { api3::get_float64::<Lag>(self.c, vrs.as_ptr(), n, out.as_mut_ptr(), n) };
        (status3(s), out)
    }
    fn set_integer(&self, vrs: &[u32], vals: &[i32]) -> fmi2Status {
        let n = Self::n(vrs);
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `vrs` and
        // `vals` are live slices, and callers pass one value per reference.
        status3(unsafe { api3::set_int32::<Lag>(self.c, vrs.as_ptr(), n, vals.as_ptr(), n) })
    }
    fn get_integer(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>) {
        let mut out = vec![-999; vrs.len()];
        let n = Self::n(vrs);
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `vrs` and `out`
        // are live buffers of `n` elements.
        let s = unsafe { api3::get_int32::<Lag>(self.c, vrs.as_ptr(), n, out.as_mut_ptr(), n) };
        (status3(s), out)
    }
    fn set_boolean(&self, vrs: &[u32], vals: &[i32]) -> fmi2Status {
        // Any non-zero value is true: pass the low byte, or 1 for values whose low byte is 0.
        let bytes: Vec<u8> = vals.iter().map(|&v| u8::from(v != 0)).collect();
        let n = Self::n(vrs);
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `bytes` has one
        // element per value reference.
        status3(unsafe { api3::set_boolean::<Lag>(self.c, vrs.as_ptr(), n, bytes.as_ptr(), n) })
    }
    fn get_boolean(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>) {
        let mut out = vec![99u8; vrs.len()];
        let n = Self::n(vrs);
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `vrs` and `out`
        // are live buffers of `n` elements.
        let s = unsafe { api3::get_boolean::<Lag>(self.c, vrs.as_ptr(), n, out.as_mut_ptr(), n) };
        (status3(s), out.into_iter().map(i32::from).collect())
    }
    fn set_string(&self, vrs: &[u32], vals: &[&str]) -> fmi2Status {
        let owned: Vec<CString> = vals.iter().map(|s| CString::new(*s).unwrap()).collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|s| s.as_ptr()).collect();
        let n = Self::n(vrs);
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `ptrs` point into
        // `owned`, NUL-terminated CStrings alive until after the call.
        status3(unsafe { api3::set_string::<Lag>(self.c, vrs.as_ptr(), n, ptrs.as_ptr(), n) })
    }
    fn get_string_raw(&self, vrs: &[u32]) -> (fmi2Status, Vec<*const c_char>) {
        let mut out = vec![std::ptr::null(); vrs.len()];
        let n = Self::n(vrs);
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `vrs` and `out`
        // are live buffers of `n` elements.
        let s = unsafe { api3::get_string::<Lag>(self.c, vrs.as_ptr(), n, out.as_mut_ptr(), n) };
        (status3(s), out)
    }
    fn get_fmu_state(&self, state: &mut *mut c_void) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `state` is a live
        // `&mut` to a handle slot.
        status3(unsafe { api3::get_fmu_state::<Lag>(self.c, state) })
    }
    fn set_fmu_state(&self, state: *mut c_void) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; the state handle
        // is only a key into the instance's saved states.
        status3(unsafe { api3::set_fmu_state::<Lag>(self.c, state) })
    }
    fn free_fmu_state(&self, state: &mut *mut c_void) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `state` is a live
        // `&mut` to a handle slot.
        status3(unsafe { api3::free_fmu_state::<Lag>(self.c, state) })
    }
    fn serialize_sized(&self, state: *mut c_void, extra: isize) -> (fmi2Status, Vec<u8>) {
        let mut size = 0usize;
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `size` is a live
        // local.
        let s = unsafe { api3::serialized_fmu_state_size::<Lag>(self.c, state, &mut size) };
        if s != fmi3::fmi3Status::OK {
            return (status3(s), Vec::new());
        }
        let mut buf = vec![0u8; size.saturating_add_signed(extra)];
        let s =
            // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `buf` holds
            // exactly the `buf.len()` bytes passed.
            unsafe { api3::serialize_fmu_state::<Lag>(self.c, state, buf.as_mut_ptr(), buf.len()) };
        (status3(s), buf)
    }
    fn deserialize(&self, bytes: &[u8], state: &mut *mut c_void) -> fmi2Status {
        // SAFETY: the glue looks `self.c` up before use, so any handle is sound; `bytes` is a live
        // slice of the length passed and `state` a live `&mut`.
        status3(unsafe {
            api3::deserialize_fmu_state::<Lag>(self.c, bytes.as_ptr(), bytes.len(), state)
        })
    }
    fn last_successful_time(&self) -> f64 {
        self.last_step.get().1
    }
    fn terminate_requested(&self) -> bool {
        self.last_step.get().0
    }
    fn free(&self) {
        // SAFETY: the glue frees only a live handle of `Lag` and ignores any other value (also a
        // second free).
        unsafe { api3::free_instance::<Lag>(self.c) }
    }
}

impl Drop for Master3 {
    fn drop(&mut self) {
        self.free();
    }
}

/// One test body run against both versions: `both!(name)` makes `name::fmi2` and
/// `name::fmi3` from a generic `fn name<M: Fmi>()`.
#[macro_export]
macro_rules! both {
    ($($name:ident),* $(,)?) => {
        $(
            mod $name {
                #[test]
                fn fmi2() {
                    super::$name::<super::Master>();
                }
                #[test]
                fn fmi3() {
                    super::$name::<super::Master3>();
                }
            }
        )*
    };
}
