//! Controller behaviour: the closed loop with the exact model, finite outputs for any input,
//! the PID pole matching, and parameter validation.

use model::control::{Controller, ControllerParams, Law, PidGains};
use model::mission::{default_trajectory, run, MissionConfig};
use model::physics::index;
use model::{Vehicle, VehicleParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn controller(law: Law, model_error: f64) -> Controller {
    let params = ControllerParams {
        law,
        model_error,
        ..Default::default()
    };
    Controller::new(params, &VehicleParams::remus100(), default_trajectory()).unwrap()
}

fn max_gamma(model_error: f64) -> (f64, f64) {
    let plant = Vehicle::remus100();
    let traj = default_trajectory();
    let mut cfg = MissionConfig::for_trajectory(&traj);
    cfg.duration = 120.0;
    let mut c = controller(Law::DynamicStateFeedback, model_error);
    let log = run(&plant, &mut c, &cfg);
    assert!(log.failure.is_none(), "{:?}", log.failure);
    let g0 = log.samples[0].diagnostics.gamma;
    assert_eq!(g0, [0.0; 3], "xi(0) = e'(0) makes gamma(0) = 0");
    let cruise = log.samples.iter().filter(|s| s.time >= 60.0);
    let g = cruise
        .flat_map(|s| s.diagnostics.gamma)
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let e = log
        .samples
        .iter()
        .filter(|s| s.time >= 60.0)
        .map(|s| s.diagnostics.errors.along_track.abs())
        .fold(0.0f64, f64::max);
    (g, e)
}

#[test]
fn exact_model_keeps_gamma_near_zero_and_model_error_does_not() {
    let (g_exact, e_exact) = max_gamma(0.0);
    let (g_wrong, e_wrong) = max_gamma(0.5);
    println!("max |gamma|: exact {g_exact:e}, 50 % error {g_wrong:e}; along-track {e_exact} vs {e_wrong}");
    assert!(
        g_exact < 1e-2,
        "gamma must stay ~0 with the exact model: {g_exact}"
    );
    assert!(
        g_wrong > 5.0 * g_exact,
        "model error must show in gamma: {g_wrong} vs {g_exact}"
    );
    assert!(
        e_exact < 0.05 && e_wrong > 0.1,
        "along-track {e_exact} vs {e_wrong}"
    );
}

#[test]
fn error_dynamics_follow_the_design_polynomial_when_nothing_couples() {
    // A vehicle whose surge is decoupled from everything else (W = B, CG at the CB, no
    // propeller torque) on a straight level path: the along-track error of the exact-model AC
    // law must follow e'' + K_D e' + K_P e = 0. Starting 1 m behind at rest with the reference
    // at rest, e(t) = e0 (1 + ω t) e^(−ω t) for the critically damped default gains.
    let mut p = VehicleParams::remus100();
    p.buoyancy = p.weight();
    p.z_g = 0.0;
    p.K_prop = 0.0;
    let plant = Vehicle::new(p).unwrap();
    let wp = model::trajectory::Waypoints::parse("0,0,10; 1000,0,10").unwrap();
    let traj = model::trajectory::Trajectory::new(wp, 1.5, 50.0).unwrap();
    let mut cfg = MissionConfig::for_trajectory(&traj);
    cfg.duration = 60.0;
    let e0 = 1.0;
    cfg.initial_state[index::X] -= e0;
    // Catching up needs braking: let the propeller reverse so nothing saturates.
    let mut ac = ControllerParams::default();
    ac.limits.min_thrust = -10.0;
    let omega = ac.k_p[0].sqrt();
    assert!(
        (ac.k_d[0] - 2.0 * omega).abs() < 1e-12,
        "test assumes critically damped gains"
    );
    let mut c = Controller::new(ac, &p, traj).unwrap();
    let log = run(&plant, &mut c, &cfg);
    assert!(log.failure.is_none(), "{:?}", log.failure);
    let mut worst = 0.0f64;
    let mut gamma = 0.0f64;
    for s in &log.samples {
        assert!(
            !s.diagnostics.saturated[0],
            "thrust saturated at t = {}",
            s.time
        );
        let want = e0 * (1.0 + omega * s.time) * (-omega * s.time).exp();
        worst = worst.max((s.diagnostics.errors.along_track - want).abs());
        gamma = gamma.max(s.diagnostics.gamma[0].abs());
    }
    println!("max deviation from the analytic error {worst:e} m, max |gamma| {gamma:e}");
    assert!(worst < 0.01 * e0, "deviation {worst} m");
    assert!(gamma < 1e-3, "gamma {gamma}");
}

#[test]
fn output_is_finite_or_a_clear_error_for_any_state() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for law in [Law::DynamicStateFeedback, Law::Pid, Law::Extended] {
        let mut c = controller(law, 0.2);
        for k in 0..3000 {
            let mut x = [0.0; 12];
            for (i, v) in x.iter_mut().enumerate() {
                *v = match i {
                    0..=2 => rng.gen_range(-2000.0..2000.0),
                    3 | 5 => rng.gen_range(-7.0..7.0),
                    4 => rng.gen_range(-1.57..1.57),
                    6 => {
                        if k % 5 == 0 {
                            0.0 // at rest: no fin authority
                        } else {
                            rng.gen_range(-1.0..3.0)
                        }
                    }
                    _ => rng.gen_range(-2.0..2.0),
                };
            }
            let t = rng.gen_range(0.0..1000.0);
            match c.output(t, &x) {
                Ok((cmd, diag)) => {
                    let a = cmd.as_array();
                    assert!(
                        a.iter().all(|v| v.is_finite()),
                        "{law:?} state {x:?}: {cmd:?}"
                    );
                    let l = c.params().limits;
                    assert!(cmd.stern_plane.abs() <= l.max_fin && cmd.rudder.abs() <= l.max_fin);
                    assert!((l.min_thrust..=l.max_thrust).contains(&cmd.thrust));
                    assert!(diag.gamma.iter().all(|v| v.is_finite()));
                }
                Err(e) => {
                    let msg = e.to_string();
                    assert!(
                        x[index::THETA].cos().abs() < 1e-2,
                        "unexpected error at {x:?}: {msg}"
                    );
                    assert!(msg.contains("singularity"), "{msg}");
                }
            }
            c.advance(0.02).unwrap();
        }
        let mut nan = [0.0; 12];
        nan[index::U] = f64::NAN;
        let e = c.output(1.0, &nan).unwrap_err().to_string();
        assert!(e.contains("`u`"), "{e}");
    }
}

#[test]
fn pid_gains_match_the_ac_poles_from_independent_linearisation_numbers() {
    let vehicle = Vehicle::remus100();
    let ac = ControllerParams::default();
    let u0 = 1.5;
    let g = PidGains::matching(&vehicle, &ac, u0).unwrap();
    let p = VehicleParams::remus100();
    // Along-track: m = mass − X_udot, n = d(−X_uu u|u|)/du = −2 X_uu u0.
    let (m, n) = (p.mass - p.X_udot, -2.0 * p.X_uu * u0);
    assert!(
        (g.k_d[0] - (m * (ac.k_d[0] + ac.lambda[0]) - n)).abs() < 1e-5,
        "{g:?}"
    );
    assert!((g.k_i[0] - m * ac.k_p[0] * ac.lambda[0]).abs() < 1e-9);
    // Pitch: k = W z_g − B z_b (restoring stiffness), m = I_yy − M_qdot.
    let (m, k) = (p.I_yy - p.M_qdot, p.weight() * p.z_g - p.buoyancy * p.z_b);
    assert!(
        (g.k_p[1] - (m * (ac.k_p[1] + ac.k_d[1] * ac.lambda[1]) - k)).abs() < 1e-5,
        "{g:?}"
    );
    for i in 0..3 {
        assert!(g.k_p[i] > 0.0 && g.k_d[i] > 0.0 && g.k_i[i] > 0.0, "{g:?}");
    }
}

#[test]
fn bad_parameters_are_rejected_with_names() {
    for (params, name) in [
        (
            ControllerParams {
                k_p: [0.1, -1.0, 1.0],
                ..Default::default()
            },
            "k_p",
        ),
        (
            ControllerParams {
                lambda: [f64::NAN, 1.0, 1.0],
                ..Default::default()
            },
            "lambda",
        ),
        (
            ControllerParams {
                model_error: -0.95,
                ..Default::default()
            },
            "model_error",
        ),
        (
            ControllerParams {
                speed_floor: 0.0,
                ..Default::default()
            },
            "speed_floor",
        ),
    ] {
        let e = Controller::new(params, &VehicleParams::remus100(), default_trajectory())
            .unwrap_err()
            .to_string();
        assert!(e.contains(name), "{e}");
    }
}
