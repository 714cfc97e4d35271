//! Tests of the trajectory planner (`control::trajectory`) and the LOS guidance
//! (`control::guidance`).

use std::f64::consts::{FRAC_PI_2, PI};

use control::guidance::{wrap_to_pi, Guidance, LosParams, SecondOrderFilter};
use control::trajectory::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn scale(a: [f64; 3], k: f64) -> [f64; 3] {
    [a[0] * k, a[1] * k, a[2] * k]
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn assert_vec_close(a: [f64; 3], b: [f64; 3], tol: f64, what: &str) {
    let d = norm(sub(a, b));
    assert!(
        d <= tol,
        "{what}: {a:?} vs {b:?} (|diff| = {d:e} > {tol:e})"
    );
}

/// A 3D test path with sharp-ish turns, a climb and a heading that crosses ±π.
fn twisty() -> Trajectory {
    let w = Waypoints::parse(
        "0,0,5; 30,0,8; 50,20,12; 40,45,10; 10,50,6; -10,30,9; -5,0,15; 20,-20,15",
    )
    .unwrap();
    Trajectory::new(w, 1.5, 50.0).unwrap()
}

/// Both test trajectories.
fn trajectories() -> Vec<(&'static str, Trajectory)> {
    vec![
        ("default mission", Trajectory::default_mission()),
        ("twisty", twisty()),
    ]
}

// ------------------------------------------------------------------------------------------
// Spline geometry
// ------------------------------------------------------------------------------------------

#[test]
fn spline_passes_through_every_waypoint() {
    for (name, tr) in trajectories() {
        let path = tr.path();
        let pts = tr.waypoints().points();
        assert_eq!(path.knot_arc_lengths().len(), pts.len());
        for (i, (s, p)) in path.knot_arc_lengths().iter().zip(pts).enumerate() {
            let at = path.sample(*s).position;
            assert_vec_close(at, *p, 1e-9, &format!("{name}: waypoint {i} at s = {s}"));
            let sigma = path.spline().knots()[i];
            let e = path.spline().evaluate(sigma);
            assert_vec_close(e.position, *p, 1e-9, &format!("{name}: spline knot {i}"));
        }
        assert!((path.knot_arc_lengths()[0]).abs() < 1e-12);
        assert!((path.knot_arc_lengths()[pts.len() - 1] - path.length()).abs() < 1e-9);
    }
}

#[test]
fn spline_is_c2_at_the_knots() {
    for (name, tr) in trajectories() {
        let spline = tr.path().spline();
        let knots = spline.knots();
        let mut third_jumps = 0.0_f64;
        for i in 1..spline.segment_count() {
            let h = knots[i] - knots[i - 1];
            let left = spline.evaluate_on_segment(i - 1, h);
            let right = spline.evaluate_on_segment(i, 0.0);
            let what = |d: &str| format!("{name}: knot {i}, {d} left vs right");
            assert_vec_close(left.position, right.position, 1e-9, &what("position"));
            assert_vec_close(left.d1, right.d1, 1e-10, &what("first derivative"));
            assert_vec_close(left.d2, right.d2, 1e-10, &what("second derivative"));
            third_jumps = third_jumps.max(norm(sub(left.d3, right.d3)));
        }
        // The spline is cubic: only C², so the third derivative must jump somewhere (this checks
        // that the comparison above is not trivially between identical evaluations).
        assert!(third_jumps > 1e-6, "{name}: no jump in p''' at all");

        // The same through the arc-length parametrisation, from both sides of each knot.
        let path = tr.path();
        for (i, s) in path.knot_arc_lengths().iter().enumerate().skip(1) {
            if i + 1 == path.knot_arc_lengths().len() {
                break;
            }
            let eps = 1e-7;
            let (l, r) = (path.sample(s - eps), path.sample(s + eps));
            let what = |d: &str| format!("{name}: knot {i}, arc-length {d}");
            assert_vec_close(l.tangent, r.tangent, 1e-6, &what("tangent"));
            assert_vec_close(
                l.second_derivative,
                r.second_derivative,
                1e-5,
                &what("second derivative"),
            );
        }
    }
}

#[test]
fn chord_tangent_end_condition_starts_along_the_first_leg() {
    let tr = Trajectory::default_mission();
    let start = tr.path().sample(0.0);
    assert_vec_close(start.tangent, [1.0, 0.0, 0.0], 1e-12, "start tangent");
    assert!(start.psi.abs() < 1e-12 && start.theta.abs() < 1e-12);

    let natural =
        Trajectory::with_end_condition(Waypoints::default_mission(), 1.5, 50.0, SplineEnd::Natural)
            .unwrap();
    let ns = natural.path().spline();
    let e0 = ns.evaluate(0.0);
    let e1 = ns.evaluate(ns.chord_length());
    assert!(
        norm(e0.d2) < 1e-12 && norm(e1.d2) < 1e-12,
        "natural ends have p'' = 0"
    );
}

#[test]
fn arc_length_parametrisation_has_unit_speed() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for (name, tr) in trajectories() {
        let path = tr.path();
        let len = path.length();
        let h = 1e-3;
        for _ in 0..500 {
            let s = rng.gen_range(h..len - h);
            let p = path.sample(s);
            assert!(
                (norm(p.tangent) - 1.0).abs() < 1e-12,
                "{name}: |t| at s = {s}"
            );
            // |dp/ds| from positions alone: this checks the quadrature and the inversion.
            let fd = scale(
                sub(path.sample(s + h).position, path.sample(s - h).position),
                0.5 / h,
            );
            assert!(
                (norm(fd) - 1.0).abs() < 1e-6,
                "{name}: |dp/ds| = {} at s = {s}",
                norm(fd)
            );
            assert_vec_close(fd, p.tangent, 1e-6, &format!("{name}: dp/ds at s = {s}"));
            // Second and third derivatives against differences of the first and second.
            let d2 = scale(
                sub(path.sample(s + h).tangent, path.sample(s - h).tangent),
                0.5 / h,
            );
            assert_vec_close(
                d2,
                p.second_derivative,
                1e-6,
                &format!("{name}: p_ss at {s}"),
            );
            let near_knot = path
                .knot_arc_lengths()
                .iter()
                .any(|k| (k - s).abs() < 2.0 * h);
            if !near_knot {
                let d3 = scale(
                    sub(
                        path.sample(s + h).second_derivative,
                        path.sample(s - h).second_derivative,
                    ),
                    0.5 / h,
                );
                assert_vec_close(
                    d3,
                    p.third_derivative,
                    1e-5,
                    &format!("{name}: p_sss at {s}"),
                );
            }
            assert!((p.curvature - norm(p.second_derivative)).abs() < 1e-15);
        }
        // Total length against a fine polyline (chord error O(κ² δ²)).
        let n = 200_000;
        let sigma_end = path.spline().chord_length();
        let mut prev = path.spline().evaluate(0.0).position;
        let mut poly = 0.0;
        for k in 1..=n {
            let q = path
                .spline()
                .evaluate(sigma_end * k as f64 / n as f64)
                .position;
            poly += norm(sub(q, prev));
            prev = q;
        }
        assert!(
            (poly - len).abs() < 1e-5,
            "{name}: length {len} vs polyline {poly}"
        );
        // σ(s) is increasing and s(σ) is its inverse at the knots.
        for (s, sigma) in path.knot_arc_lengths().iter().zip(path.spline().knots()) {
            assert!((path.sigma_at(*s) - sigma).abs() < 1e-9);
        }
    }
}

// ------------------------------------------------------------------------------------------
// Speed profile and reference
// ------------------------------------------------------------------------------------------

#[test]
fn speed_profile_ramps_cruises_and_stops() {
    let tr = Trajectory::default_mission();
    let sp = tr.speed_profile();
    let len = tr.path().length();
    assert_eq!(sp.cruise_speed(), 1.5);
    let at0 = sp.at(0.0);
    assert_eq!(
        (at0.arc_length, at0.speed, at0.acceleration),
        (0.0, 0.0, 0.0)
    );
    assert!((sp.at(50.0).speed - 1.5).abs() < 1e-12);
    assert!(
        (sp.at(50.0).arc_length - 37.5).abs() < 1e-9,
        "ramp covers U T / 2"
    );
    assert!((sp.at(120.0).speed - 1.5).abs() < 1e-12);
    assert!((sp.at(25.0).speed - 0.75).abs() < 1e-12, "S(1/2) = 1/2");
    // Decelerates over the last U T / 2 and stops exactly at the end.
    let t_end = sp.duration();
    assert!((sp.decel_start() - (50.0 + (len - 75.0) / 1.5)).abs() < 1e-9);
    let end = sp.at(t_end);
    assert_eq!((end.arc_length, end.speed), (len, 0.0));
    let after = tr.reference(t_end + 100.0);
    assert_vec_close(
        after.position,
        *tr.waypoints().points().last().unwrap(),
        1e-9,
        "hold",
    );
    assert_eq!(norm(after.velocity), 0.0);
    assert!((sp.at(t_end - 1e-6).arc_length - len).abs() < 1e-9);

    // Derivatives consistent with differences, everywhere, and continuous (incl. at the phase
    // switches 0, T, decel_start, end).
    let h = 1e-4;
    let mut t = -5.0;
    let mut max_accel: f64 = 0.0;
    let mut prev = sp.at(t);
    while t < t_end + 5.0 {
        let (a, b) = (sp.at(t - h), sp.at(t + h));
        let c = sp.at(t);
        assert!(
            ((b.arc_length - a.arc_length) / (2.0 * h) - c.speed).abs() < 1e-7,
            "ṡ at {t}"
        );
        assert!(
            ((b.speed - a.speed) / (2.0 * h) - c.acceleration).abs() < 1e-7,
            "s̈ at {t}"
        );
        assert!(
            ((b.acceleration - a.acceleration) / (2.0 * h) - c.jerk).abs() < 1e-6,
            "jerk {t}"
        );
        assert!(c.speed >= 0.0 && c.speed <= 1.5 + 1e-12);
        assert!(c.arc_length >= prev.arc_length, "s non-decreasing at {t}");
        assert!(
            (c.acceleration - prev.acceleration).abs() < 1e-3,
            "accel jump at {t}"
        );
        max_accel = max_accel.max(c.acceleration.abs());
        prev = c;
        t += 0.01;
    }
    for switch in [0.0, 50.0, sp.decel_start(), t_end] {
        let (l, r) = (sp.at(switch - 1e-9), sp.at(switch + 1e-9));
        assert!(
            (l.acceleration - r.acceleration).abs() < 1e-9,
            "accel at {switch}"
        );
        assert!((l.speed - r.speed).abs() < 1e-9, "speed at {switch}");
        assert!(
            l.acceleration.abs() < 1e-9,
            "accel zero at the ends of the ramps"
        );
    }
    // Peak acceleration of the quintic smoothstep: U/T · 30/16.
    assert!(
        (max_accel - 1.5 / 50.0 * 30.0 / 16.0).abs() < 1e-6,
        "max accel {max_accel}"
    );
}

#[test]
fn short_path_lowers_the_peak_speed() {
    let w = Waypoints::parse("0,0,5;30,0,5").unwrap();
    let tr = Trajectory::new(w, 1.5, 50.0).unwrap();
    let sp = tr.speed_profile();
    assert!((sp.cruise_speed() - 30.0 / 50.0).abs() < 1e-12);
    assert!((sp.duration() - 100.0).abs() < 1e-9);
    assert!((sp.at(sp.duration()).arc_length - 30.0).abs() < 1e-12);
    assert!((sp.at(50.0).arc_length - 15.0).abs() < 1e-9);
}

#[test]
fn reference_derivatives_match_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for (name, tr) in trajectories() {
        let h = 1e-3;
        let knot_s = tr.path().knot_arc_lengths().to_vec();
        for _ in 0..400 {
            let t = rng.gen_range(-2.0..tr.duration() + 2.0);
            let (rm, r0, rp) = (tr.reference(t - h), tr.reference(t), tr.reference(t + h));
            let fd = |a: [f64; 3], b: [f64; 3]| scale(sub(b, a), 0.5 / h);
            let what = |d: &str| format!("{name}: {d} at t = {t}");
            assert_vec_close(
                fd(rm.position, rp.position),
                r0.velocity,
                1e-6,
                &what("velocity"),
            );
            assert_vec_close(
                fd(rm.velocity, rp.velocity),
                r0.acceleration,
                1e-6,
                &what("acceleration"),
            );
            // |v| is the commanded along-track speed and v is along the tangent.
            assert!((norm(r0.velocity) - r0.along_track_speed).abs() < 1e-12);
            let near_knot = knot_s.iter().any(|k| (k - r0.arc_length).abs() < 4.0 * h);
            if !near_knot {
                assert_vec_close(
                    fd(rm.acceleration, rp.acceleration),
                    r0.jerk,
                    1e-5,
                    &what("jerk"),
                );
            }
            // Path angles: rates and accelerations against differences (ψ unwrapped).
            let dpsi = (rp.psi_path - rm.psi_path) / (2.0 * h);
            let dtheta = (rp.theta_path - rm.theta_path) / (2.0 * h);
            assert!((dpsi - r0.psi_path_rate).abs() < 1e-6, "{}", what("ψ̇_p"));
            assert!(
                (dtheta - r0.theta_path_rate).abs() < 1e-6,
                "{}",
                what("θ̇_p")
            );
            let ddpsi = (rp.psi_path_rate - rm.psi_path_rate) / (2.0 * h);
            let ddtheta = (rp.theta_path_rate - rm.theta_path_rate) / (2.0 * h);
            assert!((ddpsi - r0.psi_path_accel).abs() < 1e-5, "{}", what("ψ̈_p"));
            assert!(
                (ddtheta - r0.theta_path_accel).abs() < 1e-5,
                "{}",
                what("θ̈_p")
            );
            // The angles describe the tangent, with θ positive nose up (z' < 0).
            let [t_, _, _] = path_frame(r0.psi_path, r0.theta_path);
            assert_vec_close(t_, r0.tangent, 1e-12, &what("tangent from angles"));
        }
    }
}

#[test]
fn descending_path_has_negative_pitch() {
    let w = Waypoints::parse("0,0,5;100,0,15").unwrap();
    let tr = Trajectory::new(w, 1.5, 50.0).unwrap();
    let r = tr.reference(60.0);
    let expected = -(10.0_f64).atan2(100.0);
    assert!(
        (r.theta_path - expected).abs() < 1e-12,
        "θ_p = {}",
        r.theta_path
    );
    assert!(r.velocity[2] > 0.0, "descending: z increases");
}

#[test]
fn course_is_unwrapped_and_continuous() {
    // The default mission ends heading south: ψ_p must approach +π, not jump to −π.
    let tr = Trajectory::default_mission();
    let end = tr.reference(tr.duration());
    assert!(
        (end.psi_path - PI).abs() < 1e-9,
        "final course {}",
        end.psi_path
    );
    // A spiral of two full turns: the course grows past 4π continuously.
    let mut pts = vec![[0.0, 0.0, 5.0]];
    for k in 0..=24 {
        let a = k as f64 * PI / 6.0;
        pts.push([
            30.0 * a.sin() + 10.0,
            30.0 - 30.0 * a.cos(),
            5.0 + 0.5 * k as f64,
        ]);
    }
    let spiral = Trajectory::new(Waypoints::new(pts).unwrap(), 1.5, 50.0).unwrap();
    for (name, tr) in [("default", tr), ("spiral", spiral)] {
        let mut prev = tr.reference(0.0).psi_path;
        let mut t = 0.0;
        while t <= tr.duration() {
            let r = tr.reference(t);
            assert!(
                (r.psi_path - prev).abs() < 0.1,
                "{name}: ψ_p jumps at t = {t}"
            );
            assert!((wrap_to_pi(r.psi_path) - r.tangent[1].atan2(r.tangent[0])).abs() < 1e-9);
            prev = r.psi_path;
            t += 0.5;
        }
        if name == "spiral" {
            assert!(prev > 4.0 * PI - 0.5, "spiral course ends at {prev}");
        }
    }
}

#[test]
fn reference_is_finite_for_any_time() {
    let tr = Trajectory::default_mission();
    for t in [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        -1e300,
        1e300,
        0.0,
        -0.0,
    ] {
        let r = tr.reference(t);
        let all = [
            r.position,
            r.velocity,
            r.acceleration,
            r.jerk,
            r.tangent,
            [r.psi_path, r.theta_path, r.psi_path_rate],
            [r.theta_path_rate, r.psi_path_accel, r.theta_path_accel],
        ];
        assert!(
            all.iter().flatten().all(|v| v.is_finite()),
            "t = {t}: {r:?}"
        );
    }
}

// ------------------------------------------------------------------------------------------
// Default mission
// ------------------------------------------------------------------------------------------

#[test]
fn default_mission_requirements() {
    let tr = Trajectory::default_mission();
    let w = tr.waypoints();
    let st = tr.path().stats();
    let first = w.points()[0];
    println!("default mission: {} waypoints", w.len());
    println!(
        "  path length        {:.1} m (polyline {:.1} m)",
        st.length,
        w.polyline_length()
    );
    println!(
        "  duration           {:.1} s at 1.5 m/s, 50 s ramps",
        tr.duration()
    );
    println!(
        "  depth range        {:.2} .. {:.2} m",
        st.depth_range[0], st.depth_range[1]
    );
    println!("  max slope          {:.2}°", st.max_slope.to_degrees());
    println!("  min radius         {:.1} m", st.min_radius);
    println!(
        "  net / total turn   {:.1}° / {:.1}°",
        st.net_turn.to_degrees(),
        st.total_turn.to_degrees()
    );
    let turns: Vec<String> = w
        .turn_angles()
        .iter()
        .map(|a| format!("{:.1}", a.to_degrees()))
        .collect();
    println!("  waypoint turns [°] {}", turns.join(" "));

    assert!((350.0..=450.0).contains(&st.length), "length {}", st.length);
    assert!(st.depth_range[1] - st.depth_range[0] >= 10.0);
    assert!(st.max_slope <= 20f64.to_radians());
    assert!(st.min_radius >= 15.0, "min radius {}", st.min_radius);
    // Starts at rest at the first waypoint, heading north, level, at 5 m depth.
    assert_eq!(first, [0.0, 0.0, 5.0]);
    let r0 = tr.reference(0.0);
    assert!(r0.psi_path.abs() < 1e-12 && r0.theta_path.abs() < 1e-12);
    assert_eq!(r0.along_track_speed, 0.0);
    // A turn of at least 90° within 100 m of path: sample the course.
    let psi: Vec<(f64, f64)> = (0..=(st.length as usize))
        .map(|k| (k as f64, tr.path().sample(k as f64).psi))
        .collect();
    let mut best: f64 = 0.0;
    for (i, (s1, p1)) in psi.iter().enumerate() {
        for (s2, p2) in &psi[i..] {
            if s2 - s1 > 100.0 {
                break;
            }
            best = best.max((p2 - p1).abs());
        }
    }
    println!(
        "  largest course change within 100 m: {:.1}°",
        best.to_degrees()
    );
    assert!(best >= FRAC_PI_2, "largest turn {}", best.to_degrees());
    // The string format round-trips.
    assert_eq!(&Waypoints::parse(&w.to_fmu_string()).unwrap(), w);
}

// ------------------------------------------------------------------------------------------
// Parser
// ------------------------------------------------------------------------------------------

fn parse_err(s: &str) -> String {
    match Waypoints::parse(s) {
        Ok(w) => panic!("{s:?} was accepted: {w:?}"),
        Err(e) => e.to_string(),
    }
}

fn assert_mentions(message: &str, words: &[&str]) {
    for w in words {
        assert!(
            message.contains(w),
            "message {message:?} does not mention {w:?}"
        );
    }
}

#[test]
fn parser_accepts_the_documented_forms() {
    let expected = [[0.0, 0.0, 5.0], [10.0, -2.5, 6.0], [20.0, 1e1, 7.0]];
    for s in [
        "0,0,5;10,-2.5,6;20,1e1,7",
        " 0 , 0 , 5 ; 10,-2.5,6 ;\t20, 1e1 ,7 ; ",
        "0,0,5;10,-2.5,6;20,1e1,7;",
        "# header\n0,0,5\n\n10,-2.5,6   # comment\r\n20,1e1,7\n",
        "0,0,5;\n10,-2.5,6;\n20,1e1,7;\n",
        "+0,0,5;10,-2.5,6.0;20,10,7",
    ] {
        let w = Waypoints::parse(s).unwrap_or_else(|e| panic!("{s:?}: {e}"));
        assert_eq!(w.points(), &expected[..], "{s:?}");
    }
    assert_eq!(
        "0,0,5;1,0,5".parse::<Waypoints>().unwrap().len(),
        2,
        "FromStr"
    );
}

#[test]
fn parser_rejects_bad_input_with_a_message_naming_the_problem() {
    assert_mentions(&parse_err(""), &["empty"]);
    assert_mentions(&parse_err("  \n # only a comment\n"), &["empty"]);
    assert_mentions(&parse_err("1,2,3"), &["only 1 point", "at least two"]);
    assert_mentions(&parse_err("1,2,3;"), &["only 1 point"]);
    assert_mentions(
        &parse_err("0,0,0;1,2;3,4,5"),
        &["point 2", "3 comma-separated", "found 2", "\"1,2\""],
    );
    assert_mentions(&parse_err("0,0,0;1,2,3,4"), &["point 2", "found 4"]);
    assert_mentions(&parse_err("0,0,0;1 2 3"), &["point 2", "found 1"]);
    assert_mentions(
        &parse_err("0,0,0;1,abc,3"),
        &["point 2", "y (east)", "\"abc\"", "not a number"],
    );
    assert_mentions(
        &parse_err("0,0,0;1,,3"),
        &["point 2", "y (east)", "not a number"],
    );
    assert_mentions(
        &parse_err("0,0,0;1,2,NaN"),
        &["point 2", "z (down)", "NaN", "not finite"],
    );
    assert_mentions(
        &parse_err("0,0,0;inf,2,3"),
        &["point 2", "x (north)", "not finite"],
    );
    assert_mentions(&parse_err("0,0,0;1e999,2,3"), &["point 2", "not finite"]);
    assert_mentions(&parse_err("0,0,0;1e7,2,3"), &["point 2", "out of range"]);
    assert_mentions(&parse_err("0,0,0;;1,2,3"), &["point 2", "empty"]);
    assert_mentions(&parse_err(";0,0,0;1,2,3"), &["point 1", "empty"]);
    assert_mentions(
        &parse_err("0,0,0;1,1,1;1,1,1.0000001"),
        &["point 3", "duplicates"],
    );
    assert_mentions(
        &parse_err("0,0,0;1,1,1\n1,1,1"),
        &["point 3", "line 2", "duplicates"],
    );
    assert_mentions(
        &parse_err("0,0,0;10,0,0;0,0.1,0"),
        &["turns back", "point 2"],
    );
    assert_mentions(
        &parse_err("0,0,0;10,0,0;10,0.0,10;10,0,0"),
        &["turns back", "point 3"],
    );
    // Too many points and too much text.
    let many: String = (0..=MAX_WAYPOINTS).map(|i| format!("{i},0,5;")).collect();
    assert_mentions(&parse_err(&many), &["too many points", "10000"]);
    let huge = " ".repeat(MAX_INPUT_BYTES + 1);
    assert_mentions(&parse_err(&huge), &["too large"]);
    // Garbage tokens are truncated in the message.
    let long_token = format!("0,0,0;1,2,{}", "x".repeat(5000));
    assert!(parse_err(&long_token).len() < 300);
    // The same checks guard the direct constructor.
    assert!(Waypoints::new(vec![[0.0, 0.0, 0.0], [f64::NAN, 0.0, 0.0]]).is_err());
    assert!(Waypoints::new(vec![[0.0, 0.0, 0.0]]).is_err());
    // A sharp but not reversing turn is accepted by the parser.
    assert!(Waypoints::parse("0,0,0;10,0,0;0,3,0").is_ok());
}

#[test]
fn from_file_reads_csv_and_string_format() {
    let dir = std::env::temp_dir().join(format!("model-traj-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("w.csv");
    std::fs::write(&csv, "# x,y,z\n0,0,5\n40,0,5\n80,20,8\n").unwrap();
    assert_eq!(Waypoints::from_file(&csv).unwrap().len(), 3);
    let txt = dir.join("w.txt");
    std::fs::write(&txt, "0,0,5;40,0,5;80,20,8;").unwrap();
    assert_eq!(Waypoints::from_file(&txt).unwrap().len(), 3);
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "0,0,5\n40,zero,5\n").unwrap();
    assert_mentions(
        &Waypoints::from_file(&bad).unwrap_err().to_string(),
        &["point 2", "line 2", "\"zero\""],
    );
    let binary = dir.join("bin.csv");
    std::fs::write(&binary, [0xff_u8, 0xfe, 0x00, 0x31]).unwrap();
    assert_mentions(
        &Waypoints::from_file(&binary).unwrap_err().to_string(),
        &["UTF-8"],
    );
    let missing = dir.join("missing.csv");
    assert_mentions(
        &Waypoints::from_file(&missing).unwrap_err().to_string(),
        &["cannot read", "missing.csv"],
    );
    let preset = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../model/presets/waypoints.txt"
    );
    assert_eq!(
        Waypoints::from_file(preset).unwrap(),
        Waypoints::default_mission()
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Everything downstream of a successful parse must stay finite and panic-free.
fn exercise(w: Waypoints, rng: &mut ChaCha8Rng) {
    let Ok(tr) = Trajectory::new(w, 1.5, 50.0) else {
        return;
    };
    let mut g = Guidance::new(LosParams {
        integral_gain: 0.5,
        ..LosParams::default()
    })
    .unwrap();
    for _ in 0..10 {
        let t = rng.gen_range(-10.0..tr.duration() + 10.0);
        let r = tr.reference(t);
        let vals = [r.position, r.velocity, r.acceleration, r.jerk].concat();
        assert!(vals.iter().all(|v| v.is_finite()), "{r:?}");
        assert!([
            r.psi_path,
            r.psi_path_rate,
            r.psi_path_accel,
            r.theta_path_accel
        ]
        .iter()
        .all(|v| v.is_finite()));
        let pos = [
            rng.gen_range(-1e3..1e3),
            rng.gen_range(-1e3..1e3),
            rng.gen_range(-1e3..1e3),
        ];
        let e = tr.path_errors(pos, t);
        assert!(e.along_track.is_finite() && e.cross_track.is_finite() && e.vertical.is_finite());
        let a = g.update(0.1, &r, pos, [1.0, 0.0, 0.0]);
        assert!([
            a.psi,
            a.psi_rate,
            a.psi_accel,
            a.theta,
            a.theta_rate,
            a.theta_accel
        ]
        .iter()
        .all(|v| v.is_finite()));
    }
}

#[test]
fn parser_and_planner_never_panic_on_garbage() {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let alphabet: Vec<char> = "0123456789,,,;;;..--+eE naifNIy#\n\t\r€é\u{0}"
        .chars()
        .collect();
    let mut accepted = 0;
    for _ in 0..3000 {
        let len = rng.gen_range(0..120);
        let s: String = (0..len)
            .map(|_| alphabet[rng.gen_range(0..alphabet.len())])
            .collect();
        if let Ok(w) = Waypoints::parse(&s) {
            accepted += 1;
            exercise(w, &mut rng);
        }
    }
    for _ in 0..1000 {
        let len = rng.gen_range(0..200);
        let bytes: Vec<u8> = (0..len).map(|_| rng.gen()).collect();
        let s = String::from_utf8_lossy(&bytes);
        if let Ok(w) = Waypoints::parse(&s) {
            exercise(w, &mut rng);
        }
    }
    // Random edits of a valid mission string: most stay parseable, some break in every way.
    let base: Vec<char> = Waypoints::default_mission()
        .to_fmu_string()
        .chars()
        .collect();
    let mut mutated_ok = 0;
    for _ in 0..1500 {
        let mut chars = base.clone();
        for _ in 0..rng.gen_range(1..6) {
            let i = rng.gen_range(0..chars.len());
            match rng.gen_range(0..3) {
                0 => {
                    chars.remove(i);
                }
                1 => chars.insert(i, alphabet[rng.gen_range(0..alphabet.len())]),
                _ => chars[i] = alphabet[rng.gen_range(0..alphabet.len())],
            }
        }
        let s: String = chars.into_iter().collect();
        if let Ok(w) = Waypoints::parse(&s) {
            mutated_ok += 1;
            exercise(w, &mut rng);
        }
    }
    // Structured random point lists (valid syntax, wild geometry: tiny legs, huge legs,
    // hairpins, vertical climbs) reach the spline and the guidance.
    let mut built = 0;
    for _ in 0..400 {
        let n = rng.gen_range(2..12);
        let magnitude = [1e-5, 1e-3, 1.0, 100.0, 1e5][rng.gen_range(0..5)];
        let s: String = (0..n)
            .map(|_| {
                let c: Vec<String> = (0..3)
                    .map(|_| format!("{}", rng.gen_range(-1.0..1.0) * magnitude))
                    .collect();
                c.join(",")
            })
            .collect::<Vec<_>>()
            .join(";");
        if let Ok(w) = Waypoints::parse(&s) {
            if Trajectory::new(w.clone(), 1.5, 50.0).is_ok() {
                built += 1;
            }
            exercise(w, &mut rng);
        }
    }
    println!(
        "garbage accepted by the parser: {accepted}; edited missions accepted: {mutated_ok}; \
         random geometries built: {built}"
    );
    assert!(
        mutated_ok > 100,
        "the edited missions should often stay valid"
    );
    assert!(
        built > 50,
        "the structured inputs should mostly be valid paths"
    );
}

#[test]
fn trajectory_rejects_bad_arguments() {
    let w = Waypoints::default_mission();
    for (u, t) in [
        (0.0, 50.0),
        (-1.0, 50.0),
        (f64::NAN, 50.0),
        (1.5, 0.0),
        (1.5, f64::INFINITY),
    ] {
        let e = Trajectory::new(w.clone(), u, t).unwrap_err().to_string();
        assert!(e.contains("must be finite and positive"), "{e}");
    }
    // A vertical leg has no course.
    let e = Trajectory::new(Waypoints::parse("0,0,0;0,0,50").unwrap(), 1.5, 50.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("too steep"), "{e}");
}

// ------------------------------------------------------------------------------------------
// Path errors and guidance
// ------------------------------------------------------------------------------------------

#[test]
fn path_errors_measure_known_offsets() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for (name, tr) in trajectories() {
        for _ in 0..100 {
            let t = rng.gen_range(0.0..tr.duration());
            let r = tr.reference(t);
            let [tan, n_h, b] = path_frame(r.psi_path, r.theta_path);
            // n_h is horizontal and to starboard: rotating the horizontal tangent by +90°.
            assert!(n_h[2] == 0.0);
            let th = (tan[0] * tan[0] + tan[1] * tan[1]).sqrt();
            assert_vec_close(n_h, [-tan[1] / th, tan[0] / th, 0.0], 1e-12, "n_h");
            let (da, dc, dv) = (
                rng.gen_range(-5.0..5.0),
                rng.gen_range(-5.0..5.0),
                rng.gen_range(-5.0..5.0),
            );
            let p = add(
                add(add(r.position, scale(tan, -da)), scale(n_h, dc)),
                scale(b, dv),
            );
            let e = tr.path_errors(p, t);
            assert!((e.along_track - da).abs() < 1e-9, "{name}: along {e:?}");
            assert!((e.cross_track - dc).abs() < 1e-9, "{name}: cross {e:?}");
            assert!((e.vertical - dv).abs() < 1e-9, "{name}: vertical {e:?}");
        }
    }
    // Concrete signs on the first (northbound, level) leg of the default mission.
    let tr = Trajectory::default_mission();
    let r = tr.reference(60.0);
    let p = r.position;
    let e = tr.path_errors([p[0], p[1] + 2.0, p[2]], 60.0);
    assert!(
        (e.cross_track - 2.0).abs() < 0.05,
        "east of a northbound path = starboard: {e:?}"
    );
    let e = tr.path_errors([p[0], p[1], p[2] - 3.0], 60.0);
    assert!(
        (e.vertical + 3.0).abs() < 0.05,
        "shallower = above = negative: {e:?}"
    );
    let e = tr.path_errors([p[0] - 4.0, p[1], p[2]], 60.0);
    assert!(
        (e.along_track - 4.0).abs() < 0.05,
        "south of the reference = behind: {e:?}"
    );
}

#[test]
fn los_steers_back_toward_the_path() {
    let tr = Trajectory::default_mission();
    for t in [60.0, 140.0, 200.0, 290.0] {
        let r = tr.reference(t);
        let [_, n_h, b] = path_frame(r.psi_path, r.theta_path);
        let cmd = |offset: [f64; 3]| {
            let mut g = Guidance::new(LosParams::default()).unwrap();
            g.update(0.1, &r, add(r.position, offset), r.velocity)
        };
        // To starboard: command turns to port (smaller ψ), by atan(e/Δ).
        let a = cmd(scale(n_h, 5.0));
        assert!(
            a.psi < r.psi_path - 0.1,
            "t = {t}: starboard offset gives ψ_d = {}",
            a.psi
        );
        assert!((a.psi - (r.psi_path - 0.5f64.atan())).abs() < 1e-9);
        let a = cmd(scale(n_h, -5.0));
        assert!(a.psi > r.psi_path + 0.1, "t = {t}: port offset");
        // Above the path (too shallow): pitch nose down (θ_d < θ_p), which at forward speed
        // increases z. Below: pitch up.
        let a = cmd(scale(b, -4.0));
        assert!(a.theta < r.theta_path - 0.1, "t = {t}: above the path");
        let a = cmd(scale(b, 4.0));
        assert!(a.theta > r.theta_path + 0.1, "t = {t}: below the path");
        // On the path the command is the path attitude with its exact derivatives.
        let a = cmd([0.0; 3]);
        assert!((a.psi - r.psi_path).abs() < 1e-12 && (a.theta - r.theta_path).abs() < 1e-12);
        assert!((a.psi_rate - r.psi_path_rate).abs() < 1e-12);
        assert!((a.psi_accel - r.psi_path_accel).abs() < 1e-12);
        // Far above the path the pitch command saturates at -30°.
        let a = cmd(scale(b, -500.0));
        assert!(
            (a.theta + 30f64.to_radians()).abs() < 1e-12,
            "θ limit: {}",
            a.theta
        );
        // A nose-down command, flown at forward speed, increases the depth.
        let dir = path_frame(a.psi, a.theta)[0];
        assert!(dir[2] > 0.0);
    }
}

#[test]
fn reference_filter_converges_and_its_derivatives_are_consistent() {
    let mut f = SecondOrderFilter::new(0.8);
    let mut out = f.update(0.1, 2.0);
    let mut max = 0.0_f64;
    for _ in 0..400 {
        out = f.update(0.1, 2.0);
        max = max.max(out.value);
    }
    assert!((out.value - 2.0).abs() < 1e-9 && out.rate.abs() < 1e-9 && out.accel.abs() < 1e-8);
    assert!(
        max <= 2.0 + 1e-12,
        "critically damped: no overshoot ({max})"
    );
    // Exact discretisation: one big step equals many small ones.
    let (mut a, mut b) = (SecondOrderFilter::new(1.3), SecondOrderFilter::new(1.3));
    a.update(1.0, 0.7);
    for _ in 0..1000 {
        b.update(1e-3, 0.7);
    }
    assert!((a.state().0 - b.state().0).abs() < 1e-12 && (a.state().1 - b.state().1).abs() < 1e-12);
    // With a smooth input, the rate and accel outputs match differences of the outputs.
    let dt = 1e-3;
    let mut f = SecondOrderFilter::new(1.0);
    let input = |t: f64| (0.3 * t).sin() + 0.2 * (1.1 * t).cos();
    let outs: Vec<_> = (0..20_000)
        .map(|k| f.update(dt, input(k as f64 * dt)))
        .collect();
    for k in (100..outs.len() - 1).step_by(97) {
        let rate = (outs[k + 1].value - outs[k - 1].value) / (2.0 * dt);
        let accel = (outs[k + 1].rate - outs[k - 1].rate) / (2.0 * dt);
        assert!(
            (rate - outs[k].rate).abs() < 1e-4,
            "rate at step {k}: {rate} vs {}",
            outs[k].rate
        );
        assert!(
            (accel - outs[k].accel).abs() < 1e-3,
            "accel at {k}: {accel} vs {}",
            outs[k].accel
        );
    }
}

#[test]
fn guidance_outputs_are_smooth_and_consistent_along_a_run() {
    // A vehicle flown with the commanded attitude (perfect autopilot) from an offset start.
    let tr = Trajectory::default_mission();
    let dt = 0.01;
    let mut g = Guidance::new(LosParams::default()).unwrap();
    let mut p = [0.0, 3.0, 2.0];
    let mut outs = Vec::new();
    let mut t = 0.0;
    while t < 120.0 {
        let r = tr.reference(t);
        let a = g.update(dt, &r, p, [0.0; 3]);
        let speed = (r.along_track_speed + 0.1 * a.errors.along_track).max(0.0);
        p = add(p, scale(path_frame(a.psi, a.theta)[0], speed * dt));
        outs.push(a);
        t += dt;
    }
    for k in (1..outs.len() - 1).step_by(13) {
        let (m, c, n) = (outs[k - 1], outs[k], outs[k + 1]);
        let d = |a: f64, b: f64| (b - a) / (2.0 * dt);
        assert!(
            (d(m.psi, n.psi) - c.psi_rate).abs() < 2e-3,
            "ψ̇_d at step {k}"
        );
        assert!(
            (d(m.theta, n.theta) - c.theta_rate).abs() < 2e-3,
            "θ̇_d at step {k}"
        );
        assert!(
            (d(m.psi_rate, n.psi_rate) - c.psi_accel).abs() < 2e-2,
            "ψ̈_d at step {k}"
        );
        assert!(
            (d(m.theta_rate, n.theta_rate) - c.theta_accel).abs() < 2e-2,
            "θ̈_d at {k}"
        );
    }
}

/// Kinematic closed loop: the vehicle moves along its commanded attitude at
/// `ṡ + k·along_track`, plus a constant current. Returns the errors over the run.
fn fly(
    tr: &Trajectory,
    params: LosParams,
    start: [f64; 3],
    current: [f64; 3],
) -> Vec<(f64, PathErrors)> {
    let dt = 0.05;
    let mut g = Guidance::new(params).unwrap();
    let mut p = start;
    let mut v = [0.0; 3];
    let mut log = Vec::new();
    let mut t = 0.0;
    while t <= tr.duration() {
        let r = tr.reference(t);
        let a = g.update(dt, &r, p, v);
        let speed = (r.along_track_speed + 0.2 * a.errors.along_track).clamp(0.0, 2.5);
        v = add(scale(path_frame(a.psi, a.theta)[0], speed), current);
        p = add(p, scale(v, dt));
        log.push((t, a.errors));
        t += dt;
    }
    log
}

#[test]
fn los_brings_a_vehicle_back_onto_the_path() {
    let tr = Trajectory::default_mission();
    let log = fly(&tr, LosParams::default(), [0.0, 5.0, 2.0], [0.0; 3]);
    let late = |from: f64| {
        log.iter()
            .filter(|(t, _)| *t >= from && *t < tr.duration() - 10.0)
            .fold([0.0_f64; 2], |m, (_, e)| {
                [m[0].max(e.cross_track.abs()), m[1].max(e.vertical.abs())]
            })
    };
    let [cross, vertical] = late(150.0);
    println!("LOS from a 5 m / 3 m offset: max |e_y| = {cross:.3} m, max |e_z| = {vertical:.3} m after 150 s");
    assert!(cross < 0.5 && vertical < 0.5);
    // Without guidance corrections (huge lookahead) the offset would persist.
    let lazy = LosParams {
        lookahead_horizontal: 1e6,
        lookahead_vertical: 1e6,
        ..LosParams::default()
    };
    let log = fly(&tr, lazy, [0.0, 5.0, 2.0], [0.0; 3]);
    let e = log.iter().find(|(t, _)| *t >= 150.0).unwrap().1;
    assert!(e.cross_track.abs() > 2.0, "control experiment: {e:?}");
}

#[test]
fn integral_los_removes_the_offset_due_to_a_current() {
    let w = Waypoints::parse("0,0,5;600,0,5").unwrap();
    let tr = Trajectory::new(w, 1.5, 50.0).unwrap();
    let current = [0.0, 0.2, 0.05]; // east and downward drift
    let end_errors = |params: LosParams| {
        let log = fly(&tr, params, [0.0, 0.0, 5.0], current);
        log.iter().rfind(|(t, _)| *t <= 350.0).unwrap().1
    };
    let los = end_errors(LosParams::default());
    let ilos = end_errors(LosParams {
        integral_gain: 0.4,
        ..LosParams::default()
    });
    println!("steady errors in a 0.2 m/s cross current: LOS {los:?}, ILOS {ilos:?}");
    assert!(
        los.cross_track > 1.0,
        "plain LOS leaves a steady offset downstream: {los:?}"
    );
    assert!(ilos.cross_track.abs() < 0.1, "ILOS removes it: {ilos:?}");
    assert!(
        ilos.vertical.abs() < 0.1,
        "ILOS removes the vertical offset: {ilos:?}"
    );
}

#[test]
fn guidance_rejects_bad_parameters_and_survives_bad_inputs() {
    for bad in [
        LosParams {
            lookahead_horizontal: 0.0,
            ..LosParams::default()
        },
        LosParams {
            lookahead_vertical: f64::NAN,
            ..LosParams::default()
        },
        LosParams {
            integral_gain: -1.0,
            ..LosParams::default()
        },
        LosParams {
            max_pitch: 2.0,
            ..LosParams::default()
        },
        LosParams {
            filter_omega: 0.0,
            ..LosParams::default()
        },
    ] {
        let e = Guidance::new(bad).unwrap_err().to_string();
        assert!(e.contains("guidance parameter"), "{e}");
    }
    let tr = Trajectory::default_mission();
    let mut g = Guidance::new(LosParams {
        integral_gain: 1.0,
        ..LosParams::default()
    })
    .unwrap();
    let r = tr.reference(100.0);
    for (dt, p, v) in [
        (f64::NAN, [f64::NAN; 3], [f64::INFINITY; 3]),
        (-1.0, r.position, r.velocity),
        (1e9, [1e9, -1e9, 1e9], [1e9; 3]),
        (0.1, r.position, r.velocity),
    ] {
        let a = g.update(dt, &r, p, v);
        assert!(
            [
                a.psi,
                a.psi_rate,
                a.psi_accel,
                a.theta,
                a.theta_rate,
                a.theta_accel
            ]
            .iter()
            .all(|x| x.is_finite()),
            "{a:?}"
        );
        assert!(a.theta.abs() <= 30f64.to_radians() + 1e-12);
    }
    // LosParams deserialises from TOML with defaults for missing fields.
    let p: LosParams = toml::from_str("lookahead_horizontal = 15.0").unwrap();
    assert_eq!(p.lookahead_horizontal, 15.0);
    assert_eq!(p.filter_omega, LosParams::default().filter_omega);
}

#[test]
fn compact_default_waypoints_equal_the_preset_file() {
    use control::trajectory::{Waypoints, DEFAULT_WAYPOINTS};
    assert!(!DEFAULT_WAYPOINTS.contains('#') && !DEFAULT_WAYPOINTS.contains('\n'));
    assert_eq!(
        Waypoints::parse(DEFAULT_WAYPOINTS).unwrap(),
        Waypoints::default_mission()
    );
}
