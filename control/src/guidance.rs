//! Line-of-sight (LOS) guidance: desired heading and pitch, with their first and second time
//! derivatives, from the trajectory reference and the vehicle's position.
//!
//! # Frames, units, signs
//! NED earth frame (metres, `z` down), Euler ZYX angles in radians: ψ is the heading (0 north,
//! positive turning to starboard), θ the pitch, **positive nose up** (at forward speed a
//! negative θ makes `z` increase: the vehicle goes deeper). Path errors are those of
//! [`PathErrors`]: `cross_track` `e_y > 0` when the vehicle is to starboard of the path,
//! `vertical` `e_z > 0` when it is below (deeper than) the path.
//!
//! # Law
//! With lookaheads `Δ_h`, `Δ_v` \[m\] and the (optional) integral states `y_i`, `z_i` \[m\]:
//!
//! - `ψ_d = ψ_p − atan((e_y + κ y_i)/Δ_h)`: a vehicle to starboard (`e_y > 0`) is steered to
//!   port, back onto the path;
//! - `θ_d = θ_p + atan((e_z + κ z_i)/Δ_v)`: a vehicle below the path (`e_z > 0`) pitches up; one
//!   above it (too shallow, `e_z < 0`) pitches nose down and goes deeper. `θ_d` is limited to
//!   `±θ_max` (default 30°) because the vehicle's pitch must stay far from the ±90° singularity
//!   of the Euler kinematics.
//!
//! **Integral LOS** (ILOS, off by default, `κ = 0`): `ẏ_i = U Δ_h e_y / ((e_y + κ y_i)² + Δ_h²)`
//! (the same for `z_i` with `e_z`, `Δ_v`), where `U = |v|` is the vehicle's speed over ground.
//! The rate is largest near the path and fades far from it, so the integral does not wind up
//! during large transients; it makes a constant side-slip (current) compensable with zero
//! steady cross-track error. It is integrated with explicit Euler, limited to `|κ y_i| ≤ Δ`
//! (at most a 45° crab angle), and the vertical one is frozen while `θ_d` is saturated.
//!
//! # Derivatives: exact path feed-forward + filtered LOS correction
//! The attitude controller needs `ψ_d, ψ̇_d, ψ̈_d` (and the same for θ). We split
//! `ψ_d = ψ_p + c_ψ` with the correction `c_ψ = −atan((e_y + κ y_i)/Δ_h)`:
//!
//! - the path part `ψ_p, ψ̇_p, ψ̈_p` comes analytically from the trajectory ([`Reference`]),
//!   with no lag and no noise;
//! - the correction is passed through a critically damped second-order filter
//!   ([`SecondOrderFilter`], `c̈_f = ω_f²(c − c_f) − 2ω_f ċ_f`), whose state gives `c_f, ċ_f, c̈_f`.
//!
//! Why not differentiate `c_ψ` analytically? `ċ_ψ` needs `ė_y = n_hᵀ(v − v_d) + ṅ_hᵀ(p − p_d)`,
//! which the measured velocity provides, but `c̈_ψ` needs `ë_y`, i.e. the vehicle's
//! *acceleration*, which depends on the control being computed (an algebraic loop) and would
//! differentiate measurement noise twice. Why not filter the whole `ψ_d`? The filter would then
//! lag the path's own turn rate by about `2/ω_f`, a steady cross-track error in every turn. The
//! split keeps the nominal trajectory exact (on the path, `ψ_d = ψ_p` with its exact
//! derivatives) and gives smooth, mutually consistent derivatives of the correction. The filter
//! adds phase lag only near `ω_f`, so `ω_f` should be several times the LOS bandwidth `U/Δ`
//! (0.15 rad/s for 1.5 m/s and Δ = 10 m); the default `ω_f = 1 rad/s`.
//!
//! `ψ_d` is unwrapped like `ψ_p` (continuous, it may leave `(−π, π]`): compare it with the
//! vehicle's heading through [`wrap_to_pi`]`(ψ − ψ_d)`.

use std::fmt;

use model::trig;
use serde::Deserialize;

pub use crate::trajectory::wrap_to_pi;
use crate::trajectory::{PathErrors, Reference};

/// LOS guidance parameters. All finite; lookaheads and `filter_omega` positive, `integral_gain`
/// ≥ 0, `max_pitch` in `(0, 80°]`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LosParams {
    /// Horizontal lookahead distance `Δ_h` \[m\] (larger: gentler, slower convergence).
    pub lookahead_horizontal: f64,
    /// Vertical lookahead distance `Δ_v` \[m\].
    pub lookahead_vertical: f64,
    /// ILOS gain `κ` \[–\]; 0 turns the integral action off.
    pub integral_gain: f64,
    /// Limit on `|θ_d|` \[rad\].
    pub max_pitch: f64,
    /// Natural frequency `ω_f` of the critically damped correction filter \[rad/s\].
    pub filter_omega: f64,
}

impl LosParams {
    /// `Δ_h = Δ_v = 10 m`, ILOS off, `θ_max = 30°`, `ω_f = 1 rad/s` (a constant, so that
    /// tables can take their start values from it).
    pub const DEFAULT: Self = Self {
        lookahead_horizontal: 10.0,
        lookahead_vertical: 10.0,
        integral_gain: 0.0,
        max_pitch: 30f64.to_radians(),
        filter_omega: 1.0,
    };
}

impl Default for LosParams {
    /// [`LosParams::DEFAULT`].
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A rejected guidance parameter; the message names it.
#[derive(Debug, Clone, PartialEq)]
pub struct GuidanceError {
    /// Field of [`LosParams`].
    pub field: &'static str,
    /// The rejected value.
    pub value: f64,
    /// What it must be.
    pub requirement: &'static str,
}

impl fmt::Display for GuidanceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "guidance parameter `{}` = {} must be {}",
            self.field, self.value, self.requirement
        )
    }
}

impl std::error::Error for GuidanceError {}

impl LosParams {
    /// Checks every field (see the type docs).
    pub fn validate(&self) -> Result<(), GuidanceError> {
        let checks: [(&'static str, f64, bool, &'static str); 5] = [
            (
                "lookahead_horizontal",
                self.lookahead_horizontal,
                self.lookahead_horizontal > 0.0,
                "finite and positive [m]",
            ),
            (
                "lookahead_vertical",
                self.lookahead_vertical,
                self.lookahead_vertical > 0.0,
                "finite and positive [m]",
            ),
            (
                "integral_gain",
                self.integral_gain,
                self.integral_gain >= 0.0,
                "finite and non-negative",
            ),
            (
                "max_pitch",
                self.max_pitch,
                self.max_pitch > 0.0 && self.max_pitch <= 80f64.to_radians(),
                "in (0, 80°] [rad]",
            ),
            (
                "filter_omega",
                self.filter_omega,
                self.filter_omega > 0.0,
                "finite and positive [rad/s]",
            ),
        ];
        for (field, value, ok, requirement) in checks {
            if !(value.is_finite() && ok) {
                return Err(GuidanceError {
                    field,
                    value,
                    requirement,
                });
            }
        }
        Ok(())
    }
}

/// Output of [`SecondOrderFilter::update`]: the filtered value and its first two time
/// derivatives (units of the input, per second, per second²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterOutput {
    /// `x_f`.
    pub value: f64,
    /// `ẋ_f`.
    pub rate: f64,
    /// `ẍ_f = ω²(r − x_f) − 2ω ẋ_f`.
    pub accel: f64,
}

/// Critically damped second-order low-pass `ẍ = ω²(r − x) − 2ω ẋ` (unit DC gain, no overshoot
/// for a step).
///
/// Discretised exactly for an input held constant over each step (zero-order hold), so it is
/// stable and accurate for any step `dt`: with `e = x − r`, `B = ẋ + ω e`,
/// `x(dt) = r + (e + B dt) e^{−ω dt}`, `ẋ(dt) = (ẋ − ω B dt) e^{−ω dt}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SecondOrderFilter {
    omega: f64,
    x: f64,
    v: f64,
}

impl SecondOrderFilter {
    /// A filter of natural frequency `omega` \[rad/s\] at rest at 0.
    pub fn new(omega: f64) -> Self {
        Self {
            omega,
            x: 0.0,
            v: 0.0,
        }
    }

    /// Sets the state to `x` at rest (`ẋ = 0`).
    pub fn reset(&mut self, x: f64) {
        self.x = x;
        self.v = 0.0;
    }

    /// Natural frequency \[rad/s\].
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// Current `(x, ẋ)`.
    pub fn state(&self) -> (f64, f64) {
        (self.x, self.v)
    }

    /// Advances by `dt` \[s\] with the input `r` held over the step and returns the new output.
    /// A non-positive or non-finite `dt` does not advance; a non-finite `r` is ignored (the
    /// input is taken as the current output).
    pub fn update(&mut self, dt: f64, r: f64) -> FilterOutput {
        self.update_with_decay(dt, r, |w, dt| (-w * dt).exp())
    }

    /// [`update`](Self::update) with `e^{−ω dt}` from `decay(ω, dt)` (called only when the
    /// step needs it), so that a caller with several filters of one `ω` and a constant step
    /// computes it once.
    fn update_with_decay(
        &mut self,
        dt: f64,
        r: f64,
        decay: impl FnOnce(f64, f64) -> f64,
    ) -> FilterOutput {
        let w = self.omega;
        let r = if r.is_finite() { r } else { self.x };
        if dt.is_finite() && dt > 0.0 {
            if w * dt > 700.0 {
                self.x = r;
                self.v = 0.0;
            } else {
                let e = self.x - r;
                let b = self.v + w * e;
                let decay = decay(w, dt);
                self.x = r + (e + b * dt) * decay;
                self.v = (self.v - w * b * dt) * decay;
            }
        }
        FilterOutput {
            value: self.x,
            rate: self.v,
            accel: w * w * (r - self.x) - 2.0 * w * self.v,
        }
    }

    /// What [`update`](Self::update) returns for a step that does not advance (`dt = 0`).
    fn output(&self, r: f64) -> FilterOutput {
        let w = self.omega;
        let r = if r.is_finite() { r } else { self.x };
        FilterOutput {
            value: self.x,
            rate: self.v,
            accel: w * w * (r - self.x) - 2.0 * w * self.v,
        }
    }
}

/// Desired attitude for the autopilot: Euler ZYX angles \[rad\] and their time derivatives
/// \[rad/s, rad/s²\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeReference {
    /// Desired pitch `θ_d` \[rad\], positive nose up, `|θ_d| ≤ θ_max`.
    pub theta: f64,
    /// `θ̇_d` \[rad/s\] (0 while `θ_d` is clamped at `±θ_max`).
    pub theta_rate: f64,
    /// `θ̈_d` \[rad/s²\] (0 while clamped).
    pub theta_accel: f64,
    /// Desired heading `ψ_d` \[rad\], unwrapped (continuous; wrap `ψ − ψ_d` before use).
    pub psi: f64,
    /// `ψ̇_d` \[rad/s\].
    pub psi_rate: f64,
    /// `ψ̈_d` \[rad/s²\].
    pub psi_accel: f64,
    /// The path errors the command was computed from.
    pub errors: PathErrors,
}

/// What one guidance evaluation computed before any state moved ([`Guidance::prepare`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceInputs {
    /// Path errors (non-finite entries replaced by 0) \[m\].
    pub errors: PathErrors,
    /// Vehicle speed over ground \[m/s\] (0 if not finite).
    pub speed: f64,
    /// LOS corrections of heading and pitch \[rad\] and the unsaturated pitch target.
    pub c_psi: f64,
    pub c_theta: f64,
    pub theta_raw: f64,
}

/// LOS / ILOS guidance with its filter and integral states (see the module docs).
#[derive(Debug, Clone)]
pub struct Guidance {
    params: LosParams,
    psi_filter: SecondOrderFilter,
    theta_filter: SecondOrderFilter,
    integral: [f64; 2],
    initialised: bool,
    /// `(dt, e^{−ω dt})` of the last step: both filters share `ω` and masters keep `dt`
    /// constant, so the exponential is computed once per step length. A cache of a function
    /// of the parameters, not state: not compared, not saved.
    filter_decay: Option<(f64, f64)>,
    /// Parameter-only values (not compared, not saved): the ILOS bounds `Δ/κ` (horizontal,
    /// vertical; infinite without integral action) and `1/Δ` (horizontal, vertical).
    integral_bounds: [f64; 2],
    inverse_lookaheads: [f64; 2],
}

impl PartialEq for Guidance {
    fn eq(&self, other: &Self) -> bool {
        self.params == other.params
            && self.psi_filter == other.psi_filter
            && self.theta_filter == other.theta_filter
            && self.integral == other.integral
            && self.initialised == other.initialised
    }
}

impl Guidance {
    /// Guidance with validated parameters, filters and integrators at rest (the filters start
    /// on the first command at the first [`update`](Self::update)).
    pub fn new(params: LosParams) -> Result<Self, GuidanceError> {
        params.validate()?;
        Ok(Self {
            params,
            psi_filter: SecondOrderFilter::new(params.filter_omega),
            theta_filter: SecondOrderFilter::new(params.filter_omega),
            integral: [0.0; 2],
            initialised: false,
            filter_decay: None,
            integral_bounds: [
                params.lookahead_horizontal / params.integral_gain,
                params.lookahead_vertical / params.integral_gain,
            ],
            inverse_lookaheads: [
                1.0 / params.lookahead_horizontal,
                1.0 / params.lookahead_vertical,
            ],
        })
    }

    /// The dynamic state `[ψ filter x, v, θ filter x, v, ∫y, ∫z, initialised (0/1)]`, for
    /// saving and restoring a controller.
    pub fn dynamic_state(&self) -> [f64; 7] {
        [
            self.psi_filter.x,
            self.psi_filter.v,
            self.theta_filter.x,
            self.theta_filter.v,
            self.integral[0],
            self.integral[1],
            f64::from(u8::from(self.initialised)),
        ]
    }

    /// Restores [`Guidance::dynamic_state`].
    pub fn set_dynamic_state(&mut self, s: &[f64; 7]) {
        self.psi_filter.x = s[0];
        self.psi_filter.v = s[1];
        self.theta_filter.x = s[2];
        self.theta_filter.v = s[3];
        self.integral = [s[4], s[5]];
        self.initialised = s[6] != 0.0;
    }

    /// The parameters.
    pub fn params(&self) -> &LosParams {
        &self.params
    }

    /// Back to the initial state (integrals 0; filters restart on the next update).
    pub fn reset(&mut self) {
        self.integral = [0.0; 2];
        self.initialised = false;
    }

    /// The LOS corrections `(c_ψ, c_θ, θ_unsaturated)` for the errors and current integrals.
    fn corrections(&self, reference: &Reference, e: &PathErrors) -> (f64, f64, f64) {
        let p = &self.params;
        let k = p.integral_gain;
        // Products with 1/Δ (computed once) where the arc tangents would wait for a division.
        let [inv_h, inv_v] = self.inverse_lookaheads;
        let c_psi = -trig::atan((e.cross_track + k * self.integral[0]) * inv_h);
        let theta_raw =
            reference.theta_path + trig::atan((e.vertical + k * self.integral[1]) * inv_v);
        let theta_target = theta_raw.clamp(-p.max_pitch, p.max_pitch);
        (c_psi, theta_target - reference.theta_path, theta_raw)
    }

    /// One guidance step.
    ///
    /// - `dt` \[s\]: time since the previous call (ignored on the first call; a non-positive or
    ///   non-finite value does not advance the states);
    /// - `reference`: the trajectory reference at the current time
    ///   ([`Trajectory::reference`](crate::trajectory::Trajectory::reference));
    /// - `vehicle_position` \[m\], NED;
    /// - `vehicle_velocity_ned` \[m/s\], NED velocity over ground (only its magnitude is used,
    ///   for the ILOS rate).
    ///
    /// Non-finite positions are treated as being on the path and non-finite velocities as zero,
    /// so the output is always finite for a finite reference.
    pub fn update(
        &mut self,
        dt: f64,
        reference: &Reference,
        vehicle_position: [f64; 3],
        vehicle_velocity_ned: [f64; 3],
    ) -> AttitudeReference {
        let inputs = self.prepare(reference, vehicle_position, vehicle_velocity_ned);
        self.update_prepared(dt, reference, &inputs)
    }

    /// [`update`](Self::update) from what [`prepare`](Self::prepare) computed for `reference`.
    pub fn update_prepared(
        &mut self,
        dt: f64,
        reference: &Reference,
        inputs: &GuidanceInputs,
    ) -> AttitudeReference {
        let (fp, ft) = self.step(dt, inputs);
        self.attitude(reference, inputs, fp, ft)
    }

    /// What [`update`](Self::update) computes from the reference and the vehicle before any
    /// state moves: the path errors, the speed and the LOS corrections for the current
    /// integrals. A caller that evaluates guidance at a time and advances it from there later
    /// (a sampled controller) keeps this instead of computing it twice.
    pub fn prepare(
        &self,
        reference: &Reference,
        vehicle_position: [f64; 3],
        vehicle_velocity_ned: [f64; 3],
    ) -> GuidanceInputs {
        let mut errors = PathErrors::new(reference, vehicle_position);
        for value in [
            &mut errors.along_track,
            &mut errors.cross_track,
            &mut errors.vertical,
        ] {
            if !value.is_finite() {
                *value = 0.0;
            }
        }
        let speed = {
            let [vx, vy, vz] = vehicle_velocity_ned;
            let u = (vx * vx + vy * vy + vz * vz).sqrt();
            if u.is_finite() {
                u
            } else {
                0.0
            }
        };
        let (c_psi, c_theta, theta_raw) = self.corrections(reference, &errors);
        GuidanceInputs {
            errors,
            speed,
            c_psi,
            c_theta,
            theta_raw,
        }
    }

    /// Moves the ILOS integrals and the correction filters by `dt` (see
    /// [`update`](Self::update)) from what [`prepare`](Self::prepare) computed, and returns the
    /// filter outputs.
    pub fn step(&mut self, dt: f64, inputs: &GuidanceInputs) -> (FilterOutput, FilterOutput) {
        let p = self.params;
        let GuidanceInputs {
            errors,
            speed,
            c_psi,
            c_theta,
            theta_raw,
        } = *inputs;
        let dt = if self.initialised && dt.is_finite() && dt > 0.0 {
            dt
        } else {
            0.0
        };
        if dt == 0.0 {
            // Nothing moves (a sampled controller's output, or the first call): the filter
            // outputs at their current states, without the stepping.
            if !self.initialised {
                self.psi_filter.reset(c_psi);
                self.theta_filter.reset(c_theta);
                self.initialised = true;
            }
            return (
                self.psi_filter.output(c_psi),
                self.theta_filter.output(c_theta),
            );
        }

        // ILOS integration (explicit Euler) for the next step.
        if p.integral_gain > 0.0 && dt > 0.0 {
            let k = p.integral_gain;
            let pitch_saturated = theta_raw.abs() > p.max_pitch;
            let [bound_h, bound_v] = self.integral_bounds;
            let terms = [
                (errors.cross_track, p.lookahead_horizontal, bound_h, true),
                (
                    errors.vertical,
                    p.lookahead_vertical,
                    bound_v,
                    !pitch_saturated,
                ),
            ];
            for (state, (e, delta, bound, active)) in self.integral.iter_mut().zip(terms) {
                if active {
                    let shifted = e + k * *state;
                    let rate = speed * delta * e / (shifted * shifted + delta * delta);
                    *state = (*state + dt * rate).clamp(-bound, bound);
                }
            }
        }

        if !self.initialised {
            self.psi_filter.reset(c_psi);
            self.theta_filter.reset(c_theta);
            self.initialised = true;
        }
        // Both filters have ω = `filter_omega`; the same expression as `update`'s, same bits.
        let cache = &mut self.filter_decay;
        let mut decay = |w: f64, dt: f64| match *cache {
            Some((cached_dt, d)) if cached_dt == dt => d,
            _ => {
                let d = (-w * dt).exp();
                *cache = Some((dt, d));
                d
            }
        };
        let fp = self.psi_filter.update_with_decay(dt, c_psi, &mut decay);
        let ft = self.theta_filter.update_with_decay(dt, c_theta, &mut decay);
        (fp, ft)
    }

    /// The attitude reference from the filter outputs of [`step`](Self::step).
    fn attitude(
        &self,
        reference: &Reference,
        inputs: &GuidanceInputs,
        fp: FilterOutput,
        ft: FilterOutput,
    ) -> AttitudeReference {
        let p = &self.params;
        let mut theta = reference.theta_path + ft.value;
        let mut theta_rate = reference.theta_path_rate + ft.rate;
        let mut theta_accel = reference.theta_path_accel + ft.accel;
        if theta.abs() > p.max_pitch {
            theta = theta.clamp(-p.max_pitch, p.max_pitch);
            theta_rate = 0.0;
            theta_accel = 0.0;
        }
        AttitudeReference {
            theta,
            theta_rate,
            theta_accel,
            psi: reference.psi_path + fp.value,
            psi_rate: reference.psi_path_rate + fp.rate,
            psi_accel: reference.psi_path_accel + fp.accel,
            errors: inputs.errors,
        }
    }
}

/// The crab angle `β` that makes the velocity over the ground follow the path in a known
/// horizontal current, with its first two time derivatives (law 4's current feed-forward; no
/// other law calls it): `ψ_d = ψ_p + β + c_ψ`.
///
/// In the path's horizontal frame (along `(cos ψ_p, sin ψ_p)`, across to starboard) the
/// current `c` (NED, m/s; the vertical component is ignored) has components `c_a`, `c_c`;
/// the vehicle must move through the water at `w = (V − c_a, −c_c)` for the velocity over the
/// ground `(V, 0)`, `V = ṡ |t_h|` the reference's horizontal speed, so `β = atan2(−c_c, V − c_a)`.
/// The derivatives follow from `ċ_a = ψ̇_p c_c`, `ċ_c = −ψ̇_p c_a` (the path frame turns with the
/// path) and `V̇ = s̈ |t_h| + ṡ t_z θ̇_p` (`V̈` neglected in `β̈`). `β` is limited to `±max_crab`
/// (then its derivatives are 0). Zero current: `(0, 0, 0)`.
pub fn crab_angle(reference: &Reference, current: [f64; 3], max_crab: f64) -> [f64; 3] {
    let [cn, ce, _] = current;
    if cn == 0.0 && ce == 0.0 {
        return [0.0; 3];
    }
    let (sp, cp) = reference.psi_path.sin_cos();
    let c_a = cn * cp + ce * sp;
    let c_c = -cn * sp + ce * cp;
    // |t_h| = cos θ_p and t_z = −sin θ_p, so d|t_h|/dt = t_z θ̇_p.
    let horizontal = reference.tangent[0].hypot(reference.tangent[1]);
    let horizontal_rate = reference.tangent[2] * reference.theta_path_rate;
    let v = reference.along_track_speed * horizontal;
    let v_dot =
        reference.along_track_accel * horizontal + reference.along_track_speed * horizontal_rate;
    let (w, w_dot) = (reference.psi_path_rate, reference.psi_path_accel);
    let (a, b) = (v - c_a, -c_c);
    let a_dot = v_dot - w * c_c;
    let b_dot = w * c_a;
    let a_ddot = -w_dot * c_c + w * w * c_a;
    let b_ddot = w_dot * c_a + w * w * c_c;
    let d = a * a + b * b;
    let beta = b.atan2(a);
    if !(d > 0.0 && d.is_finite() && beta.abs() <= max_crab) {
        let limited = if beta.is_finite() {
            beta.clamp(-max_crab, max_crab)
        } else {
            0.0
        };
        return [limited, 0.0, 0.0];
    }
    let n = a * b_dot - b * a_dot;
    let n_dot = a * b_ddot - b * a_ddot;
    let d_dot = 2.0 * (a * a_dot + b * b_dot);
    let rate = n / d;
    let accel = (n_dot * d - n * d_dot) / (d * d);
    if rate.is_finite() && accel.is_finite() {
        [beta, rate, accel]
    } else {
        [beta, 0.0, 0.0]
    }
}
