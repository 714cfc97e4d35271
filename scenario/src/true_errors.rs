//! The one true-error rule. Under sensor noise the controller reports the errors of the state
//! it measured; the metrics, plots and CSV files are about where the vehicle really is. Every
//! engine derives them from the scenario alone, with this rule: at each sample, the errors of
//! the TRUE position to the reference the scenario's law follows —
//! - a law on the timed path reference (laws 1–4): the scenario's trajectory at the sample's
//!   time (`Trajectory::path_errors`, the guidance's own `PathErrors`);
//! - a law with its own segment switching ([`control::Law::has_segment_guidance`], law 5): the
//!   segment active when the law's switching (inside the sphere of acceptance at a sample, the
//!   next segment from the next one) is replayed on the true positions, with the scenario's
//!   acceptance radius; the along-track error is zero;
//!
//! and the pitch and yaw errors of the true attitude to the logged references. Without noise
//! this is what the controller reported.
//!
//! A master without this code (the Python engine) measures the rule with a second controller
//! instance, the *meter*: set to the scenario's controller values and then to
//! [`TrueErrors::METER_VALUES`], fed the true state, its reported errors are the rule's.

use control::alos::AlosState;
use control::guidance::wrap_to_pi;
use control::mission::{use_true_errors, MissionLog};
use control::trajectory::{PathErrors, Trajectory};

use crate::Scenario;

/// The true errors of one run, sample by sample ([`TrueErrors::at`] in time order).
pub enum TrueErrors {
    /// To the timed path reference.
    Path(Box<Trajectory>),
    /// To the active segment of the replayed switching.
    Segments {
        autopilot: Box<AlosState>,
        radius: f64,
        active: usize,
    },
}

impl TrueErrors {
    /// The controller values (over the scenario's) under which a controller instance fed the
    /// TRUE state reports this rule's errors: its reference on the mission clock. A law on the
    /// timed path reference reports the errors of the position it is fed to the trajectory at
    /// the sample's time, except while law 4's speed governor holds its reference clock back
    /// (it follows the instance's own thrust saturation), which a width of 0 switches off; a
    /// segment law's switching on the positions it is fed is the replay. The Python engine
    /// reads them from the scenario's JSON form (`true_error_meter`,
    /// [`Scenario::to_json`]).
    pub const METER_VALUES: [(&'static str, f64); 1] = [("governor_width", 0.0)];

    /// The rule for the scenario's law and reference.
    pub fn of(scenario: &Scenario) -> Result<TrueErrors, String> {
        let traj = scenario.trajectory()?;
        if !scenario.law.has_segment_guidance() {
            return Ok(TrueErrors::Path(Box::new(traj)));
        }
        let params = scenario.controller_params().alos;
        let autopilot = AlosState::new(traj.waypoints().points(), &params)
            .map_err(|e| format!("the law cannot fly these waypoints: {e}"))?;
        Ok(TrueErrors::Segments {
            autopilot: Box::new(autopilot),
            radius: params.acceptance_radius,
            active: 0,
        })
    }

    /// The errors of the true position `p` at the next sample, time `t`.
    pub fn at(&mut self, t: f64, p: [f64; 3]) -> PathErrors {
        match self {
            TrueErrors::Path(traj) => traj.path_errors(p, t),
            TrueErrors::Segments {
                autopilot,
                radius,
                active,
            } => {
                let segment = autopilot.segment(*active);
                let [_, cross, vertical] = segment.errors(p);
                let inside = segment.end.is_some_and(|e| {
                    (0..3).map(|i| (p[i] - e[i]).powi(2)).sum::<f64>().sqrt() < *radius
                });
                if inside {
                    *active += 1;
                }
                PathErrors {
                    along_track: 0.0,
                    cross_track: cross,
                    vertical,
                }
            }
        }
    }

    /// Replaces the errors in a log's diagnostics by the true ones.
    pub fn apply(&mut self, log: &mut MissionLog) {
        if let TrueErrors::Path(traj) = self {
            return use_true_errors(log, traj);
        }
        for s in &mut log.samples {
            let e = self.at(s.time, [s.state[0], s.state[1], s.state[2]]);
            let d = &mut s.diagnostics;
            // The along-track error of a segment law is its own (zero) as logged.
            d.errors.cross_track = e.cross_track;
            d.errors.vertical = e.vertical;
            d.pitch_error = d.theta_ref - s.state[4];
            d.yaw_error = wrap_to_pi(d.psi_ref - s.state[5]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use control::Law;

    /// Without sensor noise the true state is the measured one, so for every law the rule gives
    /// back the errors the controller reported (law 5 over its first waypoint switch: the
    /// replayed switching is the law's own).
    #[test]
    fn without_noise_every_law_s_true_errors_are_the_reported_ones() {
        for &law in Law::ALL {
            let scenario = Scenario {
                duration: 160.0,
                ..Scenario::paper().with_law(law)
            };
            assert!(scenario.sensors.is_none());
            let reported = scenario.run_rust().unwrap();
            assert!(reported.failure.is_none(), "{law:?}");
            let mut truth = TrueErrors::of(&scenario).unwrap();
            let mut recomputed = reported.clone();
            truth.apply(&mut recomputed);
            if let TrueErrors::Segments { active, .. } = truth {
                assert!(
                    active > 0,
                    "{law:?}: no waypoint switch in the test's mission"
                );
            }
            for (a, b) in reported.samples.iter().zip(&recomputed.samples) {
                let (a, b) = (&a.diagnostics, &b.diagnostics);
                for (x, y) in [
                    (a.errors.along_track, b.errors.along_track),
                    (a.errors.cross_track, b.errors.cross_track),
                    (a.errors.vertical, b.errors.vertical),
                    (a.pitch_error, b.pitch_error),
                    (a.yaw_error, b.yaw_error),
                ] {
                    assert!((x - y).abs() < 1e-9, "{law:?}: {x} vs {y}");
                }
            }
        }
    }
}
