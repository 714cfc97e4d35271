//! The FMI 3.0 Co-Simulation state machine, written down here from the standard (section 4.2,
//! independently of the glue's masks): every function in a state where the standard forbids it
//! is `fmi3Error` with "Illegal call sequence: X is not allowed in state Y" logged, and the
//! calls it allows there are not refused by the life cycle.

mod common;

use common::*;
use fmi_glue::fmi2::types::fmi2Status;
use fmi_glue::fmi3::api as api3;

/// States a Co-Simulation instance reaches (no event mode, no clocks).
#[derive(Clone, Copy, Debug)]
enum At {
    Instantiated,
    InitializationMode,
    StepMode,
    Terminated,
    Error,
}

fn instance_at(at: At) -> Master3 {
    let m = Master3::new("seq3");
    match at {
        At::Instantiated => {}
        At::InitializationMode => assert_eq!(m.enter_init(), OK),
        At::StepMode => m.init(0.0, None),
        At::Terminated => {
            m.init(0.0, None);
            assert_eq!(m.terminate(), OK);
        }
        At::Error => {
            m.init(0.0, None);
            assert_eq!(m.step(99.0, 0.1), ERROR);
        }
    }
    m.log.records.lock().unwrap().clear();
    m
}

type Call = fn(&Master3) -> fmi2Status;

/// A plausible call of each function (valid arguments), by C name.
fn calls() -> Vec<(&'static str, Call)> {
    vec![
        ("fmi3EnterInitializationMode", |m| m.enter_init()),
        ("fmi3ExitInitializationMode", |m| m.exit_init()),
        ("fmi3EnterStepMode", |m| {
            // SAFETY: the glue looks `m.c` up in its registry before any use; the function takes
            // nothing else.
            status3(unsafe { api3::enter_step_mode::<Lag>(m.c) })
        }),
        ("fmi3DoStep", |m| m.step(0.0, 0.1)),
        ("fmi3Terminate", |m| m.terminate()),
        ("fmi3GetFloat64", |m| m.get_real(&[vr::X]).0),
        ("fmi3GetInt32", |m| m.get_integer(&[vr::STEPS]).0),
        ("fmi3GetBoolean", |m| m.get_boolean(&[vr::ENABLED]).0),
        ("fmi3GetString", |m| m.get_string(&[vr::LABEL]).0),
        ("fmi3SetFloat64", |m| m.set_real(&[vr::U], &[1.0])),
        ("fmi3GetDirectionalDerivative", |m| {
            let (unknown, known, seed) = ([vr::Y], [vr::U], [1.0]);
            let mut out = [f64::NAN];
            // SAFETY: the glue looks `m.c` up in its registry before any use; every array is a live
            // local of the length passed.
            status3(unsafe {
                api3::get_directional_derivative::<Lag>(
                    m.c,
                    unknown.as_ptr(),
                    1,
                    known.as_ptr(),
                    1,
                    seed.as_ptr(),
                    1,
                    out.as_mut_ptr(),
                    1,
                )
            })
        }),
        ("fmi3GetAdjointDerivative", |m| {
            let (unknown, known, seed) = ([vr::Y], [vr::U], [1.0]);
            let mut out = [f64::NAN];
            // SAFETY: the glue looks `m.c` up in its registry before any use; every array is a live
            // local of the length passed.
            status3(unsafe {
                api3::get_adjoint_derivative::<Lag>(
                    m.c,
                    unknown.as_ptr(),
                    1,
                    known.as_ptr(),
                    1,
                    seed.as_ptr(),
                    1,
                    out.as_mut_ptr(),
                    1,
                )
            })
        }),
        ("fmi3GetFMUState", |m| {
            let mut s = std::ptr::null_mut();
            m.get_fmu_state(&mut s)
        }),
        ("fmi3Reset", |m| m.reset()),
    ]
}

#[test]
fn every_illegal_call_sequence_is_an_error_with_a_logged_message() {
    // (state, calls) the FMI 3.0 Co-Simulation state machine forbids.
    let forbidden: &[(At, &[&str])] = &[
        (
            At::Instantiated,
            &[
                "fmi3ExitInitializationMode",
                "fmi3EnterStepMode",
                "fmi3DoStep",
                "fmi3Terminate",
                "fmi3GetFloat64",
                "fmi3GetInt32",
                "fmi3GetBoolean",
                "fmi3GetString",
                "fmi3GetDirectionalDerivative",
                "fmi3GetAdjointDerivative",
            ],
        ),
        (
            At::InitializationMode,
            &[
                "fmi3EnterInitializationMode",
                "fmi3EnterStepMode",
                "fmi3DoStep",
                "fmi3Terminate",
            ],
        ),
        (
            At::StepMode,
            &[
                "fmi3EnterInitializationMode",
                "fmi3ExitInitializationMode",
                "fmi3EnterStepMode",
            ],
        ),
        (
            At::Terminated,
            &[
                "fmi3EnterInitializationMode",
                "fmi3ExitInitializationMode",
                "fmi3EnterStepMode",
                "fmi3DoStep",
                "fmi3Terminate",
                "fmi3SetFloat64",
            ],
        ),
        (
            At::Error,
            &[
                "fmi3EnterInitializationMode",
                "fmi3ExitInitializationMode",
                "fmi3EnterStepMode",
                "fmi3DoStep",
                "fmi3Terminate",
                "fmi3SetFloat64",
            ],
        ),
    ];
    let table = calls();
    let mut checked = 0;
    for (at, names) in forbidden {
        for name in *names {
            let (_, call) = table.iter().find(|(n, _)| n == name).unwrap();
            let m = instance_at(*at);
            let state = format!("{at:?}");
            assert_eq!(call(&m), ERROR, "{name} in {at:?}");
            let expected = format!("Illegal call sequence: {name} is not allowed in state {state}");
            let errs = m.errors();
            assert!(
                errs.iter().any(|e| e.starts_with(&expected)),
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
    assert_eq!(checked, 29);
}

#[test]
fn allowed_calls_are_not_refused_by_the_life_cycle() {
    let allowed: &[(At, &[&str])] = &[
        (
            At::Instantiated,
            &[
                "fmi3SetFloat64",
                "fmi3EnterInitializationMode",
                "fmi3GetFMUState",
                "fmi3Reset",
            ],
        ),
        (
            At::InitializationMode,
            &[
                "fmi3SetFloat64",
                "fmi3GetFloat64",
                "fmi3GetString",
                "fmi3GetDirectionalDerivative",
                "fmi3ExitInitializationMode",
            ],
        ),
        (
            At::StepMode,
            &[
                "fmi3GetFloat64",
                "fmi3SetFloat64",
                "fmi3GetDirectionalDerivative",
                "fmi3GetAdjointDerivative",
                "fmi3GetFMUState",
                "fmi3DoStep",
                "fmi3Terminate",
            ],
        ),
        (
            At::Terminated,
            &["fmi3GetFloat64", "fmi3GetFMUState", "fmi3Reset"],
        ),
        (At::Error, &["fmi3GetFloat64", "fmi3GetInt32", "fmi3Reset"]),
    ];
    let table = calls();
    for (at, names) in allowed {
        for name in *names {
            let (_, call) = table.iter().find(|(n, _)| n == name).unwrap();
            let m = instance_at(*at);
            assert_eq!(call(&m), OK, "{name} in {at:?}: {:?}", m.messages());
            assert!(!m.logged("Illegal call sequence"), "{name} in {at:?}");
        }
    }
}
