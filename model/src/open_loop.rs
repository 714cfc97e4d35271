//! Open-loop behaviour of a vehicle: Prestero's published manoeuvres and the eigenvalues of the
//! linearised depth and lateral planes at cruise.
//!
//! These are *reported*, not tuned to: the coefficient set is Prestero's, and the point is to
//! show how this model compares with what he published (DESIGN §3).

use nalgebra::{Complex, DMatrix};

use crate::physics::{index, State, Vehicle};
use crate::vehicle::VehicleParams;

/// Prestero's simulation conditions: `W = B`, no propeller roll torque.
pub fn prestero_conditions(mut p: VehicleParams) -> VehicleParams {
    p.buoyancy = p.weight();
    p.K_prop = 0.0;
    p
}

/// Cruise speed at which thrust `X_prop` balances axial drag: `u = sqrt(X_prop / −X_uu)`.
pub fn cruise_speed(p: &VehicleParams) -> f64 {
    (p.X_prop / -p.X_uu).sqrt()
}

fn cruise_state(p: &VehicleParams) -> State {
    let mut x = [0.0; 12];
    x[index::Z] = 10.0;
    x[index::U] = cruise_speed(p);
    x
}

/// Summary of one time response.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Response {
    /// Largest |θ − θ0| (rad) within the window.
    pub peak_pitch_change: f64,
    /// Depth change (m, positive down) at the time of the pitch peak.
    pub depth_change_at_peak: f64,
    /// Time of the pitch peak (s).
    pub time_of_peak: f64,
    /// Yaw rate at the end of the window (rad/s).
    pub final_yaw_rate: f64,
    /// Surge speed at the end of the window (m/s).
    pub final_speed: f64,
}

/// Simulates `duration` seconds with the input given as a function of time (RK4, 0.01 s).
pub fn simulate(
    vehicle: &Vehicle,
    x0: State,
    duration: f64,
    input: impl Fn(f64) -> [f64; 3],
) -> Result<Vec<(f64, State)>, crate::PhysicsError> {
    let h = 0.01;
    let n = (duration / h).round() as usize;
    let mut x = x0;
    let mut out = vec![(0.0, x)];
    for k in 0..n {
        let t = k as f64 * h;
        x = vehicle.rk4_step(&x, &input(t), &[0.0; 3], h)?;
        out.push((t + h, x));
    }
    Ok(out)
}

fn summarize(traj: &[(f64, State)]) -> Response {
    let x0 = traj[0].1;
    let mut best = (0.0, 0.0, 0.0);
    for (t, x) in traj {
        let d = (x[index::THETA] - x0[index::THETA]).abs();
        if d > best.0 {
            best = (d, x[index::Z] - x0[index::Z], *t);
        }
    }
    let last = traj[traj.len() - 1].1;
    Response {
        peak_pitch_change: best.0,
        depth_change_at_peak: best.1,
        time_of_peak: best.2,
        final_yaw_rate: last[index::R],
        final_speed: last[index::U],
    }
}

/// Stern plane at `angle` (rad) for `hold` seconds from cruise, then neutral; `window` seconds.
pub fn stern_plane_pulse(
    p: &VehicleParams,
    angle: f64,
    hold: f64,
    window: f64,
) -> Result<Response, crate::PhysicsError> {
    let vehicle = Vehicle::new(*p).map_err(|_| crate::PhysicsError::BadStep { step: f64::NAN })?;
    let thrust = p.X_prop;
    let traj = simulate(&vehicle, cruise_state(p), window, |t| {
        [thrust, if t < hold { angle } else { 0.0 }, 0.0]
    })?;
    Ok(summarize(&traj))
}

/// Rudder held at `angle` (rad) from cruise for `window` seconds.
pub fn rudder_step(
    p: &VehicleParams,
    angle: f64,
    window: f64,
) -> Result<Response, crate::PhysicsError> {
    let vehicle = Vehicle::new(*p).map_err(|_| crate::PhysicsError::BadStep { step: f64::NAN })?;
    let thrust = p.X_prop;
    let traj = simulate(&vehicle, cruise_state(p), window, |_| [thrust, 0.0, angle])?;
    Ok(summarize(&traj))
}

/// Constant thrust `X_prop` from rest: the time to reach 90 % of cruise speed and the speed at
/// the end of `window`.
pub fn thrust_from_rest(p: &VehicleParams, window: f64) -> Result<(f64, f64), crate::PhysicsError> {
    let vehicle = Vehicle::new(*p).map_err(|_| crate::PhysicsError::BadStep { step: f64::NAN })?;
    let mut x0 = [0.0; 12];
    x0[index::Z] = 10.0;
    let traj = simulate(&vehicle, x0, window, |_| [p.X_prop, 0.0, 0.0])?;
    let target = 0.9 * cruise_speed(p);
    let t90 = traj
        .iter()
        .find(|(_, x)| x[index::U] >= target)
        .map_or(f64::NAN, |(t, _)| *t);
    Ok((t90, traj[traj.len() - 1].1[index::U]))
}

/// Eigenvalues of a subsystem of the linearisation at cruise: the rows and columns `states` of
/// `∂f/∂x`.
pub fn plane_eigenvalues(p: &VehicleParams, states: &[usize]) -> Vec<Complex<f64>> {
    let vehicle = Vehicle::new(*p).expect("valid parameters");
    let lin = vehicle
        .linearize(&cruise_state(p), &[p.X_prop, 0.0, 0.0], &[0.0; 3])
        .expect("cruise is a regular state");
    let n = states.len();
    let a = DMatrix::from_fn(n, n, |i, j| lin.dfdx[states[i] * 12 + states[j]]);
    let mut eig: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().collect();
    eig.sort_by(|a, b| b.re.total_cmp(&a.re));
    eig
}

/// Depth-plane states: heave w, pitch rate q, pitch θ (depth z is a pure integrator).
pub const DEPTH_PLANE: [usize; 3] = [index::W, index::Q, index::THETA];
/// Pitch only (q, θ), heave frozen: the reduced model behind Prestero's pitch transfer function.
pub const PITCH_ONLY: [usize; 2] = [index::Q, index::THETA];
/// Lateral-plane states: sway v, yaw rate r (heading ψ is a pure integrator).
pub const LATERAL_PLANE: [usize; 2] = [index::V, index::R];

fn fmt_eigs(e: &[Complex<f64>]) -> String {
    e.iter()
        .map(|c| {
            if c.im.abs() < 1e-9 {
                format!("{:.3}", c.re)
            } else {
                format!("{:.3}{:+.3}i", c.re, c.im)
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The whole open-loop report as markdown.
pub fn report(p: &VehicleParams) -> Result<String, crate::PhysicsError> {
    let pc = prestero_conditions(*p);
    let mut alt = pc;
    alt.Z_ww = 10.0 * -131.0;
    let deg = f64::to_degrees;
    let stern = stern_plane_pulse(&pc, (-4.0f64).to_radians(), 2.0, 6.0)?;
    let stern_alt = stern_plane_pulse(&alt, (-4.0f64).to_radians(), 2.0, 6.0)?;
    let rudder = rudder_step(&pc, 4.0f64.to_radians(), 10.0)?;
    let (t90, u_end) = thrust_from_rest(&pc, 60.0)?;
    let depth = plane_eigenvalues(&pc, &DEPTH_PLANE);
    let lateral = plane_eigenvalues(&pc, &LATERAL_PLANE);
    let pitch_only = plane_eigenvalues(&pc, &PITCH_ONLY);
    let mut s = String::new();
    s += "| test (Prestero's conditions: W = B, no propeller torque, from cruise) | Prestero 2001 | this model |\n|---|---|---|\n";
    s += &format!(
        "| constant thrust {:.2} N from rest | cruise 1.51-1.54 m/s | {:.3} m/s after 60 s; 90 % of cruise after {:.1} s |\n",
        pc.X_prop, u_end, t90
    );
    s += &format!(
        "| stern plane -4 deg for 2 s | ~20 deg pitch, ~0.5 m depth change | peak pitch change {:.1} deg at t = {:.1} s, depth change {:.2} m then |\n",
        deg(stern.peak_pitch_change), stern.time_of_peak, stern.depth_change_at_peak
    );
    s += &format!(
        "| same with Z_ww = -1310 (Table 8.2 factor applied) | (reference file: ~12 deg) | peak pitch change {:.1} deg, depth change {:.2} m |\n",
        deg(stern_alt.peak_pitch_change), stern_alt.depth_change_at_peak
    );
    s += &format!(
        "| rudder 4 deg held | ~10 deg/s yaw rate | {:.1} deg/s after 10 s |\n\n",
        deg(rudder.final_yaw_rate)
    );
    s += "Eigenvalues of the linearisation at cruise (1/s), from the symbolic Jacobian:\n\n";
    s += &format!("- depth plane (w, q, θ): {}\n", fmt_eigs(&depth));
    s += &format!(
        "- pitch only (q, θ; heave frozen as in Prestero's pitch transfer function, whose poles are -0.55±0.47i): {}\n",
        fmt_eigs(&pitch_only)
    );
    s += &format!("- lateral plane (v, r): {}\n", fmt_eigs(&lateral));
    let munk = p.X_udot - p.Z_wdot;
    let lift = p.M_uw - munk;
    let u0 = cruise_speed(&pc);
    s += &format!(
        "\n**Why unstable.** In heave–pitch the destabilising Munk moment `M_uwa = X_udot − Z_wdot = {munk:.1} kg` \
         outweighs the stabilising body and fin lift moment (`{lift:.1} kg`), so `M_w = M_uw u = {:.1} kg·m/s` \
         at cruise is positive (Prestero's Table 9.3 also has M_w = +30.7): a nose-up angle of attack \
         raises the nose further. The thesis's stable pitch transfer function freezes heave (w = 0), \
         which removes exactly that coupling; our pitch-only eigenvalues are stable as well, and the \
         full depth plane is not. The lateral plane is the mirror case (N_uv). Quadratic drag and the \
         pitch restoring moment limit the divergence to a bounded turn or pitch excursion in the \
         nonlinear responses above, but the controller must stabilise what it tracks; the trim \
         checks are equilibria, not attractors.\n",
        p.M_uw * u0
    );
    s += "\nQuadratic drag (`Z_ww`, `M_qq`, ...) vanishes in the linearisation at w = q = 0, so the \
          eigenvalues depend only on the linear lift, Munk and added-mass terms.\n";
    Ok(s)
}
