//! Law 4: adaptive passivity-based control (Slotine and Li 1987; Fossen 2011, §13.4 in the
//! earth-fixed frame) on the actuated subsystem, estimating the hydrodynamic coefficients online.
//!
//! # The law
//! The vehicle in earth-fixed coordinates is `M_η η̈ + C_η η̇ + D_η η̇ + g_η = τ_η`, and every
//! term is linear in the hydrodynamic coefficients `θ` (added mass, drag, lift; see
//! [`ADAPTIVE_COEFFICIENTS`]): for any reference motion `(η̇_r, η̈_r)`
//! `M_η η̈_r + (C_η + D_η) η̇_r + g_η = Y(η, ν, η̇_r, η̈_r) θ + τ_0`, with `τ_0` the rigid-body
//! and restoring part (measured quantities). The build script obtains `Y = ∂τ/∂θ` and `τ_0` by
//! symbolic differentiation of the same equations the plant uses; nothing is derived by hand.
//!
//! With the actuated errors `e = η_a,d − η_a` (along-track, pitch, yaw; see the crate root)
//! and a per-axis `Λ > 0`:
//! - reference velocity `η̇_r,a = η̇_a,d + Λ e`, reference acceleration `η̈_r,a = η̈_a,d + Λ ė`,
//! - sliding variable `s = η̇_a − η̇_r,a = −(ė + Λ e)`,
//! - command `τ_a = S (Y θ̂ + τ_0) − K s`, `K = diag(m_ii k_i)` (`m_ii` the controller's actuated
//!   inertia at cruise), `u_in = B_a⁻¹ τ_a` (while a fin command is beyond its range, the
//!   thrust is solved from the along-track row with the clipped fin:
//!   [`thrust_for_limited_fins`]),
//! - adaptation `θ̂' = Proj(Γ (−(S Y)ᵀ s̄ − σ (θ̂ − θ_0)))`, `Γ = γ diag(θ_0,i²)` (`γ` in 1/J, so
//!   each coefficient's *relative* rate is `γ` times the power its term does along `s`),
//!   `θ_0` the initial model, `s̄ = s` except on a saturated axis (0; by default only the
//!   thrust's, see [`AdaptiveParams::freeze_saturated_fins`]) and inside the dead zone.
//!
//! The 6-vectors fed to `Y` are `η̇_r = η̇_e + Sᵀ (η̇_r,a − S η̇_e)` and `η̈_r = Sᵀ η̈_r,a`; the
//! unactuated directions carry the velocity `η̇_e` at which the law evaluates its model: the
//! measured `η̇` (the textbook form, [`AdaptiveVelocity::Measured`], the default), so
//! `η̇_r = η̇ − Sᵀ s`. [`AdaptiveVelocity::Reference`] evaluates `Y` at the reference motion `ν_d`
//! instead (law 3's desired compensation); on the default mission it loses the path during the
//! low-speed start (the pitch runs away while the stern plane is saturated; seen, not analysed),
//! so it is kept only as an option to study.
//!
//! # Stability argument (ideal case) and what breaks it
//! Fully actuated (`S = I`), `Y` at the measured `ν`, no saturation, σ = 0, no dead zone and
//! continuous time, the closed loop is `M_η ṡ + (C_η + D_η + K) s = Y θ̃` (`θ̃ = θ̂ − θ`). With
//! `V = ½ sᵀ M_η s + ½ θ̃ᵀ Γ⁻¹ θ̃` and `Ṁ_η = C_η + C_ηᵀ` (tested in `model/tests`),
//! `V̇ = −sᵀ (D_η + K) s ≤ 0` whenever `K` dominates the non-dissipative (lift) part of `D_η`:
//! `s → 0` (Barbalat), hence `e → 0`, and `θ̂` stays bounded; it converges to `θ` only under
//! persistent excitation. Projection onto a box `[lo_i, hi_i]` that contains `θ` keeps the
//! argument (with diagonal `Γ` the box projection is the `Γ⁻¹`-metric projection, so it only
//! removes terms with `θ̃ᵀ Γ⁻¹ (·) ≤ 0`). The bounds are *signed*: every estimate keeps the sign
//! of its prior and stays within a factor `bound` of it.
//!
//! The REMUS is underactuated: three inputs (thrust, stern plane, rudder) for six coordinates.
//! The law acts on the actuated subsystem `S (…)`; the unactuated accelerations (sway, heave,
//! roll) enter it through the off-diagonal blocks of `M_η`, as a perturbation that the
//! argument above does not cover, and the cross-track and vertical errors converge only through
//! LOS guidance turning them into pitch and yaw references (integral LOS as in law 3). So the
//! Lyapunov function of the actuated subsystem is not guaranteed to decrease in the mission;
//! what remains is a local robustness argument, and σ-modification (leakage to the prior) and
//! the dead zone keep the estimates from drifting on what the perturbation and noise feed in.
//! Saturation: when an actuator is at a range limit the applied τ is not the commanded one,
//! and that axis' `s` says nothing about `θ̃`, so it is left out of the adaptation (by default
//! only for thrust: a clipped fin's axis keeps adapting, see
//! [`AdaptiveParams::freeze_saturated_fins`]).
//! Coefficients that the actuated subsystem hardly sees (roll terms, `K_pdot`, `K_pp`) are
//! not identifiable here; they stay near their prior.
//!
//! # Holding on a vehicle the law was not derived from
//! The fin lift in `B` multiplies the command the law solves for, so it is estimated as input
//! gains `κ` (thrust, stern plane, rudder; `u = diag(κ̂)⁻¹ B_a⁻¹ τ_a`, each `κ̂` kept in
//! `[1/b_κ, b_κ]`, so positive and never near zero). `κ` and `θ` are identified together by
//! composite adaptation on a filtered prediction error with a forgetting Gram matrix
//! ([`Hold`]): the prediction uses all six accelerations (filtered, from velocity differences),
//! so the unactuated ones are no longer a disturbance there, and the tracking term's rate
//! `γ` can be small (0.05; at 1.0 it drifted the estimates on the paper's path). The fit
//! also estimates the net buoyancy error (an earth-fixed vertical force, which the along-track
//! row sees where the path dives or climbs), which the law then applies. **On by default**
//! ([`AdaptiveParams::DEFAULT`]; the tracking-error law alone is
//! [`AdaptiveParams::TRACKING_ONLY`]). The fit's model has no current, and in a 0.5 m/s beam
//! current (E3) it drove the estimates and input gains where the path was lost (3D RMS 82 m):
//! so a current *detector* (an observer of the horizontal current from the sway over the
//! ground, whose estimate is used for nothing else) freezes the composite fit while it sees a
//! current above `composite_max_current` (or, until it has found it, sway it cannot explain),
//! and the tracking term then adapts at `frozen_gamma` (1, as without composite adaptation).
//! While it is frozen, the detector's current is fed forward: into the regressor's relative
//! velocity and `B_a`, and as the crab angle it needs into the heading reference
//! ([`Hold::law_current`], [`crate::guidance::crab_angle`]). Measurement noise biases the fit
//! too (errors in variables), so a [`NoiseDetector`] freezes it under noise.
//! Numbers in ARCHITECTURE.md ("Law 4"). Optional: a current observer used in the law
//! (off by default, see [`Hold`]) and known actuator lags. While thrust saturates, a speed
//! governor ([`governed`], on by default) holds the reference back, with a derived along-track
//! bound ([`governor_bound`]).

use model::physics::{
    Regressor, ACTUATED_REGRESSOR_PATTERN, ADAPTIVE_COEFFICIENTS, ADAPTIVE_TIES, N_ADAPTIVE,
};
use model::vehicle::{parameter_index, VehicleParams};

mod fit;
mod hold;
mod noise;
pub use hold::*;
pub use noise::*;

/// Which velocity the regressor is evaluated at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdaptiveVelocity {
    /// The reference motion (desired compensation; the default).
    Reference,
    /// The measured velocity (Slotine–Li as printed).
    Measured,
}

/// Gains and adaptation settings of law 4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveParams {
    /// `Λ` per axis `[along, pitch, yaw]` (1/s): the sliding surface `ė + Λ e = 0`.
    pub lambda: [f64; 3],
    /// `k` per axis (1/s): `K = diag(m_ii k_i)`, so an exact model gives the error polynomial
    /// `(p + Λ_i)(p + k_i)` per axis.
    pub k_s: [f64; 3],
    /// Adaptation rate `γ` (1/J): `Γ = γ diag(θ_0,i²)`. Zero switches adaptation off.
    pub gamma: f64,
    /// σ-modification (1/s): leakage of the estimates towards the prior.
    pub sigma: f64,
    /// Dead zone on the sliding variable, `|s_i| / v_i` summed (dimensionless; `v` = 1 m/s along
    /// the track, 0.1 rad/s in pitch and yaw): no adaptation below it.
    pub dead_zone: f64,
    /// Bound factor `b > 1`: each estimate stays between `θ_0 / b` and `θ_0 b` (same sign).
    pub bound: f64,
    pub velocity: AdaptiveVelocity,
    /// Allocation aware of the fin range: 1 (the default) solves the along-track row for the
    /// thrust again with the fins clipped to `±max_fin` whenever a fin command exceeds it, so
    /// the thrust does not cancel the along-track force of a deflection the fins will not
    /// make ([`thrust_for_limited_fins`]); 0 = the plain `B_a⁻¹ τ_a`.
    pub limited_allocation: f64,
    /// 1 = the tracking term does not adapt on a pitch or yaw axis while its fin is at its range
    /// limit (the textbook rule); 0 (the default) = it does, and only a saturated thrust freezes
    /// its (along-track) axis. Projection onto the signed bounds and σ-modification keep the
    /// estimates bounded whatever the signal; on plants whose fins sit at their limit most of
    /// the time the freeze left the pitch and yaw rows unadapted for most of the mission.
    /// While the composite fit is frozen (a current) a clipped fin freezes its axis whatever
    /// this says: the tracking term then adapts at `frozen_gamma` and would wind up.
    pub freeze_saturated_fins: f64,
    /// Input gains, composite adaptation, current, actuator lag and speed governor.
    pub hold: HoldParams,
}

impl AdaptiveParams {
    /// The defaults (a constant, so that tables can take their start values from it).
    pub const DEFAULT: Self = Self {
        // Roots of the AC law's s² + K_D s + K_P (0.4, 0.4 along; 1, 1 in pitch and yaw).
        lambda: [0.4, 1.0, 1.0],
        k_s: [0.4, 1.0, 1.0],
        // The composite term identifies; the tracking term adapts slowly (1.0 drifted the
        // estimates on the paper's path), and at `frozen_gamma` while a current freezes the
        // composite term.
        gamma: 0.05,
        sigma: 1e-3,
        dead_zone: 0.01,
        bound: 4.0,
        velocity: AdaptiveVelocity::Measured,
        limited_allocation: 1.0,
        freeze_saturated_fins: 0.0,
        hold: HoldParams::DEFAULT,
    };

    /// The composite configuration: the filtered prediction error identifies the coefficients,
    /// the input gains and the buoyancy error (`composite_gamma` 0.5), the tracking term adapts
    /// slowly (`γ` 0.05), a current detector freezes the composite term. The default.
    pub const COMPOSITE: Self = Self::DEFAULT;

    /// The tracking-error law alone (the default before composite adaptation held in a
    /// current): `γ` 1, no composite term, input gains and buoyancy fixed.
    pub const TRACKING_ONLY: Self = Self {
        gamma: 1.0,
        hold: HoldParams {
            composite_gamma: 0.0,
            detector_gain: 0.0,
            ..HoldParams::DEFAULT
        },
        ..Self::DEFAULT
    };
}

impl Default for AdaptiveParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Scale of each actuated velocity in the dead-zone test (m/s, rad/s, rad/s).
const DEAD_ZONE_SCALE: [f64; 3] = [1.0, 0.1, 0.1];

/// The estimator: current estimates, prior and bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimator {
    pub theta: [f64; N_ADAPTIVE],
    pub prior: [f64; N_ADAPTIVE],
    pub lower: [f64; N_ADAPTIVE],
    pub upper: [f64; N_ADAPTIVE],
}

/// `θ` of a parameter set, in [`ADAPTIVE_COEFFICIENTS`] order.
pub fn coefficients(params: &VehicleParams) -> [f64; N_ADAPTIVE] {
    let a = params.to_array();
    let t = tables();
    std::array::from_fn(|i| a[t.coefficient[i]])
}

/// `params` with the coefficients replaced by `theta` (tied partners follow).
pub fn with_coefficients(params: &VehicleParams, theta: &[f64; N_ADAPTIVE]) -> VehicleParams {
    let mut a = params.to_array();
    let t = tables();
    for (&i, v) in t.coefficient.iter().zip(theta) {
        a[i] = *v;
    }
    for &(lead, follow) in &t.ties {
        a[follow] = a[lead];
    }
    VehicleParams::from_array(&a)
}

/// Index into `θ` of what the controller's `k`-th estimate output reports
/// (`ADAPTIVE_ESTIMATES[k]`: the coefficients in order, then the tied partners, which report
/// their lead's estimate).
pub fn estimate_source(k: usize) -> Option<usize> {
    tables().estimate_source.get(k).copied()
}

/// Number of tied coefficient pairs.
const N_TIES: usize = ADAPTIVE_TIES.len();

/// Parameter indices of the names above, resolved once (the names are looked up by string).
/// Fixed-size arrays: `Copy` data that owns no heap, so an unloaded unit leaves nothing
/// behind (`model::process`).
#[derive(Clone, Copy)]
struct Tables {
    /// Parameter index of each estimated coefficient.
    coefficient: [usize; N_ADAPTIVE],
    /// `(lead, follow)` parameter indices of the tied pairs.
    ties: [(usize, usize); N_TIES],
    /// For each estimate output, its index into `θ`.
    estimate_source: [usize; N_ADAPTIVE + N_TIES],
}

fn tables() -> &'static Tables {
    static TABLES: model::process::ProcessConstant<Tables> = model::process::ProcessConstant::new();
    TABLES.get_or_init(|| {
        let index = |name: &str| parameter_index(name).expect("adaptive names are parameters");
        let theta_index = |name: &str| {
            ADAPTIVE_COEFFICIENTS
                .iter()
                .position(|c| *c == name)
                .expect("a tie's lead is estimated")
        };
        Tables {
            coefficient: std::array::from_fn(|i| index(ADAPTIVE_COEFFICIENTS[i])),
            ties: std::array::from_fn(|k| {
                let (lead, follow) = ADAPTIVE_TIES[k];
                (index(lead), index(follow))
            }),
            // The coefficients in order, then each tie's lead.
            estimate_source: std::array::from_fn(|k| match k.checked_sub(N_ADAPTIVE) {
                None => k,
                Some(tie) => theta_index(ADAPTIVE_TIES[tie].0),
            }),
        }
    })
}

impl Estimator {
    /// Starts at the prior `θ_0` with bounds `θ_0 / b … θ_0 b` (ordered by sign).
    pub fn new(prior: [f64; N_ADAPTIVE], bound: f64) -> Self {
        let lower = std::array::from_fn(|i| (prior[i] / bound).min(prior[i] * bound));
        let upper = std::array::from_fn(|i| (prior[i] / bound).max(prior[i] * bound));
        Self {
            theta: prior,
            prior,
            lower,
            upper,
        }
    }

    /// `Γ_ii = γ θ_0,i²`.
    pub fn gain(&self, gamma: f64, i: usize) -> f64 {
        gamma * self.prior[i] * self.prior[i]
    }

    /// The projected adaptation rate `θ̂'` for a selected regressor `y_sel` (`k × N`,
    /// row-major) and sliding variable `s` (`k`): components that would leave the box at a
    /// bound are zeroed (the continuous-time projection).
    pub fn rate(&self, y_sel: &[f64], s: &[f64], gamma: f64, sigma: f64) -> [f64; N_ADAPTIVE] {
        let k = s.len();
        debug_assert_eq!(y_sel.len(), k * N_ADAPTIVE);
        // `(S Y)ᵀ s` per coefficient, the rows in order; law 4's three actuated rows with the
        // row count known (the same sums, unrolled).
        let mut ys = [0.0; N_ADAPTIVE];
        match <&[f64; 3 * N_ADAPTIVE]>::try_from(y_sel)
            .ok()
            .zip(<&[f64; 3]>::try_from(s).ok())
        {
            Some((y, s)) => {
                let (y0, rest) = y.split_at(N_ADAPTIVE);
                let (y1, y2) = rest.split_at(N_ADAPTIVE);
                for i in 0..N_ADAPTIVE {
                    ys[i] = y0[i] * s[0] + y1[i] * s[1] + y2[i] * s[2];
                }
            }
            None => {
                for (i, v) in ys.iter_mut().enumerate() {
                    *v = (0..k).map(|r| y_sel[r * N_ADAPTIVE + i] * s[r]).sum();
                }
            }
        }
        let mut raw = [0.0; N_ADAPTIVE];
        for i in 0..N_ADAPTIVE {
            raw[i] = self.gain(gamma, i) * (-ys[i]) - sigma * (self.theta[i] - self.prior[i]);
        }
        self.rate_projected(&raw)
    }

    /// `rate` with the components that would leave the box at a bound zeroed (non-finite ones
    /// too).
    pub fn rate_projected(&self, rate: &[f64; N_ADAPTIVE]) -> [f64; N_ADAPTIVE] {
        let mut out = [0.0; N_ADAPTIVE];
        // Without short-circuits, so that the loop is branch-free (the same selections).
        for i in 0..N_ADAPTIVE {
            let raw = rate[i];
            let at_lower = (self.theta[i] <= self.lower[i]) & (raw < 0.0);
            let at_upper = (self.theta[i] >= self.upper[i]) & (raw > 0.0);
            out[i] = if at_lower | at_upper | !raw.is_finite() {
                0.0
            } else {
                raw
            };
        }
        out
    }

    /// One explicit Euler step of length `h` (s), then clamps into the box (so the estimates
    /// stay inside for any input, including non-finite rates, which are skipped).
    pub fn step(&mut self, rate: &[f64; N_ADAPTIVE], h: f64) {
        for i in 0..N_ADAPTIVE {
            let next = self.theta[i] + h * rate[i];
            if next.is_finite() {
                self.theta[i] = next.clamp(self.lower[i], self.upper[i]);
            }
        }
    }

    /// `Y θ̂ + τ_0` (6-vector).
    pub fn force(&self, r: &Regressor) -> [f64; 6] {
        std::array::from_fn(|row| {
            r.tau_known[row]
                + (0..N_ADAPTIVE)
                    .map(|i| r.y[row * N_ADAPTIVE + i] * self.theta[i])
                    .sum::<f64>()
        })
    }
}

/// The command `[thrust, stern plane, rudder]` of `B_a diag(κ̂) u = τ_a` (`b_a` row-major, rows
/// along-track, pitch, yaw; columns thrust, stern plane, rudder) when the fins will be clipped
/// to `±max_fin`: `raw` (the unlimited solution) with the thrust solved from the along-track
/// row with the clipped fins (the fin commands are returned unclipped, so the actuator limits
/// clip them and report the saturation that freezes the adaptation of that axis),
/// `u_0 = (τ_0 − b_01 κ̂_1 ū_1 − b_02 κ̂_2 ū_2) / (b_00 κ̂_0)`.
///
/// Off the path's vertical plane the fins' lift has a component along the track (the stern
/// plane's `Z` force times `sin θ` relative to the tangent), and `B_a⁻¹` makes the thrust
/// cancel it. When a fin command beyond the range is clipped, the thrust still cancels the
/// force of the deflection that was asked for, not of the one made: the along-track force is
/// wrong by `b_01 κ̂_1 (u_1 − ū_1)`, which at a pitch of 25° and a stern command of a few times
/// its range is several newtons, and the thrust swings between its limits with the pitch.
/// With the clipped fins the along-track row is met exactly (as far as thrust allows); the
/// pitch and yaw rows cannot be met while their fin is clipped anyway. `raw` is returned
/// unchanged when no fin is beyond its range or the thrust's coefficient is not usable.
pub fn thrust_for_limited_fins(
    b_a: &[f64; 9],
    gains: &[f64; 3],
    tau_along: f64,
    raw: [f64; 3],
    max_fin: f64,
) -> [f64; 3] {
    let fins = [
        raw[1].clamp(-max_fin, max_fin),
        raw[2].clamp(-max_fin, max_fin),
    ];
    if fins == [raw[1], raw[2]] {
        return raw;
    }
    let thrust_coefficient = b_a[0] * gains[0];
    let thrust = (tau_along - b_a[1] * gains[1] * fins[0] - b_a[2] * gains[2] * fins[1])
        / thrust_coefficient;
    if thrust_coefficient.abs() < 1e-9 || !thrust.is_finite() {
        return raw;
    }
    // The fin commands stay as asked: the limits clip them and report the saturation.
    [thrust, raw[1], raw[2]]
}

/// The sliding variable actually used for adaptation: zero on saturated axes, all zero inside
/// the dead zone.
pub fn adaptation_signal(s: [f64; 3], saturated: [bool; 3], dead_zone: f64) -> [f64; 3] {
    let size: f64 = (0..3).map(|i| s[i].abs() / DEAD_ZONE_SCALE[i]).sum();
    if size.is_nan() || size <= dead_zone {
        return [0.0; 3];
    }
    std::array::from_fn(|i| if saturated[i] { 0.0 } else { s[i] })
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::physics::ADAPTIVE_ESTIMATES;

    /// Each estimate output reports the value the estimated model holds for its parameter.
    #[test]
    fn estimate_outputs_read_the_estimated_model() {
        let params = VehicleParams::remus100();
        let theta: [f64; N_ADAPTIVE] = std::array::from_fn(|i| 100.0 + i as f64);
        let model = with_coefficients(&params, &theta).to_array();
        assert_eq!(
            (0..ADAPTIVE_ESTIMATES.len())
                .filter_map(estimate_source)
                .count(),
            ADAPTIVE_ESTIMATES.len()
        );
        for (k, (name, param, _)) in ADAPTIVE_ESTIMATES.iter().enumerate() {
            let j = estimate_source(k).unwrap();
            assert_eq!(model[*param], theta[j], "{name}");
        }
        assert_eq!(estimate_source(ADAPTIVE_ESTIMATES.len()), None);
        assert_eq!(coefficients(&with_coefficients(&params, &theta)), theta);
    }
}
