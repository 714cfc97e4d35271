//! The FMI 2.0 callbacks outlive the instance: a unit that keeps the `fmi2CallbackFunctions`
//! pointer it was instantiated with (as FMI 2.0 allows, and pythonfmu does) logs through it
//! from every step after the caller's stack has been reused.

mod common;

use runner::{Echo, LoadOptions, Master, RunnerError, Unit, UnitState};

/// Writes a recognisable pattern over the stack below the caller's frame, where the frames of
/// `Unit::load` and its callees were. A callback struct left there would now hold
/// `0xA5A5…` as its logger's address.
#[inline(never)]
fn overwrite_the_stack() {
    let mut junk = [0xA5u8; 256 * 1024];
    std::hint::black_box(&mut junk);
}

fn load() -> Unit {
    let options = LoadOptions {
        logging_on: true,
        echo: Echo::Nothing,
    };
    Unit::load_with(common::keeps_callbacks(), "keeper", options).unwrap()
}

#[test]
fn a_unit_that_keeps_the_callbacks_logs_after_the_stack_is_reused() {
    let unit = load();
    overwrite_the_stack();
    let mut master = Master::new(vec![unit], vec![]).unwrap();
    overwrite_the_stack();
    master
        .run(0.0, 0.5, 0.1, &mut |_t: f64, _v: &[f64]| {})
        .unwrap();
    let messages = master.units()[0].messages();
    // Formatted by the variadic logger (`%.3f`), one message per step.
    let steps: Vec<_> = messages
        .iter()
        .filter(|m| m.message.starts_with("stepped to t = "))
        .map(|m| m.message.as_str())
        .collect();
    assert_eq!(
        steps,
        [
            "stepped to t = 0.100",
            "stepped to t = 0.200",
            "stepped to t = 0.300",
            "stepped to t = 0.400",
            "stepped to t = 0.500"
        ],
        "{messages:?}"
    );
    assert!(
        messages.iter().all(|m| m.status == "fmi2OK"),
        "{messages:?}"
    );
    // Dropping the master frees the instance; the unit logs from fmi2FreeInstance through
    // the kept pointer, which must still be valid then (valgrind checks this in CI).
    drop(master);
}

#[test]
fn an_error_from_a_unit_that_keeps_the_callbacks_carries_its_message() {
    let mut unit = load();
    overwrite_the_stack();
    unit.set_real("fail_at", 0.3).unwrap();
    let mut master = Master::new(vec![unit], vec![]).unwrap();
    overwrite_the_stack();
    let err = master
        .run(0.0, 1.0, 0.1, &mut |_t: f64, _v: &[f64]| {})
        .unwrap_err();
    match &err {
        RunnerError::Fmi {
            unit, call, status, ..
        } => {
            assert_eq!(
                (unit.as_str(), *call, status.as_str()),
                ("keeper", "fmi2DoStep", "fmi2Error")
            );
        }
        other => panic!("expected an FMI error, got {other}"),
    }
    assert!(
        err.messages()
            .iter()
            .any(|m| m.contains("boom: asked to fail at t = 0.300")),
        "{:?}",
        err.messages()
    );
    assert_eq!(master.units()[0].state(), UnitState::Failed);
}
