//! Law 4's composite-fit schedule (`adapt_composite_every`): a controller restored from its
//! dynamic state between two learning steps continues exactly as the original (the schedule's
//! phase is part of the state), the schedule changes the fit only where it learns, and the
//! parameter is checked.

use control::mission::default_trajectory;
use control::{ControlError, Controller, ControllerParams, Law};
use model::physics::State;
use model::{Vehicle, VehicleParams};

const STEP: f64 = 0.02;

fn law4(every: f64) -> ControllerParams {
    let mut p = ControllerParams {
        law: Law::Adaptive,
        ..ControllerParams::DEFAULT
    };
    p.adaptive.hold.composite_every = every;
    p
}

/// `n` steps of the closed loop on the REMUS 100; the commands.
fn fly(c: &mut Controller, x: &mut State, t: &mut f64, n: usize) -> Vec<[f64; 3]> {
    let plant = Vehicle::remus100();
    let mut commands = Vec::new();
    for _ in 0..n {
        let (command, _) = c.output(*t, x).unwrap();
        commands.push(command.as_array());
        *x = plant
            .integrate(x, &command.as_array(), &[0.0; 3], STEP, STEP)
            .unwrap();
        c.advance(STEP).unwrap();
        *t += STEP;
    }
    commands
}

#[test]
fn a_restored_schedule_continues_exactly() {
    let params = law4(3.0);
    let new = || Controller::new(params, &VehicleParams::remus100(), default_trajectory()).unwrap();
    let mut a = new();
    let (mut x, mut t) = ([0.0; 12], 0.0);
    // 3001 steps: past the start (the fit learns), and one step past a learning step.
    fly(&mut a, &mut x, &mut t, 3001);
    let saved = a.dynamic_state();
    let mut b = new();
    b.set_dynamic_state(&saved).unwrap();
    assert_eq!(b.dynamic_state(), saved);
    let (mut xa, mut ta) = (x, t);
    let ca = fly(&mut a, &mut xa, &mut ta, 300);
    let cb = fly(&mut b, &mut x, &mut t, 300);
    assert_eq!(ca, cb);
    // The fit has learned (else this checks nothing): the estimates left the prior.
    let prior = new();
    assert_ne!(
        a.estimates(),
        prior.estimates(),
        "the estimates never moved"
    );
}

#[test]
fn the_schedule_is_a_whole_number_from_1_to_1000() {
    for bad in [0.0, 0.5, 2.5, -1.0, 1001.0, f64::NAN, f64::INFINITY] {
        let e = Controller::new(law4(bad), &VehicleParams::remus100(), default_trajectory())
            .unwrap_err();
        assert!(
            matches!(
                e,
                ControlError::BadParameter {
                    name: "adapt_composite_every",
                    ..
                }
            ),
            "{bad}: {e:?}"
        );
    }
    for good in [1.0, 2.0, 1000.0] {
        Controller::new(law4(good), &VehicleParams::remus100(), default_trajectory()).unwrap();
    }
}
