//! FMI 2.0 C types (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`), under the standard's names.
//!
//! Enumerations that arrive *from* the master (`fmi2Type`, `fmi2StatusKind`) are taken as plain
//! `c_int` with named constants, so that an out-of-range value is an error message and not
//! undefined behaviour. `fmi2Status`, which we only return, is a `#[repr(C)]` enum.
#![allow(non_camel_case_types, non_snake_case, non_upper_case_globals)]

use std::ffi::{c_char, c_int, c_uint, c_void};

/// Opaque handle of an FMU instance.
pub type fmi2Component = *mut c_void;
/// Opaque pointer the master passes back to its callbacks.
pub type fmi2ComponentEnvironment = *mut c_void;
/// Opaque handle of a saved FMU state.
pub type fmi2FMUstate = *mut c_void;
/// Value reference.
pub type fmi2ValueReference = c_uint;
/// Real.
pub type fmi2Real = f64;
/// Integer.
pub type fmi2Integer = c_int;
/// Boolean (`fmi2True` = 1, `fmi2False` = 0; any non-zero value is read as true).
pub type fmi2Boolean = c_int;
/// Character.
pub type fmi2Char = c_char;
/// NUL-terminated string.
pub type fmi2String = *const fmi2Char;
/// Byte of a serialized FMU state.
pub type fmi2Byte = c_char;

/// `fmi2True`.
pub const fmi2True: fmi2Boolean = 1;
/// `fmi2False`.
pub const fmi2False: fmi2Boolean = 0;

/// `fmi2Type` value: Model Exchange.
pub const fmi2ModelExchange: c_int = 0;
/// `fmi2Type` value: Co-Simulation.
pub const fmi2CoSimulation: c_int = 1;

/// `fmi2StatusKind` value: `fmi2DoStepStatus`.
pub const fmi2DoStepStatus: c_int = 0;
/// `fmi2StatusKind` value: `fmi2PendingStatus`.
pub const fmi2PendingStatus: c_int = 1;
/// `fmi2StatusKind` value: `fmi2LastSuccessfulTime`.
pub const fmi2LastSuccessfulTime: c_int = 2;
/// `fmi2StatusKind` value: `fmi2Terminated`.
pub const fmi2Terminated: c_int = 3;

/// `fmi2Status`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum fmi2Status {
    /// `fmi2OK`.
    OK = 0,
    /// `fmi2Warning`.
    Warning = 1,
    /// `fmi2Discard`.
    Discard = 2,
    /// `fmi2Error`.
    Error = 3,
    /// `fmi2Fatal`.
    Fatal = 4,
    /// `fmi2Pending` (never returned: steps are synchronous).
    Pending = 5,
}

/// `fmi2CallbackLogger`: `void logger(env, instanceName, status, category, message, ...)`, a C
/// variadic function with a printf-style `message`.
pub type fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        componentEnvironment: fmi2ComponentEnvironment,
        instanceName: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    ),
>;

/// `fmi2CallbackAllocateMemory` (not used: instances use Rust's allocator, which FMI 2.0 permits
/// as `canNotUseMemoryManagementFunctions="true"`).
pub type fmi2CallbackAllocateMemory =
    Option<unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void>;
/// `fmi2CallbackFreeMemory` (not used).
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(obj: *mut c_void)>;
/// `fmi2StepFinished` (not used: steps are synchronous).
pub type fmi2StepFinished = Option<
    unsafe extern "C" fn(componentEnvironment: fmi2ComponentEnvironment, status: fmi2Status),
>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct fmi2CallbackFunctions {
    /// Logger (may be NULL: then nothing is logged).
    pub logger: fmi2CallbackLogger,
    /// Ignored.
    pub allocateMemory: fmi2CallbackAllocateMemory,
    /// Ignored.
    pub freeMemory: fmi2CallbackFreeMemory,
    /// Ignored.
    pub stepFinished: fmi2StepFinished,
    /// Passed back to `logger`.
    pub componentEnvironment: fmi2ComponentEnvironment,
}

/// `fmi2EventInfo` (Model Exchange; only part of a signature here).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct fmi2EventInfo {
    /// `newDiscreteStatesNeeded`.
    pub newDiscreteStatesNeeded: fmi2Boolean,
    /// `terminateSimulation`.
    pub terminateSimulation: fmi2Boolean,
    /// `nominalsOfContinuousStatesChanged`.
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    /// `valuesOfContinuousStatesChanged`.
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    /// `nextEventTimeDefined`.
    pub nextEventTimeDefined: fmi2Boolean,
    /// `nextEventTime`.
    pub nextEventTime: fmi2Real,
}
