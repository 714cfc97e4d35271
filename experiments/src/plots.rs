//! PNG plots with plotters' bitmap backend.
//!
//! Text is drawn with plotters' `ab_glyph` renderer from a TrueType font read at run time
//! (no font is shipped): `$EXPERIMENTS_FONT` if set, else the first DejaVu Sans found in the
//! usual system font directories (Debian/Ubuntu: package `fonts-dejavu-core`).

use std::error::Error;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use model::control::Law;
use model::mission::{MissionLog, Sample};
use model::trajectory::Trajectory;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

use crate::{law_file_stem, ScenarioResult, LAWS, METRICS_FROM};

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type PlotResult<T = ()> = Result<T, Box<dyn Error>>;

/// Size of the time-series figures (pixels).
pub const FIGURE_SIZE: (u32, u32) = (1200, 900);

/// End of the zoomed command window (s).
pub const ZOOM_END: f64 = 60.0;

const FONT: &str = "sans-serif";

/// Where a DejaVu Sans (regular, bold) is looked for, in order.
const FONT_CANDIDATES: &[(&str, &str)] = &[
    (
        "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf",
    ),
    (
        "/usr/share/fonts/TTF/DejaVuSans.ttf",
        "/usr/share/fonts/TTF/DejaVuSans-Bold.ttf",
    ),
    (
        "/usr/share/fonts/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu/DejaVuSans-Bold.ttf",
    ),
    (
        "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans-Bold.ttf",
    ),
    (
        "/usr/local/share/fonts/DejaVuSans.ttf",
        "/usr/local/share/fonts/DejaVuSans-Bold.ttf",
    ),
    (
        "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
        "/usr/share/fonts/truetype/liberation/LiberationSans-Bold.ttf",
    ),
];

fn load_font(path: &Path) -> Result<&'static [u8], String> {
    let bytes = std::fs::read(path).map_err(|e| format!("reading font {}: {e}", path.display()))?;
    Ok(Box::leak(bytes.into_boxed_slice()))
}

fn register(bytes: &'static [u8], style: FontStyle, path: &Path) -> Result<(), String> {
    for family in [FONT, "serif", "monospace"] {
        register_font(family, style, bytes)
            .map_err(|_| format!("{} is not a usable TrueType font", path.display()))?;
    }
    Ok(())
}

fn init_fonts_once() -> Result<(), String> {
    let (regular, bold) = match std::env::var_os("EXPERIMENTS_FONT") {
        Some(p) => (PathBuf::from(p), None),
        None => {
            let found = FONT_CANDIDATES
                .iter()
                .find(|(r, _)| Path::new(r).is_file())
                .ok_or_else(|| {
                    format!(
                        "no TrueType font found for the plots (looked for {}). Install DejaVu \
                         (Debian/Ubuntu: `apt-get install fonts-dejavu-core`) or set \
                         EXPERIMENTS_FONT to a .ttf file",
                        FONT_CANDIDATES
                            .iter()
                            .map(|(r, _)| *r)
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                })?;
            (PathBuf::from(found.0), Some(PathBuf::from(found.1)))
        }
    };
    let bytes = load_font(&regular)?;
    register(bytes, FontStyle::Normal, &regular)?;
    let bold_bytes = match bold.filter(|b| b.is_file()) {
        Some(b) => load_font(&b)?,
        None => bytes,
    };
    register(bold_bytes, FontStyle::Bold, &regular)?;
    Ok(())
}

/// Loads and registers the plot font (once per process).
pub fn init_fonts() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(init_fonts_once).clone()
}

/// Line colour of each law (colour-blind-safe blue / vermillion / bluish green).
pub fn law_color(law: Law) -> RGBColor {
    match law {
        Law::DynamicStateFeedback => RGBColor(0, 114, 178),
        Law::Pid => RGBColor(213, 94, 0),
        Law::Extended => RGBColor(0, 158, 115),
    }
}

fn law_style(law: Law) -> ShapeStyle {
    law_color(law).stroke_width(2)
}

/// One curve of a panel.
struct Curve {
    label: String,
    style: ShapeStyle,
    points: Vec<(f64, f64)>,
}

/// One time-series panel.
struct Panel {
    title: String,
    y_desc: String,
    curves: Vec<Curve>,
    /// Horizontal dashed lines (e.g. actuator limits), with a legend label.
    limits: Vec<f64>,
    limit_label: Option<String>,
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

fn dashed(points: Vec<(f64, f64)>, style: ShapeStyle) -> DashedLineSeries<std::vec::IntoIter<(f64, f64)>, i32> {
    DashedLineSeries::new(points, 10, 6, style)
}

fn draw_panel(area: &Area, panel: &Panel, x: Range<f64>, mark_from: bool) -> PlotResult {
    let y = y_range(panel, &x);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 22))
        .margin(12)
        .margin_right(24)
        .x_label_area_size(48)
        .y_label_area_size(84)
        .build_cartesian_2d(x.clone(), y.clone())?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(panel.y_desc.as_str())
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .light_line_style(BLACK.mix(0.05))
        .bold_line_style(BLACK.mix(0.15))
        .draw()?;
    if mark_from && x.start < METRICS_FROM && x.end > METRICS_FROM {
        chart.draw_series(dashed(
            vec![(METRICS_FROM, y.start), (METRICS_FROM, y.end)],
            BLACK.mix(0.4).stroke_width(1),
        ))?;
    }
    if !panel.limits.is_empty() {
        for (i, &l) in panel.limits.iter().enumerate() {
            let s = chart.draw_series(dashed(
                vec![(x.start, l), (x.end, l)],
                BLACK.mix(0.6).stroke_width(2),
            ))?;
            if i == 0 {
                if let Some(label) = &panel.limit_label {
                    s.label(label.as_str()).legend(|(px, py)| {
                        PathElement::new(vec![(px, py), (px + 24, py)], BLACK.mix(0.6).stroke_width(2))
                    });
                }
            }
        }
    }
    for c in &panel.curves {
        let style = c.style;
        let pts = c
            .points
            .iter()
            .copied()
            .filter(|&(t, _)| t >= x.start && t <= x.end);
        chart
            .draw_series(LineSeries::new(pts, style))?
            .label(c.label.as_str())
            .legend(move |(px, py)| {
                PathElement::new(vec![(px, py), (px + 24, py)], style.stroke_width(3))
            });
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

fn time_figure(
    path: &Path,
    title: &str,
    panels: &[Panel],
    x: Range<f64>,
    mark_from: bool,
) -> PlotResult {
    let root = BitMapBackend::new(path, FIGURE_SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let body = root.titled(title, (FONT, 28).into_font().style(FontStyle::Bold))?;
    let areas = body.split_evenly((panels.len(), 1));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel, x.clone(), mark_from)?;
    }
    root.present()?;
    Ok(())
}

/// The logs that exist, with their law.
fn logs(result: &ScenarioResult) -> Vec<(Law, &MissionLog)> {
    result
        .runs
        .iter()
        .filter_map(|r| r.log.as_ref().ok().map(|l| (r.law, l)))
        .collect()
}

fn curves(logs: &[(Law, &MissionLog)], f: impl Fn(&Sample) -> f64) -> Vec<Curve> {
    logs.iter()
        .map(|(law, log)| Curve {
            label: law.short_name().to_string(),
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
        limit_label: None,
    }
}

fn end_time(logs: &[(Law, &MissionLog)]) -> f64 {
    logs.iter()
        .filter_map(|(_, l)| l.samples.last().map(|s| s.time))
        .fold(1.0, f64::max)
}

fn command_panels(logs: &[(Law, &MissionLog)], max_fin_deg: f64, max_thrust: f64) -> Vec<Panel> {
    let mut thrust = panel("Thrust", "thrust (N)", curves(logs, |s| s.command.thrust));
    thrust.limits = vec![0.0, max_thrust];
    thrust.limit_label = Some("limits".into());
    let mut stern = panel(
        "Stern plane δs",
        "deflection (°)",
        curves(logs, |s| s.command.stern_plane.to_degrees()),
    );
    stern.limits = vec![-max_fin_deg, max_fin_deg];
    stern.limit_label = Some(format!("±{max_fin_deg:.1}° limit"));
    let mut rudder = panel(
        "Rudder δr",
        "deflection (°)",
        curves(logs, |s| s.command.rudder.to_degrees()),
    );
    rudder.limits = vec![-max_fin_deg, max_fin_deg];
    rudder.limit_label = Some(format!("±{max_fin_deg:.1}° limit"));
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

/// North-east plan view (top) and depth along the path (bottom).
fn path_projections(
    path: &Path,
    title: &str,
    logs: &[(Law, &MissionLog)],
    traj: &Trajectory,
) -> PlotResult {
    let waypoints = traj.waypoints().points();
    let reference: Vec<[f64; 3]> = logs
        .first()
        .map(|(_, l)| l.samples.iter().map(|s| s.diagnostics.position_ref).collect())
        .unwrap_or_default();
    let root = BitMapBackend::new(path, (1200, 1100)).into_drawing_area();
    root.fill(&WHITE)?;
    let body = root.titled(title, (FONT, 28).into_font().style(FontStyle::Bold))?;
    let (top, bottom) = body.split_vertically(body.dim_in_pixel().1 * 62 / 100);

    // Plan view: x = east, y = north, equal scale.
    let all_ne = logs
        .iter()
        .flat_map(|(_, l)| l.samples.iter().map(|s| (s.state[1], s.state[0])))
        .chain(waypoints.iter().map(|p| (p[1], p[0])))
        .chain(reference.iter().map(|p| (p[1], p[0])));
    let (ex, ny) = bounds(all_ne);
    let (w, h) = top.dim_in_pixel();
    let (ex, ny) = equal_aspect(ex, ny, f64::from(w) - 130.0, f64::from(h) - 110.0);
    let mut chart = ChartBuilder::on(&top)
        .caption("Plan view (equal scale)", (FONT, 22))
        .margin(12)
        .margin_right(24)
        .x_label_area_size(48)
        .y_label_area_size(84)
        .build_cartesian_2d(ex, ny)?;
    chart
        .configure_mesh()
        .x_desc("east (m)")
        .y_desc("north (m)")
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .light_line_style(BLACK.mix(0.05))
        .bold_line_style(BLACK.mix(0.15))
        .draw()?;
    let ref_style = BLACK.stroke_width(2);
    chart
        .draw_series(dashed(
            reference.iter().map(|p| (p[1], p[0])).collect(),
            ref_style,
        ))?
        .label("reference")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], ref_style));
    for (law, log) in logs {
        let style = law_style(*law);
        chart
            .draw_series(LineSeries::new(
                log.samples.iter().map(|s| (s.state[1], s.state[0])),
                style,
            ))?
            .label(law.short_name())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style.stroke_width(3)));
    }
    chart
        .draw_series(
            waypoints
                .iter()
                .map(|p| Circle::new((p[1], p[0]), 5, BLACK.filled())),
        )?
        .label("waypoints")
        .legend(|(x, y)| Circle::new((x + 12, y), 5, BLACK.filled()));
    chart
        .configure_series_labels()
        .label_font((FONT, 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .position(SeriesLabelPosition::LowerLeft)
        .draw()?;

    // Depth against the distance along the path: the vehicle's along-path coordinate is the
    // reference's arc length minus the along-track error.
    let along = |s: &Sample| traj.reference(s.time).arc_length - s.diagnostics.errors.along_track;
    let knots = traj.path().knot_arc_lengths();
    let depth_pts: Vec<(Law, Vec<(f64, f64)>)> = logs
        .iter()
        .map(|(law, l)| (*law, l.samples.iter().map(|s| (along(s), s.state[2])).collect()))
        .collect();
    let ref_pts: Vec<(f64, f64)> = logs
        .first()
        .map(|(_, l)| {
            l.samples
                .iter()
                .map(|s| (traj.reference(s.time).arc_length, s.diagnostics.position_ref[2]))
                .collect()
        })
        .unwrap_or_default();
    let (sx, dy) = bounds(
        depth_pts
            .iter()
            .flat_map(|(_, p)| p.iter().copied())
            .chain(ref_pts.iter().copied())
            .chain(knots.iter().zip(waypoints).map(|(&s, p)| (s, p[2]))),
    );
    let mut chart = ChartBuilder::on(&bottom)
        .caption("Depth along the path (depth exaggerated)", (FONT, 22))
        .margin(12)
        .margin_right(24)
        .x_label_area_size(48)
        .y_label_area_size(84)
        .build_cartesian_2d(sx, dy.end..dy.start)?;
    chart
        .configure_mesh()
        .x_desc("distance along the path (m)")
        .y_desc("depth (m)")
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .light_line_style(BLACK.mix(0.05))
        .bold_line_style(BLACK.mix(0.15))
        .draw()?;
    chart
        .draw_series(dashed(ref_pts, ref_style))?
        .label("reference")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], ref_style));
    for (law, pts) in depth_pts {
        let style = law_style(law);
        chart
            .draw_series(LineSeries::new(pts, style))?
            .label(law.short_name())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style.stroke_width(3)));
    }
    chart
        .draw_series(
            knots
                .iter()
                .zip(waypoints)
                .map(|(&s, p)| Circle::new((s, p[2]), 5, BLACK.filled())),
        )?
        .label("waypoints")
        .legend(|(x, y)| Circle::new((x + 12, y), 5, BLACK.filled()));
    chart
        .configure_series_labels()
        .label_font((FONT, 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    root.present()?;
    Ok(())
}

/// A 3D view (east, up, north) of the paths and the waypoints.
fn path_3d(path: &Path, title: &str, logs: &[(Law, &MissionLog)], traj: &Trajectory) -> PlotResult {
    let waypoints = traj.waypoints().points();
    let reference: Vec<[f64; 3]> = logs
        .first()
        .map(|(_, l)| l.samples.iter().map(|s| s.diagnostics.position_ref).collect())
        .unwrap_or_default();
    let pts = || {
        logs.iter()
            .flat_map(|(_, l)| l.samples.iter().map(|s| [s.state[0], s.state[1], s.state[2]]))
            .chain(waypoints.iter().copied())
            .chain(reference.iter().copied())
    };
    let (en, _) = bounds(pts().map(|p| (p[1], p[0])));
    let (nn, dd) = bounds(pts().map(|p| (p[0], p[2])));
    // Axes: x = east, y = height (−depth), z = north.
    let root = BitMapBackend::new(path, (1200, 1000)).into_drawing_area();
    root.fill(&WHITE)?;
    let body = root.titled(title, (FONT, 28).into_font().style(FontStyle::Bold))?;
    let up = (-dd.end)..(-dd.start);
    let mut chart = ChartBuilder::on(&body)
        .margin(30)
        .build_cartesian_3d(en.clone(), up.clone(), nn.clone())?;
    chart.with_projection(|mut pb| {
        pb.yaw = 0.55;
        pb.pitch = 0.35;
        pb.scale = 0.8;
        pb.into_matrix()
    });
    let fmt_depth = |v: &f64| format!("{:.0}", -v);
    let fmt_m = |v: &f64| format!("{v:.0}");
    chart
        .configure_axes()
        .label_style((FONT, 15))
        .light_grid_style(BLACK.mix(0.08))
        .bold_grid_style(BLACK.mix(0.2))
        .max_light_lines(2)
        .x_formatter(&fmt_m)
        .y_formatter(&fmt_depth)
        .z_formatter(&fmt_m)
        .draw()?;
    let axis_font = (FONT, 20).into_font().color(&BLACK);
    let mid = |r: &Range<f64>| 0.5 * (r.start + r.end);
    chart.draw_series([
        Text::new("east (m)", (mid(&en), up.start, nn.start), axis_font.clone()),
        Text::new("depth (m)", (en.start, mid(&up), nn.start), axis_font.clone()),
        Text::new("north (m)", (en.end, up.start, mid(&nn)), axis_font.clone()),
    ])?;
    let ref_style = BLACK.stroke_width(2);
    let to3 = |p: [f64; 3]| (p[1], -p[2], p[0]);
    chart
        .draw_series(DashedLineSeries::new(
            reference.iter().map(|&p| to3(p)),
            10,
            6,
            ref_style,
        ))?
        .label("reference")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], ref_style));
    for (law, log) in logs {
        let style = law_style(*law);
        chart
            .draw_series(LineSeries::new(
                log.samples
                    .iter()
                    .map(|s| to3([s.state[0], s.state[1], s.state[2]])),
                style,
            ))?
            .label(law.short_name())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style.stroke_width(3)));
    }
    chart
        .draw_series(
            waypoints
                .iter()
                .map(|&p| Circle::new(to3(p), 5, BLACK.filled())),
        )?
        .label("waypoints")
        .legend(|(x, y)| Circle::new((x + 12, y), 5, BLACK.filled()));
    chart
        .configure_series_labels()
        .label_font((FONT, 18))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()?;
    root.present()?;
    Ok(())
}

fn stringify<T>(what: &Path, r: PlotResult<T>) -> Result<T, String> {
    r.map_err(|e| format!("plotting {}: {e}", what.display()))
}

/// Draws every plot of one scenario into `dir`; returns the files written.
pub fn plot_scenario(
    dir: &Path,
    result: &ScenarioResult,
    traj: &Trajectory,
) -> Result<Vec<PathBuf>, String> {
    init_fonts()?;
    let logs = logs(result);
    if logs.is_empty() {
        return Ok(Vec::new());
    }
    let title = &result.scenario.title;
    let end = end_time(&logs);
    let limits = model::control::ActuatorLimits::default();
    let max_fin = limits.max_fin.to_degrees();
    let mut files = Vec::new();
    let mut out = |name: &str, f: &dyn Fn(&Path) -> PlotResult| -> Result<(), String> {
        let p = dir.join(name);
        stringify(&p, f(&p))?;
        files.push(p);
        Ok(())
    };

    out("path_3d.png", &|p| {
        path_3d(p, &format!("{title}: 3D path (depth exaggerated)"), &logs, traj)
    })?;
    out("path_projections.png", &|p| {
        path_projections(p, &format!("{title}: path"), &logs, traj)
    })?;
    out("position_errors.png", &|p| {
        let panels = [
            panel(
                "Along-track error (> 0: behind the reference)",
                "error (m)",
                curves(&logs, |s| s.diagnostics.errors.along_track),
            ),
            panel(
                "Cross-track error (> 0: starboard of the path)",
                "error (m)",
                curves(&logs, |s| s.diagnostics.errors.cross_track),
            ),
            panel(
                "Vertical error (> 0: below the path)",
                "error (m)",
                curves(&logs, |s| s.diagnostics.errors.vertical),
            ),
        ];
        time_figure(
            p,
            &format!("{title}: position errors (metrics from t = {METRICS_FROM:.0} s, dashed)"),
            &panels,
            0.0..end,
            true,
        )
    })?;
    out("attitude_errors.png", &|p| {
        let panels = [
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
        ];
        time_figure(
            p,
            &format!("{title}: attitude errors (metrics from t = {METRICS_FROM:.0} s, dashed)"),
            &panels,
            0.0..end,
            true,
        )
    })?;
    out("commands.png", &|p| {
        time_figure(
            p,
            &format!("{title}: commands"),
            &command_panels(&logs, max_fin, limits.max_thrust),
            0.0..end,
            true,
        )
    })?;
    out("commands_zoom.png", &|p| {
        time_figure(
            p,
            &format!("{title}: commands, 0–{ZOOM_END:.0} s"),
            &command_panels(&logs, max_fin, limits.max_thrust),
            0.0..ZOOM_END.min(end),
            true,
        )
    })?;
    Ok(files)
}

/// 3D position RMS against the controller model error for the three laws (E2 plus E1 as the
/// 0 % point), written to `<out>/e2_model_error_summary.png`; `None` when no E2 case ran.
pub fn plot_model_error_summary(
    out: &Path,
    results: &[ScenarioResult],
) -> Result<Option<PathBuf>, String> {
    let rows: Vec<&ScenarioResult> = results
        .iter()
        .filter(|r| r.scenario.group == "E1" || r.scenario.group == "E2")
        .collect();
    if !rows.iter().any(|r| r.scenario.group == "E2") {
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
                        Some((100.0 * r.scenario.model_error, m.position.rms))
                    })
                    .collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                (law, pts)
            })
            .collect();
        let ymax = series
            .iter()
            .flat_map(|(_, p)| p.iter().map(|q| q.1))
            .fold(0.0, f64::max)
            * 1.1;
        let root = BitMapBackend::new(&path, (1200, 800)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "E2: 3D position RMS vs controller model error",
                (FONT, 28).into_font().style(FontStyle::Bold),
            )
            .margin(20)
            .margin_right(30)
            .x_label_area_size(56)
            .y_label_area_size(90)
            .build_cartesian_2d(-55.0..55.0, 0.0..ymax.max(0.01))?;
        chart
            .configure_mesh()
            .x_desc("controller model error (%)")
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

/// File names of the per-law CSV files, for tests and tools.
pub fn csv_names() -> Vec<String> {
    LAWS.iter()
        .map(|&l| format!("{}.csv", law_file_stem(l)))
        .collect()
}

/// File names of the per-scenario plots.
pub const PLOT_NAMES: &[&str] = &[
    "path_3d.png",
    "path_projections.png",
    "position_errors.png",
    "attitude_errors.png",
    "commands.png",
    "commands_zoom.png",
];
