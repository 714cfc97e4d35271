//! The ALOS baseline's properties: with a constant current on a straight segment the crab-angle
//! estimates converge to the true crab angles and the path errors to zero (closed loop on the
//! project's plant); the estimates never leave their projection bounds and bad input is an
//! error; waypoints switch inside the sphere of acceptance; the autopilot commands do not step
//! at a switch; the dynamic state restores the autopilot exactly.

use control::alos::{
    crab_angles, projection, AlosDiagnostics, AlosError, AlosParams, AlosState, MSS_WAYPOINTS,
};
use control::Command;
use model::physics::{index, rotation, Current, State};
use model::Vehicle;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const STEP: f64 = 0.02;

fn wrap(a: f64) -> f64 {
    control::guidance::wrap_to_pi(a)
}

struct Sample {
    time: f64,
    state: State,
    command: Command,
    diagnostics: AlosDiagnostics,
}

/// The sampled closed loop (output at `t_k`, plant over `[t_k, t_k + h]` with the command and
/// the current held, advance), as `control::mission` flies the other laws.
fn fly(
    waypoints: &[[f64; 3]],
    params: &AlosParams,
    current: impl Fn(f64) -> Current,
    x0: State,
    duration: f64,
) -> (Vec<Sample>, AlosState) {
    let plant = Vehicle::remus100();
    let mut alos = AlosState::new(waypoints, params).unwrap();
    let mut x = x0;
    let n = (duration / STEP).round() as usize;
    let mut samples = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let t = k as f64 * STEP;
        let (command, diagnostics) = alos.output(t, &x, params).unwrap();
        samples.push(Sample {
            time: t,
            state: x,
            command,
            diagnostics,
        });
        if k == n {
            break;
        }
        x = plant
            .integrate(&x, &command.as_array(), &current(t), STEP, STEP)
            .unwrap();
        alos.advance(STEP, params).unwrap();
    }
    (samples, alos)
}

/// At rest in the water at `position`, heading `psi`, moving at `speed` through it.
fn start(position: [f64; 3], psi: f64, speed: f64, current: Current) -> State {
    let mut x = [0.0; 12];
    x[..3].copy_from_slice(&position);
    x[index::PSI] = psi;
    let r = rotation(0.0, 0.0, psi);
    for i in 0..3 {
        x[6 + i] = (0..3).map(|k| r[k][i] * current[k]).sum::<f64>();
    }
    x[index::U] += speed;
    x
}

#[test]
fn in_a_constant_current_the_estimates_converge_to_the_true_crab_angles() {
    // A level segment to the north-east at 20 m depth, the current across it from the
    // north-west, partly against it, and rising water.
    let azimuth = 45f64.to_radians();
    let length = 4000.0;
    let waypoints = [
        [0.0, 0.0, 20.0],
        [length * azimuth.cos(), length * azimuth.sin(), 20.0],
    ];
    let current: Current = [0.1, 0.35, -0.08];
    let params = AlosParams::default();
    let (samples, _) = fly(
        &waypoints,
        &params,
        |_| current,
        start([0.0, 0.0, 20.0], azimuth, 1.0, current),
        1200.0,
    );
    let last = samples.last().unwrap();
    let d = &last.diagnostics;
    assert_eq!(d.active_waypoint, 0, "the vehicle is still on the segment");
    // The true crab angles from the current and the path. On the path the velocity over ground
    // is along it, so the water-relative velocity plus the current is: the heading is the
    // path's azimuth less the angle the current forces between the velocity through the water
    // and the path, less the vehicle's own sideslip through the water (measured on the plant);
    // the pitch likewise. `β_c = π_h − ψ` and `α_c = θ − π_v` are what the guidance needs.
    let x = last.state;
    let r = rotation(x[index::PHI], x[index::THETA], x[index::PSI]);
    let relative_ned: [f64; 3] =
        std::array::from_fn(|k| (0..3).map(|i| r[k][i] * x[6 + i]).sum::<f64>() - current[k]);
    let horizontal_speed = relative_ned[0].hypot(relative_ned[1]);
    let course_through_water = relative_ned[1].atan2(relative_ned[0]);
    let climb_through_water = (-relative_ned[2]).atan2(horizontal_speed);
    // Current to starboard of the path, and down (level path: π_v = 0).
    let across = -azimuth.sin() * current[0] + azimuth.cos() * current[1];
    let own_sideslip = wrap(course_through_water - x[index::PSI]);
    let own_attack = x[index::THETA] - climb_through_water;
    let beta_true = own_sideslip + (across / horizontal_speed).asin();
    let alpha_true = own_attack + current[2].atan2(horizontal_speed);
    let (beta_kin, alpha_kin) =
        crab_angles([x[6], x[7], x[8]], x[index::PHI], x[index::THETA]).unwrap();
    println!(
        "beta: estimate {:.6} true {beta_true:.6} (paper's kinematic {beta_kin:.6}); \
         alpha: estimate {:.6} true {alpha_true:.6} ({alpha_kin:.6}); \
         own sideslip {own_sideslip:.4} attack {own_attack:.4}; cross {:.2e} vertical {:.2e} m",
        d.crab_horizontal, d.crab_vertical, d.cross_track, d.vertical
    );
    let tol = 1e-4; // rad: 0.006°
    assert!(
        (d.crab_horizontal - beta_true).abs() < tol,
        "{} vs {beta_true}",
        d.crab_horizontal
    );
    assert!(
        (d.crab_vertical - alpha_true).abs() < tol,
        "{} vs {alpha_true}",
        d.crab_vertical
    );
    // The current matters: the crab angles are far from zero.
    assert!(beta_true.abs() > 0.05 && alpha_true.abs() > 0.02);
    // The paper's crab angles of the velocity over ground (body frame) are the same angles.
    assert!((beta_kin - beta_true).abs() < tol && (alpha_kin - alpha_true).abs() < tol);
    // Path errors to zero over the last 200 s.
    for s in samples.iter().filter(|s| s.time >= 1000.0) {
        let e = &s.diagnostics;
        assert!(
            e.cross_track.abs() < 0.05,
            "t = {}: {}",
            s.time,
            e.cross_track
        );
        assert!(e.vertical.abs() < 0.05, "t = {}: {}", s.time, e.vertical);
        assert!(!e.saturated[1] && !e.saturated[2]);
    }
}

#[test]
fn the_estimates_stay_in_their_projection_bounds_and_bad_input_is_an_error() {
    let mut rng = ChaCha8Rng::seed_from_u64(24);
    let waypoints = MSS_WAYPOINTS;
    for trial in 0..50 {
        // Fast adaptation and tight bounds drive the estimates into the projection.
        let params = AlosParams {
            adaptation_horizontal: rng.gen_range(0.0..5.0),
            adaptation_vertical: rng.gen_range(0.0..5.0),
            crab_bound: rng.gen_range(0.01..1.0),
            projection_margin: rng.gen_range(1e-4..0.3),
            lookahead_horizontal: rng.gen_range(1.0..100.0),
            lookahead_vertical: rng.gen_range(1.0..100.0),
            ..Default::default()
        };
        let limit = params.estimate_limit();
        let mut alos = AlosState::new(&waypoints, &params).unwrap();
        for k in 0..400 {
            let mut x = [0.0; 12];
            for (i, v) in x.iter_mut().enumerate() {
                *v = match i {
                    0..=2 => rng.gen_range(-3000.0..3000.0),
                    3 | 5 => rng.gen_range(-10.0..10.0),
                    4 => rng.gen_range(-1.5..1.5),
                    _ => rng.gen_range(-5.0..5.0),
                };
            }
            let before = alos.dynamic_state();
            if k % 7 == 3 {
                // NaN, ±inf anywhere, or a pitch at ±90°: an error, and nothing moves.
                let i = rng.gen_range(0..12);
                x[i] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][k % 3];
                if k % 2 == 0 {
                    x = [0.0; 12];
                    x[index::THETA] =
                        std::f64::consts::FRAC_PI_2 * if k % 4 == 0 { 1.0 } else { -1.0 };
                }
                assert!(
                    alos.output(k as f64, &x, &params).is_err(),
                    "{trial} {k}: {x:?}"
                );
                alos.advance(0.1, &params).unwrap();
                assert_eq!(
                    alos.dynamic_state(),
                    before,
                    "a refused output left a pending step"
                );
                continue;
            }
            let (command, d) = alos.output(k as f64 * 0.1, &x, &params).unwrap();
            assert!(command.as_array().iter().all(|v| v.is_finite()));
            assert!(d.crab_horizontal.abs() <= limit && d.crab_vertical.abs() <= limit);
            let h = rng.gen_range(0.001..2.0);
            alos.advance(h, &params).unwrap();
            let (beta, alpha) = alos.crab_estimates();
            assert!(beta.abs() <= limit, "{trial} {k}: {beta} > {limit}");
            assert!(alpha.abs() <= limit, "{trial} {k}: {alpha} > {limit}");
            assert!(alos.dynamic_state().iter().all(|v| v.is_finite()));
        }
    }
    // The projection only ever shrinks an update, and only outside M pointing outward.
    let p = AlosParams::default();
    for _ in 0..10_000 {
        let estimate = rng.gen_range(-1.5 * p.estimate_limit()..1.5 * p.estimate_limit());
        let tau = rng.gen_range(-10.0..10.0);
        let y = projection(estimate, tau, &p);
        assert!(y * tau >= 0.0 && y.abs() <= tau.abs());
        if estimate.abs() <= p.crab_bound || estimate * tau <= 0.0 {
            assert_eq!(y, tau);
        }
        if estimate.abs() >= p.estimate_limit() && estimate * tau > 0.0 {
            assert_eq!(y, 0.0);
        }
    }
}

#[test]
fn parameters_waypoints_and_steps_are_checked() {
    let p = AlosParams::default();
    assert!(matches!(
        AlosState::new(&[], &p),
        Err(AlosError::Waypoints(_))
    ));
    assert!(AlosState::new(&[[0.0; 3]], &p).is_err());
    assert!(
        AlosState::new(&[[0.0; 3], [3.0, 0.0, 0.0]], &p).is_err(),
        "inside the sphere"
    );
    assert!(AlosState::new(&[[0.0; 3], [f64::NAN, 100.0, 0.0]], &p).is_err());
    assert!(
        AlosState::new(&[[0.0; 3], [0.0, 0.0, 100.0]], &p).is_err(),
        "vertical last leg"
    );
    for (i, (name, _)) in p.named().into_iter().enumerate() {
        for bad in [f64::NAN, f64::INFINITY, -1.0] {
            let mut values = p.named().map(|(_, v)| v);
            values[i] = bad;
            let q = params_from(&values);
            match q.validate() {
                Err(AlosError::BadParameter { name: n, .. }) => assert_eq!(n, name),
                other => panic!("{name} = {bad}: {other:?}"),
            }
            assert!(AlosState::new(&MSS_WAYPOINTS, &q).is_err());
        }
    }
    let wide = AlosParams {
        crab_bound: 1.6,
        ..p
    };
    assert!(wide.validate().is_err());
    let mut alos = AlosState::new(&MSS_WAYPOINTS, &p).unwrap();
    for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        assert!(alos.advance(h, &p).is_err());
    }
    assert!(alos.output(f64::NAN, &[0.0; 12], &p).is_err());
    // A restored state is checked too.
    let good = alos.dynamic_state();
    let mut bad = good;
    bad[0] = 6.5;
    assert!(alos.set_dynamic_state(&bad, &p).is_err());
    bad[0] = 7.0;
    assert!(alos.set_dynamic_state(&bad, &p).is_err());
    let mut bad = good;
    bad[1] = 1.0;
    assert!(
        alos.set_dynamic_state(&bad, &p).is_err(),
        "estimate outside its bound"
    );
    let mut bad = good;
    bad[10] = 0.5;
    assert!(alos.set_dynamic_state(&bad, &p).is_err());
    let mut bad = good;
    bad[3] = f64::NAN;
    assert!(alos.set_dynamic_state(&bad, &p).is_err());
    assert!(alos.set_dynamic_state(&good[..15], &p).is_err());
    assert!(alos.set_dynamic_state(&good, &p).is_ok());
}

fn params_from(v: &[f64; 26]) -> AlosParams {
    AlosParams {
        lookahead_horizontal: v[0],
        lookahead_vertical: v[1],
        adaptation_horizontal: v[2],
        adaptation_vertical: v[3],
        crab_bound: v[4],
        projection_margin: v[5],
        acceptance_radius: v[6],
        observer_gain: v[7],
        differentiator_time: v[8],
        max_yaw_rate: v[9],
        nomoto_gain: v[10],
        nomoto_time: v[11],
        heading_lambda: v[12],
        heading_kd: v[13],
        heading_k_sigma: v[14],
        boundary_layer: v[15],
        pitch_kp: v[16],
        pitch_kd: v[17],
        pitch_ki: v[18],
        heave_gain: v[19],
        cruise_speed: v[20],
        speed_kp: v[21],
        speed_ki: v[22],
        max_fin: v[23],
        max_fin_rate: v[24],
        max_thrust: v[25],
    }
}

/// MSS's mission without current: every waypoint is reached.
fn mss_mission(params: &AlosParams) -> (Vec<Sample>, AlosState) {
    let psi0 = (200f64).atan2(-20.0);
    fly(
        &MSS_WAYPOINTS,
        params,
        |_| [0.0; 3],
        start([0.0; 3], psi0, 1.0, [0.0; 3]),
        1400.0,
    )
}

#[test]
fn waypoints_switch_inside_the_sphere_of_acceptance() {
    let params = AlosParams::default();
    let (samples, alos) = mss_mission(&params);
    let mut switches = 0;
    for w in samples.windows(2) {
        let (a, b) = (&w[0].diagnostics, &w[1].diagnostics);
        if b.active_waypoint != a.active_waypoint {
            assert_eq!(
                b.active_waypoint,
                a.active_waypoint + 1,
                "one waypoint at a time"
            );
            assert!(
                a.switching,
                "t = {}: switched without being inside",
                w[0].time
            );
            let end = a.segment.end.unwrap();
            let p = &w[0].state;
            let d = ((p[0] - end[0]).powi(2) + (p[1] - end[1]).powi(2) + (p[2] - end[2]).powi(2))
                .sqrt();
            assert!(d < params.acceptance_radius, "t = {}: {d} m", w[0].time);
            switches += 1;
        } else {
            assert!(
                !a.switching,
                "t = {}: inside the sphere and no switch",
                w[0].time
            );
        }
    }
    println!(
        "switches: {switches}, last at {:?}",
        samples.last().map(|s| (s.state[0], s.state[1], s.state[2]))
    );
    assert_eq!(
        switches,
        MSS_WAYPOINTS.len() - 1,
        "every waypoint is reached"
    );
    assert_eq!(alos.active_waypoint(), MSS_WAYPOINTS.len() - 1);
}

#[test]
fn the_commands_do_not_step_at_a_switch() {
    let params = AlosParams::default();
    let (samples, _) = mss_mission(&params);
    let plant_state = |s: &Sample| s.state;
    let mut checked = 0;
    // Replay to each switch: the first output on the new segment, and the same output with the
    // active waypoint set back to the old one.
    let mut alos = AlosState::new(&MSS_WAYPOINTS, &params).unwrap();
    for (k, s) in samples.iter().enumerate() {
        let (command, d) = alos.output(s.time, &plant_state(s), &params).unwrap();
        assert_eq!(command, s.command);
        if k > 0 && d.active_waypoint != samples[k - 1].diagnostics.active_waypoint {
            let mut old = alos.clone();
            let mut v = old.dynamic_state();
            v[0] -= 1.0;
            old.set_dynamic_state(&v, &params).unwrap();
            let (old_command, od) = old.output(s.time, &s.state, &params).unwrap();
            // The segment enters the commands only through the LOS observer's state.
            assert_eq!(old_command, command);
            assert_eq!(
                [od.psi_ref, od.theta_ref, od.yaw_rate_ref, od.pitch_rate_ref],
                [d.psi_ref, d.theta_ref, d.yaw_rate_ref, d.pitch_rate_ref]
            );
            assert_eq!(
                [od.crab_horizontal, od.crab_vertical],
                [d.crab_horizontal, d.crab_vertical]
            );
            // …while the raw LOS command steps with the segment (not onto the last leg, which
            // continues the last segment's line).
            let stepped =
                (od.psi_los - d.psi_los).abs() > 1e-3 || (od.theta_los - d.theta_los).abs() > 1e-3;
            assert_eq!(stepped, d.segment.end.is_some(), "t = {}", s.time);
            // Across the switch the references move by one bounded observer step.
            let prev = &samples[k - 1].diagnostics;
            let bound = STEP * (params.max_yaw_rate + params.observer_gain * std::f64::consts::PI);
            assert!((d.psi_ref - prev.psi_ref).abs() <= bound);
            assert!(
                (d.theta_ref - prev.theta_ref).abs()
                    <= STEP
                        * (prev.pitch_rate_ref.abs() + params.observer_gain * std::f64::consts::PI)
            );
            checked += 1;
        }
        alos.advance(STEP, &params).unwrap();
    }
    assert_eq!(checked, MSS_WAYPOINTS.len() - 1);
}

#[test]
fn the_dynamic_state_restores_the_autopilot_exactly() {
    let params = AlosParams::default();
    let (samples, _) = mss_mission(&params);
    let mut a = AlosState::new(&MSS_WAYPOINTS, &params).unwrap();
    let mut b: Option<AlosState> = None;
    for (k, s) in samples.iter().enumerate().take(30_000) {
        let out_a = a.output(s.time, &s.state, &params).unwrap();
        if let Some(b) = b.as_mut() {
            assert_eq!(
                b.output(s.time, &s.state, &params).unwrap(),
                out_a,
                "t = {}",
                s.time
            );
            b.advance(STEP, &params).unwrap();
        }
        a.advance(STEP, &params).unwrap();
        if k == 9_000 {
            // A fresh autopilot given the numbers continues as the original.
            let mut fresh = AlosState::new(&MSS_WAYPOINTS, &params).unwrap();
            fresh
                .set_dynamic_state(&a.dynamic_state(), &params)
                .unwrap();
            b = Some(fresh);
        }
    }
    assert!(b.is_some());
}

#[test]
fn the_nomoto_gain_is_the_plants_turn_rate_at_full_rudder_over_full_rudder() {
    // MSS's recipe for K on this plant: from the thrust that holds the cruise speed, full
    // starboard rudder (negative in this plant's convention) until the turn is steady.
    let p = AlosParams::default();
    let plant = Vehicle::remus100();
    let x_uu = model::VehicleParams::remus100().to_array()
        [model::vehicle::parameter_index("X_uu").unwrap()];
    let thrust = -x_uu * p.cruise_speed * p.cruise_speed;
    let mut x = [0.0; 12];
    x[index::U] = p.cruise_speed;
    for _ in 0..(200.0 / STEP) as usize {
        x = plant
            .integrate(&x, &[thrust, 0.0, -p.max_fin], &[0.0; 3], STEP, STEP)
            .unwrap();
    }
    let k = x[index::R] / p.max_fin;
    assert!(
        (k - p.nomoto_gain).abs() < 0.02 * p.nomoto_gain,
        "{k} vs {}",
        p.nomoto_gain
    );
}
