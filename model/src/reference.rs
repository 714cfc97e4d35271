//! Independent reference implementation of the 6-DOF physics, for testing.
//!
//! This module is written straight from the equations in the crate docs, as plain dense-matrix
//! nalgebra code: every matrix of Fossen's form (`J`, `M`, `C`, `D`, `g`, `B`) is built entry by
//! entry and multiplied out. It is deliberately *not* optimised and shares no code with the
//! generated physics, so that the two can be compared (to relative 1e-12).
//!
//! A third form, [`prestero_forces`], writes the hydrodynamic and control forces in Prestero's
//! scalar notation with his combined coefficients, and must agree with `−C_A(ν)ν − D(ν)ν + B(ν)u`.
//!
//! # Conventions
//! - State `x = [x y z φ θ ψ u v w p q r]` (η then ν); `η` and `ν` are [`Vector6`]s.
//! - Input `u_in = [thrust (N), stern_plane δs (rad), rudder δr (rad)]`.
//! - Current `v_c = [north, east, down]` (m/s), constant in NED.
//!
//! # Added-mass cross terms in Prestero's notation
//! Multiplying out `−C_A(ν)ν` from Fossen's momentum construction with
//! `a1 = M_A,11 ν1 + M_A,12 ν2 = [−X_u̇ u, −Y_v̇ v − Y_ṙ r, −Z_ẇ w − Z_q̇ q]` and
//! `a2 = M_A,21 ν1 + M_A,22 ν2 = [−K_ṗ p, −M_ẇ w − M_q̇ q, −N_v̇ v − N_ṙ r]` gives
//! `−C_A ν = [a1 × ν2; a1 × ν1 + a2 × ν2]`, i.e.
//!
//! | force | terms |
//! |---|---|
//! | X | `Z_ẇ w q + Z_q̇ q² − Y_v̇ v r − Y_ṙ r²` |
//! | Y | `X_u̇ u r − Z_ẇ w p − Z_q̇ p q` |
//! | Z | `−X_u̇ u q + Y_v̇ v p + Y_ṙ r p` |
//! | K | `(Z_ẇ − Y_v̇) v w + (−Y_ṙ − M_ẇ) r w + (Z_q̇ + N_v̇) q v + (N_ṙ − M_q̇) q r` |
//! | M | `(X_u̇ − Z_ẇ) u w − Z_q̇ u q − N_v̇ v p + (K_ṗ − N_ṙ) r p` |
//! | N | `(Y_v̇ − X_u̇) u v + Y_ṙ u r + M_ẇ w p + (M_q̇ − K_ṗ) p q` |
//!
//! So `X_wq = Z_ẇ`, `X_qq = Z_q̇`, `X_vr = −Y_v̇`, `X_rr = −Y_ṙ`, `Y_ura = X_u̇`, `Y_wp = −Z_ẇ`,
//! `Y_pq = −Z_q̇`, `Z_uqa = −X_u̇`, `Z_vp = Y_v̇`, `Z_rp = Y_ṙ`, `M_uwa = X_u̇ − Z_ẇ` (Munk),
//! `M_uqa = −Z_q̇`, `M_vp = −N_v̇`, `M_rp = K_ṗ − N_ṙ`, `N_uva = Y_v̇ − X_u̇` (Munk),
//! `N_ura = Y_ṙ`, `N_wp = M_ẇ`, `N_pq = M_q̇ − K_ṗ`, and the roll cross terms
//! `K_vw = Z_ẇ − Y_v̇`, `K_rw = −Y_ṙ − M_ẇ`, `K_qv = Z_q̇ + N_v̇`, `K_qr = N_ṙ − M_q̇`, which
//! vanish for a vehicle with `Y_v̇ = Z_ẇ`, `Y_ṙ = −Z_q̇ = N_v̇ = −M_ẇ`, `M_q̇ = N_ṙ` (REMUS), and
//! which Prestero therefore omits.

use std::fmt;

use nalgebra::{Matrix3, Matrix6, Matrix6x3, Vector3, Vector6};

use crate::VehicleParams;

/// `|cos θ|` below which the Euler-angle transformation `T(Θ)` is treated as singular.
pub const PITCH_SINGULARITY_COS: f64 = 1e-9;

/// Why a reference evaluation failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceError {
    /// `|cos θ| < 1e-9`: `T(Θ)` (and so `J(η)`) is singular.
    PitchSingularity,
    /// The mass matrix `M` could not be inverted.
    SingularMass,
}

impl fmt::Display for ReferenceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReferenceError::PitchSingularity => write!(
                f,
                "pitch singularity: |cos(theta)| < {PITCH_SINGULARITY_COS}, the Euler-angle transformation T is singular"
            ),
            ReferenceError::SingularMass => write!(f, "the mass matrix M is singular"),
        }
    }
}

impl std::error::Error for ReferenceError {}

// ---------------------------------------------------------------------------------------------
// Small helpers
// ---------------------------------------------------------------------------------------------

/// Cross-product matrix: `skew(a) * b = a × b`.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// The 3×3 block of `m` starting at (`row`, `col`).
fn block(m: &Matrix6<f64>, row: usize, col: usize) -> Matrix3<f64> {
    m.fixed_view::<3, 3>(row, col).into_owned()
}

/// Writes the 3×3 block `b` into `m` at (`row`, `col`).
fn set_block(m: &mut Matrix6<f64>, row: usize, col: usize, b: &Matrix3<f64>) {
    m.fixed_view_mut::<3, 3>(row, col).copy_from(b);
}

/// `blockdiag(a, b)`.
fn block_diag(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    set_block(&mut m, 0, 0, a);
    set_block(&mut m, 3, 3, b);
    m
}

/// Linear part `[u v w]` of ν.
fn linear(nu: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(nu[0], nu[1], nu[2])
}

/// Angular part `[p q r]` of ν.
fn angular(nu: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(nu[3], nu[4], nu[5])
}

/// `[a; b]`.
fn stack(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// Sines and cosines of the Euler angles: `(sφ, cφ, sθ, cθ, sψ, cψ)`.
fn trig(eta: &Vector6<f64>) -> (f64, f64, f64, f64, f64, f64) {
    let (sphi, cphi) = eta[3].sin_cos();
    let (sth, cth) = eta[4].sin_cos();
    let (spsi, cpsi) = eta[5].sin_cos();
    (sphi, cphi, sth, cth, spsi, cpsi)
}

fn check_pitch(eta: &Vector6<f64>) -> Result<(), ReferenceError> {
    if eta[4].cos().abs() < PITCH_SINGULARITY_COS {
        Err(ReferenceError::PitchSingularity)
    } else {
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Kinematics
// ---------------------------------------------------------------------------------------------

/// Rotation body → NED, `R(Θ)`, ZYX convention (Fossen 2011).
pub fn rotation(eta: &Vector6<f64>) -> Matrix3<f64> {
    let (sf, cf, st, ct, sp, cp) = trig(eta);
    Matrix3::new(
        cp * ct,
        -sp * cf + cp * st * sf,
        sp * sf + cp * cf * st,
        sp * ct,
        cp * cf + sf * st * sp,
        -cp * sf + st * sp * cf,
        -st,
        ct * sf,
        ct * cf,
    )
}

/// Euler-angle rate transformation `T(Θ)`: `Θ' = T(Θ) ω`. Singular (infinite entries) at
/// `cos θ = 0`.
pub fn transform(eta: &Vector6<f64>) -> Matrix3<f64> {
    let (sf, cf, st, ct, _, _) = trig(eta);
    let tt = st / ct;
    Matrix3::new(1.0, sf * tt, cf * tt, 0.0, cf, -sf, 0.0, sf / ct, cf / ct)
}

/// `J(η) = blockdiag(R(Θ), T(Θ))`: `η' = J(η) ν`.
pub fn jacobian_j(eta: &Vector6<f64>) -> Matrix6<f64> {
    block_diag(&rotation(eta), &transform(eta))
}

/// `J(η)⁻¹ = blockdiag(Rᵀ, T⁻¹)`, with `T⁻¹` a general numeric 3×3 inverse.
pub fn jacobian_j_inverse(eta: &Vector6<f64>) -> Result<Matrix6<f64>, ReferenceError> {
    check_pitch(eta)?;
    let t_inv = transform(eta)
        .try_inverse()
        .ok_or(ReferenceError::PitchSingularity)?;
    Ok(block_diag(&rotation(eta).transpose(), &t_inv))
}

/// Entrywise partial derivatives of `R(Θ)`: `[∂R/∂φ, ∂R/∂θ, ∂R/∂ψ]`.
pub fn rotation_partials(eta: &Vector6<f64>) -> [Matrix3<f64>; 3] {
    let (sf, cf, st, ct, sp, cp) = trig(eta);
    let d_phi = Matrix3::new(
        0.0,
        sp * sf + cp * st * cf,
        sp * cf - cp * sf * st,
        0.0,
        -cp * sf + cf * st * sp,
        -cp * cf - st * sp * sf,
        0.0,
        ct * cf,
        -ct * sf,
    );
    let d_theta = Matrix3::new(
        -cp * st,
        cp * ct * sf,
        cp * cf * ct,
        -sp * st,
        sf * ct * sp,
        ct * sp * cf,
        -ct,
        -st * sf,
        -st * cf,
    );
    let d_psi = Matrix3::new(
        -sp * ct,
        -cp * cf - sp * st * sf,
        cp * sf - sp * cf * st,
        cp * ct,
        -sp * cf + sf * st * cp,
        sp * sf + st * cp * cf,
        0.0,
        0.0,
        0.0,
    );
    [d_phi, d_theta, d_psi]
}

/// Entrywise partial derivatives of `T(Θ)`: `[∂T/∂φ, ∂T/∂θ, ∂T/∂ψ]` (the last is zero).
pub fn transform_partials(eta: &Vector6<f64>) -> [Matrix3<f64>; 3] {
    let (sf, cf, st, ct, _, _) = trig(eta);
    let tt = st / ct;
    let c2 = ct * ct;
    let d_phi = Matrix3::new(
        0.0,
        cf * tt,
        -sf * tt,
        0.0,
        -sf,
        -cf,
        0.0,
        cf / ct,
        -sf / ct,
    );
    // d(tan θ)/dθ = 1/cos²θ, d(1/cos θ)/dθ = sin θ / cos²θ.
    let d_theta = Matrix3::new(
        0.0,
        sf / c2,
        cf / c2,
        0.0,
        0.0,
        0.0,
        0.0,
        sf * st / c2,
        cf * st / c2,
    );
    [d_phi, d_theta, Matrix3::zeros()]
}

/// `[∂J/∂φ, ∂J/∂θ, ∂J/∂ψ]` (J does not depend on the position `x y z`).
pub fn jacobian_j_partials(eta: &Vector6<f64>) -> [Matrix6<f64>; 3] {
    let dr = rotation_partials(eta);
    let dt = transform_partials(eta);
    [
        block_diag(&dr[0], &dt[0]),
        block_diag(&dr[1], &dt[1]),
        block_diag(&dr[2], &dt[2]),
    ]
}

/// `J' = dJ/dt = Σ_k (∂J/∂Θ_k) Θ'_k` along the motion, `η' = J(η) ν`.
pub fn jacobian_j_dot(eta: &Vector6<f64>, nu: &Vector6<f64>) -> Matrix6<f64> {
    let eta_dot = jacobian_j(eta) * nu;
    let partials = jacobian_j_partials(eta);
    let mut j_dot = Matrix6::zeros();
    for (k, dj) in partials.iter().enumerate() {
        j_dot += dj * eta_dot[3 + k];
    }
    j_dot
}

// ---------------------------------------------------------------------------------------------
// Kinetics
// ---------------------------------------------------------------------------------------------

/// `M_RB = [m I₃, −m S(r_G); m S(r_G), I_o]`.
pub fn rigid_body_mass(p: &VehicleParams) -> Matrix6<f64> {
    let m = p.mass;
    let s_rg = skew(&Vector3::new(p.x_g, p.y_g, p.z_g));
    let i_o = Matrix3::new(
        p.I_xx, -p.I_xy, -p.I_xz, //
        -p.I_xy, p.I_yy, -p.I_yz, //
        -p.I_xz, -p.I_yz, p.I_zz,
    );
    let mut mrb = Matrix6::zeros();
    set_block(&mut mrb, 0, 0, &(Matrix3::identity() * m));
    set_block(&mut mrb, 0, 3, &(-s_rg * m));
    set_block(&mut mrb, 3, 0, &(s_rg * m));
    set_block(&mut mrb, 3, 3, &i_o);
    mrb
}

/// `M_A = −A`, `A` the matrix of added-mass derivatives (`A[0][0] = X_u̇`, …).
pub fn added_mass(p: &VehicleParams) -> Matrix6<f64> {
    let mut a = Matrix6::zeros();
    a[(0, 0)] = p.X_udot;
    a[(1, 1)] = p.Y_vdot;
    a[(1, 5)] = p.Y_rdot;
    a[(2, 2)] = p.Z_wdot;
    a[(2, 4)] = p.Z_qdot;
    a[(3, 3)] = p.K_pdot;
    a[(4, 2)] = p.M_wdot;
    a[(4, 4)] = p.M_qdot;
    a[(5, 1)] = p.N_vdot;
    a[(5, 5)] = p.N_rdot;
    -a
}

/// `M = M_RB + M_A`.
pub fn mass_matrix(p: &VehicleParams) -> Matrix6<f64> {
    rigid_body_mass(p) + added_mass(p)
}

/// Fossen's momentum construction of the Coriolis–centripetal matrix from a mass matrix:
/// `C = [0, −S(M11ν1 + M12ν2); −S(M11ν1 + M12ν2), −S(M21ν1 + M22ν2)]`.
pub fn coriolis_from_mass(mass: &Matrix6<f64>, nu: &Vector6<f64>) -> Matrix6<f64> {
    let (nu1, nu2) = (linear(nu), angular(nu));
    let a1 = block(mass, 0, 0) * nu1 + block(mass, 0, 3) * nu2;
    let a2 = block(mass, 3, 0) * nu1 + block(mass, 3, 3) * nu2;
    let mut c = Matrix6::zeros();
    set_block(&mut c, 0, 3, &(-skew(&a1)));
    set_block(&mut c, 3, 0, &(-skew(&a1)));
    set_block(&mut c, 3, 3, &(-skew(&a2)));
    c
}

/// `C_RB(ν)`, from [`rigid_body_mass`].
pub fn coriolis_rigid_body(p: &VehicleParams, nu: &Vector6<f64>) -> Matrix6<f64> {
    coriolis_from_mass(&rigid_body_mass(p), nu)
}

/// `C_A(ν)`, from [`added_mass`].
pub fn coriolis_added_mass(p: &VehicleParams, nu: &Vector6<f64>) -> Matrix6<f64> {
    coriolis_from_mass(&added_mass(p), nu)
}

/// `C(ν) = C_RB(ν) + C_A(ν)`.
pub fn coriolis(p: &VehicleParams, nu: &Vector6<f64>) -> Matrix6<f64> {
    coriolis_rigid_body(p, nu) + coriolis_added_mass(p, nu)
}

/// The lift coefficients that go into `D`: Prestero's combined value minus the part that `C_A`
/// already produces, `[Yuv, Yur, Zuw, Zuq, Muw, Muq, Nuv, Nur]`.
fn lift_in_damping(p: &VehicleParams) -> [f64; 8] {
    [
        p.Y_uv,
        p.Y_ur - p.X_udot,
        p.Z_uw,
        p.Z_uq + p.X_udot,
        p.M_uw - p.X_udot + p.Z_wdot,
        p.M_uq + p.Z_qdot,
        p.N_uv - p.Y_vdot + p.X_udot,
        p.N_ur - p.Y_rdot,
    ]
}

/// Damping matrix `D(ν)`; the force on the body is `−D(ν) ν`.
pub fn damping(p: &VehicleParams, nu: &Vector6<f64>) -> Matrix6<f64> {
    let (u, v, w, pr, q, r) = (nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]);
    let [yuv, yur, zuw, zuq, muw, muq, nuv, nur] = lift_in_damping(p);
    let mut d = Matrix6::zeros();
    d[(0, 0)] = -p.X_uu * u.abs();
    d[(1, 1)] = -(p.Y_vv * v.abs() + yuv * u);
    d[(1, 5)] = -(p.Y_rr * r.abs() + yur * u);
    d[(2, 2)] = -(p.Z_ww * w.abs() + zuw * u);
    d[(2, 4)] = -(p.Z_qq * q.abs() + zuq * u);
    d[(3, 3)] = -p.K_pp * pr.abs();
    d[(4, 2)] = -(p.M_ww * w.abs() + muw * u);
    d[(4, 4)] = -(p.M_qq * q.abs() + muq * u);
    d[(5, 1)] = -(p.N_vv * v.abs() + nuv * u);
    d[(5, 5)] = -(p.N_rr * r.abs() + nur * u);
    d
}

/// Restoring forces `g(η) = −[f_g + f_b; r_G × f_g + r_B × f_b]`, `f_g = Rᵀ[0, 0, W]`,
/// `f_b = −Rᵀ[0, 0, B]`.
pub fn restoring(p: &VehicleParams, eta: &Vector6<f64>) -> Vector6<f64> {
    let rt = rotation(eta).transpose();
    let f_g = rt * Vector3::new(0.0, 0.0, p.weight());
    let f_b = -(rt * Vector3::new(0.0, 0.0, p.buoyancy));
    let r_g = Vector3::new(p.x_g, p.y_g, p.z_g);
    let r_b = Vector3::new(p.x_b, p.y_b, p.z_b);
    let force = f_g + f_b;
    let moment = r_g.cross(&f_g) + r_b.cross(&f_b);
    -stack(&force, &moment)
}

/// Input matrix `B(ν)` (columns: thrust, stern plane, rudder); `u` is the surge speed of `nu`.
pub fn input_matrix(p: &VehicleParams, nu: &Vector6<f64>) -> Matrix6x3<f64> {
    let u2 = nu[0] * nu[0];
    let mut b = Matrix6x3::zeros();
    b[(0, 0)] = 1.0;
    b[(3, 0)] = p.K_prop / p.X_prop;
    b[(2, 1)] = p.Z_uuds * u2;
    b[(4, 1)] = p.M_uuds * u2;
    b[(1, 2)] = p.Y_uudr * u2;
    b[(5, 2)] = p.N_uudr * u2;
    b
}

/// The full state derivative `x' = [η'; ν']`.
///
/// `ν_r = ν − [Rᵀ v_c; 0]`, `ν_r' = M⁻¹ (B(ν_r) u_in − C(ν_r) ν_r − D(ν_r) ν_r − g(η))`,
/// `ν' = ν_r' − [ω × Rᵀ v_c; 0]`, `η' = J(η) ν`. `M` is solved by LU at every call.
pub fn rhs(
    p: &VehicleParams,
    x: &[f64; 12],
    u_in: &[f64; 3],
    current: &[f64; 3],
) -> Result<[f64; 12], ReferenceError> {
    rhs_with(p, x, u_in, current, |forces| {
        mass_matrix(p)
            .lu()
            .solve(forces)
            .ok_or(ReferenceError::SingularMass)
    })
}

/// [`rhs`] with a precomputed `M⁻¹` (the fair baseline for benchmarks).
pub fn rhs_with_mass_inverse(
    p: &VehicleParams,
    mass_inverse: &Matrix6<f64>,
    x: &[f64; 12],
    u_in: &[f64; 3],
    current: &[f64; 3],
) -> Result<[f64; 12], ReferenceError> {
    rhs_with(p, x, u_in, current, |forces| Ok(mass_inverse * forces))
}

fn rhs_with(
    p: &VehicleParams,
    x: &[f64; 12],
    u_in: &[f64; 3],
    current: &[f64; 3],
    solve: impl Fn(&Vector6<f64>) -> Result<Vector6<f64>, ReferenceError>,
) -> Result<[f64; 12], ReferenceError> {
    let eta = Vector6::from_column_slice(&x[0..6]);
    let nu = Vector6::from_column_slice(&x[6..12]);
    check_pitch(&eta)?;

    let current_body = rotation(&eta).transpose() * Vector3::from(*current);
    let nu_c = stack(&current_body, &Vector3::zeros());
    let nu_r = nu - nu_c;

    let forces = input_matrix(p, &nu_r) * Vector3::from(*u_in)
        - coriolis(p, &nu_r) * nu_r
        - damping(p, &nu_r) * nu_r
        - restoring(p, &eta);
    let nu_r_dot = solve(&forces)?;

    let current_turn = angular(&nu).cross(&current_body);
    let nu_dot = nu_r_dot - stack(&current_turn, &Vector3::zeros());
    let eta_dot = jacobian_j(&eta) * nu;

    let mut out = [0.0; 12];
    out[0..6].copy_from_slice(eta_dot.as_slice());
    out[6..12].copy_from_slice(nu_dot.as_slice());
    Ok(out)
}

/// The equations of motion in earth-fixed coordinates, `M_η η'' + C_η η' + D_η η' + g_η = B_η u`.
#[derive(Debug, Clone, PartialEq)]
pub struct EarthFixed {
    /// `M_η = J⁻ᵀ M J⁻¹`.
    pub m_eta: Matrix6<f64>,
    /// `C_η = J⁻ᵀ (C(ν) − M J⁻¹ J') J⁻¹`.
    pub c_eta: Matrix6<f64>,
    /// `D_η = J⁻ᵀ D(ν) J⁻¹`.
    pub d_eta: Matrix6<f64>,
    /// `g_η = J⁻ᵀ g(η)`.
    pub g_eta: Vector6<f64>,
    /// `B_η = J⁻ᵀ B(ν)`.
    pub b_eta: Matrix6x3<f64>,
}

/// Earth-fixed terms for a controller, evaluated at `ν` (no current).
pub fn earth_fixed(
    p: &VehicleParams,
    eta: &Vector6<f64>,
    nu: &Vector6<f64>,
) -> Result<EarthFixed, ReferenceError> {
    let j_inv = jacobian_j_inverse(eta)?;
    let j_inv_t = j_inv.transpose();
    let m = mass_matrix(p);
    let j_dot = jacobian_j_dot(eta, nu);
    Ok(EarthFixed {
        m_eta: j_inv_t * m * j_inv,
        c_eta: j_inv_t * (coriolis(p, nu) - m * j_inv * j_dot) * j_inv,
        d_eta: j_inv_t * damping(p, nu) * j_inv,
        g_eta: j_inv_t * restoring(p, eta),
        b_eta: j_inv_t * input_matrix(p, nu),
    })
}

/// Kinetic energy `½ νᵀ M ν` (rigid body plus added mass).
pub fn kinetic_energy(p: &VehicleParams, nu: &Vector6<f64>) -> f64 {
    0.5 * nu.dot(&(mass_matrix(p) * nu))
}

// ---------------------------------------------------------------------------------------------
// Prestero's scalar form
// ---------------------------------------------------------------------------------------------

/// Added-mass cross terms in Prestero's notation, derived from `−C_A(ν)ν` (see the module docs).
#[allow(non_snake_case)]
struct AddedMassCrossTerms {
    X_wq: f64,
    X_qq: f64,
    X_vr: f64,
    X_rr: f64,
    Y_ura: f64,
    Y_wp: f64,
    Y_pq: f64,
    Z_uqa: f64,
    Z_vp: f64,
    Z_rp: f64,
    K_vw: f64,
    K_rw: f64,
    K_qv: f64,
    K_qr: f64,
    M_uwa: f64,
    M_uqa: f64,
    M_vp: f64,
    M_rp: f64,
    N_uva: f64,
    N_ura: f64,
    N_wp: f64,
    N_pq: f64,
}

impl AddedMassCrossTerms {
    fn new(p: &VehicleParams) -> Self {
        AddedMassCrossTerms {
            X_wq: p.Z_wdot,
            X_qq: p.Z_qdot,
            X_vr: -p.Y_vdot,
            X_rr: -p.Y_rdot,
            Y_ura: p.X_udot,
            Y_wp: -p.Z_wdot,
            Y_pq: -p.Z_qdot,
            Z_uqa: -p.X_udot,
            Z_vp: p.Y_vdot,
            Z_rp: p.Y_rdot,
            K_vw: p.Z_wdot - p.Y_vdot,
            K_rw: -p.Y_rdot - p.M_wdot,
            K_qv: p.Z_qdot + p.N_vdot,
            K_qr: p.N_rdot - p.M_qdot,
            M_uwa: p.X_udot - p.Z_wdot,
            M_uqa: -p.Z_qdot,
            M_vp: -p.N_vdot,
            M_rp: p.K_pdot - p.N_rdot,
            N_uva: p.Y_vdot - p.X_udot,
            N_ura: p.Y_rdot,
            N_wp: p.M_wdot,
            N_pq: p.M_qdot - p.K_pdot,
        }
    }
}

/// The added-mass cross terms of Prestero's model, derived from `C_A` (module docs), by name:
/// `X_wq X_qq X_vr X_rr Y_wp Y_pq Y_ura Z_vp Z_rp Z_uqa M_uwa M_uqa M_vp M_rp N_uva N_ura N_wp
/// N_pq`, then the roll terms `K_vw K_rw K_qv K_qr` that Prestero omits (zero for REMUS).
pub fn prestero_cross_terms_from_added_mass(p: &VehicleParams) -> Vec<(&'static str, f64)> {
    let c = AddedMassCrossTerms::new(p);
    vec![
        ("X_wq", c.X_wq),
        ("X_qq", c.X_qq),
        ("X_vr", c.X_vr),
        ("X_rr", c.X_rr),
        ("Y_wp", c.Y_wp),
        ("Y_pq", c.Y_pq),
        ("Y_ura", c.Y_ura),
        ("Z_vp", c.Z_vp),
        ("Z_rp", c.Z_rp),
        ("Z_uqa", c.Z_uqa),
        ("M_uwa", c.M_uwa),
        ("M_uqa", c.M_uqa),
        ("M_vp", c.M_vp),
        ("M_rp", c.M_rp),
        ("N_uva", c.N_uva),
        ("N_ura", c.N_ura),
        ("N_wp", c.N_wp),
        ("N_pq", c.N_pq),
        ("K_vw", c.K_vw),
        ("K_rw", c.K_rw),
        ("K_qv", c.K_qv),
        ("K_qr", c.K_qr),
    ]
}

/// Hydrodynamic plus control forces in Prestero's scalar form with his combined coefficients:
/// everything except the rigid-body, restoring and added-mass-acceleration terms. Equals
/// `−C_A(ν)ν − D(ν)ν + B(ν)u_in`.
pub fn prestero_forces(p: &VehicleParams, nu: &Vector6<f64>, u_in: &[f64; 3]) -> Vector6<f64> {
    let (u, v, w, pr, q, r) = (nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]);
    let [thrust, ds, dr] = *u_in;
    let c = AddedMassCrossTerms::new(p);

    let x = p.X_uu * u * u.abs()
        + c.X_wq * w * q
        + c.X_qq * q * q
        + c.X_vr * v * r
        + c.X_rr * r * r
        + thrust;
    let y = p.Y_vv * v * v.abs()
        + p.Y_rr * r * r.abs()
        + p.Y_uv * u * v
        + p.Y_ur * u * r
        + c.Y_wp * w * pr
        + c.Y_pq * pr * q
        + p.Y_uudr * u * u * dr;
    let z = p.Z_ww * w * w.abs()
        + p.Z_qq * q * q.abs()
        + p.Z_uw * u * w
        + p.Z_uq * u * q
        + c.Z_vp * v * pr
        + c.Z_rp * r * pr
        + p.Z_uuds * u * u * ds;
    let k = p.K_pp * pr * pr.abs()
        + (p.K_prop / p.X_prop) * thrust
        + c.K_vw * v * w
        + c.K_rw * r * w
        + c.K_qv * q * v
        + c.K_qr * q * r;
    let m = p.M_ww * w * w.abs()
        + p.M_qq * q * q.abs()
        + p.M_uw * u * w
        + p.M_uq * u * q
        + c.M_vp * v * pr
        + c.M_rp * r * pr
        + p.M_uuds * u * u * ds;
    let n = p.N_vv * v * v.abs()
        + p.N_rr * r * r.abs()
        + p.N_uv * u * v
        + p.N_ur * u * r
        + c.N_wp * w * pr
        + c.N_pq * pr * q
        + p.N_uudr * u * u * dr;
    Vector6::new(x, y, z, k, m, n)
}
