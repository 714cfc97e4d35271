//! The field's reference REMUS 100 autopilot: 3-D adaptive line-of-sight (ALOS) guidance on
//! waypoint-to-waypoint straight lines (Fossen & Aguiar, "A uniform semiglobal exponential stable
//! adaptive line-of-sight (ALOS) guidance law for 3-D path following", Automatica 163:111556,
//! 2024), integral sliding-mode heading control on the first-order (Nomoto) yaw model and PID pitch
//! control (Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed., 2021),
//! with the gains of the Marine Systems Simulator's REMUS 100 script (MSS,
//! `VESSELS/SIMremus100.m`) as defaults, and a surge-speed PI for the thrust.
//!
//! Self-contained: [`AlosState`] is a sampled controller in the style of [`crate::Controller`]
//! ([`AlosState::output`] at `t_k`, then [`AlosState::advance`] by `h` with the inputs of `t_k`
//! held), over a waypoint list and an [`AlosParams`]; law 5 ([`crate::laws::alos`]) flies it
//! inside the controller, with the controller's actuator limits.
//!
//! # Path and errors
//! Waypoints `p_1 … p_n` (NED, m), `n ≥ 2`. The active segment runs from `p_k` to `p_{k+1}`, with
//! azimuth `π_h = atan2(Δy, Δx)` and elevation `π_v = atan2(−Δz, √(Δx² + Δy²))` (> 0 climbing).
//! The path errors are the vehicle's position in the path frame,
//! `[x_e, y_e, z_e]ᵀ = R_y(π_v)ᵀ R_z(π_h)ᵀ (p − p_k)`: along-track, cross-track (> 0 to
//! starboard of the path) and vertical-track (> 0 below it). After the last waypoint the path
//! continues from `p_n` level, on the bearing of the last segment.
//!
//! # Guidance (the paper's law)
//! `ψ_los = π_h − β̂_c − atan(y_e / Δ_h)`, `θ_los = π_v + α̂_c + atan(z_e / Δ_v)`, where `β̂_c` and
//! `α̂_c` estimate the horizontal and vertical crab angles, the angles between the body x axis and
//! the velocity over ground (`course = ψ + β_c`, flight-path angle `= θ − α_c`), which a current
//! makes nonzero on the path. The adaptation laws are
//! `β̂_c' = γ_h Δ_h / √(Δ_h² + y_e²) · Proj(β̂_c, y_e)` and
//! `α̂_c' = γ_v Δ_v / √(Δ_v² + z_e²) · Proj(α̂_c, z_e)`, with the parameter projection
//! `Proj(θ̂, τ) = (1 − c) τ` if `|θ̂| > M` and `θ̂ τ > 0`, else `τ`,
//! `c = min(1, (θ̂² − M²) / (M_ε² − M²))`, `M_ε = M + ε`: in continuous time `|θ̂| ≤ M_ε` for
//! all time from `|θ̂(0)| ≤ M`. The estimates are advanced by explicit Euler at the sampling
//! step, as in the paper's discrete implementation, and then clamped into `[−M_ε, M_ε]`, which
//! keeps the continuous-time bound (an Euler step can cross `M_ε` by one increment). MSS's
//! projection has `M_ε` in place of `θ̂` in `c`'s numerator, so `c = 1` there (a hard stop at
//! `M`); the smooth form above is the paper's.
//!
//! Waypoint switching: when the vehicle is inside the sphere of acceptance of radius `R` around
//! `p_{k+1}`, `k` moves on at the end of that step (the command of the step is still computed
//! on the old segment; the estimates carry over).
//!
//! # LOS observer (MSS `LOSobserver`; differentiator discretised exactly, handbook eqs. B.46–47)
//! The raw LOS angles step at a switch; the autopilots follow their observed values. Per angle,
//! with state `(χ_d, ρ)` and `K_f`, `T_f`:
//! `χ_d[k+1] = χ_d[k] + h (ρ[k] + K_f ssa(χ_los[k] − χ_d[k]))`, `ξ = χ_d[k] − ρ[k]`,
//! `ξ[k+1] = e^{−h/T_f} ξ + (1 − e^{−h/T_f}) χ_d[k+1]`, `ρ[k+1] = χ_d[k+1] − ξ[k+1]`; the
//! yaw rate reference `ρ` is clamped to `±r_max`. `ρ` is the exactly discretised high-pass
//! `T_f s / (T_f s + 1)` of `χ_d`, i.e. `T_f` times its filtered rate; it is fed forward and
//! handed to the autopilots as the rate reference unscaled, as in MSS, which makes the loop
//! `s² + (1/T_f − 1 + K_f) s + K_f/T_f` (time in s): well damped (ζ ≈ 0.89) at the published
//! `K_f = 0.5`, `T_f = 1/(5 K_f)`. With the rate itself (`ρ/T_f`) the loop would be
//! `s² + K_f s + K_f/T_f`, ζ ≈ 0.22. The commands therefore do not step at a switch: the active
//! segment enters them only through this integrating observer.
//!
//! # Heading: integral sliding mode (handbook eq. 16.479)
//! First-order yaw model `T ṙ + r = K δ` (`K`: steady turn rate per rudder angle, 1/s). With
//! `e = ssa(ψ − ψ_d)`, `ė = r − r_d`, `r_r = r_d − 2λ e − λ² ∫e`, `ṙ_r = a_d − 2λ ė − λ² e` and
//! `σ = r − r_r`: `δ = (T ṙ_r + r_r − K_d σ − K_σ sat(σ/φ_b)) / K`. The observer gives no
//! acceleration: `a_d = 0` (as MSS). On `σ = 0` the heading error obeys `(s + λ)² e = 0`.
//!
//! # Pitch and depth: PID
//! `δ_s = −K_p ssa(θ − θ_d) − K_d q − K_i ∫ssa(θ − θ_d) − K_w w`. The depth outer loop is the
//! vertical-plane ALOS: `θ_d` comes from the vertical-track error `z_e`, i.e. the depth error to
//! the path (in MSS's ALOS mode the depth PI of its depth-keeping mode is replaced the same way).
//!
//! # Sign conventions
//! The handbook and MSS write the laws for a rudder that turns to starboard and stern planes that
//! pitch the nose up for a positive deflection. This project's plant (Prestero's coefficients,
//! `N_uudr < 0`, `M_uuds < 0`) turns to port and pitches nose down, so both fin commands are the
//! negated handbook expressions.
//!
//! # Speed
//! MSS runs the propeller at a constant 1300 rpm (a ramp from 1000 rpm at 1 rpm per sample):
//! about constant speed through the water. This plant takes thrust, so the speed is held by a
//! PI on the surge over ground `u` (what the navigation measures; the controller does not know
//! the current): `τ = k_p (u_d − u) + k_i ∫(u_d − u)`, integral frozen while the thrust
//! saturates. The defaults place both closed-loop poles at `−0.3 rad/s` on the surge model
//! `m u' = −d u + τ` linearised at 2.1 m/s (`m = mass − X_u̇ = 31.4 kg`,
//! `d = 2 |X_u|u|| u_d = 6.8 N·s/m`): `k_p = 2 ω m − d ≈ 12`, `k_i = ω² m ≈ 2.8`, fast enough
//! to reach cruise in about 20 s, as MSS's rpm ramp does, and slow against the fin loops. The
//! default speed, 2.1 m/s, is MSS's steady speed at 1300 rpm (speed in proportion to rpm from
//! MSS's 2.5 m/s at 1525 rpm).
//!
//! # Gains
//! Defaults are MSS's: `Δ_h = Δ_v = 20 m`, `γ_h = γ_v = 0.001`, `M = 20°`, `ε = 0.001 rad`,
//! `R = 5 m`, `K_f = 0.5`, `r_max = 5°/s`, `T = 1 s`, `λ = 1` (ALOS mode), `K_d = 0`,
//! `K_σ = 0.05`, `φ_b = 0.1`, pitch `K_p = 5`, `K_d = 2 s`, `K_i = 0.3 1/s`, `K_w = 5 s/m`,
//! fins ±15°. Flown as law 5 the controller's limits govern instead (±13.6°, the fin stop of
//! Prestero's REMUS 100, the vehicle every law flies): a deflection limit belongs to the vehicle,
//! and MSS's ±15° to MSS's REMUS model; `max_fin` binds an [`AlosState`] flown on its own.
//! Not from MSS: the speed PI (MSS has none) and the fin rate limit, 30°/s, which every law of
//! this project flies with (MSS has none).
//!
//! Retuned, one gain: the Nomoto gain `K`, a property of the vehicle, not of the autopilot. MSS
//! takes it as the steady turn rate at full rudder over full rudder of its own REMUS model,
//! 5°/s at 20°: `K = 0.25 1/s`. The same recipe on this plant (Prestero's coefficients, from
//! the thrust that holds 2.1 m/s, rudder at 15°) gives 11.5°/s, `K = 0.77 1/s` (a test checks
//! it against the plant). With 0.25 the law asks for about three times the rudder this plant
//! needs, and against the fin rate limit the heading loop limit-cycles: in E6 the rudder sits
//! at its range limit 19 % of the time with an RMS rate of 12°/s (0.2 % and 1.5°/s with 0.77;
//! without the rate limit, MSS's 0.25 flies too). `T` stays MSS's 1 s (this plant's yaw rate
//! reaches 63 % of a small step's steady value in 0.5 s; the loop does not need the change).

use std::fmt;

use crate::trajectory::wrap_to_pi;
use crate::Command;
use model::physics::{check_pose_velocity, index, PhysicsError, State};
use model::trig;

/// MSS's REMUS 100 waypoints (`SIMremus100.m`), NED (m): `x = [0 −20 −100 0 200 200 400]`,
/// `y = [0 200 600 950 1300 1800 2200]`, `z = [0 10 100 100 50 50 50]` (scenario E6 flies them;
/// the autopilot's tests too).
pub const MSS_WAYPOINTS: [[f64; 3]; 7] = [
    [0.0, 0.0, 0.0],
    [-20.0, 200.0, 10.0],
    [-100.0, 600.0, 100.0],
    [0.0, 950.0, 100.0],
    [200.0, 1300.0, 50.0],
    [200.0, 1800.0, 50.0],
    [400.0, 2200.0, 50.0],
];

/// Every gain and limit of the ALOS autopilot. [`Default`] is the published MSS REMUS 100 set
/// (module docs) with the Nomoto gain of this plant, plus this project's speed PI and fin rate
/// limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlosParams {
    /// Horizontal lookahead distance Δ_h (m).
    pub lookahead_horizontal: f64,
    /// Vertical lookahead distance Δ_v (m).
    pub lookahead_vertical: f64,
    /// Adaptation gain of the horizontal crab-angle estimate γ_h (1/(m·s)).
    pub adaptation_horizontal: f64,
    /// Adaptation gain of the vertical crab-angle estimate γ_v (1/(m·s)).
    pub adaptation_vertical: f64,
    /// Projection bound M of both estimates (rad).
    pub crab_bound: f64,
    /// Projection margin ε (rad): the estimates stay within `M + ε`.
    pub projection_margin: f64,
    /// Radius of the sphere of acceptance around the next waypoint (m).
    pub acceptance_radius: f64,
    /// LOS observer gain K_f (1/s).
    pub observer_gain: f64,
    /// LOS observer differentiator time constant T_f (s).
    pub differentiator_time: f64,
    /// Limit of the yaw rate reference r_max (rad/s).
    pub max_yaw_rate: f64,
    /// Nomoto gain K: steady turn rate per rudder angle (1/s), for a rudder that turns to
    /// starboard when positive (retuned to this plant, module docs).
    pub nomoto_gain: f64,
    /// Nomoto time constant T (s).
    pub nomoto_time: f64,
    /// Sliding-surface pole λ (1/s).
    pub heading_lambda: f64,
    /// Linear gain on σ, K_d (1/s) (the handbook's PID variant; 0 for sliding mode).
    pub heading_kd: f64,
    /// Sliding-mode gain K_σ (rad/s²).
    pub heading_k_sigma: f64,
    /// Boundary-layer thickness φ_b of `sat(σ/φ_b)` (rad/s).
    pub boundary_layer: f64,
    /// Pitch proportional gain (rad of fin per rad).
    pub pitch_kp: f64,
    /// Pitch-rate gain (s).
    pub pitch_kd: f64,
    /// Pitch integral gain (1/s).
    pub pitch_ki: f64,
    /// Heave-velocity gain K_w (rad of fin per m/s).
    pub heave_gain: f64,
    /// Surge speed reference u_d (m/s).
    pub cruise_speed: f64,
    /// Speed PI proportional gain (N·s/m).
    pub speed_kp: f64,
    /// Speed PI integral gain (N/m).
    pub speed_ki: f64,
    /// Fin deflection limit, both fins (rad).
    pub max_fin: f64,
    /// Fin rate limit (rad/s).
    pub max_fin_rate: f64,
    /// Thrust limit (N); thrust is in `[0, max_thrust]`.
    pub max_thrust: f64,
}

impl Default for AlosParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl AlosParams {
    /// The defaults, written once ([`Default`], the controller's `alos` field and the
    /// controller unit's start values).
    pub const DEFAULT: Self = Self {
        lookahead_horizontal: 20.0,
        lookahead_vertical: 20.0,
        adaptation_horizontal: 0.001,
        adaptation_vertical: 0.001,
        crab_bound: 20f64.to_radians(),
        projection_margin: 0.001,
        acceptance_radius: 5.0,
        observer_gain: 0.5,
        // MSS: the rate loop five times faster than the angle loop, 1/T_f = 5 K_f.
        differentiator_time: 1.0 / (5.0 * 0.5),
        max_yaw_rate: 5f64.to_radians(),
        // Retuned (module docs): MSS's recipe, steady turn rate at full rudder over full
        // rudder, on this plant (11.5°/s at 15°); MSS's REMUS model gives 5/20.
        nomoto_gain: 0.77,
        nomoto_time: 1.0,
        heading_lambda: 1.0,
        heading_kd: 0.0,
        heading_k_sigma: 0.05,
        boundary_layer: 0.1,
        pitch_kp: 5.0,
        pitch_kd: 2.0,
        pitch_ki: 0.3,
        heave_gain: 5.0,
        cruise_speed: 2.1,
        speed_kp: 12.0,
        speed_ki: 2.8,
        max_fin: 15f64.to_radians(),
        max_fin_rate: 30f64.to_radians(),
        max_thrust: 10.0,
    };

    /// Every parameter with its name, in declaration order (for messages and tables).
    pub fn named(&self) -> [(&'static str, f64); 26] {
        [
            ("lookahead_horizontal", self.lookahead_horizontal),
            ("lookahead_vertical", self.lookahead_vertical),
            ("adaptation_horizontal", self.adaptation_horizontal),
            ("adaptation_vertical", self.adaptation_vertical),
            ("crab_bound", self.crab_bound),
            ("projection_margin", self.projection_margin),
            ("acceptance_radius", self.acceptance_radius),
            ("observer_gain", self.observer_gain),
            ("differentiator_time", self.differentiator_time),
            ("max_yaw_rate", self.max_yaw_rate),
            ("nomoto_gain", self.nomoto_gain),
            ("nomoto_time", self.nomoto_time),
            ("heading_lambda", self.heading_lambda),
            ("heading_kd", self.heading_kd),
            ("heading_k_sigma", self.heading_k_sigma),
            ("boundary_layer", self.boundary_layer),
            ("pitch_kp", self.pitch_kp),
            ("pitch_kd", self.pitch_kd),
            ("pitch_ki", self.pitch_ki),
            ("heave_gain", self.heave_gain),
            ("cruise_speed", self.cruise_speed),
            ("speed_kp", self.speed_kp),
            ("speed_ki", self.speed_ki),
            ("max_fin", self.max_fin),
            ("max_fin_rate", self.max_fin_rate),
            ("max_thrust", self.max_thrust),
        ]
    }

    /// Refuses a non-finite value, a gain that must be positive and is not, and a crab bound
    /// that leaves no room below 90°.
    pub fn validate(&self) -> Result<(), AlosError> {
        // Gains that may be zero (a loop switched off); everything else must be positive.
        const MAY_BE_ZERO: [&str; 8] = [
            "adaptation_horizontal",
            "adaptation_vertical",
            "heading_kd",
            "heading_k_sigma",
            "pitch_kd",
            "pitch_ki",
            "heave_gain",
            "speed_ki",
        ];
        for (name, value) in self.named() {
            let zero_ok = MAY_BE_ZERO.contains(&name);
            let ok = value.is_finite() && (value > 0.0 || (zero_ok && value == 0.0));
            if !ok {
                return Err(AlosError::BadParameter {
                    name,
                    value,
                    requirement: if zero_ok {
                        "must be finite and >= 0"
                    } else {
                        "must be positive and finite"
                    },
                });
            }
        }
        if self.crab_bound + self.projection_margin >= std::f64::consts::FRAC_PI_2 {
            return Err(AlosError::BadParameter {
                name: "crab_bound",
                value: self.crab_bound,
                requirement: "crab_bound + projection_margin must be below 90°",
            });
        }
        Ok(())
    }

    /// The bound the estimates never leave, `M + ε` (rad).
    pub fn estimate_limit(&self) -> f64 {
        self.crab_bound + self.projection_margin
    }
}

/// Why the ALOS autopilot could not be built, restored or run.
#[derive(Debug, Clone, PartialEq)]
pub enum AlosError {
    BadParameter {
        name: &'static str,
        value: f64,
        requirement: &'static str,
    },
    /// The waypoint list is unusable (fewer than two, not finite, too close together).
    Waypoints(String),
    /// The measured state is unusable (NaN, pitch singularity).
    Physics(PhysicsError),
    /// A restored dynamic state is unusable.
    State(String),
}

impl fmt::Display for AlosError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AlosError::BadParameter {
                name,
                value,
                requirement,
            } => write!(f, "ALOS parameter `{name}` = {value}: {requirement}"),
            AlosError::Waypoints(m) => write!(f, "ALOS waypoints: {m}"),
            AlosError::Physics(e) => write!(f, "measured state: {e}"),
            AlosError::State(m) => write!(f, "ALOS state: {m}"),
        }
    }
}

impl std::error::Error for AlosError {}

impl From<PhysicsError> for AlosError {
    fn from(e: PhysicsError) -> Self {
        AlosError::Physics(e)
    }
}

/// The straight line the guidance follows: origin, azimuth and elevation, and the waypoint
/// that ends it (`None` after the last waypoint).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub origin: [f64; 3],
    /// π_h (rad).
    pub azimuth: f64,
    /// π_v (rad), > 0 climbing.
    pub elevation: f64,
    pub end: Option<[f64; 3]>,
}

impl Segment {
    /// `[x_e, y_e, z_e] = R_y(π_v)ᵀ R_z(π_h)ᵀ (p − origin)` (m).
    pub fn errors(&self, p: [f64; 3]) -> [f64; 3] {
        let d = [
            p[0] - self.origin[0],
            p[1] - self.origin[1],
            p[2] - self.origin[2],
        ];
        let (sh, ch) = trig::sin_cos(self.azimuth);
        let (sv, cv) = trig::sin_cos(self.elevation);
        let ax = ch * d[0] + sh * d[1];
        let ay = -sh * d[0] + ch * d[1];
        [cv * ax - sv * d[2], ay, sv * ax + cv * d[2]]
    }

    /// The unit tangent (NED).
    pub fn tangent(&self) -> [f64; 3] {
        let (sh, ch) = trig::sin_cos(self.azimuth);
        let (sv, cv) = trig::sin_cos(self.elevation);
        [cv * ch, cv * sh, -sv]
    }
}

/// What the autopilot reports beside its command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlosDiagnostics {
    /// Index (0-based) of the waypoint the active segment starts at.
    pub active_waypoint: usize,
    /// The active segment.
    pub segment: Segment,
    /// Along-track, cross-track (> 0 to starboard), vertical-track (> 0 below) errors (m).
    pub along_track: f64,
    pub cross_track: f64,
    pub vertical: f64,
    /// Whether the vehicle is inside the sphere of acceptance of the segment's end (the segment
    /// moves on in the next [`AlosState::advance`]).
    pub switching: bool,
    /// The raw ALOS commands ψ_los, θ_los (rad).
    pub psi_los: f64,
    pub theta_los: f64,
    /// The observed references the autopilots follow: ψ_d, θ_d (rad), and their rate
    /// references r_d, q_d (the observer's ρ, see the module docs).
    pub psi_ref: f64,
    pub theta_ref: f64,
    pub yaw_rate_ref: f64,
    pub pitch_rate_ref: f64,
    /// Crab-angle estimates β̂_c (horizontal) and α̂_c (vertical) (rad).
    pub crab_horizontal: f64,
    pub crab_vertical: f64,
    /// The heading sliding variable σ (rad/s).
    pub sliding: f64,
    /// Speed reference (m/s).
    pub u_ref: f64,
    /// Thrust, stern plane, rudder at a range limit.
    pub saturated: [bool; 3],
}

/// What an output leaves for the advance.
#[derive(Debug, Clone, Copy)]
struct Pending {
    time: f64,
    cross_track: f64,
    vertical: f64,
    psi_los: f64,
    theta_los: f64,
    yaw_error: f64,
    pitch_error: f64,
    speed_error: f64,
    switching: bool,
    thrust_saturated: bool,
    command: Command,
}

/// The ALOS autopilot's waypoints and everything that evolves in time.
#[derive(Debug, Clone)]
pub struct AlosState {
    waypoints: Vec<[f64; 3]>,
    /// Index of the waypoint the active segment starts at.
    active: usize,
    /// β̂_c, α̂_c (rad).
    crab_horizontal: f64,
    crab_vertical: f64,
    /// LOS observers: (ψ_d, r_d) and (θ_d, q_d).
    psi_ref: f64,
    yaw_rate_ref: f64,
    theta_ref: f64,
    pitch_rate_ref: f64,
    /// ∫ssa(ψ − ψ_d), ∫ssa(θ − θ_d) (rad·s), ∫(u_d − u) (m).
    yaw_integral: f64,
    pitch_integral: f64,
    speed_integral: f64,
    started: bool,
    last_command: Option<(f64, Command)>,
    pending: Option<Pending>,
}

impl AlosState {
    /// Length of [`AlosState::dynamic_state`].
    pub const DYNAMIC_STATE_LEN: usize = 16;

    /// The autopilot at rest on the first segment. Refuses fewer than two waypoints, a
    /// non-finite one, and consecutive waypoints closer than the acceptance radius (the sphere
    /// would swallow a segment).
    pub fn new(waypoints: &[[f64; 3]], params: &AlosParams) -> Result<Self, AlosError> {
        params.validate()?;
        if waypoints.len() < 2 {
            return Err(AlosError::Waypoints(format!(
                "{} given, at least two needed",
                waypoints.len()
            )));
        }
        for (i, p) in waypoints.iter().enumerate() {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(AlosError::Waypoints(format!(
                    "waypoint {i} is not finite: {p:?}"
                )));
            }
        }
        for (i, w) in waypoints.windows(2).enumerate() {
            let d = distance(w[0], w[1]);
            if d.is_nan() || d <= params.acceptance_radius {
                return Err(AlosError::Waypoints(format!(
                    "waypoints {i} and {} are {d} m apart, not more than the acceptance \
                     radius {} m",
                    i + 1,
                    params.acceptance_radius
                )));
            }
            let horizontal = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            if i + 2 == waypoints.len() && horizontal == 0.0 {
                return Err(AlosError::Waypoints(
                    "the last segment is vertical: no bearing to continue on".into(),
                ));
            }
        }
        Ok(Self::at_start(waypoints.to_vec()))
    }

    /// The state before the first output, on the first segment of `waypoints` (checked).
    fn at_start(waypoints: Vec<[f64; 3]>) -> Self {
        Self {
            waypoints,
            active: 0,
            crab_horizontal: 0.0,
            crab_vertical: 0.0,
            psi_ref: 0.0,
            yaw_rate_ref: 0.0,
            theta_ref: 0.0,
            pitch_rate_ref: 0.0,
            yaw_integral: 0.0,
            pitch_integral: 0.0,
            speed_integral: 0.0,
            started: false,
            last_command: None,
            pending: None,
        }
    }

    pub fn waypoints(&self) -> &[[f64; 3]] {
        &self.waypoints
    }

    /// Index of the waypoint the active segment starts at.
    pub fn active_waypoint(&self) -> usize {
        self.active
    }

    /// The crab-angle estimates `(β̂_c, α̂_c)` (rad).
    pub fn crab_estimates(&self) -> (f64, f64) {
        (self.crab_horizontal, self.crab_vertical)
    }

    /// The segment starting at waypoint `k` (after the last waypoint: level, on the last
    /// segment's bearing).
    pub fn segment(&self, k: usize) -> Segment {
        let n = self.waypoints.len();
        if k + 1 < n {
            let (a, b) = (self.waypoints[k], self.waypoints[k + 1]);
            let (dx, dy, dz) = (b[0] - a[0], b[1] - a[1], b[2] - a[2]);
            Segment {
                origin: a,
                azimuth: trig::atan2(dy, dx),
                elevation: trig::atan2(-dz, dx.hypot(dy)),
                end: Some(b),
            }
        } else {
            let (a, b) = (self.waypoints[n - 2], self.waypoints[n - 1]);
            Segment {
                origin: b,
                azimuth: trig::atan2(b[1] - a[1], b[0] - a[0]),
                elevation: 0.0,
                end: None,
            }
        }
    }

    /// Back to the state before the first output, on the first segment.
    pub fn reset(&mut self) {
        let waypoints = std::mem::take(&mut self.waypoints);
        *self = Self::at_start(waypoints);
    }

    /// The command at time `t` (s) for the measured state `x` (`[x y z φ θ ψ u v w p q r]`,
    /// over ground), limited by this autopilot's own fin and thrust limits. Does not advance
    /// the internal states; calling it again recomputes. The first output starts the observers
    /// at the measured heading and pitch with zero rates.
    pub fn output(
        &mut self,
        t: f64,
        x: &State,
        params: &AlosParams,
    ) -> Result<(Command, AlosDiagnostics), AlosError> {
        let (raw, mut diagnostics) = self.raw_output(t, x, params)?;
        let (command, saturated) = self.limit(t, raw, params);
        self.applied(command, saturated);
        diagnostics.saturated = saturated;
        Ok((command, diagnostics))
    }

    /// [`AlosState::output`] before any limit: `[thrust (N), stern plane (rad), rudder (rad)]`
    /// (diagnostics with `saturated` all false). A caller that limits the command itself (the
    /// controller, law 5) reports what it applied through [`AlosState::applied`] before
    /// [`AlosState::advance`].
    pub fn raw_output(
        &mut self,
        t: f64,
        x: &State,
        params: &AlosParams,
    ) -> Result<([f64; 3], AlosDiagnostics), AlosError> {
        params.validate()?;
        if !t.is_finite() {
            return Err(AlosError::BadParameter {
                name: "time",
                value: t,
                requirement: "must be finite",
            });
        }
        let eta: [f64; 6] = std::array::from_fn(|i| x[i]);
        let nu: [f64; 6] = std::array::from_fn(|i| x[6 + i]);
        check_pose_velocity(&eta, &nu)?;
        if !self.started {
            self.psi_ref = x[index::PSI];
            self.theta_ref = x[index::THETA];
            self.yaw_rate_ref = 0.0;
            self.pitch_rate_ref = 0.0;
            self.started = true;
        }
        let p = params;
        let position = [x[index::X], x[index::Y], x[index::Z]];
        let segment = self.segment(self.active);
        let [along_track, cross_track, vertical] = segment.errors(position);
        let switching = segment
            .end
            .is_some_and(|end| distance(position, end) < p.acceptance_radius);
        let psi_los = segment.azimuth
            - self.crab_horizontal
            - trig::atan(cross_track / p.lookahead_horizontal);
        let theta_los =
            segment.elevation + self.crab_vertical + trig::atan(vertical / p.lookahead_vertical);

        // Heading: integral sliding mode on T ṙ + r = K δ (handbook sign: δ > 0 to starboard).
        let r = x[index::R];
        let yaw_error = wrap_to_pi(x[index::PSI] - self.psi_ref);
        let yaw_rate_error = r - self.yaw_rate_ref;
        let lambda = p.heading_lambda;
        let r_r_dot = -2.0 * lambda * yaw_rate_error - lambda * lambda * yaw_error;
        let r_r =
            self.yaw_rate_ref - 2.0 * lambda * yaw_error - lambda * lambda * self.yaw_integral;
        let sliding = r - r_r;
        let switching_term = (sliding / p.boundary_layer).clamp(-1.0, 1.0);
        let rudder_handbook = (p.nomoto_time * r_r_dot + r_r
            - p.heading_kd * sliding
            - p.heading_k_sigma * switching_term)
            / p.nomoto_gain;

        // Pitch: PID with heave-velocity feedback (handbook sign: δ_s > 0 nose up).
        let pitch_error = wrap_to_pi(x[index::THETA] - self.theta_ref);
        let stern_handbook = -p.pitch_kp * pitch_error
            - p.pitch_kd * x[index::Q]
            - p.pitch_ki * self.pitch_integral
            - p.heave_gain * x[index::W];

        // Speed PI on the surge over ground.
        let speed_error = p.cruise_speed - x[index::U];
        let thrust_raw = p.speed_kp * speed_error + p.speed_ki * self.speed_integral;

        // This plant's fins have the opposite signs (module docs).
        let raw = [thrust_raw, -stern_handbook, -rudder_handbook];
        let diagnostics = AlosDiagnostics {
            active_waypoint: self.active,
            segment,
            along_track,
            cross_track,
            vertical,
            switching,
            psi_los,
            theta_los,
            psi_ref: self.psi_ref,
            theta_ref: self.theta_ref,
            yaw_rate_ref: self.yaw_rate_ref,
            pitch_rate_ref: self.pitch_rate_ref,
            crab_horizontal: self.crab_horizontal,
            crab_vertical: self.crab_vertical,
            sliding,
            u_ref: p.cruise_speed,
            saturated: [false; 3],
        };
        let finite = raw.iter().all(|v| v.is_finite())
            && [psi_los, theta_los, sliding].iter().all(|v| v.is_finite());
        if !finite {
            // Finite inputs and parameters keep every term finite; this guards the boundary.
            return Err(AlosError::Physics(PhysicsError::Overflow {
                what: "ALOS command",
            }));
        }
        self.pending = Some(Pending {
            time: t,
            cross_track,
            vertical,
            psi_los,
            theta_los,
            yaw_error,
            pitch_error,
            speed_error,
            switching,
            // Set by `applied`.
            thrust_saturated: false,
            command: Command::default(),
        });
        Ok((raw, diagnostics))
    }

    /// Told the command applied for the last output and which actuators were at a range
    /// limit: the fin rate limit's last command and the speed integral's anti-windup.
    pub fn applied(&mut self, command: Command, saturated: [bool; 3]) {
        if let Some(pending) = self.pending.as_mut() {
            pending.command = command;
            pending.thrust_saturated = saturated[0];
        }
    }

    /// Clips to the fin and thrust ranges and the fin rate limit (relative to the last applied
    /// command and the time since it).
    fn limit(&self, t: f64, raw: [f64; 3], p: &AlosParams) -> (Command, [bool; 3]) {
        let thrust = raw[0].clamp(0.0, p.max_thrust);
        let mut saturated = [thrust != raw[0], false, false];
        let mut fins = [raw[1], raw[2]];
        for (k, fin) in fins.iter_mut().enumerate() {
            let mut v = fin.clamp(-p.max_fin, p.max_fin);
            saturated[k + 1] = v != *fin;
            if let Some((last_time, last)) = self.last_command {
                let max_change = p.max_fin_rate * (t - last_time).max(0.0);
                let prev = if k == 0 {
                    last.stern_plane
                } else {
                    last.rudder
                };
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
            saturated,
        )
    }

    /// Advances by `h` (s) with the inputs of the last [`AlosState::output`] held: crab-angle
    /// estimates (explicit Euler with projection, then clamped into `M + ε`), LOS observers,
    /// the autopilot integrals (the speed integral frozen while the thrust saturates), and the
    /// waypoint switch when the last output was inside the sphere of acceptance.
    pub fn advance(&mut self, h: f64, params: &AlosParams) -> Result<(), AlosError> {
        params.validate()?;
        if !(h.is_finite() && h > 0.0) {
            return Err(AlosError::BadParameter {
                name: "step",
                value: h,
                requirement: "must be positive and finite",
            });
        }
        let Some(pending) = self.pending.take() else {
            return Ok(()); // nothing computed yet: nothing to advance
        };
        let p = params;
        let limit = p.estimate_limit();
        let rate_h = p.adaptation_horizontal * p.lookahead_horizontal
            / p.lookahead_horizontal.hypot(pending.cross_track)
            * projection(self.crab_horizontal, pending.cross_track, p);
        let rate_v = p.adaptation_vertical * p.lookahead_vertical
            / p.lookahead_vertical.hypot(pending.vertical)
            * projection(self.crab_vertical, pending.vertical, p);
        self.crab_horizontal = (self.crab_horizontal + h * rate_h).clamp(-limit, limit);
        self.crab_vertical = (self.crab_vertical + h * rate_v).clamp(-limit, limit);

        let decay = (-h / p.differentiator_time).exp();
        (self.psi_ref, self.yaw_rate_ref) = observe(
            self.psi_ref,
            self.yaw_rate_ref,
            pending.psi_los,
            h,
            p.observer_gain,
            decay,
        );
        self.yaw_rate_ref = self.yaw_rate_ref.clamp(-p.max_yaw_rate, p.max_yaw_rate);
        (self.theta_ref, self.pitch_rate_ref) = observe(
            self.theta_ref,
            self.pitch_rate_ref,
            pending.theta_los,
            h,
            p.observer_gain,
            decay,
        );

        self.yaw_integral += h * pending.yaw_error;
        self.pitch_integral += h * pending.pitch_error;
        if !pending.thrust_saturated {
            self.speed_integral += h * pending.speed_error;
        }
        if pending.switching {
            self.active += 1;
        }
        self.last_command = Some((pending.time, pending.command));
        Ok(())
    }

    /// Everything that evolves in time, as numbers: `[active waypoint, β̂_c, α̂_c, ψ_d, r_d, θ_d,
    /// q_d, ∫yaw error, ∫pitch error, ∫speed error, started, has last command, its time,
    /// thrust, stern plane, rudder]`. With the waypoints and parameters this is the whole
    /// autopilot (a pending output is recomputed from the inputs).
    pub fn dynamic_state(&self) -> [f64; Self::DYNAMIC_STATE_LEN] {
        let (t, c) = self.last_command.unwrap_or((0.0, Command::default()));
        [
            self.active as f64,
            self.crab_horizontal,
            self.crab_vertical,
            self.psi_ref,
            self.yaw_rate_ref,
            self.theta_ref,
            self.pitch_rate_ref,
            self.yaw_integral,
            self.pitch_integral,
            self.speed_integral,
            f64::from(u8::from(self.started)),
            f64::from(u8::from(self.last_command.is_some())),
            t,
            c.thrust,
            c.stern_plane,
            c.rudder,
        ]
    }

    /// Restores [`AlosState::dynamic_state`] (the pending output is dropped). Refused: a wrong
    /// length, a non-finite number, an active waypoint that is not an index of the list, a flag
    /// other than 0 or 1, estimates outside `M + ε` of `params`.
    pub fn set_dynamic_state(&mut self, v: &[f64], params: &AlosParams) -> Result<(), AlosError> {
        params.validate()?;
        if v.len() != Self::DYNAMIC_STATE_LEN {
            return Err(AlosError::State(format!(
                "{} numbers, expected {}",
                v.len(),
                Self::DYNAMIC_STATE_LEN
            )));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(AlosError::State(format!("entry {i} is not finite")));
        }
        let active = v[0];
        if !(active >= 0.0 && active.fract() == 0.0 && active < self.waypoints.len() as f64) {
            return Err(AlosError::State(format!(
                "active waypoint {active} is not an index of the {} waypoints",
                self.waypoints.len()
            )));
        }
        let limit = params.estimate_limit();
        if v[1].abs() > limit || v[2].abs() > limit {
            return Err(AlosError::State(format!(
                "crab-angle estimates {} and {} rad: outside the bound {limit} rad",
                v[1], v[2]
            )));
        }
        if v[4].abs() > params.max_yaw_rate {
            return Err(AlosError::State(format!(
                "yaw rate reference {} rad/s above its limit {} rad/s",
                v[4], params.max_yaw_rate
            )));
        }
        let flag = |x: f64, what: &str| {
            if x == 0.0 || x == 1.0 {
                Ok(x == 1.0)
            } else {
                Err(AlosError::State(format!("{what} flag is {x}, not 0 or 1")))
            }
        };
        let started = flag(v[10], "started")?;
        let has_last = flag(v[11], "last-command")?;
        self.active = active as usize;
        self.crab_horizontal = v[1];
        self.crab_vertical = v[2];
        self.psi_ref = v[3];
        self.yaw_rate_ref = v[4];
        self.theta_ref = v[5];
        self.pitch_rate_ref = v[6];
        self.yaw_integral = v[7];
        self.pitch_integral = v[8];
        self.speed_integral = v[9];
        self.started = started;
        self.last_command = has_last.then_some((
            v[12],
            Command {
                thrust: v[13],
                stern_plane: v[14],
                rudder: v[15],
            },
        ));
        self.pending = None;
        Ok(())
    }
}

/// The paper's parameter projection of an update direction `tau` at the estimate `estimate`.
pub fn projection(estimate: f64, tau: f64, params: &AlosParams) -> f64 {
    let m = params.crab_bound;
    let m_eps = params.estimate_limit();
    if estimate.abs() > m && estimate * tau > 0.0 {
        let c = ((estimate * estimate - m * m) / (m_eps * m_eps - m * m)).min(1.0);
        (1.0 - c) * tau
    } else {
        tau
    }
}

/// One step of the LOS observer (module docs): the new `(χ_d, ρ)`.
fn observe(angle: f64, rate: f64, los: f64, h: f64, gain: f64, decay: f64) -> (f64, f64) {
    let xi = angle - rate;
    let angle_next = angle + h * (rate + gain * wrap_to_pi(los - angle));
    let xi_next = decay * xi + (1.0 - decay) * angle_next;
    (angle_next, angle_next - xi_next)
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// The crab angles of a velocity over ground `ν = [u v w]` (body frame) at roll `φ` and pitch
/// `θ` (paper's definitions): `α_c = atan((v sin φ + w cos φ)/u)` and
/// `β_c = atan((v cos φ − w sin φ)/(U_v cos(θ − α_c)))`, `U_v = u √(1 + tan² α_c)`. Returns
/// `(β_c, α_c)` (rad); `None` for `u ≤ 0`.
pub fn crab_angles(velocity_body: [f64; 3], phi: f64, theta: f64) -> Option<(f64, f64)> {
    let [u, v, w] = velocity_body;
    if u.is_nan() || u <= 0.0 {
        return None;
    }
    let (sf, cf) = trig::sin_cos(phi);
    let alpha = trig::atan((v * sf + w * cf) / u);
    let tan_alpha = trig::tan(alpha);
    let u_v = u * (1.0 + tan_alpha * tan_alpha).sqrt();
    let beta = trig::atan((v * cf - w * sf) / (u_v * trig::cos(theta - alpha)));
    Some((beta, alpha))
}
