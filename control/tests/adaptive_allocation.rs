//! Law 4 under fin saturation. The allocation with the fins clipped to their range
//! (`adapt_limited_allocation`): the along-track row is met with the fins that will be applied,
//! the fins are what they were, and inside the range nothing changes. The freeze of a clipped
//! fin's axis (`adapt_freeze_saturated_fins`): on, it stops that axis adapting; off, it does not,
//! except while the composite fit is frozen (a current), when it always does.

use control::adaptive::thrust_for_limited_fins;
use control::mission::default_trajectory;
use control::{Controller, ControllerParams, Law};
use model::VehicleParams;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const MAX_FIN: f64 = 0.237;

#[test]
fn the_along_track_row_is_met_with_the_clipped_fins() {
    let mut rng = ChaCha8Rng::seed_from_u64(95);
    let (mut clipped, mut inside) = (0, 0);
    for _ in 0..20_000 {
        // B_a as the law has it: thrust mostly along the track, fin lift partly along it.
        let mut b_a: [f64; 9] = std::array::from_fn(|_| rng.gen_range(-30.0..30.0));
        b_a[0] = rng.gen_range(0.3..1.0);
        let gains: [f64; 3] = std::array::from_fn(|_| rng.gen_range(0.25..4.0));
        let tau_along = rng.gen_range(-20.0..20.0);
        let raw: [f64; 3] = std::array::from_fn(|_| rng.gen_range(-1.0..1.0));
        let out = thrust_for_limited_fins(&b_a, &gains, tau_along, raw, MAX_FIN);
        // The fin commands are left to the limits (which clip them and report the saturation).
        assert_eq!([out[1], out[2]], [raw[1], raw[2]]);
        let fins = [
            out[1].clamp(-MAX_FIN, MAX_FIN),
            out[2].clamp(-MAX_FIN, MAX_FIN),
        ];
        if raw[1].abs() <= MAX_FIN && raw[2].abs() <= MAX_FIN {
            assert_eq!(
                out, raw,
                "inside the range the command is the plain solution"
            );
            inside += 1;
            continue;
        }
        // With the clipped fins the along-track force is the one asked for.
        let applied = [out[0], fins[0], fins[1]];
        let force: f64 = (0..3).map(|j| b_a[j] * gains[j] * applied[j]).sum();
        let scale = tau_along.abs().max(
            (0..3)
                .map(|j| (b_a[j] * gains[j] * applied[j]).abs())
                .fold(0.0, f64::max),
        );
        assert!(
            (force - tau_along).abs() <= 1e-12 * scale.max(1.0),
            "{force} vs {tau_along}"
        );
        clipped += 1;
    }
    assert!(clipped > 10_000 && inside > 1_000, "{clipped} {inside}");
    // No usable thrust coefficient: the plain solution stays.
    let raw = [3.0, 1.0, 0.0];
    let mut b_a = [0.0; 9];
    b_a[1] = 5.0;
    assert_eq!(
        thrust_for_limited_fins(&b_a, &[1.0; 3], 2.0, raw, MAX_FIN),
        raw
    );
    b_a[0] = f64::NAN;
    assert_eq!(
        thrust_for_limited_fins(&b_a, &[1.0; 3], 2.0, raw, MAX_FIN),
        raw
    );
}

fn law4(limited: f64) -> Controller {
    let params = ControllerParams {
        law: Law::Adaptive,
        adaptive: control::AdaptiveParams {
            limited_allocation: limited,
            ..control::AdaptiveParams::DEFAULT
        },
        ..Default::default()
    };
    Controller::new(params, &VehicleParams::remus100(), default_trajectory()).unwrap()
}

#[test]
fn only_the_thrust_changes_and_only_while_a_fin_is_clipped() {
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let trajectory = default_trajectory();
    let (mut saturated, mut changed, mut inside) = (0, 0, 0);
    for _ in 0..3_000 {
        let t = rng.gen_range(60.0..300.0);
        // Near the reference or off it (pitched, slow: the fins clip), by a random amount.
        let size = rng.gen_range(0.0f64..1.0).powi(3);
        let reference = trajectory.reference(t);
        let mut x = [0.0; 12];
        for i in 0..3 {
            x[i] = reference.position[i] + size * rng.gen_range(-3.0..3.0);
        }
        x[4] = reference.theta_path + size * rng.gen_range(-0.6..0.6);
        x[5] = reference.psi_path + size * rng.gen_range(-0.5..0.5);
        x[3] = size * rng.gen_range(-0.3..0.3);
        x[6] = reference.along_track_speed + size * rng.gen_range(-1.3..0.5);
        for v in &mut x[7..12] {
            *v = size * rng.gen_range(-0.2..0.2);
        }
        let (on, d_on) = law4(1.0).output(t, &x).unwrap();
        let (off, d_off) = law4(0.0).output(t, &x).unwrap();
        assert_eq!((on.stern_plane, on.rudder), (off.stern_plane, off.rudder));
        assert_eq!(
            (d_on.saturated[1], d_on.saturated[2]),
            (d_off.saturated[1], d_off.saturated[2])
        );
        if d_off.saturated[1] || d_off.saturated[2] {
            saturated += 1;
            if (on.thrust - off.thrust).abs() > 1e-6 {
                changed += 1;
            }
        } else {
            assert_eq!(on.thrust, off.thrust);
            inside += 1;
        }
    }
    assert!(inside > 100 && saturated > 100, "{inside} {saturated}");
    // While a fin is clipped the thrust is solved again: it differs wherever the fin's lift
    // has a component along the track and no thrust limit clips both.
    assert!(changed > 100, "{changed} of {saturated}");
}

#[test]
fn the_setting_is_on_or_off() {
    for v in [0.5, -1.0, f64::NAN, 2.0] {
        for which in 0..2 {
            let mut adaptive = control::AdaptiveParams::DEFAULT;
            if which == 0 {
                adaptive.limited_allocation = v;
            } else {
                adaptive.freeze_saturated_fins = v;
            }
            let params = ControllerParams {
                law: Law::Adaptive,
                adaptive,
                ..Default::default()
            };
            assert!(
                Controller::new(params, &VehicleParams::remus100(), default_trajectory()).is_err(),
                "{v}"
            );
        }
    }
}

/// Law 4 with only the tracking-error adaptation (no composite term, no leakage, no dead zone)
/// and the given freeze setting.
fn tracking_only(freeze: f64) -> Controller {
    let mut adaptive = control::AdaptiveParams::TRACKING_ONLY;
    adaptive.freeze_saturated_fins = freeze;
    adaptive.sigma = 0.0;
    adaptive.dead_zone = 0.0;
    adaptive.hold.governor_width = 0.0;
    let params = ControllerParams {
        law: Law::Adaptive,
        adaptive,
        ..Default::default()
    };
    Controller::new(params, &VehicleParams::remus100(), default_trajectory()).unwrap()
}

/// Far off the path, slow and pitched: a state at which law 4 clips every actuator.
fn every_actuator_clipped() -> [f64; 12] {
    let mut x = [0.0; 12];
    x[0] = -30.0;
    x[2] = 25.0;
    x[4] = 0.5;
    x[5] = 1.0;
    x[6] = 0.3;
    x[10] = 0.2;
    x[11] = -0.3;
    x
}

#[test]
fn a_clipped_fin_stops_its_axis_adapting_only_when_asked_to() {
    let x = every_actuator_clipped();
    let mut moved = [false; 2];
    for (k, freeze) in [1.0, 0.0].into_iter().enumerate() {
        let mut c = tracking_only(freeze);
        let before = c.estimator().theta;
        let (_, d) = c.output(100.0, &x).unwrap();
        assert_eq!(
            d.saturated,
            [true, true, true],
            "the case must saturate all three"
        );
        c.advance(0.02).unwrap();
        moved[k] = c.estimator().theta != before;
    }
    // Frozen: no axis adapts (thrust, stern plane and rudder all clipped); not frozen: the
    // pitch and yaw axes do.
    assert_eq!(moved, [false, true]);
}

#[test]
fn while_the_composite_fit_is_frozen_a_clipped_fin_stops_its_axis_adapting() {
    // Law 4 (freeze setting off) flown in a 0.4 m/s beam current until its detector freezes
    // the composite fit; a copy of that state in a unit with the freeze setting on must then
    // adapt exactly as the original on a state that clips every actuator: the setting makes
    // no difference while the tracking term runs at its fast in-a-current rate.
    let truth = VehicleParams::remus100();
    let plant = model::physics::Vehicle::new(truth).unwrap();
    let traj = default_trajectory();
    let with = |freeze: f64| {
        let mut adaptive = control::AdaptiveParams::DEFAULT;
        adaptive.freeze_saturated_fins = freeze;
        ControllerParams {
            law: Law::Adaptive,
            adaptive,
            ..Default::default()
        }
    };
    let mut off = Controller::new(with(0.0), &truth, traj.clone()).unwrap();
    let mut x = control::mission::MissionConfig::for_trajectory(&traj).initial_state;
    let (h, current) = (0.02, [0.0, -0.4, 0.0]);
    let mut t = 0.0;
    for _ in 0..4000 {
        let (cmd, _) = off.output(t, &x).unwrap();
        x = plant.rk4_step(&x, &cmd.as_array(), &current, h).unwrap();
        off.advance(h).unwrap();
        t += h;
    }
    assert!(
        off.hold().expect("law 4").composite_frozen,
        "the detector must freeze the fit"
    );
    let mut on = Controller::new(with(1.0), &truth, traj).unwrap();
    on.set_dynamic_state(&off.dynamic_state()).unwrap();
    let far = every_actuator_clipped();
    let before = off.estimator().theta;
    for c in [&mut off, &mut on] {
        let (_, d) = c.output(t, &far).unwrap();
        assert_eq!(
            d.saturated,
            [true, true, true],
            "the case must saturate all three"
        );
        c.advance(h).unwrap();
    }
    assert_eq!(off.estimator().theta, on.estimator().theta);
    // Not vacuous: the leakage moves the estimates on both, by the same step.
    assert_ne!(off.estimator().theta, before);
}
