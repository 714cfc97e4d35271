//! Status queries and logging categories.

use std::ffi::{c_char, c_int};
use std::ptr;

use crate::abi::{self, kind, Unit, ERROR};
use crate::misuse::record::Recorder;
use crate::misuse::states::{in_state, St};

pub(super) fn status_and_logging(rec: &mut Recorder, u: &Unit) {
    let a = &u.api;
    let i = in_state(u, St::StepComplete);
    let mut v = 0 as c_int;
    // SAFETY: valid out pointer.
    let s = unsafe { (a.get_status)(i.c, 99, &mut v) };
    rec.status(
        u,
        "invalid status kind",
        "fmi2GetStatus(c, 99, &v)",
        ERROR,
        s,
        &[&i.log],
        "invalid fmi2StatusKind 99",
    );
    let i = in_state(u, St::StepComplete);
    // SAFETY: valid out pointer.
    let s = unsafe { (a.get_status)(i.c, kind::DO_STEP_STATUS, &mut v) };
    rec.status(
        u,
        "status not available (no async steps)",
        "fmi2GetStatus(c, fmi2DoStepStatus, &v)",
        abi::DISCARD,
        s,
        &[&i.log],
        "is not available",
    );
    let i = in_state(u, St::StepComplete);
    // SAFETY: NULL out pointer on purpose.
    let s = unsafe { (a.get_real_status)(i.c, kind::LAST_SUCCESSFUL_TIME, ptr::null_mut()) };
    rec.status(
        u,
        "NULL status value pointer",
        "fmi2GetRealStatus(c, fmi2LastSuccessfulTime, NULL)",
        ERROR,
        s,
        &[&i.log],
        "argument value is NULL",
    );
    let i = in_state(u, St::StepComplete);
    let names = [c"logBogus".as_ptr()];
    // SAFETY: one valid string.
    let s = unsafe { (a.set_debug_logging)(i.c, 1, 1, names.as_ptr()) };
    rec.status(
        u,
        "unknown log category",
        "fmi2SetDebugLogging(c, T, 1, [\"logBogus\"])",
        abi::WARNING,
        s,
        &[&i.log],
        "unknown log categories [\"logBogus\"] ignored",
    );
    let i = in_state(u, St::StepComplete);
    // SAFETY: NULL array with n = 2 on purpose.
    let s = unsafe { (a.set_debug_logging)(i.c, 1, 2, ptr::null()) };
    rec.status(
        u,
        "NULL category array",
        "fmi2SetDebugLogging(c, T, 2, NULL)",
        ERROR,
        s,
        &[&i.log],
        "argument categories[] is NULL (n = 2)",
    );
    let i = in_state(u, St::StepComplete);
    let names = [ptr::null::<c_char>()];
    // SAFETY: one NULL string on purpose.
    let s = unsafe { (a.set_debug_logging)(i.c, 1, 1, names.as_ptr()) };
    rec.status(
        u,
        "NULL category name",
        "fmi2SetDebugLogging(c, T, 1, [NULL])",
        ERROR,
        s,
        &[&i.log],
        "categories[0] is NULL",
    );
}
