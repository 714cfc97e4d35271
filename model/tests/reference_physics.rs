//! Properties of the reference physics (`model::reference`): structure of M, C, J, equilibria,
//! currents, the pitch singularity and the earth-fixed form.

use model::reference::{
    added_mass, coriolis, coriolis_added_mass, coriolis_rigid_body, damping, earth_fixed,
    input_matrix, jacobian_j, jacobian_j_dot, jacobian_j_inverse, jacobian_j_partials,
    kinetic_energy, mass_matrix, prestero_forces, restoring, rhs, rigid_body_mass, rotation,
    ReferenceError,
};
use model::VehicleParams;
use nalgebra::{Matrix6, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N_SAMPLES: usize = 200;

fn rng() -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(0x5EED_2001)
}

/// A random body velocity of plausible size (|u| ≤ 2.5 m/s, |v|, |w| ≤ 1 m/s, rates ≤ 1 rad/s).
fn random_nu(rng: &mut ChaCha8Rng) -> Vector6<f64> {
    Vector6::new(
        rng.gen_range(-2.5..2.5),
        rng.gen_range(-1.0..1.0),
        rng.gen_range(-1.0..1.0),
        rng.gen_range(-1.0..1.0),
        rng.gen_range(-1.0..1.0),
        rng.gen_range(-1.0..1.0),
    )
}

/// A random pose away from the pitch singularity (|θ| ≤ 1.2 rad).
fn random_eta(rng: &mut ChaCha8Rng) -> Vector6<f64> {
    Vector6::new(
        rng.gen_range(-50.0..50.0),
        rng.gen_range(-50.0..50.0),
        rng.gen_range(0.0..30.0),
        rng.gen_range(-3.1..3.1),
        rng.gen_range(-1.2..1.2),
        rng.gen_range(-3.1..3.1),
    )
}

/// REMUS with every coupling that it lacks switched on: an off-centre CG and CB, products of
/// inertia, and a non-axisymmetric added mass (so the generic structure is exercised).
fn asymmetric_vehicle() -> VehicleParams {
    let mut p = VehicleParams::remus100();
    p.x_g = 0.012;
    p.y_g = -0.004;
    p.x_b = -0.006;
    p.y_b = 0.002;
    p.z_b = -0.003;
    p.I_xy = 0.011;
    p.I_xz = -0.021;
    p.I_yz = 0.017;
    p.Y_vdot = -31.0;
    p.Y_rdot = 2.6;
    p.N_vdot = 2.6;
    p.Z_qdot = -1.1;
    p.M_wdot = -1.1;
    p.M_qdot = -5.3;
    p.validate().expect("the test vehicle is valid");
    p
}

fn vehicles() -> [VehicleParams; 2] {
    [VehicleParams::remus100(), asymmetric_vehicle()]
}

fn state(eta: &Vector6<f64>, nu: &Vector6<f64>) -> [f64; 12] {
    let mut x = [0.0; 12];
    x[0..6].copy_from_slice(eta.as_slice());
    x[6..12].copy_from_slice(nu.as_slice());
    x
}

fn nu_dot(x: &[f64; 12]) -> Vector6<f64> {
    Vector6::from_column_slice(&x[6..12])
}

fn eta_dot(x: &[f64; 12]) -> Vector6<f64> {
    Vector6::from_column_slice(&x[0..6])
}

#[test]
fn coriolis_matrices_are_skew_symmetric() {
    let mut rng = rng();
    for p in vehicles() {
        for _ in 0..N_SAMPLES {
            let nu = random_nu(&mut rng);
            for (name, c) in [
                ("C_RB", coriolis_rigid_body(&p, &nu)),
                ("C_A", coriolis_added_mass(&p, &nu)),
            ] {
                let norm = c.norm();
                assert!(norm > 1e-3, "{name} is trivially zero at {nu}");
                let asym = (c + c.transpose()).norm();
                assert!(
                    asym <= 1e-14 * norm,
                    "{name} + {name}ᵀ = {asym:e} at ν = {nu}"
                );
                // Skew symmetry means C does no work: νᵀ C ν = 0.
                let work = nu.dot(&(c * nu));
                assert!(work.abs() <= 1e-12 * norm * nu.norm_squared());
            }
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_and_matches_the_parameter_table() {
    for p in vehicles() {
        let m = mass_matrix(&p);
        assert_eq!(m, m.transpose(), "M must be exactly symmetric");
        assert_eq!(m, rigid_body_mass(&p) + added_mass(&p));
        let eigen = m.symmetric_eigen();
        let min = eigen.eigenvalues.min();
        assert!(min > 0.0, "smallest eigenvalue of M is {min}");
        assert!(m.cholesky().is_some());
        // The crate's own (array-based) mass matrix used for validation agrees entry by entry.
        let table = p.mass_matrix();
        for (i, row) in table.iter().enumerate() {
            for (j, value) in row.iter().enumerate() {
                assert_eq!(m[(i, j)], *value, "M[{i}][{j}]");
            }
        }
    }
    // M_A alone is positive definite for REMUS (the added-mass derivatives are negative).
    let ma = added_mass(&VehicleParams::remus100());
    assert!(ma.symmetric_eigen().eigenvalues.min() > 0.0);
}

#[test]
fn jacobian_times_its_inverse_is_identity() {
    let mut rng = rng();
    for _ in 0..N_SAMPLES {
        let eta = random_eta(&mut rng);
        let j = jacobian_j(&eta);
        let j_inv = jacobian_j_inverse(&eta).expect("away from the singularity");
        let err = (j * j_inv - Matrix6::identity()).norm();
        assert!(err < 1e-12, "J J⁻¹ − I = {err:e} at η = {eta}");
        let err = (j_inv * j - Matrix6::identity()).norm();
        assert!(err < 1e-12, "J⁻¹ J − I = {err:e} at η = {eta}");
        // R is a proper rotation.
        let r = rotation(&eta);
        assert!((r.transpose() * r - nalgebra::Matrix3::identity()).norm() < 1e-14);
        assert!((r.determinant() - 1.0).abs() < 1e-14);
    }
}

/// REMUS with buoyancy equal to weight and no propeller torque.
fn neutral_remus_without_prop_torque() -> VehicleParams {
    let mut p = VehicleParams::remus100();
    p.buoyancy = p.weight();
    p.K_prop = 0.0;
    p
}

fn trim_speed(p: &VehicleParams) -> f64 {
    (p.X_prop / -p.X_uu).sqrt()
}

#[test]
fn straight_level_run_at_trim_speed_is_an_equilibrium() {
    let p = neutral_remus_without_prop_torque();
    let u0 = trim_speed(&p);
    assert!((u0 - 1.544).abs() < 1e-3, "trim speed {u0}");
    let eta = Vector6::new(3.0, -4.0, 10.0, 0.0, 0.0, 0.8);
    let nu = Vector6::new(u0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let x_dot = rhs(&p, &state(&eta, &nu), &[p.X_prop, 0.0, 0.0], &[0.0; 3]).unwrap();
    let nd = nu_dot(&x_dot);
    assert!(nd.amax() < 1e-12, "ν' = {nd}");
    let expected = Vector6::new(u0 * 0.8f64.cos(), u0 * 0.8f64.sin(), 0.0, 0.0, 0.0, 0.0);
    assert!((eta_dot(&x_dot) - expected).amax() < 1e-14);

    // And the equilibrium is not a trivial one: 10 % more thrust accelerates the vehicle.
    let x_dot = rhs(
        &p,
        &state(&eta, &nu),
        &[1.1 * p.X_prop, 0.0, 0.0],
        &[0.0; 3],
    )
    .unwrap();
    assert!(nu_dot(&x_dot)[0] > 1e-3);
}

#[test]
fn propeller_torque_is_balanced_by_a_roll_angle() {
    let mut p = VehicleParams::remus100();
    p.buoyancy = p.weight();
    let u0 = trim_speed(&p);
    let nu = Vector6::new(u0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let input = [p.X_prop, 0.0, 0.0];

    let phi = (p.K_prop / (p.z_g * p.weight())).asin();
    assert!(
        (phi.to_degrees() + 5.3).abs() < 0.05,
        "balance angle {}°",
        phi.to_degrees()
    );
    let eta = Vector6::new(0.0, 0.0, 5.0, phi, 0.0, -1.3);
    let x_dot = rhs(&p, &state(&eta, &nu), &input, &[0.0; 3]).unwrap();
    let nd = nu_dot(&x_dot);
    assert!(nd[3].abs() < 1e-12, "p' = {} at the balance angle", nd[3]);
    assert!(nd.amax() < 1e-12, "ν' = {nd} at the balance angle");

    // Level, the propeller torque is unbalanced and spins the vehicle up.
    let eta = Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, -1.3);
    let x_dot = rhs(&p, &state(&eta, &nu), &input, &[0.0; 3]).unwrap();
    let p_dot = nu_dot(&x_dot)[3];
    assert!(
        p_dot < -0.1,
        "p' = {p_dot} level (K_prop < 0 should roll to port)"
    );
}

#[test]
fn free_drift_moves_with_the_current() {
    let mut p = VehicleParams::remus100();
    p.buoyancy = p.weight();
    let current = [0.4, -0.25, 0.05];
    for psi in [0.0, 0.7, -2.4] {
        let eta = Vector6::new(12.0, 7.0, 20.0, 0.0, 0.0, psi);
        let vc_body = rotation(&eta).transpose() * Vector3::from(current);
        let nu = Vector6::new(vc_body.x, vc_body.y, vc_body.z, 0.0, 0.0, 0.0);
        let x_dot = rhs(&p, &state(&eta, &nu), &[0.0; 3], &current).unwrap();
        assert!(nu_dot(&x_dot).amax() < 1e-14, "ν' = {}", nu_dot(&x_dot));
        let ed = eta_dot(&x_dot);
        for k in 0..3 {
            assert!((ed[k] - current[k]).abs() < 1e-14, "position rate {ed}");
        }
        assert!(ed.fixed_rows::<3>(3).amax() < 1e-15);

        // At rest in the same current the water pushes the vehicle: not an equilibrium.
        let x_dot = rhs(&p, &state(&eta, &Vector6::zeros()), &[0.0; 3], &current).unwrap();
        assert!(nu_dot(&x_dot).amax() > 1e-3);
    }
}

/// The current handling of `rhs` against the alternative form of Fossen's Property 8.1:
/// `M_RB ν' + C_RB(ν)ν + M_A ν_r' + C_A(ν_r)ν_r + D(ν_r)ν_r + g(η) = B(ν_r)u` with
/// `ν_r' = ν' + [ω × Rᵀv_c; 0]`.
#[test]
fn rhs_with_current_satisfies_the_earth_relative_rigid_body_equation() {
    let mut rng = rng();
    for p in vehicles() {
        for _ in 0..N_SAMPLES {
            let eta = random_eta(&mut rng);
            let nu = random_nu(&mut rng);
            let current = [
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-0.2..0.2),
            ];
            let input = [
                rng.gen_range(0.0..10.0),
                rng.gen_range(-0.3..0.3),
                rng.gen_range(-0.3..0.3),
            ];
            let x_dot = rhs(&p, &state(&eta, &nu), &input, &current).unwrap();
            let nd = nu_dot(&x_dot);

            let vc = rotation(&eta).transpose() * Vector3::from(current);
            let nu_c = Vector6::new(vc.x, vc.y, vc.z, 0.0, 0.0, 0.0);
            let nu_r = nu - nu_c;
            let turn = Vector3::new(nu[3], nu[4], nu[5]).cross(&vc);
            let nu_r_dot = nd + Vector6::new(turn.x, turn.y, turn.z, 0.0, 0.0, 0.0);

            let terms = [
                rigid_body_mass(&p) * nd,
                coriolis_rigid_body(&p, &nu) * nu,
                added_mass(&p) * nu_r_dot,
                coriolis_added_mass(&p, &nu_r) * nu_r,
                damping(&p, &nu_r) * nu_r,
                restoring(&p, &eta),
                -(input_matrix(&p, &nu_r) * Vector3::from(input)),
            ];
            let residual: Vector6<f64> = terms.iter().sum();
            let scale: f64 = terms.iter().map(|t| t.amax()).sum();
            assert!(
                residual.amax() <= 1e-12 * scale,
                "residual {residual} (scale {scale})"
            );
            assert!((eta_dot(&x_dot) - jacobian_j(&eta) * nu).amax() == 0.0);
        }
    }
}

/// Without current, `d/dt ½νᵀMν = νᵀ(Bu − Dν − g)`: C does no work.
#[test]
fn kinetic_energy_rate_is_the_power_of_the_non_conservative_and_restoring_forces() {
    let mut rng = rng();
    for p in vehicles() {
        for _ in 0..N_SAMPLES {
            let eta = random_eta(&mut rng);
            let nu = random_nu(&mut rng);
            let input = [rng.gen_range(0.0..10.0), 0.2, -0.1];
            let x_dot = rhs(&p, &state(&eta, &nu), &input, &[0.0; 3]).unwrap();
            let nd = nu_dot(&x_dot);
            let rate = nu.dot(&(mass_matrix(&p) * nd));
            let power_terms = [
                nu.dot(&(input_matrix(&p, &nu) * Vector3::from(input))),
                -nu.dot(&(damping(&p, &nu) * nu)),
                -nu.dot(&restoring(&p, &eta)),
            ];
            let power: f64 = power_terms.iter().sum();
            let scale = power_terms.iter().map(|t| t.abs()).sum::<f64>()
                + nu.dot(&(coriolis(&p, &nu) * nu)).abs()
                + 1.0;
            assert!((rate - power).abs() <= 1e-11 * scale, "{rate} vs {power}");
            // ½νᵀMν along ν' agrees with the FD derivative of kinetic_energy.
            let h = 1e-6;
            let fd = (kinetic_energy(&p, &(nu + nd * h)) - kinetic_energy(&p, &(nu - nd * h)))
                / (2.0 * h);
            assert!((fd - rate).abs() <= 1e-6 * (1.0 + rate.abs()));
        }
    }
}

#[test]
fn rhs_reports_the_pitch_singularity() {
    let p = VehicleParams::remus100();
    let nu = Vector6::new(1.5, 0.0, 0.0, 0.0, 0.1, 0.0);
    for theta in [
        std::f64::consts::FRAC_PI_2,
        -std::f64::consts::FRAC_PI_2,
        3.0 * std::f64::consts::FRAC_PI_2,
    ] {
        let eta = Vector6::new(0.0, 0.0, 0.0, 0.1, theta, 0.2);
        assert_eq!(
            rhs(&p, &state(&eta, &nu), &[1.0, 0.0, 0.0], &[0.0; 3]),
            Err(ReferenceError::PitchSingularity)
        );
        assert_eq!(
            earth_fixed(&p, &eta, &nu),
            Err(ReferenceError::PitchSingularity)
        );
        assert_eq!(
            jacobian_j_inverse(&eta),
            Err(ReferenceError::PitchSingularity)
        );
    }
    // Close to, but not at, the singularity the result is finite.
    let eta = Vector6::new(0.0, 0.0, 0.0, 0.1, std::f64::consts::FRAC_PI_2 - 1e-6, 0.2);
    let x_dot = rhs(&p, &state(&eta, &nu), &[1.0, 0.0, 0.0], &[0.0; 3]).unwrap();
    assert!(x_dot.iter().all(|v| v.is_finite()));
    assert!(!ReferenceError::PitchSingularity.to_string().is_empty());
}

#[test]
fn jacobian_partials_match_central_differences() {
    let mut rng = rng();
    let h = 1e-6;
    for _ in 0..N_SAMPLES {
        let eta = random_eta(&mut rng);
        let partials = jacobian_j_partials(&eta);
        for k in 0..6 {
            let mut plus = eta;
            let mut minus = eta;
            plus[k] += h;
            minus[k] -= h;
            let fd = (jacobian_j(&plus) - jacobian_j(&minus)) / (2.0 * h);
            let analytic = if k < 3 {
                Matrix6::zeros()
            } else {
                partials[k - 3]
            };
            let err = (fd - analytic).amax();
            assert!(
                err <= 1e-7 * (1.0 + analytic.amax()),
                "∂J/∂η_{k} off by {err:e} at η = {eta}"
            );
        }
    }
}

#[test]
fn jacobian_dot_matches_the_derivative_along_the_motion() {
    let mut rng = rng();
    let h = 1e-6;
    for _ in 0..N_SAMPLES {
        let eta = random_eta(&mut rng);
        let nu = random_nu(&mut rng);
        let eta_dot = jacobian_j(&eta) * nu;
        let fd = (jacobian_j(&(eta + eta_dot * h)) - jacobian_j(&(eta - eta_dot * h))) / (2.0 * h);
        let j_dot = jacobian_j_dot(&eta, &nu);
        assert!((fd - j_dot).amax() <= 1e-6 * (1.0 + j_dot.amax()));
    }
}

/// `sᵀ(Ṁ_η − 2C_η)s = 0`, with `Ṁ_η` by central differences along `η' = J(η)ν`.
#[test]
fn earth_fixed_mass_derivative_minus_twice_coriolis_is_skew() {
    let mut rng = rng();
    let h = 1e-5;
    for p in vehicles() {
        let mut max_coriolis_part: f64 = 0.0;
        for _ in 0..N_SAMPLES {
            let eta = random_eta(&mut rng);
            let nu = random_nu(&mut rng);
            let s = random_nu(&mut rng);
            let ef = earth_fixed(&p, &eta, &nu).unwrap();
            let eta_dot = jacobian_j(&eta) * nu;
            let m_plus = earth_fixed(&p, &(eta + eta_dot * h), &nu).unwrap().m_eta;
            let m_minus = earth_fixed(&p, &(eta - eta_dot * h), &nu).unwrap().m_eta;
            let m_eta_dot = (m_plus - m_minus) / (2.0 * h);

            let form_m = s.dot(&(m_eta_dot * s));
            let form_c = 2.0 * s.dot(&(ef.c_eta * s));
            let scale = s.norm_squared() * (m_eta_dot.norm() + 2.0 * ef.c_eta.norm());
            assert!(
                (form_m - form_c).abs() <= 1e-6 * scale,
                "sᵀṀs = {form_m}, 2sᵀCs = {form_c} (scale {scale})"
            );
            max_coriolis_part = max_coriolis_part.max(form_c.abs() / scale);

            // The other earth-fixed terms are the body-frame ones pulled back by J⁻ᵀ.
            let j_inv = jacobian_j_inverse(&eta).unwrap();
            let jt = j_inv.transpose();
            let mm = mass_matrix(&p);
            assert!((ef.m_eta - jt * mm * j_inv).amax() <= 1e-12 * ef.m_eta.amax());
            assert!((ef.g_eta - jt * restoring(&p, &eta)).amax() <= 1e-9);
            // M_η is symmetric positive definite.
            assert!(
                (ef.m_eta - ef.m_eta.transpose()).amax() <= 1e-12 * ef.m_eta.amax(),
                "M_η not symmetric"
            );
            assert!(ef.m_eta.cholesky().is_some());
            // Body- and earth-frame forms give the same acceleration work: with η' = Jν,
            // η'ᵀ D_η η' = νᵀ D ν and η'ᵀ B_η = νᵀ B.
            let work_d = eta_dot.dot(&(ef.d_eta * eta_dot));
            let body_d = nu.dot(&(damping(&p, &nu) * nu));
            assert!((work_d - body_d).abs() <= 1e-9 * (1.0 + body_d.abs()));
            let work_b = ef.b_eta.transpose() * eta_dot;
            let body_b = input_matrix(&p, &nu).transpose() * nu;
            assert!((work_b - body_b).amax() <= 1e-9 * (1.0 + body_b.amax()));
        }
        // The check is not vacuous: the J' part of C_η gives sᵀC_ηs well away from zero.
        assert!(
            max_coriolis_part > 1e-2,
            "max |2sᵀC_ηs|/scale = {max_coriolis_part}"
        );
    }
}

/// The earth-fixed equations reproduce the body-frame acceleration (no current):
/// `M_η η'' + C_η η' + D_η η' + g_η = B_η u` with `η'' = J'ν + Jν'`.
#[test]
fn earth_fixed_equations_reproduce_rhs() {
    let mut rng = rng();
    for p in vehicles() {
        for _ in 0..N_SAMPLES {
            let eta = random_eta(&mut rng);
            let nu = random_nu(&mut rng);
            let input = [rng.gen_range(0.0..10.0), 0.1, -0.2];
            let x_dot = rhs(&p, &state(&eta, &nu), &input, &[0.0; 3]).unwrap();
            let ef = earth_fixed(&p, &eta, &nu).unwrap();
            let j = jacobian_j(&eta);
            let eta_d = j * nu;
            let eta_dd = jacobian_j_dot(&eta, &nu) * nu + j * nu_dot(&x_dot);
            let terms = [
                ef.m_eta * eta_dd,
                ef.c_eta * eta_d,
                ef.d_eta * eta_d,
                ef.g_eta,
                -(ef.b_eta * Vector3::from(input)),
            ];
            let residual: Vector6<f64> = terms.iter().sum();
            let scale: f64 = terms.iter().map(|t| t.amax()).sum();
            assert!(residual.amax() <= 1e-11 * scale, "residual {residual}");
        }
    }
}

/// Prestero's scalar form with combined coefficients equals `−C_A ν − D ν + B u`.
#[test]
fn prestero_scalar_form_equals_the_matrix_form() {
    let mut rng = rng();
    for p in vehicles() {
        for _ in 0..N_SAMPLES {
            let nu = random_nu(&mut rng);
            let input = [
                rng.gen_range(-5.0..10.0),
                rng.gen_range(-0.4..0.4),
                rng.gen_range(-0.4..0.4),
            ];
            let scalar = prestero_forces(&p, &nu, &input);
            let matrix = -(coriolis_added_mass(&p, &nu) * nu) - damping(&p, &nu) * nu
                + input_matrix(&p, &nu) * Vector3::from(input);
            let err = (scalar - matrix).amax();
            assert!(
                err <= 1e-12 * (1.0 + matrix.amax()),
                "Prestero form differs by {err:e}: {scalar} vs {matrix} at ν = {nu}"
            );
        }
    }
}

#[test]
fn damping_has_only_the_documented_entries() {
    let p = asymmetric_vehicle();
    let nu = Vector6::new(1.3, -0.4, 0.3, 0.2, -0.5, 0.6);
    let d = damping(&p, &nu);
    let allowed = [
        (0, 0),
        (1, 1),
        (1, 5),
        (2, 2),
        (2, 4),
        (3, 3),
        (4, 2),
        (4, 4),
        (5, 1),
        (5, 5),
    ];
    for i in 0..6 {
        for j in 0..6 {
            if allowed.contains(&(i, j)) {
                assert!(d[(i, j)] != 0.0, "D[{i}][{j}] should be nonzero");
            } else {
                assert_eq!(d[(i, j)], 0.0, "D[{i}][{j}]");
            }
        }
    }
    // Combined coefficient check on one entry: at pure (u, v) motion the total yaw moment from
    // C_A and D is Prestero's N_uv u v + N_vv v|v|.
    let nu = Vector6::new(1.3, -0.4, 0.0, 0.0, 0.0, 0.0);
    let n = -(coriolis_added_mass(&p, &nu) * nu + damping(&p, &nu) * nu)[5];
    let expected = p.N_uv * 1.3 * -0.4 + p.N_vv * -0.4 * 0.4;
    assert!((n - expected).abs() < 1e-12);
}
