//! The per-law CSV time series: one row per communication point.
//!
//! Units are in the column names: `_m` metres, `_rad` radians, `_mps` m/s, `_radps` rad/s,
//! `_N` newtons; saturation flags are 0/1. Positions are NED (z = depth); the path errors follow
//! `model::trajectory::PathErrors` (along-track > 0: behind the reference; cross-track > 0: to
//! starboard; vertical > 0: below the path).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use model::mission::{MissionLog, Sample};

/// The header line (without the newline).
pub const HEADER: &str = "time_s,x_m,y_m,z_m,phi_rad,theta_rad,psi_rad,u_mps,v_mps,w_mps,\
p_radps,q_radps,r_radps,x_ref_m,y_ref_m,z_ref_m,theta_ref_rad,psi_ref_rad,u_ref_mps,\
along_track_m,cross_track_m,vertical_m,pitch_error_rad,yaw_error_rad,thrust_N,stern_plane_rad,\
rudder_rad,sat_thrust,sat_stern_plane,sat_rudder,gamma_along,gamma_pitch,gamma_yaw";

/// Number of columns.
pub fn columns() -> usize {
    HEADER.split(',').count()
}

/// One data row (without the newline).
pub fn row(s: &Sample) -> String {
    let d = &s.diagnostics;
    let mut line = String::with_capacity(512);
    let mut push = |v: f64| {
        if !line.is_empty() {
            line.push(',');
        }
        let _ = write!(line, "{v}");
    };
    push(s.time);
    s.state.iter().for_each(|&v| push(v));
    d.position_ref.iter().for_each(|&v| push(v));
    push(d.theta_ref);
    push(d.psi_ref);
    push(d.u_ref);
    push(d.errors.along_track);
    push(d.errors.cross_track);
    push(d.errors.vertical);
    push(d.pitch_error);
    push(d.yaw_error);
    s.command.as_array().iter().for_each(|&v| push(v));
    d.saturated
        .iter()
        .for_each(|&b| push(if b { 1.0 } else { 0.0 }));
    d.gamma.iter().for_each(|&v| push(v));
    line
}

/// Writes the log as CSV to `path`: the header, then one row per sample.
pub fn write(path: &Path, log: &MissionLog) -> Result<(), String> {
    let err = |e: std::io::Error| format!("writing {}: {e}", path.display());
    let file = std::fs::File::create(path).map_err(err)?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(w, "{HEADER}").map_err(err)?;
    for s in &log.samples {
        writeln!(w, "{}", row(s)).map_err(err)?;
    }
    w.flush().map_err(err)
}
