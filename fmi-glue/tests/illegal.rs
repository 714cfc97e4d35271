//! Misuse: illegal call sequences, bad pointers, bad value references, bad times. The tests of
//! `both!` run against FMI 2.0 (`::fmi2`) and FMI 3.0 (`::fmi3`); the others against FMI 2.0.

mod common;

use std::ptr;

use common::*;
use fmi_glue::fmi2::api;
use fmi_glue::fmi2::types::*;

/// States an instance can be driven into for the illegal-sequence table.
#[derive(Clone, Copy, Debug)]
enum At {
    Instantiated,
    Initialization,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
}

fn instance_at(at: At) -> Master {
    let m = Master::new("seq");
    match at {
        At::Instantiated => {}
        At::Initialization => assert_eq!(m.enter_init(), OK),
        At::StepComplete => m.init(0.0, None),
        At::StepFailed => {
            m.init(0.0, None);
            assert_eq!(m.set_real(&[vr::U], &[f64::NAN]), OK);
            assert_eq!(m.step(0.0, 0.1), DISCARD);
        }
        At::Terminated => {
            m.init(0.0, None);
            assert_eq!(m.terminate(), OK);
        }
        At::Error => {
            m.init(0.0, None);
            assert_eq!(m.step(99.0, 0.1), ERROR);
        }
    }
    m.clear_log();
    m
}

type Call = fn(&Master) -> fmi2Status;

fn calls() -> Vec<(&'static str, Call)> {
    vec![
        ("fmi2SetupExperiment", |m| m.setup(0.0, None)),
        ("fmi2EnterInitializationMode", |m| m.enter_init()),
        ("fmi2ExitInitializationMode", |m| m.exit_init()),
        ("fmi2DoStep", |m| m.step(0.0, 0.1)),
        ("fmi2Terminate", |m| m.terminate()),
        ("fmi2GetReal", |m| m.get_real(&[vr::X]).0),
        ("fmi2GetString", |m| m.get_string(&[vr::LABEL]).0),
        ("fmi2SetReal", |m| m.set_real(&[vr::U], &[1.0])),
        ("fmi2SetInteger", |m| m.set_integer(&[vr::MODE], &[1])),
        ("fmi2SetBoolean", |m| m.set_boolean(&[vr::ENABLED], &[1])),
        ("fmi2SetString", |m| m.set_string(&[vr::LABEL], &["x"])),
        // SAFETY: the glue looks the handle up in its registry before any use; cancel_step takes
        // nothing else.
        ("fmi2CancelStep", |m| unsafe {
            api::cancel_step::<Lag>(m.c)
        }),
        ("fmi2GetRealStatus", |m| {
            m.real_status(fmi2LastSuccessfulTime).0
        }),
        ("fmi2GetDirectionalDerivative", |m| {
            let (u, k, s) = ([vr::Y], [vr::U], [1.0]);
            let mut o = [0.0];
            // SAFETY: the glue looks the handle up in its registry before any use; each array is a
            // live local of the length passed.
            unsafe {
                api::get_directional_derivative::<Lag>(
                    m.c,
                    u.as_ptr(),
                    1,
                    k.as_ptr(),
                    1,
                    s.as_ptr(),
                    o.as_mut_ptr(),
                )
            }
        }),
    ]
}

#[test]
fn every_illegal_call_sequence_is_an_error_with_a_logged_message() {
    // (state, call) pairs the FMI 2.0 Co-Simulation state machine forbids.
    let forbidden: &[(At, &[&str])] = &[
        (
            At::Instantiated,
            &[
                "fmi2ExitInitializationMode",
                "fmi2DoStep",
                "fmi2Terminate",
                "fmi2GetReal",
                "fmi2GetString",
                "fmi2CancelStep",
                "fmi2GetRealStatus",
                "fmi2GetDirectionalDerivative",
            ],
        ),
        (
            At::Initialization,
            &[
                "fmi2SetupExperiment",
                "fmi2EnterInitializationMode",
                "fmi2DoStep",
                "fmi2Terminate",
                "fmi2CancelStep",
                "fmi2GetRealStatus",
            ],
        ),
        (
            At::StepComplete,
            &[
                "fmi2SetupExperiment",
                "fmi2EnterInitializationMode",
                "fmi2ExitInitializationMode",
                "fmi2CancelStep",
            ],
        ),
        (
            At::StepFailed,
            &[
                "fmi2SetupExperiment",
                "fmi2EnterInitializationMode",
                "fmi2ExitInitializationMode",
                "fmi2DoStep",
                "fmi2SetReal",
                "fmi2SetInteger",
                "fmi2SetBoolean",
                "fmi2SetString",
                "fmi2CancelStep",
            ],
        ),
        (
            At::Terminated,
            &[
                "fmi2SetupExperiment",
                "fmi2EnterInitializationMode",
                "fmi2ExitInitializationMode",
                "fmi2DoStep",
                "fmi2Terminate",
                "fmi2SetReal",
                "fmi2SetString",
                "fmi2CancelStep",
            ],
        ),
        (
            At::Error,
            &[
                "fmi2SetupExperiment",
                "fmi2EnterInitializationMode",
                "fmi2ExitInitializationMode",
                "fmi2DoStep",
                "fmi2Terminate",
                "fmi2SetReal",
                "fmi2SetBoolean",
                "fmi2CancelStep",
                "fmi2GetRealStatus",
            ],
        ),
    ];
    let table = calls();
    let mut checked = 0;
    for (at, names) in forbidden {
        for name in *names {
            let (_, call) = table.iter().find(|(n, _)| n == name).unwrap();
            let m = instance_at(*at);
            let state = match at {
                At::Initialization => "InitializationMode".to_string(),
                other => format!("{other:?}"),
            };
            assert_eq!(call(&m), ERROR, "{name} in {at:?}");
            let expected = format!("Illegal call sequence: {name} is not allowed in state {state}");
            let errs = m.errors();
            // The message goes on with the variables asked for (getters) and the states the
            // standard allows the call in.
            assert!(
                errs.iter()
                    .any(|e| e.starts_with(&expected) && e.contains("; the standard allows it in ")),
                "{name} in {at:?}: expected {expected:?}, got {errs:?}"
            );
            // The instance is now in the Error state; Reset brings it back.
            assert_eq!(m.step(0.0, 0.1), ERROR);
            assert!(m.logged("not allowed in state Error"));
            assert_eq!(m.reset(), OK);
            m.init(0.0, None);
            assert_eq!(m.step(0.0, 0.1), OK);
            checked += 1;
        }
    }
    assert!(checked >= 40, "{checked}");
}

#[test]
fn allowed_calls_in_special_states() {
    // Getters work after an error (for debugging) and after terminate.
    let m = instance_at(At::Error);
    assert_eq!(m.get_real(&[vr::X]).0, OK);
    assert_eq!(m.get_string(&[vr::LABEL]).0, OK);
    let m = instance_at(At::Terminated);
    assert_eq!(m.get_real(&[vr::X]).0, OK);
    assert_eq!(m.reset(), OK);
    // Parameters and inputs before initialization.
    let m = instance_at(At::Instantiated);
    assert_eq!(
        m.set_real(&[vr::U, vr::TAU, vr::X0, vr::K], &[1.0, 2.0, 3.0, 4.0]),
        OK
    );
    assert_eq!(m.set_string(&[vr::LABEL], &["a"]), OK);
    assert_eq!(m.set_integer(&[vr::MODE], &[2]), OK);
}

#[test]
fn null_foreign_and_freed_component_pointers_are_rejected() {
    let mut local = 0u64;
    let foreign = &mut local as *mut u64 as fmi2Component;
    let odd = 0x1234_5678usize as fmi2Component;
    for c in [ptr::null_mut(), foreign, odd] {
        let x = [0u32];
        let mut v = [0.0];
        // SAFETY: the glue looks the handle up in its registry before any use, so NULL, a stack
        // address and an arbitrary number are only refused; `x` and `v` are live one-element
        // arrays.
        unsafe {
            assert_eq!(api::do_step::<Lag>(c, 0.0, 0.1, 0), ERROR);
            assert_eq!(api::enter_initialization_mode::<Lag>(c), ERROR);
            assert_eq!(
                api::get_real::<Lag>(c, x.as_ptr(), 1, v.as_mut_ptr()),
                ERROR
            );
            assert_eq!(api::reset::<Lag>(c), ERROR);
            assert_eq!(
                api::set_debug_logging::<Lag>(c, fmi2True, 0, ptr::null()),
                ERROR
            );
            api::free_instance::<Lag>(c); // ignored, no crash
        }
    }
    assert_eq!(local, 0, "the foreign pointer was never written through");

    // A freed instance is rejected, even after other instances were created.
    let m = Master::new("freed");
    m.init(0.0, None);
    let stale = m.c;
    m.free();
    m.clear_log();
    let _others: Vec<Master> = (0..8).map(|i| Master::new(&format!("o{i}"))).collect();
    // SAFETY: the glue looks the handle up in its registry before any use: a freed handle is no
    // longer in it and is refused without being dereferenced.
    unsafe {
        assert_eq!(api::do_step::<Lag>(stale, 0.0, 0.1, 0), ERROR);
        assert_eq!(api::terminate::<Lag>(stale), ERROR);
        api::free_instance::<Lag>(stale); // double free is harmless
    }
    assert!(
        m.records().is_empty(),
        "nothing is logged for a dead instance"
    );

    // A handle this thread has just used (its lookup is cached) and another thread then frees
    // is rejected here too.
    let m = Master::new("freed_elsewhere");
    m.init(0.0, None);
    // SAFETY: `m.c` is a live instance of `Lag`; the other arguments are plain numbers.
    unsafe {
        assert_eq!(api::do_step::<Lag>(m.c, 0.0, 0.1, 0), OK);
    }
    let handle = m.c as usize;
    // SAFETY: free_instance only removes a registered handle (any value is accepted) and the
    // registry is shared by all threads.
    std::thread::spawn(move || unsafe { api::free_instance::<Lag>(handle as fmi2Component) })
        .join()
        .unwrap();
    // SAFETY: the glue looks the handle up in its registry before any use: the handle freed on the
    // other thread is refused without being dereferenced.
    unsafe {
        assert_eq!(api::do_step::<Lag>(m.c, 0.1, 0.1, 0), ERROR);
    }

    // A handle of one model type is not accepted by another model's functions.
    let m = Master::new("typed");
    // SAFETY: the glue looks the handle up in its registry before any use, which also records the
    // model type: a `Lag` handle is refused by `Other`'s functions.
    unsafe {
        assert_eq!(api::enter_initialization_mode::<Other>(m.c), ERROR);
        api::free_instance::<Other>(m.c); // not freed: wrong type
    }
    assert_eq!(m.enter_init(), OK, "still alive after a wrong-type free");
}

#[test]
fn many_live_instances_each_reach_their_own_and_freed_ones_none() {
    // More live instances than the glue's lock-free table of handles has slots (64), so that
    // handles share slots: every call must reach its own instance (through the table or the
    // registry), and a freed handle must be refused whichever handle took its slot since.
    let masters: Vec<Master> = (0..150).map(|i| Master::new(&format!("m{i}"))).collect();
    for (k, m) in masters.iter().enumerate().rev() {
        m.init(0.0, None);
        assert_eq!(m.set_real(&[vr::U], &[k as f64]), OK, "instance {k}");
    }
    for (k, m) in masters.iter().enumerate() {
        if k % 3 == 0 {
            m.free();
        }
    }
    let _newer: Vec<Master> = (0..70).map(|i| Master::new(&format!("n{i}"))).collect();
    for round in 0..2 {
        for (k, m) in masters.iter().enumerate() {
            let (status, u) = m.get_real(&[vr::U]);
            if k % 3 == 0 {
                assert_eq!(status, ERROR, "freed instance {k}, round {round}");
            } else {
                assert_eq!(
                    (status, u),
                    (OK, vec![k as f64]),
                    "instance {k}, round {round}"
                );
            }
        }
    }
}

#[test]
fn null_value_and_reference_arrays() {
    let m = instance_at(At::StepComplete);
    let vrs = [vr::X];
    let mut out = [0.0];
    // SAFETY: the glue looks the handle up in its registry before any use; the NULL `vr` is refused
    // before use and `out` is a live one-element array.
    unsafe {
        assert_eq!(
            api::get_real::<Lag>(m.c, ptr::null(), 1, out.as_mut_ptr()),
            ERROR
        );
    }
    assert!(
        m.logged("argument vr[] is NULL (n = 1)"),
        "{:?}",
        m.messages()
    );
    let m = instance_at(At::StepComplete);
    // SAFETY: the glue looks the handle up in its registry before any use; `vrs` is a live
    // one-element array and the NULL value array is refused before use.
    unsafe {
        assert_eq!(
            api::get_real::<Lag>(m.c, vrs.as_ptr(), 1, ptr::null_mut()),
            ERROR
        );
    }
    assert!(m.logged("argument value[] is NULL"));
    let m = instance_at(At::StepComplete);
    // SAFETY: the glue looks the handle up in its registry before any use; `vrs` is a live
    // one-element array and the NULL value array is refused before use.
    unsafe {
        assert_eq!(
            api::set_real::<Lag>(m.c, vrs.as_ptr(), 1, ptr::null()),
            ERROR
        );
    }
    let m = instance_at(At::StepComplete);
    let s = [ptr::null()];
    // SAFETY: the glue looks the handle up in its registry before any use; the one-element array of
    // strings is live and its NULL entry is refused before use.
    unsafe {
        assert_eq!(
            api::set_string::<Lag>(m.c, [vr::LABEL].as_ptr(), 1, s.as_ptr()),
            ERROR
        );
    }
    let m = instance_at(At::StepComplete);
    // SAFETY: the glue looks the handle up in its registry before any use; the NULL state pointer
    // is refused before use.
    unsafe {
        assert_eq!(api::get_fmu_state::<Lag>(m.c, ptr::null_mut()), ERROR);
    }
    let m = instance_at(At::StepComplete);
    // SAFETY: the glue looks the handle up in its registry before any use; the NULL value pointer
    // is refused before use.
    unsafe {
        assert_eq!(
            api::get_real_status::<Lag>(m.c, fmi2LastSuccessfulTime, ptr::null_mut()),
            ERROR
        );
    }
    let m = instance_at(At::StepComplete);
    // SAFETY: `add(1)` stays inside `buf`; the glue refuses the misaligned pointer before writing
    // through it, and looks `m.c` up in its registry.
    unsafe {
        // Misaligned value array.
        let mut buf = [0u8; 16];
        let p = buf.as_mut_ptr().add(1) as *mut f64;
        assert_eq!(api::get_real::<Lag>(m.c, vrs.as_ptr(), 1, p), ERROR);
    }
    assert!(m.logged("misaligned"));
}

fn unknown_and_wrongly_typed_value_references<M: Fmi>() {
    let m = stepping::<M>();
    assert_eq!(m.get_real(&[vr::X, 999]).0, ERROR);
    assert!(
        m.logged(&format!("{}: unknown value reference 999", M::GET_REAL)),
        "{:?}",
        m.messages()
    );
    let m = stepping::<M>();
    assert_eq!(m.get_integer(&[vr::U]).0, ERROR);
    // Each version names the types as its standard does.
    let (real, integer) = if M::VERSION == "3.0" {
        ("Float64", "Int32")
    } else {
        ("Real", "Integer")
    };
    assert!(
        m.logged(&format!(
            "value reference 1 is the {real} variable \"u\", not of type {integer}"
        )),
        "{:?}",
        m.messages()
    );
    let m = stepping::<M>();
    assert_eq!(m.set_string(&[vr::TAU], &["1"]), ERROR);
    assert!(m.logged("not of type String"));
}

/// A request of many values is checked in one walk, but reports what a value-by-value loop
/// would: the first failure in request order, with the values before it applied.
fn a_many_value_request_reports_its_first_failure<M: Fmi>() {
    // A model rejection before an unknown value reference is the one reported ...
    let m = M::new("instantiated");
    assert_eq!(m.set_real(&[vr::TAU, 999], &[-1.0, 1.0]), ERROR);
    assert!(m.logged("tau must be > 0, got -1"), "{:?}", m.messages());
    assert!(
        !m.logged("unknown value reference 999"),
        "{:?}",
        m.messages()
    );
    // ... and after one, the unknown reference is.
    let m = M::new("instantiated");
    assert_eq!(m.set_real(&[999, vr::TAU], &[1.0, -1.0]), ERROR);
    assert!(
        m.logged("unknown value reference 999"),
        "{:?}",
        m.messages()
    );
    assert!(!m.logged("tau must be > 0"), "{:?}", m.messages());
    // The values before a refused one are set, those after it are not.
    let m = stepping::<M>();
    assert_eq!(
        m.set_real(&[vr::K, vr::TAU, vr::U], &[7.0, 1.0, 9.0]),
        ERROR
    );
    assert!(
        m.logged("\"tau\" (causality parameter"),
        "{:?}",
        m.messages()
    );
    assert_eq!(m.real(vr::K), 7.0);
    assert_ne!(m.real(vr::U), 9.0);
    // Reads: the wrongly typed reference in the middle is named, whatever follows it.
    let m = stepping::<M>();
    assert_eq!(m.get_real(&[vr::X, vr::MODE, 999]).0, ERROR);
    assert!(m.logged("not of type"), "{:?}", m.messages());
    assert!(
        !m.logged("unknown value reference 999"),
        "{:?}",
        m.messages()
    );
    // And a request that passes reads every value as single reads do.
    let m = stepping::<M>();
    let many = [vr::X, vr::Y, vr::U, vr::K, vr::TAU, vr::X0, vr::RATE];
    let (status, values) = m.get_real(&many);
    assert_eq!(status, OK);
    for (&r, v) in many.iter().zip(values) {
        assert_eq!(v.to_bits(), m.real(r).to_bits(), "value reference {r}");
    }
}

fn settability_is_enforced_from_the_table<M: Fmi>() {
    // Outputs: never (initial calculated).
    let m = M::new("instantiated");
    assert_eq!(m.set_real(&[vr::X], &[1.0]), ERROR);
    assert!(m.logged("\"x\" (causality output"), "{:?}", m.messages());
    let m = stepping::<M>();
    assert_eq!(m.set_real(&[vr::Y], &[1.0]), ERROR);
    // Independent variable and calculated parameter: never.
    let m = M::new("instantiated");
    assert_eq!(m.set_real(&[vr::TIME], &[1.0]), ERROR);
    let m = M::new("instantiated");
    assert_eq!(m.set_real(&[vr::RATE], &[1.0]), ERROR);
    // Fixed parameters: before and in initialization (initial exact), not after.
    let m = initializing::<M>();
    assert_eq!(m.set_real(&[vr::TAU], &[1.0]), OK);
    assert_eq!(m.set_string(&[vr::LABEL], &["init"]), OK);
    let m = stepping::<M>();
    assert_eq!(m.set_real(&[vr::TAU], &[1.0]), ERROR);
    assert!(m.logged("after initialization (only inputs and tunable parameters can be set)"));
    let m = stepping::<M>();
    assert_eq!(m.set_string(&[vr::LABEL], &["late"]), ERROR);
    // Tunable parameters and inputs: also while stepping.
    let m = stepping::<M>();
    assert_eq!(m.set_real(&[vr::K, vr::U], &[1.0, 2.0]), OK);
    assert_eq!(m.set_integer(&[vr::MODE], &[1]), OK);
}

fn model_rejections_become_errors<M: Fmi>() {
    let m = M::new("instantiated");
    assert_eq!(m.set_real(&[vr::TAU], &[-1.0]), ERROR);
    assert!(
        m.logged("value reference 3 (\"tau\"): tau must be > 0, got -1"),
        "{:?}",
        m.messages()
    );
    let m = stepping::<M>();
    assert_eq!(m.set_integer(&[vr::MODE], &[4]), OK);
    assert_eq!(m.step(0.0, 0.1), ERROR);
    assert!(m.logged(&format!("{}DoStep: mode 4 is a model error", M::PREFIX)));
}

fn a_panic_in_the_model_becomes_fatal<M: Fmi>() {
    let m = stepping::<M>();
    assert_eq!(m.set_integer(&[vr::MODE], &[3]), OK);
    assert_eq!(m.step(0.0, 0.1), FATAL);
    assert!(
        m.logged(&format!(
            "{}DoStep: panic: deliberate panic in do_step",
            M::PREFIX
        )),
        "{:?}",
        m.messages()
    );
    // Fatal: nothing but FreeInstance.
    assert_eq!(m.get_real(&[vr::X]).0, ERROR);
    assert!(m.logged("not allowed in state Fatal"));
    assert_eq!(m.reset(), ERROR);
    m.free();
}

fn do_step_time_checks<M: Fmi>() {
    let m = stepping::<M>();
    assert_eq!(m.step(0.5, 0.1), ERROR);
    assert!(
        m.logged("currentCommunicationPoint 0.5 does not match the FMU's time 0"),
        "{:?}",
        m.messages()
    );
    // Round-off is tolerated.
    let m = stepping::<M>();
    assert_eq!(m.step(1e-13, 0.1), OK);
    assert_eq!(m.step(0.1 - 1e-13, 0.1), OK);
    // ... but not a repeated step.
    assert_eq!(m.step(0.1, 0.1), ERROR);
    for (h, what) in [
        (-0.1, "-0.1"),
        (0.0, "0"),
        (f64::NAN, "NaN"),
        (f64::INFINITY, "inf"),
    ] {
        let m = stepping::<M>();
        assert_eq!(m.step(0.0, h), ERROR, "h = {h}");
        assert!(
            m.logged(&format!(
                "communicationStepSize {what} must be finite and > 0"
            )),
            "{:?}",
            m.messages()
        );
    }
    let m = stepping::<M>();
    assert_eq!(m.step(f64::NAN, 0.1), ERROR);
}

fn stop_time_is_enforced<M: Fmi>() {
    let m = M::new("stop");
    m.init(0.0, Some(0.25));
    assert_eq!(m.step(0.0, 0.1), OK);
    assert_eq!(m.step(0.1, 0.1), OK);
    assert_eq!(m.step(0.2, 0.1), ERROR);
    assert!(m.logged("passes the stop time 0.25"));
    let m = M::new("stop2");
    m.init(0.0, Some(0.3));
    for n in 0..3 {
        assert_eq!(
            m.step(n as f64 * 0.1, 0.1),
            OK,
            "0.1+0.1+0.1 > 0.3 by round-off is fine"
        );
    }
}

#[test]
fn setup_experiment_checks() {
    let m = instance_at(At::Instantiated);
    assert_eq!(m.setup(f64::NAN, None), ERROR);
    let m = instance_at(At::Instantiated);
    assert_eq!(m.setup(1.0, Some(0.5)), ERROR);
    assert!(m.logged("before startTime"));
    let m = instance_at(At::Instantiated);
    // SAFETY: the glue looks the handle up in its registry before any use; the other arguments are
    // plain numbers.
    let s = unsafe { api::setup_experiment::<Lag>(m.c, fmi2True, -1.0, 0.0, fmi2False, 0.0) };
    assert_eq!(s, ERROR);
}

#[test]
fn instantiate_failures() {
    let log = Log::default();
    let cb = callbacks(&log);
    let g = token();
    let name = c"inst".as_ptr();
    let call = |name: fmi2String,
                ty: i32,
                guid: fmi2String,
                // SAFETY: the name, token and callbacks are NULL or live (a CString, a literal, a
                // local struct) during the call; the glue checks each for NULL before reading it.
                functions: *const fmi2CallbackFunctions| unsafe {
        api::instantiate::<Lag>(name, ty, guid, ptr::null(), functions, fmi2False, fmi2False)
    };
    let last = || {
        log.records
            .lock()
            .unwrap()
            .last()
            .cloned()
            .map(|r| r.message)
    };

    assert!(call(name, fmi2CoSimulation, g.as_ptr(), ptr::null()).is_null());
    assert!(call(ptr::null(), fmi2CoSimulation, g.as_ptr(), &cb).is_null());
    assert!(last().unwrap().contains("missing instance name"));
    assert!(call(c"".as_ptr(), fmi2CoSimulation, g.as_ptr(), &cb).is_null());
    assert!(call(name, fmi2ModelExchange, g.as_ptr(), &cb).is_null());
    assert!(last().unwrap().contains("Co-Simulation only"));
    assert!(call(name, 7, g.as_ptr(), &cb).is_null());
    assert!(last().unwrap().contains("invalid fmuType 7"));
    assert!(call(name, fmi2CoSimulation, ptr::null(), &cb).is_null());
    assert!(last().unwrap().contains("fmuGUID is NULL"));
    let wrong = c"{00000000-0000-0000-0000-000000000000}";
    assert!(call(name, fmi2CoSimulation, wrong.as_ptr(), &cb).is_null());
    assert!(last()
        .unwrap()
        .contains("does not match this binary's instantiation token"));
    // Errors are logged with status fmi2Error and category logStatusError although loggingOn
    // was false.
    let recs = log.records.lock().unwrap().clone();
    assert!(recs
        .iter()
        .all(|r| r.status == 3 && r.category == "logStatusError"));
    assert!(recs.iter().all(|r| r.format == "%s"));
}

fn fmu_state_handle_checks<M: Fmi>() {
    let m = stepping::<M>();
    let bogus = 0xdead_0000usize as *mut std::ffi::c_void;
    assert_eq!(m.set_fmu_state(bogus), ERROR);
    let m = stepping::<M>();
    let mut s = bogus;
    assert_eq!(
        m.get_fmu_state(&mut s),
        ERROR,
        "*state must be NULL or ours"
    );
    let m = stepping::<M>();
    let mut s = bogus;
    assert_eq!(m.free_fmu_state(&mut s), ERROR);
    // A state of one instance is not usable by another.
    let a = stepping::<M>();
    let b = stepping::<M>();
    let mut sa: *mut std::ffi::c_void = ptr::null_mut();
    assert_eq!(a.get_fmu_state(&mut sa), OK);
    assert_eq!(b.set_fmu_state(sa), ERROR);
    // Freeing the instance frees its states; the handle dies with it.
    a.free();
    assert_eq!(a.set_fmu_state(sa), ERROR);
}

#[test]
fn status_queries() {
    let m = instance_at(At::StepComplete);
    let mut st = fmi2Status::OK;
    // SAFETY: the glue looks the handle up in its registry before any use; `st` and the other out
    // values are live locals.
    unsafe {
        assert_eq!(
            api::get_status::<Lag>(m.c, fmi2DoStepStatus, &mut st),
            DISCARD
        );
        let mut i = 0;
        assert_eq!(
            api::get_integer_status::<Lag>(m.c, fmi2DoStepStatus, &mut i),
            DISCARD
        );
        let mut s: fmi2String = ptr::null();
        assert_eq!(
            api::get_string_status::<Lag>(m.c, fmi2PendingStatus, &mut s),
            DISCARD
        );
        let mut r = 0.0;
        assert_eq!(
            api::get_real_status::<Lag>(m.c, fmi2Terminated, &mut r),
            DISCARD
        );
    }
    assert_eq!(m.boolean_status(fmi2Terminated), (OK, fmi2False));
    assert_eq!(m.real_status(fmi2LastSuccessfulTime), (OK, 0.0));
    // Discard does not change the state.
    assert_eq!(m.step(0.0, 0.1), OK);
    // An invalid kind is an error.
    assert_eq!(m.real_status(17).0, ERROR);
    assert!(m.logged("invalid fmi2StatusKind 17"));
}

#[test]
fn unsupported_derivative_functions() {
    let m = instance_at(At::StepComplete);
    // SAFETY: the glue looks the handle up in its registry before any use; the arrays are never
    // read (the function is refused).
    let s = unsafe {
        api::set_real_input_derivatives::<Lag>(m.c, ptr::null(), 0, ptr::null(), ptr::null())
    };
    assert_eq!(s, ERROR);
    assert!(m.logged("canInterpolateInputs"));
    let m = instance_at(At::StepComplete);
    // SAFETY: the glue looks the handle up in its registry before any use; the arrays are never
    // touched (the function is refused).
    let s = unsafe {
        api::get_real_output_derivatives::<Lag>(m.c, ptr::null(), 0, ptr::null(), ptr::null_mut())
    };
    assert_eq!(s, ERROR);
    assert!(m.logged("maxOutputDerivativeOrder"));
}

#[test]
fn capabilities_are_enforced() {
    // `Other` declares no optional capabilities.
    let log = Log::default();
    let cb = callbacks(&log);
    let g = std::ffi::CString::new(<Other as fmi_glue::CoSimModel>::INSTANTIATION_TOKEN.as_str())
        .unwrap();
    // SAFETY: the name literal, the token CString and `cb` (built on `log`, which outlives the
    // instance) are live; the glue copies the callback struct.
    let c = unsafe {
        api::instantiate::<Other>(
            c"o".as_ptr(),
            fmi2CoSimulation,
            g.as_ptr(),
            ptr::null(),
            &cb,
            fmi2False,
            fmi2False,
        )
    };
    assert!(!c.is_null());
    // SAFETY: `c` is a live instance of `Other` until the free below; every pointer passed is a
    // live local.
    unsafe {
        assert_eq!(api::enter_initialization_mode::<Other>(c), OK);
        assert_eq!(api::exit_initialization_mode::<Other>(c), OK);
        assert_eq!(api::do_step::<Other>(c, 0.0, 0.1, 0), OK);
        assert_eq!(api::do_step::<Other>(c, 0.1, 0.2, 0), ERROR);
    }
    let msgs: Vec<String> = log
        .records
        .lock()
        .unwrap()
        .iter()
        .map(|r| r.message.clone())
        .collect();
    assert!(
        msgs.iter()
            .any(|m| m.contains("cannot handle variable communication step sizes")),
        "{msgs:?}"
    );
    // SAFETY: `c` is a live instance of `Other` until the free at the end; `s` and `size` are live
    // locals.
    unsafe {
        assert_eq!(api::reset::<Other>(c), OK);
        let mut s: fmi2FMUstate = ptr::null_mut();
        assert_eq!(api::get_fmu_state::<Other>(c, &mut s), ERROR);
        assert_eq!(api::reset::<Other>(c), OK);
        let mut size = 0;
        assert_eq!(
            api::serialized_fmu_state_size::<Other>(c, s, &mut size),
            ERROR
        );
        api::free_instance::<Other>(c);
    }
    let msgs: Vec<String> = log
        .records
        .lock()
        .unwrap()
        .iter()
        .map(|r| r.message.clone())
        .collect();
    assert!(msgs.iter().any(|m| m.contains("canGetAndSetFMUstate")));
    assert!(msgs.iter().any(|m| m.contains("canSerializeFMUstate")));
}

/// Deterministic xorshift, so the random walk is reproducible.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[self.below(xs.len() as u64) as usize]
    }
}

/// A random walk of calls (valid and invalid, with good and bad arguments) against the test's
/// own model of the FMI 2.0 state machine: a call the state machine forbids must return
/// fmi2Error; every status moves the tracked state as the standard says; nothing crashes, and at
/// the end a Reset (unless Fatal) gives a working instance.
#[test]
fn random_call_sequences_follow_the_state_machine() {
    use fmi_glue::fmi2::{Fmi2Function as F, ModelState as S};
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for walk in 0..20 {
        let m = Master::with_logging(&format!("walk{walk}"), false);
        let mut state = S::Instantiated;
        // Saved FMU states with the tracked (state, time, start time) at the time of saving.
        let mut saved: Vec<(fmi2FMUstate, S, f64, f64)> = Vec::new();
        let mut time = 0.0;
        let mut start = 0.0;
        let mut trace = Vec::new();
        for _ in 0..300 {
            let before = state;
            let mut step_end = None;
            let mut setup_start = None;
            // Bias the walk towards progress so that every state is visited often.
            let op = match (state, rng.below(3)) {
                (S::Error, 0) => 5,
                (S::Instantiated, 0) => 1,
                (S::InitializationMode, 0) => 2,
                (S::StepComplete, 0) => 3,
                _ => rng.below(14),
            };
            let (f, status) = match op {
                0 => {
                    let t0 = rng.pick(&[0.0, 1.0, f64::NAN]);
                    setup_start = Some(t0);
                    (F::SetupExperiment, m.setup(t0, None))
                }
                1 => (F::EnterInitializationMode, m.enter_init()),
                2 => (F::ExitInitializationMode, m.exit_init()),
                3 => {
                    let t = rng.pick(&[time, time, time, time, time + 1.0]);
                    let h = rng.pick(&[0.1, 0.1, 0.1, 0.1, 0.1, 0.1, -1.0, f64::NAN]);
                    step_end = Some(t + h);
                    (F::DoStep, m.step(t, h))
                }
                4 => (F::Terminate, m.terminate()),
                5 => (F::Reset, m.reset()),
                6 => {
                    let r = rng.pick(&[vr::U, vr::U, vr::K, vr::TAU, vr::X, 99]);
                    let v = rng.pick(&[1.0, 1.0, -1.0, f64::NAN, 0.5]);
                    (F::SetReal, m.set_real(&[r], &[v]))
                }
                7 => {
                    let r = rng.below(13) as u32;
                    (F::GetReal, m.get_real(&[r]).0)
                }
                8 => {
                    let v = rng.pick(&[1, 1, 1, 1, 2, 4, 9]);
                    (F::SetInteger, m.set_integer(&[vr::MODE], &[v]))
                }
                9 => (F::GetString, m.get_string(&[vr::LABEL]).0),
                10 => {
                    let mut s: fmi2FMUstate = ptr::null_mut();
                    let st = m.get_fmu_state(&mut s);
                    if st == OK {
                        saved.push((s, before, time, start));
                    }
                    (F::GetFMUstate, st)
                }
                11 if !saved.is_empty() => {
                    let (s, snap_state, snap_time, snap_start) =
                        saved[rng.below(saved.len() as u64) as usize];
                    let st = m.set_fmu_state(s);
                    if st == OK {
                        state = snap_state;
                        time = snap_time;
                        start = snap_start;
                    }
                    (F::SetFMUstate, st)
                }
                12 => (F::GetRealStatus, m.real_status(fmi2LastSuccessfulTime).0),
                // SAFETY: the glue looks the handle up in its registry before any use; cancel_step
                // takes nothing else.
                _ => (F::CancelStep, unsafe { api::cancel_step::<Lag>(m.c) }),
            };
            trace.push(format!("{} in {before:?} -> {status:?}", f.name()));
            if std::env::var_os("WALK_STATS").is_some() {
                eprintln!(
                    "STAT {:?} {} {}",
                    before,
                    f.name(),
                    f.allowed().contains(before)
                );
            }
            if !f.allowed().contains(before) {
                assert_eq!(
                    status,
                    ERROR,
                    "{} in {before:?} must fail; trace: {:#?}",
                    f.name(),
                    &trace[trace.len().saturating_sub(8)..]
                );
            }
            // Transitions of the standard's state machine.
            match status {
                fmi2Status::Fatal => state = S::Fatal,
                fmi2Status::Error if state != S::Fatal => state = S::Error,
                fmi2Status::OK | fmi2Status::Warning => match f {
                    F::SetupExperiment => start = setup_start.unwrap_or(0.0),
                    F::EnterInitializationMode => {
                        state = S::InitializationMode;
                        time = start;
                    }
                    F::ExitInitializationMode => state = S::StepComplete,
                    F::DoStep => {
                        state = S::StepComplete;
                        time = step_end.unwrap_or(time);
                    }
                    F::Terminate => state = S::Terminated,
                    F::Reset => {
                        state = S::Instantiated;
                        time = 0.0;
                        start = 0.0;
                    }
                    _ => {}
                },
                fmi2Status::Discard if f == F::DoStep => state = S::StepFailed,
                _ => {}
            }
            if state == S::Fatal {
                break;
            }
        }
        if state != S::Fatal {
            assert_eq!(m.reset(), OK);
            assert_eq!(m.set_integer(&[vr::MODE], &[1]), OK);
            m.init(0.0, None);
            assert_eq!(m.step(0.0, 0.1), OK, "{:?}", m.errors().last());
        }
    }
}

both!(
    unknown_and_wrongly_typed_value_references,
    a_many_value_request_reports_its_first_failure,
    settability_is_enforced_from_the_table,
    model_rejections_become_errors,
    a_panic_in_the_model_becomes_fatal,
    do_step_time_checks,
    stop_time_is_enforced,
    fmu_state_handle_checks,
);
