//! Reference trajectory: waypoints → C² arc-length-parametrised 3D path → time-parametrised
//! reference with a smooth speed profile, and the tracking errors in the path frame.
//!
//! # Frames, units, signs
//! All positions are in the NED earth frame, metres: `x` north, `y` east, `z` down (`z` is the
//! depth, positive below the surface). Angles are radians, Euler ZYX as in the vehicle model.
//! The *path frame* at arc length `s` is the ZYX rotation `R_p = R_z(ψ_p) R_y(θ_p)` with axes
//!
//! - `t   = [cos ψ_p cos θ_p, sin ψ_p cos θ_p, −sin θ_p]` — the unit tangent (direction of travel),
//! - `n_h = [−sin ψ_p, cos ψ_p, 0]` — the horizontal normal, pointing to **starboard** of the
//!   path (east when the path heads north),
//! - `b   = t × n_h = [cos ψ_p sin θ_p, sin ψ_p sin θ_p, cos θ_p]` — the path "down" axis
//!   (straight down for a level path).
//!
//! `ψ_p = atan2(t_y, t_x)` is the path course (0 = north, π/2 = east) and
//! `θ_p = −atan2(t_z, hypot(t_x, t_y))` the path pitch, **positive nose up**: a descending path
//! (`z' > 0`, depth increasing) has `θ_p < 0`. `ψ_p` is *unwrapped* along the path (continuous, it
//! may leave `(−π, π]`), so it never jumps by 2π.
//!
//! # Pipeline and math
//! 1. **Waypoints** `P_0 … P_N` ([`Waypoints`]), validated: at least two, no consecutive
//!    duplicates, no turn-back of more than [`MAX_TURN_ANGLE_DEG`] at a waypoint.
//! 2. **Spline** ([`CubicSpline3`]): one cubic spline per coordinate in the cumulative chord
//!    length `σ` (`σ_0 = 0`, `σ_{i+1} = σ_i + |P_{i+1} − P_i|`). On segment `i`, with
//!    `τ = σ − σ_i ∈ [0, h_i]`, `p(σ) = a_i + b_i τ + c_i τ² + d_i τ³` in the moment form: the
//!    second derivatives `M_i = p''(σ_i)` solve the tridiagonal system
//!    `h_{i−1} M_{i−1} + 2(h_{i−1}+h_i) M_i + h_i M_{i+1} = 6(Δ_i − Δ_{i−1})`,
//!    `Δ_i = (P_{i+1} − P_i)/h_i`, closed by the end condition ([`SplineEnd`]):
//!    *chord-tangent* (clamped, `p'(σ_0) = Δ_0`, `p'(σ_N) = Δ_{N−1}`; the default, so the path
//!    starts exactly along the first leg) or *natural* (`M_0 = M_N = 0`). The result is C²: `p`,
//!    `p'`, `p''` are continuous at the waypoints; `p'''` jumps there.
//! 3. **Arc length** ([`Path`]): `s(σ) = ∫ |p'(σ)| dσ`. Each spline segment is cut into
//!    sub-intervals (stations, ≤ 2 m of chord and at least 4 per segment) and integrated with
//!    5-point Gauss–Legendre quadrature (degree 9 exact; `|p'|` is smooth and, for an accepted
//!    path, bounded away from zero, so the error is ~1e-12 relative). The inverse `σ(s)` is
//!    found by a bucket table over the stations (the station interval without a search) plus
//!    safeguarded Newton on `F(σ) = s_j + ∫_{σ_j}^{σ} |p'| − s` (bisection whenever Newton
//!    leaves the bracket), started from the cubic Hermite interpolant of σ(s) through the
//!    interval's ends and slopes `dσ/ds = 1/|p'|`, and stopped when `|F| ≤ 4ε s` or when the
//!    Taylor bound of the next residual, `½ max|p''| δ²` after a step δ, is below a quarter of
//!    that. Newton runs at construction: per station interval, σ(s) minus its linear
//!    interpolant is interpolated at 10 Chebyshev points of the Newton roots (degree 9,
//!    evaluated by Estrin's scheme), and kept only if it matches the roots to `8ε σ` (two
//!    roots that both pass the test above are that far apart) at 21 points end to end; a
//!    sample evaluates that polynomial, or runs Newton in an interval without one. The path
//!    angles of step 4 (the course relative to the station's, and the pitch) get the same
//!    treatment: per interval, 10-point Chebyshev interpolants of their arc tangents at the
//!    σ a sample uses, kept if within 2e-14 rad of them at both ends and between neighbouring
//!    nodes (a sample then makes no `atan` call), the arc tangents elsewhere. The
//!    inversion keeps no state either way: a time jump back or forward costs nothing. With
//!    `v = p'`, `a = p''`, `j = p'''` (derivatives in σ), `g = |v|`, `g' = v·a/g`,
//!    `g'' = (a·a + v·j − g'²)/g`, the derivatives in arc length are
//!    `p_s = v/g = t`, `p_ss = f'/g`, `p_sss = (f'' − f' g'/g)/g²`, with `f = v/g`,
//!    `f' = a/g − v g'/g²`, `f'' = j/g − 2a g'/g² − v g''/g² + 2v g'²/g³`.
//!    The curvature is `κ = |p_ss|` and the radius of curvature `1/κ`.
//! 4. **Angles**: with `h = hypot(t_x, t_y)`, `ψ_s = (t_x t'_y − t_y t'_x)/h²`,
//!    `ψ_ss = (t_x t''_y − t_y t''_x)/h² − 2 (t_x t'_y − t_y t'_x)(t_x t'_x + t_y t'_y)/h⁴`;
//!    `θ = −atan2(t_z, h)`, `θ_s = −(h t'_z − t_z h')/(t_z² + h²)` and `θ_ss` by the quotient
//!    rule, with `h' = (t_x t'_x + t_y t'_y)/h`, `h'' = (t'_x² + t'_y² + t_x t''_x + t_y t''_y)/h − h'²/h`,
//!    where `t' = p_ss`, `t'' = p_sss`.
//! 5. **Speed profile** ([`SpeedProfile`]): quintic smoothstep `S(τ) = 10τ³ − 15τ⁴ + 6τ⁵`
//!    (`S' = 30τ²(1−τ)²`, `S'' = 60τ(1−τ)(1−2τ)`, zero at both ends). Accelerate over
//!    `T_acc`: `ṡ = U S(t/T_acc)`, `s = U T_acc I(τ)` with `I(τ) = ∫S = 2.5τ⁴ − 3τ⁵ + τ⁶`
//!    (`I(1) = 1/2`, so the ramp covers `U T_acc / 2`); cruise at `U`; decelerate with the
//!    mirrored ramp over the last `U T_acc / 2` of the path; then hold the final point. If the
//!    path is shorter than `U T_acc`, the peak speed is lowered to `L / T_acc` (no cruise).
//!    `s(t)` is C³ (jerk continuous).
//! 6. **Reference** ([`Trajectory::reference`]): by the chain rule through `s(t)`,
//!    `ṗ = p_s ṡ`, `p̈ = p_ss ṡ² + p_s s̈`, `p⃛ = p_sss ṡ³ + 3 p_ss ṡ s̈ + p_s s⃛`,
//!    `ψ̇_p = ψ_s ṡ`, `ψ̈_p = ψ_ss ṡ² + ψ_s s̈` (same for θ).
//! 7. **Path errors** ([`PathErrors`]) in the path frame at the current reference point.
//!
//! # Example
//! ```
//! use control::guidance::{Guidance, LosParams};
//! use control::trajectory::{Trajectory, Waypoints};
//!
//! let waypoints = Waypoints::parse("0,0,5; 60,0,5; 100,40,10; 100,120,15;")?;
//! let trajectory = Trajectory::new(waypoints, 1.5, 50.0)?; // 1.5 m/s after a 50 s ramp
//! let mut guidance = Guidance::new(LosParams::default())?;
//!
//! let r = trajectory.reference(80.0); // desired position, velocity, path angles at t = 80 s
//! let vehicle = [r.position[0], r.position[1] + 2.0, r.position[2]]; // 2 m east of it
//! let errors = trajectory.path_errors(vehicle, 80.0);
//! assert!(errors.cross_track > 0.0); // east of a path heading north-east-ish: starboard
//! let cmd = guidance.update(0.1, &r, vehicle, r.velocity);
//! assert!(cmd.psi < r.psi_path); // steer to port, back onto the path
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fmt;
use std::path::Path as FsPath;
use std::str::FromStr;

use model::trig;
use nalgebra::Vector3;

mod fit;
mod path;
mod speed;
mod spline;
mod waypoints;
#[allow(unused_imports)]
use fit::*;
pub use path::*;
pub use speed::*;
pub use spline::*;
pub use waypoints::*;

/// The shipped default mission (`model/presets/waypoints.txt`), in the FMU string format.
pub const DEFAULT_MISSION: &str = model::DEFAULT_MISSION_FILE;

/// [`DEFAULT_MISSION`] as one `"x,y,z;x,y,z;…"` line without comments (generated at build
/// time from the same file), the form an FMU `String` parameter carries.
pub const DEFAULT_WAYPOINTS: &str = model::generated::DEFAULT_WAYPOINTS;
/// Cruise speed of the default mission \[m/s\].
pub const DEFAULT_CRUISE_SPEED: f64 = 1.5;
/// Acceleration time of the default mission's speed ramp \[s\].
pub const DEFAULT_ACCEL_TIME: f64 = 50.0;

/// The default mission's trajectory, shared by the process (see `Trajectory::default_ref`);
/// released by [`crate::release_process_caches`].
pub(crate) static DEFAULT_TRAJECTORY: model::process::ProcessCache<Trajectory> =
    model::process::ProcessCache::new();

/// The other missions [`Trajectory::new`] built last in this process, under their inputs'
/// bits (a controller unit builds its trajectory at each output read in Initialization Mode
/// and again when it leaves it, and a study builds the same custom mission for every run);
/// released by [`crate::release_process_caches`].
pub(crate) static TRAJECTORIES: model::process::ProcessMemo<TrajectoryKey, Trajectory, 4> =
    model::process::ProcessMemo::new();

/// The type of [`TRAJECTORIES`] (the tests use their own).
pub(crate) type TrajectoryMemo = model::process::ProcessMemo<TrajectoryKey, Trajectory, 4>;

/// The inputs of [`Trajectory::new`], bit for bit.
#[derive(Debug, PartialEq)]
pub(crate) struct TrajectoryKey {
    points: Vec<[u64; 3]>,
    cruise_speed: u64,
    accel_time: u64,
}

impl TrajectoryKey {
    fn new(waypoints: &Waypoints, cruise_speed: f64, accel_time: f64) -> Self {
        Self {
            points: waypoints
                .points()
                .iter()
                .map(|p| p.map(f64::to_bits))
                .collect(),
            cruise_speed: cruise_speed.to_bits(),
            accel_time: accel_time.to_bits(),
        }
    }
}

#[inline]
fn v3(p: [f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

#[inline]
fn arr(v: Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

#[inline]
fn norm(x: [f64; 3]) -> f64 {
    (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
}

/// `x` wrapped into `(−π, π]`.
pub fn wrap_to_pi(x: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let shifted = x + PI;
    // Already in [0, 2π): the remainder is the value itself, exactly; skip the `fmod` call.
    let rem = if (0.0..TAU).contains(&shifted) {
        shifted
    } else {
        shifted.rem_euclid(TAU)
    };
    let y = rem - PI;
    if y <= -PI {
        y + TAU
    } else {
        y
    }
}

// ---------------------------------------------------------------------------------------------
// Trajectory
// ---------------------------------------------------------------------------------------------

/// The desired motion at one time. NED frame, metres, seconds, radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// Time \[s\].
    pub time: f64,
    /// Arc length of the reference point `s(t)` \[m\].
    pub arc_length: f64,
    /// `ṡ` \[m/s\]: the commanded speed along the path.
    pub along_track_speed: f64,
    /// `s̈` \[m/s²\].
    pub along_track_accel: f64,
    /// Desired position `p_d = p(s(t))` \[m\], NED.
    pub position: [f64; 3],
    /// `ṗ_d` \[m/s\], NED.
    pub velocity: [f64; 3],
    /// `p̈_d` \[m/s²\], NED.
    pub acceleration: [f64; 3],
    /// `p⃛_d` \[m/s³\], NED (jumps at the waypoints, where the spline is only C²).
    pub jerk: [f64; 3],
    /// Unit tangent of the path at `s(t)` (defined also at rest).
    pub tangent: [f64; 3],
    /// The horizontal normal `n_h` (to starboard) and `b = t × n_h` there: with the tangent,
    /// the path frame of [`PathErrors`] ([`tangent_frame`] of the tangent, to rounding).
    pub normal: [f64; 3],
    pub binormal: [f64; 3],
    /// Path curvature `κ` \[1/m\].
    pub curvature: f64,
    /// Path course `ψ_p` \[rad\] (0 north, π/2 east), unwrapped (continuous along the path).
    pub psi_path: f64,
    /// Path pitch `θ_p` \[rad\], positive nose up (a descending path has θ_p < 0).
    pub theta_path: f64,
    /// `ψ̇_p` \[rad/s\].
    pub psi_path_rate: f64,
    /// `θ̇_p` \[rad/s\].
    pub theta_path_rate: f64,
    /// `ψ̈_p` \[rad/s²\].
    pub psi_path_accel: f64,
    /// `θ̈_p` \[rad/s²\].
    pub theta_path_accel: f64,
}

/// Position error of the vehicle in the path frame at the current reference point (see the
/// module docs for the frame), metres.
///
/// With `d = p − p_d` (vehicle minus reference, NED):
/// - `along_track = tᵀ(p_d − p)`: positive when the vehicle is **behind** the reference point
///   (it must speed up),
/// - `cross_track = n_hᵀ d`: positive when the vehicle is to **starboard** (right) of the path,
/// - `vertical = bᵀ d`: positive when the vehicle is **below** the path (too deep).
///
/// The line-of-sight guidance steers with `ψ_d = ψ_p − atan(cross_track/Δ)` (a vehicle to
/// starboard turns to port) and `θ_d = θ_p + atan(vertical/Δ)` (a vehicle below the path pitches
/// up; one above it pitches nose down, θ < 0, and goes deeper).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathErrors {
    /// `tᵀ(p_d − p)` \[m\], positive = vehicle behind the reference.
    pub along_track: f64,
    /// `n_hᵀ(p − p_d)` \[m\], positive = vehicle to starboard of the path.
    pub cross_track: f64,
    /// `bᵀ(p − p_d)` \[m\], positive = vehicle below the path.
    pub vertical: f64,
}

/// The path-frame axes `[t, n_h, b]` (NED unit vectors) for course ψ and pitch θ \[rad\].
pub fn path_frame(psi: f64, theta: f64) -> [[f64; 3]; 3] {
    let (sp, cp) = trig::sin_cos(psi);
    let (st, ct) = trig::sin_cos(theta);
    [
        [cp * ct, sp * ct, -st],
        [-sp, cp, 0.0],
        [cp * st, sp * st, ct],
    ]
}

/// The path-frame axes `[t, n_h, b]` of [`path_frame`] from the unit tangent itself (no
/// angles: `cos ψ_p = t_x/h`, `sin ψ_p = t_y/h`, `cos θ_p = h`, `sin θ_p = −t_z` with
/// `h = hypot(t_x, t_y) > 0`), equal to `path_frame(ψ_p, θ_p)` to rounding.
pub fn tangent_frame(t: [f64; 3]) -> [[f64; 3]; 3] {
    let h = (t[0] * t[0] + t[1] * t[1]).sqrt();
    let (cp, sp) = (t[0] / h, t[1] / h);
    [t, [-sp, cp, 0.0], [-cp * t[2], -sp * t[2], h]]
}

impl PathErrors {
    /// The errors of a vehicle at `position` (NED \[m\]) relative to `reference` (in its path
    /// frame `[t, n_h, b]`, [`tangent_frame`] of its tangent to rounding).
    pub fn new(reference: &Reference, position: [f64; 3]) -> Self {
        let (t, n, b) = (reference.tangent, reference.normal, reference.binormal);
        let d: [f64; 3] = std::array::from_fn(|i| position[i] - reference.position[i]);
        let dot = |x: &[f64; 3]| x[0] * d[0] + x[1] * d[1] + x[2] * d[2];
        Self {
            along_track: -dot(&t),
            cross_track: dot(&n),
            vertical: dot(&b),
        }
    }
}

/// A path through waypoints with a speed profile: the time-parametrised reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    waypoints: Waypoints,
    /// Shared by the clones (the process's copies of the default and the recent missions).
    path: std::sync::Arc<Path>,
    profile: SpeedProfile,
    end: EndOfPath,
    /// Parameter-only values of [`EndOfPath::Continue`], computed once: the arc length where
    /// the deceleration would start, and the path's last point (the reference past the end
    /// is a straight line from it).
    decel_start_arc_length: f64,
    end_point: PathPoint,
}

/// What the reference does at the end of the path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EndOfPath {
    /// Decelerate with the mirrored ramp and stop at the last waypoint.
    #[default]
    Stop,
    /// Keep the cruise speed and continue straight along the final tangent (the paper's
    /// profile: accelerate, then constant). A positively buoyant vehicle at rest has no fin
    /// authority and floats up, so missions that run past the end of the path use this.
    Continue,
}

impl Trajectory {
    /// A trajectory through `waypoints` (chord-tangent spline ends) flown from rest at
    /// `cruise_speed` \[m/s\] after a smooth ramp of `accel_time` \[s\], stopping at the end.
    pub fn new(
        waypoints: Waypoints,
        cruise_speed: f64,
        accel_time: f64,
    ) -> Result<Self, TrajectoryError> {
        // The default mission's inputs, bit for bit, give the default mission: a clone of the
        // process's copy instead of a new path (each controller instance built with the
        // shipped settings asks for it, and a path fits its arc-length inverse and its angles,
        // ~5.1e6 instructions; the clone shares the path).
        let default = Self::default_ref();
        let same_bits = |a: f64, b: f64| a.to_bits() == b.to_bits();
        let default_points = default.waypoints.points();
        if same_bits(cruise_speed, DEFAULT_CRUISE_SPEED)
            && same_bits(accel_time, DEFAULT_ACCEL_TIME)
            && waypoints.points().len() == default_points.len()
            && waypoints
                .points()
                .iter()
                .zip(default_points)
                .all(|(a, b)| a.iter().zip(b).all(|(&x, &y)| same_bits(x, y)))
        {
            return Ok(default.as_ref().clone());
        }
        // Any other mission: the same inputs, bit for bit, give the same trajectory, so one
        // built lately is shared (its path by reference: a clone copies the waypoints only).
        Self::remembered_in(&TRAJECTORIES, waypoints, cruise_speed, accel_time)
    }

    /// The trajectory of these inputs from `memo`, built there if it has none.
    fn remembered_in(
        memo: &TrajectoryMemo,
        waypoints: Waypoints,
        cruise_speed: f64,
        accel_time: f64,
    ) -> Result<Self, TrajectoryError> {
        let key = TrajectoryKey::new(&waypoints, cruise_speed, accel_time);
        memo.get_or_try_init(key, || {
            Self::with_end_condition(waypoints, cruise_speed, accel_time, SplineEnd::default())
        })
        .map(|t| t.as_ref().clone())
    }

    /// As [`Trajectory::new`] with a chosen spline end condition.
    pub fn with_end_condition(
        waypoints: Waypoints,
        cruise_speed: f64,
        accel_time: f64,
        end: SplineEnd,
    ) -> Result<Self, TrajectoryError> {
        // Check the cheap arguments before building the path.
        SpeedProfile::new(1.0, cruise_speed, accel_time)?;
        let path = Path::new(&waypoints, end)?;
        let profile = SpeedProfile::new(path.length(), cruise_speed, accel_time)?;
        let decel_start_arc_length = profile.at(profile.decel_start()).arc_length;
        let end_point = path.sample(path.length());
        Ok(Self {
            waypoints,
            path: std::sync::Arc::new(path),
            profile,
            end: EndOfPath::Stop,
            decel_start_arc_length,
            end_point,
        })
    }

    /// The same trajectory with another end-of-path behaviour.
    pub fn with_end_of_path(mut self, end: EndOfPath) -> Self {
        self.end = end;
        self
    }

    /// Arc length `s(t)` and its derivatives, and the path point there (extrapolated straight
    /// past the end for [`EndOfPath::Continue`]).
    fn motion(&self, t: f64) -> (SpeedSample, PathPoint) {
        let t0 = self.profile.decel_start();
        if self.end == EndOfPath::Continue && t > t0 {
            let u = self.profile.cruise_speed();
            let s = self.decel_start_arc_length + u * (t - t0);
            let sp = SpeedSample {
                arc_length: s,
                speed: u,
                acceleration: 0.0,
                jerk: 0.0,
            };
            let length = self.path.length();
            if s <= length {
                return (sp, self.path.sample(s));
            }
            let end = self.end_point;
            let beyond = s - length;
            let position = std::array::from_fn(|i| end.position[i] + end.tangent[i] * beyond);
            let pp = PathPoint {
                arc_length: s,
                position,
                second_derivative: [0.0; 3],
                third_derivative: [0.0; 3],
                curvature: 0.0,
                psi_s: 0.0,
                theta_s: 0.0,
                psi_ss: 0.0,
                theta_ss: 0.0,
                ..end
            };
            return (sp, pp);
        }
        let sp = self.profile.at(t);
        (sp, self.path.sample(sp.arc_length))
    }

    /// The default mission at 1.5 m/s with a 50 s ramp.
    pub fn default_mission() -> Self {
        Self::default_ref().as_ref().clone()
    }

    /// The default mission, built once per process (until the unit that holds it is
    /// unloaded: [`crate::release_process_caches`]): the FMU's defaults and every mission
    /// start from it, and building the path (parse, spline, arc-length table and its
    /// inverse and angle polynomials) is ~5.1e6 instructions.
    fn default_ref() -> std::sync::Arc<Self> {
        DEFAULT_TRAJECTORY.get_or_init(|| {
            Self::with_end_condition(
                Waypoints::default_mission(),
                DEFAULT_CRUISE_SPEED,
                DEFAULT_ACCEL_TIME,
                SplineEnd::default(),
            )
            .expect("the shipped default mission gives a valid trajectory")
        })
    }

    /// The waypoints.
    pub fn waypoints(&self) -> &Waypoints {
        &self.waypoints
    }

    /// The arc-length parametrised path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The speed profile `s(t)`.
    pub fn speed_profile(&self) -> &SpeedProfile {
        &self.profile
    }

    /// Time at which the reference reaches the last waypoint and stops \[s\].
    pub fn duration(&self) -> f64 {
        self.profile.duration()
    }

    /// The reference at time `t` \[s\] (before 0: the start at rest; after
    /// [`duration`](Self::duration): the last waypoint at rest). Every output is finite for any
    /// `t`, including NaN (treated as 0).
    pub fn reference(&self, t: f64) -> Reference {
        let (sp, pp) = self.motion(t);
        let (sd, sdd, sddd) = (sp.speed, sp.acceleration, sp.jerk);
        let (t1, t2, t3) = (
            v3(pp.tangent),
            v3(pp.second_derivative),
            v3(pp.third_derivative),
        );
        Reference {
            time: if t.is_nan() { 0.0 } else { t },
            arc_length: sp.arc_length,
            along_track_speed: sd,
            along_track_accel: sdd,
            position: pp.position,
            velocity: arr(t1 * sd),
            acceleration: arr(t2 * (sd * sd) + t1 * sdd),
            jerk: arr(t3 * (sd * sd * sd) + t2 * (3.0 * sd * sdd) + t1 * sddd),
            tangent: pp.tangent,
            normal: pp.normal,
            binormal: pp.binormal,
            curvature: pp.curvature,
            psi_path: pp.psi,
            theta_path: pp.theta,
            psi_path_rate: pp.psi_s * sd,
            theta_path_rate: pp.theta_s * sd,
            psi_path_accel: pp.psi_ss * sd * sd + pp.psi_s * sdd,
            theta_path_accel: pp.theta_ss * sd * sd + pp.theta_s * sdd,
        }
    }

    /// Errors of a vehicle at `position_ned` \[m\] relative to the reference at time `t` \[s\]; see
    /// [`PathErrors`] for the frame and signs.
    pub fn path_errors(&self, position_ned: [f64; 3], t: f64) -> PathErrors {
        PathErrors::new(&self.reference(t), position_ned)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_inputs_give_the_default_mission_and_other_inputs_their_own() {
        let fresh = Trajectory::with_end_condition(
            Waypoints::default_mission(),
            DEFAULT_CRUISE_SPEED,
            DEFAULT_ACCEL_TIME,
            SplineEnd::default(),
        )
        .unwrap();
        let parsed = Waypoints::parse(DEFAULT_WAYPOINTS).unwrap();
        let cached =
            Trajectory::new(parsed.clone(), DEFAULT_CRUISE_SPEED, DEFAULT_ACCEL_TIME).unwrap();
        assert_eq!(cached, fresh);
        for k in 0..=800 {
            let t = 0.5 * k as f64;
            // Debug prints each f64 exactly (and tells −0 from 0).
            let (a, b) = (cached.reference(t), fresh.reference(t));
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "t = {t}");
        }
        let next_up = |x: f64| f64::from_bits(x.to_bits() + 1);
        let faster = Trajectory::new(parsed.clone(), next_up(DEFAULT_CRUISE_SPEED), 50.0).unwrap();
        assert_eq!(
            faster.speed_profile().cruise_speed(),
            next_up(DEFAULT_CRUISE_SPEED)
        );
        let longer_ramp =
            Trajectory::new(parsed.clone(), 1.5, next_up(DEFAULT_ACCEL_TIME)).unwrap();
        assert_eq!(
            longer_ramp.speed_profile().accel_time(),
            next_up(DEFAULT_ACCEL_TIME)
        );
        let mut points = parsed.points().to_vec();
        points[1][2] = next_up(points[1][2]);
        let moved = Waypoints::new(points.clone()).unwrap();
        let other = Trajectory::new(moved, 1.5, 50.0).unwrap();
        assert_eq!(other.waypoints().points(), &points[..]);
    }

    /// The inversion as it was before the Hermite guess and the Newton error bound: a linear
    /// first guess between the stations and a residual test after every step.
    fn locate_linear_guess(path: &Path, s: f64) -> f64 {
        let s = s.clamp(0.0, path.length());
        let n = path.stations.len();
        let j = path
            .stations
            .partition_point(|st| st.s <= s)
            .saturating_sub(1)
            .min(n - 2);
        let (a, b) = (path.stations[j], path.stations[j + 1]);
        if s <= a.s {
            return a.sigma;
        }
        if s >= b.s {
            return b.sigma;
        }
        let seg = a.segment;
        let knot = path.spline.knots[seg];
        let integral = |sigma: f64| {
            let half = 0.5 * (sigma - a.sigma);
            let mid = 0.5 * (sigma + a.sigma);
            half * GL_NODES
                .iter()
                .zip(GL_WEIGHTS)
                .map(|(x, w)| w * path.spline.speed(seg, mid + half * x - knot))
                .sum::<f64>()
        };
        let (mut lo, mut hi) = (a.sigma, b.sigma);
        let mut sigma = a.sigma + (b.sigma - a.sigma) * (s - a.s) / (b.s - a.s);
        let tol = 4.0 * f64::EPSILON * s.abs().max(1.0);
        for _ in 0..60 {
            let f = a.s + integral(sigma) - s;
            if f.abs() <= tol {
                break;
            }
            if f > 0.0 {
                hi = sigma;
            } else {
                lo = sigma;
            }
            let newton = sigma - f / path.spline.speed(seg, sigma - knot);
            sigma = if newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if hi - lo <= 4.0 * f64::EPSILON * sigma.abs().max(1.0) {
                break;
            }
        }
        sigma
    }

    /// The arc lengths the mission asks for, 0.02 s apart over 400 s, then the same times
    /// backwards (a master restoring an earlier FMU state jumps back in time), then a jump
    /// forward again, and every station's own arc length and its neighbours in the last bit.
    fn queries(traj: &Trajectory) -> Vec<f64> {
        let forward: Vec<f64> = (0..=20_000)
            .map(|k| traj.speed_profile().at(k as f64 * 0.02).arc_length)
            .collect();
        let mut q = forward.clone();
        q.extend(forward.iter().rev());
        q.extend([0.0, 250.0, 3.0, traj.path().length(), 100.0]);
        for st in &traj.path().stations {
            q.extend([st.s, st.s.next_down(), st.s.next_up()]);
        }
        q
    }

    #[test]
    fn inversion_polynomials_give_the_newton_roots() {
        // Forwards, backwards, at jumps and at every station (the polynomial keeps no state
        // either), within the distance of two roots that both pass Newton's test.
        let traj = Trajectory::default_mission();
        let path = traj.path();
        let fitted = path.inverse.iter().filter(|c| c.is_some()).count();
        let mut worst: f64 = 0.0;
        for s in queries(&traj) {
            let (j, sigma) = path.locate(s);
            let s = s.clamp(0.0, path.length());
            let newton = path.locate_newton(j, s);
            let rel = (sigma - newton).abs() / newton.abs().max(1.0);
            worst = worst.max(rel);
            assert!(
                rel <= 8.0 * f64::EPSILON,
                "s = {s}: σ = {sigma} against {newton}"
            );
        }
        eprintln!(
            "{fitted} of {} intervals fitted, largest relative difference to Newton {worst:e}",
            path.inverse.len()
        );
        // The missions run the polynomials, not the fallback: nearly every interval has one.
        assert!(fitted * 100 >= 95 * path.inverse.len(), "{fitted} fitted");
    }

    #[test]
    fn fitted_path_angles_are_the_arc_tangents_to_rounding() {
        // `sample` takes the course and the pitch from the intervals' polynomials: they stay
        // within the fit's tolerance of the arc tangents at the same σ, plus the rounding of
        // ψ_p = ψ_station + offset, wherever they are queried (also between the check points).
        let traj = Trajectory::default_mission();
        let path = traj.path();
        let fitted = path.angle_fits.iter().filter(|c| c.is_some()).count();
        let mut worst: f64 = 0.0;
        for s in queries(&traj)
            .into_iter()
            .chain((0..=50_000).map(|k| k as f64 * path.length() / 50_000.0))
        {
            let p = path.sample(s);
            let (j, sigma) = path.locate(s);
            let seg = path.stations[j].segment;
            let e = path.spline.eval_v(seg, sigma - path.spline.knots[seg]);
            let [psi, theta, ..] = angles(&geometry(&e));
            let psi_diff = wrap_to_pi(p.psi - psi).abs();
            let theta_diff = (p.theta - theta).abs();
            worst = worst.max(psi_diff).max(theta_diff);
            // The fit's tolerance (checked at construction only at some points) plus the
            // rounding of ψ_station + offset and of the two arc tangents' forms.
            let psi_tol = ANGLE_FIT_TOLERANCE + 4.0 * f64::EPSILON * p.psi.abs().max(1.0);
            assert!(psi_diff <= psi_tol, "s = {s}: ψ_p {} against {psi}", p.psi);
            assert!(
                theta_diff <= ANGLE_FIT_TOLERANCE + 2.0 * f64::EPSILON,
                "s = {s}: θ_p {} against {theta}",
                p.theta
            );
        }
        eprintln!(
            "{fitted} of {} intervals with fitted angles, largest difference {worst:e} rad",
            path.angle_fits.len()
        );
        // The missions run the polynomials, not the arc tangents: nine intervals in ten
        // (94 % when written).
        assert!(fitted * 10 >= 9 * path.angle_fits.len(), "{fitted} fitted");
    }

    #[test]
    fn station_buckets_find_the_binary_search_station() {
        let traj = Trajectory::default_mission();
        let path = traj.path();
        for s in queries(&traj).into_iter().chain([-1.0, 1e9, -0.0]) {
            let expected = path.stations.partition_point(|st| st.s <= s);
            assert_eq!(path.stations_at_or_before(s), expected, "s = {s}");
        }
    }

    #[test]
    fn hermite_started_inversion_finds_the_linear_started_root() {
        // Both stop within the same tolerance of the one root: they agree to a few ulps at
        // every query, forwards, backwards and after jumps (the inversion keeps no state).
        let traj = Trajectory::default_mission();
        let path = traj.path();
        let mut worst: f64 = 0.0;
        for s in queries(&traj) {
            // The Newton iteration itself (`locate` runs the interval polynomials where they
            // were fitted, the test below).
            let (j, _) = path.locate(s);
            let new = path.locate_newton(j, s.clamp(0.0, path.length()));
            let old = locate_linear_guess(path, s);
            let scale = old.abs().max(1.0);
            worst = worst.max((new - old).abs() / scale);
            assert!(
                (new - old).abs() <= 16.0 * f64::EPSILON * scale,
                "s = {s}: σ = {new} against {old}"
            );
            // And the root is a root: the arc length from σ is s.
            let (j, _) = path.locate(s);
            let a = path.stations[j];
            let seg = a.segment;
            let knot = path.spline.knots[seg];
            let half = 0.5 * (new - a.sigma);
            let mid = 0.5 * (new + a.sigma);
            let arc = a.s
                + half
                    * GL_NODES
                        .iter()
                        .zip(GL_WEIGHTS)
                        .map(|(x, w)| w * path.spline.speed(seg, mid + half * x - knot))
                        .sum::<f64>();
            let s_clamped = s.clamp(0.0, path.length());
            assert!(
                (arc - s_clamped).abs() <= 1e-12 * s_clamped.max(1.0),
                "s = {s}"
            );
        }
        eprintln!("largest relative σ difference: {worst:e}");
        assert!(worst.is_finite());
    }

    #[test]
    fn course_and_pitch_match_the_full_angle_formulas() {
        let traj = Trajectory::default_mission();
        let path = traj.path();
        for s in queries(&traj) {
            let p = path.sample(s);
            let (j, sigma) = path.locate(s);
            let station = path.stations[j];
            let seg = station.segment;
            let e = path.spline.eval_v(seg, sigma - path.spline.knots[seg]);
            let [psi_raw, theta, ..] = angles(&geometry(&e));
            let psi = station.psi + wrap_to_pi(psi_raw - station.psi);
            // Within the angle fits' tolerance where an interval has them.
            let tol = ANGLE_FIT_TOLERANCE;
            assert!(
                (p.psi - psi).abs() <= tol + 1e-14 * psi.abs().max(1.0),
                "s = {s}"
            );
            assert!((p.theta - theta).abs() <= tol + 1e-15, "s = {s}");
        }
    }

    #[test]
    fn sampled_geometry_is_the_division_formulas_to_rounding() {
        // `sample` multiplies by 1/g and 1/h where `geometry` and `angles` divide: every
        // derivative agrees to a few ulps of its size along the whole path (1e-14 measured).
        let traj = Trajectory::default_mission();
        let path = traj.path();
        let mut worst: f64 = 0.0;
        for s in queries(&traj) {
            let p = path.sample(s);
            let (j, sigma) = path.locate(s);
            let seg = path.stations[j].segment;
            let e = path.spline.eval_v(seg, sigma - path.spline.knots[seg]);
            let geo = geometry(&e);
            let [_, _, psi_s, theta_s, psi_ss, theta_ss] = angles(&geo);
            let [_, n, b] = tangent_frame(arr(geo.tangent));
            // The angle rates are sums of terms of the size of t' and t'' (a level path's
            // pitch rates are those sums' cancellation): compared on that scale.
            let rate_scale = [geo.d2.amax(), geo.d3.amax(), geo.d2.norm_squared()]
                .into_iter()
                .fold(0.0f64, f64::max);
            let pairs: [(&[f64], &[f64], f64); 6] = [
                (&p.tangent, &arr(geo.tangent), 0.0),
                (&p.second_derivative, &arr(geo.d2), 0.0),
                (&p.third_derivative, &arr(geo.d3), 0.0),
                (&p.normal, &n, 0.0),
                (&p.binormal, &b, 0.0),
                (
                    &[p.psi_s, p.theta_s, p.psi_ss, p.theta_ss],
                    &[psi_s, theta_s, psi_ss, theta_ss],
                    rate_scale,
                ),
            ];
            for (got, want, scale) in pairs {
                let scale = want.iter().fold(scale, |m, x| m.max(x.abs())).max(1e-300);
                for (g, w) in got.iter().zip(want) {
                    let rel = (g - w).abs() / scale;
                    worst = worst.max(rel);
                    assert!(rel <= 3e-14, "s = {s}: {got:?} against {want:?}");
                }
            }
        }
        eprintln!("largest difference relative to the vector's size: {worst:e}");
    }

    #[test]
    fn tangent_frame_is_the_angle_frame() {
        let traj = Trajectory::default_mission();
        for k in 0..=4_000 {
            let r = traj.reference(k as f64 * 0.1);
            let a = path_frame(r.psi_path, r.theta_path);
            let b = tangent_frame(r.tangent);
            for (ra, rb) in a.iter().zip(&b) {
                for (x, y) in ra.iter().zip(rb) {
                    // The angles are the fitted ones (within ANGLE_FIT_TOLERANCE).
                    let tol = 1e-15 + ANGLE_FIT_TOLERANCE;
                    assert!((x - y).abs() <= tol, "t = {}: {a:?} vs {b:?}", r.time);
                }
            }
        }
    }

    #[test]
    fn wrap_to_pi_shortcut_gives_the_remainder_bits() {
        use std::f64::consts::{PI, TAU};
        let full = |x: f64| {
            let y = (x + PI).rem_euclid(TAU) - PI;
            if y <= -PI {
                y + TAU
            } else {
                y
            }
        };
        let mut xs = vec![0.0, -0.0, PI, -PI, TAU, -TAU, 1e-300, 3.0 * PI, -7.5, 1e6];
        for x in [PI, -PI, TAU - PI] {
            xs.extend([x.next_up(), x.next_down()]);
        }
        xs.extend((-2000..=2000).map(|k| k as f64 * 0.0123));
        for x in xs {
            assert_eq!(wrap_to_pi(x).to_bits(), full(x).to_bits(), "x = {x}");
        }
        assert!(wrap_to_pi(f64::NAN).is_nan());
    }

    /// A weave of 20 waypoints (a user's own mission).
    fn weave() -> Waypoints {
        let text: Vec<String> = (0..20)
            .map(|k| {
                let k = f64::from(k);
                format!(
                    "{},{},{}",
                    60.0 * k,
                    35.0 * (0.8 * k).sin(),
                    8.0 + 3.0 * (0.5 * k).sin()
                )
            })
            .collect();
        Waypoints::parse(&text.join(";")).unwrap()
    }

    #[test]
    fn a_remembered_mission_shares_its_path_and_is_the_fresh_build_bit_for_bit() {
        let memo = TrajectoryMemo::new();
        let first = Trajectory::remembered_in(&memo, weave(), 1.5, 40.0).unwrap();
        let again = Trajectory::remembered_in(&memo, weave(), 1.5, 40.0).unwrap();
        assert!(std::sync::Arc::ptr_eq(&first.path, &again.path));
        // Another speed (by one ulp) is another mission.
        let other = Trajectory::remembered_in(&memo, weave(), 1.5f64.next_up(), 40.0).unwrap();
        assert!(!std::sync::Arc::ptr_eq(&first.path, &other.path));
        assert_eq!(memo.len(), 2);
        // Debug prints every number exactly: equal text is equal bits.
        let fresh =
            Trajectory::with_end_condition(weave(), 1.5, 40.0, SplineEnd::default()).unwrap();
        assert_eq!(format!("{fresh:?}"), format!("{again:?}"));
        assert_eq!(
            format!("{fresh:?}"),
            format!("{:?}", Trajectory::new(weave(), 1.5, 40.0).unwrap())
        );
        // A failed build is not remembered.
        let bad = Trajectory::remembered_in(&memo, weave(), -1.0, 40.0);
        assert!(matches!(bad, Err(TrajectoryError::InvalidCruiseSpeed(_))));
        assert_eq!(memo.len(), 2);
    }

    #[test]
    fn the_default_mission_is_rebuilt_bit_for_bit_after_a_release() {
        // What a unit's unload hook releases, the next load builds again: the same path
        // (Debug prints every number exactly, so equal text is equal bits).
        let before = Trajectory::default_mission();
        crate::release_process_caches();
        let rebuilt = Trajectory::default_mission();
        assert_eq!(format!("{before:?}"), format!("{rebuilt:?}"));
        let fresh = Trajectory::with_end_condition(
            Waypoints::default_mission(),
            DEFAULT_CRUISE_SPEED,
            DEFAULT_ACCEL_TIME,
            SplineEnd::default(),
        )
        .unwrap();
        assert_eq!(format!("{fresh:?}"), format!("{rebuilt:?}"));
    }
}
