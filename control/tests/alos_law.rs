//! Law 5 in the controller: it flies the ALOS autopilot on the trajectory's waypoints with the
//! controller's actuator limits (so with equal limits it is the autopilot flown on its own),
//! reports its estimates and active waypoint, checks its parameters and its restored state.

use control::alos::{AlosParams, AlosState, MSS_WAYPOINTS};
use control::trajectory::{Trajectory, Waypoints};
use control::{ControlError, Controller, ControllerParams, Law};
use model::physics::{index, State};
use model::{Vehicle, VehicleParams};

const STEP: f64 = 0.02;

fn trajectory() -> Trajectory {
    Trajectory::new(Waypoints::new(MSS_WAYPOINTS.to_vec()).unwrap(), 1.5, 50.0).unwrap()
}

/// Law 5 with the autopilot's own limits made the controller's (thrust from 0).
fn law5_params() -> ControllerParams {
    let mut p = ControllerParams {
        law: Law::Alos,
        ..ControllerParams::DEFAULT
    };
    p.limits.max_fin = p.alos.max_fin;
    p.limits.max_fin_rate = p.alos.max_fin_rate;
    p.limits.max_thrust = p.alos.max_thrust;
    p.limits.min_thrust = 0.0;
    p
}

fn start() -> State {
    let mut x = [0.0; 12];
    x[index::PSI] = 200f64.atan2(-20.0);
    x[index::U] = 1.0;
    x
}

#[test]
fn law_5_is_the_autopilot_with_the_controllers_limits() {
    let params = law5_params();
    let plant = Vehicle::remus100();
    let mut controller = Controller::new(params, &VehicleParams::remus100(), trajectory()).unwrap();
    let mut alone = AlosState::new(&MSS_WAYPOINTS, &params.alos).unwrap();
    let mut x = start();
    let mut switched = false;
    // Long enough to pass the first waypoint (200 m at about 2 m/s).
    for k in 0..7000 {
        let t = k as f64 * STEP;
        let (command, diagnostics) = controller.output(t, &x).unwrap();
        let (expected, d) = alone.output(t, &x, &params.alos).unwrap();
        assert_eq!(command, expected, "t = {t}");
        assert_eq!(diagnostics.saturated, d.saturated, "t = {t}");
        assert_eq!(diagnostics.errors.cross_track, d.cross_track);
        assert_eq!(diagnostics.errors.vertical, d.vertical);
        let g = controller.waypoint_guidance().unwrap();
        assert_eq!(diagnostics.waypoint_guidance, Some(g));
        assert_eq!((g.crab_horizontal, g.crab_vertical), alone.crab_estimates());
        assert_eq!(g.active_waypoint, alone.active_waypoint());
        switched |= g.active_waypoint > 0;
        x = plant
            .integrate(&x, &command.as_array(), &[0.0; 3], STEP, STEP)
            .unwrap();
        controller.advance(STEP).unwrap();
        alone.advance(STEP, &params.alos).unwrap();
    }
    assert!(switched, "the comparison never crossed a waypoint switch");
}

#[test]
fn the_controllers_limits_bound_law_5() {
    // Tighter fins than the autopilot's own: the controller's limit is the one applied.
    let mut params = law5_params();
    params.limits.max_fin = 5f64.to_radians();
    let plant = Vehicle::remus100();
    let mut controller = Controller::new(params, &VehicleParams::remus100(), trajectory()).unwrap();
    let mut x = start();
    let mut hit = false;
    for k in 0..3000 {
        let (command, d) = controller.output(k as f64 * STEP, &x).unwrap();
        assert!(command.stern_plane.abs() <= params.limits.max_fin);
        assert!(command.rudder.abs() <= params.limits.max_fin);
        hit |= d.saturated[1] || d.saturated[2];
        x = plant
            .integrate(&x, &command.as_array(), &[0.0; 3], STEP, STEP)
            .unwrap();
        controller.advance(STEP).unwrap();
    }
    assert!(hit, "5° fins never saturated: the test shows nothing");
}

#[test]
fn other_laws_report_no_waypoint_guidance() {
    for &law in Law::ALL.iter().filter(|&&l| l != Law::Alos) {
        let params = ControllerParams {
            law,
            ..ControllerParams::DEFAULT
        };
        let mut c = Controller::new(params, &VehicleParams::remus100(), trajectory()).unwrap();
        let (_, d) = c.output(0.0, &start()).unwrap();
        assert_eq!(d.waypoint_guidance, None, "{law}");
        assert_eq!(c.waypoint_guidance(), None, "{law}");
    }
}

#[test]
fn law_5_parameters_are_checked_whichever_law_flies() {
    for law in [Law::Alos, Law::Pid] {
        let mut params = ControllerParams {
            law,
            ..ControllerParams::DEFAULT
        };
        params.alos.lookahead_horizontal = f64::NAN;
        let e = Controller::new(params, &VehicleParams::remus100(), trajectory()).unwrap_err();
        assert!(
            matches!(
                e,
                ControlError::BadParameter {
                    name: "lookahead_horizontal",
                    ..
                }
            ),
            "{e:?}"
        );
    }
    // An acceptance sphere that swallows a segment of the trajectory is refused.
    let mut params = law5_params();
    params.alos.acceptance_radius = 300.0;
    let e = Controller::new(params, &VehicleParams::remus100(), trajectory()).unwrap_err();
    assert!(
        matches!(
            e,
            ControlError::BadParameter {
                name: "alos_acceptance_radius",
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(AlosParams::default(), ControllerParams::DEFAULT.alos);
}

#[test]
fn law_5_state_restores_exactly_and_a_bad_state_is_refused() {
    let params = law5_params();
    let plant = Vehicle::remus100();
    let mut a = Controller::new(params, &VehicleParams::remus100(), trajectory()).unwrap();
    let mut x = start();
    let mut t = 0.0;
    let fly = |c: &mut Controller, x: &mut State, t: &mut f64, n: usize| {
        let mut commands = Vec::new();
        for _ in 0..n {
            let (command, _) = c.output(*t, x).unwrap();
            commands.push(command);
            *x = plant
                .integrate(x, &command.as_array(), &[0.0; 3], STEP, STEP)
                .unwrap();
            c.advance(STEP).unwrap();
            *t += STEP;
        }
        commands
    };
    fly(&mut a, &mut x, &mut t, 500);
    let saved = a.dynamic_state();
    let mut b = Controller::new(params, &VehicleParams::remus100(), trajectory()).unwrap();
    b.set_dynamic_state(&saved).unwrap();
    assert_eq!(b.dynamic_state(), saved);
    let (mut xa, mut ta) = (x, t);
    let ca = fly(&mut a, &mut xa, &mut ta, 200);
    let cb = fly(&mut b, &mut x, &mut t, 200);
    assert_eq!(ca, cb);

    // The active waypoint past the list: refused, and nothing moved.
    let mut bad = saved.clone();
    let active = bad.len() - AlosState::DYNAMIC_STATE_LEN;
    bad[active] = MSS_WAYPOINTS.len() as f64;
    let before = b.dynamic_state();
    let e = b.set_dynamic_state(&bad).unwrap_err();
    assert!(e.contains("active waypoint"), "{e}");
    assert_eq!(b.dynamic_state(), before);
}
