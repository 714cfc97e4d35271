//! The markdown results table.

use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

use control::mission::Metrics;
use control::Law;
use model::VehicleParams;

use crate::estimates::EstimateTrace;
use crate::{ExperimentResult, MixedResult, LAWS, METRICS_FROM};

/// One numeric column of the per-case tables. Lower is better in every column.
struct Column {
    header: &'static str,
    value: fn(&Metrics) -> f64,
    decimals: usize,
}

const COLUMNS: &[Column] = &[
    Column {
        header: "along RMS (m)",
        value: |m| m.along.rms,
        decimals: 3,
    },
    Column {
        header: "along max (m)",
        value: |m| m.along.max,
        decimals: 3,
    },
    Column {
        header: "cross RMS (m)",
        value: |m| m.cross.rms,
        decimals: 3,
    },
    Column {
        header: "cross max (m)",
        value: |m| m.cross.max,
        decimals: 3,
    },
    Column {
        header: "vert RMS (m)",
        value: |m| m.vertical.rms,
        decimals: 3,
    },
    Column {
        header: "vert max (m)",
        value: |m| m.vertical.max,
        decimals: 3,
    },
    Column {
        header: "3D RMS (m)",
        value: |m| m.position.rms,
        decimals: 3,
    },
    Column {
        header: "pitch RMS (°)",
        value: |m| m.pitch.rms.to_degrees(),
        decimals: 2,
    },
    Column {
        header: "pitch max (°)",
        value: |m| m.pitch.max.to_degrees(),
        decimals: 2,
    },
    Column {
        header: "yaw RMS (°)",
        value: |m| m.yaw.rms.to_degrees(),
        decimals: 2,
    },
    Column {
        header: "yaw max (°)",
        value: |m| m.yaw.max.to_degrees(),
        decimals: 2,
    },
    Column {
        header: "thrust RMS (N)",
        value: |m| m.thrust_rms,
        decimals: 2,
    },
    Column {
        header: "stern RMS (°)",
        value: |m| m.stern_plane_rms.to_degrees(),
        decimals: 2,
    },
    Column {
        header: "rudder RMS (°)",
        value: |m| m.rudder_rms.to_degrees(),
        decimals: 2,
    },
    Column {
        header: "fin sat (%)",
        value: |m| 100.0 * m.fin_saturation,
        decimals: 1,
    },
];

/// The groups with the tracking-and-effort table ([`EFFORT_COLUMNS`]).
const EFFORT_GROUPS: [&str; 5] = ["E1", "E2", "E3", "E4", "E6"];

/// The second table of E1–E4 and E6: error percentiles, fin activity, energy, saturation.
const EFFORT_COLUMNS: &[Column] = &[
    Column {
        header: "cross RMS (m)",
        value: |m| m.cross.rms,
        decimals: 3,
    },
    Column {
        header: "cross p95 (m)",
        value: |m| m.cross_p95,
        decimals: 3,
    },
    Column {
        header: "vert RMS (m)",
        value: |m| m.vertical.rms,
        decimals: 3,
    },
    Column {
        header: "vert p95 (m)",
        value: |m| m.vertical_p95,
        decimals: 3,
    },
    Column {
        header: "fin rate RMS (°/s)",
        value: |m| m.fin_rate_rms.to_degrees(),
        decimals: 2,
    },
    Column {
        header: "energy (kJ/km)",
        value: |m| m.energy_per_distance,
        decimals: 2,
    },
    Column {
        header: "saturated (s)",
        value: |m| m.saturation_time,
        decimals: 1,
    },
];

/// The tracking-and-effort table: one row per law, the smallest value of each column in bold
/// (no mark when all show the same; a run that lost the path competes in no column).
fn effort_table(s: &mut String, result: &ExperimentResult) {
    let metrics: Vec<(Law, Option<Metrics>)> =
        result.runs.iter().map(|r| (r.law, r.metrics())).collect();
    let lost: Vec<bool> = metrics
        .iter()
        .map(|(_, m)| m.is_some_and(|m| m.position.max > LOST_PATH))
        .collect();
    let cell = |m: &Metrics, c: &Column| format!("{:.*}", c.decimals, (c.value)(m));
    s.push_str("\nTracking and effort:\n\n");
    law_table_header(s, EFFORT_COLUMNS.iter().map(|c| c.header), None);
    let best: Vec<Option<String>> = EFFORT_COLUMNS
        .iter()
        .map(|c| {
            let shown: Vec<String> = metrics
                .iter()
                .zip(&lost)
                .filter(|(_, &l)| !l)
                .filter_map(|((_, m), _)| m.as_ref().map(|m| cell(m, c)))
                .collect();
            let min = metrics
                .iter()
                .zip(&lost)
                .filter(|(_, &l)| !l)
                .filter_map(|((_, m), _)| m.as_ref().map(|m| (c.value)(m)))
                .reduce(f64::min)?;
            let min_txt = format!("{:.*}", c.decimals, min);
            (shown.iter().any(|v| *v != min_txt)).then_some(min_txt)
        })
        .collect();
    for (i, (law, m)) in metrics.iter().enumerate() {
        let _ = write!(s, "| {} |", law_label(*law));
        for (j, c) in EFFORT_COLUMNS.iter().enumerate() {
            match m {
                Some(m) => {
                    let v = cell(m, c);
                    if !lost[i] && best[j].as_deref() == Some(v.as_str()) {
                        let _ = write!(s, " **{v}** |");
                    } else {
                        let _ = write!(s, " {v} |");
                    }
                }
                None => s.push_str(" — |"),
            }
        }
        s.push('\n');
    }
}

/// Today's date (UTC) as `YYYY-MM-DD`.
pub fn utc_date_today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Proleptic Gregorian date of a day count since 1970-01-01.
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

fn absolute(p: &Path) -> PathBuf {
    let joined = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(p)
    };
    let mut out = PathBuf::new();
    for c in joined.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// The directory `out` as seen from the directory holding `markdown_file` (lexically, for
/// links in that file).
pub fn relative_dir(markdown_file: &Path, out: &Path) -> PathBuf {
    let from = absolute(markdown_file.parent().unwrap_or(Path::new("")));
    let to = absolute(out);
    let (f, t): (Vec<_>, Vec<_>) = (from.components().collect(), to.components().collect());
    let common = f.iter().zip(&t).take_while(|(a, b)| a == b).count();
    let mut rel = PathBuf::new();
    for _ in common..f.len() {
        rel.push("..");
    }
    for c in &t[common..] {
        rel.push(c.as_os_str());
    }
    rel
}

fn link(base: &Path, rel: &str) -> String {
    base.join(rel).to_string_lossy().replace('\\', "/")
}

/// Mean of the signed vertical error after [`METRICS_FROM`] (m; > 0 below the path).
fn mean_vertical(result: &ExperimentResult, law: Law) -> Option<f64> {
    let log = result.run(law)?.log.as_ref().ok()?;
    let v: Vec<f64> = log
        .samples
        .iter()
        .filter(|s| s.time >= METRICS_FROM)
        .map(|s| s.diagnostics.errors.vertical)
        .collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn position_rms(result: &ExperimentResult, law: Law) -> Option<f64> {
    Some(result.run(law)?.metrics()?.position.rms)
}

/// "AC vs PID" sentence for one scenario.
fn ac_vs_pid(result: &ExperimentResult) -> String {
    match (
        position_rms(result, Law::DynamicStateFeedback),
        position_rms(result, Law::Pid),
    ) {
        (Some(ac), Some(pid)) => {
            let rel = 100.0 * (ac - pid) / pid;
            let verdict = if (ac - pid).abs() < 5e-4 {
                "tie (within 0.5 mm)"
            } else if ac < pid {
                "**AC wins**"
            } else {
                "**PID wins** (AC loses)"
            };
            format!("{verdict} on 3D position RMS: AC {ac:.3} m vs PID {pid:.3} m ({rel:+.1} %)")
        }
        _ => "no comparison (a run is missing)".into(),
    }
}

fn law_label(law: Law) -> &'static str {
    law.short_name()
}

/// Whether a column means something for a law: law 5 follows no timed reference, so its
/// along-track error is zero by construction and its along-track columns are left empty.
fn applies(law: Law, column: &Column) -> bool {
    !(law == Law::Alos && column.header.starts_with("along"))
}

/// The per-case table: one row per law, best value of each column in bold.
fn case_table(s: &mut String, result: &ExperimentResult) {
    let metrics: Vec<(Law, Option<Metrics>)> =
        result.runs.iter().map(|r| (r.law, r.metrics())).collect();
    let cells: Vec<Vec<Option<String>>> = metrics
        .iter()
        .map(|(law, m)| {
            COLUMNS
                .iter()
                .map(|c| {
                    m.as_ref()
                        .filter(|_| applies(*law, c))
                        .map(|m| format!("{:.*}", c.decimals, (c.value)(m)))
                })
                .collect()
        })
        .collect();
    // Best = smallest value (compared as displayed, so ties at the shown precision share the
    // mark); nothing is marked when every law shows the same value.
    // A run that lost the path competes in no column.
    let lost: Vec<bool> = metrics
        .iter()
        .map(|(_, m)| m.is_some_and(|m| m.position.max > LOST_PATH))
        .collect();
    let mut best = vec![vec![false; COLUMNS.len()]; metrics.len()];
    for (j, c) in COLUMNS.iter().enumerate() {
        let vals: Vec<Option<f64>> = metrics
            .iter()
            .zip(&lost)
            .map(|((law, m), &l)| {
                m.as_ref()
                    .filter(|_| !l && applies(*law, c))
                    .map(|m| (c.value)(m))
            })
            .collect();
        let Some(min) = vals.iter().flatten().copied().reduce(f64::min) else {
            continue;
        };
        let min_txt = format!("{:.*}", c.decimals, min);
        let winners: Vec<usize> = (0..vals.len())
            .filter(|&i| !lost[i] && cells[i][j].as_deref() == Some(min_txt.as_str()))
            .collect();
        let present = vals.iter().flatten().count() + lost.iter().filter(|&&l| l).count();
        if winners.len() < present {
            for i in winners {
                best[i][j] = true;
            }
        }
    }
    law_table_header(s, COLUMNS.iter().map(|c| c.header), Some("best in"));
    for (i, (law, _)) in metrics.iter().enumerate() {
        let _ = write!(s, "| {} |", law_label(*law));
        for j in 0..COLUMNS.len() {
            match &cells[i][j] {
                Some(v) if best[i][j] => {
                    let _ = write!(s, " **{v}** |");
                }
                Some(v) => {
                    let _ = write!(s, " {v} |");
                }
                None => s.push_str(" — |"),
            }
        }
        if lost[i] {
            s.push_str(" lost the path |\n");
        } else {
            let _ = writeln!(s, " {} |", best[i].iter().filter(|&&b| b).count());
        }
    }
    for run in &result.runs {
        match &run.log {
            Err(e) => {
                let _ = writeln!(s, "\n- **{}: engine error:** {e}", law_label(run.law));
            }
            Ok(log) => {
                if let Some(f) = &log.failure {
                    let _ = writeln!(
                        s,
                        "\n- **{}: mission failed** ({f}); metrics over the samples before.",
                        law_label(run.law)
                    );
                }
            }
        }
    }
}

fn scenario_description(result: &ExperimentResult) -> String {
    let sc = &result.experiment;
    let mut parts = vec![format!("{:.0} s mission", sc.duration)];
    if sc.model_error != 0.0 {
        parts.push(format!(
            "hydrodynamic coefficients of the controller model scaled by {:+.0} % (plant exact)",
            100.0 * sc.model_error
        ));
    }
    if sc.current != [0.0; 3] {
        let c = sc.current;
        parts.push(format!(
            "current NED [{:.1}, {:.1}, {:.1}] m/s (from the east: beam on legs A and C, head-on on leg B)",
            c[0], c[1], c[2]
        ));
    }
    if let Some(n) = sc.noise {
        parts.push(format!(
            "sensor noise σ: position {} m, attitude {:.2}°, velocity {} m/s, rate {:.2}°/s, seed {}",
            n.position,
            n.attitude.to_degrees(),
            n.velocity,
            n.rate.to_degrees(),
            n.seed
        ));
    }
    if sc.mss {
        parts.push(
            "MSS's REMUS 100 mission (`SIMremus100.m`): seven waypoints over about 2.2 km down to \
             100 m, starting at the first at 1 m/s, a current of 0.5 m/s towards 150° turning to \
             160° after 500 s and growing to 0.65 m/s after 800 s (first-order changes, 10 s), \
             0.1 m/s vertical current, driven into the plant's current inputs at every \
             communication point; ALOS flies the straight lines between the waypoints (its \
             errors are to its active segment), the other laws the smooth reference through them; \
             every law's fins stop at this vehicle's ±13.6° (Prestero's REMUS 100; MSS's script \
             limits its own model's fins to ±15°, a property of that vehicle, not of the autopilot)"
                .to_owned(),
        );
    }
    if sc.excitation {
        parts.push(
            "the excitation mission (`missions/excitation.txt`: turns to port and starboard, \
             a dive to 14 m and climbs) instead of the default path"
                .to_owned(),
        );
    }
    if let Some(p) = sc.plant_preset {
        parts.push(format!(
            "plant preset `{}`: {} (the controller's model is the REMUS 100 preset)",
            p.name(),
            p.description()
        ));
    }
    parts.join("; ")
}

/// `value` as a table cell: metres, or "lost" for a failed run.
fn fmt_rms(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3}")
    } else {
        "failed".into()
    }
}

/// The distinct levels of the mixed ensembles, in order.
fn mixed_levels(mixed: &[MixedResult]) -> Vec<f64> {
    let mut levels: Vec<f64> = Vec::new();
    for m in mixed {
        if !levels.contains(&m.level) {
            levels.push(m.level);
        }
    }
    levels
}

/// Per E2 case (uniform and mixed): the laws ranked on 3D position RMS, and where law 4 and the
/// paper's law stand against PID and law 3.
fn e2_findings(s: &mut String, results: &[ExperimentResult], mixed: &[MixedResult]) {
    let mut rows: Vec<(String, Vec<(Law, f64)>)> = results
        .iter()
        .filter(|r| r.experiment.group == "E2")
        .map(|r| {
            (
                format!("uniform {:+.0} %", 100.0 * r.experiment.model_error),
                LAWS.iter()
                    .filter_map(|&l| position_rms(r, l).map(|v| (l, v)))
                    .collect(),
            )
        })
        .collect();
    for level in mixed_levels(mixed) {
        for (what, worst) in [("median", false), ("worst", true)] {
            let vals = LAWS
                .iter()
                .filter_map(|&l| {
                    let m = mixed.iter().find(|m| m.level == level && m.law == l)?;
                    let v = if worst { m.worst()?.1 } else { m.median()? };
                    Some((l, v))
                })
                .collect();
            rows.push((format!("mixed ±{:.0} % {what}", 100.0 * level), vals));
        }
    }
    if rows.is_empty() {
        return;
    }
    let get = |v: &[(Law, f64)], l: Law| v.iter().find(|x| x.0 == l).map(|x| x.1);
    let mut ac_beats_pid = Vec::new();
    let mut ac_loses = Vec::new();
    let mut adaptive_beats_both = Vec::new();
    let mut adaptive_not = Vec::new();
    let mut adaptive_vs_ext = Vec::new();
    for (name, v) in &rows {
        if let (Some(ac), Some(pid)) = (get(v, Law::DynamicStateFeedback), get(v, Law::Pid)) {
            let text = format!("{name} ({} vs {})", fmt_rms(ac), fmt_rms(pid));
            if ac < pid {
                ac_beats_pid.push(text);
            } else {
                ac_loses.push(text);
            }
        }
        if let (Some(ad), Some(ac), Some(pid)) = (
            get(v, Law::Adaptive),
            get(v, Law::DynamicStateFeedback),
            get(v, Law::Pid),
        ) {
            let text = format!("{name} ({})", fmt_rms(ad));
            if ad < ac && ad < pid {
                adaptive_beats_both.push(text);
            } else {
                adaptive_not.push(format!(
                    "{name} (adaptive {}, AC {}, PID {})",
                    fmt_rms(ad),
                    fmt_rms(ac),
                    fmt_rms(pid)
                ));
            }
        }
        if let (Some(ad), Some(ext)) = (get(v, Law::Adaptive), get(v, Law::Extended)) {
            adaptive_vs_ext.push(format!(
                "{name}: {} vs {} ({})",
                fmt_rms(ad),
                fmt_rms(ext),
                if ad < ext {
                    "adaptive better"
                } else {
                    "extended better"
                }
            ));
        }
    }
    let list = |v: &[String]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join("; ")
        }
    };
    let _ = writeln!(
        s,
        "- **E2: the paper's law (AC) vs PID**, 3D position RMS (m). AC better in {} of {} E2 \
         rows: {}. PID better: {}.",
        ac_beats_pid.len(),
        rows.len(),
        list(&ac_beats_pid),
        list(&ac_loses)
    );
    if !adaptive_beats_both.is_empty() || !adaptive_not.is_empty() {
        let _ = writeln!(
            s,
            "- **E2: law 4 (adaptive) vs AC and PID.** Below both in {} of {} rows: {}. Not below \
             both: {}.",
            adaptive_beats_both.len(),
            rows.len(),
            list(&adaptive_beats_both),
            list(&adaptive_not)
        );
        let _ = writeln!(
            s,
            "- **E2: law 4 vs law 3 (extended)**, adaptive vs extended: {}.",
            list(&adaptive_vs_ext)
        );
    }
}

/// What law 4's estimates converged to.
fn estimate_findings(s: &mut String, traces: &[EstimateTrace], base: &Path) {
    if traces.is_empty() {
        return;
    }
    s.push_str("### What law 4 learns\n\n");
    for tr in traces {
        let errs = tr.relative_errors();
        let closer: Vec<String> = errs
            .iter()
            .filter(|(_, before, after)| *after < 0.5 * before)
            .map(|(n, before, after)| format!("{n} {:.0} → {:.0} %", 100.0 * before, 100.0 * after))
            .collect();
        let farther: Vec<String> = errs
            .iter()
            .filter(|(_, before, after)| *after > before + 0.05)
            .map(|(n, before, after)| format!("{n} {:.0} → {:.0} %", 100.0 * before, 100.0 * after))
            .collect();
        let stayed = errs
            .iter()
            .filter(|(_, b, a)| *a >= 0.5 * b && *a <= b + 0.05)
            .count();
        let _ = writeln!(
            s,
            "- **{}** (relative error of each estimate, start → end of the mission): closer to \
             the truth by more than half: {}; farther by more than 5 points: {}; the other {stayed} \
             stay within that band (the path excites them too little to tell them apart).",
            tr.title,
            if closer.is_empty() { "none".into() } else { closer.join(", ") },
            if farther.is_empty() { "none".into() } else { farther.join(", ") },
        );
    }
    let _ = writeln!(
        s,
        "\n![law 4's estimates over time]({})\n",
        link(base, "e2_adaptive_estimates.png")
    );
}

/// What law 4 learns on E5's excitation mission: per case how many coefficients end within
/// 10 % of the plant's, where the input gains end against theirs, and the figure.
fn excitation_estimate_findings(s: &mut String, traces: &[EstimateTrace], base: &Path) {
    if traces.is_empty() {
        return;
    }
    for tr in traces {
        let errs = tr.relative_errors();
        let within: Vec<&str> = errs
            .iter()
            .filter(|(_, _, after)| *after < 0.1)
            .map(|(n, _, _)| *n)
            .collect();
        let started = errs.iter().filter(|(_, before, _)| *before < 0.1).count();
        let gains = match (tr.gain_truth, tr.gains.last()) {
            (Some(truth), Some(last)) => {
                let parts: Vec<String> = crate::estimates::INPUT_GAINS
                    .iter()
                    .enumerate()
                    .map(|(c, name)| format!("{name} {:.3} (plant {:.3})", last[c], truth[c]))
                    .collect();
                format!("; input gains at the end: {}", parts.join(", "))
            }
            _ => String::new(),
        };
        let _ = writeln!(
            s,
            "- **What law 4 learns, {}**: {} of {} coefficients end within 10 % of the \
             plant's ({}; {started} started within 10 %){gains}.",
            tr.title,
            within.len(),
            errs.len(),
            if within.is_empty() {
                "none".into()
            } else {
                within.join(", ")
            },
        );
    }
    let _ = writeln!(
        s,
        "\nLaw 4's estimates on the excitation mission, each over its truth (pure-Rust loop; \
         a thrust gain's truth with a propeller map is the map's mean thrust over the \
         command after {METRICS_FROM:.0} s):\n\n![law 4's estimates on the excitation \
         mission]({})\n",
        link(base, crate::E5_ESTIMATES_PLOT)
    );
}

fn findings(s: &mut String, results: &[ExperimentResult], mixed: &[MixedResult]) {
    s.push_str("## Findings\n\n");
    let params = VehicleParams::remus100();
    let net_buoyancy = params.buoyancy - params.weight();
    if let Some(e1) = results.iter().find(|r| r.experiment.group == "E1") {
        let means: Vec<String> = LAWS
            .iter()
            .filter_map(|&l| mean_vertical(e1, l).map(|v| format!("{} {v:+.3} m", law_label(l))))
            .collect();
        let _ = writeln!(
            s,
            "- **Steady vertical offset.** Mean signed vertical error after {METRICS_FROM:.0} s in E1 \
             (> 0 below the path, < 0 above): {}. The vehicle is {net_buoyancy:.1} N positively \
             buoyant; AC and PID use plain LOS in the vertical plane, which has no integral \
             action; the extended and adaptive laws use integral LOS.",
            means.join(", ")
        );
    }
    let compared: Vec<(&ExperimentResult, f64, f64)> = results
        .iter()
        .filter_map(|r| {
            Some((
                r,
                position_rms(r, Law::DynamicStateFeedback)?,
                position_rms(r, Law::Pid)?,
            ))
        })
        .collect();
    let ac_wins: Vec<&str> = compared
        .iter()
        .filter(|(_, a, p)| a < p)
        .map(|(r, _, _)| r.experiment.name.as_str())
        .collect();
    let pid_wins: Vec<&str> = compared
        .iter()
        .filter(|(_, a, p)| a >= p)
        .map(|(r, _, _)| r.experiment.name.as_str())
        .collect();
    let _ = writeln!(
        s,
        "- **AC vs PID (3D position RMS).** AC is better in {} of {} cases{}; PID is better in {}{}.",
        ac_wins.len(),
        compared.len(),
        if ac_wins.is_empty() {
            String::new()
        } else {
            format!(" ({})", ac_wins.join(", "))
        },
        pid_wins.len(),
        if pid_wins.is_empty() {
            String::new()
        } else {
            format!(" ({})", pid_wins.join(", "))
        },
    );
    // Lost the path / broached. The reference itself may rise above the surface (the
    // straight continuation of a climbing last leg); a law is flagged only when it is above
    // the surface while its reference is more than 1 m deep.
    let mut lost = Vec::new();
    let mut broached = Vec::new();
    let mut reference_broach: Option<f64> = None;
    for r in results {
        for run in &r.runs {
            let Ok(log) = &run.log else { continue };
            if run.metrics().is_some_and(|m| m.position.max > LOST_PATH) {
                lost.push(format!("{} in {}", law_label(run.law), r.experiment.name));
            }
            if let Some(s) = log
                .samples
                .iter()
                .find(|s| s.diagnostics.position_ref[2] < 0.0)
            {
                reference_broach = Some(reference_broach.map_or(s.time, |t: f64| t.min(s.time)));
            }
            if let Some(s) = log
                .samples
                .iter()
                .find(|s| s.state[2] < 0.0 && s.diagnostics.position_ref[2] > 1.0)
            {
                broached.push(format!(
                    "{} in {} (t = {:.0} s)",
                    law_label(run.law),
                    r.experiment.name,
                    s.time
                ));
            }
        }
    }
    if let Some(t) = reference_broach {
        let _ = writeln!(
            s,
            "- **The reference leaves the water.** Past the last waypoint the reference goes on \
             straight along the final, climbing tangent and rises above the surface (depth < 0) \
             at t = {t:.1} s; the model has no free surface, so the laws keep following it and \
             the last part of each mission is not physical (it is still in the metrics)."
        );
    }
    if !lost.is_empty() {
        let _ = writeln!(
            s,
            "- **Lost the path** (3D error above {LOST_PATH:.0} m after {METRICS_FROM:.0} s): {}.",
            lost.join(", ")
        );
    }
    if !broached.is_empty() {
        let _ = writeln!(
            s,
            "- **Above the surface while the reference is more than 1 m deep** (not physical: the model \
             has no free surface): {}.",
            broached.join(", ")
        );
    }
    e2_findings(s, results, mixed);
    e5_findings(s, results);
    effort_findings(s, results);
    s.push('\n');
}

/// The tracking-and-effort columns in numbers: per column, which law has the smallest value in
/// how many of the cases with that table (among the laws that kept the path), and in E6 the
/// winner of each column with the runner-up.
fn effort_findings(s: &mut String, results: &[ExperimentResult]) {
    let cases: Vec<&ExperimentResult> = results
        .iter()
        .filter(|r| EFFORT_GROUPS.contains(&r.experiment.group))
        .collect();
    if cases.is_empty() {
        return;
    }
    // The laws that kept the path in a case, with their metrics.
    let kept = |r: &ExperimentResult| -> Vec<(Law, Metrics)> {
        LAWS.iter()
            .filter_map(|&l| r.run(l)?.metrics().map(|m| (l, m)))
            .filter(|(_, m)| m.position.max <= LOST_PATH)
            .collect()
    };
    let ranked = |laws: &[(Law, Metrics)], c: &Column| -> Vec<(Law, f64)> {
        let mut v: Vec<(Law, f64)> = laws.iter().map(|(l, m)| (*l, (c.value)(m))).collect();
        v.sort_by(|a, b| a.1.total_cmp(&b.1));
        v
    };
    let mut per_column = Vec::new();
    for c in EFFORT_COLUMNS {
        let mut counts: Vec<(Law, usize)> = LAWS.iter().map(|&l| (l, 0)).collect();
        for r in &cases {
            if let Some((best, _)) = ranked(&kept(r), c).first() {
                if let Some(n) = counts.iter_mut().find(|(l, _)| l == best) {
                    n.1 += 1;
                }
            }
        }
        let text: Vec<String> = counts
            .iter()
            .filter(|(_, n)| *n > 0)
            .map(|(l, n)| format!("{} {n}", law_label(*l)))
            .collect();
        per_column.push(format!("{}: {}", c.header, text.join(", ")));
    }
    let _ = writeln!(
        s,
        "- **Tracking and effort, best law per column** over the {} cases with that table \
         (E1–E4, E6; laws that kept the path): {}.",
        cases.len(),
        per_column.join("; ")
    );
    let Some(e6) = cases.iter().find(|r| r.experiment.group == "E6") else {
        return;
    };
    let laws = kept(e6);
    let winners: Vec<String> = EFFORT_COLUMNS
        .iter()
        .filter_map(|c| {
            let r = ranked(&laws, c);
            let (first, v1) = r.first()?;
            Some(match r.get(1) {
                Some((second, v2)) => format!(
                    "{} {} {:.*} (then {} {:.*})",
                    c.header,
                    law_label(*first),
                    c.decimals,
                    v1,
                    law_label(*second),
                    c.decimals,
                    v2
                ),
                None => format!("{} {} {:.*}", c.header, law_label(*first), c.decimals, v1),
            })
        })
        .collect();
    let alos = control::alos::AlosParams::DEFAULT;
    let _ = writeln!(
        s,
        "- **E6 by column**: {}. Why, where it is structural: ALOS holds its own surge reference \
         (`alos_cruise_speed` {:.1} m/s, MSS's) while the other laws fly the mission's speed \
         profile, so its energy per km is not comparable; its cross-track and vertical errors \
         are taken to its active straight segment, the others' to the smooth reference.",
        winners.join("; "),
        alos.cruise_speed
    );
}

/// E5 in numbers: per case the best law among those that kept the path, law 4 against it, and
/// how often law 4 is within 5 % of the best; the cases every law lost are named apart.
fn e5_findings(s: &mut String, results: &[ExperimentResult]) {
    let e5: Vec<&ExperimentResult> = results
        .iter()
        .filter(|r| r.experiment.group == "E5")
        .collect();
    if e5.is_empty() {
        return;
    }
    let kept = |r: &ExperimentResult, law: Law| {
        r.run(law)?
            .metrics()
            .filter(|m| m.position.max <= LOST_PATH)
            .map(|m| m.position.rms)
    };
    let (mut rows, mut all_lost) = (Vec::new(), Vec::new());
    let mut within = 0;
    let mut best_counts: Vec<(Law, usize)> = LAWS.iter().map(|&l| (l, 0)).collect();
    for r in &e5 {
        let name = &r.experiment.name;
        let Some((best, b)) = LAWS
            .iter()
            .filter_map(|&l| kept(r, l).map(|v| (l, v)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
        else {
            all_lost.push(format!("`{name}`"));
            continue;
        };
        if let Some(c) = best_counts.iter_mut().find(|(l, _)| *l == best) {
            c.1 += 1;
        }
        let adaptive = kept(r, Law::Adaptive);
        if adaptive.is_some_and(|a| a <= 1.05 * b) {
            within += 1;
        }
        rows.push(if best == Law::Adaptive {
            format!("`{name}` {} best, {b:.3} m", law_label(best))
        } else {
            match adaptive {
                Some(a) => format!(
                    "`{name}` {} {b:.3} m, {} {a:.3} m ({:+.0} %)",
                    law_label(best),
                    law_label(Law::Adaptive),
                    100.0 * (a - b) / b
                ),
                None => format!(
                    "`{name}` {} {b:.3} m, {} lost the path",
                    law_label(best),
                    law_label(Law::Adaptive)
                ),
            }
        });
    }
    let counts: Vec<String> = best_counts
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(l, n)| format!("{} {n}", law_label(*l)))
        .collect();
    let _ = writeln!(
        s,
        "- **E5, plants the controller was not derived from** (3D position RMS of the best law \
         that kept the path, and the adaptive law's): {}. Best law per case: {}; the adaptive \
         law is within 5 % of the best in {within} of these {} cases.{}",
        rows.join("; "),
        counts.join(", "),
        rows.len(),
        if all_lost.is_empty() {
            String::new()
        } else {
            format!(
                " Every law lost the path in {} (see its table).",
                all_lost.join(", ")
            )
        }
    );
}

/// A 3D position error above this (m) after the ramp counts as having lost the path.
pub const LOST_PATH: f64 = 10.0;

fn best_position_law(r: &ExperimentResult) -> Option<Law> {
    LAWS.iter()
        .filter_map(|&l| position_rms(r, l).map(|v| (l, v)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(l, _)| l)
}

/// The whole results document. `base` is the output directory as seen from the markdown file
/// (empty when the file is inside it), for the plot links.
pub fn results_markdown(
    results: &[ExperimentResult],
    mixed: &[MixedResult],
    estimates: &[EstimateTrace],
    excitation_estimates: &[EstimateTrace],
    command: &str,
    date: &str,
    base: &Path,
) -> String {
    let mut s = String::new();
    let names: Vec<&str> = LAWS.iter().map(|l| l.short_name()).collect();
    let _ = writeln!(s, "# Results: {} on the REMUS 100\n", names.join(" vs "));
    let _ = writeln!(s, "Generated {date} (UTC) by\n\n```sh\n{command}\n```\n");
    let _ = writeln!(
        s,
        "Laws: **AC** = the paper's dynamic state feedback (\"adaptive\") law; **PID** = the \
         baseline with gains matched to AC's linear closed-loop poles; **extended** = AC with \
         integral action (error polynomial = the matched PID's), integral LOS, its velocity \
         terms evaluated at the reference motion and its γ filter restarted under saturation \
         (see `control/src/lib.rs`); **adaptive** = law 4, Slotine–Li adaptive \
         passivity-based control of the actuated subsystem estimating the hydrodynamic \
         coefficients online from a regressor generated by symbolic differentiation, with \
         integral LOS (see `control/src/adaptive.rs`); **ALOS** = law 5, the field's \
         reference REMUS 100 autopilot (MSS's adaptive LOS guidance with crab-angle estimates \
         on the straight lines between the waypoints, integral sliding-mode heading, PID \
         pitch, MSS's gains, a surge PI holding 2.1 m/s; see `control/src/alos.rs`), whose \
         errors are to its active segment and whose along-track error is zero by \
         construction (it follows no timed reference). E2's model error is applied to the \
         hydrodynamic coefficients only (added mass, drag, lift, fin lift), uniformly or with \
         seeded mixed signs. When generated by `cargo xtask paper` every case is flown through \
         the packaged FMUs in the Rust FMI master: plant → controller, and for E4 (sensor \
         noise) plant → sensors → controller with the sensor unit `auv_sensors`, whose noise \
         model and seed are the pure-Rust loop's: both loops give the same states, commands \
         and errors bit for bit (tested), the saturation fractions included (the controller \
         unit outputs its saturation flags, `saturated_*`). All metrics are taken after the {METRICS_FROM:.0} s \
         acceleration ramp. Errors are in the path frame at the reference point (along-track, \
         cross-track, vertical); 3D = the norm of the three. Lower is better in every column, \
         effort included; the best law per column is in **bold** (no mark when all laws show \
         the same value; a run that lost the path, 3D error above 10 m, competes in no \
         column); *best in* counts the bold cells. *fin sat* = fraction of the time either \
         fin is at its ±13.6° deflection limit (the 30°/s rate limit is applied but not counted; \
         range saturation also freezes the integrators of PID and extended; a saturated \
         thrust freezes law 4's along-track adaptation). A case \
         where a law loses the path shows as metres to hundreds of metres of error: read those \
         rows as \"failed\", not as numbers to compare.\n"
    );

    s.push_str("## Summary: 3D position RMS (m)\n\n");
    s.push_str("| case |");
    for &l in LAWS {
        let _ = write!(s, " {} |", law_label(l));
    }
    s.push_str(" best | AC vs PID |\n|---|");
    for _ in LAWS {
        s.push_str("---:|");
    }
    s.push_str("---|---|\n");
    for r in results {
        let _ = write!(s, "| {} |", r.experiment.title);
        for &l in LAWS {
            let _ = write!(
                s,
                " {} |",
                position_rms(r, l).map_or("—".into(), |v| format!("{v:.3}"))
            );
        }
        let _ = writeln!(
            s,
            " {} | {} |",
            best_position_law(r).map_or("—", law_label),
            ac_vs_pid(r)
        );
    }
    for level in mixed_levels(mixed) {
        for (what, pick) in [("median", 0), ("worst", 1)] {
            let n = mixed
                .iter()
                .find(|m| m.level == level)
                .map_or(0, |m| m.runs.len());
            let _ = write!(
                s,
                "| E2 mixed signs ±{:.0} %, {what} of {n} |",
                100.0 * level
            );
            let mut vals = Vec::new();
            for &l in LAWS {
                let m = mixed.iter().find(|m| m.level == level && m.law == l);
                let v = m.and_then(|m| {
                    if pick == 0 {
                        m.median()
                    } else {
                        m.worst().map(|w| w.1)
                    }
                });
                vals.push((l, v));
                let _ = write!(s, " {} |", v.map_or("—".into(), fmt_rms));
            }
            let best = vals
                .iter()
                .filter_map(|(l, v)| v.map(|v| (*l, v)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map_or("—", |(l, _)| law_label(l));
            let ac = vals[0].1;
            let pid = vals.iter().find(|(l, _)| *l == Law::Pid).and_then(|x| x.1);
            let verdict = match (ac, pid) {
                (Some(a), Some(p)) if a < p => "AC better",
                (Some(_), Some(_)) => "PID better (AC loses)",
                _ => "—",
            };
            let _ = writeln!(s, " {best} | {verdict} |");
        }
    }
    s.push('\n');
    findings(&mut s, results, mixed);
    estimate_findings(&mut s, estimates, base);

    let mut group = "";
    for r in results {
        if r.experiment.group != group {
            group = r.experiment.group;
            let heading = match group {
                "E1" => "E1: nominal (paper Figs. 3–6)",
                "E2" => "E2: controller model error (paper Figs. 7–9)",
                "E3" => "E3: constant ocean current from the east",
                "E4" => "E4: sensor noise",
                "E5" => "E5: a vehicle the controller was not derived from",
                "E6" => "E6: MSS's REMUS 100 mission in a time-varying current",
                other => other,
            };
            let _ = writeln!(s, "## {heading}\n");
            if group == "E2" {
                let _ = writeln!(
                    s,
                    "![3D position RMS vs model error]({})\n",
                    link(base, "e2_model_error_summary.png")
                );
            }
            if group == "E5" {
                excitation_estimate_findings(&mut s, excitation_estimates, base);
            }
        }
        let _ = writeln!(s, "### {} (`{}`)\n", r.experiment.title, r.experiment.name);
        let _ = writeln!(s, "{}.\n", scenario_description(r));
        case_table(&mut s, r);
        if EFFORT_GROUPS.contains(&r.experiment.group) {
            effort_table(&mut s, r);
        }
        let _ = writeln!(s, "\nAC vs PID: {}.\n", ac_vs_pid(r));
        let links: Vec<String> = crate::plots::PLOTS
            .iter()
            .map(|k| {
                format!(
                    "[{}]({})",
                    k.title,
                    link(base, &format!("{}/{}", r.experiment.name, k.file))
                )
            })
            .chain(LAWS.iter().map(|&l| {
                format!(
                    "[{} CSV]({})",
                    law_label(l),
                    link(
                        base,
                        &format!("{}/{}.csv", r.experiment.name, crate::law_file_stem(l))
                    )
                )
            }))
            .collect();
        let _ = writeln!(s, "Plots and data: {}.\n", links.join(" · "));
    }
    s
}

/// The header of a table with one row per law: `| law |`, the column headers and an optional
/// last column, then the alignment line (numbers right-aligned).
fn law_table_header<'a>(
    s: &mut String,
    headers: impl ExactSizeIterator<Item = &'a str>,
    last: Option<&'a str>,
) {
    let n = headers.len() + usize::from(last.is_some());
    s.push_str("| law |");
    for h in headers.chain(last) {
        let _ = write!(s, " {h} |");
    }
    s.push_str("\n|---|");
    s.push_str(&"---:|".repeat(n));
    s.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(19_723), (2024, 1, 1));
        assert_eq!(civil_from_days(19_782), (2024, 2, 29));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
    }

    #[test]
    fn relative_dirs() {
        assert_eq!(
            relative_dir(Path::new("/a/b/RESULTS.md"), Path::new("/a/b/results")),
            PathBuf::from("results")
        );
        assert_eq!(
            relative_dir(Path::new("/a/b/RESULTS.md"), Path::new("/a/c/out")),
            PathBuf::from("../c/out")
        );
        assert_eq!(
            relative_dir(Path::new("/a/out/results.md"), Path::new("/a/out")),
            PathBuf::new()
        );
    }
}
