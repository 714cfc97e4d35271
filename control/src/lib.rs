//! The control stack of the AUV: trajectory ([`trajectory`]), LOS guidance ([`guidance`]), the
//! control laws ([`laws`], one module each; [`Controller`] here), law 4's estimator ([`adaptive`]) and the
//! closed-loop mission with its metrics ([`mission`]). The vehicle — its equations, the generated
//! code, the parameters and the sensors — is the `model` crate; nothing here knows FMI.
//!
//! The paper's dynamic state feedback ("adaptive") controller, its PID baseline, the
//! extended law and a genuinely adaptive law, each a module of [`laws`] registered by one
//! line ([`Law::ALL`]).
//!
//! # Actuated coordinates
//! Three of the six earth-fixed coordinates are actuated: the along-track position, pitch θ
//! and yaw ψ. With the unit path tangent `t` (NED) the selection is
//! `S = [tᵀ 0; 0 0 0 0 1 0; 0 0 0 0 0 1]` (3×6), `η_a = S η`, and the actuated model is
//! `M_a = S M_η Sᵀ`, `C_a = S C_η Sᵀ`, `D_a = S D_η Sᵀ`, `B_a = S B_η` (3×3, from the
//! generated earth-fixed terms of the controller's own vehicle model). Cross-track and vertical
//! errors are unactuated; LOS guidance turns them into θ and ψ references. `S` is taken as
//! constant over a step (its rate is curvature × speed).
//!
//! Errors `e = η_a,d − η_a`: `[tᵀ(p_d − p), θ_d − θ, wrap(ψ_d − ψ)]` (m, rad, rad) and
//! `e' = [tᵀ(v_d − ṗ), θ̇_d − θ̇, ψ̇_d − ψ̇]`, with `ṗ, θ̇, ψ̇` from `η' = J(η) ν`.
//!
//! # The laws
//! Each law is a module of [`laws`], registered by one line there ([`Law::ALL`]):
//! [`laws::ac`] (1, the paper's dynamic state feedback), [`laws::pid`] (2, its PID baseline),
//! [`laws::extended`] (3, law 1 with integral action and desired compensation),
//! [`laws::adaptive`] (4, Slotine–Li, estimator in [`adaptive`]). Laws 1–4 follow the shared
//! path reference through [`laws::tracking`] and solve `u_in = B_a⁻¹ τ_a`
//! ([`laws::actuated`]); a law may instead bring its own guidance and compute the fin commands
//! directly.
//!
//! # Model error
//! `model_error` ε perturbs only the hydrodynamic coefficients of the controller's model
//! (added mass, drag, lift, fin lift), uniformly (`× (1 + ε)`) or with seeded mixed signs
//! ([`ErrorPattern`]), see [`perturbed_model`].
//!
//! # Actuators and low speed
//! Fin authority goes as `u²`, so `B_a` is singular at rest. `B_a` is evaluated with the surge
//! speed floored at `speed_floor` (default 0.5 m/s); commands are then clipped to the fin range
//! (±13.6°, Prestero) and fin rate (default 30°/s), and thrust to `[0, max_thrust]`.

pub mod adaptive;
pub mod alos;
pub mod guidance;
pub mod laws;
pub mod mission;
pub mod trajectory;

use std::fmt;

use crate::adaptive::{coefficients, Estimator};
pub use crate::adaptive::{AdaptiveParams, AdaptiveVelocity};
pub use crate::alos::AlosParams;
use crate::guidance::{GuidanceError, LosParams};
pub use crate::laws::alos::WaypointGuidance;
pub use crate::laws::pid::PidGains;
pub use crate::laws::{ControlLaw, Law};
use crate::laws::{LawState, Measured, Setup};
use crate::trajectory::{PathErrors, Trajectory};
use model::physics::{euler_trig, kinematics_trig, PhysicsError, State, Vehicle, N_ADAPTIVE};
use model::vehicle::{ParamError, VehicleParams};

/// Releases this crate's process caches (the default mission's trajectory and the recent
/// missions' memo) and those of
/// `model`: the controller unit's unload hook (`fmi_glue::release_at_unload!`) calls it, so a
/// host that loads and unloads the unit once per run does not lose them with the library
/// (`model::process`). The next use builds them again.
pub fn release_process_caches() {
    trajectory::DEFAULT_TRAJECTORY.release();
    trajectory::TRAJECTORIES.release();
    model::process::release_process_caches();
}

/// `v` must be positive and finite: the check of every gain, pole and limit, named in the error.
pub(crate) fn require_positive(name: &'static str, v: f64) -> Result<(), ControlError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ControlError::BadParameter {
            name,
            value: v,
            requirement: "must be positive and finite",
        })
    }
}

/// Actuator limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorLimits {
    /// Fin deflection limit (rad), both fins.
    pub max_fin: f64,
    /// Fin rate limit (rad/s).
    pub max_fin_rate: f64,
    /// Thrust range (N).
    pub min_thrust: f64,
    pub max_thrust: f64,
}

impl ActuatorLimits {
    /// The defaults (a constant, so that tables can take their start values from it).
    pub const DEFAULT: Self = Self {
        max_fin: 13.6f64.to_radians(),
        max_fin_rate: 30f64.to_radians(),
        min_thrust: 0.0,
        // About twice the cruise thrust (REMUS tops out near 2.3 m/s).
        max_thrust: 10.0,
    };
}

impl Default for ActuatorLimits {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Everything that configures a controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerParams {
    pub law: Law,
    /// Error-dynamics stiffness per axis `[along, pitch, yaw]` (1/s²).
    pub k_p: [f64; 3],
    /// Error-dynamics damping per axis (1/s).
    pub k_d: [f64; 3],
    /// Pole of the γ filter per axis (1/s).
    pub lambda: [f64; 3],
    /// ILOS gain used by laws 3 and 4 (the others use plain LOS).
    pub ilos_gain: f64,
    pub los: LosParams,
    /// Relative error ε of the hydrodynamic coefficients of the controller's own vehicle model
    /// (0.1 = 10 %), see [`perturbed_model`].
    pub model_error: f64,
    /// How ε is spread: all `+ε` or seeded mixed signs.
    pub model_error_pattern: ErrorPattern,
    pub limits: ActuatorLimits,
    /// Surge speed floor for `B_a` (m/s).
    pub speed_floor: f64,
    /// Gains and adaptation of law 4.
    pub adaptive: AdaptiveParams,
    /// Guidance and autopilot gains of law 5 (MSS's published REMUS 100 set).
    pub alos: AlosParams,
}

impl ControllerParams {
    /// The defaults, written once: [`Default`] and the controller unit's start values are
    /// this constant.
    pub const DEFAULT: Self = Self {
        law: Law::DynamicStateFeedback,
        k_p: [0.16, 1.0, 1.0],
        k_d: [0.8, 2.0, 2.0],
        lambda: [1.0, 2.0, 2.0],
        ilos_gain: 0.1,
        los: LosParams::DEFAULT,
        model_error: 0.0,
        model_error_pattern: ErrorPattern::Uniform,
        limits: ActuatorLimits::DEFAULT,
        speed_floor: 0.5,
        adaptive: AdaptiveParams::DEFAULT,
        alos: AlosParams::DEFAULT,
    };
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Why a controller could not be built or could not compute a command.
#[derive(Debug, Clone, PartialEq)]
pub enum ControlError {
    /// The controller's vehicle model is invalid (possibly after `model_error`).
    Model(ParamError),
    Guidance(GuidanceError),
    /// A gain or limit is out of range.
    BadParameter {
        name: &'static str,
        value: f64,
        requirement: &'static str,
    },
    /// The measured state is unusable (NaN, pitch singularity).
    Physics(PhysicsError),
    /// `B_a` cannot be inverted.
    SingularInputMatrix,
}

impl fmt::Display for ControlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ControlError::Model(e) => write!(f, "controller model: {e}"),
            ControlError::Guidance(e) => write!(f, "guidance: {e}"),
            ControlError::BadParameter {
                name,
                value,
                requirement,
            } => {
                write!(f, "controller parameter `{name}` = {value}: {requirement}")
            }
            ControlError::Physics(e) => write!(f, "measured state: {e}"),
            ControlError::SingularInputMatrix => {
                write!(f, "the actuated input matrix B_a is singular")
            }
        }
    }
}

impl std::error::Error for ControlError {}

impl From<PhysicsError> for ControlError {
    fn from(e: PhysicsError) -> Self {
        ControlError::Physics(e)
    }
}

/// How `model_error` is spread over the hydrodynamic coefficients of the controller's model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ErrorPattern {
    /// Every hydrodynamic coefficient × `(1 + ε)` (the paper's reading of "ε model error").
    #[default]
    Uniform,
    /// Each hydrodynamic coefficient × `(1 + s_i ε)` with signs `s_i = ±1` drawn from the seed
    /// (a symmetric added-mass pair shares one sign).
    MixedSign { seed: u64 },
}

impl ErrorPattern {
    /// The FMU's `model_error_pattern` integer: 0 = uniform, `n ≥ 1` = mixed signs, seed `n`.
    pub fn from_integer(n: i32) -> Option<Self> {
        match n {
            0 => Some(ErrorPattern::Uniform),
            n if n > 0 => Some(ErrorPattern::MixedSign { seed: n as u64 }),
            _ => None,
        }
    }

    /// The inverse of [`ErrorPattern::from_integer`] (seeds beyond `i32::MAX` saturate).
    pub const fn to_integer(self) -> i32 {
        match self {
            ErrorPattern::Uniform => 0,
            ErrorPattern::MixedSign { seed } if seed > i32::MAX as u64 => i32::MAX,
            ErrorPattern::MixedSign { seed } => seed as i32,
        }
    }

    /// The sign `s_i` this pattern gives the coefficient `name`.
    pub fn sign(self, name: &str) -> f64 {
        let ErrorPattern::MixedSign { seed } = self else {
            return 1.0;
        };
        // A tied partner takes the sign of the coefficient that stands for the pair.
        let name = model::vehicle::TIED_COEFFICIENTS
            .iter()
            .find(|(_, b)| *b == name)
            .map_or(name, |(a, _)| *a);
        // FNV-1a of the name, mixed with the seed by splitmix64: stable across platforms and
        // independent of the table order.
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for byte in name.bytes() {
            h = (h ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
        }
        let mut z = h ^ seed.wrapping_mul(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        if z & 1 == 0 {
            1.0
        } else {
            -1.0
        }
    }
}

/// The controller's own vehicle model: the nominal parameters with every hydrodynamic
/// coefficient ([`model::vehicle::HYDRODYNAMIC_COEFFICIENTS`]: added mass, drag, lift, fin lift)
/// scaled by `1 + s_i ε` (`s_i` from `pattern`). Rigid-body quantities (mass, inertia, centres,
/// weight, buoyancy) and the propeller are measured on a real vehicle and kept exact.
///
/// Scaling the rigid-body terms too (as an earlier version did) made the whole model `(1 + ε)`
/// times the truth, which cancels in `B_a⁻¹ τ_a`: the fin commands did not change at all.
pub fn perturbed_model(
    nominal: &VehicleParams,
    model_error: f64,
    pattern: ErrorPattern,
) -> Result<VehicleParams, ParamError> {
    let mut a = nominal.to_array();
    for name in model::vehicle::HYDRODYNAMIC_COEFFICIENTS {
        let i = model::vehicle::parameter_index(name).expect("hydrodynamic names are parameters");
        a[i] *= 1.0 + pattern.sign(name) * model_error;
    }
    let p = VehicleParams::from_array(&a);
    p.validate()?;
    Ok(p)
}

/// Actuator commands.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Command {
    /// Propeller thrust (N).
    pub thrust: f64,
    /// Stern-plane deflection δs (rad).
    pub stern_plane: f64,
    /// Rudder deflection δr (rad).
    pub rudder: f64,
}

impl Command {
    pub fn as_array(&self) -> [f64; 3] {
        [self.thrust, self.stern_plane, self.rudder]
    }
}

/// What a controller reports beside its command (the FMU's diagnostic outputs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diagnostics {
    /// Reference position (NED, m).
    pub position_ref: [f64; 3],
    /// Desired pitch and heading after guidance (rad).
    pub theta_ref: f64,
    pub psi_ref: f64,
    /// Reference speed along the path (m/s).
    pub u_ref: f64,
    /// Path errors (m): along-track `tᵀ(p_d − p)`, cross-track (> 0 to starboard), vertical
    /// (> 0 below the path).
    pub errors: PathErrors,
    /// Attitude errors θ_d − θ and wrap(ψ_d − ψ) (rad).
    pub pitch_error: f64,
    pub yaw_error: f64,
    /// Which actuators are at a range limit: thrust, stern plane, rudder (the fin rate limit
    /// is applied but not flagged).
    pub saturated: [bool; 3],
    /// `γ` of laws 1 and 3 (zero for PID).
    pub gamma: [f64; 3],
    /// Law 5's crab-angle estimates and active waypoint at this output (filled in by the
    /// controller; `None` for the other laws).
    pub waypoint_guidance: Option<WaypointGuidance>,
}

/// What the last output computation left for the state advance.
#[derive(Debug, Clone, Copy)]
struct Pending {
    time: f64,
    saturated: [bool; 3],
    command: Command,
}

/// A controller instance: its parameters, its own model, the trajectory, the law it flies
/// (with that law's states) and the actuator limiter.
///
/// Use as a sampled controller: [`Controller::output`] at `t_k` with the measured state, then
/// [`Controller::advance`] by the step `h` (internal states move with the inputs of `t_k` held).
#[derive(Debug, Clone)]
pub struct Controller {
    params: ControllerParams,
    model: Vehicle,
    trajectory: Trajectory,
    law: LawState,
    /// The command last applied and when (for the fin rate limit).
    last_command: Option<(f64, Command)>,
    pending: Option<Pending>,
    /// The controller's model's coefficients as an estimator that never moves: what
    /// [`Controller::estimates`] reports for a law without estimates.
    fixed_estimator: Estimator,
}

/// The controller's own part of [`Controller::dynamic_state`]: the last applied command
/// `(has_last, time, thrust, stern, rudder)`.
const COMMAND_STATE_LEN: usize = 5;

impl Controller {
    /// Builds a controller: validates gains and limits (every law's, whichever flies), applies
    /// `model_error` to the nominal vehicle, and builds the law.
    pub fn new(
        params: ControllerParams,
        nominal: &VehicleParams,
        trajectory: Trajectory,
    ) -> Result<Self, ControlError> {
        let positive = require_positive;
        for i in 0..3 {
            positive("k_p", params.k_p[i])?;
            positive("k_d", params.k_d[i])?;
            positive("lambda", params.lambda[i])?;
        }
        positive("max_fin", params.limits.max_fin)?;
        positive("max_fin_rate", params.limits.max_fin_rate)?;
        positive("max_thrust", params.limits.max_thrust)?;
        positive("speed_floor", params.speed_floor)?;
        if !(params.limits.min_thrust.is_finite()
            && params.limits.min_thrust < params.limits.max_thrust)
        {
            return Err(ControlError::BadParameter {
                name: "min_thrust",
                value: params.limits.min_thrust,
                requirement: "must be finite and below max_thrust",
            });
        }
        // Every factor 1 ± ε stays in (0.1, 11): no coefficient changes sign.
        let (error_ok, requirement) = match params.model_error_pattern {
            ErrorPattern::Uniform => (
                params.model_error > -0.9 && params.model_error < 10.0,
                "must be in (-0.9, 10)",
            ),
            ErrorPattern::MixedSign { .. } => (
                params.model_error.abs() < 0.9,
                "must be in (-0.9, 0.9) with a mixed-sign pattern",
            ),
        };
        if !(params.model_error.is_finite() && error_ok) {
            return Err(ControlError::BadParameter {
                name: "model_error",
                value: params.model_error,
                requirement,
            });
        }
        if !(params.ilos_gain.is_finite() && params.ilos_gain >= 0.0) {
            return Err(ControlError::BadParameter {
                name: "ilos_gain",
                value: params.ilos_gain,
                requirement: "must be finite and >= 0",
            });
        }
        LawState::validate_all(&params)?;
        let nominal_vehicle = Vehicle::new(*nominal).map_err(ControlError::Model)?;
        let model_params = perturbed_model(nominal, params.model_error, params.model_error_pattern)
            .map_err(ControlError::Model)?;
        let model = Vehicle::new(model_params).map_err(ControlError::Model)?;
        let law = LawState::new(
            params.law,
            &Setup {
                params: &params,
                nominal: &nominal_vehicle,
                model: &model,
                model_params: &model_params,
                trajectory: &trajectory,
            },
        )?;
        Ok(Self {
            params,
            model,
            trajectory,
            law,
            last_command: None,
            pending: None,
            fixed_estimator: Estimator::new(coefficients(&model_params), params.adaptive.bound),
        })
    }

    /// The current estimates of [`model::physics::ADAPTIVE_COEFFICIENTS`] (law 4; the other
    /// laws report their fixed model's values).
    pub fn estimates(&self) -> &[f64; N_ADAPTIVE] {
        &self.estimator().theta
    }

    /// The law's estimator (estimates, prior and bounds), or for a law without one the fixed
    /// model's coefficients as an estimator that never moves.
    pub fn estimator(&self) -> &Estimator {
        self.law.estimator().unwrap_or(&self.fixed_estimator)
    }

    /// Length of [`Controller::dynamic_state`] (it depends on the law).
    pub fn dynamic_state_len(&self) -> usize {
        COMMAND_STATE_LEN + self.law.state_len()
    }

    /// Everything that evolves in time, as numbers: the last applied command
    /// `(has_last, time, thrust, stern, rudder)`, then the law's states
    /// ([`ControlLaw::save_state`]). With the parameters this is the whole controller (the
    /// pending output is recomputed from the inputs).
    pub fn dynamic_state(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(self.dynamic_state_len());
        let (t, c) = self.last_command.unwrap_or((0.0, Command::default()));
        v.push(f64::from(u8::from(self.last_command.is_some())));
        v.extend_from_slice(&[t, c.thrust, c.stern_plane, c.rudder]);
        self.law.save_state(&mut v);
        debug_assert_eq!(v.len(), self.dynamic_state_len());
        v
    }

    /// Restores [`Controller::dynamic_state`] (the pending output is dropped: the next
    /// [`Controller::output`] recomputes it). Non-finite values or a wrong length are refused.
    pub fn set_dynamic_state(&mut self, v: &[f64]) -> Result<(), String> {
        if v.len() != self.dynamic_state_len() {
            return Err(format!(
                "controller state has {} numbers, expected {} for law {}",
                v.len(),
                self.dynamic_state_len(),
                self.law.law()
            ));
        }
        if !v.iter().all(|x| x.is_finite()) {
            return Err("controller state is not finite".into());
        }
        self.law.check_state(&v[COMMAND_STATE_LEN..])?;
        self.last_command = (v[0] != 0.0).then_some((
            v[1],
            Command {
                thrust: v[2],
                stern_plane: v[3],
                rudder: v[4],
            },
        ));
        self.law.restore_state(&v[COMMAND_STATE_LEN..]);
        self.pending = None;
        Ok(())
    }

    /// Law 4's input gains, composite adaptation, current estimate and speed governor (`None`
    /// for the other laws).
    pub fn hold(&self) -> Option<&adaptive::Hold> {
        self.law.hold()
    }

    /// Law 5's crab-angle estimates and active waypoint (`None` for the other laws).
    pub fn waypoint_guidance(&self) -> Option<WaypointGuidance> {
        self.law.waypoint_guidance()
    }

    /// The smallest eigenvalue of the law's excitation (Gram) matrix, for a law that has one
    /// (law 4: [`adaptive::Hold::gram_smallest_eigenvalue`]).
    pub fn gram_smallest_eigenvalue(&self) -> Option<f64> {
        self.law.gram_smallest_eigenvalue()
    }

    /// A warning for the unit's log, at most once per instance (law 4's speed governor).
    pub fn take_warning(&mut self) -> Option<&'static str> {
        self.law.take_warning()
    }

    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    /// Back to the state before the first output.
    pub fn reset(&mut self) {
        self.law.reset();
        self.last_command = None;
        self.pending = None;
    }

    /// The command at time `t` (s) for the measured state `x`. Does not advance the internal
    /// states; calling it again with other inputs recomputes.
    #[inline]
    pub fn output(&mut self, t: f64, x: &State) -> Result<(Command, Diagnostics), ControlError> {
        if !t.is_finite() {
            return Err(ControlError::BadParameter {
                name: "time",
                value: t,
                requirement: "must be finite",
            });
        }
        let eta: [f64; 6] = std::array::from_fn(|i| x[i]);
        let nu: [f64; 6] = std::array::from_fn(|i| x[6 + i]);
        model::physics::check_pose_velocity(&eta, &nu)?;
        // The Euler angles' sines and cosines once, for the kinematics, the reference velocity
        // and the actuated terms.
        let trig = euler_trig(&eta);
        let eta_dot = kinematics_trig(&trig, &nu);
        let measured = Measured {
            t,
            x,
            eta,
            nu,
            trig,
            eta_dot,
            params: &self.params,
            model: &self.model,
            trajectory: &self.trajectory,
        };
        let out = self.law.output(&measured)?;
        let (command, saturated) = self.limit(t, out.raw);
        self.law.applied(command.as_array(), saturated);
        let mut diagnostics = out.diagnostics;
        diagnostics.saturated = saturated;
        diagnostics.waypoint_guidance = self.law.waypoint_guidance();
        self.pending = Some(Pending {
            time: t,
            saturated,
            command,
        });
        Ok((command, diagnostics))
    }

    /// Clips to the actuator range and the fin rate limit (relative to the last applied
    /// command and the time since it).
    fn limit(&self, t: f64, raw: [f64; 3]) -> (Command, [bool; 3]) {
        let l = &self.params.limits;
        let mut sat = [false; 3];
        let thrust = raw[0].clamp(l.min_thrust, l.max_thrust);
        sat[0] = thrust != raw[0];
        let mut fins = [raw[1], raw[2]];
        for (k, fin) in fins.iter_mut().enumerate() {
            let mut v = fin.clamp(-l.max_fin, l.max_fin);
            // Only the range limit counts as saturation (for anti-windup and the tables): the
            // rate limit is hit briefly all the time under sensor noise, and freezing the
            // integrators then would switch integral action off.
            sat[k + 1] = v != *fin;
            if let Some((last_time, last)) = self.last_command {
                let dt = (t - last_time).max(0.0);
                let prev = if k == 0 {
                    last.stern_plane
                } else {
                    last.rudder
                };
                let max_change = l.max_fin_rate * dt;
                v = v.clamp(prev - max_change, prev + max_change);
            }
            *fin = v;
        }
        (
            Command {
                thrust,
                stern_plane: fins[0],
                rudder: fins[1],
            },
            sat,
        )
    }

    /// Advances the law's states by `h` (s) with the inputs of the last [`output`] held
    /// (zero-order hold; [`ControlLaw::advance`]), and remembers the command applied.
    ///
    /// [`output`]: Controller::output
    pub fn advance(&mut self, h: f64) -> Result<(), ControlError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(ControlError::BadParameter {
                name: "step",
                value: h,
                requirement: "must be positive and finite",
            });
        }
        let Some(p) = self.pending.take() else {
            return Ok(()); // nothing computed yet: nothing to advance
        };
        self.law.advance(h, p.saturated)?;
        self.last_command = Some((p.time, p.command));
        Ok(())
    }
}
