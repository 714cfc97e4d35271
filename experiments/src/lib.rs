//! The experiments of the results table: every scenario flown with every control law of
//! [`Law::ALL`] (the paper's dynamic state feedback "AC", the PID baseline, the extended law and
//! the adaptive law), logged to CSV, plotted to PNG and summarised in a markdown table.
//!
//! # Scenarios
//! - **E1** nominal: the default mission, exact controller model (paper Figs. 3–6).
//! - **E2** model error: the hydrodynamic coefficients of the controller's internal model
//!   (added mass, drag, lift, fin lift; rigid-body quantities are measured and kept) scaled by
//!   +10, +20, +50, −10, −20 and −50 % (uniform, the paper's reading; Figs. 7–9), plus for each
//!   level ε ∈ {10, 20, 50} % an ensemble of [`E2_MIXED_SEEDS`] seeded mixed-sign patterns
//!   (each coefficient by `1 ± ε`), summarised by median and worst (no CSV or per-run plots).
//! - **E3** constant ocean current of 0.2 and 0.5 m/s **from the east** (the water flows west,
//!   `v_c = [0, −V, 0]` NED): a beam current on the northbound leg A and the southbound leg C,
//!   a head current on the eastbound leg B.
//! - **E4** sensor noise on the state the controller sees (position 0.1 m, attitude 0.5°,
//!   velocity 0.02 m/s, rate 0.2°/s, seed 42; the same noise sequence for every law).
//! - **E5** a vehicle the controller was not derived from: every [`PlantPreset`] (fins half
//!   and one and a half times as effective, fin servo lags of 0.1 and 0.3 s, three times the
//!   axial drag with `max_thrust` raised to match, neutral buoyancy, a propeller map, and all
//!   combined), the controller's model Prestero's.
//! - **E6** MSS's REMUS 100 mission ([`scenario::mss`]): seven waypoints over about 2.2 km down
//!   to 100 m, 1400 s, a current of 0.5 m/s towards 150° turning to 160° after 500 s and
//!   growing to 0.65 m/s after 800 s, 0.1 m/s vertical; the scenario of the field's reference
//!   autopilot (law 5).
//!
//! # Engines
//! The closed loop is run by an [`Engine`]: anything that turns a [`Case`] into a
//! [`MissionLog`]. Any `Fn(&Case) -> Result<MissionLog, String> + Sync` is an engine, so the
//! default [`rust_engine`] (the pure-Rust `control::mission::run`) can be replaced by an FMU
//! co-simulation with a closure:
//!
//! ```no_run
//! use experiments::{run_experiments, Case, Options};
//! use control::mission::MissionLog;
//!
//! let fmu_engine = |case: &Case| -> Result<MissionLog, String> {
//!     // Instantiate the plant and controller FMUs for `case` and co-simulate here.
//!     experiments::rust_engine(case)
//! };
//! let report = run_experiments(&fmu_engine, &Options::default()).unwrap();
//! println!("{}", report.markdown);
//! ```
//!
//! An engine returns `Err` when it cannot run the case at all; a mission that starts but
//! diverges returns `Ok` with [`MissionLog::failure`] set, and the table reports it.

pub mod csv;
pub mod estimates;
pub mod fmu_engine;
pub mod plots;
pub mod table;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use control::mission::{metrics, Metrics, MissionLog, SensorNoise};
use control::trajectory::Trajectory;
use control::{ErrorPattern, Law};
use model::sensors::SensorConfig;
pub use scenario::{PlantPreset, Scenario};

/// Every law, in table order ([`Law::ALL`]).
pub const LAWS: &[Law] = Law::ALL;

/// Levels ε of the mixed-sign E2 ensembles.
pub const E2_MIXED_LEVELS: [f64; 3] = [0.1, 0.2, 0.5];

/// Seeds `1..=E2_MIXED_SEEDS` of the mixed-sign patterns per level.
pub const E2_MIXED_SEEDS: u64 = 20;

/// Metrics are taken after the acceleration ramp (s).
pub const METRICS_FROM: f64 = 50.0;

/// Mission length of a full run (s).
pub const FULL_DURATION: f64 = 400.0;

/// Mission length with `--quick` (s).
pub const QUICK_DURATION: f64 = 150.0;

/// By default the CSV files keep every fifth sample (0.1 s): a full run then writes ~40 MB
/// instead of ~200 MB; the plots and metrics always use every sample.
pub const DEFAULT_CSV_EVERY: usize = 5;

/// The sensor noise of E4 (defined with the sensor model, which the sensor unit's `preset` 1
/// also uses).
pub const E4_NOISE: SensorNoise = model::sensors::E4_NOISE;

/// One closed-loop mission: an experiment flown with one law.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// The experiment's name (also its output directory).
    pub name: String,
    /// What is flown: the mission description every engine takes.
    pub scenario: Scenario,
}

/// Runs a [`Case`]: the pluggable closed-loop simulator.
///
/// Implemented for every `Fn(&Case) -> Result<MissionLog, String> + Sync`, so a function or a
/// closure is an engine. Engines run on several threads at once, one mission per call.
pub trait Engine: Sync {
    fn run(&self, case: &Case) -> Result<MissionLog, String>;
}

impl<F> Engine for F
where
    F: Fn(&Case) -> Result<MissionLog, String> + Sync,
{
    fn run(&self, case: &Case) -> Result<MissionLog, String> {
        self(case)
    }
}

/// A boxed engine, for choosing one at run time.
pub type BoxedEngine = Box<dyn Engine>;

/// The trajectory every case flies: the default mission, continuing straight past its end.
pub fn trajectory() -> Trajectory {
    control::mission::default_trajectory()
}

/// The default engine: the pure-Rust closed loop ([`Scenario::run_rust`]: the REMUS 100 plant
/// with the scenario's changes, on [`trajectory`]).
pub fn rust_engine(case: &Case) -> Result<MissionLog, String> {
    case.scenario.run_rust()
}

/// An experiment of the results table: the settings shared by the laws' cases.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// Directory name, e.g. `e2_model_error_p10`.
    pub name: String,
    /// Experiment group: `E1` … `E4`.
    pub group: &'static str,
    /// Human-readable title for plots and the table.
    pub title: String,
    pub model_error: f64,
    pub current: [f64; 3],
    pub noise: Option<SensorNoise>,
    /// The plant the controller was not derived from (E5); `None`: the REMUS 100 preset.
    pub plant_preset: Option<PlantPreset>,
    /// Flies the excitation mission ([`scenario::EXCITATION_MISSION`]) instead of the default.
    pub excitation: bool,
    /// Flies E6, MSS's REMUS 100 mission ([`Scenario::mss_remus100`]: its waypoints, start
    /// and time-varying current), instead of the paper's; the settings above other than the
    /// duration are ignored.
    pub mss: bool,
    pub duration: f64,
}

impl Experiment {
    fn new(name: String, group: &'static str, title: String, duration: f64) -> Self {
        Self {
            name,
            group,
            title,
            model_error: 0.0,
            current: [0.0; 3],
            noise: None,
            plant_preset: None,
            excitation: false,
            mss: false,
            duration,
        }
    }

    /// This experiment flown with `law`: the paper's mission with the experiment's model error
    /// (uniform), current (the vehicle starts drifting with it) and sensor noise.
    pub fn case(&self, law: Law) -> Case {
        if self.mss {
            let mut scenario = Scenario::mss_remus100().with_law(law);
            scenario.duration = self.duration;
            return Case {
                name: self.name.clone(),
                scenario,
            };
        }
        let mut scenario = Scenario::paper().with_law(law);
        if self.excitation {
            scenario = scenario
                .with_mission(scenario::excitation_mission())
                .expect("the shipped excitation mission builds");
        }
        scenario = scenario.with_current(self.current);
        scenario.duration = self.duration;
        scenario.model_error = self.model_error;
        scenario.sensors = self.noise.map(SensorConfig::from_noise);
        if let Some(preset) = self.plant_preset {
            scenario = scenario.with_plant_preset(preset);
        }
        Case {
            name: self.name.clone(),
            scenario,
        }
    }
}

/// All scenarios (E1–E4) with missions of `duration` seconds.
pub fn scenarios(duration: f64) -> Vec<Experiment> {
    let mut all = vec![Experiment::new(
        "e1_nominal".into(),
        "E1",
        "E1 nominal".into(),
        duration,
    )];
    for pct in [10i32, 20, 50, -10, -20, -50] {
        let sign = if pct > 0 { 'p' } else { 'm' };
        let mut s = Experiment::new(
            format!("e2_model_error_{sign}{}", pct.abs()),
            "E2",
            format!("E2 model error {pct:+} %"),
            duration,
        );
        s.model_error = f64::from(pct) / 100.0;
        all.push(s);
    }
    for (speed, tag) in [(0.2, "0p2"), (0.5, "0p5")] {
        let mut s = Experiment::new(
            format!("e3_current_east_{tag}"),
            "E3",
            format!("E3 current {speed} m/s from the east"),
            duration,
        );
        s.current = [0.0, -speed, 0.0];
        all.push(s);
    }
    let mut s = Experiment::new(
        "e4_sensor_noise".into(),
        "E4",
        "E4 sensor noise".into(),
        duration,
    );
    s.noise = Some(E4_NOISE);
    all.push(s);
    for preset in PlantPreset::ALL {
        let mut s = Experiment::new(
            format!("e5_{}", preset.name()),
            "E5",
            format!("E5 {}", preset.description()),
            duration,
        );
        s.plant_preset = Some(preset);
        all.push(s);
    }
    // The excitation mission (turns both ways, dives and climbs) on the REMUS 100 and on the
    // combined preset.
    for preset in [None, Some(PlantPreset::Combined)] {
        let tag = preset.map_or("remus100", |p| p.name());
        let mut s = Experiment::new(
            format!("e5_excitation_{tag}"),
            "E5",
            format!(
                "E5 excitation mission, {}",
                preset.map_or("REMUS 100", |p| p.name())
            ),
            duration,
        );
        s.plant_preset = preset;
        s.excitation = true;
        all.push(s);
    }
    all.push(e6(duration));
    all
}

/// E6, MSS's REMUS 100 mission: its full 1400 s for a full run, `duration` when shorter.
pub fn e6(duration: f64) -> Experiment {
    let mut s = Experiment::new(
        "e6_mss_remus100".into(),
        "E6",
        "E6 MSS REMUS 100 mission".into(),
        if duration >= FULL_DURATION {
            scenario::mss::DURATION
        } else {
            duration
        },
    );
    s.mss = true;
    s
}

/// One law's 3D position RMS over the mixed-sign patterns of one E2 level.
#[derive(Debug, Clone, PartialEq)]
pub struct MixedResult {
    pub level: f64,
    pub law: Law,
    /// `(seed, 3D position RMS after METRICS_FROM)`; `None` when the engine failed or the
    /// mission diverged (counted as the worst).
    pub runs: Vec<(u64, Option<f64>)>,
}

impl MixedResult {
    /// Median of the finished runs (a failed run counts as +∞).
    pub fn median(&self) -> Option<f64> {
        let mut v: Vec<f64> = self
            .runs
            .iter()
            .map(|r| r.1.unwrap_or(f64::INFINITY))
            .collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let n = v.len();
        Some(if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        })
    }

    /// The worst run `(seed, value)` (a failed run is worst, value +∞).
    pub fn worst(&self) -> Option<(u64, f64)> {
        self.runs
            .iter()
            .map(|&(seed, v)| (seed, v.unwrap_or(f64::INFINITY)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }
}

/// The mixed-sign E2 cases: every level, seed `1..=seeds` and law.
fn e2_mixed_cases(duration: f64, seeds: u64) -> Vec<Case> {
    let mut cases = Vec::new();
    for level in E2_MIXED_LEVELS {
        for seed in 1..=seeds {
            for &law in LAWS {
                let mut scenario = Scenario::paper().with_law(law);
                scenario.duration = duration;
                scenario.model_error = level;
                scenario.model_error_pattern = ErrorPattern::MixedSign { seed };
                cases.push(Case {
                    name: format!("e2_mixed_{:.0}_seed{seed}", 100.0 * level),
                    scenario,
                });
            }
        }
    }
    cases
}

/// Runs the mixed-sign E2 ensembles (seeds `1..=seeds`) with `engine`.
fn run_e2_mixed(engine: &dyn Engine, duration: f64, seeds: u64) -> Vec<MixedResult> {
    let cases = e2_mixed_cases(duration, seeds);
    let logs = run_cases(engine, &cases);
    let mut out: Vec<MixedResult> = Vec::new();
    for (case, log) in cases.iter().zip(logs) {
        let rms = log.ok().and_then(|l| {
            if l.failure.is_some() {
                None
            } else {
                Some(metrics(&l.samples, METRICS_FROM).position.rms).filter(|v| v.is_finite())
            }
        });
        let sc = &case.scenario;
        let ErrorPattern::MixedSign { seed } = sc.model_error_pattern else {
            unreachable!("mixed cases have mixed patterns")
        };
        match out
            .iter_mut()
            .find(|m| m.level == sc.model_error && m.law == sc.law)
        {
            Some(m) => m.runs.push((seed, rms)),
            None => out.push(MixedResult {
                level: sc.model_error,
                law: sc.law,
                runs: vec![(seed, rms)],
            }),
        }
    }
    out
}

/// One law's outcome in a scenario.
#[derive(Debug, Clone)]
pub struct LawRun {
    pub law: Law,
    /// The engine's log, or why the engine could not run the case.
    pub log: Result<MissionLog, String>,
}

impl LawRun {
    /// Metrics after [`METRICS_FROM`], when the engine produced a log.
    pub fn metrics(&self) -> Option<Metrics> {
        self.log
            .as_ref()
            .ok()
            .map(|l| metrics(&l.samples, METRICS_FROM))
    }
}

/// A scenario's runs, one per law, in [`LAWS`] order.
#[derive(Debug, Clone)]
pub struct ExperimentResult {
    pub experiment: Experiment,
    pub runs: Vec<LawRun>,
}

impl ExperimentResult {
    /// The run of `law`.
    pub fn run(&self, law: Law) -> Option<&LawRun> {
        self.runs.iter().find(|r| r.law == law)
    }
}

/// What to run and where to write.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Output directory (one subdirectory per scenario).
    pub out: PathBuf,
    /// Missions of [`QUICK_DURATION`] instead of [`FULL_DURATION`].
    pub quick: bool,
    /// Also write the results table here (e.g. the repository's `RESULTS.md`).
    pub results_md: Option<PathBuf>,
    /// Only scenarios whose name starts with one of these (all when empty).
    pub only: Vec<String>,
    /// The command printed at the top of the table as the way to regenerate it.
    pub command: String,
    /// Write every n-th sample to the CSV files (1: every 0.02 s step; default 5: 0.1 s).
    pub csv_every: usize,
    /// Mixed-sign patterns per E2 level (default [`E2_MIXED_SEEDS`]; 0 = none).
    pub mixed_seeds: u64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            out: PathBuf::from("results"),
            quick: false,
            results_md: None,
            only: Vec::new(),
            command: "cargo run --release -p experiments".into(),
            csv_every: DEFAULT_CSV_EVERY,
            mixed_seeds: E2_MIXED_SEEDS,
        }
    }
}

/// The figure of law 4's estimates on E5's excitation mission (in the output directory).
pub const E5_ESTIMATES_PLOT: &str = "e5_excitation_estimates.png";

/// What [`run_experiments`] did.
#[derive(Debug, Clone)]
pub struct Report {
    pub results: Vec<ExperimentResult>,
    /// The mixed-sign E2 ensembles (empty when no E2 case was selected).
    pub mixed: Vec<MixedResult>,
    /// Law 4's estimates over the E2 ±50 % missions (pure Rust; empty without E2).
    pub estimates: Vec<estimates::EstimateTrace>,
    /// Law 4's estimates and input gains over E5's excitation-mission cases (pure Rust; empty
    /// when none was selected).
    pub excitation_estimates: Vec<estimates::EstimateTrace>,
    /// The results table (as written to `<out>/results.md`).
    pub markdown: String,
    /// Every file written.
    pub files: Vec<PathBuf>,
    /// Engine errors and failed missions, one line each (empty when all ran to the end).
    pub problems: Vec<String>,
    /// Wall-clock time of the missions, and of the CSV files, plots and tables.
    pub mission_time: std::time::Duration,
    pub output_time: std::time::Duration,
}

/// Maps `f` over `items` on all available cores (scoped threads pulling from a shared index);
/// the results keep the order of `items`.
fn parallel_map<T, R, F>(items: &[T], f: F) -> Vec<R>
where
    T: Sync,
    R: Send,
    F: Fn(&T) -> R + Sync,
{
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(items.len())
        .max(1);
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<R>>> = items.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(i) else { break };
                let r = f(item);
                *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
            });
        }
    });
    slots
        .into_iter()
        .map(|m| {
            m.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .expect("every item was mapped")
        })
        .collect()
}

/// Runs `cases` with `engine` in parallel. A panicking engine counts as an engine error.
fn run_cases(engine: &dyn Engine, cases: &[Case]) -> Vec<Result<MissionLog, String>> {
    parallel_map(cases, |case| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| engine.run(case))).unwrap_or_else(
            |p| {
                let msg = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "unknown panic".into());
                Err(format!("engine panicked: {msg}"))
            },
        )
    })
}

/// Replaces the errors in the log's diagnostics by those of the **true** state.
///
pub use control::mission::use_true_errors;

/// Runs every scenario with every law; the logs' errors are those of the true state (the one
/// rule, [`scenario::TrueErrors`], applied to the cases with sensor noise: without noise the
/// reported errors are already the true ones).
fn run_scenarios(engine: &dyn Engine, scenarios: &[Experiment]) -> Vec<ExperimentResult> {
    let cases: Vec<Case> = scenarios
        .iter()
        .flat_map(|s| LAWS.iter().map(|&law| s.case(law)))
        .collect();
    let mut logs = run_cases(engine, &cases)
        .into_iter()
        .zip(&cases)
        .map(|(mut r, case)| {
            if let (Ok(log), Some(_)) = (&mut r, case.scenario.sensors) {
                // A scenario whose law cannot fly its reference logged nothing to correct.
                if let Ok(mut truth) = scenario::TrueErrors::of(&case.scenario) {
                    truth.apply(log);
                }
            }
            r
        });
    scenarios
        .iter()
        .map(|s| ExperimentResult {
            experiment: s.clone(),
            runs: LAWS
                .iter()
                .map(|&law| LawRun {
                    law,
                    log: logs.next().expect("one log per case"),
                })
                .collect(),
        })
        .collect()
}

/// The file-name stem of a law's outputs ([`Law::file_stem`]: `ac`, `pid`, …).
pub fn law_file_stem(law: Law) -> &'static str {
    law.file_stem()
}

fn write_file(path: &Path, text: &str) -> Result<(), String> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
    }
    std::fs::write(path, text).map_err(|e| format!("writing {}: {e}", path.display()))
}

/// Writes one scenario's CSV files (every `csv_every`-th sample) and plots into
/// `<out>/<scenario>/`.
fn write_scenario(
    out: &Path,
    result: &ExperimentResult,
    csv_every: usize,
) -> Result<Vec<PathBuf>, String> {
    let dir = out.join(&result.experiment.name);
    std::fs::create_dir_all(&dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
    let mut files = Vec::new();
    for run in &result.runs {
        if let Ok(log) = &run.log {
            let path = dir.join(format!("{}.csv", law_file_stem(run.law)));
            csv::write(&path, log, csv_every)?;
            files.push(path);
        }
    }
    let traj = result
        .experiment
        .case(result.runs.first().map_or(Law::Pid, |r| r.law))
        .scenario
        .trajectory()?;
    files.extend(plots::plot_scenario(&dir, result, &traj)?);
    Ok(files)
}

/// The mission duration of these options and the scenarios `--only` selects.
fn selected_scenarios(options: &Options) -> (f64, Vec<Experiment>) {
    let duration = if options.quick {
        QUICK_DURATION
    } else {
        FULL_DURATION
    };
    let selected: Vec<Experiment> = scenarios(duration)
        .into_iter()
        .filter(|s| options.only.is_empty() || options.only.iter().any(|p| s.name.starts_with(p)))
        .collect();
    (duration, selected)
}

/// How many missions [`run_experiments`] asks its engine for with these options (each case with
/// every law, and E2's mixed-sign cases): the total of a progress count.
pub fn planned_missions(options: &Options) -> usize {
    let (duration, selected) = selected_scenarios(options);
    let mixed = if selected.iter().any(|s| s.group == "E2") && options.mixed_seeds > 0 {
        e2_mixed_cases(duration, options.mixed_seeds).len()
    } else {
        0
    };
    selected.len() * LAWS.len() + mixed
}

/// Runs the selected scenarios with `engine`, writes CSV files, plots and the results table.
///
/// Fails on an I/O or plotting error (including a missing font); engine errors and failed
/// missions do not stop the run but are listed in [`Report::problems`] and in the table.
pub fn run_experiments(engine: &dyn Engine, options: &Options) -> Result<Report, String> {
    plots::init_fonts()?;
    let (duration, selected) = selected_scenarios(options);
    if selected.is_empty() {
        return Err(format!("no scenario matches {:?}", options.only));
    }
    let t0 = std::time::Instant::now();
    let results = run_scenarios(engine, &selected);
    let mixed = if selected.iter().any(|s| s.group == "E2") && options.mixed_seeds > 0 {
        run_e2_mixed(engine, duration, options.mixed_seeds)
    } else {
        Vec::new()
    };
    let traces = if selected.iter().any(|s| s.group == "E2") {
        // The uniform −50 % case and law 4's worst mixed ±50 % pattern.
        let worst_seed = mixed
            .iter()
            .find(|m| m.level == 0.5 && m.law == Law::Adaptive)
            .and_then(|m| m.worst())
            .map_or(1, |w| w.0);
        vec![
            estimates::trace(
                "law 4, uniform -50 %",
                -0.5,
                ErrorPattern::Uniform,
                duration,
            )?,
            estimates::trace(
                &format!("law 4, mixed signs ±50 %, seed {worst_seed} (its worst)"),
                0.5,
                ErrorPattern::MixedSign { seed: worst_seed },
                duration,
            )?,
        ]
    } else {
        Vec::new()
    };
    // Law 4's estimates and input gains against the plant's on the excitation mission (E5).
    let excitation_traces = selected
        .iter()
        .filter(|s| s.excitation)
        .map(|s| estimates::trace_scenario(&s.title, &s.case(Law::Adaptive).scenario))
        .collect::<Result<Vec<_>, _>>()?;
    let mission_time = t0.elapsed();
    let t1 = std::time::Instant::now();

    let mut problems = Vec::new();
    for r in &results {
        for run in &r.runs {
            match &run.log {
                Err(e) => problems.push(format!(
                    "{} / {}: engine error: {e}",
                    r.experiment.name,
                    run.law.short_name()
                )),
                Ok(log) => {
                    if let Some(f) = &log.failure {
                        problems.push(format!(
                            "{} / {}: mission failed: {f}",
                            r.experiment.name,
                            run.law.short_name()
                        ));
                    }
                }
            }
        }
    }

    let written = parallel_map(&results, |r| {
        write_scenario(&options.out, r, options.csv_every)
    });
    let mut files = Vec::new();
    for w in written {
        files.extend(w?);
    }
    if let Some(p) = plots::plot_model_error_summary(&options.out, &results, &mixed)? {
        files.push(p);
    }
    if !traces.is_empty() {
        std::fs::create_dir_all(&options.out).map_err(|e| e.to_string())?;
        files.push(estimates::plot(
            &options.out.join("e2_adaptive_estimates.png"),
            &traces,
        )?);
    }
    if !excitation_traces.is_empty() {
        std::fs::create_dir_all(&options.out).map_err(|e| e.to_string())?;
        files.push(estimates::plot(
            &options.out.join(E5_ESTIMATES_PLOT),
            &excitation_traces,
        )?);
    }

    let date = table::utc_date_today();
    let markdown = table::results_markdown(
        &results,
        &mixed,
        &traces,
        &excitation_traces,
        &options.command,
        &date,
        Path::new(""),
    );
    let md_path = options.out.join("results.md");
    write_file(&md_path, &markdown)?;
    files.push(md_path);
    if let Some(extra) = &options.results_md {
        let base = table::relative_dir(extra, &options.out);
        let md = table::results_markdown(
            &results,
            &mixed,
            &traces,
            &excitation_traces,
            &options.command,
            &date,
            &base,
        );
        write_file(extra, &md)?;
        files.push(extra.clone());
    }
    Ok(Report {
        results,
        mixed,
        estimates: traces,
        excitation_estimates: excitation_traces,
        markdown,
        files,
        problems,
        mission_time,
        output_time: t1.elapsed(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn law_5_true_segment_errors_are_its_own_without_noise() {
        // Long enough for a waypoint switch (the first segment is about 200 m).
        let case = e6(QUICK_DURATION).case(Law::Alos);
        let log = rust_engine(&case).unwrap();
        assert!(log.failure.is_none());
        let mut recomputed = log.clone();
        let traj = case.scenario.trajectory().unwrap();
        scenario::TrueErrors::of(&case.scenario)
            .unwrap()
            .apply(&mut recomputed);
        // The switch is in the log: the reference position jumps to the next segment.
        let first = traj.waypoints().points()[1];
        assert!(log
            .samples
            .iter()
            .any(|s| s.diagnostics.position_ref[2] > first[2]));
        for (a, b) in log.samples.iter().zip(&recomputed.samples) {
            assert_eq!(a.diagnostics.errors, b.diagnostics.errors, "t = {}", a.time);
        }
    }

    #[test]
    fn scenario_names_are_unique() {
        let all = scenarios(1.0);
        assert_eq!(all.len(), 10 + PlantPreset::ALL.len() + 2 + 1); // E1–E4, E5, its excitation pair, E6
        let mut names: Vec<&str> = all.iter().map(|s| s.name.as_str()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), all.len());
    }

    /// E5 flies every plant preset once on the default path, and the excitation mission; each
    /// case's plant is its preset's.
    #[test]
    fn e5_flies_every_plant_preset() {
        let e5: Vec<Experiment> = scenarios(10.0)
            .into_iter()
            .filter(|s| s.group == "E5")
            .collect();
        for p in PlantPreset::ALL {
            let cases: Vec<&Experiment> = e5
                .iter()
                .filter(|s| s.plant_preset == Some(p) && !s.excitation)
                .collect();
            assert_eq!(cases.len(), 1, "{}", p.name());
            let case = cases[0].case(Law::Adaptive).scenario;
            let expect = Scenario::paper()
                .with_law(Law::Adaptive)
                .with_plant_preset(p);
            assert_eq!(
                case,
                Scenario {
                    duration: 10.0,
                    ..expect
                }
            );
        }
        let excitation: Vec<&Experiment> = e5.iter().filter(|s| s.excitation).collect();
        assert!(!excitation.is_empty());
        for s in excitation {
            let sc = s.case(Law::Pid).scenario;
            assert_eq!(sc.mission, Some(scenario::excitation_mission()));
        }
    }

    #[test]
    fn closures_are_engines() {
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let engine = |_: &Case| -> Result<MissionLog, String> {
            calls.fetch_add(1, Ordering::Relaxed);
            Err("no engine here".into())
        };
        let results = run_scenarios(&engine, &scenarios(1.0)[..2]);
        assert_eq!(calls.load(Ordering::Relaxed), 2 * LAWS.len());
        assert!(results.iter().flat_map(|r| &r.runs).all(|r| r.log.is_err()));
        let panicking = |_: &Case| -> Result<MissionLog, String> { panic!("boom") };
        let results = run_scenarios(&panicking, &scenarios(1.0)[..1]);
        assert!(matches!(&results[0].runs[0].log, Err(e) if e.contains("boom")));
    }
}
