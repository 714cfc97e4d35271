//! Holding on a vehicle the law was not derived from: input gains, composite adaptation on a
//! filtered prediction error with a forgetting Gram matrix, the current, the actuator lag model
//! and the speed governor. Everything here is law 4's; the other laws never call it.

use super::fit::{accumulate, preconditioned_rate, row_mask, GramPlan, GRAM_STORE, PLAN};
use super::*;

/// Input gains estimated beside `θ`: thrust, stern plane, rudder (the multipliers `κ` of the
/// columns of the controller's `B_a`; 1 = the controller's model).
pub const N_INPUT_GAINS: usize = 3;

/// Length of the composite parameter vector
/// `φ = [θ_i / θ_0,i …, κ_thrust, κ_stern, κ_rudder, ΔB / B_s]`: the coefficients, the input
/// gains and the net buoyancy error `ΔB` (N) in units of [`BUOYANCY_SCALE`].
pub const N_COMPOSITE: usize = N_ADAPTIVE + N_INPUT_GAINS + 1;

/// Index of the buoyancy error in `φ`.
pub(super) const BUOYANCY: usize = N_ADAPTIVE + N_INPUT_GAINS;

/// Unit `B_s` of the buoyancy error in `φ` (N): of the order of the other entries' 1.
pub const BUOYANCY_SCALE: f64 = 10.0;

/// Numbers the Gram matrix keeps in the dynamic state (its upper triangle).
pub const N_GRAM: usize = N_COMPOSITE * (N_COMPOSITE + 1) / 2;

/// Scale of each actuated row in the prediction error (N, N·m, N·m): a moment of 0.5 N·m
/// counts as much as a force of 1 N (about a quarter of the hull's length as lever arm).
const ROW_SCALE: [f64; 3] = [1.0, 0.5, 0.5];

/// Settings of what makes law 4 hold on a vehicle it was not derived from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoldParams {
    /// Rate of the composite (prediction-error) adaptation (1/s); 0 switches it off (the input
    /// gains then stay at 1).
    pub composite_gamma: f64,
    /// Pole `λ_f` of the first-order filter applied to both sides of the dynamics (rad/s).
    pub filter_pole: f64,
    /// Forgetting time of the Gram matrix (s).
    pub memory: f64,
    /// Floor of the preconditioner, relative to the mean of the Gram matrix's diagonal: a
    /// coefficient whose Gram entry is below it adapts proportionally slower, so what the
    /// mission hardly excites hardly moves (dimensionless).
    pub excitation_floor: f64,
    /// Bound factor `b_κ > 1` of the input gains: each stays in `[1 / b_κ, b_κ]` (positive: the
    /// sign of a fin's effect is never in doubt, and its magnitude never reaches zero).
    pub gain_bound: f64,
    /// Rate of the current observer (1/s); 0 = no current estimate (the regressor then sees
    /// the velocity over the ground, as before).
    pub current_gain: f64,
    /// Largest current the observer may estimate (m/s, per NED component).
    pub max_current: f64,
    /// Rate of the current *detector* (1/s; 0 = none): an observer of the same form as the
    /// current observer whose estimate is used for one thing only, to freeze the composite
    /// adaptation while the horizontal current it sees exceeds `composite_max_current` (m/s)
    /// (released below half of it). The composite fit's model has no current; a current makes
    /// its prediction wrong and would drive the estimates and input gains wrong.
    pub detector_gain: f64,
    pub composite_max_current: f64,
    /// Rate `γ` of the tracking-error term while the composite adaptation is frozen (1/J):
    /// the law then adapts as it does without composite adaptation.
    pub frozen_gamma: f64,
    /// Largest net buoyancy error the composite fit may estimate (N; 0 = not estimated): the
    /// controller's buoyancy minus the vehicle's is estimated in `[−b, b]` and used by the law.
    pub buoyancy_bound: f64,
    /// Current feed-forward (0 = off, 1 = on; a weight in `[0, 1]`): while the detector
    /// freezes the composite fit, law 4 uses the detector's current in the relative velocity of
    /// its regressor and `B_a`, and steers the crab angle that current needs
    /// ([`crate::guidance::crab_angle`]). With the fit not frozen (no current seen) nothing
    /// changes. The weight ramps in with the reference speed: 0 below half of
    /// `current_speed` (m/s), 1 from `current_speed` on (at low speed the fins have no
    /// authority against the current the law would then compensate).
    pub current_feedforward: f64,
    pub current_speed: f64,
    /// The feed-forward below the detector's threshold (m/s; `weak_current = 0`: none): while
    /// the composite fit is not frozen by a current, the detector's current is fed forward as
    /// well (with the same weight and speed ramp), scaled by how far its speed `|ĉ|` is above
    /// `weak_current`: 0 up to it, 1 from `weak_current_full` on, linear between. Law 4 is
    /// sensitive to a current of a few cm/s (its regressor reads the sway over the ground as
    /// side-slip through the water), while the detector sees up to 0.03 m/s without any current
    /// on the nominal vehicle (side-slip in turns, the sway of the roll the propeller torque
    /// gives on the legs), more on plants far from the model; fed forward, that cost more than
    /// it saved: the floor keeps most of it out.
    pub weak_current: f64,
    pub weak_current_full: f64,
    /// Below the threshold the estimate fed forward is that of a second observer of the
    /// detector's form and rate, which learns only while the measured yaw rate is below
    /// `weak_yaw_rate` (rad/s; 0 = the detector's own estimate): the side-slip of a turn is
    /// not a current.
    pub weak_yaw_rate: f64,
    /// Largest crab angle the feed-forward steers (rad).
    pub max_crab: f64,
    /// Measurement-noise detector (0 = none): the velocity noise `σ̂` (m/s) is estimated from
    /// the second differences of the measured linear body velocity over `noise_memory` (s)
    /// ([`NoiseDetector`]), and the composite fit freezes while `σ̂` exceeds
    /// `composite_max_noise` (released below half of it); the tracking term keeps its rate `γ`.
    /// The fit's regressor and the difference quotient in its mass terms come from the
    /// measured velocity, so noise enters both sides of `W φ = y` (errors in variables) and
    /// biases the fit: with E4's noise the added masses went to their lower bounds.
    pub composite_max_noise: f64,
    pub noise_memory: f64,
    /// Known first-order time constants of the fin servos and of the thruster (s); 0 = none.
    /// The prediction then uses the modelled applied deflections and thrust, not the commands.
    pub fin_lag: f64,
    pub thrust_lag: f64,
    /// Speed governor: while thrust saturates and the along-track error exceeds
    /// `governor_start` (m), the controller's reference clock slows linearly, to a stop at
    /// `governor_start + governor_width` (m). A width of 0 switches the governor off.
    pub governor_start: f64,
    pub governor_width: f64,
    /// Schedule of the composite fit (a whole number `N ≥ 1`): the filters run at every step,
    /// the Gram matrix, `c` and the gradient step only at every `N`-th, with the step length
    /// `N h` (its forgetting `e^{−N h / T}` and weight `N h`). 1 = every step; the default 10
    /// halves law 4's work per step and moves its results by about 0.1 % (ARCHITECTURE.md,
    /// "Law 4": the fit forgets over 100 s and filters at 3 rad/s; it learns at 5 Hz).
    pub composite_every: f64,
}

impl Default for HoldParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl HoldParams {
    /// The defaults (a constant, so that tables can take their start values from it).
    pub const DEFAULT: Self = Self {
        composite_gamma: 0.5,
        filter_pole: 3.0,
        memory: 100.0,
        excitation_floor: 0.3,
        gain_bound: 4.0,
        // Off by default: the trim angle of attack biases it (see the type's docs).
        current_gain: 0.0,
        max_current: 2.0,
        detector_gain: 0.2,
        composite_max_current: 0.1,
        frozen_gamma: 1.0,
        buoyancy_bound: 30.0,
        current_feedforward: 1.0,
        current_speed: 1.5,
        weak_current: 0.03,
        weak_current_full: 0.06,
        weak_yaw_rate: 0.05,
        max_crab: std::f64::consts::FRAC_PI_4,
        composite_max_noise: 0.005,
        noise_memory: 10.0,
        fin_lag: 0.0,
        thrust_lag: 0.0,
        governor_start: 1.0,
        governor_width: 2.0,
        composite_every: 10.0,
    };
}

impl HoldParams {
    /// Checks every setting (finite, in range); the name of the first bad one and why.
    pub fn check(&self) -> Result<(), (&'static str, f64, &'static str)> {
        let non_negative = [
            ("adapt_composite_gamma", self.composite_gamma),
            ("adapt_excitation_floor", self.excitation_floor),
            ("adapt_current_gain", self.current_gain),
            ("adapt_max_current", self.max_current),
            ("adapt_detector_gain", self.detector_gain),
            ("adapt_composite_max_current", self.composite_max_current),
            ("adapt_frozen_gamma", self.frozen_gamma),
            ("adapt_buoyancy_bound", self.buoyancy_bound),
            ("adapt_current_speed", self.current_speed),
            ("adapt_weak_current", self.weak_current),
            ("adapt_weak_yaw_rate", self.weak_yaw_rate),
            ("adapt_composite_max_noise", self.composite_max_noise),
            ("fin_lag", self.fin_lag),
            ("thrust_lag", self.thrust_lag),
            ("governor_start", self.governor_start),
            ("governor_width", self.governor_width),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err((name, v, "must be finite and >= 0"));
            }
        }
        for (name, v) in [
            ("adapt_filter_pole", self.filter_pole),
            ("adapt_memory", self.memory),
            ("adapt_noise_memory", self.noise_memory),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err((name, v, "must be positive and finite"));
            }
        }
        if !(self.current_feedforward.is_finite()
            && (0.0..=1.0).contains(&self.current_feedforward))
        {
            return Err((
                "adapt_current_feedforward",
                self.current_feedforward,
                "must be in [0, 1]",
            ));
        }
        if self.weak_current > 0.0
            && !(self.weak_current_full.is_finite() && self.weak_current_full > self.weak_current)
        {
            return Err((
                "adapt_weak_current_full",
                self.weak_current_full,
                "must be finite and > adapt_weak_current (when that is > 0)",
            ));
        }
        if !(self.max_crab.is_finite() && self.max_crab > 0.0 && self.max_crab < 1.5) {
            return Err(("adapt_max_crab", self.max_crab, "must be in (0, 1.5) rad"));
        }
        if !(self.composite_every.fract() == 0.0
            && (1.0..=MAX_COMPOSITE_EVERY).contains(&self.composite_every))
        {
            return Err((
                "adapt_composite_every",
                self.composite_every,
                "must be a whole number in [1, 1000]",
            ));
        }
        if !(self.gain_bound.is_finite() && self.gain_bound > 1.0) {
            return Err((
                "adapt_gain_bound",
                self.gain_bound,
                "must be finite and > 1",
            ));
        }
        Ok(())
    }
}

/// Largest [`HoldParams::composite_every`].
const MAX_COMPOSITE_EVERY: f64 = 1000.0;

/// The input gains `κ` with their projection box `[1 / b_κ, b_κ]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputGains {
    pub gain: [f64; N_INPUT_GAINS],
    pub lower: [f64; N_INPUT_GAINS],
    pub upper: [f64; N_INPUT_GAINS],
}

impl InputGains {
    pub fn new(bound: f64) -> Self {
        Self {
            gain: [1.0; N_INPUT_GAINS],
            lower: [1.0 / bound; N_INPUT_GAINS],
            upper: [bound; N_INPUT_GAINS],
        }
    }

    /// One explicit Euler step with the rate zeroed where it would leave the box, then a clamp
    /// into it (non-finite steps are skipped): the gains keep their sign and stay at least
    /// `1 / b_κ` for any input.
    pub fn step(&mut self, rate: &[f64; N_INPUT_GAINS], h: f64) {
        for i in 0..N_INPUT_GAINS {
            let r = rate[i];
            let blocked = (self.gain[i] <= self.lower[i] && r < 0.0)
                || (self.gain[i] >= self.upper[i] && r > 0.0);
            let next = self.gain[i] + h * r;
            if !blocked && next.is_finite() {
                self.gain[i] = next.clamp(self.lower[i], self.upper[i]);
            }
        }
    }
}

/// What law 4's output leaves for [`Hold::update`]: the measured motion and what the law
/// applied, at the output's time.
#[derive(Debug, Clone, Copy)]
pub struct HoldSample {
    pub time: f64,
    pub trig: [f64; 6],
    /// Body velocity over the ground ν.
    pub nu: [f64; 6],
    /// `η̇ = J ν` (over the ground).
    pub eta_dot: [f64; 6],
    pub tangent: [f64; 3],
    /// The command the law sends (after limits).
    pub command: [f64; 3],
    /// Whether thrust was at its range limit.
    pub thrust_saturated: bool,
    /// Along-track error (m) and the governor's clock rate used for this output.
    pub along_track_error: f64,
    pub clock_rate: f64,
}

/// The speed governor's state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Governor {
    /// How far the controller's reference clock is behind the mission clock (s, ≥ 0).
    pub delay: f64,
    /// Whether the governor is holding the reference back.
    pub engaged: bool,
    /// Whether the one warning has been raised, and whether it waits to be taken.
    pub warned: bool,
    pub warning_pending: bool,
}

impl Governor {
    /// The clock rate `r ∈ [0, 1]` for an along-track error `e_a` (m): 1 unless engaged (or
    /// about to engage because thrust saturated at the last step), then
    /// `1 − clamp((e_a − E_0) / E_1, 0, 1)`.
    pub fn rate(&self, p: &HoldParams, thrust_saturated: bool, e_a: f64) -> f64 {
        if p.governor_width <= 0.0 || !(self.engaged || thrust_saturated) || !e_a.is_finite() {
            return 1.0;
        }
        1.0 - ((e_a - p.governor_start) / p.governor_width).clamp(0.0, 1.0)
    }
}

/// The warning the unit logs (once) when the governor first holds the reference back.
pub const GOVERNOR_WARNING: &str = "thrust is saturated and the vehicle falls behind: \
    the speed governor holds the along-track reference back (it waits for the vehicle)";

/// Law 4's estimation state beyond `θ̂`: input gains, prediction filters, the Gram matrix of
/// the filtered regressor, the modelled actuator state, the current and the governor.
///
/// # Composite adaptation (no acceleration measurement)
/// The actuated rows of the dynamics hold at every instant:
/// `S B_a diag(u_applied) κ = Y(η, ν_r, J ν_r, 0) θ + τ_0 + Y_M(η) η̈ θ + S M_RB,η η̈`, with
/// `Y_M η̈` the part of the regressor linear in the acceleration. Both sides go through the same
/// first-order filter `F = λ_f / (s + λ_f)`. The mass terms are filtered as products: over each
/// step the input to `F` is `Y_M(η) q` (and `S M_RB,η q`), `q` the difference quotient of the
/// measured `η̇` (the mean acceleration over the step), so no acceleration is measured and
/// noise is attenuated by the filter. (Filtering `q` and multiplying by the present `Y_M`,
/// `F[Y_M η̈] ≈ Y_M F[η̈]`, is exact only while the attitude is constant over `1/λ_f`; its
/// error biased the estimates while the vehicle starts from rest.) In `φ`
/// (`θ_i / θ_0,i`, `κ` and `ΔB / B_s`; a buoyancy error adds `ΔB t_z` to the along-track row
/// only, the origin being the centre of buoyancy, tested) the filtered relation is `W φ = y`
/// (3 rows, scaled by
/// [`ROW_SCALE`]). The Gram matrix `G = ∫ e^{−(t−τ)/T} Wᵀ W dτ` and `c = ∫ e^{−(t−τ)/T} Wᵀ y dτ`
/// are kept (exponential forgetting, memory `T`); the update is the Jacobi-preconditioned
/// gradient `φ̇_i = −γ_c (G φ − c)_i / max(G_ii, ρ ḡ)`, `ḡ` the mean of the diagonal and `ρ` =
/// `excitation_floor` (stable for `γ_c h n < 2`: `D⁻¹G` has eigenvalues at most its trace ≤ `n`).
/// With an exact model `G φ − c = 0` up to the discretisation, so nothing moves; a direction
/// the mission does not excite has `G_ii ≈ 0` and hardly moves (no drift); an excited one
/// converges at a rate of about `γ_c`. The smallest eigenvalue of `G` says how well the
/// least-excited direction is known ([`Hold::gram_smallest_eigenvalue`]).
///
/// # Current
/// An earth-fixed constant current `v_c` enters the hydrodynamics through `ν_r = ν − [Rᵀ v_c; 0]`.
/// The observer assumes that the relative sway averages out to zero (the vehicle points into
/// the water it moves through), so the body-frame sway over the ground is the current's:
/// `v̂_c,h' = k_c [R e_y]_h (v − (Rᵀ v̂_c)_y)`, horizontal components only (the trim angle of
/// attack makes the relative heave nonzero, which biased an earlier version that used it). A
/// turn rotates the body axes, which makes both horizontal components observable; side-slip
/// in turns biases it. Off by default: the yaw rows are so sensitive to the relative sway
/// (`N_uv u v_r`) that a bias of 0.006 m/s on the nominal mission drove the rudder gain to its
/// bound. The regressor and `B_a` (fin
/// authority goes as `u_r²`) are evaluated at `ν_r`; the rigid-body terms then also see `ν_r`,
/// an approximation of order `m ω |v_c|`.
///
/// # Actuator lag
/// With known first-order lags, the prediction uses the modelled applied inputs (the
/// commands through the lag), so a servo lag does not bias `θ̂` or `κ̂`.
#[derive(Debug, Clone, PartialEq)]
pub struct Hold {
    pub gains: InputGains,
    filtered_y: Box<[f64; 3 * N_ADAPTIVE]>,
    filtered_known: [f64; 3],
    /// `F[S B_a diag(u)]`, row-major 3×3.
    filtered_input: [f64; 9],
    last_eta_dot: Option<(f64, [f64; 6])>,
    /// The last sample's velocity regressor `Y(η, ν_r, J ν_r, 0)`, its `τ_0` and `B_a`: the
    /// filters take the mean of two samples, centred where the difference quotient is.
    last_y: Box<[f64; 3 * N_ADAPTIVE]>,
    last_known: [f64; 3],
    last_b: [f64; 9],
    /// `G`: its upper triangle in [`GramPlan`]'s storage order (row-major, rows of
    /// `GRAM_STRIDE`; the lower triangle and the padding unused), and `c`.
    pub(super) gram: Box<[f64; GRAM_STORE]>,
    cross: [f64; N_COMPOSITE],
    /// Modelled applied inputs (thrust, stern plane, rudder) through the known lags.
    applied: Option<[f64; 3]>,
    /// Estimated current, NED (m/s).
    pub current: [f64; 3],
    /// The current detector's estimate, NED (m/s; horizontal), and whether it holds the
    /// composite adaptation frozen.
    pub detected_current: [f64; 3],
    pub composite_frozen: bool,
    /// The estimate fed forward below the detector's threshold ([`HoldParams::weak_yaw_rate`];
    /// NED, m/s, horizontal).
    pub leg_current: [f64; 3],
    /// Estimated net buoyancy error `ΔB̂` (N: the vehicle's buoyancy minus the model's) and
    /// the filtered vertical component of the path tangent (its column in the along-track row).
    pub buoyancy_error: f64,
    filtered_tangent_z: f64,
    pub governor: Governor,
    /// Last step's thrust saturation (engages the governor).
    pub thrust_saturated: bool,
    /// Whether the law's [`NoiseDetector`] sees measurement noise: the composite fit then
    /// neither learns nor moves (set by the law before each [`Hold::update`]; the detector's
    /// state is the law's, so this is not part of [`Hold::dynamic_state`]).
    pub noise_frozen: bool,
    /// Steps since the composite fit last learned ([`HoldParams::composite_every`]; it learns
    /// when this is 0).
    fit_phase: f64,
}

/// Length of [`Hold::dynamic_state`].
pub const HOLD_STATE_LEN: usize = N_INPUT_GAINS
    + 3 * N_ADAPTIVE
    + 3
    + 9
    + 8
    + 3 * N_ADAPTIVE
    + 3
    + 9
    + N_GRAM
    + N_COMPOSITE
    + 4
    + 3
    + 4
    + 3
    + 2
    + 5
    + 1;

impl Hold {
    pub fn new(params: &HoldParams) -> Self {
        Self {
            gains: InputGains::new(params.gain_bound),
            filtered_y: Box::new([0.0; 3 * N_ADAPTIVE]),
            filtered_known: [0.0; 3],
            filtered_input: [0.0; 9],
            last_eta_dot: None,
            last_y: Box::new([0.0; 3 * N_ADAPTIVE]),
            last_known: [0.0; 3],
            last_b: [0.0; 9],
            gram: Box::new([0.0; GRAM_STORE]),
            cross: [0.0; N_COMPOSITE],
            applied: None,
            current: [0.0; 3],
            detected_current: [0.0; 3],
            leg_current: [0.0; 3],
            composite_frozen: false,
            buoyancy_error: 0.0,
            filtered_tangent_z: 0.0,
            governor: Governor::default(),
            thrust_saturated: false,
            noise_frozen: false,
            fit_phase: 0.0,
        }
    }

    /// `ν_r = ν − [Rᵀ v̂_c; 0]` for the pose's [`model::physics::euler_trig`].
    pub fn relative_velocity(&self, trig: &[f64; 6], nu: &[f64; 6]) -> [f64; 6] {
        let r = rotation_from_trig(trig);
        let c = &self.current;
        let mut v = *nu;
        for (i, vi) in v.iter_mut().take(3).enumerate() {
            *vi -= r[0][i] * c[0] + r[1][i] * c[1] + r[2][i] * c[2];
        }
        v
    }

    /// The current law 4 uses (NED, m/s) at a reference speed `reference_speed` (m/s): the
    /// detector's estimate, weighted by the current feed-forward and its speed ramp, while the
    /// detector freezes the composite fit; below the detector's threshold, the same scaled by
    /// [`HoldParams::weak_current`]'s weight when that is above 0; otherwise the current
    /// observer's estimate (zero unless `current_gain > 0`).
    pub fn law_current(&self, p: &HoldParams, reference_speed: f64) -> [f64; 3] {
        if p.current_feedforward <= 0.0 {
            return self.current;
        }
        let c = if self.composite_frozen || p.weak_yaw_rate <= 0.0 {
            &self.detected_current
        } else {
            &self.leg_current
        };
        let strength = if self.composite_frozen {
            1.0
        } else if p.weak_current > 0.0 {
            let speed = c[0].hypot(c[1]);
            ((speed - p.weak_current) / (p.weak_current_full - p.weak_current)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        // NaN (not from the clamped estimate) counts as none.
        if strength.is_nan() || strength <= 0.0 {
            return self.current;
        }
        let ramp = if p.current_speed > 0.0 {
            (2.0 * reference_speed / p.current_speed - 1.0).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let w = if ramp.is_finite() {
            p.current_feedforward * ramp * strength
        } else {
            0.0
        };
        [w * c[0], w * c[1], 0.0]
    }

    /// `ν_r = ν − [Rᵀ c; 0]` for a current `c` (NED) ([`Hold::relative_velocity`] with the
    /// current given).
    pub fn relative_velocity_in(current: &[f64; 3], trig: &[f64; 6], nu: &[f64; 6]) -> [f64; 6] {
        let r = rotation_from_trig(trig);
        let c = current;
        let mut v = *nu;
        for (i, vi) in v.iter_mut().take(3).enumerate() {
            *vi -= r[0][i] * c[0] + r[1][i] * c[1] + r[2][i] * c[2];
        }
        v
    }

    /// The smallest eigenvalue of the Gram matrix `G` of the filtered regressor (in `φ`,
    /// rows scaled by [`ROW_SCALE`]; N²·s). Zero until the mission has excited every
    /// direction; computed on demand (the controller unit's output `gram_smallest_eigenvalue`
    /// computes it when read, at most once per communication point).
    pub fn gram_smallest_eigenvalue(&self) -> f64 {
        let g = nalgebra::DMatrix::from_row_slice(N_COMPOSITE, N_COMPOSITE, &self.gram());
        let eig = nalgebra::SymmetricEigen::new(g);
        // `G` is a sum of `Wᵀ W` terms, so positive semi-definite: rounding below zero is 0.
        eig.eigenvalues
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .max(0.0)
    }

    /// The Gram matrix (row-major in the order of `φ`, symmetric).
    pub fn gram(&self) -> [f64; N_COMPOSITE * N_COMPOSITE] {
        std::array::from_fn(|k| self.gram_entry(k / N_COMPOSITE, k % N_COMPOSITE))
    }

    /// `G_ij` (columns of `φ`).
    fn gram_entry(&self, i: usize, j: usize) -> f64 {
        self.gram[PLAN.index(i, j)]
    }

    /// The warning to log, once (then `None`).
    pub fn take_warning(&mut self) -> Option<&'static str> {
        if self.governor.warning_pending {
            self.governor.warning_pending = false;
            Some(GOVERNOR_WARNING)
        } else {
            None
        }
    }

    /// Advances everything by `h` from the sample of the last output: composite adaptation of
    /// `θ̂` (through `estimator`) and `κ̂`, the filters and the Gram matrix, the actuator model,
    /// the current observer and the governor. `model` is the controller's own vehicle.
    pub fn update(
        &mut self,
        p: &HoldParams,
        model: &model::physics::Vehicle,
        estimator: &mut Estimator,
        sample: &HoldSample,
        h: f64,
    ) -> Result<(), model::physics::PhysicsError> {
        let applied = self.applied.unwrap_or(sample.command);
        if p.detector_gain > 0.0 {
            let innovation = observe_current(
                &mut self.detected_current,
                p.detector_gain,
                p.max_current,
                sample,
                h,
            );
            // The current it has found, or (until it has found it) what it has not explained.
            let seen = self.detected_current[0]
                .hypot(self.detected_current[1])
                .max(innovation.abs());
            let limit = if self.composite_frozen { 0.5 } else { 1.0 } * p.composite_max_current;
            // NaN (never from the clamped estimate) counts as a current.
            self.composite_frozen = seen.is_nan() || seen > limit;
        }
        if p.detector_gain > 0.0
            && p.weak_current > 0.0
            && p.weak_yaw_rate > 0.0
            && sample.nu[5].abs() < p.weak_yaw_rate
        {
            let _ = observe_current(
                &mut self.leg_current,
                p.detector_gain,
                p.max_current,
                sample,
                h,
            );
        }
        if p.composite_gamma > 0.0 {
            // Measurement noise freezes the fit as a current does, for this step only: the
            // flag kept is the current detector's.
            let current_frozen = self.composite_frozen;
            self.composite_frozen |= self.noise_frozen;
            let fitted = self.composite(p, model, estimator, sample, &applied, h);
            self.composite_frozen = current_frozen;
            fitted?;
        }
        // Actuator model: the lagged commands (exact for a held command).
        let lag = [p.thrust_lag, p.fin_lag, p.fin_lag];
        self.applied = Some(std::array::from_fn(|i| {
            if lag[i] > 0.0 {
                applied[i] + (1.0 - (-h / lag[i]).exp()) * (sample.command[i] - applied[i])
            } else {
                sample.command[i]
            }
        }));
        if p.current_gain > 0.0 {
            let _ = observe_current(&mut self.current, p.current_gain, p.max_current, sample, h);
        }
        // Governor: the reference clock ran at `clock_rate` over this step.
        let g = &mut self.governor;
        let rate = if sample.clock_rate.is_finite() {
            sample.clock_rate.clamp(0.0, 1.0)
        } else {
            1.0
        };
        let next = g.delay + h * (1.0 - rate);
        if next.is_finite() {
            g.delay = next;
        }
        let was = g.engaged;
        g.engaged = p.governor_width > 0.0
            && (sample.thrust_saturated || g.engaged)
            && sample.along_track_error > p.governor_start;
        if g.engaged && !was && !g.warned {
            g.warned = true;
            g.warning_pending = true;
        }
        self.thrust_saturated = sample.thrust_saturated;
        Ok(())
    }

    fn composite(
        &mut self,
        p: &HoldParams,
        model: &model::physics::Vehicle,
        estimator: &mut Estimator,
        sample: &HoldSample,
        applied: &[f64; 3],
        h: f64,
    ) -> Result<(), model::physics::PhysicsError> {
        let trig = &sample.trig;
        let nu_r = self.relative_velocity(trig, &sample.nu);
        let eta_dot_r = model::physics::kinematics_trig(trig, &nu_r);
        // Filtered acceleration: the difference quotient of η̇ since the last sample (the mean
        // acceleration over the last step, when the input applied was the last one).
        let (quotient, first): ([f64; 6], bool) = match self.last_eta_dot {
            Some((t0, v0)) if sample.time > t0 => {
                let dt = sample.time - t0;
                (
                    std::array::from_fn(|i| (sample.eta_dot[i] - v0[i]) / dt),
                    false,
                )
            }
            _ => ([0.0; 6], true),
        };
        self.last_eta_dot = Some((sample.time, sample.eta_dot));
        let d = (-p.filter_pole * h).exp();
        let z1 = model.adaptive_regressor_actuated_unchecked(
            trig,
            &nu_r,
            &eta_dot_r,
            &[0.0; 6],
            &sample.tangent,
        )?;
        // The fit learns at every `composite_every`-th step (the filters, and with them both
        // regressor calls, run at every step).
        let learn = self.fit_phase == 0.0;
        self.fit_phase = if self.fit_phase + 1.0 < p.composite_every {
            self.fit_phase + 1.0
        } else {
            0.0
        };
        let z2 = model.adaptive_regressor_actuated_unchecked(
            trig,
            &nu_r,
            &eta_dot_r,
            &quotient,
            &sample.tangent,
        )?;
        let surge = nu_r[0];
        let b_a = model.actuated_input_matrix_unchecked(trig, &sample.tangent, surge)?;
        if first {
            self.last_y.copy_from_slice(&z1.y);
            self.last_known = z1.tau_known;
            self.last_b = b_a;
        }
        // Filters of the means over the last step (centred as the difference quotient is):
        // the velocity terms' mean of two samples, and the mass terms `Y_M(η) η̈` as the
        // product of this sample's `Y_M` with the mean acceleration (the product is filtered,
        // not the acceleration: `F[Y_M η̈] ≠ Y_M F[η̈]` while the attitude changes).
        for (((f, x), x0), xa) in self
            .filtered_y
            .iter_mut()
            .zip(&z1.y)
            .zip(self.last_y.iter())
            .zip(&z2.y)
        {
            *f = d * *f + (1.0 - d) * (0.5 * (x + x0) + (xa - x));
        }
        for r in 0..3 {
            let known =
                0.5 * (z1.tau_known[r] + self.last_known[r]) + (z2.tau_known[r] - z1.tau_known[r]);
            self.filtered_known[r] = d * self.filtered_known[r] + (1.0 - d) * known;
            for c in 0..3 {
                let k = 3 * r + c;
                let force = 0.5 * (b_a[k] + self.last_b[k]) * applied[c];
                self.filtered_input[k] = d * self.filtered_input[k] + (1.0 - d) * force;
            }
        }
        self.last_y.copy_from_slice(&z1.y);
        self.last_known = z1.tau_known;
        self.last_b = b_a;
        self.filtered_tangent_z = d * self.filtered_tangent_z + (1.0 - d) * sample.tangent[2];
        if !learn {
            return Ok(()); // not a step the fit learns at
        }
        // W φ = y, rows scaled, columns in the Gram matrix's storage order (structural zeros
        // left at zero).
        let prior = &estimator.prior;
        let at = &PLAN.position;
        let mut w = [[0.0; N_COMPOSITE]; 3];
        let mut y = [0.0; 3];
        for r in 0..3 {
            let scale = 1.0 / ROW_SCALE[r];
            for i in 0..N_ADAPTIVE {
                if row_mask(i) & (1 << r) != 0 {
                    let k = r * N_ADAPTIVE + i;
                    w[r][at[i]] = scale * self.filtered_y[k] * prior[i];
                }
            }
            for c in 0..N_INPUT_GAINS {
                w[r][at[N_ADAPTIVE + c]] = -scale * self.filtered_input[3 * r + c];
            }
            y[r] = -scale * self.filtered_known[r];
        }
        // A buoyancy error ΔB is an earth-fixed vertical force (the origin is the centre of
        // buoyancy: no moment), seen by the along-track row through the tangent's slope.
        if p.buoyancy_bound > 0.0 {
            w[0][at[BUOYANCY]] = self.filtered_tangent_z * BUOYANCY_SCALE / ROW_SCALE[0];
        }
        // Nothing usable this step (the memory keeps what it had) when a number is not finite,
        // or so large that `G`'s products, or the squares its eigendecomposition forms, would
        // overflow: |w|, |y| ≤ 1e50 keeps `G` below ~1e100 × min(memory, time) (a state beyond is
        // far outside any mission; the fuzzer found one that made `λ_min(G)` infinite).
        const LARGEST: f64 = 1e50;
        let mut usable = y.iter().fold(true, |ok, v| ok & (v.abs() <= LARGEST));
        for row in &w {
            usable &= row.iter().fold(true, |ok, v| ok & (v.abs() <= LARGEST));
        }
        if !usable {
            return Ok(());
        }
        if self.composite_frozen {
            return Ok(()); // frozen: the filters run on, the fit neither learns nor moves
        }
        // The step the fit takes: `N h` at every `N`-th step (`h` itself for `N` = 1).
        let h = p.composite_every * h;
        let forget = (-h / p.memory).exp();
        accumulate(&mut self.gram, &mut self.cross, &w, &y, forget, h);
        // φ (padded to the product's index range).
        let phi: [f64; 32] = std::array::from_fn(|i| {
            if i < N_ADAPTIVE {
                estimator.theta[i] / prior[i]
            } else if i < BUOYANCY {
                self.gains.gain[i - N_ADAPTIVE]
            } else if i == BUOYANCY {
                self.buoyancy_error / BUOYANCY_SCALE
            } else {
                0.0
            }
        });
        let rate = preconditioned_rate(
            &self.gram,
            &self.cross,
            &phi,
            p.composite_gamma,
            p.excitation_floor,
        );
        let theta_rate: [f64; N_ADAPTIVE] = std::array::from_fn(|i| rate[i] * prior[i]);
        let projected = estimator.rate_projected(&theta_rate);
        estimator.step(&projected, h);
        let gain_rate: [f64; N_INPUT_GAINS] = std::array::from_fn(|c| rate[N_ADAPTIVE + c]);
        self.gains.step(&gain_rate, h);
        let next = self.buoyancy_error + h * BUOYANCY_SCALE * rate[BUOYANCY];
        if next.is_finite() {
            self.buoyancy_error = next.clamp(-p.buoyancy_bound, p.buoyancy_bound);
        }
        Ok(())
    }

    /// Everything that evolves, as numbers (fixed length [`HOLD_STATE_LEN`]): `κ̂`, the filters
    /// (`F[Y]` 3×N, `F[τ_0]`, `F[S B_a diag(u)]` 3×3), the last sample
    /// `(has, time, η̇ 6)` with its `Y` (3×N), `τ_0` and `B_a` (3×3), the upper triangle of `G` and `c`, the modelled applied inputs
    /// `(has, thrust, stern, rudder)`, the current, the detected current (3) and whether it
    /// freezes the composite adaptation, the leg current (3), the buoyancy error and the
    /// filtered tangent slope, the governor `(delay, engaged, warned, warning pending, last
    /// thrust saturation)`, and the steps since the fit last learned.
    pub fn dynamic_state(&self, v: &mut Vec<f64>) {
        let start = v.len();
        v.extend_from_slice(&self.gains.gain);
        v.extend_from_slice(&self.filtered_y[..]);
        v.extend_from_slice(&self.filtered_known);
        v.extend_from_slice(&self.filtered_input);
        let (t, e) = self.last_eta_dot.unwrap_or((0.0, [0.0; 6]));
        v.push(flag(self.last_eta_dot.is_some()));
        v.push(t);
        v.extend_from_slice(&e);
        v.extend_from_slice(&self.last_y[..]);
        v.extend_from_slice(&self.last_known);
        v.extend_from_slice(&self.last_b);
        for i in 0..N_COMPOSITE {
            v.extend((i..N_COMPOSITE).map(|j| self.gram_entry(i, j)));
        }
        v.extend_from_slice(&self.cross);
        v.push(flag(self.applied.is_some()));
        v.extend_from_slice(&self.applied.unwrap_or([0.0; 3]));
        v.extend_from_slice(&self.current);
        v.extend_from_slice(&self.detected_current);
        v.push(flag(self.composite_frozen));
        v.extend_from_slice(&self.leg_current);
        v.push(self.buoyancy_error);
        v.push(self.filtered_tangent_z);
        let g = &self.governor;
        v.extend_from_slice(&[
            g.delay,
            flag(g.engaged),
            flag(g.warned),
            flag(g.warning_pending),
            flag(self.thrust_saturated),
        ]);
        v.push(self.fit_phase);
        debug_assert_eq!(v.len() - start, HOLD_STATE_LEN);
    }

    /// Restores [`Hold::dynamic_state`] (length checked by the caller); values are clamped into
    /// their bounds where they have some (gains, current, a non-negative delay) and the Gram
    /// matrix is rebuilt symmetric.
    pub fn set_dynamic_state(&mut self, p: &HoldParams, v: &[f64]) {
        debug_assert_eq!(v.len(), HOLD_STATE_LEN);
        let mut k = 0;
        let mut take = |n: usize| {
            let s = &v[k..k + n];
            k += n;
            s
        };
        let gains = take(N_INPUT_GAINS);
        self.gains = InputGains::new(p.gain_bound);
        for i in 0..N_INPUT_GAINS {
            self.gains.gain[i] = gains[i].clamp(self.gains.lower[i], self.gains.upper[i]);
        }
        self.filtered_y.copy_from_slice(take(3 * N_ADAPTIVE));
        self.filtered_known.copy_from_slice(take(3));
        self.filtered_input.copy_from_slice(take(9));
        let last = take(8);
        self.last_eta_dot =
            (last[0] != 0.0).then(|| (last[1], std::array::from_fn(|i| last[2 + i])));
        self.last_y.copy_from_slice(take(3 * N_ADAPTIVE));
        self.last_known.copy_from_slice(take(3));
        self.last_b.copy_from_slice(take(9));
        // The structural zeros (zero in any state the law produces) are kept zero.
        for i in 0..N_COMPOSITE {
            let row = take(N_COMPOSITE - i);
            for (j, &x) in (i..N_COMPOSITE).zip(row) {
                self.gram[PLAN.index(i, j)] = if GramPlan::coupled(i, j) { x } else { 0.0 };
            }
        }
        self.cross.copy_from_slice(take(N_COMPOSITE));
        let applied = take(4);
        self.applied = (applied[0] != 0.0).then(|| [applied[1], applied[2], applied[3]]);
        let current = take(3);
        self.current = std::array::from_fn(|i| current[i].clamp(-p.max_current, p.max_current));
        let detected = take(4);
        self.detected_current =
            std::array::from_fn(|i| detected[i].clamp(-p.max_current, p.max_current));
        self.composite_frozen = detected[3] != 0.0;
        let leg = take(3);
        self.leg_current = std::array::from_fn(|i| leg[i].clamp(-p.max_current, p.max_current));
        let b = take(2);
        self.buoyancy_error = if b[0].is_finite() {
            b[0].clamp(-p.buoyancy_bound, p.buoyancy_bound)
        } else {
            0.0
        };
        self.filtered_tangent_z = b[1];
        let g = take(5);
        self.governor = Governor {
            delay: g[0].max(0.0),
            engaged: g[1] != 0.0,
            warned: g[2] != 0.0,
            warning_pending: g[3] != 0.0,
        };
        self.thrust_saturated = g[4] != 0.0;
        let phase = take(1)[0];
        self.fit_phase = if (0.0..p.composite_every).contains(&phase) {
            phase.floor()
        } else {
            0.0
        };
    }
}

/// One step of a horizontal current observer (the current observer's and the detector's form,
/// see [`Hold`]): the body-frame sway over the ground minus the estimate's share of it drives
/// the estimate, clamped to `max` per component (non-finite steps are skipped).
/// Returns the innovation (the relative sway the estimate implies, m/s).
fn observe_current(
    estimate: &mut [f64; 3],
    gain: f64,
    max: f64,
    sample: &HoldSample,
    h: f64,
) -> f64 {
    let r = rotation_from_trig(&sample.trig);
    let c = *estimate;
    let body: [f64; 3] = std::array::from_fn(|i| r[0][i] * c[0] + r[1][i] * c[1] + r[2][i] * c[2]);
    // Sway over the ground minus the current's share of it (heave is left out: the trim
    // angle of attack makes the relative heave nonzero); only the horizontal current.
    let err = sample.nu[1] - body[1];
    for k in 0..2 {
        let next = estimate[k] + h * gain * r[k][1] * err;
        if next.is_finite() {
            estimate[k] = next.clamp(-max, max);
        }
    }
    err
}

pub(super) fn flag(b: bool) -> f64 {
    f64::from(u8::from(b))
}

/// `R(φ, θ, ψ)` (body to NED) from `[sin φ, cos φ, sin θ, cos θ, sin ψ, cos ψ]`.
fn rotation_from_trig(trig: &[f64; 6]) -> [[f64; 3]; 3] {
    let [sf, cf, st, ct, sp, cp] = *trig;
    [
        [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
        [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
        [-st, ct * sf, ct * cf],
    ]
}

/// Law 4's reference at mission time `t` (s): the trajectory at the controller's own clock
/// `t − delay`, its time derivatives scaled by the governor's clock rate for the along-track
/// error of `position` (NED, m). Returns the reference and the rate.
///
/// # The bound
/// While the governor is engaged, the clock rate is 0 for `e_a ≥ E_0 + E_1`, so there
/// `ė_a = −v_a ≤ 0` as long as the vehicle moves forward along the track (`v_a ≥ 0`); in
/// discrete time with step `h` the error can overshoot by at most `h U_max` (the reference moves
/// at most `U_max h` in one step). Engaged from an error `e_0`, the along-track error therefore
/// stays below `max(e_0, E_0 + E_1) + h U_max`; it engages as soon as thrust saturates with
/// `e_a > E_0`, so `e_0 ≤ E_0 + h U_max` and the bound is `E_0 + E_1 + h U_max`
/// ([`governor_bound`]).
pub fn governed(
    trajectory: &crate::trajectory::Trajectory,
    hold: &Hold,
    p: &HoldParams,
    t: f64,
    position: [f64; 3],
) -> (crate::trajectory::Reference, f64) {
    let delay = hold.governor.delay;
    let reference = trajectory.reference(if delay > 0.0 { t - delay } else { t });
    let e_a: f64 = (0..3)
        .map(|i| reference.tangent[i] * (reference.position[i] - position[i]))
        .sum();
    let r = hold.governor.rate(p, hold.thrust_saturated, e_a);
    (governed_reference(reference, r), r)
}

/// The along-track error bound of the governor (m) for communication step `h` (s) and the
/// largest reference speed `max_speed` (m/s): `E_0 + E_1 + h U_max` (see [`governed`]).
pub fn governor_bound(p: &HoldParams, h: f64, max_speed: f64) -> f64 {
    p.governor_start + p.governor_width + h * max_speed
}

/// The reference seen through the governor's clock running at rate `r` (the reference is
/// evaluated at the controller's clock; this scales its time derivatives: velocities by `r`,
/// accelerations by `r²`, jerks by `r³`; `ṙ` is neglected).
pub fn governed_reference(
    mut reference: crate::trajectory::Reference,
    r: f64,
) -> crate::trajectory::Reference {
    if r == 1.0 {
        return reference;
    }
    let (r2, r3) = (r * r, r * r * r);
    reference.along_track_speed *= r;
    reference.along_track_accel *= r2;
    for i in 0..3 {
        reference.velocity[i] *= r;
        reference.acceleration[i] *= r2;
        reference.jerk[i] *= r3;
    }
    reference.psi_path_rate *= r;
    reference.theta_path_rate *= r;
    reference.psi_path_accel *= r2;
    reference.theta_path_accel *= r2;
    reference
}
