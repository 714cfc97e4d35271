//! Scenario E6, "MSS REMUS 100": the mission of the Marine Systems Simulator's REMUS 100 script
//! (MSS, `VESSELS/SIMremus100.m`, its ALOS path-following option), the scenario users of the
//! field's reference autopilot ([`control::alos`]) know.
//!
//! From the script: seven waypoints over about 2.2 km and down to 100 m ([`WAYPOINTS`]),
//! 1400 s (28 000 samples of 0.05 s), the vehicle starting at the first waypoint at 1 m/s
//! heading for the second, and an ocean current of 0.5 m/s towards 150° that turns to 160°
//! after 500 s and grows to 0.65 m/s after 800 s, with 0.1 m/s of vertical current throughout
//! ([`current_profile`]).
//!
//! What differs here: the script's turn and growth are first-order filters (time constant
//! 10 s) on the current's direction and speed; the profile is that response sampled every 2 s
//! and joined by straight lines (at most 0.05° and 0.0008 m/s off the filter). The script also
//! adds white noise to both at every sample (a random walk once the filters hold them); the
//! profile has none, so the mission is deterministic. The script adds its vertical current in
//! the body frame; the plant takes it in NED (the difference is a factor `cos θ` at the
//! mission's few degrees of pitch). The communication step is this project's 0.02 s.

use control::mission::CurrentProfile;
use control::trajectory::Waypoints;
use model::physics::{index, State};

use crate::Scenario;

/// MSS's REMUS 100 waypoints ([`control::alos::MSS_WAYPOINTS`]).
pub const WAYPOINTS: [[f64; 3]; 7] = control::alos::MSS_WAYPOINTS;

/// Mission length (s).
pub const DURATION: f64 = 1400.0;

/// Initial surge (m/s), over ground.
pub const INITIAL_SPEED: f64 = 1.0;

/// Current speed (m/s) and direction (rad, the direction the water flows towards, from north
/// to east) before and after the changes, the times they start (s), the filters' time constant
/// (s) and the vertical current (m/s, down).
pub const CURRENT_SPEED: (f64, f64) = (0.5, 0.65);
pub const CURRENT_DIRECTION_DEG: (f64, f64) = (150.0, 160.0);
pub const TURN_START: f64 = 500.0;
pub const GROWTH_START: f64 = 800.0;
pub const CHANGE_TIME_CONSTANT: f64 = 10.0;
pub const VERTICAL_CURRENT: f64 = 0.1;

/// The spacing of the profile's points during a change (s), and how long a change is
/// sampled (six time constants; the last point is the final value).
const SAMPLE_SPACING: f64 = 2.0;
const CHANGE_SAMPLES: usize = 30;

/// How much E6's current grows: its final speed over its first (1.3).
pub const CURRENT_GROWTH: f64 = CURRENT_SPEED.1 / CURRENT_SPEED.0;

/// How far E6's current turns (deg, clockwise seen from above).
pub const CURRENT_TURN_DEG: f64 = CURRENT_DIRECTION_DEG.1 - CURRENT_DIRECTION_DEG.0;

/// E6's current, NED (m/s): `[V cos β, V sin β, w_c]` with speed `V` and direction `β`
/// following the script's first-order changes (module docs).
pub fn current_profile() -> CurrentProfile {
    current_profile_from(CURRENT_SPEED.0, CURRENT_DIRECTION_DEG.0)
}

/// E6's current starting at `speed` (m/s) towards `toward_deg` (clockwise from north) instead
/// of 0.5 m/s towards 150°: the same changes at the same times, the turn by
/// [`CURRENT_TURN_DEG`] and the growth by [`CURRENT_GROWTH`], the same vertical current (a
/// study's `[current]` draws these two; MSS's own values give [`current_profile`]).
pub fn current_profile_from(speed: f64, toward_deg: f64) -> CurrentProfile {
    let (v0, v1) = (speed, speed * CURRENT_GROWTH);
    let (b0, b1) = (
        toward_deg.to_radians(),
        (toward_deg + CURRENT_TURN_DEG).to_radians(),
    );
    // The first-order approach from `from` to `to` starting at `start`, exact at the end of
    // the sampled window.
    let approach = |t: f64, start: f64, from: f64, to: f64| {
        let elapsed = t - start;
        if elapsed <= 0.0 {
            from
        } else if elapsed >= SAMPLE_SPACING * CHANGE_SAMPLES as f64 {
            to
        } else {
            to + (from - to) * (-elapsed / CHANGE_TIME_CONSTANT).exp()
        }
    };
    let mut times = vec![0.0];
    for start in [TURN_START, GROWTH_START] {
        times.extend((0..=CHANGE_SAMPLES).map(|j| start + SAMPLE_SPACING * j as f64));
    }
    let points = times
        .into_iter()
        .map(|t| {
            let speed = approach(t, GROWTH_START, v0, v1);
            let direction = approach(t, TURN_START, b0, b1);
            (
                t,
                [
                    speed * direction.cos(),
                    speed * direction.sin(),
                    VERTICAL_CURRENT,
                ],
            )
        })
        .collect();
    CurrentProfile::new(points).expect("increasing finite times")
}

/// At the first waypoint, level, heading for the second at [`INITIAL_SPEED`] over ground.
pub fn initial_state() -> State {
    let mut x = [0.0; 12];
    let (a, b) = (WAYPOINTS[0], WAYPOINTS[1]);
    x[..3].copy_from_slice(&a);
    x[index::PSI] = (b[1] - a[1]).atan2(b[0] - a[0]);
    x[index::U] = INITIAL_SPEED;
    x
}

impl Scenario {
    /// E6's duration, start state and current (module docs) with the paper's other settings,
    /// and [`WAYPOINTS`] as the controller's waypoints: law 5 (ALOS) flies their straight
    /// lines, laws 1–4 the smooth reference through them at the default speed profile.
    pub fn mss_remus100() -> Self {
        Self {
            duration: DURATION,
            initial_state: initial_state(),
            current: current_profile().at(0.0),
            current_profile: Some(current_profile()),
            mission: Some(
                Waypoints::new(WAYPOINTS.to_vec()).expect("MSS's waypoints are a valid mission"),
            ),
            ..Self::paper()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn speed_and_direction(c: [f64; 3]) -> (f64, f64) {
        (c[0].hypot(c[1]), c[1].atan2(c[0]).to_degrees())
    }

    #[test]
    fn the_profile_is_the_scripts_current() {
        let p = current_profile();
        let close = |t: f64, speed: f64, direction: f64| {
            let c = p.at(t);
            let (v, b) = speed_and_direction(c);
            assert!((v - speed).abs() < 1e-3, "t = {t}: {v} m/s");
            assert!((b - direction).abs() < 0.06, "t = {t}: {b}°");
            assert_eq!(c[2], VERTICAL_CURRENT);
        };
        close(0.0, 0.5, 150.0);
        close(500.0, 0.5, 150.0);
        // One time constant into the turn: 1 − 1/e of the way.
        close(510.0, 0.5, 150.0 + 10.0 * (1.0 - (-1f64).exp()));
        close(700.0, 0.5, 160.0);
        close(800.0, 0.5, 160.0);
        close(810.0, 0.5 + 0.15 * (1.0 - (-1f64).exp()), 160.0);
        close(1400.0, 0.65, 160.0);
        // Against the filter itself, every second of both changes.
        for k in 0..=60 {
            let t = f64::from(k);
            let direction = 160.0 - 10.0 * (-t / CHANGE_TIME_CONSTANT).exp();
            let (_, b) = speed_and_direction(p.at(TURN_START + t));
            assert!((b - direction).abs() < 0.06, "{t}: {b} vs {direction}");
            let speed = 0.65 - 0.15 * (-t / CHANGE_TIME_CONSTANT).exp();
            let (v, _) = speed_and_direction(p.at(GROWTH_START + t));
            assert!((v - speed).abs() < 1e-3, "{t}: {v} vs {speed}");
        }
    }

    #[test]
    fn a_drawn_start_gives_the_scripts_changes_from_there() {
        // MSS's own start is the script's profile, to the bit.
        let own = current_profile_from(CURRENT_SPEED.0, CURRENT_DIRECTION_DEG.0);
        assert_eq!(own, current_profile());
        let p = current_profile_from(0.2, -30.0);
        assert_eq!(p.points().len(), current_profile().points().len());
        for (t, speed, direction) in [
            (0.0, 0.2, -30.0),
            (TURN_START, 0.2, -30.0),
            (GROWTH_START, 0.2, -20.0),
            (DURATION, 0.26, -20.0),
        ] {
            let c = p.at(t);
            let (v, b) = speed_and_direction(c);
            assert!((v - speed).abs() < 1e-12, "t = {t}: {v} m/s");
            assert!((b - direction).abs() < 1e-9, "t = {t}: {b}°");
            assert_eq!(c[2], VERTICAL_CURRENT);
        }
    }

    #[test]
    fn e6_starts_at_the_first_waypoint_heading_for_the_second() {
        let s = Scenario::mss_remus100();
        assert_eq!(s.duration, 1400.0);
        assert_eq!(s.initial_state[..3], WAYPOINTS[0]);
        let psi = s.initial_state[index::PSI].to_degrees();
        assert!((psi - 95.71).abs() < 0.01, "{psi}");
        assert_eq!(s.current, s.current_over_time().at(0.0));
        // The path is about 2.2 km.
        let length: f64 = WAYPOINTS
            .windows(2)
            .map(|w| {
                let d: [f64; 3] = std::array::from_fn(|i| w[1][i] - w[0][i]);
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
            })
            .sum();
        assert!((2000.0..2500.0).contains(&length), "{length}");
    }
}
