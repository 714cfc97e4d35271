//! The measured state of the controller bench (`benches/control.rs`), shared with the
//! `step_instructions` example that counts the same work's instructions.

/// A state off the reference at cruise at time `t`: position a few centimetres away, attitude
/// 0.01 rad off the path's, surge 1.45 m/s, small lateral and angular rates.
pub fn state_at(traj: &control::trajectory::Trajectory, t: f64) -> [f64; 12] {
    let r = traj.reference(t);
    let tan = r.tangent;
    let mut x = [0.0; 12];
    x[0] = r.position[0] - 0.05;
    x[1] = r.position[1] + 0.08;
    x[2] = r.position[2] + 0.04;
    x[3] = 0.01;
    x[4] = (-tan[2]).atan2(tan[0].hypot(tan[1])) + 0.01;
    x[5] = tan[1].atan2(tan[0]) + 0.01;
    x[6] = 1.45;
    x[7] = 0.02;
    x[8] = -0.01;
    x[10] = -0.004;
    x[11] = 0.003;
    x
}
