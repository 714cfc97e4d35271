// Golden file of model/tests/generated_code.rs: a piece of the vehicle as the generator emits it.
// Do not edit; rerun the test with BLESS=1.

/// −1, 0 or +1 (0 at 0, unlike `f64::signum`): the derivative of `abs`.
#[inline(always)]
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Kinematics `η' = J(η) ν` (no parameters).
///
/// # Arguments
/// - `eta`: pose `[x y z φ θ ψ]` (m, rad)
/// - `nu`: body velocity `[u v w p q r]` (m/s, rad/s)
/// - `eta_dot` (6 entries): `η'` (m/s, rad/s)
#[inline(never)]
pub fn kinematics(eta: &[f64; 6], nu: &[f64; 6], eta_dot: &mut [f64; 6]) {
    let phi = eta[3];
    let theta = eta[4];
    let psi = eta[5];
    let u = nu[0];
    let v = nu[1];
    let w = nu[2];
    let p = nu[3];
    let q = nu[4];
    let r = nu[5];
    let (sin_theta, cos_theta) = crate::trig::sin_cos(theta);
    let inv_cos_theta = 1.0 / cos_theta;
    let (sin_phi, cos_phi) = crate::trig::sin_cos(phi);
    let tan_theta = inv_cos_theta * sin_theta;
    let (sin_psi, cos_psi) = crate::trig::sin_cos(psi);
    let x_dot_t1 = cos_theta * cos_psi;
    let x_dot_t2 = cos_phi * sin_psi;
    let x_dot_t3 = sin_theta * cos_psi;
    let x_dot_t4 = sin_phi * x_dot_t3;
    let x_dot_t5 = x_dot_t4 - x_dot_t2;
    let x_dot_t6 = sin_phi * sin_psi;
    let t1 = cos_phi * cos_psi;
    let x_dot_t7 = sin_theta * t1;
    let x_dot_t8 = x_dot_t6 + x_dot_t7;
    let y_dot_t1 = cos_theta * sin_psi;
    let y_dot_t2 = sin_theta * sin_phi;
    let y_dot_t3 = sin_psi * y_dot_t2;
    let y_dot_t4 = t1 + y_dot_t3;
    let y_dot_t5 = sin_phi * cos_psi;
    let y_dot_t6 = sin_theta * sin_psi;
    let y_dot_t7 = cos_phi * y_dot_t6;
    let y_dot_t8 = y_dot_t7 - y_dot_t5;
    let z_dot_t1 = cos_theta * sin_phi;
    let z_dot_t2 = cos_theta * cos_phi;
    let phi_dot_t1 = sin_phi * tan_theta;
    let phi_dot_t2 = cos_phi * tan_theta;
    let psi_dot_t1 = inv_cos_theta * sin_phi;
    let psi_dot_t2 = inv_cos_theta * cos_phi;
    let x_dot_t9 = u * x_dot_t1;
    let x_dot_t10 = v * x_dot_t5;
    let x_dot_t11 = x_dot_t9 + x_dot_t10;
    let x_dot_t12 = w * x_dot_t8;
    let x_dot = x_dot_t11 + x_dot_t12;
    let y_dot_t9 = u * y_dot_t1;
    let y_dot_t10 = v * y_dot_t4;
    let y_dot_t11 = y_dot_t9 + y_dot_t10;
    let y_dot_t12 = w * y_dot_t8;
    let y_dot = y_dot_t11 + y_dot_t12;
    let z_dot_t3 = u * sin_theta;
    let z_dot_t4 = v * z_dot_t1;
    let z_dot_t5 = z_dot_t4 - z_dot_t3;
    let z_dot_t6 = w * z_dot_t2;
    let z_dot = z_dot_t5 + z_dot_t6;
    let phi_dot_t3 = q * phi_dot_t1;
    let phi_dot_t4 = p + phi_dot_t3;
    let phi_dot_t5 = r * phi_dot_t2;
    let phi_dot = phi_dot_t4 + phi_dot_t5;
    let theta_dot_t1 = q * cos_phi;
    let theta_dot_t2 = r * sin_phi;
    let theta_dot = theta_dot_t1 - theta_dot_t2;
    let psi_dot_t3 = q * psi_dot_t1;
    let psi_dot_t4 = r * psi_dot_t2;
    let psi_dot = psi_dot_t3 + psi_dot_t4;
    eta_dot[0] = x_dot; // eta_dot[0], model/build/physics.rs:395
    eta_dot[1] = y_dot; // eta_dot[1], model/build/physics.rs:395
    eta_dot[2] = z_dot; // eta_dot[2], model/build/physics.rs:395
    eta_dot[3] = phi_dot; // eta_dot[3], model/build/physics.rs:395
    eta_dot[4] = theta_dot; // eta_dot[4], model/build/physics.rs:395
    eta_dot[5] = psi_dot; // eta_dot[5], model/build/physics.rs:395
}

/// Number of parameter-only values `restoring` takes from its precompute step.
pub const RESTORING_PRECOMPUTED_LEN: usize = 7;

/// The parameter-only part of `restoring`: run once per parameter set.
pub fn restoring_precompute(params: &[f64; 49]) -> [f64; RESTORING_PRECOMPUTED_LEN] {
    let mass = params[0];
    let gravity = params[1];
    let buoyancy = params[2];
    let x_g = params[3];
    let y_g = params[4];
    let z_g = params[5];
    let x_b = params[6];
    let y_b = params[7];
    let z_b = params[8];
    let weight = mass * gravity;
    let net_weight = weight - buoyancy;
    let p1 = x_g * weight;
    let p2 = buoyancy * x_b;
    let restoring_arm_x = p1 - p2;
    let p3 = y_g * weight;
    let p4 = buoyancy * y_b;
    let restoring_arm_y = p3 - p4;
    let p5 = z_g * weight;
    let p6 = buoyancy * z_b;
    let restoring_arm_z = p5 - p6;
    let p7 = p6 - p5;
    let p8 = p2 - p1;
    let p9 = p4 - p3;
    [
        net_weight,      // pc[0]
        restoring_arm_x, // pc[1]
        restoring_arm_y, // pc[2]
        restoring_arm_z, // pc[3]
        p7,              // pc[4]
        p8,              // pc[5]
        p9,              // pc[6]
    ]
}

/// Restoring forces `g(η)` (N, N·m) and their derivatives by roll and pitch.
///
/// # Arguments
/// - `eta`: pose `[x y z φ θ ψ]` (m, rad)
/// - `pc`: the values of `restoring_precompute(params)`
/// - `g` (6 entries): `g(η)`
/// - `dg` (6×2, row-major): `∂g/∂(φ, θ)`
#[inline(never)]
pub fn restoring(
    eta: &[f64; 6],
    pc: &[f64; RESTORING_PRECOMPUTED_LEN],
    g: &mut [f64; 6],
    dg: &mut [f64; 12],
) {
    let phi = eta[3];
    let theta = eta[4];
    let (sin_theta, cos_theta) = crate::trig::sin_cos(theta);
    let (sin_phi, cos_phi) = crate::trig::sin_cos(phi);
    let t1 = sin_theta * sin_phi;
    let t2 = cos_theta * sin_phi;
    let t3 = cos_theta * cos_phi;
    let net_weight = pc[0];
    let restoring_arm_x = pc[1];
    let restoring_arm_y = pc[2];
    let restoring_arm_z = pc[3];
    let g_x = sin_theta * net_weight;
    let d_g_z_dphi = t2 * net_weight;
    let g_z_t1 = t3 * net_weight;
    let p7 = pc[4];
    let p8 = pc[5];
    let p9 = pc[6];
    let g_k_t1 = t2 * p7;
    let g_k_t2 = t3 * restoring_arm_y;
    let g_k_t3 = g_k_t1 + g_k_t2;
    let g_m_t1 = sin_theta * restoring_arm_z;
    let g_m_t2 = t3 * p8;
    let g_n_t1 = sin_theta * p9;
    let g_n_t2 = t2 * restoring_arm_x;
    let g_y = -d_g_z_dphi;
    let g_z = -g_z_t1;
    let g_k = -g_k_t3;
    let g_m = g_m_t1 - g_m_t2;
    let g_n = g_n_t1 - g_n_t2;
    let d_g_x_dtheta = cos_theta * net_weight;
    let d_g_y_dtheta = t1 * net_weight;
    let t4 = sin_theta * cos_phi;
    let d_g_z_dtheta = net_weight * t4;
    let d_g_k_dphi_t1 = t2 * restoring_arm_y;
    let d_g_k_dphi_t2 = t3 * p7;
    let d_g_k_dphi = d_g_k_dphi_t1 - d_g_k_dphi_t2;
    let d_g_k_dtheta_t1 = restoring_arm_y * t4;
    let d_g_k_dtheta_t2 = t1 * p7;
    let d_g_k_dtheta = d_g_k_dtheta_t1 + d_g_k_dtheta_t2;
    let d_g_m_dphi = t2 * p8;
    let d_g_m_dtheta_t1 = p8 * t4;
    let d_g_m_dtheta_t2 = cos_theta * restoring_arm_z;
    let d_g_m_dtheta = d_g_m_dtheta_t1 + d_g_m_dtheta_t2;
    let d_g_n_dphi_t1 = t3 * restoring_arm_x;
    let d_g_n_dphi = -d_g_n_dphi_t1;
    let d_g_n_dtheta_t1 = t1 * restoring_arm_x;
    let d_g_n_dtheta_t2 = cos_theta * p9;
    let d_g_n_dtheta = d_g_n_dtheta_t1 + d_g_n_dtheta_t2;
    g[0] = g_x; // g[0], model/build/physics.rs:313
    g[1] = g_y; // g[1], model/build/physics.rs:313
    g[2] = g_z; // g[2], model/build/physics.rs:313
    g[3] = g_k; // g[3], model/build/physics.rs:313
    g[4] = g_m; // g[4], model/build/physics.rs:313
    g[5] = g_n; // g[5], model/build/physics.rs:313
    dg[0] = 0.0; // dg[0][0] = ∂g_x/∂phi, model/build/physics.rs:313
    dg[1] = d_g_x_dtheta; // dg[0][1] = ∂g_x/∂theta, model/build/physics.rs:313
    dg[2] = g_z; // dg[1][0] = ∂g_y/∂phi, model/build/physics.rs:313
    dg[3] = d_g_y_dtheta; // dg[1][1] = ∂g_y/∂theta, model/build/physics.rs:313
    dg[4] = d_g_z_dphi; // dg[2][0] = ∂g_z/∂phi, model/build/physics.rs:313
    dg[5] = d_g_z_dtheta; // dg[2][1] = ∂g_z/∂theta, model/build/physics.rs:313
    dg[6] = d_g_k_dphi; // dg[3][0] = ∂g_k/∂phi, model/build/physics.rs:313
    dg[7] = d_g_k_dtheta; // dg[3][1] = ∂g_k/∂theta, model/build/physics.rs:313
    dg[8] = d_g_m_dphi; // dg[4][0] = ∂g_m/∂phi, model/build/physics.rs:313
    dg[9] = d_g_m_dtheta; // dg[4][1] = ∂g_m/∂theta, model/build/physics.rs:313
    dg[10] = d_g_n_dphi; // dg[5][0] = ∂g_n/∂phi, model/build/physics.rs:313
    dg[11] = d_g_n_dtheta; // dg[5][1] = ∂g_n/∂theta, model/build/physics.rs:313
}
