//! Bad handles: a pointer to a stack variable, another unit's live instance, freed handles and a
//! double free.

use std::ffi::c_void;
use std::ptr;

use crate::abi::{self, Handle, Unit, ERROR, OK};
use crate::misuse::record::Recorder;

pub(super) fn handles(rec: &mut Recorder, u: &Unit) {
    // Every unit's logs that a stray call could reach: the bystander's are checked separately.
    let live = u.instantiate("live");
    assert_eq!(live.initialize(), OK);
    let other = if u.id == abi::PLANT {
        abi::controller()
    } else {
        abi::plant()
    };
    let foreign = other.instantiate("foreign");
    assert_eq!(foreign.initialize(), OK);
    live.log.clear();
    foreign.log.clear();
    let mut stack_value = 0u64;
    let dangling: [(&str, Handle); 5] = [
        ("NULL handle", ptr::null_mut()),
        ("handle 0x1", 1 as Handle),
        ("handle 0xdeadbeef", 0xdead_beef_usize as Handle),
        (
            "pointer to a stack variable",
            (&mut stack_value as *mut u64).cast::<c_void>(),
        ),
        ("all-ones handle", usize::MAX as Handle),
    ];
    for (what, c) in dangling {
        let f = u.fake(c);
        rec.status(
            u,
            &format!("{what} to fmi2DoStep"),
            "fmi2DoStep(c, 0, 0.02, false)",
            ERROR,
            f.do_step(0.0, 0.02),
            &[&live.log, &foreign.log, &f.log],
            "",
        );
        rec.status(
            u,
            &format!("{what} to fmi2GetReal"),
            "fmi2GetReal(c, [output], 1, v)",
            ERROR,
            f.outputs().0,
            &[&live.log, &foreign.log],
            "",
        );
        f.free_raw();
        rec.outcome(
            u,
            &format!("{what} to fmi2FreeInstance"),
            "fmi2FreeInstance(c)",
            "no effect",
            if live.outputs().0 == OK && foreign.outputs().0 == OK {
                "no effect"
            } else {
                "other instances broken"
            },
            &[&live.log, &foreign.log],
            "",
        );
    }
    // A handle of the other unit (a master that mixed up its units).
    let mixed = u.fake(foreign.c);
    rec.status(
        u,
        &format!("handle of a live {} instance", other.id),
        "fmi2DoStep(c_other, 0, 0.02, false)",
        ERROR,
        mixed.do_step(0.0, 0.02),
        &[&live.log, &foreign.log],
        "",
    );
    rec.status(
        u,
        &format!("handle of a live {} instance", other.id),
        "fmi2Terminate(c_other)",
        ERROR,
        mixed.terminate(),
        &[&live.log, &foreign.log],
        "",
    );
    mixed.free_raw();
    rec.outcome(
        u,
        &format!("handle of a live {} instance", other.id),
        "fmi2FreeInstance(c_other)",
        "other unit's instance intact",
        if foreign.outputs().0 == OK && foreign.do_step(0.0, 0.02) == OK {
            "other unit's instance intact"
        } else {
            "other unit's instance broken"
        },
        &[&live.log, &foreign.log],
        "",
    );
    // After free, and a double free.
    let mut gone = u.instantiate("gone");
    assert_eq!(gone.initialize(), OK);
    gone.log.clear();
    gone.free();
    rec.status(
        u,
        "freed handle",
        "fmi2DoStep(freed, 0, 0.02, false)",
        ERROR,
        gone.do_step(0.0, 0.02),
        &[&gone.log, &live.log],
        "",
    );
    rec.status(
        u,
        "freed handle",
        "fmi2GetReal(freed, ...)",
        ERROR,
        gone.outputs().0,
        &[&gone.log, &live.log],
        "",
    );
    gone.free();
    rec.outcome(
        u,
        "double free",
        "fmi2FreeInstance(freed)",
        "no effect",
        if live.do_step(0.0, 0.02) == OK {
            "no effect"
        } else {
            "live instance broken"
        },
        &[&gone.log, &live.log],
        "",
    );
    // A handle freed while a newer instance lives: handles are never reused.
    let mut first = u.instantiate("first");
    first.free();
    let second = u.instantiate("second");
    rec.status(
        u,
        "freed handle, newer instance alive",
        "fmi2EnterInitializationMode(freed)",
        ERROR,
        first.enter(),
        &[&first.log, &second.log],
        "",
    );
}
