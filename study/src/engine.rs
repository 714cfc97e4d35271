//! The local engines: one run through the packaged FMUs (the [`runner`] master) or the pure-Rust
//! loop, and the whole table on a rayon pool with progress on stderr.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use control::ControllerParams;
use rayon::prelude::*;
use runner::{Echo, LoadOptions};

use crate::metrics::{Accumulator, MetricsRow, RunMetrics};
use crate::sample::Run;

/// Which closed loop flies the runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EngineKind {
    /// The packaged FMUs in the Rust FMI master: plant → controller, and plant → sensors →
    /// controller (the sensor unit `auv_sensors`) for rows with sensor noise.
    Fmu,
    /// The pure-Rust closed loop [`control::mission::run`].
    Rust,
}

impl std::str::FromStr for EngineKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "fmu" => Ok(EngineKind::Fmu),
            "rust" => Ok(EngineKind::Rust),
            _ => Err(format!("unknown engine `{s}`: use fmu or rust")),
        }
    }
}

pub use scenario::{Fmus, OpenFmus};

/// A decimated trajectory for the plots (every `TRACE_EVERY`-th point).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    pub time: Vec<f64>,
    /// Vehicle position NED.
    pub position: Vec<[f64; 3]>,
    /// Reference position NED.
    pub reference: Vec<[f64; 3]>,
}

/// Points kept in a [`Trace`]: one in five (0.1 s).
pub const TRACE_EVERY: usize = 5;

impl Trace {
    fn push(&mut self, k: usize, t: f64, p: [f64; 3], r: [f64; 3]) {
        if k.is_multiple_of(TRACE_EVERY) {
            self.time.push(t);
            self.position.push(p);
            self.reference.push(r);
        }
    }
}

/// One run's result.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// `fmu` or `rust`: which loop flew it.
    pub engine: &'static str,
    pub metrics: RunMetrics,
    pub trace: Option<Trace>,
}

impl Outcome {
    pub fn row(&self, run: &Run) -> MetricsRow {
        MetricsRow {
            run: run.run,
            case: run.case,
            law: run.law.short_name().to_owned(),
            engine: self.engine.to_owned(),
            metrics: self.metrics.clone(),
        }
    }
}

fn max_fin() -> f64 {
    ControllerParams::default().limits.max_fin
}

/// Flies a run with the chosen engine.
pub fn run_one(
    run: &Run,
    kind: EngineKind,
    fmus: Option<&OpenFmus>,
    trace: bool,
) -> Result<Outcome, String> {
    match (kind, fmus) {
        (EngineKind::Fmu, Some(f)) => run_fmu(run, f, trace),
        (EngineKind::Fmu, None) => Err("the fmu engine needs the FMUs".into()),
        _ => run_rust(run, trace),
    }
}

/// The outputs [`run_fmu`] reads (the master reads only these and the connected ones).
const FMU_COLUMNS: [&str; 11] = [
    "controller.along_track_error",
    "controller.cross_track_error",
    "controller.vertical_error",
    "controller.stern_plane",
    "controller.rudder",
    "plant.x",
    "plant.y",
    "plant.z",
    "controller.x_ref",
    "controller.y_ref",
    "controller.z_ref",
];

/// One run through the packaged FMUs in the runner's Gauss–Seidel master
/// ([`scenario::Scenario::master`]: with the sensor unit between plant and controller for a row
/// with sensor noise); the metrics use the errors of the TRUE state (as [`run_rust`]).
pub fn run_fmu(run: &Run, fmus: &OpenFmus, trace: bool) -> Result<Outcome, String> {
    let scenario = run.scenario();
    let opts = LoadOptions {
        logging_on: true,
        echo: Echo::Nothing,
    };
    let mut master = scenario
        .master(fmus, opts)
        .map_err(|e| format!("run {}: {e}", run.run))?;
    master
        .record(&FMU_COLUMNS)
        .map_err(|e| format!("run {}: {e}", run.run))?;
    // The errors of the true state, for noisy rows (the controller's are of what it measured).
    let mut true_errors = match scenario.sensors {
        Some(_) => {
            Some(scenario::TrueErrors::of(&scenario).map_err(|e| format!("run {}: {e}", run.run))?)
        }
        None => None,
    };
    let col = |name: &str| {
        master
            .columns()
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| format!("no output `{name}`"))
    };
    let c = [
        col("controller.along_track_error")?,
        col("controller.cross_track_error")?,
        col("controller.vertical_error")?,
        col("controller.stern_plane")?,
        col("controller.rudder")?,
    ];
    let p = [col("plant.x")?, col("plant.y")?, col("plant.z")?];
    let r = [
        col("controller.x_ref")?,
        col("controller.y_ref")?,
        col("controller.z_ref")?,
    ];
    let mut acc = Accumulator::new(run.metrics_from, max_fin());
    let mut tr = trace.then(Trace::default);
    let mut k = 0usize;
    let mut rec = |t: f64, v: &[f64]| {
        let (along, cross, vertical) = match true_errors.as_mut() {
            None => (v[c[0]], v[c[1]], v[c[2]]),
            Some(truth) => {
                let e = truth.at(t, [v[p[0]], v[p[1]], v[p[2]]]);
                (e.along_track, e.cross_track, e.vertical)
            }
        };
        acc.push(t, along, cross, vertical, v[c[3]], v[c[4]]);
        if let Some(tr) = tr.as_mut() {
            tr.push(
                k,
                t,
                [v[p[0]], v[p[1]], v[p[2]]],
                [v[r[0]], v[r[1]], v[r[2]]],
            );
        }
        k += 1;
    };
    let result = scenario.fly(&mut master, &mut rec);
    let error = result.err().map(|err| err.to_string());
    Ok(Outcome {
        engine: "fmu",
        metrics: acc.finish(error, run.lost_path),
        trace: tr,
    })
}

/// One run in the pure-Rust closed loop ([`scenario::Scenario::run_rust`]; noisy runs' metrics
/// use the errors of the TRUE state, [`control::mission::use_true_errors`]).
pub fn run_rust(run: &Run, trace: bool) -> Result<Outcome, String> {
    let scenario = run.scenario();
    let mut log = scenario
        .run_rust()
        .map_err(|e| format!("run {}: {e}", run.run))?;
    if scenario.sensors.is_some() {
        // The metrics are about where the vehicle really is, not where it measured itself.
        scenario::TrueErrors::of(&scenario)
            .map_err(|e| format!("run {}: {e}", run.run))?
            .apply(&mut log);
    }
    let mut acc = Accumulator::new(run.metrics_from, max_fin());
    let mut tr = trace.then(Trace::default);
    for (k, s) in log.samples.iter().enumerate() {
        let e = s.diagnostics.errors;
        acc.push(
            s.time,
            e.along_track,
            e.cross_track,
            e.vertical,
            s.command.stern_plane,
            s.command.rudder,
        );
        if let Some(tr) = tr.as_mut() {
            tr.push(
                k,
                s.time,
                [s.state[0], s.state[1], s.state[2]],
                s.diagnostics.position_ref,
            );
        }
    }
    Ok(Outcome {
        engine: "rust",
        metrics: acc.finish(log.failure, run.lost_path),
        trace: tr,
    })
}

/// Progress of a study's runs on stderr: an indicatif bar on a terminal, else a plain line every
/// few seconds (for logs and CI), nothing when quiet (`cmdline::Progress`, counting runs).
pub struct Progress(cmdline::Progress);

impl Progress {
    pub fn new(total: usize, label: &str, quiet: bool) -> Self {
        Self(cmdline::Progress::new(total as u64, label, "runs", quiet))
    }

    pub fn inc(&self) {
        self.0.inc(1);
    }

    pub fn finish(&self) {
        self.0.finish();
    }
}

pub use cmdline::hms;

/// Flies every run on a rayon pool of `threads` threads (0: all cores), in table order.
pub fn run_all(
    runs: &[Run],
    kind: EngineKind,
    fmus: Option<&OpenFmus>,
    threads: usize,
    progress: &Progress,
) -> Result<Vec<Outcome>, String> {
    let out = run_until(runs, kind, fmus, threads, progress, None)?;
    Ok(out.into_iter().flatten().collect())
}

/// [`run_all`] that skips the runs not yet started once `stop` is set (Ctrl-C): `None` for a
/// skipped run.
fn run_until(
    runs: &[Run],
    kind: EngineKind,
    fmus: Option<&OpenFmus>,
    threads: usize,
    progress: &Progress,
    stop: Option<&AtomicBool>,
) -> Result<Vec<Option<Outcome>>, String> {
    run_until_with(runs, kind, fmus, threads, progress, stop, &|_, _| Ok(()))
}

/// [`run_until`], calling `on_done` with every finished run as it finishes (from the worker
/// thread; e.g. to append it to the study's journal). An error from `on_done` stops the study.
fn run_until_with(
    runs: &[Run],
    kind: EngineKind,
    fmus: Option<&OpenFmus>,
    threads: usize,
    progress: &Progress,
    stop: Option<&AtomicBool>,
    on_done: &(dyn Fn(&Run, &Outcome) -> Result<(), String> + Sync),
) -> Result<Vec<Option<Outcome>>, String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("thread pool: {e}"))?;
    let out = pool.install(|| {
        runs.par_iter()
            .with_max_len(1)
            .map(|r| {
                if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                    return Ok(None);
                }
                let o = run_one(r, kind, fmus, false)?;
                on_done(r, &o)?;
                progress.inc();
                Ok(Some(o))
            })
            .collect::<Result<Vec<_>, String>>()
    });
    progress.finish();
    out
}

/// [`run_until_with`] that keeps no outcome: every finished run goes to `on_done` only (a long
/// study journals its rows, so its memory does not grow with the runs flown). Returns how many
/// runs were flown (fewer than `runs` once `stop` is set).
pub fn run_each(
    runs: &[Run],
    kind: EngineKind,
    fmus: Option<&OpenFmus>,
    threads: usize,
    progress: &Progress,
    stop: Option<&AtomicBool>,
    on_done: &(dyn Fn(&Run, &Outcome) -> Result<(), String> + Sync),
) -> Result<usize, String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("thread pool: {e}"))?;
    let flown = AtomicUsize::new(0);
    let out = pool.install(|| {
        runs.par_iter().with_max_len(1).try_for_each(|r| {
            if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                return Ok(());
            }
            let o = run_one(r, kind, fmus, false)?;
            on_done(r, &o)?;
            progress.inc();
            flown.fetch_add(1, Ordering::Relaxed);
            Ok(())
        })
    });
    progress.finish();
    out.map(|()| flown.into_inner())
}
