//! PNG plots with plotters' bitmap backend (font and law colours from the `plotting` crate).

use std::error::Error;
use std::ops::Range;
use std::path::{Path, PathBuf};

use control::mission::{MissionLog, Sample};
use control::trajectory::Trajectory;
use control::Law;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::{ExperimentResult, LAWS, METRICS_FROM};

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type PlotResult<T = ()> = Result<T, Box<dyn Error>>;

/// Size of the time-series figures (pixels).
pub const FIGURE_SIZE: (u32, u32) = (1200, 900);

/// End of the zoomed command window (s).
pub const ZOOM_END: f64 = 60.0;

pub use plotting::{init_fonts, law_color, FONT};

fn law_style(law: Law) -> ShapeStyle {
    law_color(law).stroke_width(2)
}

/// One curve of a panel.
struct Curve {
    style: ShapeStyle,
    points: Vec<(f64, f64)>,
}

/// One time-series panel.
struct Panel {
    title: String,
    y_desc: String,
    curves: Vec<Curve>,
    /// Horizontal dashed lines (actuator limits).
    limits: Vec<f64>,
}

/// What a legend entry shows.
#[derive(Clone, Copy)]
enum Key {
    Line(ShapeStyle),
    Dashed(ShapeStyle),
    Dot(RGBColor),
}

/// Tick labels with as many decimals as the tick spacing of a `span`-wide axis needs, and no
/// `-0`.
fn tick_formatter(span: f64) -> impl Fn(&f64) -> String {
    let step = (span / 8.0).abs().max(1e-12);
    let decimals = (-step.log10()).ceil().clamp(0.0, 6.0) as usize;
    move |v: &f64| {
        let t = format!("{v:.decimals$}");
        if t.trim_start_matches('-')
            .chars()
            .all(|c| c == '0' || c == '.')
        {
            t.trim_start_matches('-').to_string()
        } else {
            t
        }
    }
}

fn y_range(panel: &Panel, x: &Range<f64>) -> Range<f64> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for c in &panel.curves {
        for &(t, v) in &c.points {
            if t >= x.start && t <= x.end && v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    for &l in &panel.limits {
        lo = lo.min(l);
        hi = hi.max(l);
    }
    if !lo.is_finite() {
        return -1.0..1.0;
    }
    let span = (hi - lo).max(1e-3);
    let pad = 0.08 * span;
    let mid = 0.5 * (hi + lo);
    let half = 0.5 * span + pad;
    (mid - half)..(mid + half)
}

fn dashed(
    points: Vec<(f64, f64)>,
    style: ShapeStyle,
) -> DashedLineSeries<std::vec::IntoIter<(f64, f64)>, i32> {
    DashedLineSeries::new(points, 10, 6, style)
}

/// A centred row of legend entries across `area`.
fn legend_strip(area: &Area, entries: &[(String, Key)]) -> PlotResult {
    let font = (FONT, 18).into_font().color(&BLACK);
    let (w, h) = area.dim_in_pixel();
    let (key_w, gap, pad) = (30i32, 28i32, 8i32);
    let widths: Vec<i32> = entries
        .iter()
        .map(|(label, _)| {
            area.estimate_text_size(label, &font)
                .map_or(10 * label.len() as i32, |(tw, _)| tw as i32)
        })
        .collect();
    let total: i32 = widths.iter().map(|tw| key_w + pad + tw).sum::<i32>()
        + gap * (entries.len() as i32 - 1).max(0);
    let mut x = ((w as i32 - total) / 2).max(0);
    let y = h as i32 / 2;
    for ((label, key), tw) in entries.iter().zip(&widths) {
        match *key {
            Key::Line(style) => area.draw(&PathElement::new(
                vec![(x, y), (x + key_w, y)],
                style.stroke_width(3),
            ))?,
            Key::Dashed(style) => {
                for k in 0..3 {
                    let x0 = x + k * 11;
                    area.draw(&PathElement::new(vec![(x0, y), (x0 + 7, y)], style))?;
                }
            }
            Key::Dot(color) => area.draw(&Circle::new((x + key_w / 2, y), 5, color.filled()))?,
        }
        area.draw(&Text::new(
            label.clone(),
            (x + key_w + pad, y - 10),
            font.clone(),
        ))?;
        x += key_w + pad + tw + gap;
    }
    Ok(())
}

fn law_keys(logs: &[(Law, &MissionLog)]) -> Vec<(String, Key)> {
    logs.iter()
        .map(|(law, _)| (law.short_name().to_string(), Key::Line(law_style(*law))))
        .collect()
}

const LIMIT_STYLE: ShapeStyle = ShapeStyle {
    color: RGBAColor(0, 0, 0, 0.6),
    filled: false,
    stroke_width: 2,
};

const MARK_STYLE: ShapeStyle = ShapeStyle {
    color: RGBAColor(0, 0, 0, 0.4),
    filled: false,
    stroke_width: 1,
};

fn draw_panel(area: &Area, panel: &Panel, x: Range<f64>, mark_from: bool) -> PlotResult {
    let y = y_range(panel, &x);
    let x_fmt = tick_formatter(x.end - x.start);
    let y_fmt = tick_formatter(y.end - y.start);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 22))
        .margin(10)
        .margin_right(24)
        .x_label_area_size(46)
        .y_label_area_size(84)
        .build_cartesian_2d(x.clone(), y.clone())?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(panel.y_desc.as_str())
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .x_labels(12)
        .y_labels(7)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .light_line_style(BLACK.mix(0.04))
        .bold_line_style(BLACK.mix(0.15))
        .draw()?;
    if mark_from && x.start < METRICS_FROM && x.end > METRICS_FROM {
        chart.draw_series(dashed(
            vec![(METRICS_FROM, y.start), (METRICS_FROM, y.end)],
            MARK_STYLE,
        ))?;
    }
    for &l in &panel.limits {
        chart.draw_series(dashed(vec![(x.start, l), (x.end, l)], LIMIT_STYLE))?;
    }
    let columns = chart.plotting_area().dim_in_pixel().0.max(1) as usize;
    // The roughest curve first, so that it does not hide the calmer ones.
    let mut order: Vec<(f64, &Curve)> = panel
        .curves
        .iter()
        .map(|c| (total_variation(&c.points, &x), c))
        .collect();
    order.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, c) in order {
        let pts = decimate(&c.points, &x, columns);
        // Separate segments, not one polyline: plotters joins wide polylines with mitres that
        // spike far out of the chart where a noisy signal reverses direction.
        chart.draw_series(
            pts.windows(2)
                .map(|w| PathElement::new(vec![w[0], w[1]], c.style)),
        )?;
    }
    Ok(())
}

/// `Σ |v_{k+1} − v_k|` over the points with `t` in `x`.
fn total_variation(points: &[(f64, f64)], x: &Range<f64>) -> f64 {
    points
        .windows(2)
        .filter(|w| w[0].0 >= x.start && w[1].0 <= x.end)
        .map(|w| (w[1].1 - w[0].1).abs())
        .filter(|d| d.is_finite())
        .sum()
}

/// The points of a time series with `t` in `x`, reduced to at most four per pixel column
/// (first, lowest, highest, last), which draws the same picture as all of them.
fn decimate(points: &[(f64, f64)], x: &Range<f64>, columns: usize) -> Vec<(f64, f64)> {
    let inside: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|&(t, v)| t >= x.start && t <= x.end && v.is_finite())
        .collect();
    if inside.len() <= 4 * columns {
        return inside;
    }
    let width = (x.end - x.start).max(f64::MIN_POSITIVE);
    let column = |t: f64| (((t - x.start) / width) * columns as f64) as usize;
    let mut out = Vec::with_capacity(4 * columns);
    let mut i = 0;
    while i < inside.len() {
        let col = column(inside[i].0);
        let mut j = i;
        let (mut lo, mut hi) = (i, i);
        while j < inside.len() && column(inside[j].0) == col {
            if inside[j].1 < inside[lo].1 {
                lo = j;
            }
            if inside[j].1 > inside[hi].1 {
                hi = j;
            }
            j += 1;
        }
        let mut keep = [i, lo, hi, j - 1];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(inside[k]);
                last = k;
            }
        }
        i = j;
    }
    out
}

/// A figure of stacked time-series panels under a title and a shared legend.
fn time_figure(
    path: &Path,
    title: &str,
    legend: &[(String, Key)],
    panels: &[Panel],
    x: Range<f64>,
    mark_from: bool,
) -> PlotResult {
    let root = BitMapBackend::new(path, FIGURE_SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let body = root.titled(title, (FONT, 28).into_font().style(FontStyle::Bold))?;
    let (strip, body) = body.split_vertically(36);
    let mut entries = legend.to_vec();
    if panels.iter().any(|p| !p.limits.is_empty()) {
        entries.push(("actuator limit".into(), Key::Dashed(LIMIT_STYLE)));
    }
    if mark_from && x.start < METRICS_FROM && x.end > METRICS_FROM {
        entries.push((
            format!("t = {METRICS_FROM:.0} s: metrics start"),
            Key::Dashed(MARK_STYLE),
        ));
    }
    legend_strip(&strip, &entries)?;
    let areas = body.split_evenly((panels.len(), 1));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel, x.clone(), mark_from)?;
    }
    root.present()?;
    Ok(())
}

/// The logs that exist, with their law.
fn logs(result: &ExperimentResult) -> Vec<(Law, &MissionLog)> {
    result
        .runs
        .iter()
        .filter_map(|r| r.log.as_ref().ok().map(|l| (r.law, l)))
        .collect()
}

fn curves(logs: &[(Law, &MissionLog)], f: impl Fn(&Sample) -> f64) -> Vec<Curve> {
    logs.iter()
        .map(|(law, log)| Curve {
            style: law_style(*law),
            points: log.samples.iter().map(|s| (s.time, f(s))).collect(),
        })
        .collect()
}

fn panel(title: &str, y_desc: &str, curves: Vec<Curve>) -> Panel {
    Panel {
        title: title.into(),
        y_desc: y_desc.into(),
        curves,
        limits: Vec::new(),
    }
}

fn end_time(logs: &[(Law, &MissionLog)]) -> f64 {
    logs.iter()
        .filter_map(|(_, l)| l.samples.last().map(|s| s.time))
        .fold(1.0, f64::max)
}

fn command_panels(logs: &[(Law, &MissionLog)], max_fin_deg: f64, max_thrust: f64) -> Vec<Panel> {
    let mut thrust = panel(
        &format!("Thrust (limits 0 and {max_thrust:.0} N)"),
        "thrust (N)",
        curves(logs, |s| s.command.thrust),
    );
    thrust.limits = vec![0.0, max_thrust];
    let mut stern = panel(
        &format!("Stern plane δs (limit ±{max_fin_deg:.1}°)"),
        "deflection (°)",
        curves(logs, |s| s.command.stern_plane.to_degrees()),
    );
    stern.limits = vec![-max_fin_deg, max_fin_deg];
    let mut rudder = panel(
        &format!("Rudder δr (limit ±{max_fin_deg:.1}°)"),
        "deflection (°)",
        curves(logs, |s| s.command.rudder.to_degrees()),
    );
    rudder.limits = vec![-max_fin_deg, max_fin_deg];
    vec![thrust, stern, rudder]
}

/// Expands the ranges so that one metre is as long on both axes of a `w`×`h` pixel plot.
fn equal_aspect(x: Range<f64>, y: Range<f64>, w: f64, h: f64) -> (Range<f64>, Range<f64>) {
    let (sx, sy) = (x.end - x.start, y.end - y.start);
    let scale = (sx / w).max(sy / h);
    let (cx, cy) = (0.5 * (x.start + x.end), 0.5 * (y.start + y.end));
    let (hx, hy) = (0.5 * scale * w, 0.5 * scale * h);
    ((cx - hx)..(cx + hx), (cy - hy)..(cy + hy))
}

fn bounds(points: impl Iterator<Item = (f64, f64)>) -> (Range<f64>, Range<f64>) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in points.filter(|(x, y)| x.is_finite() && y.is_finite()) {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !x0.is_finite() {
        return (0.0..1.0, 0.0..1.0);
    }
    let px = 0.05 * (x1 - x0).max(1.0);
    let py = 0.05 * (y1 - y0).max(1.0);
    ((x0 - px)..(x1 + px), (y0 - py)..(y1 + py))
}

const REF_STYLE: ShapeStyle = ShapeStyle {
    color: RGBAColor(0, 0, 0, 1.0),
    filled: false,
    stroke_width: 2,
};

const REST_STYLE: ShapeStyle = ShapeStyle {
    color: RGBAColor(0, 0, 0, 0.35),
    filled: false,
    stroke_width: 1,
};

/// Legend of the path plots.
fn path_keys(logs: &[(Law, &MissionLog)], rest: bool) -> Vec<(String, Key)> {
    let mut keys = vec![("reference".to_string(), Key::Dashed(REF_STYLE))];
    if rest {
        keys.push(("path not reached".into(), Key::Dashed(REST_STYLE)));
    }
    keys.extend(law_keys(logs));
    keys.push(("waypoints".into(), Key::Dot(BLACK)));
    keys
}

/// A 2D path chart: reference, rest of the path, the laws' tracks and the waypoints.
#[allow(clippy::too_many_arguments)]
fn path_chart(
    area: &Area,
    caption: &str,
    (x_desc, y_desc): (&str, &str),
    (x, y): (Range<f64>, Range<f64>),
    reference: Vec<(f64, f64)>,
    rest: Vec<(f64, f64)>,
    tracks: Vec<(Law, Vec<(f64, f64)>)>,
    waypoints: Vec<(f64, f64)>,
) -> PlotResult {
    let x_fmt = tick_formatter(x.end - x.start);
    let y_fmt = tick_formatter(y.end - y.start);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 22))
        .margin(10)
        .margin_right(24)
        .x_label_area_size(46)
        .y_label_area_size(84)
        .build_cartesian_2d(x, y)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .light_line_style(BLACK.mix(0.04))
        .bold_line_style(BLACK.mix(0.15))
        .draw()?;
    if !rest.is_empty() {
        chart.draw_series(DashedLineSeries::new(rest, 6, 6, REST_STYLE))?;
    }
    for (law, pts) in tracks {
        chart.draw_series(LineSeries::new(pts, law_style(law)))?;
    }
    chart.draw_series(dashed(reference, REF_STYLE))?;
    chart.draw_series(
        waypoints
            .into_iter()
            .map(|p| Circle::new(p, 5, BLACK.filled())),
    )?;
    Ok(())
}

/// North-east plan view (top) and depth along the path (bottom).
fn path_projections(
    path: &Path,
    title: &str,
    logs: &[(Law, &MissionLog)],
    traj: &Trajectory,
) -> PlotResult {
    let waypoints = traj.waypoints().points();
    let end = end_time(logs);
    let (flown, rest) = reference_curves(traj, end);
    let root = BitMapBackend::new(path, (1200, 1100)).into_drawing_area();
    root.fill(&WHITE)?;
    let body = root.titled(title, (FONT, 28).into_font().style(FontStyle::Bold))?;
    let (strip, body) = body.split_vertically(36);
    legend_strip(&strip, &path_keys(logs, !rest.is_empty()))?;
    let (top, bottom) = body.split_vertically(body.dim_in_pixel().1 * 62 / 100);

    // Plan view: x = east, y = north, equal scale.
    let ne = |p: &[f64; 3]| (p[1], p[0]);
    let tracks: Vec<(Law, Vec<(f64, f64)>)> = logs
        .iter()
        .map(|(law, l)| {
            (
                *law,
                l.samples.iter().map(|s| (s.state[1], s.state[0])).collect(),
            )
        })
        .collect();
    let (ex, ny) = bounds(
        tracks
            .iter()
            .flat_map(|(_, p)| p.iter().copied())
            .chain(waypoints.iter().map(ne))
            .chain(flown.iter().map(ne))
            .chain(rest.iter().map(ne)),
    );
    let (w, h) = top.dim_in_pixel();
    let ranges = equal_aspect(ex, ny, f64::from(w) - 130.0, f64::from(h) - 110.0);
    path_chart(
        &top,
        "Plan view (equal scale)",
        ("east (m)", "north (m)"),
        ranges,
        flown.iter().map(ne).collect(),
        rest.iter().map(ne).collect(),
        tracks,
        waypoints.iter().map(ne).collect(),
    )?;

    // Depth against the distance along the path: the vehicle's along-path coordinate is the
    // reference's arc length minus the along-track error.
    let along = |s: &Sample| traj.reference(s.time).arc_length - s.diagnostics.errors.along_track;
    let tracks: Vec<(Law, Vec<(f64, f64)>)> = logs
        .iter()
        .map(|(law, l)| {
            (
                *law,
                l.samples.iter().map(|s| (along(s), s.state[2])).collect(),
            )
        })
        .collect();
    let n = (end / 0.5).ceil().max(1.0) as usize;
    let reference: Vec<(f64, f64)> = (0..=n)
        .map(|k| {
            let r = traj.reference((k as f64 * 0.5).min(end));
            (r.arc_length, r.position[2])
        })
        .collect();
    let s_end = reference.last().map_or(0.0, |p| p.0);
    let length = traj.path().length();
    let rest: Vec<(f64, f64)> = if s_end < length {
        (0..=200)
            .map(|k| {
                let s = s_end + (length - s_end) * f64::from(k) / 200.0;
                (s, traj.path().sample(s).position[2])
            })
            .collect()
    } else {
        Vec::new()
    };
    let knots: Vec<(f64, f64)> = traj
        .path()
        .knot_arc_lengths()
        .iter()
        .zip(waypoints)
        .map(|(&s, p)| (s, p[2]))
        .collect();
    let (sx, dy) = bounds(
        tracks
            .iter()
            .flat_map(|(_, p)| p.iter().copied())
            .chain(reference.iter().copied())
            .chain(rest.iter().copied())
            .chain(knots.iter().copied()),
    );
    path_chart(
        &bottom,
        "Depth along the path (vertical scale exaggerated)",
        ("distance along the path (m)", "depth (m)"),
        (sx, dy.end..dy.start),
        reference,
        rest,
        tracks,
        knots,
    )?;
    root.present()?;
    Ok(())
}

/// The reference the vehicle was asked to fly over `[0, end]` (sampled every 0.5 s), and the
/// rest of the planned path when the mission ended before the last waypoint.
fn reference_curves(traj: &Trajectory, end: f64) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let n = (end / 0.5).ceil().max(1.0) as usize;
    let flown: Vec<[f64; 3]> = (0..=n)
        .map(|k| traj.reference((k as f64 * 0.5).min(end)).position)
        .collect();
    let s_end = traj.reference(end).arc_length;
    let length = traj.path().length();
    let rest = if s_end < length {
        let m = ((length - s_end) / 0.5).ceil().max(1.0) as usize;
        (0..=m)
            .map(|k| {
                traj.path()
                    .sample(s_end + (length - s_end) * k as f64 / m as f64)
                    .position
            })
            .collect()
    } else {
        Vec::new()
    };
    (flown, rest)
}

/// Vertical exaggeration of the 3D view.
pub const DEPTH_EXAGGERATION: f64 = 4.0;

/// A 3D view of the paths and the waypoints, seen from the south-west above: east to the
/// right, north away from the viewer, depth down.
fn path_3d(path: &Path, title: &str, logs: &[(Law, &MissionLog)], traj: &Trajectory) -> PlotResult {
    let waypoints = traj.waypoints().points();
    let (flown, rest) = reference_curves(traj, end_time(logs));
    let pts = || {
        logs.iter()
            .flat_map(|(_, l)| {
                l.samples
                    .iter()
                    .map(|s| [s.state[0], s.state[1], s.state[2]])
            })
            .chain(waypoints.iter().copied())
            .chain(flown.iter().copied())
            .chain(rest.iter().copied())
    };
    let (en, _) = bounds(pts().map(|p| (p[1], p[0])));
    let (nn, dd) = bounds(pts().map(|p| (p[0], p[2])));
    // Chart axes: x = east, y = −depth (up), z = −north (plotters' z points at the viewer).
    let up = (-dd.end)..(-dd.start);
    let back = (-nn.end)..(-nn.start);
    let root = BitMapBackend::new(path, (1200, 1000)).into_drawing_area();
    root.fill(&WHITE)?;
    let body = root.titled(title, (FONT, 28).into_font().style(FontStyle::Bold))?;
    let (strip, body) = body.split_vertically(36);
    legend_strip(&strip, &path_keys(logs, !rest.is_empty()))?;
    let mut chart = ChartBuilder::on(&body).margin(20).build_cartesian_3d(
        en.clone(),
        up.clone(),
        back.clone(),
    )?;
    // Metres to pixels on the horizontal axes, and exaggerated depth.
    let px_per_m = 760.0 / (en.end - en.start).max(nn.end - nn.start);
    chart.set_3d_pixel_range((
        ((en.end - en.start) * px_per_m) as i32,
        ((up.end - up.start) * px_per_m * DEPTH_EXAGGERATION) as i32,
        ((back.end - back.start) * px_per_m) as i32,
    ));
    chart.with_projection(|mut pb| {
        pb.yaw = PROJ_YAW;
        pb.pitch = PROJ_PITCH;
        pb.scale = 1.0;
        pb.into_matrix()
    });
    let fmt_neg = |v: &f64| format!("{:.0}", -v + 0.0);
    let fmt_m = |v: &f64| format!("{v:.0}");
    chart
        .configure_axes()
        .label_style((FONT, 15))
        .light_grid_style(BLACK.mix(0.06))
        .bold_grid_style(BLACK.mix(0.18))
        .max_light_lines(1)
        .x_formatter(&fmt_m)
        .y_formatter(&fmt_neg)
        .z_formatter(&fmt_neg)
        .draw()?;
    let axis_font = (FONT, 20).into_font().color(&BLACK);
    let mid = |r: &Range<f64>| 0.5 * (r.start + r.end);
    let (de, dn) = (0.1 * (en.end - en.start), 0.16 * (back.end - back.start));
    chart.draw_series([
        Text::new(
            "east (m)",
            (mid(&en), up.start, back.end + dn),
            axis_font.clone(),
        ),
        Text::new(
            "north (m)",
            (en.end + de, up.start, mid(&back)),
            axis_font.clone(),
        ),
        Text::new(
            "depth (m)",
            (en.start - de, up.end, back.end),
            axis_font.clone(),
        ),
    ])?;
    let to3 = |p: [f64; 3]| (p[1], -p[2], -p[0]);
    if !rest.is_empty() {
        chart.draw_series(DashedLineSeries::new(
            rest.iter().map(|&p| to3(p)),
            6,
            6,
            REST_STYLE,
        ))?;
    }
    for (law, log) in logs {
        chart.draw_series(LineSeries::new(
            log.samples
                .iter()
                .map(|s| to3([s.state[0], s.state[1], s.state[2]])),
            law_style(*law),
        ))?;
    }
    chart.draw_series(DashedLineSeries::new(
        flown.iter().map(|&p| to3(p)),
        10,
        6,
        REF_STYLE,
    ))?;
    chart.draw_series(
        waypoints
            .iter()
            .map(|&p| Circle::new(to3(p), 5, BLACK.filled())),
    )?;
    root.present()?;
    Ok(())
}

const PROJ_YAW: f64 = 0.6;
const PROJ_PITCH: f64 = 0.5;

fn stringify<T>(what: &Path, r: PlotResult<T>) -> Result<T, String> {
    r.map_err(|e| format!("plotting {}: {e}", what.display()))
}

fn position_panels(logs: &[(Law, &MissionLog)]) -> [Panel; 3] {
    [
        panel(
            "Along-track error (> 0: behind the reference)",
            "error (m)",
            curves(logs, |s| s.diagnostics.errors.along_track),
        ),
        panel(
            "Cross-track error (> 0: starboard of the path)",
            "error (m)",
            curves(logs, |s| s.diagnostics.errors.cross_track),
        ),
        panel(
            "Vertical error (> 0: below the path)",
            "error (m)",
            curves(logs, |s| s.diagnostics.errors.vertical),
        ),
    ]
}

/// A per-scenario plot: file name, short title (for links) and what it shows.
pub struct PlotKind {
    pub file: &'static str,
    pub title: &'static str,
}

/// The per-scenario plots, in the order they are drawn.
pub const PLOTS: &[PlotKind] = &[
    PlotKind {
        file: "path_3d.png",
        title: "3D path",
    },
    PlotKind {
        file: "path_projections.png",
        title: "plan and depth",
    },
    PlotKind {
        file: "position_errors.png",
        title: "position errors",
    },
    PlotKind {
        file: "position_errors_steady.png",
        title: "position errors after 50 s",
    },
    PlotKind {
        file: "attitude_errors.png",
        title: "attitude errors",
    },
    PlotKind {
        file: "commands.png",
        title: "commands",
    },
    PlotKind {
        file: "commands_zoom.png",
        title: "commands 0–60 s",
    },
];

/// Draws every plot of one scenario into `dir`; returns the files written.
pub fn plot_scenario(
    dir: &Path,
    result: &ExperimentResult,
    traj: &Trajectory,
) -> Result<Vec<PathBuf>, String> {
    init_fonts()?;
    let logs = logs(result);
    if logs.is_empty() {
        return Ok(Vec::new());
    }
    let title = &result.experiment.title;
    let end = end_time(&logs);
    let limits = control::ActuatorLimits::default();
    let max_fin = limits.max_fin.to_degrees();
    let keys = law_keys(&logs);
    let mut files = Vec::new();
    for kind in PLOTS {
        let p = dir.join(kind.file);
        let r = match kind.file {
            "path_3d.png" => path_3d(
                &p,
                &format!("{title}: 3D path (depth ×{DEPTH_EXAGGERATION:.0})"),
                &logs,
                traj,
            ),
            "path_projections.png" => path_projections(&p, &format!("{title}: path"), &logs, traj),
            "position_errors.png" => time_figure(
                &p,
                &format!("{title}: position errors"),
                &keys,
                &position_panels(&logs),
                0.0..end,
                true,
            ),
            "position_errors_steady.png" => time_figure(
                &p,
                &format!(
                    "{title}: position errors after the {METRICS_FROM:.0} s ramp (table window)"
                ),
                &keys,
                &position_panels(&logs),
                METRICS_FROM.min(end)..end,
                false,
            ),
            "attitude_errors.png" => time_figure(
                &p,
                &format!("{title}: attitude errors"),
                &keys,
                &[
                    panel(
                        "Pitch error θ_d − θ",
                        "error (°)",
                        curves(&logs, |s| s.diagnostics.pitch_error.to_degrees()),
                    ),
                    panel(
                        "Yaw error ψ_d − ψ",
                        "error (°)",
                        curves(&logs, |s| s.diagnostics.yaw_error.to_degrees()),
                    ),
                ],
                0.0..end,
                true,
            ),
            "commands.png" => time_figure(
                &p,
                &format!("{title}: commands"),
                &keys,
                &command_panels(&logs, max_fin, limits.max_thrust),
                0.0..end,
                true,
            ),
            "commands_zoom.png" => time_figure(
                &p,
                &format!("{title}: commands, 0–{ZOOM_END:.0} s"),
                &keys,
                &command_panels(&logs, max_fin, limits.max_thrust),
                0.0..ZOOM_END.min(end),
                true,
            ),
            other => unreachable!("no drawing for {other}"),
        };
        stringify(&p, r)?;
        files.push(p);
    }
    Ok(files)
}

/// 3D position RMS against the controller model error for every law (E2 plus E1 as the 0 %
/// point): lines for the uniform error, and at `+ε` the median (triangle) and worst (cross) of the
/// mixed-sign patterns, log scale; written to `<out>/e2_model_error_summary.png`; `None` when
/// no E2 case ran.
pub fn plot_model_error_summary(
    out: &Path,
    results: &[ExperimentResult],
    mixed: &[crate::MixedResult],
) -> Result<Option<PathBuf>, String> {
    let rows: Vec<&ExperimentResult> = results
        .iter()
        .filter(|r| r.experiment.group == "E1" || r.experiment.group == "E2")
        .collect();
    if !rows.iter().any(|r| r.experiment.group == "E2") {
        return Ok(None);
    }
    init_fonts()?;
    let path = out.join("e2_model_error_summary.png");
    let draw = || -> PlotResult {
        let series: Vec<(Law, Vec<(f64, f64)>)> = LAWS
            .iter()
            .map(|&law| {
                let mut pts: Vec<(f64, f64)> = rows
                    .iter()
                    .filter_map(|r| {
                        let m = r.run(law)?.metrics()?;
                        Some((100.0 * r.experiment.model_error, m.position.rms))
                    })
                    .collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                (law, pts)
            })
            .collect();
        // Mixed ensembles: (law, x, median, worst), x offset per law so markers do not overlap.
        let marks: Vec<(Law, f64, f64, f64)> = mixed
            .iter()
            .filter_map(|m| {
                let k = LAWS.iter().position(|&l| l == m.law)? as f64;
                let x = 100.0 * m.level + (k - 1.5) * 1.2;
                let cap = |v: f64| if v.is_finite() { v } else { 1e3 };
                Some((m.law, x, cap(m.median()?), cap(m.worst()?.1)))
            })
            .collect();
        let all = series
            .iter()
            .flat_map(|(_, p)| p.iter().map(|q| q.1))
            .chain(marks.iter().flat_map(|m| [m.2, m.3]))
            .filter(|v| v.is_finite() && *v > 0.0);
        let (lo, hi) = all.fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
        let (ymin, ymax) = if hi > 0.0 {
            (lo * 0.7, hi * 1.4)
        } else {
            (0.01, 1.0)
        };
        let root = BitMapBackend::new(&path, (1200, 800)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "E2: 3D position RMS vs hydrodynamic model error",
                (FONT, 28).into_font().style(FontStyle::Bold),
            )
            .margin(20)
            .margin_right(30)
            .x_label_area_size(56)
            .y_label_area_size(90)
            .build_cartesian_2d(-55.0..55.0, (ymin..ymax).log_scale())?;
        let x_fmt = tick_formatter(110.0);
        let y_fmt = |v: &f64| format!("{v:.3}");
        chart
            .configure_mesh()
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .x_desc("model error ε (%); lines: uniform; at +ε: median (triangle) and worst (cross) of the mixed-sign patterns")
            .y_desc(format!("3D position RMS after {METRICS_FROM:.0} s (m)"))
            .label_style((FONT, 18))
            .axis_desc_style((FONT, 20))
            .light_line_style(BLACK.mix(0.05))
            .bold_line_style(BLACK.mix(0.15))
            .draw()?;
        for (law, pts) in series {
            let style = law_color(law).stroke_width(3);
            chart
                .draw_series(LineSeries::new(pts.clone(), style))?
                .label(law.short_name())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
            chart.draw_series(
                pts.into_iter()
                    .map(move |p| Circle::new(p, 6, law_color(law).filled())),
            )?;
        }
        for (law, x, median, worst) in marks {
            let c = law_color(law);
            chart.draw_series(std::iter::once(TriangleMarker::new(
                (x, median),
                9,
                c.filled(),
            )))?;
            chart.draw_series(std::iter::once(Cross::new(
                (x, worst),
                8,
                c.stroke_width(3),
            )))?;
            chart.draw_series(LineSeries::new([(x, median), (x, worst)], c.mix(0.5)))?;
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 18))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.5))
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
        root.present()?;
        Ok(())
    };
    stringify(&path, draw())?;
    Ok(Some(path))
}
