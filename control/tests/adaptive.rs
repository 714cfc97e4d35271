//! Law 4's evidence: the generated regressor reproduces the earth-fixed terms, the ideal-case
//! Lyapunov function never increases, the estimates stay put with the exact model and inside
//! their bounds for any input.

use control::adaptive::{coefficients, with_coefficients, Estimator};
use control::{perturbed_model, ErrorPattern};
use model::physics::{ADAPTIVE_COEFFICIENTS, ADAPTIVE_TIES, N_ADAPTIVE};
use model::testing::random_vehicle;
use model::vehicle::{parameter_index, HYDRODYNAMIC_COEFFICIENTS};
use model::{Vehicle, VehicleParams};
use nalgebra::{Matrix6, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn mat6(a: &[f64; 36]) -> Matrix6<f64> {
    Matrix6::from_row_slice(a)
}

fn random6(rng: &mut ChaCha8Rng, scale: [f64; 6]) -> [f64; 6] {
    std::array::from_fn(|i| rng.gen_range(-1.0..1.0) * scale[i])
}

#[test]
fn regressor_times_coefficients_reproduces_the_earth_fixed_terms() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut worst = 0.0f64;
    for _ in 0..500 {
        let params = random_vehicle(&mut rng);
        let v = Vehicle::new(params).unwrap();
        let eta = random6(&mut rng, [50.0, 50.0, 20.0, 1.0, 1.2, 3.1]);
        let nu = random6(&mut rng, [2.0, 0.5, 0.5, 0.5, 0.5, 0.5]);
        let eta_dot_r = random6(&mut rng, [2.0, 2.0, 1.0, 0.5, 0.5, 0.5]);
        let eta_ddot_r = random6(&mut rng, [0.5, 0.5, 0.5, 0.3, 0.3, 0.3]);
        let ef = v.earth_fixed(&eta, &nu).unwrap();
        let r = v
            .adaptive_regressor(&eta, &nu, &eta_dot_r, &eta_ddot_r)
            .unwrap();
        let theta = coefficients(&params);
        let (a, w) = (Vector6::from(eta_ddot_r), Vector6::from(eta_dot_r));
        let cd = mat6(&ef.c_eta) + mat6(&ef.d_eta);
        let direct = mat6(&ef.m_eta) * a + cd * w + Vector6::from(ef.g_eta);
        // Scale of the sum: the magnitudes of its terms.
        let scale =
            mat6(&ef.m_eta).abs() * a.abs() + cd.abs() * w.abs() + Vector6::from(ef.g_eta).abs();
        for row in 0..6 {
            let y_theta: f64 = (0..N_ADAPTIVE)
                .map(|i| r.y[row * N_ADAPTIVE + i] * theta[i])
                .sum();
            let generated = y_theta + r.tau_known[row];
            let rel = (generated - direct[row]).abs() / scale[row].max(1e-300);
            worst = worst.max(rel);
        }
    }
    println!("worst relative difference {worst:e}");
    assert!(worst < 1e-12, "worst relative difference {worst:e}");
}

#[test]
fn coefficient_lists_agree_with_the_vehicle_tables() {
    // The estimated set is the hydrodynamic set minus the fin lift and the tie followers.
    let mut expected: Vec<&str> = HYDRODYNAMIC_COEFFICIENTS
        .iter()
        .copied()
        .filter(|n| !model::vehicle::FIN_LIFT_COEFFICIENTS.contains(n))
        .filter(|n| !ADAPTIVE_TIES.iter().any(|(_, f)| f == n))
        .collect();
    let mut got: Vec<&str> = ADAPTIVE_COEFFICIENTS.to_vec();
    expected.sort_unstable();
    got.sort_unstable();
    assert_eq!(got, expected);
    let p = perturbed_model(
        &VehicleParams::remus100(),
        0.3,
        ErrorPattern::MixedSign { seed: 3 },
    )
    .unwrap();
    let rebuilt = with_coefficients(&VehicleParams::remus100(), &coefficients(&p)).to_array();
    let expected = p.to_array();
    for (i, info) in model::PARAMETERS.iter().enumerate() {
        if !model::vehicle::FIN_LIFT_COEFFICIENTS.contains(&info.name) {
            assert_eq!(rebuilt[i], expected[i], "{}", info.name);
        }
    }
}

/// `ν = J(η)⁻¹ η̇` (ZYX Euler angles).
fn body_velocity(eta: &[f64; 6], eta_dot: &[f64; 6]) -> [f64; 6] {
    let (sf, cf) = eta[3].sin_cos();
    let (st, ct) = eta[4].sin_cos();
    let (sp, cp) = eta[5].sin_cos();
    let r = nalgebra::Matrix3::new(
        cp * ct,
        -sp * cf + cp * st * sf,
        sp * sf + cp * cf * st,
        sp * ct,
        cp * cf + sf * st * sp,
        -cp * sf + st * sp * cf,
        -st,
        ct * sf,
        ct * cf,
    );
    let lin = r.transpose() * nalgebra::Vector3::new(eta_dot[0], eta_dot[1], eta_dot[2]);
    let t_inv = nalgebra::Matrix3::new(1.0, 0.0, -st, 0.0, cf, ct * sf, 0.0, -sf, ct * cf);
    let ang = t_inv * nalgebra::Vector3::new(eta_dot[3], eta_dot[4], eta_dot[5]);
    [lin[0], lin[1], lin[2], ang[0], ang[1], ang[2]]
}

/// A persistently exciting reference in all six coordinates: `(η_d, η̇_d, η̈_d)` at `t`.
fn reference(t: f64) -> ([f64; 6], [f64; 6], [f64; 6]) {
    let amp = [2.0, 1.5, 1.0, 0.15, 0.25, 0.4];
    let w = [0.21, 0.33, 0.27, 0.45, 0.37, 0.29];
    let mut p = [0.0; 6];
    let mut v = [0.0; 6];
    let mut a = [0.0; 6];
    for i in 0..6 {
        let (s, c) = (w[i] * t).sin_cos();
        p[i] = amp[i] * s;
        v[i] = amp[i] * w[i] * c;
        a[i] = -amp[i] * w[i] * w[i] * s;
    }
    // Forward motion at 1.5 m/s so the lift terms are present.
    p[0] += 1.5 * t;
    v[0] += 1.5;
    (p, v, a)
}

/// The fully actuated earth-fixed closed loop of the ideal case (`S = I`, regressor at the
/// measured velocity, continuous time, no saturation, σ = 0, no dead zone).
struct Ideal {
    plant: Vehicle,
    model: Vehicle,
    estimator: Estimator,
    lambda: f64,
    k: [f64; 6],
    gamma: f64,
}

/// `[η, η̇, θ̂]`.
type IdealState = Vec<f64>;

impl Ideal {
    fn sliding(&self, t: f64, x: &IdealState) -> ([f64; 6], [f64; 6], [f64; 6]) {
        let (pd, vd, ad) = reference(t);
        let eta_dot_r: [f64; 6] = std::array::from_fn(|i| vd[i] - self.lambda * (x[i] - pd[i]));
        let eta_ddot_r: [f64; 6] =
            std::array::from_fn(|i| ad[i] - self.lambda * (x[6 + i] - vd[i]));
        let s = std::array::from_fn(|i| x[6 + i] - eta_dot_r[i]);
        (s, eta_dot_r, eta_ddot_r)
    }

    fn derivative(&self, t: f64, x: &IdealState) -> IdealState {
        let eta: [f64; 6] = std::array::from_fn(|i| x[i]);
        let eta_dot: [f64; 6] = std::array::from_fn(|i| x[6 + i]);
        let nu = body_velocity(&eta, &eta_dot);
        let (s, eta_dot_r, eta_ddot_r) = self.sliding(t, x);
        let mut est = self.estimator.clone();
        est.theta = std::array::from_fn(|i| x[12 + i]);
        let r = self
            .model
            .adaptive_regressor(&eta, &nu, &eta_dot_r, &eta_ddot_r)
            .unwrap();
        let force = est.force(&r);
        let tau = Vector6::from_fn(|i, _| force[i] - self.k[i] * s[i]);
        let ef = self.plant.earth_fixed(&eta, &nu).unwrap();
        let lhs =
            (mat6(&ef.c_eta) + mat6(&ef.d_eta)) * Vector6::from(eta_dot) + Vector6::from(ef.g_eta);
        let eta_ddot = mat6(&ef.m_eta).lu().solve(&(tau - lhs)).unwrap();
        let rate = est.rate(&r.y, &s, self.gamma, 0.0);
        eta_dot
            .iter()
            .copied()
            .chain(eta_ddot.iter().copied())
            .chain(rate)
            .collect()
    }

    fn lyapunov(&self, t: f64, x: &IdealState, truth: &[f64; N_ADAPTIVE]) -> f64 {
        let eta: [f64; 6] = std::array::from_fn(|i| x[i]);
        let eta_dot: [f64; 6] = std::array::from_fn(|i| x[6 + i]);
        let nu = body_velocity(&eta, &eta_dot);
        let (s, _, _) = self.sliding(t, x);
        let m = mat6(&self.plant.earth_fixed(&eta, &nu).unwrap().m_eta);
        let s = Vector6::from(s);
        let kinetic = 0.5 * (s.transpose() * m * s)[0];
        let parameters: f64 = (0..N_ADAPTIVE)
            .map(|i| {
                let err = x[12 + i] - truth[i];
                0.5 * err * err / self.estimator.gain(self.gamma, i)
            })
            .sum();
        kinetic + parameters
    }

    fn rk4(&self, t: f64, x: &IdealState, h: f64) -> IdealState {
        let add = |a: &IdealState, b: &IdealState, f: f64| -> IdealState {
            a.iter().zip(b).map(|(p, q)| p + f * q).collect()
        };
        let k1 = self.derivative(t, x);
        let k2 = self.derivative(t + h / 2.0, &add(x, &k1, h / 2.0));
        let k3 = self.derivative(t + h / 2.0, &add(x, &k2, h / 2.0));
        let k4 = self.derivative(t + h, &add(x, &k3, h));
        (0..x.len())
            .map(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
            .collect()
    }
}

fn ideal(model_error: f64, gamma: f64) -> (Ideal, IdealState, [f64; N_ADAPTIVE]) {
    let truth = VehicleParams::remus100();
    let wrong = perturbed_model(&truth, model_error, ErrorPattern::MixedSign { seed: 5 }).unwrap();
    let plant = Vehicle::new(truth).unwrap();
    let model = Vehicle::new(wrong).unwrap();
    let m = plant.params().mass_matrix();
    let loop_ = Ideal {
        plant,
        model,
        estimator: Estimator::new(coefficients(&wrong), 4.0),
        lambda: 1.0,
        k: std::array::from_fn(|i| 2.0 * m[i][i]),
        gamma,
    };
    // Start on the reference, at rest relative to it.
    let (p, v, _) = reference(0.0);
    let x: IdealState = p
        .iter()
        .chain(v.iter())
        .copied()
        .chain(coefficients(&wrong))
        .collect();
    (loop_, x, coefficients(&truth))
}

#[test]
fn ideal_case_lyapunov_function_never_increases_and_tracking_improves() {
    let (sys, mut x, truth) = ideal(0.5, 0.05);
    let h = 0.01;
    let mut t = 0.0;
    let mut v = sys.lyapunov(t, &x, &truth);
    let v0 = v;
    let mut worst_rise = 0.0f64;
    let mut err_early = 0.0f64;
    let mut err_late = 0.0f64;
    let steps = 6_000;
    for k in 0..steps {
        x = sys.rk4(t, &x, h);
        t += h;
        let v_next = sys.lyapunov(t, &x, &truth);
        worst_rise = worst_rise.max(v_next - v);
        v = v_next;
        let (pd, _, _) = reference(t);
        let e: f64 = (0..6).map(|i| (x[i] - pd[i]).powi(2)).sum::<f64>().sqrt();
        if k < steps / 4 {
            err_early = err_early.max(e);
        } else if k >= 3 * steps / 4 {
            err_late = err_late.max(e);
        }
    }
    let moved = (0..N_ADAPTIVE)
        .filter(|&i| {
            (x[12 + i] - sys.estimator.prior[i]).abs() > 1e-3 * sys.estimator.prior[i].abs()
        })
        .count();
    println!(
        "V {v0:e} -> {v:e}, worst one-step rise {worst_rise:e}; max error first quarter {err_early:e} m, last quarter {err_late:e} m; {moved} estimates moved"
    );
    assert!(v0 > 0.0 && v < v0, "V {v0} -> {v}");
    assert!(
        worst_rise <= 1e-9 * v0,
        "V rose by {worst_rise:e} in one step (V0 {v0:e})"
    );
    assert!(err_late < 0.5 * err_early, "{err_early} -> {err_late}");
    assert!(moved > N_ADAPTIVE / 2, "only {moved} estimates moved");
}

#[test]
fn ideal_case_with_the_exact_model_keeps_the_estimates() {
    let (sys, mut x, truth) = ideal(0.0, 0.05);
    let mut t = 0.0;
    for _ in 0..3000 {
        x = sys.rk4(t, &x, 0.01);
        t += 0.01;
    }
    let worst = (0..N_ADAPTIVE)
        .map(|i| ((x[12 + i] - truth[i]) / truth[i]).abs())
        .fold(0.0f64, f64::max);
    println!("largest relative estimate change {worst:e}");
    // Only the integration error of the tracking (~1e-9 m) drives them; a 50 % error moves
    // them by tens of per cent in the same time.
    assert!(worst < 1e-6, "{worst:e}");
}

#[test]
fn estimates_stay_inside_their_bounds_for_any_input() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let prior = coefficients(&VehicleParams::remus100());
    let specials = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e300,
        -1e300,
        0.0,
    ];
    for _ in 0..2000 {
        let bound = rng.gen_range(1.01..10.0);
        let mut est = Estimator::new(prior, bound);
        for _ in 0..20 {
            let pick = |rng: &mut ChaCha8Rng| {
                if rng.gen_bool(0.1) {
                    specials[rng.gen_range(0..specials.len())]
                } else {
                    rng.gen_range(-1.0..1.0) * 10f64.powi(rng.gen_range(-3..8))
                }
            };
            let y: Vec<f64> = (0..3 * N_ADAPTIVE).map(|_| pick(&mut rng)).collect();
            let s: Vec<f64> = (0..3).map(|_| pick(&mut rng)).collect();
            let gamma = rng.gen_range(0.0..100.0);
            let sigma = rng.gen_range(0.0..1.0);
            let rate = est.rate(&y, &s, gamma, sigma);
            est.step(&rate, rng.gen_range(0.0..1.0));
            for i in 0..N_ADAPTIVE {
                let v = est.theta[i];
                assert!(
                    v.is_finite() && v >= est.lower[i] && v <= est.upper[i],
                    "{}: {v} outside [{}, {}]",
                    ADAPTIVE_COEFFICIENTS[i],
                    est.lower[i],
                    est.upper[i]
                );
                assert_eq!(v.signum(), prior[i].signum(), "sign kept");
            }
        }
    }
}

#[test]
fn in_the_mission_adaptation_lowers_the_tracking_error_of_a_wrong_model() {
    use control::mission::{default_trajectory, metrics, run, MissionConfig};
    use control::{Controller, ControllerParams, Law};
    let plant = Vehicle::remus100();
    let fly = |gamma: f64| {
        let traj = default_trajectory();
        let mut cfg = MissionConfig::for_trajectory(&traj);
        cfg.duration = 200.0;
        let mut params = ControllerParams {
            law: Law::Adaptive,
            model_error: -0.5,
            ..Default::default()
        };
        params.adaptive.gamma = gamma;
        if gamma == 0.0 {
            params.adaptive.hold.composite_gamma = 0.0;
        }
        let mut c = Controller::new(params, &VehicleParams::remus100(), traj).unwrap();
        let log = run(&plant, &mut c, &cfg);
        assert!(log.failure.is_none(), "{:?}", log.failure);
        let late = metrics(&log.samples, 120.0).position.rms;
        let moved = c
            .estimates()
            .iter()
            .zip(&c.estimator().prior)
            .filter(|(e, p)| (*e - *p).abs() > 1e-3 * p.abs())
            .count();
        (late, moved)
    };
    let (fixed, moved_fixed) = fly(0.0);
    let (adapted, moved) = fly(ControllerParams::default().adaptive.gamma);
    println!("3D RMS over 120-200 s: fixed model {fixed:.3} m, adapted {adapted:.3} m ({moved} estimates moved)");
    assert_eq!(moved_fixed, 0, "gamma = 0 adapts nothing");
    assert!(moved > 0);
    assert!(adapted < fixed, "adapted {adapted} vs fixed {fixed}");
}

// ---- Holding on a vehicle the law was not derived from (input gains, composite adaptation,
// speed governor). ----

use control::adaptive::{governor_bound, Hold, HoldParams, HoldSample, InputGains};
use control::mission::{default_trajectory, MissionConfig};
use control::trajectory::{EndOfPath, Trajectory, Waypoints};
use control::{Controller, ControllerParams, Law};

/// The plant's coefficients `names` scaled by `factor` (what a vehicle built elsewhere differs
/// in: fin effectiveness, axial drag).
fn plant_with(names: &[&str], factor: f64) -> VehicleParams {
    let mut a = VehicleParams::remus100().to_array();
    for n in names {
        a[parameter_index(n).unwrap()] *= factor;
    }
    VehicleParams::from_array(&a)
}

/// Flies law 4 (`params`) on `plant` along `traj` for `duration` s.
fn fly_law4(
    plant: &VehicleParams,
    params: ControllerParams,
    traj: Trajectory,
    duration: f64,
) -> (Controller, control::mission::MissionLog) {
    let mut cfg = MissionConfig::for_trajectory(&traj);
    cfg.duration = duration;
    let mut c = Controller::new(params, &VehicleParams::remus100(), traj).unwrap();
    let log = control::mission::run(&Vehicle::new(*plant).unwrap(), &mut c, &cfg);
    assert!(log.failure.is_none(), "{:?}", log.failure);
    (c, log)
}

/// Law 4 with composite adaptation (what these tests are about; the default).
fn law4() -> ControllerParams {
    ControllerParams {
        law: Law::Adaptive,
        adaptive: control::AdaptiveParams::COMPOSITE,
        ..Default::default()
    }
}

fn relative_errors(est: &[f64; N_ADAPTIVE], truth: &[f64; N_ADAPTIVE]) -> Vec<f64> {
    (0..N_ADAPTIVE)
        .map(|i| ((est[i] - truth[i]) / truth[i]).abs())
        .collect()
}

#[test]
fn input_gains_and_composite_estimates_stay_inside_their_bounds_for_any_input() {
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let specials = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e300,
        -1e300,
        0.0,
    ];
    let pick = |rng: &mut ChaCha8Rng, scale: f64| {
        if rng.gen_bool(0.1) {
            specials[rng.gen_range(0..specials.len())]
        } else {
            rng.gen_range(-1.0..1.0) * scale * 10f64.powi(rng.gen_range(-3..3))
        }
    };
    // The gains alone, any rate and step.
    for _ in 0..2000 {
        let bound = rng.gen_range(1.01..10.0);
        let mut g = InputGains::new(bound);
        for _ in 0..20 {
            let rate = std::array::from_fn(|_| pick(&mut rng, 100.0));
            g.step(&rate, rng.gen_range(0.0..1.0));
            for i in 0..3 {
                let v = g.gain[i];
                assert!(v.is_finite() && v >= 1.0 / bound && v <= bound, "{v}");
            }
        }
    }
    // The whole composite update on random motions, commands and steps.
    let model = Vehicle::remus100();
    let p = HoldParams {
        composite_gamma: 5.0,
        current_gain: 0.5,
        fin_lag: 0.1,
        ..Default::default()
    };
    for _ in 0..300 {
        let mut hold = Hold::new(&p);
        let mut est = Estimator::new(coefficients(&VehicleParams::remus100()), 4.0);
        let mut t = 0.0;
        for _ in 0..30 {
            let eta: [f64; 6] =
                std::array::from_fn(|i| if i < 3 { 0.0 } else { pick(&mut rng, 0.5) });
            let nu: [f64; 6] = std::array::from_fn(|_| pick(&mut rng, 2.0));
            let h = rng.gen_range(0.001..0.5);
            t += h;
            let sample = HoldSample {
                time: t,
                trig: model::physics::euler_trig(&eta),
                nu,
                eta_dot: std::array::from_fn(|_| pick(&mut rng, 2.0)),
                tangent: [1.0, 0.0, 0.0],
                command: std::array::from_fn(|_| pick(&mut rng, 10.0)),
                thrust_saturated: rng.gen_bool(0.5),
                along_track_error: pick(&mut rng, 5.0),
                clock_rate: pick(&mut rng, 1.0),
            };
            // Non-finite inputs may be refused; whatever happens, the estimates stay inside.
            let _ = hold.update(&p, &model, &mut est, &sample, h);
            for i in 0..N_ADAPTIVE {
                let v = est.theta[i];
                assert!(v.is_finite() && v >= est.lower[i] && v <= est.upper[i]);
            }
            for i in 0..3 {
                let g = hold.gains.gain[i];
                assert!(g.is_finite() && g >= hold.gains.lower[i] && g <= hold.gains.upper[i]);
                assert!(hold.current[i].abs() <= p.max_current);
            }
            assert!(hold.governor.delay.is_finite() && hold.governor.delay >= 0.0);
        }
    }
}

#[test]
fn with_the_exact_model_on_the_exact_plant_the_estimates_stay_put() {
    let truth = VehicleParams::remus100();
    let (c, _) = fly_law4(&truth, law4(), default_trajectory(), 400.0);
    let worst = relative_errors(c.estimates(), &coefficients(&truth))
        .into_iter()
        .fold(0.0f64, f64::max);
    let gains = c.hold().expect("law 4").gains.gain;
    println!("largest relative estimate change {worst:.3}, input gains {gains:?}");
    // The filtered prediction error is zero up to the discretisation (the mass terms' product
    // is taken at the end of each step), which the least-excited coefficients see most.
    assert!(worst < 0.05, "{worst}");
    for g in gains {
        assert!((g - 1.0).abs() < 0.02, "{gains:?}");
    }
}

/// The shipped excitation mission (`missions/excitation.txt`: turns both ways, dives and
/// climbs, in the spirit of sea trials), flown as the scenarios fly it (1.5 m/s, 50 s ramp,
/// continuing straight past its end).
fn excitation_mission() -> Trajectory {
    let points = Waypoints::parse(include_str!("../../missions/excitation.txt")).unwrap();
    Trajectory::new(points, 1.5, 50.0)
        .unwrap()
        .with_end_of_path(EndOfPath::Continue)
}

#[test]
#[ignore = "target of issue 23 not met yet: 8 of 26 with the default law 4 (10 with excitation_floor 0.05 or lower, which make X_udot or N_rdot end 10-15 points farther on the paper path; ARCHITECTURE.md, Law 4)"]
fn on_an_excitation_mission_ten_coefficients_end_within_ten_percent() {
    let truth = VehicleParams::remus100();
    let params = ControllerParams {
        model_error: 0.3,
        model_error_pattern: ErrorPattern::MixedSign { seed: 2 },
        ..law4()
    };
    let (c, _) = fly_law4(&truth, params, excitation_mission(), 400.0);
    let err = relative_errors(c.estimates(), &coefficients(&truth));
    let within: Vec<&str> = (0..N_ADAPTIVE)
        .filter(|&i| err[i] < 0.1)
        .map(|i| ADAPTIVE_COEFFICIENTS[i])
        .collect();
    println!(
        "{} within 10 %: {within:?}; smallest Gram eigenvalue {:e}",
        within.len(),
        c.gram_smallest_eigenvalue().expect("law 4")
    );
    assert!(within.len() >= 10, "{within:?}");
}

#[test]
fn on_the_paper_path_no_estimate_ends_more_than_five_points_farther_from_the_truth() {
    let truth = VehicleParams::remus100();
    for (error, pattern) in [
        (-0.5, ErrorPattern::Uniform),
        (0.5, ErrorPattern::MixedSign { seed: 6 }),
    ] {
        let params = ControllerParams {
            model_error: error,
            model_error_pattern: pattern,
            ..law4()
        };
        let (c, _) = fly_law4(&truth, params, default_trajectory(), 400.0);
        let start = relative_errors(&c.estimator().prior, &coefficients(&truth));
        let end = relative_errors(c.estimates(), &coefficients(&truth));
        for i in 0..N_ADAPTIVE {
            println!(
                "{error} {pattern:?} {}: {:.0} -> {:.0} %",
                ADAPTIVE_COEFFICIENTS[i],
                100.0 * start[i],
                100.0 * end[i]
            );
            assert!(
                end[i] <= start[i] + 0.05,
                "{}: {} -> {}",
                ADAPTIVE_COEFFICIENTS[i],
                start[i],
                end[i]
            );
        }
    }
}

#[test]
#[ignore = "target of issue 23 not met yet: the stern-plane gain ends at 2.38, rudder 0.71 (the stern plane is at its limit 97 % of the time and depth is lost, for every law); the tracking-error term drags them: with adapt_gamma 0 they end at 0.500 and 0.510 (ARCHITECTURE.md, Law 4)"]
fn with_half_as_effective_fins_the_fin_effectiveness_estimates_end_within_ten_percent() {
    let plant = plant_with(&["Y_uudr", "N_uudr", "Z_uuds", "M_uuds"], 0.5);
    let (c, _) = fly_law4(&plant, law4(), default_trajectory(), 400.0);
    let [thrust, stern, rudder] = c.hold().expect("law 4").gains.gain;
    println!("input gains: thrust {thrust:.3}, stern plane {stern:.3}, rudder {rudder:.3}");
    assert!((stern - 0.5).abs() < 0.05, "stern plane {stern}");
    assert!((rudder - 0.5).abs() < 0.05, "rudder {rudder}");
}

#[test]
fn with_thrust_saturated_the_along_track_error_stays_below_the_governors_bound() {
    // Three times the axial drag: 1.5 m/s needs more than the 10 N the thruster has.
    let plant = plant_with(&["X_uu"], 3.0);
    let traj = default_trajectory();
    let u_max = traj.speed_profile().cruise_speed();
    let params = law4();
    let (mut c, log) = fly_law4(&plant, params, traj, 400.0);
    let saturated = log
        .samples
        .iter()
        .filter(|s| s.diagnostics.saturated[0])
        .count();
    let worst = log
        .samples
        .iter()
        .map(|s| s.diagnostics.errors.along_track)
        .fold(0.0f64, f64::max);
    let bound = governor_bound(&params.adaptive.hold, 0.02, u_max);
    println!(
        "thrust saturated in {saturated} of {} samples; along-track error at most {worst:.3} m \
         (bound {bound:.3} m); reference {:.1} s behind",
        log.samples.len(),
        c.hold().expect("law 4").governor.delay
    );
    assert!(saturated > log.samples.len() / 4, "the case must saturate");
    assert!(worst <= bound, "{worst} > {bound}");
    assert!(
        c.hold().expect("law 4").governor.delay > 1.0,
        "the reference waited"
    );
    // One warning, once.
    assert!(c.take_warning().is_some() || c.hold().expect("law 4").governor.warned);
    assert!(c.take_warning().is_none());
    // Without the governor the reference runs away (the failure the governor prevents).
    let mut off = law4();
    off.adaptive.hold.governor_width = 0.0;
    let (_, log) = fly_law4(&plant, off, default_trajectory(), 400.0);
    let runaway = log
        .samples
        .iter()
        .map(|s| s.diagnostics.errors.along_track)
        .fold(0.0f64, f64::max);
    assert!(runaway > bound, "{runaway}");
}

#[test]
fn the_dynamic_state_carries_every_new_state() {
    // Stop a mission half way, restore the state into a fresh controller, and both continue
    // identically.
    let plant = Vehicle::new(plant_with(&["X_uu"], 3.0)).unwrap();
    let traj = default_trajectory();
    let mut params = law4();
    params.model_error = -0.3;
    params.adaptive.hold.current_gain = 0.05;
    params.adaptive.hold.fin_lag = 0.1;
    let mut a = Controller::new(params, &VehicleParams::remus100(), traj.clone()).unwrap();
    let mut x = MissionConfig::for_trajectory(&traj).initial_state;
    let h = 0.02;
    let mut t = 0.0;
    let step = |c: &mut Controller, x: &mut [f64; 12], t: f64| {
        let (cmd, _) = c.output(t, x).unwrap();
        *x = plant.rk4_step(x, &cmd.as_array(), &[0.0; 3], h).unwrap();
        c.advance(h).unwrap();
        cmd
    };
    for _ in 0..3000 {
        step(&mut a, &mut x, t);
        t += h;
    }
    let state = a.dynamic_state();
    assert_eq!(state.len(), a.dynamic_state_len());
    let mut b = Controller::new(params, &VehicleParams::remus100(), traj).unwrap();
    b.set_dynamic_state(&state).unwrap();
    assert_eq!(b.dynamic_state(), state);
    let mut xb = x;
    for _ in 0..500 {
        let ca = step(&mut a, &mut x, t);
        let cb = step(&mut b, &mut xb, t);
        assert_eq!(ca, cb);
        t += h;
    }
    assert_eq!(a.dynamic_state(), b.dynamic_state());
}

/// The buoyancy column of the composite fit: a buoyancy change `ΔB` of the vehicle changes
/// the actuated rows' known force by `[ΔB t_z, 0, 0]` (an earth-fixed vertical force at the
/// origin, the centre of buoyancy), for any pose, motion and path tangent.
#[test]
fn a_buoyancy_error_is_a_vertical_force_seen_by_the_along_track_row_only() {
    let mut rng = ChaCha8Rng::seed_from_u64(29);
    let delta = 5.0;
    for _ in 0..200 {
        let mut params = random_vehicle(&mut rng);
        // The claim is about a vehicle whose origin is its centre of buoyancy.
        params.x_b = 0.0;
        params.z_b = 0.0;
        let mut a = params.to_array();
        a[parameter_index("buoyancy").unwrap()] += delta;
        let (v0, v1) = (
            Vehicle::new(params).unwrap(),
            Vehicle::new(VehicleParams::from_array(&a)).unwrap(),
        );
        let eta = random6(&mut rng, [50.0, 50.0, 20.0, 1.0, 1.2, 3.1]);
        let nu = random6(&mut rng, [2.0, 0.5, 0.5, 0.5, 0.5, 0.5]);
        let rd = random6(&mut rng, [2.0, 2.0, 1.0, 0.5, 0.5, 0.5]);
        let rdd = random6(&mut rng, [0.5, 0.5, 0.5, 0.3, 0.3, 0.3]);
        let t = random6(&mut rng, [1.0; 6]);
        let norm = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
        let tangent = [t[0] / norm, t[1] / norm, t[2] / norm];
        let r0 = v0
            .adaptive_regressor_actuated(&eta, &nu, &rd, &rdd, &tangent)
            .unwrap();
        let r1 = v1
            .adaptive_regressor_actuated(&eta, &nu, &rd, &rdd, &tangent)
            .unwrap();
        let expected = [delta * tangent[2], 0.0, 0.0];
        for row in 0..3 {
            let d = r1.tau_known[row] - r0.tau_known[row];
            assert!(
                (d - expected[row]).abs() < 1e-9 * (1.0 + r0.tau_known[row].abs()),
                "row {row}: {d} vs {}",
                expected[row]
            );
        }
        assert_eq!(r0.y, r1.y, "the regressor does not depend on the buoyancy");
    }
}

/// The current detector: in a beam current the composite fit (whose model has no current) is
/// frozen as soon as the current moves the vehicle, so the input gains and the buoyancy error
/// stay where they started; without a current it is not frozen and they adapt.
#[test]
fn in_a_current_the_composite_fit_is_frozen_and_leaves_gains_and_buoyancy_alone() {
    let truth = VehicleParams::remus100();
    let traj = default_trajectory();
    for (current, frozen) in [([0.0, -0.5, 0.0], true), ([0.0; 3], false)] {
        let mut cfg = MissionConfig::for_trajectory(&traj);
        cfg.duration = 150.0;
        cfg.current = current;
        let mut params = law4();
        params.model_error = 0.3;
        let mut c = Controller::new(params, &truth, traj.clone()).unwrap();
        let log = control::mission::run(&Vehicle::new(truth).unwrap(), &mut c, &cfg);
        assert!(log.failure.is_none(), "{:?}", log.failure);
        let hold = c.hold().expect("law 4");
        println!(
            "current {current:?}: frozen {}, gains {:?}, buoyancy error {:e} N, detected {:?}",
            hold.composite_frozen, hold.gains.gain, hold.buoyancy_error, hold.detected_current
        );
        assert_eq!(hold.composite_frozen, frozen);
        if frozen {
            // Only the first steps, before the current has moved the vehicle, are fitted.
            for g in hold.gains.gain {
                assert!((g - 1.0).abs() < 1e-3, "{g}");
            }
            assert!(hold.buoyancy_error.abs() < 0.01, "{}", hold.buoyancy_error);
            let seen = hold.detected_current[0].hypot(hold.detected_current[1]);
            assert!((seen - 0.5).abs() < 0.1, "{seen}");
        } else {
            assert!(hold.gains.gain.iter().any(|&g| g != 1.0));
        }
    }
}

/// The buoyancy error is identified where the path dives and climbs: on a neutrally buoyant
/// plant (the model is 7 N positively buoyant) the estimate ends within 10 % of the difference.
#[test]
fn on_a_neutrally_buoyant_plant_the_buoyancy_error_is_identified() {
    let model = VehicleParams::remus100();
    let mut a = model.to_array();
    let weight = a[parameter_index("mass").unwrap()] * 9.81;
    let truth = weight - a[parameter_index("buoyancy").unwrap()];
    a[parameter_index("buoyancy").unwrap()] = weight;
    let plant = VehicleParams::from_array(&a);
    let (c, _) = fly_law4(&plant, law4(), default_trajectory(), 400.0);
    let est = c.hold().expect("law 4").buoyancy_error;
    println!("buoyancy error: estimate {est:.3} N, truth {truth:.3} N");
    assert!((est - truth).abs() < 0.1 * truth.abs(), "{est} vs {truth}");
}

/// The crab-angle feed-forward: no current, no crab; in a current the velocity through the
/// water at heading `ψ_p + β` plus the current moves along the path, and `β̇` is the time
/// derivative of `β` along the mission's reference.
#[test]
fn the_crab_angle_makes_the_velocity_over_the_ground_follow_the_path() {
    use control::guidance::crab_angle;
    let traj = default_trajectory();
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let max = std::f64::consts::FRAC_PI_4;
    for _ in 0..500 {
        let t = rng.gen_range(0.0..400.0);
        let r = traj.reference(t);
        assert_eq!(
            crab_angle(&r, [0.0, 0.0, rng.gen_range(-1.0..1.0)], max),
            [0.0; 3]
        );
        let c = [rng.gen_range(-0.6..0.6), rng.gen_range(-0.6..0.6), 0.0];
        let [beta, rate, _] = crab_angle(&r, c, max);
        let v = r.along_track_speed * r.tangent[0].hypot(r.tangent[1]);
        if v < 1.0 {
            continue; // the start, where a large current asks for more than `max`
        }
        assert!(beta.abs() < max);
        // Through the water at the speed that makes the along-path ground speed `v`.
        let heading = r.psi_path + beta;
        let (sp, cp) = r.psi_path.sin_cos();
        let c_along = c[0] * cp + c[1] * sp;
        let water = (v - c_along) / beta.cos();
        let ground = [water * heading.cos() + c[0], water * heading.sin() + c[1]];
        let across = -ground[0] * sp + ground[1] * cp;
        let along = ground[0] * cp + ground[1] * sp;
        assert!(across.abs() < 1e-9, "across-path ground speed {across}");
        assert!((along - v).abs() < 1e-9, "along {along} vs {v}");
        // β̇ against a central difference along the reference.
        let d = 1e-4;
        let ahead = crab_angle(&traj.reference(t + d), c, max)[0];
        let behind = crab_angle(&traj.reference(t - d), c, max)[0];
        let numeric = (ahead - behind) / (2.0 * d);
        assert!(
            (numeric - rate).abs() < 1e-6 + 1e-3 * rate.abs(),
            "t {t}: rate {rate} vs {numeric}"
        );
    }
}

/// The current law 4 compensates. While the detector freezes the fit: the detected current
/// weighted by the speed ramp, never more than what was detected. Not frozen: with
/// `weak_current = 0` none (so with no current the law is the law without feed-forward); with
/// it, the leg observer's current (the detector's with `weak_yaw_rate = 0`) as it would be fed
/// forward frozen, times a weight in `[0, 1]` of its speed, 0 up to `weak_current`, 1 from
/// `weak_current_full`, linear between.
#[test]
fn the_law_uses_a_current_while_the_detector_sees_one_and_a_weak_one_scaled() {
    let p = HoldParams::default();
    assert!(p.weak_current > 0.0 && p.weak_current_full > p.weak_current);
    let only_frozen = HoldParams {
        weak_current: 0.0,
        ..p
    };
    let mut rng = ChaCha8Rng::seed_from_u64(37);
    for k in 0..2000 {
        let mut hold = Hold::new(&p);
        let speed = rng.gen_range(-1.0..3.0);
        // Half the draws in the weak range, where the weight is neither 0 nor 1.
        let size = if k % 2 == 0 { 0.1 } else { 2.0 };
        hold.detected_current = [rng.gen_range(-size..size), rng.gen_range(-size..size), 0.0];
        let detected = hold.detected_current;
        assert_eq!(hold.law_current(&only_frozen, speed), [0.0; 3]);
        let ungated = HoldParams {
            weak_yaw_rate: 0.0,
            ..p
        };
        let weak = hold.law_current(&ungated, speed);
        // With the gate, the leg observer's estimate (zero here) is the one fed forward.
        assert_eq!(hold.law_current(&p, speed), [0.0; 3]);
        hold.leg_current = detected;
        assert_eq!(hold.law_current(&p, speed), weak);
        hold.leg_current = [0.0; 3];
        hold.composite_frozen = true;
        let c = hold.law_current(&p, speed);
        assert_eq!(hold.law_current(&ungated, speed), c);
        assert_eq!(hold.law_current(&only_frozen, speed), c);
        let w = if speed <= 0.5 * p.current_speed {
            0.0
        } else if speed >= p.current_speed {
            1.0
        } else {
            c[0] / detected[0]
        };
        assert!((0.0..=1.0).contains(&w), "{w}");
        for i in 0..2 {
            assert!((c[i] - w * detected[i]).abs() <= 1e-12);
        }
        assert_eq!(c[2], 0.0);
        // Not frozen: the frozen feed-forward scaled by the weak-current weight.
        let magnitude = detected[0].hypot(detected[1]);
        let strength =
            ((magnitude - p.weak_current) / (p.weak_current_full - p.weak_current)).clamp(0.0, 1.0);
        for i in 0..3 {
            assert!(
                (weak[i] - strength * c[i]).abs() <= 1e-12,
                "{weak:?} vs {strength} × {c:?}"
            );
        }
        if magnitude <= p.weak_current {
            assert_eq!(weak, [0.0; 3]);
        }
        let off = HoldParams {
            current_feedforward: 0.0,
            ..p
        };
        assert_eq!(hold.law_current(&off, speed), [0.0; 3]);
        hold.composite_frozen = false;
        assert_eq!(hold.law_current(&off, speed), [0.0; 3]);
    }
    // The weight's end must lie above its start.
    for full in [p.weak_current, 0.0, f64::NAN] {
        let bad = HoldParams {
            weak_current_full: full,
            ..p
        };
        assert_eq!(bad.check().unwrap_err().0, "adapt_weak_current_full");
    }
    assert!(HoldParams {
        weak_current: 0.0,
        weak_current_full: 0.0,
        ..p
    }
    .check()
    .is_ok());
}

/// The leg observer learns only while the measured yaw rate is below the gate: in a turn it
/// holds its estimate, on a leg it moves towards the sway over the ground as the detector does.
#[test]
fn the_leg_observer_learns_only_off_turns() {
    let model = Vehicle::remus100();
    let p = HoldParams {
        composite_gamma: 0.0,
        ..Default::default()
    };
    assert!(p.weak_yaw_rate > 0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(47);
    for _ in 0..200 {
        let mut hold = Hold::new(&p);
        let mut est = Estimator::new(coefficients(&VehicleParams::remus100()), 4.0);
        let psi = rng.gen_range(-3.0..3.0);
        let sway = rng.gen_range(-0.2..0.2);
        let turning = rng.gen_bool(0.5);
        let r = if turning {
            p.weak_yaw_rate * rng.gen_range(1.0..20.0) * if rng.gen_bool(0.5) { 1.0 } else { -1.0 }
        } else {
            p.weak_yaw_rate * rng.gen_range(-0.99..0.99)
        };
        let sample = HoldSample {
            time: 0.0,
            trig: model::physics::euler_trig(&[0.0, 0.0, 0.0, 0.0, 0.0, psi]),
            nu: [1.5, sway, 0.0, 0.0, 0.0, r],
            eta_dot: [0.0; 6],
            tangent: [1.0, 0.0, 0.0],
            command: [0.0; 3],
            thrust_saturated: false,
            along_track_error: 0.0,
            clock_rate: 1.0,
        };
        for _ in 0..50 {
            hold.update(&p, &model, &mut est, &sample, 0.02).unwrap();
        }
        // The detector learns either way.
        let d = &hold.detected_current;
        assert!(sway == 0.0 || d[0].hypot(d[1]) > 0.0);
        if turning {
            assert_eq!(hold.leg_current, [0.0; 3]);
        } else {
            assert_eq!(hold.leg_current, hold.detected_current);
        }
    }
}

/// The noise detector estimates white velocity noise on a smooth motion, sees none without
/// it, and its estimate stays finite and non-negative for any input.
#[test]
fn the_noise_detector_estimates_white_velocity_noise_and_ignores_smooth_motion() {
    use control::adaptive::NoiseDetector;
    let p = HoldParams::default();
    let h = 0.02;
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    for sigma in [0.0, 0.002, 0.02, 0.05] {
        let mut d = NoiseDetector::default();
        for k in 0..5000 {
            let t = k as f64 * h;
            // A turning, accelerating vehicle: smooth at the sampling rate.
            let smooth = [
                1.5 * (1.0 - (-t / 20.0).exp()),
                0.1 * (0.3 * t).sin(),
                0.05 * (0.2 * t).cos(),
            ];
            let mut nu = [0.0; 6];
            for i in 0..3 {
                // Uniform noise of standard deviation sigma.
                nu[i] = smooth[i] + sigma * 3f64.sqrt() * rng.gen_range(-1.0..1.0);
            }
            d.update(&p, &nu, h);
        }
        println!("sigma {sigma}: estimate {:.5}", d.sigma());
        assert!(
            (d.sigma() - sigma).abs() < 0.2 * sigma + 1e-4,
            "{}",
            d.sigma()
        );
        assert_eq!(d.noisy, sigma > p.composite_max_noise);
        assert!(d.warmed_up());
    }
    let mut d = NoiseDetector::default();
    for _ in 0..2000 {
        let nu: [f64; 6] = std::array::from_fn(|_| match rng.gen_range(0..10) {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => 1e300,
            _ => rng.gen_range(-3.0..3.0),
        });
        d.update(&p, &nu, rng.gen_range(0.0..0.5));
        assert!(
            d.variance.is_finite() && d.variance >= 0.0,
            "{}",
            d.variance
        );
    }
}

/// In a current, with noisy velocity measurements, the state carries the current
/// feed-forward and the noise detector: a controller restored half way continues as the one
/// that ran.
#[test]
fn the_dynamic_state_carries_the_feed_forward_and_the_noise_detector() {
    let truth = VehicleParams::remus100();
    let plant = Vehicle::new(truth).unwrap();
    let traj = default_trajectory();
    let params = law4();
    let current = [0.0, -0.4, 0.0];
    let mut a = Controller::new(params, &truth, traj.clone()).unwrap();
    let mut x = MissionConfig::for_trajectory(&traj).initial_state;
    let h = 0.02;
    let mut t = 0.0;
    let mut rng = ChaCha8Rng::seed_from_u64(43);
    let mut noise = || -> [f64; 3] { std::array::from_fn(|_| rng.gen_range(-0.03..0.03)) };
    let step = |c: &mut Controller, x: &mut [f64; 12], t: f64, n: [f64; 3]| {
        let mut measured = *x;
        for i in 0..3 {
            measured[6 + i] += n[i];
        }
        let (cmd, _) = c.output(t, &measured).unwrap();
        *x = plant.rk4_step(x, &cmd.as_array(), &current, h).unwrap();
        c.advance(h).unwrap();
        cmd
    };
    for _ in 0..4000 {
        step(&mut a, &mut x, t, noise());
        t += h;
    }
    let hold = a.hold().expect("law 4");
    assert!(hold.composite_frozen && hold.noise_frozen);
    assert!(hold.law_current(&params.adaptive.hold, 1.5) != [0.0; 3]);
    let state = a.dynamic_state();
    assert_eq!(state.len(), a.dynamic_state_len());
    let mut b = Controller::new(params, &truth, traj).unwrap();
    b.set_dynamic_state(&state).unwrap();
    assert_eq!(b.dynamic_state(), state);
    let mut xb = x;
    for _ in 0..500 {
        let n = noise();
        let ca = step(&mut a, &mut x, t, n);
        let cb = step(&mut b, &mut xb, t, n);
        assert_eq!(ca, cb);
        t += h;
    }
    assert_eq!(a.dynamic_state(), b.dynamic_state());
}
