//! Law 4: adaptive passivity-based control (Slotine–Li) of the actuated subsystem, estimating
//! the hydrodynamic coefficients online from a regressor the build script generates; integral
//! LOS on the shared path reference, as law 3. The law, its stability argument and what
//! underactuation does to it are in [`crate::adaptive`] (with the estimator).

use nalgebra::{Vector3, Vector6};

use model::physics::{index, kinematics, ActuatedRegressor, Vehicle, N_ADAPTIVE};

use super::ac::path_diagnostics;
use super::actuated::{desired_body_velocity, mat6, selection, solve3};
use super::tracking::{self, PathTracking};
use super::{ControlLaw, LawOutput, Measured, Setup};
use crate::adaptive::{
    adaptation_signal, coefficients, governed, thrust_for_limited_fins, AdaptiveParams,
    AdaptiveVelocity, Estimator, Hold, HoldSample, NoiseDetector, HOLD_STATE_LEN,
    NOISE_STATE_LEN,
};
use crate::guidance::{crab_angle, wrap_to_pi};
use crate::{ControlError, ControllerParams};

/// Law 4's state: integral-LOS path tracking, the estimator, the input gains, composite
/// adaptation, current estimate and speed governor ([`Hold`]), and what the last output left
/// for the updates.
#[derive(Debug, Clone)]
pub struct Adaptive {
    tracking: PathTracking,
    params: AdaptiveParams,
    estimator: Estimator,
    hold: Hold,
    /// What the composite update, the current observer and the governor need from the last
    /// output (its command after the limits is filled in by [`ControlLaw::applied`]).
    sample: HoldSample,
    /// The controller's own model (the composite update evaluates its regressor).
    model: Vehicle,
    /// `K = diag(m_ii k_i)` (N·s/m, N·m·s/rad).
    k: [f64; 3],
    /// `S Y` and `τ_0,a` of the last output, and where the next output evaluates them (swapped
    /// in when it succeeds, so a failed output leaves the last one's).
    reg: Box<ActuatedRegressor>,
    next_reg: Box<ActuatedRegressor>,
    /// The sliding variable `s` of the last output.
    sliding: [f64; 3],
    /// Measurement noise, which freezes the composite fit ([`NoiseDetector`]).
    noise: NoiseDetector,
}

impl ControlLaw for Adaptive {
    const MODEL_BASED: bool = true;

    fn validate(params: &ControllerParams) -> Result<(), ControlError> {
        let a = &params.adaptive;
        let positive = crate::require_positive;
        for i in 0..3 {
            positive("adapt_lambda", a.lambda[i])?;
            positive("adapt_k", a.k_s[i])?;
        }
        for (name, v) in [
            ("adapt_gamma", a.gamma),
            ("adapt_sigma", a.sigma),
            ("adapt_dead_zone", a.dead_zone),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ControlError::BadParameter {
                    name,
                    value: v,
                    requirement: "must be finite and >= 0",
                });
            }
        }
        for (name, v) in [
            ("adapt_limited_allocation", a.limited_allocation),
            ("adapt_freeze_saturated_fins", a.freeze_saturated_fins),
        ] {
            if !(v == 0.0 || v == 1.0) {
                return Err(ControlError::BadParameter {
                    name,
                    value: v,
                    requirement: "must be 0 (off) or 1 (on)",
                });
            }
        }
        if !(a.bound.is_finite() && a.bound > 1.0) {
            return Err(ControlError::BadParameter {
                name: "adapt_bound",
                value: a.bound,
                requirement: "must be finite and > 1",
            });
        }
        a.hold
            .check()
            .map_err(|(name, value, requirement)| ControlError::BadParameter {
                name,
                value,
                requirement,
            })
    }

    fn new(setup: &Setup<'_>) -> Result<Self, ControlError> {
        let p = setup.params;
        let tracking = PathTracking::new(p.los, p.ilos_gain)?;
        // K = diag(m_ii k_i) from the controller's own actuated inertia, level along north.
        let ef = setup.model.earth_fixed(
            &[0.0; 6],
            &[setup.design_speed(), 0.0, 0.0, 0.0, 0.0, 0.0],
        )?;
        let s_level = selection(&[1.0, 0.0, 0.0]);
        let m_a = s_level * mat6(&ef.m_eta) * s_level.transpose();
        Ok(Self {
            tracking,
            params: p.adaptive,
            estimator: Estimator::new(coefficients(setup.model_params), p.adaptive.bound),
            hold: Hold::new(&p.adaptive.hold),
            sample: HoldSample {
                time: 0.0,
                trig: [0.0; 6],
                nu: [0.0; 6],
                eta_dot: [0.0; 6],
                tangent: [1.0, 0.0, 0.0],
                command: [0.0; 3],
                thrust_saturated: false,
                along_track_error: 0.0,
                clock_rate: 1.0,
            },
            model: setup.model.clone(),
            k: std::array::from_fn(|i| m_a[(i, i)] * p.adaptive.k_s[i]),
            reg: Box::new(ActuatedRegressor {
                y: [0.0; 3 * N_ADAPTIVE],
                tau_known: [0.0; 3],
            }),
            next_reg: Box::new(ActuatedRegressor {
                y: [0.0; 3 * N_ADAPTIVE],
                tau_known: [0.0; 3],
            }),
            sliding: [0.0; 3],
            noise: NoiseDetector::default(),
        })
    }

    #[inline]
    fn output(&mut self, m: &Measured<'_>) -> Result<LawOutput, ControlError> {
        // The reference runs on the law's own clock (the speed governor).
        let position = [m.x[index::X], m.x[index::Y], m.x[index::Z]];
        let (reference, clock_rate) =
            governed(m.trajectory, &self.hold, &self.params.hold, m.t, position);
        let mut tracked = self.tracking.errors_at(m, reference);
        // The current the law compensates (zero unless the detector sees one, or the observer
        // is on): the crab angle it needs is fed forward into the heading reference.
        let current = self.hold.law_current(&self.params.hold, reference.along_track_speed);
        if current[0] != 0.0 || current[1] != 0.0 {
            let [beta, beta_rate, beta_accel] =
                crab_angle(&tracked.reference, current, self.params.hold.max_crab);
            tracked.att.psi += beta;
            tracked.att.psi_rate += beta_rate;
            tracked.att.psi_accel += beta_accel;
            tracked.e[2] = wrap_to_pi(tracked.att.psi - m.x[index::PSI]);
            tracked.e_dot[2] = tracked.att.psi_rate - m.eta_dot[5];
            tracked.accel_d[2] = tracked.att.psi_accel;
        }
        let (e, e_dot, accel_d) = (tracked.e, tracked.e_dot, tracked.accel_d);
        let tangent = tracked.reference.tangent;
        // The hydrodynamics see the velocity through the current.
        let nu_r = Hold::relative_velocity_in(&current, &m.trig, &m.nu);
        let b_surge = nu_r[0].max(m.params.speed_floor);
        let b_a = m
            .model
            .actuated_input_matrix_unchecked(&m.trig, &tangent, b_surge)?;
        let a = &self.params;
        let eta_dot_v = Vector6::from_column_slice(&m.eta_dot);
        let (nu_e, eta_dot_e) = match a.velocity {
            AdaptiveVelocity::Reference => {
                let nu_d = desired_body_velocity(
                    &m.trig,
                    tracked.reference.along_track_speed,
                    &tracked.att,
                );
                (nu_d, Vector6::from_column_slice(&kinematics(&m.eta, &nu_d)?))
            }
            AdaptiveVelocity::Measured => (nu_r, eta_dot_v),
        };
        let s = selection(&tangent);
        let measured_a = s * eta_dot_v;
        let v_ra = Vector3::from_fn(|i, _| measured_a[i] + e_dot[i] + a.lambda[i] * e[i]);
        let a_ra = Vector3::from_fn(|i, _| accel_d[i] + a.lambda[i] * e_dot[i]);
        let sliding = measured_a - v_ra;
        let mut eta_dot_r = eta_dot_e + s.transpose() * (v_ra - s * eta_dot_e);
        // Through the water: minus the estimated current (zero without one).
        for i in 0..3 {
            eta_dot_r[i] -= current[i];
        }
        let eta_ddot_r = s.transpose() * a_ra;
        m.model.adaptive_regressor_actuated_into(
            &m.trig,
            &nu_e,
            &std::array::from_fn(|i| eta_dot_r[i]),
            &std::array::from_fn(|i| eta_ddot_r[i]),
            &tangent,
            &mut self.next_reg,
        )?;
        let reg = &*self.next_reg;
        // S τ = Y_a θ + τ_0,a (the regressor comes selected by S).
        let theta = &self.estimator.theta;
        // The estimated buoyancy error is an earth-fixed vertical force: along-track row only.
        let buoyancy = [self.hold.buoyancy_error * tangent[2], 0.0, 0.0];
        let force = Vector3::from_fn(|r, _| {
            buoyancy[r]
                + reg.tau_known[r]
                + (0..N_ADAPTIVE)
                    .map(|i| reg.y[r * N_ADAPTIVE + i] * theta[i])
                    .sum::<f64>()
        });
        // The regressor of this output is the one the next advance adapts with.
        std::mem::swap(&mut self.reg, &mut self.next_reg);
        let sl = [sliding[0], sliding[1], sliding[2]];
        self.sliding = sl;
        let tau_a = force - Vector3::from_fn(|i, _| self.k[i] * sl[i]);
        let mut raw = solve3(&b_a, &tau_a).ok_or(ControlError::SingularInputMatrix)?;
        // u = diag(κ̂)⁻¹ B_a⁻¹ τ_a: the estimated input gains (≥ 1/b_κ > 0).
        for i in 0..3 {
            raw[i] /= self.hold.gains.gain[i];
        }
        let raw = [raw[0], raw[1], raw[2]];
        let raw = if a.limited_allocation > 0.0 {
            thrust_for_limited_fins(
                &b_a,
                &self.hold.gains.gain,
                tau_a[0],
                raw,
                m.params.limits.max_fin,
            )
        } else {
            raw
        };
        self.sample = HoldSample {
            time: m.t,
            trig: m.trig,
            nu: m.nu,
            eta_dot: m.eta_dot,
            tangent,
            command: [0.0; 3],
            thrust_saturated: false,
            along_track_error: e[0],
            clock_rate,
        };
        Ok(LawOutput {
            raw,
            diagnostics: path_diagnostics(&tracked, [0.0; 3]),
        })
    }

    fn applied(&mut self, command: [f64; 3], saturated: [bool; 3]) {
        self.sample.command = command;
        self.sample.thrust_saturated = saturated[0];
    }

    fn advance(&mut self, h: f64, saturated: [bool; 3]) -> Result<(), ControlError> {
        self.tracking.advance(h);
        let a = &self.params;
        // A clipped fin freezes its axis if asked to, or while the composite fit is frozen (a
        // current): the tracking term then adapts at `frozen_gamma`, 20 times its usual rate,
        // and a saturated axis's error would wind its estimates up. A saturated thrust always
        // freezes its axis.
        let frozen = if a.freeze_saturated_fins > 0.0 || self.hold.composite_frozen {
            saturated
        } else {
            [saturated[0], false, false]
        };
        let signal = adaptation_signal(self.sliding, frozen, a.dead_zone);
        // While the composite adaptation is frozen (a current), the tracking term adapts at
        // the rate it has without composite adaptation.
        let gamma = if self.hold.composite_frozen {
            a.hold.frozen_gamma
        } else {
            a.gamma
        };
        let rate = self.estimator.rate(&self.reg.y, &signal, gamma, a.sigma);
        self.estimator.step(&rate, h);
        self.noise.update(&a.hold, &self.sample.nu, h);
        // Measurement noise freezes the composite fit (and so does not knowing yet).
        self.hold.noise_frozen = a.hold.composite_max_noise > 0.0
            && (self.noise.noisy || !self.noise.warmed_up());
        self.hold.update(
            &a.hold,
            &self.model,
            &mut self.estimator,
            &self.sample,
            h,
        )?;
        Ok(())
    }

    fn hold(&self) -> Option<&Hold> {
        Some(&self.hold)
    }

    fn take_warning(&mut self) -> Option<&'static str> {
        self.hold.take_warning()
    }

    fn gram_smallest_eigenvalue(&self) -> Option<f64> {
        Some(self.hold.gram_smallest_eigenvalue())
    }

    fn reset(&mut self) {
        self.tracking.reset();
        self.estimator.theta = self.estimator.prior;
        self.hold = Hold::new(&self.params.hold);
        self.noise = NoiseDetector::default();
    }

    fn state_len(&self) -> usize {
        tracking::STATE_LEN + N_ADAPTIVE + HOLD_STATE_LEN + NOISE_STATE_LEN
    }

    fn save_state(&self, out: &mut Vec<f64>) {
        self.tracking.save_state(out);
        out.extend_from_slice(&self.estimator.theta);
        self.hold.dynamic_state(out);
        self.noise.dynamic_state(out);
    }

    fn restore_state(&mut self, s: &[f64]) {
        self.tracking.restore_state(s);
        self.estimator
            .theta
            .copy_from_slice(&s[tracking::STATE_LEN..tracking::STATE_LEN + N_ADAPTIVE]);
        // Clamped into the bounds.
        self.estimator.step(&[0.0; N_ADAPTIVE], 0.0);
        let hold = tracking::STATE_LEN + N_ADAPTIVE;
        self.hold
            .set_dynamic_state(&self.params.hold, &s[hold..hold + HOLD_STATE_LEN]);
        self.noise
            .set_dynamic_state(&s[hold + HOLD_STATE_LEN..hold + HOLD_STATE_LEN + NOISE_STATE_LEN]);
        self.hold.noise_frozen = self.params.hold.composite_max_noise > 0.0
            && (self.noise.noisy || !self.noise.warmed_up());
    }

    fn estimator(&self) -> Option<&Estimator> {
        Some(&self.estimator)
    }
}

