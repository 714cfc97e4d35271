//! The targeted cases, one suite per kind of misuse.

use std::ffi::{c_char, c_int};
use std::ptr;

use crate::abi::{self, Handle, Log, Unit};
use crate::misuse::record::Recorder;

pub use strings::bad_waypoints;

mod arrays;
mod fmu_states;
mod handles;
mod instantiate;
mod sensors;
mod setup_and_step;
mod status;
mod strings;
mod values;

/// All targeted cases for the three units.
pub fn cases(rec: &mut Recorder) {
    for u in abi::units() {
        handles::handles(rec, u);
        instantiate::instantiate_cases(rec, u);
        setup_and_step::setup_and_step(rec, u);
        arrays::arrays_and_references(rec, u);
        values::values(rec, u);
        fmu_states::fmu_states(rec, u);
        status::status_and_logging(rec, u);
    }
    strings::controller_strings(rec, abi::controller());
    // The sensor unit: the glue-level cases, then its own values.
    let u = abi::sensors();
    handles::handles(rec, u);
    instantiate::instantiate_cases(rec, u);
    setup_and_step::setup_and_step(rec, u);
    arrays::arrays_and_references(rec, u);
    fmu_states::fmu_states(rec, u);
    status::status_and_logging(rec, u);
    sensors::sensor_values(rec, u);
}

pub(super) fn ptr_name(p: Handle) -> &'static str {
    if p.is_null() {
        "NULL"
    } else {
        "non-NULL"
    }
}

/// `fmi2Instantiate` with raw arguments and a recording logger; frees a non-NULL result.
#[allow(clippy::too_many_arguments)]
pub(super) fn instantiate_raw(
    u: &Unit,
    log: &Log,
    name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    with_callbacks: bool,
    with_logger: bool,
) -> Handle {
    let cb = if with_logger {
        log.callbacks()
    } else {
        log.callbacks_without_logger()
    };
    let cbp: *const abi::Callbacks = if with_callbacks { cb } else { ptr::null() };
    // SAFETY: NULL or NUL-terminated strings, NULL or a callback struct inside `log`, which
    // the caller keeps until after the instance is freed.
    unsafe { (u.api.instantiate)(name, fmu_type, guid, ptr::null(), cbp, 0, 1) }
}
