//! Controller behaviour: the closed loop with the exact model, finite outputs for any input,
//! the PID pole matching, and parameter validation.

use control::mission::{default_trajectory, run, MissionConfig};
use control::{perturbed_model, Controller, ControllerParams, ErrorPattern, Law, PidGains};
use model::physics::index;
use model::vehicle::{parameter_index, HYDRODYNAMIC_COEFFICIENTS, TIED_COEFFICIENTS};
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
    let wp = control::trajectory::Waypoints::parse("0,0,10; 1000,0,10").unwrap();
    let traj = control::trajectory::Trajectory::new(wp, 1.5, 50.0).unwrap();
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

#[test]
fn law_catalogue_lists_every_law_once_and_parses_back() {
    // The FMU's `law` description is the catalogue; masters (the Python engine) read it back
    // with the pattern "<number> = <name>:", as done here.
    let text = Law::CATALOGUE;
    let mut parsed = Vec::new();
    for part in text
        .split(". ")
        .map(|p| p.trim_start_matches("control law: "))
    {
        let (number, rest) = part.split_once(" = ").expect("<n> = <name>: ...");
        let (name, _) = rest.split_once(':').expect("<name>: <description>");
        parsed.push((number.trim().parse::<i32>().unwrap(), name.to_string()));
    }
    let expected: Vec<(i32, String)> = Law::ALL
        .iter()
        .map(|l| (l.number(), l.short_name().to_string()))
        .collect();
    assert_eq!(parsed, expected, "{text}");
    for (i, a) in Law::ALL.iter().enumerate() {
        assert_eq!(Law::from_number(a.number()), Some(*a));
        assert_eq!(Law::parse(a.short_name()), Some(*a));
        assert_eq!(Law::parse(&a.file_stem().to_uppercase()), Some(*a));
        for b in &Law::ALL[i + 1..] {
            assert_ne!(a.number(), b.number());
            assert_ne!(a.short_name(), b.short_name());
            assert_ne!(a.file_stem(), b.file_stem());
        }
    }
    let (lo, hi) = Law::NUMBER_RANGE;
    assert!(Law::ALL.iter().all(|l| (lo..=hi).contains(&l.number())));
    assert_eq!(Law::from_number(hi + 1), None);
}

/// A state off the reference in every coordinate, with the vehicle at cruise (no actuator at a
/// limit for the nominal model).
fn generic_state(traj: &control::trajectory::Trajectory, t: f64) -> model::State {
    let r = traj.reference(t);
    let heading = r.tangent[1].atan2(r.tangent[0]);
    let mut x = [0.0; 12];
    x[index::X] = r.position[0] - 0.05;
    x[index::Y] = r.position[1] + 0.08;
    x[index::Z] = r.position[2] + 0.04;
    x[index::PHI] = 0.01;
    let t = r.tangent;
    x[index::THETA] = (-t[2]).atan2(t[0].hypot(t[1])) + 0.01;
    x[index::PSI] = heading + 0.01;
    x[index::U] = 1.45;
    x[index::V] = 0.02;
    x[index::W] = -0.01;
    x[index::P] = 0.005;
    x[index::Q] = -0.004;
    x[index::R] = 0.003;
    x
}

#[test]
fn fin_commands_change_with_model_error_for_every_model_based_law() {
    // Scaling the whole model (rigid body included) by 1 + ε cancels in B_a⁻¹ τ_a and leaves
    // the fins unchanged; scaling only the hydrodynamic coefficients must not.
    let traj = default_trajectory();
    let x = generic_state(&traj, 80.0);
    let patterns = [ErrorPattern::Uniform, ErrorPattern::MixedSign { seed: 7 }];
    for &law in Law::ALL.iter().filter(|l| l.is_model_based()) {
        for pattern in patterns {
            let fins = |model_error: f64| {
                let params = ControllerParams {
                    law,
                    model_error,
                    model_error_pattern: pattern,
                    ..Default::default()
                };
                let mut c =
                    Controller::new(params, &VehicleParams::remus100(), traj.clone()).unwrap();
                let (cmd, diag) = c.output(80.0, &x).unwrap();
                // Fins in range (thrust may clip; that does not change the fin solution).
                assert_eq!(
                    diag.saturated[1..],
                    [false; 2],
                    "{law} {pattern:?} {model_error}: {cmd:?}"
                );
                [cmd.stern_plane, cmd.rudder]
            };
            let exact = fins(0.0);
            for eps in [0.2, -0.2, 0.5] {
                let wrong = fins(eps);
                for k in 0..2 {
                    let change = (wrong[k] - exact[k]).abs();
                    assert!(
                        change > 1e-3 * exact[k].abs().max(1e-3),
                        "{law} {pattern:?} eps {eps}: fin {k} {} -> {} (unchanged)",
                        exact[k],
                        wrong[k]
                    );
                }
            }
        }
    }
}

#[test]
fn model_error_changes_only_hydrodynamic_coefficients_and_keeps_ties() {
    let nominal = VehicleParams::remus100();
    for pattern in [
        ErrorPattern::Uniform,
        ErrorPattern::MixedSign { seed: 1 },
        ErrorPattern::MixedSign { seed: 99 },
    ] {
        let p = perturbed_model(&nominal, 0.3, pattern).unwrap();
        let (a, b) = (nominal.to_array(), p.to_array());
        let mut signs = Vec::new();
        for (i, info) in model::PARAMETERS.iter().enumerate() {
            if HYDRODYNAMIC_COEFFICIENTS.contains(&info.name) {
                let factor = b[i] / a[i];
                assert!(
                    (factor - 1.3).abs() < 1e-12 || (factor - 0.7).abs() < 1e-12,
                    "{}: factor {factor}",
                    info.name
                );
                signs.push(factor > 1.0);
            } else {
                assert_eq!(a[i], b[i], "{} is not hydrodynamic", info.name);
            }
        }
        for (x, y) in TIED_COEFFICIENTS {
            let (i, j) = (parameter_index(x).unwrap(), parameter_index(y).unwrap());
            assert_eq!(b[i], b[j], "{x} and {y} stay equal");
        }
        match pattern {
            ErrorPattern::Uniform => assert!(signs.iter().all(|&s| s)),
            ErrorPattern::MixedSign { .. } => {
                assert!(
                    signs.iter().any(|&s| s) && signs.iter().any(|&s| !s),
                    "{signs:?}"
                )
            }
        }
    }
    // Different seeds give different patterns.
    let s1: Vec<f64> = HYDRODYNAMIC_COEFFICIENTS
        .iter()
        .map(|n| ErrorPattern::MixedSign { seed: 1 }.sign(n))
        .collect();
    let s2: Vec<f64> = HYDRODYNAMIC_COEFFICIENTS
        .iter()
        .map(|n| ErrorPattern::MixedSign { seed: 2 }.sign(n))
        .collect();
    assert_ne!(s1, s2);
}
