//! Law 4's measurement-noise detector: it freezes the composite fit under sensor noise.

use super::hold::flag;
use super::*;

/// Second differences the noise detector takes before it decides (the composite fit waits
/// for it).
pub const NOISE_WARM_UP: u32 = 10;

/// Length of [`NoiseDetector::dynamic_state`].
pub const NOISE_STATE_LEN: usize = 9;

/// The measurement-noise detector of law 4 (see [`HoldParams::composite_max_noise`]).
///
/// The true motion is smooth at the sampling rate: the second difference of the linear body
/// velocity `Δ²ν_k = ν_k − 2ν_{k−1} + ν_{k−2}` is `ν̈ h²` (about 1e-5 m/s at h = 0.02 s on the
/// missions), while white noise of standard deviation `σ` per component gives
/// `E[|Δ²n|²] = 18 σ²` over three components. So `σ̂² = EWMA(|Δ²ν|² / 18)` (memory
/// `noise_memory`) estimates the noise, and a jump of the acceleration (a saturation switching
/// on) adds one spike that the average spreads over the memory.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NoiseDetector {
    /// The last two linear body velocities (the newer last) and how many samples were taken
    /// (the second differences are `count − 2`).
    last: [[f64; 3]; 2],
    count: u32,
    /// `σ̂²` ((m/s)²) and whether it freezes the composite fit.
    pub variance: f64,
    pub noisy: bool,
}

impl NoiseDetector {
    /// The estimated velocity noise `σ̂` (m/s).
    pub fn sigma(&self) -> f64 {
        self.variance.sqrt()
    }

    /// One sample `nu` (the measured body velocity) after a step of `h` (s). Non-finite
    /// samples are skipped; `σ̂` stays finite and non-negative for any input.
    pub fn update(&mut self, p: &HoldParams, nu: &[f64; 6], h: f64) {
        if p.composite_max_noise <= 0.0 {
            return;
        }
        let v = [nu[0], nu[1], nu[2]];
        if !v.iter().all(|x| x.is_finite()) {
            return;
        }
        if self.count >= 2 {
            let [a, b] = self.last;
            let d2: f64 = (0..3)
                .map(|i| {
                    let d = v[i] - 2.0 * b[i] + a[i];
                    d * d
                })
                .sum::<f64>()
                / 18.0;
            // The running mean until the memory is reached (no start-up bias towards 0).
            let n = f64::from(self.count - 1);
            let f = (1.0 - (-h.max(0.0) / p.noise_memory).exp()).max(1.0 / n);
            let next = self.variance + f * (d2 - self.variance);
            if next.is_finite() {
                self.variance = next.max(0.0);
            }
        }
        self.last = [self.last[1], v];
        self.count = self.count.saturating_add(1).min(NOISE_WARM_UP + 2);
        let limit = if self.noisy { 0.5 } else { 1.0 } * p.composite_max_noise;
        self.noisy = self.sigma() > limit;
    }

    /// Whether the detector has seen [`NOISE_WARM_UP`] second differences (until then it
    /// does not know whether the measurements are noisy).
    pub fn warmed_up(&self) -> bool {
        self.count >= NOISE_WARM_UP + 2
    }

    /// `[count, ν_{k−2} (3), ν_{k−1} (3), σ̂², noisy]`.
    pub fn dynamic_state(&self, v: &mut Vec<f64>) {
        v.push(f64::from(self.count));
        v.extend_from_slice(&self.last[0]);
        v.extend_from_slice(&self.last[1]);
        v.push(self.variance);
        v.push(flag(self.noisy));
    }

    /// Restores [`NoiseDetector::dynamic_state`] (length checked by the caller; the count is
    /// clamped, a non-finite or negative variance restarts at 0).
    pub fn set_dynamic_state(&mut self, v: &[f64]) {
        debug_assert_eq!(v.len(), NOISE_STATE_LEN);
        // `as` saturates (NaN to 0): the count stays in 0..=NOISE_WARM_UP + 2.
        self.count = (v[0] as u32).min(NOISE_WARM_UP + 2);
        self.last = [[v[1], v[2], v[3]], [v[4], v[5], v[6]]];
        self.variance = if v[7].is_finite() && v[7] >= 0.0 {
            v[7]
        } else {
            0.0
        };
        self.noisy = v[8] != 0.0;
    }
}
