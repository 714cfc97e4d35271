//! Writes a study's report from its sample table and metrics (from any engine).

use std::path::Path;

use rayon::prelude::*;

use crate::engine::{run_one, EngineKind, OpenFmus};
use crate::metrics::MetricsRow;
use crate::plots::{self, WorstRun};
use crate::sample::SampleTable;
use crate::spec::Plan;
use crate::summary;

/// Worst runs per controller drawn in `worst_cases.png`.
pub const WORST_DRAWN: usize = 3;

/// What the report says about how it was made.
pub struct ReportOptions<'a> {
    /// Command line and engine note for the header.
    pub header: String,
    /// Draw the plots (needs a font, and flies the worst runs again).
    pub plots: bool,
    /// Engine used to fly the worst runs again for their trajectories.
    pub engine: EngineKind,
    pub fmus: Option<&'a OpenFmus>,
}

/// Writes `summary.md`, `summary.csv` and (optionally) the plots into `out`; returns the
/// markdown.
pub fn write(
    out: &Path,
    plan: &Plan,
    table: &SampleTable,
    rows: &[MetricsRow],
    options: &ReportOptions,
) -> Result<String, String> {
    let mut figures: Vec<(&str, &str)> = Vec::new();
    if options.plots {
        let title = format!(
            "{}: error distributions ({} runs)",
            plan.study.name,
            rows.len()
        );
        plots::histograms(&out.join("histograms.png"), &title, &plan.laws, rows)
            .map_err(|e| format!("histograms.png: {e}"))?;
        figures.push((
            "histograms.png",
            "error histograms per controller (log scale)",
        ));
        // The worst runs, flown again for their trajectories.
        let groups = summary::by_law(plan, rows);
        let picks: Vec<(control::Law, &MetricsRow)> = plan
            .laws
            .iter()
            .zip(&groups)
            .flat_map(|(law, (_, r))| {
                summary::worst(r, WORST_DRAWN)
                    .into_iter()
                    .map(move |w| (*law, w))
            })
            .collect();
        let traces: Vec<_> = picks
            .par_iter()
            .map(|(_, w)| {
                let run = table
                    .runs
                    .iter()
                    .find(|r| r.run == w.run)
                    .ok_or_else(|| format!("run {} is not in the sample table", w.run))?;
                run_one(run, options.engine, options.fmus, true)?
                    .trace
                    .ok_or_else(|| "no trace".to_string())
            })
            .collect::<Result<_, String>>()?;
        let worst: Vec<WorstRun> = picks
            .iter()
            .zip(&traces)
            .map(|((law, row), trace)| WorstRun {
                law: *law,
                row,
                trace,
            })
            .collect();
        plots::worst_cases(
            &out.join("worst_cases.png"),
            &format!(
                "{}: the {WORST_DRAWN} worst runs of each controller (3D position RMS)",
                plan.study.name
            ),
            &plan.laws,
            &worst,
        )
        .map_err(|e| format!("worst_cases.png: {e}"))?;
        figures.push((
            "worst_cases.png",
            "trajectories of the worst runs per controller",
        ));
    }
    let md = summary::markdown(plan, table, rows, &options.header, &figures);
    std::fs::write(out.join("summary.md"), &md).map_err(|e| format!("summary.md: {e}"))?;
    std::fs::write(out.join("summary.csv"), summary::csv(plan, rows))
        .map_err(|e| format!("summary.csv: {e}"))?;
    Ok(md)
}
