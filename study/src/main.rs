//! `study`: the command line of the study crate (`cargo xtask study` calls it).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use clap::{CommandFactory, Parser, Subcommand};
use study::engine::{hms, run_each};
use study::report::{self, ReportOptions};
use study::{metrics, sample, EngineKind, Fmus, Plan, Progress, SampleTable, Study};

/// Many-run studies of the AUV controllers (`cargo xtask study` calls it).
#[derive(Parser)]
#[command(name = "study", version)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Sample, fly every run on all cores, write metrics + report
    Run(Args),
    /// Write only DIR/samples.csv (for another engine, e.g. Dask)
    Sample(Args),
    /// Report from DIR/samples.csv and DIR/metrics.csv
    Report(Args),
    /// Print the Python module of the names shared with the Rust tables (`cargo xtask docs`
    /// writes it to python/auv_study/_generated.py)
    #[command(hide = true)]
    PythonNames,
}

#[derive(clap::Args)]
struct Args {
    /// The study file (studies/*.toml)
    #[arg(value_name = "STUDY.toml")]
    study: PathBuf,
    /// fmu: the packaged FMUs in the Rust master (noisy rows with the sensor unit between plant
    /// and controller); rust: the pure-Rust closed loop for every row
    #[arg(long, value_name = "fmu|rust", default_value = "fmu", value_parser = engine)]
    engine: EngineKind,
    /// Output directory (default results/study/<name>)
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Where auv_plant.fmu and auv_controller.fmu are
    #[arg(long, value_name = "DIR", default_value = "target/fmu")]
    fmu_dir: PathBuf,
    /// Rayon threads (0: all cores)
    #[arg(long, value_name = "N", default_value_t = 0)]
    threads: usize,
    /// Override the study's case count (the first N cases: the same values)
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    cases: Option<u64>,
    /// Skip the PNG figures
    #[arg(long = "no-plots", action = clap::ArgAction::SetFalse)]
    plots: bool,
    /// No progress output
    #[arg(long)]
    quiet: bool,
    /// The command line to name in summary.md
    #[arg(long = "command", value_name = "TEXT")]
    command: Option<String>,
    /// Continue an interrupted `run` in DIR: keep the runs its journal (DIR/metrics.partial.csv)
    /// has, fly the others; with `sample`, check that DIR/samples.csv is the same table instead
    /// of failing later
    #[arg(long)]
    resume: bool,
    /// Restore a unit whose start values and initial inputs were seen before from the state
    /// serialized after that initialization, instead of initializing it (the same results;
    /// dearer for the packaged units today, so off by default: BENCHMARKS.md)
    #[arg(long)]
    warm_starts: bool,
}

fn engine(v: &str) -> Result<EngineKind, String> {
    v.parse()
}

fn load(a: &Args) -> Result<(Plan, PathBuf), String> {
    let mut plan = Study::from_toml_file(&a.study).map_err(|e| e.to_string())?;
    if let Some(n) = a.cases {
        plan.study.cases = n as usize;
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results/study").join(&plan.study.name));
    std::fs::create_dir_all(&out).map_err(|e| format!("create {}: {e}", out.display()))?;
    Ok((plan, out))
}

fn write_samples(a: &Args, plan: &Plan, out: &Path) -> Result<SampleTable, String> {
    let t = Instant::now();
    let table = sample::generate(plan).map_err(|e| e.to_string())?;
    let samples = out.join("samples.csv");
    if a.resume && samples.exists() {
        // Resuming is only sound for the very table the interrupted study flew.
        let old = std::fs::read_to_string(&samples).map_err(|e| e.to_string())?;
        if old != table.to_csv() {
            return Err(format!(
                "--resume: {} is not the table this study file gives (the study changed?); \
                 run without --resume to start afresh",
                samples.display()
            ));
        }
    }
    let text = std::fs::read_to_string(&a.study).map_err(|e| e.to_string())?;
    std::fs::write(out.join("study.toml"), text).map_err(|e| e.to_string())?;
    table.write(&out.join("samples.csv"))?;
    let scenarios = out.join(sample::SCENARIOS_FILE);
    std::fs::write(&scenarios, table.scenarios_jsonl())
        .map_err(|e| format!("write {}: {e}", scenarios.display()))?;
    if !a.quiet {
        eprintln!(
            "study `{}`: {} cases × {} controllers = {} runs; wrote {} ({:.2} s)",
            plan.study.name,
            plan.study.cases,
            plan.laws.len(),
            table.runs.len(),
            out.join("samples.csv").display(),
            t.elapsed().as_secs_f64()
        );
    }
    Ok(table)
}

fn header(a: &Args, engine_note: &str) -> String {
    let command = a.command.clone().unwrap_or_else(|| {
        format!(
            "cargo xtask study {}{}",
            a.study.display(),
            a.cases.map(|n| format!(" --cases {n}")).unwrap_or_default()
        )
    });
    format!("Generated by\n\n```sh\n{command}\n```\n\n{engine_note}\n")
}

fn fmus(a: &Args) -> Result<Option<Fmus>, String> {
    match a.engine {
        EngineKind::Fmu => Ok(Some(Fmus::in_dir(&a.fmu_dir)?)),
        EngineKind::Rust => Ok(None),
    }
}

fn run(a: &Args) -> Result<(), String> {
    let (plan, out) = load(a)?;
    let table = write_samples(a, &plan, &out)?;
    let found = fmus(a)?;
    // Unpacked and loaded once; every run instantiates them.
    let opened = found.as_ref().map(Fmus::open).transpose()?;
    let opened = opened.map(|o| {
        if a.warm_starts {
            o.with_warm_starts()
        } else {
            o
        }
    });
    let fmus = opened.as_ref();
    let threads = if a.threads == 0 {
        rayon::current_num_threads()
    } else {
        a.threads
    };
    // What an interrupted study already flew (its journal), when resuming; the journal is
    // rewritten with those rows and every run that finishes now is appended to it.
    let journal_path = out.join("metrics.partial.csv");
    let mut done: std::collections::BTreeMap<usize, metrics::MetricsRow> = Default::default();
    if a.resume && journal_path.exists() {
        for row in metrics::read_journal(&journal_path)? {
            let fits = table
                .runs
                .get(row.run)
                .is_some_and(|r| r.case == row.case && r.law.short_name() == row.law);
            if !fits {
                return Err(format!(
                    "--resume: run {} of {} does not belong to this sample table",
                    row.run,
                    journal_path.display()
                ));
            }
            done.insert(row.run, row);
        }
    }
    let resumed = done.len();
    let journal =
        metrics::Journal::create(&journal_path, &done.values().cloned().collect::<Vec<_>>())?;
    let todo: Vec<_> = table
        .runs
        .iter()
        .filter(|r| !done.contains_key(&r.run))
        .cloned()
        .collect();
    if !a.quiet && a.resume {
        eprintln!(
            "study: resuming: {resumed} of {} runs already in {}, {} to fly",
            table.runs.len(),
            journal_path.display(),
            todo.len()
        );
    }
    let progress = Progress::new(todo.len(), &plan.study.name, a.quiet);
    // Ctrl-C: finish the runs in flight, skip the rest, keep what is done; a second one exits.
    let stop: &'static AtomicBool = Box::leak(Box::new(AtomicBool::new(false)));
    let _ = ctrlc::set_handler(move || {
        if stop.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\nstudy: interrupted; finishing the runs in flight (Ctrl-C again to quit now)");
    });
    let memory = study::memory::MemorySampler::for_runs(todo.len());
    let load_before = load_average();
    let t = Instant::now();
    // Outcomes are not kept: each row is in the journal, read back below.
    run_each(
        &todo,
        a.engine,
        fmus,
        threads,
        &progress,
        Some(stop),
        &|r, o| {
            journal.append(&o.row(r))?;
            memory.run_finished();
            Ok(())
        },
    )?;
    let memory = memory.finish();
    let wall = t.elapsed().as_secs_f64();
    let load_after = load_average();
    for row in metrics::read_journal(&journal_path)? {
        done.insert(row.run, row);
    }
    if done.len() < table.runs.len() {
        return Err(format!(
            "interrupted after {} of {} runs ({}); their metrics are in {} (continue with --resume)",
            done.len(),
            table.runs.len(),
            hms(wall),
            journal_path.display()
        ));
    }
    // Rows in run order: the same file as an uninterrupted study.
    let rows: Vec<_> = done.into_values().collect();
    metrics::write(&out.join("metrics.csv"), &rows)?;
    std::fs::remove_file(&journal_path)
        .map_err(|e| format!("remove {}: {e}", journal_path.display()))?;
    let resumed_note = if resumed > 0 {
        format!(" ({resumed} of them resumed from an interrupted run; the speed counts the others)")
    } else {
        String::new()
    };
    let sim = todo.iter().map(|r| r.duration).sum::<f64>();
    let memory_note = memory
        .map(|m| format!(" {}", m.sentence()))
        .unwrap_or_default();
    let note = format!(
        "Engine: {} on {threads} rayon threads; {} runs{resumed_note} in {} ({:.1} runs/s, \
         {:.2} missions per second per core, {:.0} simulated seconds per wall second; load \
         average {load_before} before, {load_after} after).{memory_note}",
        match a.engine {
            EngineKind::Fmu => "the packaged FMUs in the Rust FMI master (rows with sensor noise: plant → sensors → controller)",
            EngineKind::Rust => "the pure-Rust closed loop",
        },
        rows.len(),
        hms(wall),
        todo.len() as f64 / wall,
        todo.len() as f64 / wall / threads.min(cores()) as f64,
        sim / wall
    );
    if !a.quiet {
        eprintln!("{note}\nwrote {}", out.join("metrics.csv").display());
    }
    report::write(
        &out,
        &plan,
        &table,
        &rows,
        &ReportOptions {
            header: header(a, &note),
            plots: a.plots,
            engine: a.engine,
            fmus,
        },
    )?;
    if !a.quiet {
        eprintln!("wrote {}", out.join("summary.md").display());
    }
    Ok(())
}

/// The cores this process may run on (a thread more than cores does not add a core).
fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

/// The 1, 5 and 15 min load averages (Linux), written beside a study's speed: the machine's
/// other work moves wall times.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn report_only(a: &Args) -> Result<(), String> {
    let (plan, out) = load(a)?;
    let table = SampleTable::read(&out.join("samples.csv"))?;
    let rows = metrics::read(&out.join("metrics.csv"))?;
    if rows.len() != table.runs.len() {
        return Err(format!(
            "{} has {} rows but the sample table has {} runs",
            out.join("metrics.csv").display(),
            rows.len(),
            table.runs.len()
        ));
    }
    let found = fmus(a)?;
    let opened = found.as_ref().map(Fmus::open).transpose()?;
    let mut engines: Vec<&str> = rows.iter().map(|r| r.engine.as_str()).collect();
    engines.sort_unstable();
    engines.dedup();
    let note = format!(
        "Metrics from the `{}` engine(s) (read from metrics.csv); worst-case trajectories flown \
         again locally.",
        engines.join("`, `")
    );
    report::write(
        &out,
        &plan,
        &table,
        &rows,
        &ReportOptions {
            header: header(a, &note),
            plots: a.plots,
            engine: a.engine,
            fmus: opened.as_ref(),
        },
    )?;
    if !a.quiet {
        eprintln!("wrote {}", out.join("summary.md").display());
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli: Cli = cmdline::parse();
    let result = match &cli.command {
        None => {
            // `study` alone: the list of commands.
            let _ = Cli::command().print_help();
            return ExitCode::SUCCESS;
        }
        Some(Command::Run(a)) => run(a),
        Some(Command::Sample(a)) => {
            load(a).and_then(|(plan, out)| write_samples(a, &plan, &out).map(|_| ()))
        }
        Some(Command::Report(a)) => report_only(a),
        Some(Command::PythonNames) => {
            print!("{}", study::python::module());
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("study: {e}");
            ExitCode::FAILURE
        }
    }
}
