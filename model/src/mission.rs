//! Closed-loop missions in pure Rust: plant, controller, current and sensor noise, with the same
//! sampling scheme the FMU runner uses, and the metrics of the results table.
//!
//! # Scheme
//! At each communication point `t_k = k h`: the controller reads the (possibly noisy) state
//! `x_k` and outputs `u_k`; the plant integrates `[t_k, t_k + h]` with `u_k` held (RK4 with
//! sub-steps of at most `plant_step`); the controller advances its states by `h`. This is a
//! Gauss–Seidel master in which the controller has direct feed-through, so there is no extra
//! delay.

use crate::control::{Command, Controller, Diagnostics};
use crate::physics::{index, Current, State, Vehicle};

/// The default mission flown as the paper does: accelerate over 50 s to 1.5 m/s, then keep
/// that speed (continuing straight past the last waypoint).
pub fn default_trajectory() -> crate::trajectory::Trajectory {
    crate::trajectory::Trajectory::default_mission()
        .with_end_of_path(crate::trajectory::EndOfPath::Continue)
}

/// Gaussian sensor noise (standard deviations) added to the state the controller sees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorNoise {
    /// Position (m).
    pub position: f64,
    /// Euler angles (rad).
    pub attitude: f64,
    /// Linear velocity (m/s).
    pub velocity: f64,
    /// Angular rate (rad/s).
    pub rate: f64,
    pub seed: u64,
}

/// One mission's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionConfig {
    /// Communication step (s).
    pub step: f64,
    /// Plant RK4 step (s).
    pub plant_step: f64,
    /// Mission length (s).
    pub duration: f64,
    pub current: Current,
    pub noise: Option<SensorNoise>,
    pub initial_state: State,
}

impl MissionConfig {
    /// The paper's scenario on a trajectory: 0.02 s steps, start at rest at the first waypoint
    /// heading along the path, no current, no noise, 400 s (the FMUs' default experiment).
    pub fn for_trajectory(trajectory: &crate::trajectory::Trajectory) -> Self {
        let r0 = trajectory.reference(0.0);
        let mut x0 = [0.0; 12];
        x0[index::X] = r0.position[0];
        x0[index::Y] = r0.position[1];
        x0[index::Z] = r0.position[2];
        x0[index::PSI] = r0.psi_path;
        Self {
            step: 0.02,
            plant_step: 0.02,
            duration: 400.0,
            current: [0.0; 3],
            noise: None,
            initial_state: x0,
        }
    }
}

impl MissionConfig {
    /// Sets a constant current and starts the vehicle at rest *in the water*: drifting with
    /// the current (`ν = [Rᵀ v_c; 0]` at the initial attitude), as a vehicle released in a
    /// current would be, rather than held still over the ground.
    pub fn with_current(mut self, current: Current) -> Self {
        self.current = current;
        let (phi, theta, psi) = (
            self.initial_state[3],
            self.initial_state[4],
            self.initial_state[5],
        );
        let r = crate::physics::rotation(phi, theta, psi);
        for i in 0..3 {
            self.initial_state[6 + i] = (0..3).map(|k| r[k][i] * current[k]).sum();
        }
        self
    }
}

/// One logged sample at a communication point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub time: f64,
    /// True plant state.
    pub state: State,
    pub command: Command,
    pub diagnostics: Diagnostics,
}

/// A mission's outcome: the samples so far, and the error that stopped it, if any.
#[derive(Debug, Clone)]
pub struct MissionLog {
    pub samples: Vec<Sample>,
    pub failure: Option<String>,
}

/// Small deterministic Gaussian generator (xorshift + Box–Muller) so noise needs no extra
/// dependency and is identical in every engine given the seed.
#[derive(Debug, Clone)]
pub struct Gaussian {
    state: u64,
    spare: Option<f64>,
}

impl Gaussian {
    pub fn new(seed: u64) -> Self {
        Self {
            state: seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1,
            spare: None,
        }
    }

    fn uniform(&mut self) -> f64 {
        // xorshift64*
        let mut x = self.state;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.state = x;
        let bits = x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        (bits as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// A standard normal sample.
    pub fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// Runs one mission. A plant or controller error ends it early and is recorded in
/// [`MissionLog::failure`] (the samples up to then are kept).
pub fn run(plant: &Vehicle, controller: &mut Controller, config: &MissionConfig) -> MissionLog {
    let n = (config.duration / config.step).round() as usize;
    let mut x = config.initial_state;
    let mut samples = Vec::with_capacity(n + 1);
    let mut noise = config.noise.map(|s| (s, Gaussian::new(s.seed)));
    for k in 0..=n {
        let t = k as f64 * config.step;
        let measured = match noise.as_mut() {
            None => x,
            Some((s, g)) => {
                let mut m = x;
                for (i, v) in m.iter_mut().enumerate() {
                    let sigma = match i {
                        0..=2 => s.position,
                        3..=5 => s.attitude,
                        6..=8 => s.velocity,
                        _ => s.rate,
                    };
                    *v += sigma * g.sample();
                }
                m
            }
        };
        let (command, diagnostics) = match controller.output(t, &measured) {
            Ok(out) => out,
            Err(e) => {
                return MissionLog {
                    samples,
                    failure: Some(format!("t = {t:.2} s: {e}")),
                }
            }
        };
        samples.push(Sample {
            time: t,
            state: x,
            command,
            diagnostics,
        });
        if k == n {
            break;
        }
        match plant.integrate(
            &x,
            &command.as_array(),
            &config.current,
            config.step,
            config.plant_step,
        ) {
            Ok(next) => x = next,
            Err(e) => {
                return MissionLog {
                    samples,
                    failure: Some(format!("t = {t:.2} s: {e}")),
                }
            }
        }
        if let Err(e) = controller.advance(config.step) {
            return MissionLog {
                samples,
                failure: Some(format!("t = {t:.2} s: {e}")),
            };
        }
    }
    MissionLog {
        samples,
        failure: None,
    }
}

/// RMS and maximum of one error signal.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stat {
    pub rms: f64,
    pub max: f64,
}

/// The results-table metrics of a mission, over the samples after `from` seconds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Metrics {
    pub along: Stat,
    pub cross: Stat,
    pub vertical: Stat,
    /// 3D position error `|p_d − p|` (m).
    pub position: Stat,
    pub pitch: Stat,
    pub yaw: Stat,
    /// RMS of thrust (N), stern plane and rudder (rad).
    pub thrust_rms: f64,
    pub stern_plane_rms: f64,
    pub rudder_rms: f64,
    /// Fraction of the time any fin is at its limit.
    pub fin_saturation: f64,
    /// Fraction of the time the thrust is at its limit.
    pub thrust_saturation: f64,
}

fn stat(values: impl Iterator<Item = f64>) -> Stat {
    let (mut sum, mut max, mut n) = (0.0, 0.0f64, 0usize);
    for v in values {
        sum += v * v;
        max = max.max(v.abs());
        n += 1;
    }
    Stat {
        rms: if n > 0 { (sum / n as f64).sqrt() } else { 0.0 },
        max,
    }
}

/// Metrics over the samples with `time >= from`.
pub fn metrics(samples: &[Sample], from: f64) -> Metrics {
    let s: Vec<&Sample> = samples.iter().filter(|s| s.time >= from).collect();
    let n = s.len().max(1) as f64;
    let it = || s.iter();
    Metrics {
        along: stat(it().map(|s| s.diagnostics.errors.along_track)),
        cross: stat(it().map(|s| s.diagnostics.errors.cross_track)),
        vertical: stat(it().map(|s| s.diagnostics.errors.vertical)),
        position: stat(it().map(|s| {
            let e = s.diagnostics.errors;
            (e.along_track.powi(2) + e.cross_track.powi(2) + e.vertical.powi(2)).sqrt()
        })),
        pitch: stat(it().map(|s| s.diagnostics.pitch_error)),
        yaw: stat(it().map(|s| s.diagnostics.yaw_error)),
        thrust_rms: stat(it().map(|s| s.command.thrust)).rms,
        stern_plane_rms: stat(it().map(|s| s.command.stern_plane)).rms,
        rudder_rms: stat(it().map(|s| s.command.rudder)).rms,
        fin_saturation: it()
            .filter(|s| s.diagnostics.saturated[1] || s.diagnostics.saturated[2])
            .count() as f64
            / n,
        thrust_saturation: it().filter(|s| s.diagnostics.saturated[0]).count() as f64 / n,
    }
}
