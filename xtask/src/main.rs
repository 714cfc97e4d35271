//! Project tasks: `cargo xtask <task>`. Run `cargo xtask help` (or `--help`) for the list.
//!
//! Every task runs from the workspace root and shells out only to cargo, rustc's tools and the
//! project's Python venv; nothing here needs a shell script.

mod bench;
mod python;
mod reliability;
mod study;
mod util;

use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

use util::{cargo, project_root, Result};

/// `cargo xtask <task>`: the project's tasks. Without a task, this help.
#[derive(Parser)]
#[command(
    name = "xtask",
    bin_name = "cargo xtask",
    version,
    about = "Project tasks: build and package the FMUs, fly the paper's experiments, test, \
             document, harden, study and benchmark."
)]
struct Cli {
    #[command(subcommand)]
    task: Option<Task>,
}

#[derive(Subcommand)]
enum Task {
    /// The main job: the FMUs, E1-E5 through them -> RESULTS.md, results/, docs/figures/
    ///
    /// Builds the FMUs, flies E1-E5 (every law) through them in the Rust FMI
    /// master, writes results/ (CSV, plots), RESULTS.md and docs/figures/.
    Paper {
        /// No progress output
        #[arg(long)]
        quiet: bool,
    },
    /// Build and package the units, the SSP and OSP systems into target/fmu/
    ///
    /// Builds the three units in release and packages target/fmu/*.fmu (FMI 2.0 and 3.0), the
    /// SSP 1.0 systems auv_system.ssp and auv_system_sensors.ssp and the OSP files beside them;
    /// linked against glibc 2.17 with cargo-zigbuild (installed into .venv) and checked to load
    /// on glibc >= 2.17.
    Fmu {
        /// Plain cargo build for this machine (development; not the shipped units)
        #[arg(long)]
        host: bool,
    },
    /// Check archives: layout, modelDescription.xml, symbols, glibc >= 2.17
    ///
    /// Checks the archive layout, modelDescription.xml, exported symbols, and that every binary
    /// loads on glibc >= 2.17.
    FmuCheck {
        /// FILE.fmu or FILE.ssp
        #[arg(required = true, value_name = "FILE")]
        files: Vec<String>,
    },
    /// Everything CI runs (fmt, clippy, FMUs, Rust tests, valgrind, Python tests)
    ///
    /// fmt check, clippy -D warnings, the FMUs, all Rust tests (debug, then the FMI-facing crates
    /// again in release), valgrind on the C-ABI driver and on `cosim` with third-party units,
    /// then the Python tests (fmpy, libcosim, Ecos, Dask) in a local venv (.venv).
    Test,
    /// Regenerate (or check) docs/VARIABLES.md, the variable tables of the units, and
    /// python/auv_study/_generated.py, the names Python shares with the Rust tables
    Docs {
        /// Fail instead of writing when the file is out of date
        #[arg(long)]
        check: bool,
    },
    /// Hardening of the FMI boundary -> RELIABILITY.md
    ///
    /// Misuse, physical faults, fuzzing, threads, instantiate/free cycles, valgrind; writes
    /// RELIABILITY.md.
    Reliability(reliability::Args),
    /// `cosim` under valgrind with third-party units (part of `test`)
    ///
    /// The release `cosim` binary under valgrind with pythonfmu units swapped in (our plant + a
    /// Python PID, a Python plant + our controller).
    ValgrindCosim,
    /// A many-run study (studies/*.toml) -> results/study/<name>/summary.md
    ///
    /// All cores via rayon through the FMUs, or the same sample table on a Dask scheduler.
    Study(study::Args),
    /// Physics benches beside CasADi's C code -> BENCHMARKS.md (`bench targets`: speed targets)
    ///
    /// The physics benches with the CasADi baseline (optional: needs Python and a C compiler);
    /// writes BENCHMARKS.md's tables from that one run. `bench targets`: the FMUs, then the
    /// controller and 400 s mission benches and the 1000-mission study; writes the targets table.
    Bench(bench::Args),
    /// Regenerate docs/OPEN-LOOP.md (Prestero's manoeuvres, plane eigenvalues)
    OpenLoop,
}

fn main() -> ExitCode {
    let cli: Cli = cmdline::parse();
    let Some(task) = cli.task else {
        // `cargo xtask` alone: the list of tasks, as before clap.
        let _ = Cli::command().print_help();
        return ExitCode::SUCCESS;
    };
    let result = match task {
        Task::Test => test(),
        Task::Fmu { host } => fmu_build(if host {
            xtask::fmu::Build::Host
        } else {
            xtask::fmu::Build::Baseline
        })
        .map(|_| ()),
        Task::Paper { quiet } => paper(quiet),
        Task::FmuCheck { files } => fmu_check(&files),
        Task::OpenLoop => open_loop(),
        Task::Bench(args) => bench::run_benches(&args, || fmu().map(|_| ())),
        Task::Docs { check } => docs(check),
        Task::Reliability(args) => reliability::run(&args, || fmu().map(|_| ())),
        Task::ValgrindCosim => fmu()
            .and_then(|_| python::venv())
            .and_then(|python| reliability::valgrind_cosim(&python)),
        Task::Study(args) => if args.no_plots {
            Ok(())
        } else {
            ensure_fonts()
        }
        .and_then(|()| study::study(&args, || fmu().map(|_| ()))),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The project's FMU crates: (package, modelIdentifier).
const UNITS: [(&str, &str); 3] = [
    ("fmu-plant", "auv_plant"),
    ("fmu-controller", "auv_controller"),
    ("fmu-sensors", "auv_sensors"),
];

/// The shipped build: every archive's binaries checked against the glibc 2.17 baseline.
fn fmu() -> Result<Vec<std::path::PathBuf>> {
    fmu_build(xtask::fmu::Build::Baseline)
}

fn fmu_build(build: xtask::fmu::Build) -> Result<Vec<std::path::PathBuf>> {
    use xtask::fmu::Build;
    let packages: Vec<&str> = UNITS.iter().map(|u| u.0).collect();
    match build {
        Build::Baseline => xtask::fmu::build_cdylibs_baseline(&packages, &python::build_tools()?)?,
        Build::Host => xtask::fmu::build_cdylibs(&packages)?,
    }
    let out = xtask::fmu::target_dir().join("fmu");
    let mut paths = Vec::new();
    for (package, id) in UNITS {
        for version in [xtask::fmu::FmiVersion::Fmi2, xtask::fmu::FmiVersion::Fmi3] {
            let path = xtask::fmu::package_crate_version(build, package, id, &out, version)?;
            let report = xtask::fmu::check_fmu(&path, true)?;
            println!("wrote {} (token {})", path.display(), report.guid);
            paths.push(path);
        }
    }
    paths.extend(system_ssp(&out)?);
    if build == Build::Baseline {
        for path in &paths {
            for (so, linkage) in xtask::fmu::check_archive_linkage(path)? {
                print_linkage(path, &so, &linkage);
            }
        }
    } else {
        println!("host build: for this machine only (`cargo xtask fmu` builds the shipped units)");
    }
    Ok(paths)
}

fn print_linkage(archive: &std::path::Path, so: &str, linkage: &xtask::fmu::Linkage) {
    let glibc = linkage.glibc.map(xtask::fmu::version_string);
    println!(
        "{}: {so}: needs GLIBC_{} at most, {}",
        archive.display(),
        glibc.as_deref().unwrap_or("-"),
        linkage.needed.join(" ")
    );
}

/// `target/fmu/auv_system.ssp` (a parameter set per law, the default one bound) and the OSP files beside
/// it, from the FMI 2 archives just written.
fn system_ssp(out: &std::path::Path) -> Result<Vec<std::path::PathBuf>> {
    // E6's values come from the scenario crate (the one mapping from a mission to the units'
    // variables), through its binary: xtask links no mission code.
    xtask::fmu::cargo(&[
        "build",
        "--release",
        "-q",
        "-p",
        "scenario",
        "--bin",
        "scenario-values",
    ])?;
    let values = xtask::fmu::target_dir().join("release/scenario-values");
    let printed = std::process::Command::new(&values)
        .output()
        .map_err(|e| format!("cannot run {}: {e}", values.display()))?;
    if !printed.status.success() {
        return Err(format!("{} failed ({})", values.display(), printed.status));
    }
    let e6 = xtask::ssp::parse_mission_values(&String::from_utf8_lossy(&printed.stdout))?;
    let paths = xtask::ssp::write_systems(out, &e6)?;
    xtask::osp::write_system(out)?;
    Ok(paths)
}

fn fmu_check(paths: &[String]) -> Result<()> {
    for p in paths {
        let path = std::path::Path::new(p);
        if !p.ends_with(".ssp") {
            let r = xtask::fmu::check_fmu(path, true)?;
            println!(
                "{p}: ok ({}, guid {}, {} entries)",
                r.model_identifier,
                r.guid,
                r.entries.len()
            );
        }
        for (so, linkage) in xtask::fmu::check_archive_linkage(path)? {
            print_linkage(path, &so, &linkage);
        }
    }
    Ok(())
}

/// Plots need DejaVu Sans (no font is committed); install Debian's package when it is missing
/// and we may (root), else say what to install.
fn ensure_fonts() -> Result<()> {
    let font = std::path::Path::new("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf");
    if font.exists() || std::env::var_os("EXPERIMENTS_FONT").is_some() {
        return Ok(());
    }
    let root = util::capture("id", &["-u"])
        .map(|s| s.trim() == "0")
        .unwrap_or(false);
    if !root {
        return Err(
            "plots need DejaVu Sans: install fonts-dejavu-core (or set EXPERIMENTS_FONT)".into(),
        );
    }
    util::run("apt-get", &["update", "-qq"])?;
    util::run("apt-get", &["install", "-y", "-qq", "fonts-dejavu-core"])
}

fn paper(quiet: bool) -> Result<()> {
    ensure_fonts()?;
    fmu()?;
    let mut args = vec![
        "run",
        "--release",
        "-p",
        "experiments",
        "--",
        "--fmu",
        "target/fmu",
        "--out",
        "results",
        "--results-md",
        "RESULTS.md",
        "--command",
        "cargo xtask paper",
    ];
    if quiet {
        args.push("--quiet");
    }
    cargo(&args)?;
    // RESULTS.md gains the many-run findings (regenerated by `cargo xtask study`, see
    // studies/README.md), so the one results page has both.
    let root = project_root();
    let findings = std::fs::read_to_string(root.join("studies/FINDINGS.md"))
        .map_err(|e| format!("studies/FINDINGS.md: {e}"))?;
    let results = root.join("RESULTS.md");
    let mut text = std::fs::read_to_string(&results).map_err(|e| format!("RESULTS.md: {e}"))?;
    text.push('\n');
    text.push_str(&findings);
    std::fs::write(&results, text).map_err(|e| format!("RESULTS.md: {e}"))?;
    // The nominal case's figures and the model-error summary go where the docs can show them.
    let figures = root.join("docs/figures");
    std::fs::create_dir_all(&figures).map_err(|e| e.to_string())?;
    for (from, to) in [
        ("results/e1_nominal/path_3d.png", "e1_path_3d.png"),
        (
            "results/e1_nominal/path_projections.png",
            "e1_path_projections.png",
        ),
        (
            "results/e1_nominal/position_errors_steady.png",
            "e1_position_errors_steady.png",
        ),
        (
            "results/e1_nominal/attitude_errors.png",
            "e1_attitude_errors.png",
        ),
        ("results/e1_nominal/commands.png", "e1_commands.png"),
        (
            "results/e2_model_error_summary.png",
            "e2_model_error_summary.png",
        ),
        (
            "results/e2_adaptive_estimates.png",
            "e2_adaptive_estimates.png",
        ),
        (
            "results/e3_current_east_0p5/path_projections.png",
            "e3_current_0p5_path_projections.png",
        ),
        (
            "results/e5_combined/path_projections.png",
            "e5_combined_path_projections.png",
        ),
    ] {
        std::fs::copy(root.join(from), figures.join(to))
            .map_err(|e| format!("copy {from}: {e}"))?;
    }
    println!("wrote RESULTS.md, results/ and docs/figures/");
    Ok(())
}

fn test() -> Result<()> {
    ensure_fonts()?;
    cargo(&["fmt", "--all", "--", "--check"])?;
    cargo(&[
        "clippy",
        "--workspace",
        "--all-targets",
        "--",
        "-D",
        "warnings",
    ])?;
    fmu()?; // the Rust integration tests and the Python tests load the packaged units
    docs(true)?;
    let python = python::venv()?; // before cargo test: the runner's tests build pythonfmu units
    cargo(&["test", "--workspace"])?;
    // What we ship is what we test: the FMI-facing crates again on release builds (a bug such
    // as a dangling pointer can hide in a debug build); their dependencies are already built
    // in release for the FMUs and the valgrind step.
    cargo(&[
        "test",
        "--release",
        "-p",
        "runner",
        "-p",
        "study",
        "-p",
        "reliability",
        "-p",
        "integration-tests",
    ])?;
    reliability::valgrind_check()?; // the C-ABI driver under valgrind (~30 s)
    reliability::valgrind_cosim(&python)?; // cosim with pythonfmu units under valgrind (~1 min)
    python::pytest()
}

/// `docs/VARIABLES.md` from the units' own model descriptions (the tables are the source), and
/// `python/auv_study/_generated.py` from the study's tables (`study::python`).
/// With `check`, fail instead of writing when the file is out of date (CI runs that).
fn docs(check: bool) -> Result<()> {
    let mut text = String::from(
        "# Variables of the units\n\nGenerated by `cargo xtask docs` from the units' variable \
         tables (the same tables produce `modelDescription.xml`); do not edit.\n",
    );
    // The describe binaries of the shipped build (up to date after `fmu()`), so that CI does not
    // compile the model a second time in release for the host.
    let packages: Vec<&str> = UNITS.iter().map(|u| u.0).collect();
    xtask::fmu::build_cdylibs_baseline(&packages, &python::build_tools()?)?;
    for (_, id) in UNITS {
        let describe = xtask::fmu::Build::Baseline
            .profile_dir()
            .join(format!("{id}-describe"));
        let xml = util::capture(&describe.to_string_lossy(), &[])?;
        text.push_str(&format!(
            "\n## `{id}`\n\n{}",
            xtask::fmu::variables_markdown(&xml)?
        ));
    }
    generated("docs/VARIABLES.md", &text, check)?;
    // The names the Python engine shares with the Rust tables (states, commands, the study's
    // CSV columns), from the study binary that writes those tables.
    cargo(&["build", "--release", "-q", "-p", "study", "--bin", "study"])?;
    let study = xtask::fmu::target_dir().join("release/study");
    let names = util::capture(&study.to_string_lossy(), &["python-names"])?;
    generated("python/auv_study/_generated.py", &names, check)
}

/// Writes a generated file (relative to the project root), or with `check` fails when the
/// tracked one differs from `text`.
fn generated(relative: &str, text: &str, check: bool) -> Result<()> {
    let path = project_root().join(relative);
    if check {
        let current = std::fs::read_to_string(&path).unwrap_or_default();
        if current != text {
            return Err(format!("{relative} is out of date: run `cargo xtask docs`"));
        }
        println!("{} is up to date", path.display());
        return Ok(());
    }
    std::fs::write(&path, text).map_err(|e| format!("write {}: {e}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}

fn open_loop() -> Result<()> {
    let out = util::capture(
        "cargo",
        &[
            "run",
            "-q",
            "--release",
            "-p",
            "model",
            "--example",
            "open_loop",
        ],
    )?;
    let path = project_root().join("docs/OPEN-LOOP.md");
    let text = format!(
        "# Open-loop behaviour of the REMUS 100 preset\n\n\
         Regenerate with `cargo xtask open-loop`. Reported, not tuned to: the coefficients are \
         Prestero's (see `model/presets/remus100.toml`).\n\n{out}"
    );
    std::fs::create_dir_all(path.parent().ok_or("no parent")?).map_err(|e| e.to_string())?;
    std::fs::write(&path, text).map_err(|e| format!("write {}: {e}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}
