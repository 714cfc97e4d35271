//! Project tasks: `cargo xtask <task>`. Run `cargo xtask help` for the list.
//!
//! Every task runs from the workspace root and shells out only to cargo, rustc's tools and the
//! project's Python venv; nothing here needs a shell script.

mod python;
mod reliability;
mod study;
mod util;

use std::process::ExitCode;

use util::{cargo, project_root, Result};

const HELP: &str = "\
cargo xtask <task>

tasks:
  paper       the main job: build the FMUs, fly E1-E4 (AC, PID, extended) through them in
              the Rust FMI master, write results/ (CSV, plots), RESULTS.md and docs/figures/
  fmu         build both units in release and package, from the same binaries and tables,
              target/fmu/auv_plant.fmu, auv_controller.fmu (FMI 2.0; the plant also
              Model Exchange), auv_plant-fmi3.fmu, auv_controller-fmi3.fmu (FMI 3.0) and
              the SSP 1.0 system target/fmu/auv_system.ssp (plant + controller, FMI 2)
  fmu-check FILE.fmu...   check archive layout, modelDescription.xml, exported symbols
  test        everything CI runs: fmt check, clippy -D warnings, all Rust tests, the FMUs,
              then the Python (fmpy) tests in a local venv (.venv, created if missing)
  docs [--check]  regenerate (or check) docs/VARIABLES.md, the variable tables of both units
  reliability [--fuzz-seconds N] [--cycles M] [--no-valgrind]
              hardening of the FMI boundary: misuse, physical faults, N s of fuzzing,
              threads, M instantiate/free cycles, valgrind; writes RELIABILITY.md
  study STUDY.toml [--engine fmu|rust] [--out DIR] [--scheduler ADDR] [--threads N]
              [--cases N] [--no-plots] [--quiet]
              a many-run study (studies/*.toml): all cores via rayon through the FMUs, or
              the same sample table on a Dask scheduler; results/study/<name>/summary.md
  open-loop   regenerate docs/OPEN-LOOP.md (Prestero's manoeuvres, plane eigenvalues)
  help        this text
";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let task = args.first().map(String::as_str).unwrap_or("help");
    let result = match task {
        "test" => test(),
        "fmu" => fmu().map(|_| ()),
        "paper" => paper(),
        "fmu-check" => fmu_check(&args[1..]),
        "open-loop" => open_loop(),
        "docs" => docs(args.get(1).map(String::as_str) == Some("--check")),
        "reliability" => reliability::run(&args[1..], || fmu().map(|_| ())),
        "study" => {
            if args.iter().any(|a| a == "--no-plots") {
                Ok(())
            } else {
                ensure_fonts()
            }
        }
        .and_then(|()| study::study(&args[1..], || fmu().map(|_| ()))),
        "help" | "--help" | "-h" => {
            print!("{HELP}");
            Ok(())
        }
        other => Err(format!("unknown task `{other}`\n\n{HELP}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask {task}: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The project's FMU crates: (package, modelIdentifier).
const UNITS: [(&str, &str); 2] = [
    ("fmu-plant", "auv_plant"),
    ("fmu-controller", "auv_controller"),
];

fn fmu() -> Result<Vec<std::path::PathBuf>> {
    let packages: Vec<&str> = UNITS.iter().map(|u| u.0).collect();
    xtask::fmu::build_cdylibs(&packages)?;
    let out = xtask::fmu::target_dir().join("fmu");
    let mut paths = Vec::new();
    for (package, id) in UNITS {
        for version in [xtask::fmu::FmiVersion::Fmi2, xtask::fmu::FmiVersion::Fmi3] {
            let path = xtask::fmu::package_crate_version(package, id, &out, version)?;
            let report = xtask::fmu::check_fmu(&path, true)?;
            println!("wrote {} (token {})", path.display(), report.guid);
            paths.push(path);
        }
    }
    paths.push(system_ssp(&out)?);
    Ok(paths)
}

/// `target/fmu/auv_system.ssp` from the FMI 2 archives just written.
fn system_ssp(out: &std::path::Path) -> Result<std::path::PathBuf> {
    use std::io::Read;
    use xtask::ssp;
    let mut components = Vec::new();
    for (name, id) in [("plant", "auv_plant"), ("controller", "auv_controller")] {
        let path = out.join(format!("{id}.fmu"));
        let fmu = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut zip = zip::ZipArchive::new(std::io::Cursor::new(&fmu))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let mut xml = String::new();
        zip.by_name("modelDescription.xml")
            .map_err(|e| format!("{}: {e}", path.display()))?
            .read_to_string(&mut xml)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        components.push(ssp::Component {
            name: name.to_string(),
            source: format!("resources/{id}.fmu"),
            ports: ssp::ports_from_fmi2_xml(&xml)?,
            fmu,
        });
    }
    let connections = ssp::connections_by_name(&components)?;
    let ssd = ssp::system_structure(
        "auv_system",
        "REMUS 100 plant and path-following controller, coupled by name",
        &components,
        &connections,
        0.0,
        400.0,
    );
    let bytes = ssp::ssp_archive(&ssd, &components)?;
    let path = xtask::fmu::write_atomically(&out.join("auv_system.ssp"), &bytes)?;
    println!(
        "wrote {} ({} components, {} connections)",
        path.display(),
        components.len(),
        connections.len()
    );
    Ok(path)
}

fn fmu_check(paths: &[String]) -> Result<()> {
    if paths.is_empty() {
        return Err("usage: cargo xtask fmu-check FILE.fmu...".into());
    }
    for p in paths {
        let r = xtask::fmu::check_fmu(std::path::Path::new(p), true)?;
        println!(
            "{p}: ok ({}, guid {}, {} entries)",
            r.model_identifier,
            r.guid,
            r.entries.len()
        );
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

fn paper() -> Result<()> {
    ensure_fonts()?;
    fmu()?;
    cargo(&[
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
    ])?;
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
    python::venv()?; // before cargo test: the runner's tests build pythonfmu units with it
    cargo(&["test", "--workspace"])?;
    reliability::valgrind_check()?; // the C-ABI driver under valgrind (~30 s)
    python::pytest()
}

/// `docs/VARIABLES.md` from the units' own model descriptions (the tables are the source).
/// With `check`, fail instead of writing when the file is out of date (CI runs that).
fn docs(check: bool) -> Result<()> {
    let mut text = String::from(
        "# Variables of the two units\n\nGenerated by `cargo xtask docs` from the units' variable \
         tables (the same tables produce `modelDescription.xml`); do not edit.\n",
    );
    for (package, id) in UNITS {
        let xml = util::capture(
            &std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()),
            &[
                "run",
                "-q",
                "--release",
                "-p",
                package,
                "--bin",
                &format!("{id}-describe"),
            ],
        )?;
        text.push_str(&format!(
            "\n## `{id}`\n\n{}",
            xtask::fmu::variables_markdown(&xml)?
        ));
    }
    let path = project_root().join("docs/VARIABLES.md");
    if check {
        let current = std::fs::read_to_string(&path).unwrap_or_default();
        if current != text {
            return Err("docs/VARIABLES.md is out of date: run `cargo xtask docs`".into());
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
