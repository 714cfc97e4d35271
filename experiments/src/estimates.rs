//! What law 4 learns: its estimates over a mission from a wrong model, against the truth.

use std::path::{Path, PathBuf};

use control::mission::MissionConfig;
use control::{Controller, ControllerParams, ErrorPattern, Law};
use model::physics::{ADAPTIVE_COEFFICIENTS, N_ADAPTIVE};
use model::{Vehicle, VehicleParams};
use plotters::prelude::*;

use crate::plots::{init_fonts, FONT};

/// One law-4 mission's estimates, sampled every second.
#[derive(Debug, Clone)]
pub struct EstimateTrace {
    pub title: String,
    pub times: Vec<f64>,
    pub estimates: Vec<[f64; N_ADAPTIVE]>,
    pub prior: [f64; N_ADAPTIVE],
    pub truth: [f64; N_ADAPTIVE],
}

impl EstimateTrace {
    /// `|θ̂/θ − 1|` at the start and at the end, per coefficient.
    pub fn relative_errors(&self) -> Vec<(&'static str, f64, f64)> {
        let last = self.estimates.last().unwrap_or(&self.prior);
        (0..N_ADAPTIVE)
            .map(|i| {
                (
                    ADAPTIVE_COEFFICIENTS[i],
                    (self.prior[i] / self.truth[i] - 1.0).abs(),
                    (last[i] / self.truth[i] - 1.0).abs(),
                )
            })
            .collect()
    }
}

/// Flies the default mission (pure Rust, no current or noise) with law 4 from a model with
/// `model_error` spread by `pattern`, recording the estimates every second.
pub fn trace(
    title: &str,
    model_error: f64,
    pattern: ErrorPattern,
    duration: f64,
) -> Result<EstimateTrace, String> {
    let traj = crate::trajectory();
    let config = MissionConfig::for_trajectory(&traj);
    let params = ControllerParams {
        law: Law::Adaptive,
        model_error,
        model_error_pattern: pattern,
        ..Default::default()
    };
    let truth = VehicleParams::remus100();
    let mut c = Controller::new(params, &truth, traj).map_err(|e| e.to_string())?;
    let plant = Vehicle::remus100();
    let every = (1.0 / config.step).round() as usize;
    let n = (duration / config.step).round() as usize;
    let mut x = config.initial_state;
    let mut out = EstimateTrace {
        title: title.to_string(),
        times: Vec::new(),
        estimates: Vec::new(),
        prior: c.estimator().prior,
        truth: control::adaptive::coefficients(&truth),
    };
    for k in 0..=n {
        let t = k as f64 * config.step;
        if k % every == 0 {
            out.times.push(t);
            out.estimates.push(*c.estimates());
        }
        if k == n {
            break;
        }
        let (command, _) = c.output(t, &x).map_err(|e| format!("t = {t:.2} s: {e}"))?;
        x = plant
            .integrate(
                &x,
                &command.as_array(),
                &config.current,
                config.step,
                config.plant_step,
            )
            .map_err(|e| format!("t = {t:.2} s: {e}"))?;
        c.advance(config.step).map_err(|e| e.to_string())?;
    }
    Ok(out)
}

/// Colour of a coefficient by its group (added mass, drag, lift).
fn group_color(name: &str) -> RGBColor {
    if model::vehicle::ADDED_MASS_COEFFICIENTS.contains(&name) {
        RGBColor(0, 114, 178)
    } else if model::vehicle::DAMPING_COEFFICIENTS.contains(&name) {
        RGBColor(213, 94, 0)
    } else {
        RGBColor(0, 158, 115)
    }
}

/// Estimate / truth over time, one panel per trace, one line per coefficient (the ones that
/// moved most are labelled); written to `path`.
pub fn plot(path: &Path, traces: &[EstimateTrace]) -> Result<PathBuf, String> {
    init_fonts()?;
    let draw = || -> Result<(), Box<dyn std::error::Error>> {
        let root = BitMapBackend::new(path, (1400, 520 * traces.len() as u32)).into_drawing_area();
        root.fill(&WHITE)?;
        let panels = root.split_evenly((traces.len(), 1));
        for (panel, tr) in panels.iter().zip(traces) {
            let end = tr.times.last().copied().unwrap_or(1.0);
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!(
                        "{}: estimate / truth (blue added mass, vermillion drag, green lift)",
                        tr.title
                    ),
                    (FONT, 24),
                )
                .margin(16)
                .margin_right(150)
                .x_label_area_size(46)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..end, 0.0..2.6)?;
            chart
                .configure_mesh()
                .x_desc("time (s)")
                .y_desc("estimate / true value")
                .label_style((FONT, 16))
                .axis_desc_style((FONT, 18))
                .light_line_style(BLACK.mix(0.05))
                .draw()?;
            chart.draw_series(LineSeries::new(
                [(0.0, 1.0), (end, 1.0)],
                BLACK.stroke_width(2),
            ))?;
            let mut moved: Vec<(usize, f64)> = (0..N_ADAPTIVE)
                .map(|i| {
                    let last = tr.estimates.last().map_or(tr.prior[i], |e| e[i]);
                    (i, ((last - tr.prior[i]) / tr.truth[i]).abs())
                })
                .collect();
            moved.sort_by(|a, b| b.1.total_cmp(&a.1));
            for (rank, &(i, _)) in moved.iter().enumerate() {
                let name = ADAPTIVE_COEFFICIENTS[i];
                let pts: Vec<(f64, f64)> = tr
                    .times
                    .iter()
                    .zip(&tr.estimates)
                    .map(|(t, e)| (*t, (e[i] / tr.truth[i]).clamp(0.0, 2.6)))
                    .collect();
                let width = if rank < 6 { 3 } else { 1 };
                let last = *pts.last().unwrap_or(&(0.0, 1.0));
                chart.draw_series(LineSeries::new(
                    pts,
                    group_color(name)
                        .mix(if rank < 6 { 1.0 } else { 0.45 })
                        .stroke_width(width),
                ))?;
                if rank < 6 {
                    chart.draw_series(std::iter::once(Text::new(
                        name.to_string(),
                        (last.0 + end * 0.005, last.1),
                        (FONT, 15).into_font().color(&group_color(name)),
                    )))?;
                }
            }
        }
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path.to_path_buf())
}
