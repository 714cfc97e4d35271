//! Distributions per controller: percentiles, failure counts, paired comparisons, worst cases,
//! as `summary.md` (markdown) and `summary.csv`.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::metrics::{MetricsRow, RunMetrics};
use crate::sample::SampleTable;
use crate::spec::Plan;

/// The metrics summarised, with their labels.
pub const SUMMARISED: [(&str, &str); 9] = [
    ("rms_3d", "3D position RMS (m)"),
    ("max_3d", "3D position max (m)"),
    ("along_rms", "along-track RMS (m)"),
    ("along_max", "along-track max (m)"),
    ("cross_rms", "cross-track RMS (m)"),
    ("cross_max", "cross-track max (m)"),
    ("vertical_rms", "vertical RMS (m)"),
    ("vertical_max", "vertical max (m)"),
    ("fin_saturation", "fin saturation (fraction of time)"),
];

/// A metric by its column name.
pub fn metric(m: &RunMetrics, name: &str) -> f64 {
    match name {
        "rms_3d" => m.rms_3d,
        "max_3d" => m.max_3d,
        "along_rms" => m.along_rms,
        "along_max" => m.along_max,
        "cross_rms" => m.cross_rms,
        "cross_max" => m.cross_max,
        "vertical_rms" => m.vertical_rms,
        "vertical_max" => m.vertical_max,
        "vertical_mean" => m.vertical_mean,
        "fin_saturation" => m.fin_saturation,
        _ => f64::NAN,
    }
}

/// The value a run contributes to a distribution: a run the co-simulation could not finish
/// counts as +∞ (worse than any finished run), whatever its partial record says.
pub fn ranked(m: &RunMetrics, name: &str) -> f64 {
    if m.failure_kind == "error" || m.failure_kind == "non_finite" {
        f64::INFINITY
    } else {
        metric(m, name)
    }
}

/// Linear-interpolation percentile (`p` in [0, 100]) of sorted values (numpy's default); an
/// infinite neighbour gives +∞.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * p / 100.0;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    let (a, b) = (sorted[lo], sorted[hi]);
    if a.is_infinite() || b.is_infinite() {
        return if lo == hi { a } else { b };
    }
    a + (h - lo as f64) * (b - a)
}

/// Percentiles of one metric for one controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Percentiles {
    pub n: usize,
    pub p5: f64,
    pub p50: f64,
    pub p95: f64,
    pub max: f64,
    pub mean: f64,
}

pub fn percentiles(values: impl Iterator<Item = f64>) -> Percentiles {
    let mut v: Vec<f64> = values.filter(|x| !x.is_nan()).collect();
    v.sort_by(f64::total_cmp);
    let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    Percentiles {
        n: v.len(),
        p5: percentile(&v, 5.0),
        p50: percentile(&v, 50.0),
        p95: percentile(&v, 95.0),
        max: v.last().copied().unwrap_or(f64::NAN),
        mean: if finite.len() == v.len() && !v.is_empty() {
            v.iter().sum::<f64>() / v.len() as f64
        } else {
            f64::INFINITY
        },
    }
}

/// The rows of each controller, in the study's controller order.
pub fn by_law<'a>(plan: &Plan, rows: &'a [MetricsRow]) -> Vec<(String, Vec<&'a MetricsRow>)> {
    plan.laws
        .iter()
        .map(|l| {
            let name = l.short_name().to_owned();
            let r = rows.iter().filter(|r| r.law == name).collect();
            (name, r)
        })
        .collect()
}

/// Number formatting for the tables: 3 significant-ish decimals, ∞ for unfinished runs.
pub fn fmt(v: f64) -> String {
    if v.is_nan() {
        "–".into()
    } else if v.is_infinite() {
        "∞".into()
    } else if v.abs() >= 100.0 {
        format!("{v:.1}")
    } else if v.abs() >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// The worst runs of a controller by `rms_3d` (unfinished runs first).
pub fn worst<'a>(rows: &[&'a MetricsRow], k: usize) -> Vec<&'a MetricsRow> {
    let mut v: Vec<&MetricsRow> = rows.to_vec();
    v.sort_by(|a, b| {
        ranked(&b.metrics, "rms_3d")
            .total_cmp(&ranked(&a.metrics, "rms_3d"))
            .then(a.run.cmp(&b.run))
    });
    v.truncate(k);
    v
}

/// What the study varies, in words.
pub fn describe(plan: &Plan) -> String {
    let s = &plan.study;
    let mut out = String::new();
    if plan.coefficients.is_empty() && s.structure.is_none() {
        out.push_str("- plant: nominal (no coefficient perturbed)\n");
    } else if plan.coefficients.is_empty() {
        out.push_str("- plant coefficients: none perturbed\n");
    } else {
        for (i, e) in plan.entries.iter().enumerate() {
            if e.name == "independent" && i > 0 && plan.entries[i - 1].name == "independent" {
                continue;
            }
            let names: Vec<&str> = if e.name == "independent" {
                plan.coefficients
                    .iter()
                    .filter(|c| plan.entries[c.entry].name == "independent")
                    .map(|c| c.name)
                    .collect()
            } else {
                plan.coefficients
                    .iter()
                    .filter(|c| c.entry == i)
                    .map(|c| c.name)
                    .collect()
            };
            let size = match e.distribution {
                crate::spec::Distribution::Uniform => {
                    format!("uniform ±{:.0} %", e.relative * 100.0)
                }
                crate::spec::Distribution::Normal => format!(
                    "normal σ = {:.0} % (truncated at {} σ)",
                    e.relative * 100.0,
                    plan.truncate
                ),
            };
            if e.name == "independent" {
                let _ = writeln!(
                    out,
                    "- plant coefficients, independent, {size} each ({}): {}",
                    names.len(),
                    names.join(", ")
                );
            } else {
                let _ = writeln!(
                    out,
                    "- plant coefficients, group `{}` (correlation {} of the underlying normals), \
                     {size}: {}",
                    e.name,
                    e.correlation,
                    names.join(", ")
                );
            }
        }
        out.push_str(
            "- the controllers keep their nominal model (the error is the plant's, relative to \
             what the controller believes)\n",
        );
    }
    if let Some(st) = &s.structure {
        let mut parts: Vec<String> = plan
            .factors
            .iter()
            .map(|f| format!("`{}` × [{}, {}]", f.name, f.range.0, f.range.1))
            .collect();
        for (name, range) in crate::spec::structure_actuator_ranges(st) {
            if let Some(r) = range {
                let (a, b) = r.bounds();
                parts.push(format!("{name} [{a}, {b}]"));
            }
        }
        parts.push(format!("propeller_model {}", st.propeller_model));
        if let Some(t) = st.max_thrust {
            parts.push(format!("the controllers' max_thrust {t} N"));
        }
        let _ = writeln!(
            out,
            "- structure (per case, uniform; one factor for all members of a set): {}",
            parts.join(", ")
        );
    }
    let mss = s.scenario == crate::spec::ScenarioName::MssRemus100;
    if mss {
        out.push_str(
            "- mission: E6, MSS's REMUS 100 mission (`scenario = \"mss_remus100\"`: its seven \
             waypoints, its start state, its time-varying current)\n",
        );
    }
    let changes = format!(
        "turning {}° further after {} s and growing by {} after {} s, {} m/s vertical",
        scenario::mss::CURRENT_TURN_DEG,
        scenario::mss::TURN_START,
        scenario::mss::CURRENT_GROWTH,
        scenario::mss::GROWTH_START,
        scenario::mss::VERTICAL_CURRENT
    );
    match &s.current {
        None if mss => {
            let _ = writeln!(
                out,
                "- current: MSS's, {} m/s toward {}° at the start, {changes}",
                scenario::mss::CURRENT_SPEED.0,
                scenario::mss::CURRENT_DIRECTION_DEG.0
            );
        }
        None => out.push_str("- current: none\n"),
        Some(c) => {
            let (a, b) = c.speed.bounds();
            let (d0, d1) = c.toward_deg.bounds();
            let _ = writeln!(
                out,
                "- current: speed uniform in [{a}, {b}] m/s, flowing toward [{d0}, {d1}]° \
                 (clockwise from north), {}",
                if mss {
                    format!("at the start, then {changes}")
                } else {
                    "constant per run".to_owned()
                }
            );
        }
    }
    match &s.noise {
        None => out.push_str("- sensor noise: none\n"),
        Some(n) => {
            let _ = writeln!(
                out,
                "- sensor noise: scale drawn from {:?} × σ (position {} m, attitude {}°, velocity \
                 {} m/s, rate {}°/s)",
                n.scales, n.position, n.attitude_deg, n.velocity, n.rate_deg
            );
        }
    }
    out
}

/// `summary.md`.
pub fn markdown(
    plan: &Plan,
    table: &SampleTable,
    rows: &[MetricsRow],
    header: &str,
    plots: &[(&str, &str)],
) -> String {
    let s = &plan.study;
    let groups = by_law(plan, rows);
    let mut out = String::new();
    let cases = rows
        .iter()
        .map(|r| r.case)
        .collect::<std::collections::BTreeSet<_>>()
        .len();
    let _ = writeln!(
        out,
        "# Study `{}`: {} cases × {} controllers = {} runs\n",
        s.name,
        cases,
        plan.laws.len(),
        rows.len()
    );
    if !s.description.trim().is_empty() {
        let _ = writeln!(out, "{}\n", s.description.trim());
    }
    out.push_str(header);
    let _ = writeln!(
        out,
        "\nSeed {}, {} s missions (0.02 s steps), metrics from t = {} s, lost path = 3D error \
         above {} m.\n",
        s.seed, s.duration, s.metrics_from, s.lost_path
    );
    out.push_str(&describe(plan));
    let mut engines: BTreeMap<&str, usize> = BTreeMap::new();
    for r in rows {
        *engines.entry(r.engine.as_str()).or_default() += 1;
    }
    let _ = writeln!(
        out,
        "- engines: {}",
        engines
            .iter()
            .map(|(e, n)| format!("{e} {n} runs"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = table;

    out.push_str("\n## Failures\n\n| controller | runs | failed | lost path | co-simulation error | non-finite |\n|---|---:|---:|---:|---:|---:|\n");
    for (law, r) in &groups {
        let count = |k: &str| r.iter().filter(|x| x.metrics.failure_kind == k).count();
        let failed = r.iter().filter(|x| x.metrics.failed).count();
        let _ = writeln!(
            out,
            "| {law} | {} | {failed} ({:.1} %) | {} | {} | {} |",
            r.len(),
            100.0 * failed as f64 / r.len().max(1) as f64,
            count("lost_path"),
            count("error"),
            count("non_finite")
        );
    }

    out.push_str(
        "\n## Distributions\n\nPercentiles over all runs of each controller (linear \
         interpolation); a run the co-simulation could not finish counts as ∞.\n",
    );
    for (name, label) in SUMMARISED {
        let _ = writeln!(
            out,
            "\n### {label}\n\n| controller | p5 | p50 | p95 | max |\n|---|---:|---:|---:|---:|"
        );
        for (law, r) in &groups {
            let p = percentiles(r.iter().map(|x| ranked(&x.metrics, name)));
            let _ = writeln!(
                out,
                "| {law} | {} | {} | {} | {} |",
                fmt(p.p5),
                fmt(p.p50),
                fmt(p.p95),
                fmt(p.max)
            );
        }
    }

    out.push_str("\n## Comparison\n\n3D position RMS (m), p50 [p5 – p95], and the failure rate.\n\n| controller | 3D RMS p50 [p5 – p95] | 3D RMS max | along RMS p50 | cross RMS p50 | vertical RMS p50 | failed |\n|---|---|---:|---:|---:|---:|---:|\n");
    for (law, r) in &groups {
        let p = |m: &str| percentiles(r.iter().map(|x| ranked(&x.metrics, m)));
        let p3 = p("rms_3d");
        let failed = r.iter().filter(|x| x.metrics.failed).count();
        let _ = writeln!(
            out,
            "| {law} | {} [{} – {}] | {} | {} | {} | {} | {:.1} % |",
            fmt(p3.p50),
            fmt(p3.p5),
            fmt(p3.p95),
            fmt(p3.max),
            fmt(p("along_rms").p50),
            fmt(p("cross_rms").p50),
            fmt(p("vertical_rms").p50),
            100.0 * failed as f64 / r.len().max(1) as f64
        );
    }
    if groups.len() > 1 {
        out.push_str(
            "\nPaired (the same cases flown by both): how often the row controller has the lower \
             3D position RMS, and the median of the ratio row / column.\n\n| controller | vs | \
             row better | median ratio |\n|---|---|---:|---:|\n",
        );
        let by_case = |r: &[&MetricsRow]| -> BTreeMap<usize, f64> {
            r.iter()
                .map(|x| (x.case, ranked(&x.metrics, "rms_3d")))
                .collect()
        };
        for (i, (la, ra)) in groups.iter().enumerate() {
            for (lb, rb) in groups.iter().skip(i + 1) {
                let (a, b) = (by_case(ra), by_case(rb));
                let mut better = 0;
                let mut n = 0;
                let mut ratios = Vec::new();
                for (c, va) in &a {
                    if let Some(vb) = b.get(c) {
                        n += 1;
                        if va < vb {
                            better += 1;
                        }
                        ratios.push(va / vb);
                    }
                }
                ratios.retain(|x| !x.is_nan());
                ratios.sort_by(f64::total_cmp);
                let _ = writeln!(
                    out,
                    "| {la} | {lb} | {better} / {n} ({:.1} %) | {} |",
                    100.0 * better as f64 / n.max(1) as f64,
                    fmt(percentile(&ratios, 50.0))
                );
            }
        }
    }

    out.push_str("\n## Worst cases (by 3D position RMS)\n\n| controller | run | case | 3D RMS (m) | 3D max (m) | current (m/s, toward °) | noise scale | failure |\n|---|---:|---:|---:|---:|---|---:|---|\n");
    for (law, r) in &groups {
        for w in worst(r, 3) {
            let run = table.runs.iter().find(|x| x.run == w.run);
            let (cur, noise) = run
                .map(|x| {
                    (
                        format!("{:.2}, {:.0}", x.current_speed, x.current_toward_deg),
                        format!("{}", x.noise_scale),
                    )
                })
                .unwrap_or_default();
            let _ = writeln!(
                out,
                "| {law} | {} | {} | {} | {} | {cur} | {noise} | {} |",
                w.run,
                w.case,
                fmt(w.metrics.rms_3d),
                fmt(w.metrics.max_3d),
                if w.metrics.failed {
                    format!("{}: {}", w.metrics.failure_kind, w.metrics.failure)
                } else {
                    String::new()
                }
            );
        }
    }
    if !plots.is_empty() {
        out.push_str("\n## Plots\n\n");
        for (file, what) in plots {
            let _ = writeln!(out, "- [{what}]({file})");
        }
    }
    out
}

/// `summary.csv`: controller, metric, n, p5, p50, p95, max.
pub fn csv(plan: &Plan, rows: &[MetricsRow]) -> String {
    use crate::metrics::csv_record;
    let mut out = csv_record(["controller", "metric", "n", "p5", "p50", "p95", "max"]);
    for (law, r) in by_law(plan, rows) {
        for (name, _) in SUMMARISED.iter().chain([("vertical_mean", "")].iter()) {
            let p = percentiles(r.iter().map(|x| ranked(&x.metrics, name)));
            out.push_str(&csv_record([
                law.to_string(),
                name.to_string(),
                p.n.to_string(),
                p.p5.to_string(),
                p.p50.to_string(),
                p.p95.to_string(),
                p.max.to_string(),
            ]));
        }
    }
    out
}
