//! FMI 3.0 C types (`fmi3PlatformTypes.h`, `fmi3FunctionTypes.h`), under the standard's names.
//!
//! `fmi3Boolean` is C99 `bool` (one byte). It is taken as `u8` here so that a master passing a
//! byte other than 0 or 1 is read as true instead of being undefined behaviour; every boolean
//! the glue writes is 0 or 1. Enumerations that arrive from the master are plain integers too.
#![allow(non_camel_case_types, non_snake_case, non_upper_case_globals)]

use std::ffi::{c_char, c_void};

/// Opaque handle of an FMU instance.
pub type fmi3Instance = *mut c_void;
/// Opaque pointer the master passes back to its callbacks.
pub type fmi3InstanceEnvironment = *mut c_void;
/// Opaque handle of a saved FMU state.
pub type fmi3FMUState = *mut c_void;
/// Value reference.
pub type fmi3ValueReference = u32;
/// Float32.
pub type fmi3Float32 = f32;
/// Float64.
pub type fmi3Float64 = f64;
/// Int8.
pub type fmi3Int8 = i8;
/// UInt8.
pub type fmi3UInt8 = u8;
/// Int16.
pub type fmi3Int16 = i16;
/// UInt16.
pub type fmi3UInt16 = u16;
/// Int32.
pub type fmi3Int32 = i32;
/// UInt32.
pub type fmi3UInt32 = u32;
/// Int64.
pub type fmi3Int64 = i64;
/// UInt64.
pub type fmi3UInt64 = u64;
/// Boolean (C `bool`, see the module documentation).
pub type fmi3Boolean = u8;
/// Character.
pub type fmi3Char = c_char;
/// NUL-terminated string.
pub type fmi3String = *const fmi3Char;
/// Byte.
pub type fmi3Byte = u8;
/// Binary value.
pub type fmi3Binary = *const fmi3Byte;
/// Clock (C `bool`).
pub type fmi3Clock = u8;

/// `fmi3True`.
pub const fmi3True: fmi3Boolean = 1;
/// `fmi3False`.
pub const fmi3False: fmi3Boolean = 0;

/// `fmi3Status`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum fmi3Status {
    /// `fmi3OK`.
    OK = 0,
    /// `fmi3Warning`.
    Warning = 1,
    /// `fmi3Discard`.
    Discard = 2,
    /// `fmi3Error`.
    Error = 3,
    /// `fmi3Fatal`.
    Fatal = 4,
}

/// `fmi3DependencyKind` (an `int`-sized C enum).
pub type fmi3DependencyKind = i32;
/// `fmi3IntervalQualifier` (an `int`-sized C enum).
pub type fmi3IntervalQualifier = i32;

/// `fmi3LogMessageCallback` (not variadic, unlike FMI 2's logger).
pub type fmi3LogMessageCallback = Option<
    unsafe extern "C" fn(
        instanceEnvironment: fmi3InstanceEnvironment,
        status: fmi3Status,
        category: fmi3String,
        message: fmi3String,
    ),
>;

/// `fmi3IntermediateUpdateCallback` (accepted, never called: no intermediate updates).
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        instanceEnvironment: fmi3InstanceEnvironment,
        intermediateUpdateTime: fmi3Float64,
        intermediateVariableSetRequested: fmi3Boolean,
        intermediateVariableGetAllowed: fmi3Boolean,
        intermediateStepFinished: fmi3Boolean,
        canReturnEarly: fmi3Boolean,
        earlyReturnRequested: *mut fmi3Boolean,
        earlyReturnTime: *mut fmi3Float64,
    ),
>;

/// `fmi3ClockUpdateCallback` (Scheduled Execution, not supported).
pub type fmi3ClockUpdateCallback =
    Option<unsafe extern "C" fn(instanceEnvironment: fmi3InstanceEnvironment)>;
/// `fmi3LockPreemptionCallback` (Scheduled Execution, not supported).
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
/// `fmi3UnlockPreemptionCallback` (Scheduled Execution, not supported).
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;
