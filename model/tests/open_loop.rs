//! Open-loop behaviour against Prestero's published responses (bands, not tuned values) and
//! the stability of the linearised planes.

use model::open_loop::*;
use model::VehicleParams;

fn prestero() -> VehicleParams {
    prestero_conditions(VehicleParams::remus100())
}

#[test]
fn stern_plane_pulse_is_near_prestero() {
    let r = stern_plane_pulse(&prestero(), (-4.0f64).to_radians(), 2.0, 6.0).unwrap();
    let peak = r.peak_pitch_change.to_degrees();
    assert!(
        (14.0..26.0).contains(&peak),
        "peak pitch change {peak} deg (Prestero ~20)"
    );
    assert!(
        r.depth_change_at_peak < 0.0,
        "stern plane -4 deg pitches up and rises"
    );
}

#[test]
fn rudder_step_turn_rate_is_near_prestero() {
    let r = rudder_step(&prestero(), 4.0f64.to_radians(), 10.0).unwrap();
    let rate = r.final_yaw_rate.to_degrees().abs();
    assert!(
        (6.0..14.0).contains(&rate),
        "yaw rate {rate} deg/s (Prestero ~10)"
    );
}

#[test]
fn thrust_from_rest_reaches_cruise() {
    let (t90, u) = thrust_from_rest(&prestero(), 60.0).unwrap();
    assert!((1.4..1.55).contains(&u), "speed after 60 s {u}");
    assert!(t90 > 5.0 && t90 < 40.0, "t90 {t90}");
}

#[test]
fn depth_and_lateral_planes_are_open_loop_unstable_pitch_only_is_stable() {
    let p = prestero();
    let max_re = |e: Vec<nalgebra::Complex<f64>>| e.iter().map(|c| c.re).fold(f64::MIN, f64::max);
    assert!(
        max_re(plane_eigenvalues(&p, &DEPTH_PLANE)) > 0.1,
        "depth plane should be unstable"
    );
    assert!(
        max_re(plane_eigenvalues(&p, &LATERAL_PLANE)) > 0.1,
        "lateral plane should be unstable"
    );
    assert!(
        max_re(plane_eigenvalues(&p, &PITCH_ONLY)) < 0.0,
        "pitch with heave frozen is stable"
    );
}
