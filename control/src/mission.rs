//! Closed-loop missions in pure Rust: plant, controller, current and sensor noise, with the same
//! sampling scheme the FMU runner uses, and the metrics of the results table.
//!
//! # Scheme
//! At each communication point `t_k = k h`: the controller reads the (possibly noisy) state
//! `x_k` and outputs `u_k`; the plant integrates `[t_k, t_k + h]` with `u_k` held (RK4 with
//! sub-steps of at most `plant_step`); the controller advances its states by `h`. This is a
//! Gauss–Seidel master in which the controller has direct feed-through, so there is no extra
//! delay.

use crate::{Command, Controller, Diagnostics};
use model::actuators::{ActuatorState, Actuators};
use model::physics::{index, Current, State, Vehicle};
use model::sensors::{SensorConfig, Sensors};

/// The default mission flown as the paper does: accelerate over 50 s to 1.5 m/s, then keep
/// that speed (continuing straight past the last waypoint).
pub fn default_trajectory() -> crate::trajectory::Trajectory {
    crate::trajectory::Trajectory::default_mission()
        .with_end_of_path(crate::trajectory::EndOfPath::Continue)
}

pub use model::sensors::{Gaussian, SensorNoise};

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
        let r = model::physics::rotation(phi, theta, psi);
        for i in 0..3 {
            self.initial_state[6 + i] = (0..3).map(|k| r[k][i] * current[k]).sum();
        }
        self
    }
}

/// The ocean current over time: [`model::current::CurrentProfile`] (the plant unit reads the
/// same table from its `current_schedule`).
pub use model::current::CurrentProfile;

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

/// Runs one mission. A plant or controller error ends it early and is recorded in
/// [`MissionLog::failure`] (the samples up to then are kept).
pub fn run(plant: &Vehicle, controller: &mut Controller, config: &MissionConfig) -> MissionLog {
    run_with_sensors(
        plant,
        controller,
        config,
        config.noise.map(SensorConfig::from_noise).as_ref(),
    )
}

/// [`run`] with the controller reading the state through `sensors` ([`model::sensors`]; `None`:
/// the true state). `config.noise` is not used.
pub fn run_with_sensors(
    plant: &Vehicle,
    controller: &mut Controller,
    config: &MissionConfig,
    sensors: Option<&SensorConfig>,
) -> MissionLog {
    let current = CurrentProfile::constant(config.current);
    run_with_actuators(
        plant,
        &Actuators::default(),
        controller,
        config,
        sensors,
        &current,
    )
}

/// [`run_with_sensors`] on a plant whose commands go through `actuators` (fin and thruster
/// lags, propeller map: [`model::actuators`]; the actuators start at rest), in a current that
/// varies in time (`current` in place of `config.current`, its value at each communication
/// point held over the step). With the default actuators and a constant profile of
/// `config.current` this is [`run_with_sensors`] bit for bit.
pub fn run_with_actuators(
    plant: &Vehicle,
    actuators: &Actuators,
    controller: &mut Controller,
    config: &MissionConfig,
    sensors: Option<&SensorConfig>,
    current: &CurrentProfile,
) -> MissionLog {
    run_observed(
        plant,
        actuators,
        controller,
        config,
        sensors,
        current,
        &mut |_, _| {},
    )
}

/// [`run_with_actuators`] that hands `observe` every sample together with the controller
/// right after its output there, which is what a controller unit reports at that
/// communication point (law 4's estimates, input gains, Gram matrix). The mission is the
/// same bit for bit.
pub fn run_observed(
    plant: &Vehicle,
    actuators: &Actuators,
    controller: &mut Controller,
    config: &MissionConfig,
    sensors: Option<&SensorConfig>,
    current: &CurrentProfile,
    observe: &mut dyn FnMut(&Sample, &Controller),
) -> MissionLog {
    let mut actuator_state = ActuatorState::default();
    let n = (config.duration / config.step).round() as usize;
    let mut x = config.initial_state;
    let mut samples = Vec::with_capacity(n + 1);
    let fail = |samples, t: f64, e: &dyn std::fmt::Display| MissionLog {
        samples,
        failure: Some(format!("t = {t:.2} s: {e}")),
    };
    let mut sensors = match sensors.map(|c| Sensors::new(*c, 0.0)).transpose() {
        Ok(s) => s,
        Err(e) => return fail(samples, 0.0, &e),
    };
    for k in 0..=n {
        let t = k as f64 * config.step;
        let measured = match &sensors {
            None => x,
            Some(s) => s.output(&x).value,
        };
        // The controller's clock as a co-simulation unit keeps it: the previous point plus the
        // step (which can differ from `k h` in the last bit), so that this loop and the FMUs in
        // a master give the same numbers bit for bit.
        let t_controller = if k == 0 {
            t
        } else {
            (k - 1) as f64 * config.step + config.step
        };
        let (command, diagnostics) = match controller.output(t_controller, &measured) {
            Ok(out) => out,
            Err(e) => return fail(samples, t, &e),
        };
        let sample = Sample {
            time: t,
            state: x,
            command,
            diagnostics,
        };
        observe(&sample, controller);
        samples.push(sample);
        if k == n {
            break;
        }
        if let Some(s) = sensors.as_mut() {
            if let Err(e) = s.step(t, config.step, &x) {
                return fail(samples, t, &e);
            }
        }
        match actuators.integrate(
            plant,
            &x,
            &mut actuator_state,
            &command.as_array(),
            &current.at(t),
            config.step,
            config.plant_step,
        ) {
            Ok(next) => x = next,
            Err(e) => return fail(samples, t, &e),
        }
        if let Err(e) = controller.advance(config.step) {
            return fail(samples, t, &e);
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
    /// 95th percentile of `|cross-track error|` and `|vertical error|` (m).
    pub cross_p95: f64,
    pub vertical_p95: f64,
    /// Fin activity: RMS of the stern-plane and rudder rates between samples, both fins
    /// pooled (rad/s).
    pub fin_rate_rms: f64,
    /// Propulsive energy per distance: `∫ thrust · u dt` over the distance flown over
    /// ground (J/m, = kJ/km).
    pub energy_per_distance: f64,
    /// Time any actuator (thrust or a fin) is at its range limit (s).
    pub saturation_time: f64,
}

/// The `q`-quantile (0..=1) of `|v|` by the nearest-rank rule (0 for no values).
fn abs_quantile(values: impl Iterator<Item = f64>, q: f64) -> f64 {
    let mut v: Vec<f64> = values.map(f64::abs).collect();
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let rank = (q * v.len() as f64).ceil().max(1.0) as usize;
    v[rank.min(v.len()) - 1]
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
        cross_p95: abs_quantile(it().map(|s| s.diagnostics.errors.cross_track), 0.95),
        vertical_p95: abs_quantile(it().map(|s| s.diagnostics.errors.vertical), 0.95),
        fin_rate_rms: {
            let rates = s.windows(2).flat_map(|w| {
                let h = w[1].time - w[0].time;
                [
                    (w[1].command.stern_plane - w[0].command.stern_plane) / h,
                    (w[1].command.rudder - w[0].command.rudder) / h,
                ]
            });
            stat(rates).rms
        },
        energy_per_distance: {
            // Each interval with the command and surge of its start held (the sampled loop).
            let (mut energy, mut distance) = (0.0, 0.0);
            for w in s.windows(2) {
                let h = w[1].time - w[0].time;
                energy += w[0].command.thrust * w[0].state[6] * h;
                distance += (0..3)
                    .map(|i| (w[1].state[i] - w[0].state[i]).powi(2))
                    .sum::<f64>()
                    .sqrt();
            }
            if distance > 0.0 {
                energy / distance
            } else {
                0.0
            }
        },
        saturation_time: s
            .windows(2)
            .filter(|w| w[0].diagnostics.saturated.iter().any(|&b| b))
            .map(|w| w[1].time - w[0].time)
            // From +0 (an empty `sum` of f64 is −0, shown as "-0.0").
            .fold(0.0, |a, b| a + b),
    }
}

/// The controller reports the errors it computed from the state it measured, which under
/// sensor noise include the noise; the metrics, plots and CSV files are about where the vehicle
/// really is. Path errors are recomputed against the logged reference time (the same
/// `PathErrors` the guidance uses), pitch and yaw errors against the logged attitude
/// references. Without noise this changes nothing.
pub fn use_true_errors(log: &mut MissionLog, traj: &crate::trajectory::Trajectory) {
    for s in &mut log.samples {
        let d = &mut s.diagnostics;
        d.errors = traj.path_errors([s.state[0], s.state[1], s.state[2]], s.time);
        d.pitch_error = d.theta_ref - s.state[4];
        d.yaw_error = crate::trajectory::wrap_to_pi(d.psi_ref - s.state[5]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight run north at `u` with constant thrust, the rudder ramping at `rate`, the
    /// cross-track error `k` m at sample `k`, the rudder flagged saturated from sample 50.
    fn straight_run(u: f64, thrust: f64, rate: f64, h: f64) -> Vec<Sample> {
        (0..=100)
            .map(|k| {
                let t = k as f64 * h;
                let mut state = [0.0; 12];
                state[0] = u * t;
                state[6] = u;
                Sample {
                    time: t,
                    state,
                    command: Command {
                        thrust,
                        stern_plane: 0.0,
                        rudder: rate * t,
                    },
                    diagnostics: Diagnostics {
                        position_ref: [0.0; 3],
                        theta_ref: 0.0,
                        psi_ref: 0.0,
                        u_ref: u,
                        errors: crate::trajectory::PathErrors {
                            along_track: 0.0,
                            cross_track: -(k as f64),
                            vertical: 0.5 * k as f64,
                        },
                        pitch_error: 0.0,
                        yaw_error: 0.0,
                        saturated: [false, false, k >= 50],
                        gamma: [0.0; 3],
                        waypoint_guidance: None,
                    },
                }
            })
            .collect()
    }

    #[test]
    fn effort_metrics_follow_their_definitions() {
        let (u, thrust, rate, h) = (1.5, 4.0, 0.01, 0.02);
        let m = metrics(&straight_run(u, thrust, rate, h), 0.0);
        // ∫ T u dt / (u t) = T.
        assert!(
            (m.energy_per_distance - thrust).abs() < 1e-12,
            "{}",
            m.energy_per_distance
        );
        // One fin still, one at `rate`: pooled RMS = rate / √2.
        assert!((m.fin_rate_rms - rate / 2f64.sqrt()).abs() < 1e-12);
        // Samples 50..=99 start a saturated interval (sample 100 ends the run): 50 h.
        assert!((m.saturation_time - 50.0 * h).abs() < 1e-12);
        // |errors| 0..=100: the nearest-rank 95th percentile of 101 values is rank 96, i.e. 95.
        assert_eq!(m.cross_p95, 95.0);
        assert_eq!(m.vertical_p95, 47.5);
        // Never saturated: exactly +0 s.
        let mut free = straight_run(u, thrust, rate, h);
        for s in &mut free {
            s.diagnostics.saturated = [false; 3];
        }
        assert_eq!(
            metrics(&free, 0.0).saturation_time.to_bits(),
            0f64.to_bits()
        );
    }

    #[test]
    fn a_current_profile_is_linear_between_its_points_and_held_outside() {
        let a = [0.1, -0.2, 0.0];
        let b = [0.5, 0.3, 0.1];
        let p = CurrentProfile::new(vec![(10.0, a), (20.0, b), (30.0, b)]).unwrap();
        assert_eq!(p.at(-5.0), a);
        assert_eq!(p.at(10.0), a);
        assert_eq!(p.at(20.0), b);
        assert_eq!(p.at(25.0), b, "equal neighbours give exactly that value");
        assert_eq!(p.at(1e9), b);
        for k in 0..=100 {
            let t = 10.0 + 0.1 * f64::from(k);
            let s = (t - 10.0) / 10.0;
            let c = p.at(t);
            for i in 0..3 {
                let expected = a[i] + s * (b[i] - a[i]);
                assert!((c[i] - expected).abs() <= 1e-15, "{t}: {c:?}");
                assert!(c[i] >= a[i].min(b[i]) && c[i] <= a[i].max(b[i]));
            }
        }
        assert!(!p.is_constant());
        let c = CurrentProfile::constant(a);
        assert!(c.is_constant());
        for t in [0.0, 0.02, 1e3, -1.0] {
            assert_eq!(c.at(t).map(f64::to_bits), a.map(f64::to_bits));
        }
        assert!(CurrentProfile::new(vec![]).is_err());
        assert!(CurrentProfile::new(vec![(0.0, a), (0.0, b)]).is_err());
        assert!(CurrentProfile::new(vec![(1.0, a), (0.5, b)]).is_err());
        assert!(CurrentProfile::new(vec![(f64::NAN, a)]).is_err());
        assert!(CurrentProfile::new(vec![(0.0, [f64::INFINITY, 0.0, 0.0])]).is_err());
    }
}
