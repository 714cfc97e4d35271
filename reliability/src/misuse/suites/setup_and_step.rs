//! Bad experiment setups, step sizes and times.

use std::ffi::c_int;

use crate::abi::{self, status_name, Unit, ERROR, OK};
use crate::misuse::record::Recorder;
use crate::misuse::states::{in_state, St};

pub(super) fn setup_and_step(rec: &mut Recorder, u: &Unit) {
    type Setup = (c_int, f64, f64, c_int, f64);
    let bad_setups: [(&str, &str, Setup, &str); 5] = [
        (
            "start time NaN",
            "fmi2SetupExperiment(c, F, 0, NaN, F, 0)",
            (0, 0.0, f64::NAN, 0, 0.0),
            "startTime NaN is not finite",
        ),
        (
            "start time inf",
            "fmi2SetupExperiment(c, F, 0, inf, F, 0)",
            (0, 0.0, f64::INFINITY, 0, 0.0),
            "startTime inf is not finite",
        ),
        (
            "stop time before start",
            "fmi2SetupExperiment(c, F, 0, 10, T, 5)",
            (0, 0.0, 10.0, 1, 5.0),
            "before startTime 10",
        ),
        (
            "stop time NaN",
            "fmi2SetupExperiment(c, F, 0, 0, T, NaN)",
            (0, 0.0, 0.0, 1, f64::NAN),
            "stopTime NaN is not finite",
        ),
        (
            "negative tolerance",
            "fmi2SetupExperiment(c, T, -1e-6, 0, F, 0)",
            (1, -1e-6, 0.0, 0, 0.0),
            "tolerance -0.000001 must be finite and > 0",
        ),
    ];
    for (case, call, (td, tol, start, sd, stop), needle) in bad_setups {
        let i = in_state(u, St::Instantiated);
        // SAFETY: scalar arguments only.
        let s = unsafe { (u.api.setup_experiment)(i.c, td, tol, start, sd, stop) };
        rec.status(u, case, call, ERROR, s, &[&i.log], needle);
    }
    let bad_steps: [(&str, &str, f64, f64, &str); 8] = [
        (
            "zero step size",
            "fmi2DoStep(c, 0, 0, F)",
            0.0,
            0.0,
            "communicationStepSize 0 must be finite and > 0",
        ),
        (
            "negative step size",
            "fmi2DoStep(c, 0, -0.02, F)",
            0.0,
            -0.02,
            "communicationStepSize -0.02 must be finite and > 0",
        ),
        (
            "NaN step size",
            "fmi2DoStep(c, 0, NaN, F)",
            0.0,
            f64::NAN,
            "communicationStepSize NaN must be finite and > 0",
        ),
        (
            "infinite step size",
            "fmi2DoStep(c, 0, inf, F)",
            0.0,
            f64::INFINITY,
            "communicationStepSize inf must be finite and > 0",
        ),
        (
            "NaN communication point",
            "fmi2DoStep(c, NaN, 0.02, F)",
            f64::NAN,
            0.02,
            "currentCommunicationPoint NaN is not finite",
        ),
        (
            "time going backwards",
            "fmi2DoStep(c, 0.02, ...); fmi2DoStep(c, 0.0, 0.02, F)",
            -1.0,
            0.02,
            "currentCommunicationPoint 0 does not match the FMU's time 0.02",
        ),
        (
            "time skipping ahead",
            "fmi2DoStep(c, 5.0, 0.02, F) at t = 0",
            5.0,
            0.02,
            "currentCommunicationPoint 5 does not match the FMU's time 0",
        ),
        (
            "step past the stop time",
            "setup(stop 1); fmi2DoStep(c, 0, 2, F)",
            -2.0,
            2.0,
            "passes the stop time 1",
        ),
    ];
    for (case, call, t, h, needle) in bad_steps {
        let i = u.instantiate(case);
        let stop = (t == -2.0).then_some(1.0);
        assert_eq!(i.setup(0.0, stop).max(i.enter()).max(i.exit()), OK);
        let s = if t == -1.0 {
            assert_eq!(i.do_step(0.0, 0.02), OK);
            i.log.clear();
            i.do_step(0.0, h)
        } else if t == -2.0 {
            i.log.clear();
            i.do_step(0.0, h)
        } else {
            i.log.clear();
            i.do_step(t, h)
        };
        rec.status(u, case, call, ERROR, s, &[&i.log], needle);
    }
    // A huge communication step: refused by the plant (it would take 5e10 RK4 steps), taken by
    // the controller (its internal states have closed-form updates).
    let i = in_state(u, St::StepComplete);
    let s = i.do_step(0.0, 1e9);
    if u.id == abi::PLANT {
        rec.status(
            u,
            "huge step size (1e9 s)",
            "fmi2DoStep(c, 0, 1e9, F)",
            abi::DISCARD,
            s,
            &[&i.log],
            "more than the 1e6 one fmi2DoStep may take",
        );
    } else {
        let (so, out) = i.outputs();
        let finite = so == OK && out.iter().all(|x| x.is_finite());
        rec.outcome(
            u,
            "huge step size (1e9 s)",
            "fmi2DoStep(c, 0, 1e9, F); fmi2GetReal(outputs)",
            "fmi2OK, finite outputs",
            &if s == OK && finite {
                "fmi2OK, finite outputs".to_string()
            } else {
                format!("{}, finite: {finite}", status_name(s))
            },
            &[&i.log],
            "",
        );
    }
    // doStep in initialization mode and after terminate (also in the state matrix).
    let i = in_state(u, St::InitializationMode);
    rec.status(
        u,
        "doStep during initialization",
        "fmi2DoStep(c, 0, 0.02, F) in InitializationMode",
        ERROR,
        i.do_step(0.0, 0.02),
        &[&i.log],
        "fmi2DoStep is not allowed in state InitializationMode",
    );
    let i = in_state(u, St::Terminated);
    rec.status(
        u,
        "doStep after terminate",
        "fmi2DoStep(c, t, 0.02, F) in Terminated",
        ERROR,
        i.do_step(0.0, 0.02),
        &[&i.log],
        "fmi2DoStep is not allowed in state Terminated",
    );
    let i = in_state(u, St::Instantiated);
    rec.status(
        u,
        "exit initialization without enter",
        "fmi2ExitInitializationMode(c) in Instantiated",
        ERROR,
        i.exit(),
        &[&i.log],
        "fmi2ExitInitializationMode is not allowed in state Instantiated",
    );
    // Reset out of the Error state gives a working instance again.
    let i = in_state(u, St::Error);
    let s = i.reset();
    let again = i.initialize() == OK && i.do_step(0.0, 0.02) == OK;
    rec.outcome(
        u,
        "reset after an error",
        "fmi2Reset(c) in Error; initialize; fmi2DoStep",
        "fmi2OK, works again",
        if s == OK && again {
            "fmi2OK, works again"
        } else {
            "not recovered"
        },
        &[&i.log],
        "",
    );
}
