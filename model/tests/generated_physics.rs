//! The generated code against independent evidence: the nalgebra reference, finite
//! differences, energy conservation, structural properties and Prestero's trim conditions.

use model::physics::{index, PITCH_SINGULARITY_COS};
use model::reference;
use model::testing::random_vehicle;
use model::{PhysicsError, Vehicle, VehicleParams};
use nalgebra::{Matrix6, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_state(rng: &mut ChaCha8Rng) -> [f64; 12] {
    let mut x = [0.0; 12];
    for i in 0..3 {
        x[i] = rng.gen_range(-100.0..100.0);
    }
    x[3] = rng.gen_range(-3.1..3.1);
    x[4] = rng.gen_range(-1.45..1.45);
    x[5] = rng.gen_range(-3.1..3.1);
    x[6] = rng.gen_range(-0.5..2.5);
    for i in 7..9 {
        x[i] = rng.gen_range(-0.6..0.6);
    }
    for i in 9..12 {
        x[i] = rng.gen_range(-1.0..1.0);
    }
    x
}

fn random_input(rng: &mut ChaCha8Rng) -> ([f64; 3], [f64; 3]) {
    (
        [
            rng.gen_range(-5.0..20.0),
            rng.gen_range(-0.3..0.3),
            rng.gen_range(-0.3..0.3),
        ],
        [
            rng.gen_range(-0.5..0.5),
            rng.gen_range(-0.5..0.5),
            rng.gen_range(-0.1..0.1),
        ],
    )
}

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn rhs_equals_reference_on_random_states_and_vehicles() {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let mut worst = 0.0f64;
    for k in 0..2000 {
        let params = if k % 2 == 0 {
            VehicleParams::remus100()
        } else {
            random_vehicle(&mut rng)
        };
        let vehicle = Vehicle::new(params).unwrap();
        // REMUS runs the symmetric specialisation, the perturbed vehicles the general code.
        assert_eq!(vehicle.uses_symmetric_rhs(), k % 2 == 0);
        let x = random_state(&mut rng);
        let (u, c) = random_input(&mut rng);
        let got = vehicle.rhs(&x, &u, &c).unwrap();
        let want = reference::rhs(&params, &x, &u, &c).unwrap();
        // Compare kinematic and kinetic halves on their own scales.
        let e = max_rel(&got[..6], &want[..6]).max(max_rel(&got[6..], &want[6..]));
        worst = worst.max(e);
        assert!(
            e < 1e-12,
            "case {k}: relative error {e:e}\n got {got:?}\nwant {want:?}"
        );
    }
    println!("worst relative error over 2000 cases: {worst:e}");
}

#[test]
fn earth_fixed_terms_equal_reference() {
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    for k in 0..1000 {
        let params = if k % 2 == 0 {
            VehicleParams::remus100()
        } else {
            random_vehicle(&mut rng)
        };
        let vehicle = Vehicle::new(params).unwrap();
        let x = random_state(&mut rng);
        let eta: [f64; 6] = x[..6].try_into().unwrap();
        let nu: [f64; 6] = x[6..].try_into().unwrap();
        let got = vehicle.earth_fixed(&eta, &nu).unwrap();
        let want = reference::earth_fixed(
            &params,
            &Vector6::from_column_slice(&eta),
            &Vector6::from_column_slice(&nu),
        )
        .unwrap();
        let row_major = |m: &Matrix6<f64>| -> Vec<f64> { m.transpose().as_slice().to_vec() };
        for (name, g, w) in [
            ("M_eta", got.m_eta.to_vec(), row_major(&want.m_eta)),
            ("C_eta", got.c_eta.to_vec(), row_major(&want.c_eta)),
            ("D_eta", got.d_eta.to_vec(), row_major(&want.d_eta)),
            ("g_eta", got.g_eta.to_vec(), want.g_eta.as_slice().to_vec()),
            (
                "B_eta",
                got.b_eta.to_vec(),
                want.b_eta.transpose().as_slice().to_vec(),
            ),
        ] {
            let e = max_rel(&g, &w);
            assert!(e < 1e-12, "case {k} {name}: relative error {e:e}");
        }
    }
}

/// The controller's generated actuated force is the reference's earth-fixed terms selected by
/// `S` and applied to the shaped acceleration and the filter's velocity error (random unit
/// tangents, vehicles, states, inputs and surge speeds of `B`).
#[test]
fn actuated_force_equals_the_selected_reference_terms() {
    use nalgebra::{Matrix3x6, Vector3};
    let mut rng = ChaCha8Rng::seed_from_u64(78);
    for k in 0..1000 {
        let params = if k % 2 == 0 {
            VehicleParams::remus100()
        } else {
            random_vehicle(&mut rng)
        };
        let vehicle = Vehicle::new(params).unwrap();
        let x = random_state(&mut rng);
        let eta: [f64; 6] = x[..6].try_into().unwrap();
        let nu: [f64; 6] = x[6..].try_into().unwrap();
        let unit = |rng: &mut ChaCha8Rng| {
            Vector3::new(
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
            )
        };
        let t = unit(&mut rng).normalize();
        let shaped = unit(&mut rng);
        let gamma = unit(&mut rng);
        let b_surge = rng.gen_range(0.5..2.5);
        let tangent = [t[0], t[1], t[2]];
        let got = vehicle
            .actuated_force(
                &eta,
                &nu,
                &tangent,
                b_surge,
                &[shaped[0], shaped[1], shaped[2]],
                &[gamma[0], gamma[1], gamma[2]],
            )
            .unwrap();
        let b_only = vehicle
            .actuated_input_matrix(&eta, &tangent, b_surge)
            .unwrap();
        let (eta_v, nu_v) = (
            Vector6::from_column_slice(&eta),
            Vector6::from_column_slice(&nu),
        );
        let want = reference::earth_fixed(&params, &eta_v, &nu_v).unwrap();
        let mut nu_b = nu_v;
        nu_b[0] = b_surge;
        let want_b = reference::earth_fixed(&params, &eta_v, &nu_b).unwrap();
        let mut s = Matrix3x6::zeros();
        for i in 0..3 {
            s[(0, i)] = t[i];
        }
        s[(1, 4)] = 1.0;
        s[(2, 5)] = 1.0;
        let eta_dot = Vector6::from_column_slice(&model::physics::kinematics(&eta, &nu).unwrap());
        let cd = want.c_eta + want.d_eta;
        let parts = [
            s * want.m_eta * s.transpose() * shaped,
            s * (cd * eta_dot),
            s * want.g_eta,
            -(s * cd * s.transpose() * gamma),
        ];
        let want_tau: Vector3<f64> = parts.iter().sum();
        // Relative to the size of the terms, not of their sum (which may nearly cancel).
        let scale: f64 = parts.iter().map(|p| p.abs().max()).sum::<f64>();
        let e = (Vector3::from(got.tau_a) - want_tau).abs().max() / scale;
        assert!(
            e < 1e-11,
            "case {k} tau_a: relative error {e:e}\n got {:?}\nwant {want_tau:?}",
            got.tau_a
        );
        let row_major =
            |m: nalgebra::Matrix3<f64>| -> Vec<f64> { m.transpose().as_slice().to_vec() };
        for (name, g, w) in [
            ("B_a", got.b_a.to_vec(), row_major(s * want_b.b_eta)),
            ("B_a alone", b_only.to_vec(), row_major(s * want_b.b_eta)),
        ] {
            let e = max_rel(&g, &w);
            assert!(
                e < 1e-11,
                "case {k} {name}: relative error {e:e}\n got {g:?}\nwant {w:?}"
            );
        }
    }
}

/// A random case for law 4's regressor: Prestero's vehicle for even `k`, a random one for odd,
/// a random state, reference velocity and acceleration, and a random unit path tangent.
struct RegressorCase {
    vehicle: Vehicle,
    eta: [f64; 6],
    nu: [f64; 6],
    v_r: [f64; 6],
    a_r: [f64; 6],
    tangent: [f64; 3],
}

fn regressor_case(rng: &mut ChaCha8Rng, k: usize) -> RegressorCase {
    let params = if k.is_multiple_of(2) {
        VehicleParams::remus100()
    } else {
        random_vehicle(rng)
    };
    let vehicle = Vehicle::new(params).unwrap();
    let x = random_state(rng);
    let motion =
        |rng: &mut ChaCha8Rng| -> [f64; 6] { std::array::from_fn(|_| rng.gen_range(-1.0..1.0)) };
    let (v_r, a_r) = (motion(rng), motion(rng));
    let t = nalgebra::Vector3::new(
        rng.gen_range(-1.0..1.0),
        rng.gen_range(-1.0..1.0),
        rng.gen_range(-1.0..1.0),
    )
    .normalize();
    RegressorCase {
        vehicle,
        eta: x[..6].try_into().unwrap(),
        nu: x[6..].try_into().unwrap(),
        v_r,
        a_r,
        tangent: [t[0], t[1], t[2]],
    }
}

/// Law 4's regressor generated in the actuated coordinates is the full regressor selected by
/// `S` (random unit tangents, vehicles, states and reference motions).
#[test]
fn actuated_regressor_is_the_selected_full_regressor() {
    use model::physics::N_ADAPTIVE;
    let mut rng = ChaCha8Rng::seed_from_u64(79);
    for k in 0..500 {
        let RegressorCase {
            vehicle,
            eta,
            nu,
            v_r,
            a_r,
            tangent,
        } = regressor_case(&mut rng, k);
        let full = vehicle.adaptive_regressor(&eta, &nu, &v_r, &a_r).unwrap();
        let got = vehicle
            .adaptive_regressor_actuated(&eta, &nu, &v_r, &a_r, &tangent)
            .unwrap();
        // S picks t·(rows x, y, z), row θ and row ψ.
        let select = |rows: &dyn Fn(usize) -> f64| -> [f64; 3] {
            [
                tangent[0] * rows(0) + tangent[1] * rows(1) + tangent[2] * rows(2),
                rows(4),
                rows(5),
            ]
        };
        let mut want_y = vec![0.0; 3 * N_ADAPTIVE];
        for i in 0..N_ADAPTIVE {
            let col = select(&|r| full.y[r * N_ADAPTIVE + i]);
            for r in 0..3 {
                want_y[r * N_ADAPTIVE + i] = col[r];
            }
        }
        let want_tau = select(&|r| full.tau_known[r]);
        let e = max_rel(&got.y, &want_y).max(max_rel(&got.tau_known, &want_tau));
        assert!(e < 1e-11, "case {k}: relative error {e:e}");
    }
}

/// The entries `ACTUATED_REGRESSOR_PATTERN` calls structural zeros are exactly zero in law 4's
/// regressor, with and without a reference acceleration, for symmetric and general vehicles
/// (random states, reference motions and tangents).
#[test]
fn actuated_regressor_structural_zeros() {
    use model::physics::{ACTUATED_REGRESSOR_PATTERN, N_ADAPTIVE};
    assert_eq!(ACTUATED_REGRESSOR_PATTERN.len(), 3);
    let mut rng = ChaCha8Rng::seed_from_u64(83);
    let mut zeros_seen = 0;
    for k in 0..400 {
        let RegressorCase {
            vehicle,
            eta,
            nu,
            v_r,
            a_r,
            tangent,
        } = regressor_case(&mut rng, k);
        let at = |a: &[f64; 6]| {
            vehicle
                .adaptive_regressor_actuated(&eta, &nu, &v_r, a, &tangent)
                .unwrap()
        };
        let (with, without) = (at(&a_r), at(&[0.0; 6]));
        for r in 0..3 {
            let row = ACTUATED_REGRESSOR_PATTERN[r].as_bytes();
            assert_eq!(row.len(), N_ADAPTIVE);
            for i in 0..N_ADAPTIVE {
                let e = r * N_ADAPTIVE + i;
                if row[i] == b'.' {
                    zeros_seen += 1;
                    assert!(
                        with.y[e] == 0.0 && without.y[e] == 0.0,
                        "case {k}: Y_a[{r}][{i}] is called a structural zero"
                    );
                } else {
                    assert_eq!(row[i], b'x');
                }
            }
        }
    }
    assert!(zeros_seen > 0, "the pattern has structural zeros to check");
}

#[test]
fn jacobians_equal_central_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for k in 0..200 {
        let params = if k % 2 == 0 {
            VehicleParams::remus100()
        } else {
            random_vehicle(&mut rng)
        };
        let vehicle = Vehicle::new(params).unwrap();
        let x = random_state(&mut rng);
        let (u, c) = random_input(&mut rng);
        let lin = vehicle.linearize(&x, &u, &c).unwrap();
        assert_eq!(
            lin.dx,
            vehicle.rhs(&x, &u, &c).unwrap(),
            "rhs_jacobian's dx must equal rhs"
        );
        for j in 0..15 {
            let h = 1e-6 * (1.0 + if j < 12 { x[j].abs() } else { u[j - 12].abs() });
            let (mut xp, mut xm, mut up, mut um) = (x, x, u, u);
            if j < 12 {
                xp[j] += h;
                xm[j] -= h;
            } else {
                up[j - 12] += h;
                um[j - 12] -= h;
            }
            let fp = vehicle.rhs(&xp, &up, &c).unwrap();
            let fm = vehicle.rhs(&xm, &um, &c).unwrap();
            for i in 0..12 {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                let sym = if j < 12 {
                    lin.dfdx[i * 12 + j]
                } else {
                    lin.dfdu[i * 3 + j - 12]
                };
                assert!(
                    (fd - sym).abs() < 2e-6 * (1.0 + fd.abs()),
                    "case {k}: d f[{i}] / d var[{j}]: symbolic {sym} vs finite difference {fd}"
                );
            }
        }
    }
}

/// REMUS with damping, lift, restoring and inputs removed: `M ν' + C(ν)ν = 0`, which conserves
/// `½ νᵀ M ν` exactly.
fn conservative_vehicle() -> Vehicle {
    let mut p = VehicleParams::remus100();
    for v in [
        &mut p.X_uu,
        &mut p.Y_vv,
        &mut p.Y_rr,
        &mut p.Z_ww,
        &mut p.Z_qq,
        &mut p.K_pp,
        &mut p.M_ww,
        &mut p.M_qq,
        &mut p.N_vv,
        &mut p.N_rr,
        &mut p.Y_uv,
        &mut p.Z_uw,
    ] {
        *v = 0.0;
    }
    // Combined lift = exactly the added-mass part, so D's lift is zero.
    p.Y_ur = p.X_udot;
    p.Z_uq = -p.X_udot;
    p.M_uw = p.X_udot - p.Z_wdot;
    p.M_uq = -p.Z_qdot;
    p.N_uv = p.Y_vdot - p.X_udot;
    p.N_ur = p.Y_rdot;
    p.z_g = 0.0;
    p.buoyancy = p.weight();
    Vehicle::new(p).unwrap()
}

fn energy_drift(vehicle: &Vehicle, h: f64) -> f64 {
    let mut x = [0.0; 12];
    x[index::U] = 1.5;
    x[index::V] = 0.1;
    x[index::W] = 0.05;
    x[index::P] = 0.3;
    x[index::Q] = 0.02;
    x[index::R] = 0.1;
    let e0 = vehicle.kinetic_energy(&x);
    let steps = (100.0 / h).round() as usize;
    let mut worst = 0.0f64;
    for _ in 0..steps {
        x = vehicle.rk4_step(&x, &[0.0; 3], &[0.0; 3], h).unwrap();
        worst = worst.max(((vehicle.kinetic_energy(&x) - e0) / e0).abs());
    }
    worst
}

#[test]
fn kinetic_energy_is_conserved_and_rk4_is_fourth_order() {
    let vehicle = conservative_vehicle();
    let d1 = energy_drift(&vehicle, 0.01);
    let d2 = energy_drift(&vehicle, 0.005);
    println!(
        "relative energy drift over 100 s: h=0.01 {d1:e}, h=0.005 {d2:e}, ratio {}",
        d1 / d2
    );
    assert!(d1 < 1e-6, "drift {d1:e} at h = 0.01 s");
    // RK4's global error is O(h⁴); on this nearly oscillatory conservative motion the energy
    // error even falls as h⁵ (|R(iωh)|² = 1 − (ωh)⁶/72 per step), so the observed order of the
    // drift must lie between 4 and 5 (ratio 16 to 32), never below 4.
    let order = (d1 / d2).log2();
    assert!(
        (3.8..5.3).contains(&order),
        "observed order {order} (ratio {})",
        d1 / d2
    );
}

#[test]
fn earth_fixed_mass_is_spd_and_skew_property_holds() {
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let vehicle = Vehicle::remus100();
    for _ in 0..300 {
        let x = random_state(&mut rng);
        let eta: [f64; 6] = x[..6].try_into().unwrap();
        let nu: [f64; 6] = x[6..].try_into().unwrap();
        let ef = vehicle.earth_fixed(&eta, &nu).unwrap();
        let m = Matrix6::from_row_slice(&ef.m_eta);
        assert!(
            (m - m.transpose()).norm() <= 1e-12 * m.norm(),
            "M_eta not symmetric"
        );
        assert!(
            m.cholesky().is_some(),
            "M_eta not positive definite at {eta:?}"
        );
        // sᵀ(M_η' − 2C_η)s = 0, with M_η' by central differences along η' = J ν.
        let eta_dot = &vehicle.rhs(&x, &[0.0; 3], &[0.0; 3]).unwrap()[..6];
        let h = 1e-6;
        let shifted = |sign: f64| {
            let e: [f64; 6] = std::array::from_fn(|i| eta[i] + sign * h * eta_dot[i]);
            Matrix6::from_row_slice(&vehicle.earth_fixed(&e, &nu).unwrap().m_eta)
        };
        let m_dot = (shifted(1.0) - shifted(-1.0)) / (2.0 * h);
        let c = Matrix6::from_row_slice(&ef.c_eta);
        let s = Vector6::from_fn(|_, _| rng.gen_range(-1.0..1.0));
        let q = (s.transpose() * (m_dot - 2.0 * c) * s)[0];
        let scale = (s.abs().transpose() * (m_dot.abs() + 2.0 * c.abs()) * s.abs())[0];
        assert!(
            q.abs() < 1e-6 * scale.max(1e-9),
            "s'(M'-2C)s = {q} (scale {scale})"
        );
    }
}

fn trim_vehicle(with_prop_torque: bool) -> (Vehicle, f64) {
    let mut p = VehicleParams::remus100();
    p.buoyancy = p.weight();
    if !with_prop_torque {
        p.K_prop = 0.0;
    }
    let u0 = (p.X_prop / -p.X_uu).sqrt();
    (Vehicle::new(p).unwrap(), u0)
}

#[test]
fn cruise_trim_is_an_exact_equilibrium() {
    let (vehicle, u0) = trim_vehicle(false);
    assert!((u0 - 1.5436).abs() < 1e-3, "trim speed {u0}");
    let mut x = [0.0; 12];
    x[index::U] = u0;
    x[index::Z] = 10.0;
    let dx = vehicle
        .rhs(&x, &[vehicle.params().X_prop, 0.0, 0.0], &[0.0; 3])
        .unwrap();
    assert!((dx[index::X] - u0).abs() < 1e-15);
    for (i, d) in dx.iter().enumerate().skip(1) {
        assert!(d.abs() < 1e-12, "x'[{i}] = {d} at trim");
    }
}

#[test]
fn propeller_torque_balances_at_prestero_roll_offset() {
    let (vehicle, u0) = trim_vehicle(true);
    let p = *vehicle.params();
    let phi = (p.K_prop / (p.z_g * p.weight())).asin();
    assert!(
        (phi.to_degrees() + 5.3).abs() < 0.1,
        "roll offset {} deg",
        phi.to_degrees()
    );
    let mut x = [0.0; 12];
    x[index::U] = u0;
    let level = vehicle.rhs(&x, &[p.X_prop, 0.0, 0.0], &[0.0; 3]).unwrap();
    assert!(
        level[index::P].abs() > 0.1,
        "the torque must roll a level vehicle"
    );
    x[index::PHI] = phi;
    let dx = vehicle.rhs(&x, &[p.X_prop, 0.0, 0.0], &[0.0; 3]).unwrap();
    assert!(
        dx[index::P].abs() < 1e-12,
        "p' = {} at phi = {phi}",
        dx[index::P]
    );
}

#[test]
fn pitch_singularity_is_an_error_not_nan() {
    let vehicle = Vehicle::remus100();
    for theta in [
        std::f64::consts::FRAC_PI_2,
        -std::f64::consts::FRAC_PI_2,
        std::f64::consts::FRAC_PI_2 - 1e-4,
    ] {
        let mut x = [0.0; 12];
        x[index::THETA] = theta;
        x[index::U] = 1.0;
        assert!(theta.cos().abs() < PITCH_SINGULARITY_COS);
        let e = vehicle.rhs(&x, &[0.0; 3], &[0.0; 3]).unwrap_err();
        assert!(matches!(e, PhysicsError::PitchSingularity { .. }), "{e}");
        assert!(e.to_string().contains("singularity"));
        assert!(vehicle.rk4_step(&x, &[0.0; 3], &[0.0; 3], 0.02).is_err());
        assert!(vehicle
            .earth_fixed(&x[..6].try_into().unwrap(), &[0.0; 6])
            .is_err());
    }
}

#[test]
fn non_finite_arguments_are_named_errors() {
    let vehicle = Vehicle::remus100();
    let mut x = [0.0; 12];
    x[index::Q] = f64::NAN;
    let e = vehicle.rhs(&x, &[0.0; 3], &[0.0; 3]).unwrap_err();
    assert!(e.to_string().contains("`q`"), "{e}");
    let e = vehicle
        .rhs(&[0.0; 12], &[0.0, f64::INFINITY, 0.0], &[0.0; 3])
        .unwrap_err();
    assert!(e.to_string().contains("stern_plane"), "{e}");
    let e = vehicle
        .rk4_step(&[0.0; 12], &[0.0; 3], &[0.0; 3], -0.1)
        .unwrap_err();
    assert!(matches!(e, PhysicsError::BadStep { .. }));
}

#[test]
fn integrate_substeps_evenly() {
    let vehicle = Vehicle::remus100();
    let mut x = [0.0; 12];
    x[index::U] = 1.0;
    let u = [3.0, 0.05, -0.05];
    let a = vehicle.integrate(&x, &u, &[0.0; 3], 0.1, 0.02).unwrap();
    let mut b = x;
    for _ in 0..5 {
        b = vehicle.rk4_step(&b, &u, &[0.0; 3], 0.02).unwrap();
    }
    assert_eq!(a, b, "0.1 s in 0.02 s steps must be five plain RK4 steps");
    let c = vehicle.integrate(&x, &u, &[0.0; 3], 0.03, 0.02).unwrap();
    let mut d = x;
    for _ in 0..2 {
        d = vehicle.rk4_step(&d, &u, &[0.0; 3], 0.015).unwrap();
    }
    assert_eq!(c, d);
}

#[test]
fn parameter_files_are_validated_with_the_field_named() {
    let good = model::vehicle::REMUS100_TOML;
    assert!(VehicleParams::from_toml_str(good).is_ok());
    let bad = good.replace("mass = 30.479103", "mass = -30.0");
    let e = VehicleParams::from_toml_str(&bad).unwrap_err().to_string();
    assert!(e.contains("`mass`"), "{e}");
    let bad = good.replace("Z_wdot = -35.5", "Z_wdot = 60.0");
    let e = VehicleParams::from_toml_str(&bad).unwrap_err().to_string();
    assert!(e.contains("positive definite"), "{e}");
    let bad = good.replace("N_vdot = 1.93", "N_vdot = 2.5");
    let e = VehicleParams::from_toml_str(&bad).unwrap_err().to_string();
    assert!(e.contains("N_vdot") && e.contains("symmetric"), "{e}");
    let bad = good.replace("X_uu = -1.62\n", "");
    let e = VehicleParams::from_toml_str(&bad).unwrap_err().to_string();
    assert!(e.contains("X_uu"), "{e}");
    let bad = good.replace("X_uu = -1.62", "X_uu = -1.62\nX_uuu = 3.0");
    let e = VehicleParams::from_toml_str(&bad).unwrap_err().to_string();
    assert!(e.contains("X_uuu"), "{e}");
    let bad = good.replace("K_pp = -0.130", "K_pp = nan");
    let e = VehicleParams::from_toml_str(&bad).unwrap_err().to_string();
    assert!(e.contains("K_pp"), "{e}");
}

#[test]
fn preset_constant_equals_the_parsed_preset() {
    assert_eq!(
        VehicleParams::from_array(&model::vehicle::REMUS100_VALUES),
        VehicleParams::remus100()
    );
}

#[test]
fn rotation_matches_the_generated_kinematics() {
    let eta = [0.0, 0.0, 0.0, 0.3, -0.4, 2.0];
    let nu = [1.0, -0.5, 0.2, 0.0, 0.0, 0.0];
    let r = model::physics::rotation(eta[3], eta[4], eta[5]);
    let rate = model::physics::kinematics(&eta, &nu).unwrap();
    for i in 0..3 {
        let want: f64 = (0..3).map(|k| r[i][k] * nu[k]).sum();
        assert!((rate[i] - want).abs() < 1e-15);
    }
}

#[test]
fn overflowing_states_are_errors_not_nan() {
    // Finite but absurd velocities overflow the quadratic terms: an error, not NaN.
    let vehicle = Vehicle::remus100();
    let mut x = [0.0; 12];
    x[index::U] = 1e200;
    x[index::W] = -1e200;
    let e = vehicle.rhs(&x, &[0.0; 3], &[0.0; 3]).unwrap_err();
    assert!(matches!(e, PhysicsError::Overflow { .. }), "{e}");
    assert!(e.to_string().contains("overflowed"), "{e}");
    assert!(vehicle.linearize(&x, &[0.0; 3], &[0.0; 3]).is_err());
    assert!(vehicle
        .earth_fixed(&x[..6].try_into().unwrap(), &x[6..].try_into().unwrap())
        .is_err());
}
