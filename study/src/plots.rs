//! The study's figures (plotters, bitmap backend; the font loader and the law colours are the
//! experiments crate's): error histograms per controller and the worst runs' trajectories.

use std::error::Error;
use std::ops::Range;
use std::path::Path;

use control::Law;
use plotters::prelude::*;
use plotting::{init_fonts, law_color};

use crate::engine::Trace;
use crate::metrics::MetricsRow;
use crate::spec::parse_law;
use crate::summary::ranked;

type PlotResult = Result<(), Box<dyn Error>>;

const FONT: &str = "sans-serif";

/// The histogram columns: metric, label.
const HIST_METRICS: [(&str, &str); 4] = [
    ("along_rms", "along-track RMS (m)"),
    ("cross_rms", "cross-track RMS (m)"),
    ("vertical_rms", "vertical RMS (m)"),
    ("rms_3d", "3D position RMS (m)"),
];

const BINS: usize = 40;

fn color(law: &str) -> RGBColor {
    parse_law(law)
        .map(law_color)
        .unwrap_or(RGBColor(80, 80, 80))
}

/// Log-spaced bin edges spanning the finite positive values (a decade at least).
fn log_edges(values: &[f64]) -> Vec<f64> {
    let pos: Vec<f64> = values
        .iter()
        .copied()
        .filter(|v| v.is_finite() && *v > 0.0)
        .collect();
    let (mut lo, mut hi) = pos
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    if pos.is_empty() {
        (lo, hi) = (1e-3, 1.0);
    }
    let (mut l0, mut l1) = (lo.log10().floor(), hi.log10().ceil());
    if l1 - l0 < 1.0 {
        l1 = l0 + 1.0;
    }
    if l1 - l0 > 6.0 {
        l0 = l1 - 6.0;
    }
    (0..=BINS)
        .map(|i| 10f64.powf(l0 + (l1 - l0) * i as f64 / BINS as f64))
        .collect()
}

/// Error-distribution histograms: one row per controller, one column per metric, log-x bins
/// shared down each column. Unfinished runs (∞) are counted in the panel title, not drawn.
pub fn histograms(path: &Path, title: &str, laws: &[Law], rows: &[MetricsRow]) -> PlotResult {
    init_fonts()?;
    let (w, h) = (1800u32, 260 + 300 * laws.len() as u32);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(60);
    top.titled(title, (FONT, 28))?;
    let panels = body.split_evenly((laws.len(), HIST_METRICS.len()));
    for (j, (metric, label)) in HIST_METRICS.iter().enumerate() {
        let all: Vec<f64> = rows.iter().map(|r| ranked(&r.metrics, metric)).collect();
        let edges = log_edges(&all);
        let x: Range<f64> = edges[0]..edges[BINS];
        for (i, law) in laws.iter().enumerate() {
            let name = law.short_name();
            let vals: Vec<f64> = rows
                .iter()
                .filter(|r| r.law == name)
                .map(|r| ranked(&r.metrics, metric))
                .collect();
            let mut counts = [0usize; BINS];
            let (mut below, mut inf) = (0usize, 0usize);
            for v in &vals {
                if v.is_infinite() {
                    inf += 1;
                } else if *v < edges[0] {
                    below += 1;
                } else {
                    let k = edges.partition_point(|e| e <= v).saturating_sub(1);
                    counts[k.min(BINS - 1)] += 1;
                }
            }
            counts[0] += below;
            let ymax = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
            let mut caption = format!("{name}: {label}");
            if inf > 0 {
                caption.push_str(&format!(" ({inf} unfinished)"));
            }
            let mut chart = ChartBuilder::on(&panels[i * HIST_METRICS.len() + j])
                .caption(caption, (FONT, 18))
                .margin(8)
                .margin_right(18)
                .x_label_area_size(36)
                .y_label_area_size(56)
                .build_cartesian_2d(x.clone().log_scale(), 0.0..ymax)?;
            chart
                .configure_mesh()
                .x_labels(8)
                .y_labels(5)
                .x_label_formatter(&|v| {
                    if *v >= 1.0 {
                        format!("{v:.0}")
                    } else {
                        format!("{v:.3}")
                            .trim_end_matches('0')
                            .trim_end_matches('.')
                            .to_owned()
                    }
                })
                .y_label_formatter(&|v| {
                    if (v - v.round()).abs() < 1e-9 {
                        format!("{v:.0}")
                    } else {
                        String::new()
                    }
                })
                .label_style((FONT, 14))
                .light_line_style(BLACK.mix(0.04))
                .bold_line_style(BLACK.mix(0.12))
                .draw()?;
            let c = color(name);
            chart.draw_series(counts.iter().enumerate().filter(|(_, &n)| n > 0).map(
                |(k, &n)| Rectangle::new([(edges[k], 0.0), (edges[k + 1], n as f64)], c.filled()),
            ))?;
        }
    }
    root.present()?;
    Ok(())
}

/// A worst run to draw.
pub struct WorstRun<'a> {
    pub law: Law,
    pub row: &'a MetricsRow,
    pub trace: &'a Trace,
}

/// The worst runs' trajectories: per controller, the plan view (east vs north) and the depth
/// over time, each run against its reference (dashed).
pub fn worst_cases(path: &Path, title: &str, laws: &[Law], runs: &[WorstRun]) -> PlotResult {
    init_fonts()?;
    let (w, h) = (1800u32, 80 + 520 * laws.len() as u32);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(60);
    top.titled(title, (FONT, 28))?;
    let rows = body.split_evenly((laws.len(), 1));
    for (i, law) in laws.iter().enumerate() {
        let mine: Vec<&WorstRun> = runs.iter().filter(|r| r.law == *law).collect();
        let (plan_area, depth_area) = rows[i].split_horizontally(w / 2);
        let name = law.short_name();
        // Plan view bounds over vehicle and reference.
        let pts = || {
            mine.iter().flat_map(|r| {
                r.trace
                    .position
                    .iter()
                    .chain(r.trace.reference.iter())
                    .filter(|p| p.iter().all(|v| v.is_finite()))
            })
        };
        let (mut e0, mut e1, mut n0, mut n1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for p in pts() {
            n0 = n0.min(p[0]);
            n1 = n1.max(p[0]);
            e0 = e0.min(p[1]);
            e1 = e1.max(p[1]);
        }
        if !e0.is_finite() {
            (e0, e1, n0, n1) = (-1.0, 1.0, -1.0, 1.0);
        }
        let pad = |a: f64, b: f64| {
            let m = 0.05 * (b - a).max(1.0);
            (a - m)..(b + m)
        };
        let shades = [1.0, 0.65, 0.4];
        let base = color(name);
        let shade = |k: usize| {
            let f = shades[k.min(shades.len() - 1)];
            let mix = |c: u8| (f64::from(c) * f + 255.0 * (1.0 - f)) as u8;
            RGBColor(mix(base.0), mix(base.1), mix(base.2))
        };
        let mut chart = ChartBuilder::on(&plan_area)
            .caption(format!("{name}: worst runs, plan view"), (FONT, 20))
            .margin(10)
            .margin_right(24)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(pad(e0, e1), pad(n0, n1))?;
        chart
            .configure_mesh()
            .x_desc("east (m)")
            .y_desc("north (m)")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .light_line_style(BLACK.mix(0.04))
            .bold_line_style(BLACK.mix(0.12))
            .draw()?;
        if let Some(r) = mine.first() {
            chart.draw_series(DashedLineSeries::new(
                r.trace.reference.iter().map(|p| (p[1], p[0])),
                8,
                6,
                BLACK.mix(0.6).stroke_width(2),
            ))?;
        }
        for (k, r) in mine.iter().enumerate() {
            let c = shade(k);
            chart
                .draw_series(LineSeries::new(
                    r.trace
                        .position
                        .iter()
                        .filter(|p| p.iter().all(|v| v.is_finite()))
                        .map(|p| (p[1], p[0])),
                    c.stroke_width(2),
                ))?
                .label(format!(
                    "run {} (case {}): 3D RMS {} m{}",
                    r.row.run,
                    r.row.case,
                    crate::summary::fmt(r.row.metrics.rms_3d),
                    if r.row.metrics.failed {
                        format!(", {}", r.row.metrics.failure_kind)
                    } else {
                        String::new()
                    }
                ))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.3))
            .label_font((FONT, 14))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
        // Depth over time.
        let tmax = mine
            .iter()
            .filter_map(|r| r.trace.time.last().copied())
            .fold(1.0f64, f64::max);
        let (mut z0, mut z1) = (f64::INFINITY, f64::NEG_INFINITY);
        for r in &mine {
            for p in r.trace.position.iter().chain(r.trace.reference.iter()) {
                if p[2].is_finite() {
                    z0 = z0.min(p[2]);
                    z1 = z1.max(p[2]);
                }
            }
        }
        if !z0.is_finite() {
            (z0, z1) = (0.0, 1.0);
        }
        let zr = pad(z0, z1);
        let mut chart = ChartBuilder::on(&depth_area)
            .caption(format!("{name}: worst runs, depth"), (FONT, 20))
            .margin(10)
            .margin_right(24)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..tmax, zr.end..zr.start)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc("depth (m)")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .light_line_style(BLACK.mix(0.04))
            .bold_line_style(BLACK.mix(0.12))
            .draw()?;
        if let Some(r) = mine.first() {
            chart.draw_series(DashedLineSeries::new(
                r.trace
                    .time
                    .iter()
                    .zip(&r.trace.reference)
                    .map(|(t, p)| (*t, p[2])),
                8,
                6,
                BLACK.mix(0.6).stroke_width(2),
            ))?;
        }
        for (k, r) in mine.iter().enumerate() {
            chart.draw_series(LineSeries::new(
                r.trace
                    .time
                    .iter()
                    .zip(&r.trace.position)
                    .filter(|(_, p)| p[2].is_finite())
                    .map(|(t, p)| (*t, p[2])),
                shade(k).stroke_width(2),
            ))?;
        }
    }
    root.present()?;
    Ok(())
}
