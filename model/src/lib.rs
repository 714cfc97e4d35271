//! The 6-DOF underwater vehicle: equations, generated code, parameters, sensors. Its controllers,
//! trajectory, guidance and missions are the `control` crate, which depends on this one.
//!
//! # Frames and state
//! NED earth frame; body frame x forward, y starboard, z down, origin at the centre of buoyancy.
//! The 12 states are `x = [η, ν]`:
//!
//! | index | name | meaning | unit |
//! |---|---|---|---|
//! | 0–2 | `x y z` | position of the body origin in NED (z positive down = depth) | m |
//! | 3–5 | `phi theta psi` | Euler angles, ZYX (yaw ψ, then pitch θ, then roll φ) | rad |
//! | 6–8 | `u v w` | body-frame velocity of the origin **relative to the earth** | m/s |
//! | 9–11 | `p q r` | body-frame angular velocity | rad/s |
//!
//! Inputs `u_in = [thrust (N), stern_plane δs (rad), rudder δr (rad)]`; the ocean current
//! `v_c = [north, east, down]` (m/s) is constant in NED.
//!
//! # Equations
//! Kinematics `η' = J(η) ν`, `J = diag(R(Θ), T(Θ))` (Fossen 2011, ZYX). `T` is singular at
//! θ = ±90°; the safe API reports [`PhysicsError::PitchSingularity`] there.
//!
//! Kinetics in the velocity relative to the water `ν_r = ν − [Rᵀ v_c; 0]`:
//! `M ν_r' + C(ν_r) ν_r + D(ν_r) ν_r + g(η) = B(ν_r) u_in`, and since the current is constant
//! in NED, `ν' = ν_r' − [ω × (Rᵀ v_c); 0]` (the body-frame current turns with the body). For a
//! constant irrotational current, `M_RB ν' + C_RB(ν)ν = M_RB ν_r' + C_RB(ν_r)ν_r` (Fossen 2011,
//! Property 8.1), so writing everything in `ν_r` is exact.
//!
//! - `M = M_RB + M_A`; `M_RB = [m I, −m S(r_G); m S(r_G), I_o]`; `M_A = −[added-mass derivatives]`.
//! - `C = C_RB + C_A`, each from its mass matrix by Fossen's momentum construction
//!   `C(ν) = [0, −S(M11 ν1 + M12 ν2); −S(M11 ν1 + M12 ν2), −S(M21 ν1 + M22 ν2)]`: skew-symmetric.
//! - `D(ν) ν`: quadratic drag plus body and fin lift. Prestero's combined lift coefficients
//!   contain the added-mass parts that `C_A` already produces (`Y_ur = X_udot + Y_urf`, Munk
//!   `M_uw ⊃ X_udot − Z_wdot`, …); `D` uses the combined value minus the `C_A` part, so the total
//!   force equals Prestero's.
//! - `g(η)`: weight `W = m g` at `r_G`, buoyancy `B` at `r_B`.
//! - `B(ν) u_in = [thrust, Y_uudr u² δr, Z_uuds u² δs, (K_prop / X_prop) thrust, M_uuds u² δs,
//!   N_uudr u² δr]`, with `u` the relative surge speed.

pub mod actuators;
pub mod current;
pub mod open_loop;
pub mod physics;
pub mod process;
#[doc(hidden)]
pub mod reference;
pub mod sensors;
#[cfg(feature = "testing")]
pub mod testing;
pub mod trig;
pub mod vehicle;

/// The shipped default mission (`presets/waypoints.txt`: one waypoint per line, `#` comments),
/// the text behind `control::trajectory::DEFAULT_MISSION`. It lives beside the vehicle preset
/// because the build script also turns it into the FMU parameter's one-line form.
pub const DEFAULT_MISSION_FILE: &str = include_str!("../presets/waypoints.txt");

pub use physics::{Current, EarthFixed, Input, Linearization, PhysicsError, State, Vehicle};
pub use vehicle::{ParamError, VehicleParams, N_PARAMETERS, PARAMETERS};

/// The generated straight-line code (see `build.rs`). Prefer the safe API in [`physics`].
#[doc(hidden)]
pub mod generated {
    #![allow(clippy::all, clippy::pedantic, unused_variables)]
    include!(concat!(env!("OUT_DIR"), "/vehicle_generated.rs"));
}
