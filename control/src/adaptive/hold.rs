//! Holding on a vehicle the law was not derived from: input gains, composite adaptation on a
//! filtered prediction error with a forgetting Gram matrix, the current, the actuator lag model
//! and the speed governor. Everything here is law 4's; the other laws never call it.

use super::*;

/// Input gains estimated beside `θ`: thrust, stern plane, rudder (the multipliers `κ` of the
/// columns of the controller's `B_a`; 1 = the controller's model).
pub const N_INPUT_GAINS: usize = 3;

/// Length of the composite parameter vector
/// `φ = [θ_i / θ_0,i …, κ_thrust, κ_stern, κ_rudder, ΔB / B_s]`: the coefficients, the input
/// gains and the net buoyancy error `ΔB` (N) in units of [`BUOYANCY_SCALE`].
pub const N_COMPOSITE: usize = N_ADAPTIVE + N_INPUT_GAINS + 1;

/// Index of the buoyancy error in `φ`.
const BUOYANCY: usize = N_ADAPTIVE + N_INPUT_GAINS;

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
    /// The fit's regressor and its filtered acceleration are built from the measured velocity,
    /// so noise enters both sides of `W φ = y` (errors in variables) and biases the fit: with
    /// E4's noise the added masses went to their lower bounds.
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
/// first-order filter `F = λ_f / (s + λ_f)`; `F[Y_M η̈] ≈ Y_M F[η̈]` (exact while the attitude is
/// constant over `1/λ_f`) and `F[η̈]` is the filtered difference quotient of the measured `η̇`,
/// so no acceleration is measured and noise is attenuated by the filter. In `φ`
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
    filtered_accel: [f64; 6],
    last_eta_dot: Option<(f64, [f64; 6])>,
    /// The last sample's velocity regressor `Y(η, ν_r, J ν_r, 0)`, its `τ_0` and `B_a`: the
    /// filters take the mean of two samples, centred where the difference quotient is.
    last_y: Box<[f64; 3 * N_ADAPTIVE]>,
    last_known: [f64; 3],
    last_b: [f64; 9],
    /// `G`: its upper triangle in [`GramPlan`]'s storage order (row-major, rows of
    /// `GRAM_STRIDE`; the lower triangle and the padding unused), and `c`.
    gram: Box<[f64; GRAM_STORE]>,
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
}

/// Where the composite fit's `W` and `G` can be non-zero, and the order `G` is stored in.
///
/// The generated regressor's structural zeros (`ACTUATED_REGRESSOR_PATTERN`) are zero in
/// every row of `W` they are in (the filters start at zero and only ever add regressor
/// values), so `G_ij` is zero wherever no row can be non-zero in both columns `i` and `j`
/// (along-track-only drag and lift against the moment coefficients: a quarter of `G`). The
/// columns of `φ` are stored grouped by the rows they can be non-zero in (their "row mask":
/// along-track only, all three rows, pitch and yaw, yaw only), so that in each row of `G` the
/// entries from the diagonal on that can be non-zero are one contiguous run: only those runs of
/// the upper triangle are updated, and `G φ` is formed from the entries that can be non-zero.
/// Each number is computed as the dense computation does (the left-out terms are exact zeros),
/// so the law's results are the same to the bit.
struct GramPlan {
    /// The columns of `φ` in storage order.
    order: [usize; N_COMPOSITE],
    /// Storage position of each column of `φ`.
    position: [usize; N_COMPOSITE],
    /// For each storage row, the end of its run (the run starts at the diagonal; an empty run
    /// for a column in no row of `W`).
    end: [usize; N_COMPOSITE],
    /// For each column `i` of `φ`, the columns `j` with `G_ij` possibly non-zero (ascending),
    /// where `G_ij` is stored, and how many.
    columns: [[u8; N_COMPOSITE]; N_COMPOSITE],
    storage: [[u16; N_COMPOSITE]; N_COMPOSITE],
    n_columns: [u8; N_COMPOSITE],
}

/// Bit `r` set: row `r` of `W` may be non-zero in column `i` of `φ` (the input gains in every
/// row, the buoyancy error in the along-track row).
const fn row_mask(i: usize) -> u8 {
    if i < N_ADAPTIVE {
        let mut mask = 0;
        let mut r = 0;
        while r < 3 {
            if ACTUATED_REGRESSOR_PATTERN[r].as_bytes()[i] == b'x' {
                mask |= 1 << r;
            }
            r += 1;
        }
        mask
    } else if i < BUOYANCY {
        0b111
    } else {
        0b001
    }
}

impl GramPlan {
    /// The storage order of the row masks: each row's masks next to each other as far as three
    /// rows allow (the masks there are today, along-track only, all, pitch and yaw, and yaw
    /// only, come out as one run per row), and the columns in no row last.
    const MASK_ORDER: [u8; 8] = [0b001, 0b011, 0b101, 0b111, 0b110, 0b010, 0b100, 0];

    const fn new() -> Self {
        let mut order = [0; N_COMPOSITE];
        let mut position = [0; N_COMPOSITE];
        let mut k = 0;
        let mut m = 0;
        while m < 8 {
            let mut i = 0;
            while i < N_COMPOSITE {
                if row_mask(i) == Self::MASK_ORDER[m] {
                    order[k] = i;
                    position[i] = k;
                    k += 1;
                }
                i += 1;
            }
            m += 1;
        }
        // The run of a row ends after the last column it shares a row with (entries inside
        // the run that cannot be non-zero are computed as the exact zeros they are).
        let mut end = [0; N_COMPOSITE];
        let mut a = 0;
        while a < N_COMPOSITE {
            let mut b = a;
            while b < N_COMPOSITE {
                if row_mask(order[a]) & row_mask(order[b]) != 0 {
                    end[a] = b + 1;
                }
                b += 1;
            }
            a += 1;
        }
        let mut columns = [[0; N_COMPOSITE]; N_COMPOSITE];
        let mut storage = [[0; N_COMPOSITE]; N_COMPOSITE];
        let mut n_columns = [0; N_COMPOSITE];
        let mut i = 0;
        while i < N_COMPOSITE {
            let mut j = 0;
            while j < N_COMPOSITE {
                if row_mask(i) & row_mask(j) != 0 {
                    let (a, b) = (position[i], position[j]);
                    let (a, b) = if a < b { (a, b) } else { (b, a) };
                    let k = n_columns[i] as usize;
                    columns[i][k] = j as u8;
                    storage[i][k] = (a * GRAM_STRIDE + b) as u16;
                    n_columns[i] += 1;
                }
                j += 1;
            }
            i += 1;
        }
        Self {
            order,
            position,
            end,
            columns,
            storage,
            n_columns,
        }
    }

    /// Whether `G_ij` (columns of `φ`) can be non-zero.
    fn coupled(i: usize, j: usize) -> bool {
        row_mask(i) & row_mask(j) != 0
    }

    /// Index of `G_ij` (columns of `φ`) in the storage: its upper triangle in storage order.
    fn index(&self, i: usize, j: usize) -> usize {
        let (a, b) = (self.position[i], self.position[j]);
        a.min(b) * GRAM_STRIDE + a.max(b)
    }

    /// `G ← forget G + h Wᵀ W` on the runs (`w` in storage order): each entry as the dense
    /// update computes it (`forget G_ij + h Σ_r w_ri w_rj`, the rows in order), so the same
    /// numbers.
    fn update(
        &self,
        gram: &mut [f64; GRAM_STORE],
        w: &[[f64; N_COMPOSITE]; 3],
        forget: f64,
        h: f64,
    ) {
        let (n, s) = (N_COMPOSITE, GRAM_STRIDE);
        let [w0, w1, w2] = w;
        for i in 0..n {
            let end = self.end[i];
            if end <= i {
                continue;
            }
            let row = &mut gram[i * s + i..i * s + end];
            let len = row.len();
            let (a0, a1, a2) = (w0[i], w1[i], w2[i]);
            let (w0, w1, w2) = (&w0[i..i + len], &w1[i..i + len], &w2[i..i + len]);
            for k in 0..len {
                row[k] = forget * row[k] + h * (a0 * w0[k] + a1 * w1[k] + a2 * w2[k]);
            }
        }
    }

    /// `(G φ)_i` (columns of `φ`, `phi` in that order): the dense row sum in column order with
    /// the structural zeros left out (each an exact zero there), so the same number.
    fn product_row(&self, gram: &[f64; GRAM_STORE], phi: &[f64; 32], i: usize) -> f64 {
        let (columns, at) = (&self.columns[i], &self.storage[i]);
        let mut sum = -0.0;
        // The masks change no index (all are in range by construction); they let the
        // compiler drop the bounds checks of this loop.
        for (&j, &k) in columns.iter().zip(at).take(usize::from(self.n_columns[i])) {
            sum += gram[usize::from(k) & (GRAM_STORE - 1)] * phi[usize::from(j) & 31];
        }
        sum
    }
}

/// Row stride and size of `G`'s storage (rows padded to a power of two).
const GRAM_STRIDE: usize = 32;
const GRAM_STORE: usize = GRAM_STRIDE * GRAM_STRIDE;
const _: () = assert!(N_COMPOSITE <= GRAM_STRIDE);

/// The storage order of `G` (see [`GramPlan`]).
static PLAN: GramPlan = GramPlan::new();

/// Length of [`Hold::dynamic_state`].
pub const HOLD_STATE_LEN: usize = N_INPUT_GAINS
    + 3 * N_ADAPTIVE
    + 3
    + 9
    + 6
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
    + 5;

impl Hold {
    pub fn new(params: &HoldParams) -> Self {
        Self {
            gains: InputGains::new(params.gain_bound),
            filtered_y: Box::new([0.0; 3 * N_ADAPTIVE]),
            filtered_known: [0.0; 3],
            filtered_input: [0.0; 9],
            filtered_accel: [0.0; 6],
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
        // The linear part is filtered in body axes: in a steady turn the earth-fixed
        // acceleration rotates with the vehicle and its filtered value would lag by the angle
        // ω/λ_f, while in body axes it is constant (and `S M_η` rotates with the vehicle too).
        let rot = rotation_from_trig(trig);
        let body: [f64; 3] = std::array::from_fn(|i| {
            rot[0][i] * quotient[0] + rot[1][i] * quotient[1] + rot[2][i] * quotient[2]
        });
        let input = [
            body[0],
            body[1],
            body[2],
            quotient[3],
            quotient[4],
            quotient[5],
        ];
        let filtered: [f64; 6] =
            std::array::from_fn(|i| d * self.filtered_accel[i] + (1.0 - d) * input[i]);
        let mut accel = filtered;
        for (i, a) in accel.iter_mut().take(3).enumerate() {
            *a = rot[i][0] * filtered[0] + rot[i][1] * filtered[1] + rot[i][2] * filtered[2];
        }
        let z1 = model.adaptive_regressor_actuated_unchecked(
            trig,
            &nu_r,
            &eta_dot_r,
            &[0.0; 6],
            &sample.tangent,
        )?;
        let z2 = model.adaptive_regressor_actuated_unchecked(
            trig,
            &nu_r,
            &eta_dot_r,
            &accel,
            &sample.tangent,
        )?;
        let surge = nu_r[0];
        let b_a = model.actuated_input_matrix_unchecked(trig, &sample.tangent, surge)?;
        if first {
            self.last_y.copy_from_slice(&z1.y);
            self.last_known = z1.tau_known;
            self.last_b = b_a;
        }
        // Filters of the means over the last step (centred as the difference quotient is).
        for ((f, x), x0) in self
            .filtered_y
            .iter_mut()
            .zip(&z1.y)
            .zip(self.last_y.iter())
        {
            *f = d * *f + (1.0 - d) * 0.5 * (x + x0);
        }
        for r in 0..3 {
            let known = 0.5 * (z1.tau_known[r] + self.last_known[r]);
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
        self.filtered_accel = filtered;
        self.filtered_tangent_z = d * self.filtered_tangent_z + (1.0 - d) * sample.tangent[2];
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
                    w[r][at[i]] = scale * (self.filtered_y[k] + z2.y[k] - z1.y[k]) * prior[i];
                }
            }
            for c in 0..N_INPUT_GAINS {
                w[r][at[N_ADAPTIVE + c]] = -scale * self.filtered_input[3 * r + c];
            }
            y[r] = -scale * (self.filtered_known[r] + z2.tau_known[r] - z1.tau_known[r]);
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
        let forget = (-h / p.memory).exp();
        let n = N_COMPOSITE;
        for (k, &i) in PLAN.order.iter().enumerate() {
            let wi = [w[0][k], w[1][k], w[2][k]];
            self.cross[i] =
                forget * self.cross[i] + h * (wi[0] * y[0] + wi[1] * y[1] + wi[2] * y[2]);
        }
        PLAN.update(&mut self.gram, &w, forget, h);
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
        let diagonal = |i: usize| self.gram[at[i] * (GRAM_STRIDE + 1)];
        let trace: f64 = (0..n).map(diagonal).sum();
        let floor = p.excitation_floor * trace / n as f64 + f64::MIN_POSITIVE;
        let rate: [f64; N_COMPOSITE] = std::array::from_fn(|i| {
            let residual = PLAN.product_row(&self.gram, &phi, i) - self.cross[i];
            -p.composite_gamma * residual / diagonal(i).max(floor)
        });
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
    /// (`F[Y]` 3×N, `F[τ_0]`, `F[S B_a diag(u)]` 3×3, `F[η̈]`), the last sample
    /// `(has, time, η̇ 6)` with its `Y` (3×N), `τ_0` and `B_a` (3×3), the upper triangle of `G` and `c`, the modelled applied inputs
    /// `(has, thrust, stern, rudder)`, the current, the detected current (3) and whether it
    /// freezes the composite adaptation, the leg current (3), the buoyancy error and the filtered tangent slope, and
    /// the governor `(delay, engaged, warned, warning pending, last thrust saturation)`.
    pub fn dynamic_state(&self, v: &mut Vec<f64>) {
        let start = v.len();
        v.extend_from_slice(&self.gains.gain);
        v.extend_from_slice(&self.filtered_y[..]);
        v.extend_from_slice(&self.filtered_known);
        v.extend_from_slice(&self.filtered_input);
        v.extend_from_slice(&self.filtered_accel);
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
        self.filtered_accel.copy_from_slice(take(6));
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The Gram matrix updated and multiplied on the entries that can be non-zero equals the
    /// dense computation to the bit, for random rows `W` with the regressor's structural zeros
    /// (and random `G` there), over many steps; its saved upper triangle restores it.
    #[test]
    fn sparse_gram_equals_the_dense_one_bit_for_bit() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
        let n = N_COMPOSITE;
        let mut hold = Hold::new(&HoldParams::DEFAULT);
        let mut dense = vec![0.0; n * n];
        let (forget, h) = ((-0.02f64 / 20.0).exp(), 0.02);
        let mut coupled = 0;
        for step in 0..200 {
            // Rows of W in the order of φ, zero where the mask says so.
            let w: [[f64; N_COMPOSITE]; 3] = std::array::from_fn(|r| {
                std::array::from_fn(|i| {
                    if row_mask(i) & (1 << r) != 0 {
                        rng.gen_range(-3.0..3.0)
                    } else {
                        0.0
                    }
                })
            });
            for i in 0..n {
                for j in 0..n {
                    let sum = w[0][i] * w[0][j] + w[1][i] * w[1][j] + w[2][i] * w[2][j];
                    dense[i * n + j] = forget * dense[i * n + j] + h * sum;
                }
            }
            let stored: [[f64; N_COMPOSITE]; 3] =
                std::array::from_fn(|r| std::array::from_fn(|k| w[r][PLAN.order[k]]));
            PLAN.update(&mut hold.gram, &stored, forget, h);
            let g = hold.gram();
            for k in 0..n * n {
                assert_eq!(g[k].to_bits(), dense[k].to_bits(), "step {step}, entry {k}");
            }
            let phi: [f64; 32] =
                std::array::from_fn(|i| if i < n { rng.gen_range(-2.0..2.0) } else { 0.0 });
            for i in 0..n {
                let want: f64 = (0..n).map(|j| dense[i * n + j] * phi[j]).sum();
                let got = PLAN.product_row(&hold.gram, &phi, i);
                assert_eq!(got.to_bits(), want.to_bits(), "step {step}, (G φ)_{i}");
            }
            coupled = (0..n * n).filter(|&k| dense[k] != 0.0).count();
        }
        // The structural zeros are there (else this checks nothing sparse) and the rest fills.
        assert!(
            coupled < n * n && coupled > n * n / 2,
            "{coupled} non-zero entries"
        );
        // Saved and restored through the dynamic state (the upper triangle in φ's order).
        let mut v = Vec::new();
        hold.dynamic_state(&mut v);
        let mut back = Hold::new(&HoldParams::DEFAULT);
        back.set_dynamic_state(&HoldParams::DEFAULT, &v);
        assert_eq!(back.gram(), hold.gram());
    }
}
