//! The controller unit's table of variables, one row per line, each with its value reference
//! written out.
//!
//! Value references never move (masters, `.ssv` files and user scripts hold them), so the table
//! is append-only: a new row goes at the end of its list with a reference no row has (230–299
//! after the estimates and the Gram output, and everything after 334),
//! and the test `value_references_never_move` holds today's map. Start values are the `control` crate's defaults
//! (`ControllerParams::DEFAULT`, the default mission's speed profile): a row names where its value
//! lives in [`Settings`] and its start is read from there, so a default is written once.
//! The families generated from other tables (the measured state, the vehicle model, the
//! estimates) are numbered from their block's first reference in `lib.rs`.

use control::trajectory::{DEFAULT_ACCEL_TIME, DEFAULT_CRUISE_SPEED, DEFAULT_WAYPOINTS};
use control::{ControllerParams, Law};
use fmi_glue::Variable;

use crate::{Field, Row, Settings, Slot};

/// What the table's start values are read from: the [`Settings`] of a new instance, without its
/// vehicle model and waypoints (rows of their own), as a constant.
pub(crate) struct Defaults {
    pub params: ControllerParams,
    pub cruise_speed: f64,
    pub accel_time: f64,
}

pub(crate) const DEFAULTS: Defaults = Defaults {
    params: ControllerParams::DEFAULT,
    cruise_speed: DEFAULT_CRUISE_SPEED,
    accel_time: DEFAULT_ACCEL_TIME,
};

/// The axes of the per-axis gains in `ControllerParams` (along-track, pitch, yaw).
const ALONG: usize = 0;
const PITCH: usize = 1;
const YAW: usize = 2;
/// The components of an earth-fixed position (NED).
const NORTH: usize = 0;
const EAST: usize = 1;
const DOWN: usize = 2;

/// A [`Field`] for a place in [`Settings`]: `field!(params.k_p[ALONG])`.
macro_rules! field {
    ($($place:tt)+) => {
        Field {
            get: |s: &Settings| s.$($place)+,
            set: |s: &mut Settings, v: f64| s.$($place)+ = v,
        }
    };
}

/// A Real parameter row: value reference, name, unit, description and where it lives in
/// [`Settings`] (its start value is [`DEFAULTS`] at the same place).
macro_rules! real {
    ($vr:literal, $name:literal, $unit:literal, $description:literal, $($place:tt)+) => {
        Row {
            variable: Variable::real_parameter($name, $vr, DEFAULTS.$($place)+)
                .unit($unit)
                .description($description),
            slot: Slot::Real(field!($($place)+)),
        }
    };
}

/// An output row: value reference, name, unit, description and how its value comes from a
/// computed output (`|command, diagnostics| …`).
macro_rules! output {
    ($vr:literal, $name:literal, $unit:literal, $description:literal, $value:expr) => {
        OutputRow {
            vr: $vr,
            name: $name,
            unit: $unit,
            description: $description,
            value: $value,
        }
    };
}

/// An output row of [`OUTPUTS`].
pub(crate) struct OutputRow {
    pub vr: u32,
    pub name: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
    pub value: fn(&control::Command, &control::Diagnostics) -> f64,
}

/// The Real outputs: the command (the plant's inputs), then diagnostics.
#[rustfmt::skip]
pub(crate) const OUTPUTS: &[OutputRow] = &[
    output!(21, "thrust", "N", "propeller thrust command", |c, _| c.thrust),
    output!(22, "stern_plane", "rad", "stern-plane command (positive pitches the nose down)", |c, _| c.stern_plane),
    output!(23, "rudder", "rad", "rudder command (positive turns to port)", |c, _| c.rudder),
    output!(24, "x_ref", "m", "reference position, north", |_, d| d.position_ref[NORTH]),
    output!(25, "y_ref", "m", "reference position, east", |_, d| d.position_ref[EAST]),
    output!(26, "z_ref", "m", "reference position, down", |_, d| d.position_ref[DOWN]),
    output!(27, "theta_ref", "rad", "pitch reference after LOS guidance", |_, d| d.theta_ref),
    output!(28, "psi_ref", "rad", "heading reference after LOS guidance (unwrapped)", |_, d| d.psi_ref),
    output!(29, "u_ref", "m/s", "reference speed along the path", |_, d| d.u_ref),
    output!(30, "along_track_error", "m", "along-track error t'(p_ref - p): positive when behind", |_, d| d.errors.along_track),
    output!(31, "cross_track_error", "m", "cross-track error: positive when to starboard of the path", |_, d| d.errors.cross_track),
    output!(32, "vertical_error", "m", "vertical error: positive when below the path", |_, d| d.errors.vertical),
    output!(300, "alos_crab_horizontal", "rad", "law 5: horizontal crab-angle estimate beta_c (other laws: 0)", |_, d| d.waypoint_guidance.map_or(0.0, |g| g.crab_horizontal)),
    output!(301, "alos_crab_vertical", "rad", "law 5: vertical crab-angle estimate alpha_c (other laws: 0)", |_, d| d.waypoint_guidance.map_or(0.0, |g| g.crab_vertical)),
    output!(302, "alos_active_waypoint", "1", "law 5: index (from 0) of the waypoint the active segment starts at (other laws: 0)", |_, d| d.waypoint_guidance.map_or(0.0, |g| g.active_waypoint as f64)),
];

/// The Boolean outputs: which actuator command is at its range limit
/// (`Diagnostics::saturated`, thrust, stern plane, rudder; the fin rate limit is not flagged).
#[rustfmt::skip]
pub(crate) const SATURATED: [(u32, &str, &str); 3] = [
    (33, "saturated_thrust", "thrust command at its range limit (min_thrust or max_thrust)"),
    (34, "saturated_stern_plane", "stern-plane command at its range limit (±max_fin)"),
    (35, "saturated_rudder", "rudder command at its range limit (±max_fin)"),
];

/// Everything a master sets before initialization (but the vehicle model): one row each. A new
/// parameter is one more line at the end (with the next free value reference) and its field in
/// `control`'s parameters with its default.
#[rustfmt::skip]
pub(crate) const SETTINGS: &[Row] = &[
    Row {
        variable: Variable::integer_parameter("law", 40, DEFAULTS.params.law.number())
            .range(Law::NUMBER_RANGE.0, Law::NUMBER_RANGE.1)
            .description(Law::CATALOGUE),
        slot: Slot::Law,
    },
    real!(41, "k_p_along", "1/s2", "error stiffness K_P, along-track", params.k_p[ALONG]),
    real!(42, "k_p_pitch", "1/s2", "error stiffness K_P, pitch", params.k_p[PITCH]),
    real!(43, "k_p_yaw", "1/s2", "error stiffness K_P, yaw", params.k_p[YAW]),
    real!(44, "k_d_along", "1/s", "error damping K_D, along-track", params.k_d[ALONG]),
    real!(45, "k_d_pitch", "1/s", "error damping K_D, pitch", params.k_d[PITCH]),
    real!(46, "k_d_yaw", "1/s", "error damping K_D, yaw", params.k_d[YAW]),
    real!(47, "lambda_along", "1/s", "gamma-filter pole lambda, along-track", params.lambda[ALONG]),
    real!(48, "lambda_pitch", "1/s", "gamma-filter pole lambda, pitch", params.lambda[PITCH]),
    real!(49, "lambda_yaw", "1/s", "gamma-filter pole lambda, yaw", params.lambda[YAW]),
    real!(50, "ilos_gain", "1", "integral-LOS gain kappa (laws 3 and 4)", params.ilos_gain),
    // One lookahead for both planes: written to both, read from the horizontal one.
    Row {
        variable: Variable::real_parameter("lookahead", 51, DEFAULTS.params.los.lookahead_horizontal)
            .unit("m")
            .description("LOS lookahead distance (horizontal and vertical)"),
        slot: Slot::Real(Field {
            get: |s| s.params.los.lookahead_horizontal,
            set: |s, v| {
                s.params.los.lookahead_horizontal = v;
                s.params.los.lookahead_vertical = v;
            },
        }),
    },
    real!(52, "max_pitch", "rad", "limit of the pitch reference", params.los.max_pitch),
    real!(53, "model_error", "1", "relative error of the hydrodynamic coefficients of the controller's model (0.1 = 10 %)", params.model_error),
    real!(54, "cruise_speed", "m/s", "cruise speed of the reference", cruise_speed),
    real!(55, "accel_time", "s", "time of the smooth acceleration from rest to cruise", accel_time),
    real!(56, "max_fin", "rad", "fin deflection limit (both fins)", params.limits.max_fin),
    real!(57, "max_fin_rate", "rad/s", "fin rate limit", params.limits.max_fin_rate),
    real!(58, "min_thrust", "N", "thrust lower limit", params.limits.min_thrust),
    real!(59, "max_thrust", "N", "thrust upper limit", params.limits.max_thrust),
    real!(60, "speed_floor", "m/s", "surge speed floor used in B_a (fins have no authority at rest)", params.speed_floor),
    Row {
        variable: Variable::string_parameter("waypoints", 61, DEFAULT_WAYPOINTS)
            .description("waypoints in NED (m) as \"x,y,z;x,y,z;...\"; the vehicle starts at the first"),
        slot: Slot::Waypoints,
    },
    Row {
        variable: Variable::integer_parameter("model_error_pattern", 62, DEFAULTS.params.model_error_pattern.to_integer())
            .range(0, i32::MAX)
            .description(
                "how model_error spreads over the hydrodynamic coefficients: 0 = all by 1 + eps, \
                 n >= 1 = each by 1 +- eps with signs from seed n",
            ),
        slot: Slot::ModelErrorPattern,
    },
    real!(70, "adapt_lambda_along", "1/s", "law 4: sliding-surface pole Lambda, along-track", params.adaptive.lambda[ALONG]),
    real!(71, "adapt_lambda_pitch", "1/s", "law 4: sliding-surface pole Lambda, pitch", params.adaptive.lambda[PITCH]),
    real!(72, "adapt_lambda_yaw", "1/s", "law 4: sliding-surface pole Lambda, yaw", params.adaptive.lambda[YAW]),
    real!(73, "adapt_k_along", "1/s", "law 4: sliding-variable gain k (K = m_ii k), along-track", params.adaptive.k_s[ALONG]),
    real!(74, "adapt_k_pitch", "1/s", "law 4: sliding-variable gain k (K = m_ii k), pitch", params.adaptive.k_s[PITCH]),
    real!(75, "adapt_k_yaw", "1/s", "law 4: sliding-variable gain k (K = m_ii k), yaw", params.adaptive.k_s[YAW]),
    real!(76, "adapt_gamma", "1/J", "law 4: adaptation rate gamma of the tracking-error term (Gamma = gamma diag(theta_0^2)); 0 = none", params.adaptive.gamma),
    real!(77, "adapt_sigma", "1/s", "law 4: sigma-modification (leakage of the estimates to the prior)", params.adaptive.sigma),
    real!(78, "adapt_dead_zone", "1", "law 4: dead zone on the normalised sliding variable", params.adaptive.dead_zone),
    real!(79, "adapt_bound", "1", "law 4: each estimate stays within this factor of its prior (same sign)", params.adaptive.bound),
    real!(80, "adapt_composite_gamma", "1/s", "law 4: rate of the composite (filtered prediction-error) adaptation of the estimates and the input gains; 0 = off (the input gains stay at 1)", params.adaptive.hold.composite_gamma),
    real!(81, "adapt_filter_pole", "rad/s", "law 4: pole of the first-order filter of the composite prediction error", params.adaptive.hold.filter_pole),
    real!(82, "adapt_memory", "s", "law 4: forgetting time of the composite Gram matrix", params.adaptive.hold.memory),
    real!(83, "adapt_excitation_floor", "1", "law 4: preconditioner floor relative to the Gram diagonal's mean (weakly excited coefficients adapt slower)", params.adaptive.hold.excitation_floor),
    real!(84, "adapt_gain_bound", "1", "law 4: each input gain (thrust, stern plane, rudder) stays in [1/b, b] (positive, away from zero)", params.adaptive.hold.gain_bound),
    real!(85, "adapt_current_gain", "1/s", "law 4: rate of the horizontal current observer; 0 = no current estimate", params.adaptive.hold.current_gain),
    real!(86, "adapt_max_current", "m/s", "law 4: largest current the observer may estimate, per NED component", params.adaptive.hold.max_current),
    real!(87, "adapt_fin_lag", "s", "law 4: known first-order time constant of the fin servos used by the prediction; 0 = none", params.adaptive.hold.fin_lag),
    real!(88, "adapt_thrust_lag", "s", "law 4: known first-order time constant of the thruster used by the prediction; 0 = none", params.adaptive.hold.thrust_lag),
    real!(89, "governor_start", "m", "law 4's speed governor: along-track error above which the reference clock slows while thrust saturates", params.adaptive.hold.governor_start),
    real!(90, "governor_width", "m", "law 4's speed governor: the clock stops at governor_start + governor_width; 0 = governor off", params.adaptive.hold.governor_width),
    real!(91, "adapt_detector_gain", "1/s", "law 4: rate of the current detector that freezes the composite adaptation in a current; 0 = no detector", params.adaptive.hold.detector_gain),
    real!(92, "adapt_composite_max_current", "m/s", "law 4: the composite adaptation freezes while the detected horizontal current (or the detector's unexplained sway) exceeds this, and resumes below half of it", params.adaptive.hold.composite_max_current),
    real!(93, "adapt_frozen_gamma", "1/J", "law 4: adaptation rate gamma of the tracking-error term while the composite adaptation is frozen", params.adaptive.hold.frozen_gamma),
    real!(94, "adapt_buoyancy_bound", "N", "law 4: largest net buoyancy error the composite adaptation may estimate; 0 = not estimated", params.adaptive.hold.buoyancy_bound),
    real!(310, "alos_lookahead_horizontal", "m", "law 5: horizontal lookahead distance Delta_h", params.alos.lookahead_horizontal),
    real!(311, "alos_lookahead_vertical", "m", "law 5: vertical lookahead distance Delta_v", params.alos.lookahead_vertical),
    real!(312, "alos_adaptation_horizontal", "1/(m.s)", "law 5: adaptation gain gamma_h of the horizontal crab-angle estimate", params.alos.adaptation_horizontal),
    real!(313, "alos_adaptation_vertical", "1/(m.s)", "law 5: adaptation gain gamma_v of the vertical crab-angle estimate", params.alos.adaptation_vertical),
    real!(314, "alos_crab_bound", "rad", "law 5: projection bound M of the crab-angle estimates", params.alos.crab_bound),
    real!(315, "alos_projection_margin", "rad", "law 5: projection margin epsilon: the estimates stay within M + epsilon", params.alos.projection_margin),
    real!(316, "alos_acceptance_radius", "m", "law 5: radius of the sphere of acceptance around the next waypoint", params.alos.acceptance_radius),
    real!(317, "alos_observer_gain", "1/s", "law 5: LOS observer gain K_f", params.alos.observer_gain),
    real!(318, "alos_differentiator_time", "s", "law 5: LOS observer differentiator time constant T_f", params.alos.differentiator_time),
    real!(319, "alos_max_yaw_rate", "rad/s", "law 5: limit of the yaw rate reference", params.alos.max_yaw_rate),
    real!(320, "alos_nomoto_gain", "1/s", "law 5: Nomoto gain K: steady turn rate per rudder angle (retuned to this plant)", params.alos.nomoto_gain),
    real!(321, "alos_nomoto_time", "s", "law 5: Nomoto time constant T", params.alos.nomoto_time),
    real!(322, "alos_heading_lambda", "1/s", "law 5: heading sliding-surface pole lambda", params.alos.heading_lambda),
    real!(323, "alos_heading_kd", "1/s", "law 5: heading linear gain K_d on the sliding variable (0 = sliding mode)", params.alos.heading_kd),
    real!(324, "alos_heading_k_sigma", "rad/s2", "law 5: heading sliding-mode gain K_sigma", params.alos.heading_k_sigma),
    real!(325, "alos_boundary_layer", "rad/s", "law 5: heading boundary-layer thickness phi_b", params.alos.boundary_layer),
    real!(326, "alos_pitch_kp", "1", "law 5: pitch proportional gain (rad of fin per rad)", params.alos.pitch_kp),
    real!(327, "alos_pitch_kd", "s", "law 5: pitch-rate gain", params.alos.pitch_kd),
    real!(328, "alos_pitch_ki", "1/s", "law 5: pitch integral gain", params.alos.pitch_ki),
    real!(329, "alos_heave_gain", "s/m", "law 5: heave-velocity gain K_w (rad of fin per m/s)", params.alos.heave_gain),
    real!(330, "alos_cruise_speed", "m/s", "law 5: surge speed reference (the law holds it, not the trajectory's profile)", params.alos.cruise_speed),
    real!(331, "alos_speed_kp", "N.s/m", "law 5: speed PI proportional gain", params.alos.speed_kp),
    real!(332, "alos_speed_ki", "N/m", "law 5: speed PI integral gain", params.alos.speed_ki),
    real!(95, "adapt_current_feedforward", "1", "law 4: weight in [0, 1] of the current feed-forward: while the detector freezes the composite adaptation, its current enters the regressor's relative velocity and the crab angle is steered; 0 = off", params.adaptive.hold.current_feedforward),
    real!(96, "adapt_current_speed", "m/s", "law 4: the current feed-forward ramps in with the reference speed, from 0 at half of this to full weight at it; 0 = no ramp", params.adaptive.hold.current_speed),
    real!(97, "adapt_max_crab", "rad", "law 4: largest crab angle the current feed-forward steers", params.adaptive.hold.max_crab),
    real!(98, "adapt_composite_max_noise", "m/s", "law 4: the composite adaptation freezes while the velocity noise estimated from second differences of the measured body velocity exceeds this (and until the estimate has 10 samples), and resumes below half of it; 0 = no noise detector", params.adaptive.hold.composite_max_noise),
    real!(99, "adapt_noise_memory", "s", "law 4: memory of the measurement-noise estimate (exponentially weighted mean, the running mean before)", params.adaptive.hold.noise_memory),
    real!(333, "adapt_limited_allocation", "1", "law 4: 1 = when a fin command exceeds max_fin, the thrust is solved from the along-track row with the fins clipped (not cancelling the along-track force of a deflection the fins will not make); 0 = plain B_a^-1 tau_a", params.adaptive.limited_allocation),
    real!(334, "adapt_freeze_saturated_fins", "1", "law 4: 1 = the tracking-error adaptation of the pitch (yaw) axis stops while the stern plane (rudder) is at its range limit; 0 = only a saturated thrust stops its axis (and, while the composite adaptation is frozen in a current, a clipped fin too)", params.adaptive.freeze_saturated_fins),
    real!(335, "adapt_composite_every", "1", "law 4: the composite fit's schedule, a whole number N in [1, 1000]: its filters run at every step, its Gram matrix and gradient step at every N-th, with step length N times the step (10: every 0.2 s at the default 0.02 s step; 1 = every step)", params.adaptive.hold.composite_every),
    real!(345, "adapt_weak_current", "m/s", "law 4: below the current detector's threshold (composite adaptation not frozen by a current), the detector's current is fed forward too, with a weight rising from 0 at this speed of the estimate to 1 at adapt_weak_current_full; 0 = only while frozen", params.adaptive.hold.weak_current),
    real!(346, "adapt_weak_current_full", "m/s", "law 4: speed of the detector's estimate from which the feed-forward below the detector's threshold has full weight (must exceed adapt_weak_current when that is > 0)", params.adaptive.hold.weak_current_full),
    real!(347, "adapt_weak_yaw_rate", "rad/s", "law 4: the current fed forward below the detector's threshold is that of an observer of the detector's form that learns only while the measured yaw rate is below this (side-slip in turns is not a current); 0 = the detector's own estimate", params.adaptive.hold.weak_yaw_rate),
];
