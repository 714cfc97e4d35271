//! Bad `fmi2Instantiate` arguments.

use std::ptr;

use super::{instantiate_raw, ptr_name};
use crate::abi::{self, Handle, Log, Unit, ERROR, OK};
use crate::misuse::record::Recorder;

pub(super) fn instantiate_cases(rec: &mut Recorder, u: &Unit) {
    let log = Log::new();
    let name = c"misuse";
    let guid = u.guid.as_ptr();
    let logs: Vec<Box<Log>> = (0..8).map(|_| Log::new()).collect();
    let cases: [(&str, &str, Handle, &str); 8] = [
        (
            "wrong fmuGUID",
            "fmi2Instantiate(name, CS, \"{wrong}\", ...)",
            instantiate_raw(
                u,
                &logs[0],
                name.as_ptr(),
                abi::CO_SIMULATION,
                c"{wrong}".as_ptr(),
                true,
                true,
            ),
            "does not match this binary's instantiation token",
        ),
        (
            "NULL fmuGUID",
            "fmi2Instantiate(name, CS, NULL, ...)",
            instantiate_raw(
                u,
                &logs[1],
                name.as_ptr(),
                abi::CO_SIMULATION,
                ptr::null(),
                true,
                true,
            ),
            "fmuGUID is NULL",
        ),
        (
            "NULL instance name",
            "fmi2Instantiate(NULL, CS, guid, ...)",
            instantiate_raw(
                u,
                &logs[2],
                ptr::null(),
                abi::CO_SIMULATION,
                guid,
                true,
                true,
            ),
            "missing instance name",
        ),
        (
            "empty instance name",
            "fmi2Instantiate(\"\", CS, guid, ...)",
            instantiate_raw(
                u,
                &logs[3],
                c"".as_ptr(),
                abi::CO_SIMULATION,
                guid,
                true,
                true,
            ),
            "missing instance name",
        ),
        (
            "non-UTF-8 instance name",
            "fmi2Instantiate(\"\\xff\\xfe\", CS, guid, ...)",
            instantiate_raw(
                u,
                &logs[4],
                c"\xff\xfe".as_ptr(),
                abi::CO_SIMULATION,
                guid,
                true,
                true,
            ),
            "not valid UTF-8",
        ),
        (
            "Model Exchange requested",
            "fmi2Instantiate(name, fmi2ModelExchange, guid, ...)",
            instantiate_raw(
                u,
                &logs[5],
                name.as_ptr(),
                abi::MODEL_EXCHANGE,
                guid,
                true,
                true,
            ),
            "implements Co-Simulation only",
        ),
        (
            "fmuType out of range",
            "fmi2Instantiate(name, 7, guid, ...)",
            instantiate_raw(u, &logs[6], name.as_ptr(), 7, guid, true, true),
            "invalid fmuType 7",
        ),
        (
            "NULL callback functions",
            "fmi2Instantiate(name, CS, guid, res, NULL, ...)",
            instantiate_raw(
                u,
                &logs[7],
                name.as_ptr(),
                abi::CO_SIMULATION,
                guid,
                false,
                true,
            ),
            "",
        ),
    ];
    for (k, (case, call, c, needle)) in cases.into_iter().enumerate() {
        if !c.is_null() {
            // SAFETY: a live handle of this unit.
            unsafe { (u.api.free_instance)(c) };
        }
        if case == "Model Exchange requested" && u.id == abi::PLANT {
            // The plant implements Model Exchange too: the request must succeed.
            rec.outcome(
                u,
                "Model Exchange requested (supported)",
                call,
                "non-NULL",
                ptr_name(c),
                &[&logs[k]],
                "",
            );
            continue;
        }
        rec.outcome(u, case, call, "NULL", ptr_name(c), &[&logs[k]], needle);
    }
    // A NULL logger is allowed: the instance works and logs nothing.
    let c = instantiate_raw(
        u,
        &log,
        name.as_ptr(),
        abi::CO_SIMULATION,
        guid,
        true,
        false,
    );
    let works = !c.is_null() && {
        let i = u.fake(c);
        let ok =
            i.initialize() == OK && i.do_step(0.0, 0.02) == OK && i.do_step(1.0, 0.02) == ERROR;
        i.free_raw();
        ok
    };
    rec.outcome(
        u,
        "NULL logger (allowed), then an error",
        "fmi2Instantiate(..., {logger = NULL}, ...); fmi2DoStep(c, 1.0, ...)",
        "works, silent",
        if works { "works, silent" } else { "failed" },
        &[&log],
        "",
    );
    // printf directives in the instance name are passed back verbatim.
    let c = instantiate_raw(
        u,
        &log,
        c"%s%n%s%n".as_ptr(),
        abi::CO_SIMULATION,
        guid,
        true,
        true,
    );
    let i = u.fake(c);
    let s = i.do_step(0.0, 0.02);
    let verbatim = log
        .records()
        .last()
        .is_some_and(|r| r.instance == "%s%n%s%n");
    i.free_raw();
    rec.outcome(
        u,
        "printf directives in the instance name",
        "fmi2Instantiate(\"%s%n%s%n\", ...); fmi2DoStep before init",
        "fmi2Error, name verbatim",
        if s == ERROR && verbatim {
            "fmi2Error, name verbatim"
        } else {
            "wrong"
        },
        &[&log],
        "fmi2DoStep is not allowed in state Instantiated",
    );
    // A 1 MB instance name is accepted and passed back to the logger.
    let long = std::ffi::CString::new("n".repeat(1 << 20)).unwrap_or_default();
    let c = instantiate_raw(u, &log, long.as_ptr(), abi::CO_SIMULATION, guid, true, true);
    let i = u.fake(c);
    let s = i.do_step(0.0, 0.02);
    let name_ok = log
        .records()
        .last()
        .is_some_and(|r| r.instance.len() == 1 << 20);
    i.free_raw();
    rec.outcome(
        u,
        "1 MB instance name, then an illegal call",
        "fmi2Instantiate(\"nnn…\", ...); fmi2DoStep before init",
        "fmi2Error, name passed back",
        if s == ERROR && name_ok {
            "fmi2Error, name passed back"
        } else {
            "wrong"
        },
        &[&log],
        "fmi2DoStep is not allowed in state Instantiated",
    );
}
