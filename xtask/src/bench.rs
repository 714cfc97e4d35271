//! `cargo xtask bench`: the physics benches with the CasADi baseline beside ours, and the
//! tables of BENCHMARKS.md written from criterion's results of that one run.
//! `cargo xtask bench targets`: the speed targets of the controller and the FMU path (the
//! controller per step against a plant step, the 400 s mission through both FMUs against pure
//! Rust, the 1000-mission study on 2 threads), measured in one run into their own table.
//!
//! The baseline is optional: without Python (for CasADi, installed from PyPI into
//! `target/bench-venv`) or a C compiler it is skipped with a message and only our own
//! benches run.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::util::{capture, project_root, run, Result};

const BEGIN: &str = "<!-- cargo xtask bench: begin (generated, do not edit) -->";
const END: &str = "<!-- cargo xtask bench: end -->";
const TARGETS_BEGIN: &str = "<!-- cargo xtask bench targets: begin (generated, do not edit) -->";
const TARGETS_END: &str = "<!-- cargo xtask bench targets: end -->";

/// (criterion group/name, what it measures) of the physics bench, in table order.
const PHYSICS_ROWS: &[(&str, &str)] = &[
    (
        "rhs/generated",
        "rhs, REMUS (symmetric specialisation), run-time parameters, checked",
    ),
    (
        "rhs/generated_general_unchecked",
        "rhs, general code (any vehicle), no checks",
    ),
    (
        "rhs/generated_baked_params",
        "rhs, REMUS folded in as constants, no checks",
    ),
    (
        "rhs/reference_precomputed_minv",
        "rhs, nalgebra reference, `M⁻¹` precomputed",
    ),
    (
        "rhs/reference_lu",
        "rhs, nalgebra reference, LU solve per call",
    ),
    ("rk4_step/generated", "RK4 step (4 rhs), checked"),
    (
        "rk4_step/reference_precomputed_minv",
        "RK4 step, nalgebra reference",
    ),
    (
        "jacobian/generated",
        "rhs + 12×12 `∂f/∂x` + 12×3 `∂f/∂u` (forward AD through hubs), checked",
    ),
    (
        "jacobian/jacobian_vector_product",
        "rhs + one directional derivative `J v` (forward sweep), checked",
    ),
    (
        "jacobian/vector_jacobian_product",
        "rhs + one adjoint product `wᵀ J` (reverse sweep), checked",
    ),
    (
        "jacobian/central_differences_of_generated_rhs",
        "the same by central differences (30 rhs)",
    ),
    ("earth_fixed/generated", "`M_η, C_η, D_η, g_η, B_η`"),
    ("earth_fixed/reference", "the same, nalgebra reference"),
];

/// (CasADi's row, ours, what) of the baseline bench.
const CASADI_ROWS: &[(&str, &str, &str)] = &[
    (
        "casadi_rhs/casadi",
        "casadi_rhs/ours_checked",
        "rhs (ours: public, checked)",
    ),
    (
        "casadi_rhs/casadi",
        "casadi_rhs/ours_general_unchecked",
        "rhs (ours: general, unchecked)",
    ),
    (
        "casadi_rk4_step/casadi",
        "casadi_rk4_step/ours_checked",
        "RK4 step (ours: checked)",
    ),
    (
        "casadi_jacobian/casadi",
        "casadi_jacobian/ours_checked",
        "rhs + ∂f/∂x + ∂f/∂u (ours: checked)",
    ),
    (
        "casadi_jacobian/casadi",
        "casadi_jacobian/ours_unchecked",
        "rhs + ∂f/∂x + ∂f/∂u (ours: unchecked)",
    ),
    (
        "casadi_jacobian/casadi",
        "casadi_jacobian/ours_symmetric_unchecked",
        "rhs + ∂f/∂x + ∂f/∂u (ours: symmetric specialisation, unchecked)",
    ),
    (
        "casadi_jacobian/casadi",
        "casadi_jacobian/ours_checked_before",
        "rhs + ∂f/∂x + ∂f/∂u (ours: general code, per-value `is_finite` scans)",
    ),
    (
        "casadi_rhs/casadi_symmetric",
        "casadi_rhs/ours_checked",
        "rhs (ours: public, checked; CasADi: symmetric specialisation)",
    ),
    (
        "casadi_rk4_step/casadi_symmetric",
        "casadi_rk4_step/ours_checked",
        "RK4 step (ours: checked; CasADi: symmetric specialisation)",
    ),
    (
        SYMMETRIC_TARGET.0,
        SYMMETRIC_TARGET.1,
        "rhs + ∂f/∂x + ∂f/∂u (ours: checked; CasADi: symmetric specialisation)",
    ),
    (
        "casadi_jacobian/casadi_symmetric",
        "casadi_jacobian/ours_symmetric_unchecked",
        "rhs + ∂f/∂x + ∂f/∂u (both symmetric specialisation, ours unchecked)",
    ),
];

/// (CasADi's row, ours) of the like-for-like target: our checked Jacobian (`Vehicle::linearize`,
/// which runs the symmetric specialisation for REMUS) at most CasADi's code with the same
/// specialisation.
const SYMMETRIC_TARGET: (&str, &str) = (
    "casadi_jacobian/casadi_symmetric",
    "casadi_jacobian/ours_checked",
);

/// `cargo xtask bench [targets] [-- CRITERION ARGS]`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: Option<What>,
    /// Passed to criterion (after `--`), e.g. a bench name filter
    #[arg(last = true, value_name = "CRITERION ARGS")]
    criterion: Vec<String>,
    /// No progress output
    #[arg(long)]
    quiet: bool,
}

#[derive(clap::Subcommand)]
enum What {
    /// The speed targets -> BENCHMARKS.md's targets table (minutes)
    ///
    /// The FMUs, then the controller and 400 s mission benches and the 1000-mission study (FMU
    /// and pure-Rust engines, 2 and 1 threads).
    Targets,
}

pub fn run_benches(args: &Args, build_fmus: impl Fn() -> Result<()>) -> Result<()> {
    if let Some(What::Targets) = args.what {
        return run_targets(build_fmus, args.quiet);
    }
    // Three stages: the CasADi baseline, the benches, the tables (criterion reports each bench).
    let progress = cmdline::Progress::new(3, "xtask bench", "stages", args.quiet);
    let args = &args.criterion;
    let root = project_root();
    let load_before = load_average();
    progress.set_message("CasADi baseline");
    let baseline = match build_baseline(&root) {
        Ok(b) => Some(b),
        Err(why) => {
            println!("xtask bench: CasADi baseline skipped: {why}");
            None
        }
    };
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(&cargo);
    cmd.args([
        "bench", "-p", "model", "--bench", "physics", "--bench", "casadi",
    ])
    .current_dir(&root);
    if !args.is_empty() {
        cmd.arg("--").args(args);
    }
    match &baseline {
        Some(b) => cmd.env("CASADI_BASELINE_LIB", &b.lib),
        None => cmd.env_remove("CASADI_BASELINE_LIB"),
    };
    progress.inc(1);
    progress.set_message("cargo bench");
    println!("$ {cargo} bench -p model --bench physics --bench casadi");
    let status = cmd
        .status()
        .map_err(|e| format!("cannot start cargo: {e}"))?;
    if !status.success() {
        return Err(format!("cargo bench failed ({status})"));
    }
    progress.inc(1);
    let load_after = load_average();
    let criterion = root.join("target/criterion");
    let section = tables(&criterion, baseline.as_ref(), &load_before, &load_after)?;
    let path = root.join("BENCHMARKS.md");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("read BENCHMARKS.md: {e}"))?;
    let new = replace_section(&text, BEGIN, END, &section)?;
    std::fs::write(&path, new).map_err(|e| format!("write BENCHMARKS.md: {e}"))?;
    progress.inc(1);
    progress.finish();
    println!("xtask bench: wrote the tables of BENCHMARKS.md");
    Ok(())
}

/// One study of `studies/speed.toml` (1000 missions of 400 s): its wall time in seconds.
fn speed_study(root: &Path, engine: &str, threads: usize) -> Result<f64> {
    let study = root.join("target/release/study");
    let out = root.join(format!("target/bench-study/{engine}-{threads}"));
    let threads = threads.to_string();
    let args = [
        "run",
        "studies/speed.toml",
        "--engine",
        engine,
        "--threads",
        &threads,
        "--no-plots",
        "--quiet",
        "--out",
        &out.to_string_lossy(),
    ];
    let t = std::time::Instant::now();
    run(&study.to_string_lossy(), &args)?;
    Ok(t.elapsed().as_secs_f64())
}

/// The speed targets of the controller and the FMU path, from one run: criterion for the
/// controller and the 400 s mission, wall time for the 1000-mission study.
fn run_targets(build_fmus: impl Fn() -> Result<()>, quiet: bool) -> Result<()> {
    let root = project_root();
    // The FMUs and the binaries, two benches, four studies, the instruction counts.
    let progress = cmdline::Progress::new(8, "xtask bench targets", "stages", quiet);
    let step = |what: &str| {
        progress.inc(1);
        progress.set_message(what);
    };
    progress.set_message("FMUs and the study binary");
    build_fmus()?;
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    run(
        &cargo,
        &["build", "--release", "-q", "-p", "study", "--bin", "study"],
    )?;
    // What callgrind counts: the controller bench's work, the mission in `cosim` and in the
    // pure-Rust example.
    run(
        &cargo,
        &[
            "build",
            "--release",
            "-q",
            "-p",
            "control",
            "--example",
            "step_instructions",
            "--example",
            "closed_loop",
        ],
    )?;
    run(
        &cargo,
        &["build", "--release", "-q", "-p", "runner", "--bin", "cosim"],
    )?;
    let load_before = load_average();
    let criterion_args = ["--warm-up-time", "2", "--measurement-time", "5"];
    let bench = |package: &str, bench: &str, filter: &str| {
        let mut args = vec!["bench", "-p", package, "--bench", bench, "--"];
        args.extend(criterion_args);
        args.push(filter);
        run(&cargo, &args)
    };
    step("controller bench");
    bench("control", "control", "controller_output_and_advance")?;
    step("400 s mission bench");
    bench(
        "integration-tests",
        "fmu",
        "mission_400s/(two_fmus_record_11_outputs|pure_rust_closed_loop)",
    )?;
    let mut studies = Vec::new();
    for (engine, threads) in [("fmu", 2), ("rust", 2), ("fmu", 1), ("rust", 1)] {
        step(&format!(
            "1000 missions, {engine} engine, {threads} threads"
        ));
        studies.push((engine, threads, speed_study(&root, engine, threads)?));
    }
    step("instruction counts (callgrind)");
    let instructions = match target_instructions(&root) {
        Ok(i) => Some(i),
        Err(why) => {
            println!("xtask bench targets: instruction counts skipped: {why}");
            None
        }
    };
    progress.inc(1);
    progress.finish();
    let load_after = load_average();
    let section = targets_table(
        &root.join("target/criterion"),
        &studies,
        instructions.as_ref(),
        &load_before,
        &load_after,
    )?;
    let path = root.join("BENCHMARKS.md");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("read BENCHMARKS.md: {e}"))?;
    let new = replace_section(&text, TARGETS_BEGIN, TARGETS_END, &section)?;
    std::fs::write(&path, new).map_err(|e| format!("write BENCHMARKS.md: {e}"))?;
    println!("xtask bench targets: wrote the targets table of BENCHMARKS.md");
    Ok(())
}

/// The eleven outputs a study's metrics read, which the mission bench
/// (`mission_400s/two_fmus_record_11_outputs`) records.
const STUDY_COLUMNS: &str = "controller.along_track_error,controller.cross_track_error,\
controller.vertical_error,controller.stern_plane,controller.rudder,plant.x,plant.y,plant.z,\
controller.x_ref,controller.y_ref,controller.z_ref";

/// Instructions (callgrind, deterministic where the times are not) of the targets' work.
struct Instructions {
    /// One iteration of the controller bench: law 1, law 3, the plant's RK4 step.
    ac: f64,
    extended: f64,
    plant: f64,
    /// `Master::run` of the 400 s mission through both units recording the study's eleven
    /// outputs (`cosim --record`), and `control::mission::default_trajectory` + `run` of the
    /// pure-Rust mission of law 1 (`closed_loop` example): the same work, trajectory included.
    fmu_mission: f64,
    pure_mission: f64,
}

/// callgrind's total of `program args` (the instructions inside the `toggle` functions only,
/// if any are given).
fn callgrind_total(
    root: &Path,
    name: &str,
    toggle: &[&str],
    program: &str,
    args: &[&str],
) -> Result<f64> {
    let dir = root.join("target/bench-callgrind");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let out = dir.join(format!("{name}.out"));
    let mut vg = vec![
        "--tool=callgrind".to_string(),
        format!("--callgrind-out-file={}", out.display()),
    ];
    for f in toggle {
        vg.push(format!("--toggle-collect={f}"));
    }
    vg.push(root.join(program).to_string_lossy().into_owned());
    vg.extend(args.iter().map(|a| a.to_string()));
    let vg: Vec<&str> = vg.iter().map(String::as_str).collect();
    capture("valgrind", &vg)?;
    let text = std::fs::read_to_string(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let total: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("totals:"))
        .and_then(|t| t.trim().parse().ok())
        .ok_or_else(|| format!("{}: no totals line", out.display()))?;
    if total <= 0.0 {
        return Err(format!("{name}: no instructions inside {toggle:?}"));
    }
    Ok(total)
}

/// The instruction counts of the targets' work under callgrind (about a minute).
fn target_instructions(root: &Path) -> Result<Instructions> {
    // One iteration of the controller bench: runs of 1 and 1,001 iterations, differenced.
    let per_iteration = |what: &str| -> Result<f64> {
        let example = "target/release/examples/step_instructions";
        let one = callgrind_total(root, &format!("step-{what}-1"), &[], example, &[what, "1"])?;
        let many = callgrind_total(
            root,
            &format!("step-{what}-1001"),
            &[],
            example,
            &[what, "1001"],
        )?;
        Ok((many - one) / 1000.0)
    };
    let fmu = |name: &str| format!("target/fmu/{name}.fmu");
    let (plant_fmu, controller_fmu) = (fmu("auv_plant"), fmu("auv_controller"));
    Ok(Instructions {
        ac: per_iteration("ac")?,
        extended: per_iteration("extended")?,
        plant: per_iteration("plant")?,
        fmu_mission: callgrind_total(
            root,
            "cosim-mission",
            &["runner::master::Master::run"],
            "target/release/cosim",
            &[
                "--stop",
                "400",
                "--step",
                "0.02",
                "--record",
                STUDY_COLUMNS,
                &plant_fmu,
                &controller_fmu,
            ],
        )?,
        pure_mission: callgrind_total(
            root,
            "pure-rust-mission",
            // The trajectory too: the FMU mission builds it inside `Master::run` (the
            // controller unit's initialization), the pure-Rust one before `mission::run`.
            &[
                "control::mission::default_trajectory",
                "control::mission::run",
            ],
            "target/release/examples/closed_loop",
            &["1"],
        )?,
    })
}

/// `1234567.0` → `1,234,567`.
fn thousands(x: f64) -> String {
    let digits = format!("{:.0}", x.round());
    let mut out = String::new();
    for (k, c) in digits.chars().enumerate() {
        if k > 0 && (digits.len() - k).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

fn targets_table(
    criterion: &Path,
    studies: &[(&str, usize, f64)],
    instructions: Option<&Instructions>,
    load_before: &str,
    load_after: &str,
) -> Result<String> {
    let median =
        |id: &str| median_ns(criterion, id).ok_or_else(|| format!("no criterion result for {id}"));
    let met = |ok: bool| if ok { "met" } else { "not met" };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Written by `cargo xtask bench targets` from one run: {} cores {}, load average \
         {load_before} before and {load_after} after (1, 5, 15 min). Criterion medians; the \
         studies' wall times are those of the whole `study run` command (sampling, runs, \
         metrics). Instructions: callgrind's counts of the same work (deterministic): one \
         iteration of the controller bench (`step_instructions` example, runs of 1 and 1,001 \
         iterations differenced), `Master::run` of the mission in `cosim --record` with the \
         eleven columns (the controller builds its trajectory in it), `control::mission::default_trajectory` and `control::mission::run` of the `closed_loop` example (law 1: the same work in pure Rust, trajectory included).\n",
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        std::env::consts::ARCH
    );
    s.push_str(
        "| target | measured | goal | | instructions (callgrind) |\n|---|---|---|---|---|\n",
    );
    let counted = |f: &dyn Fn(&Instructions) -> String| instructions.map_or("—".into(), f);
    let plant = median("controller_output_and_advance/plant_rk4_step_0.02s")?;
    for (law, name) in [("ac", "law 1 (AC)"), ("extended", "law 3 (extended)")] {
        let c = median(&format!("controller_output_and_advance/{law}"))?;
        let _ = writeln!(
            s,
            "| controller output + advance, {name}, / plant RK4 step ({}) | {} = {:.2}× | ≤ 1.0× | {} | {} |",
            format_ns(plant),
            format_ns(c),
            c / plant,
            met(c <= plant),
            counted(&|i| {
                let n = if law == "ac" { i.ac } else { i.extended };
                format!("{} / {} = {:.2}×", thousands(n), thousands(i.plant), n / i.plant)
            })
        );
    }
    let two = median("mission_400s/two_fmus_record_11_outputs")?;
    let pure = median("mission_400s/pure_rust_closed_loop")?;
    let _ = writeln!(
        s,
        "| 400 s mission, both FMUs in the Rust master (11 outputs recorded) | {:.1} ms | ≤ 15 ms | {} | {} |",
        two / 1e6,
        met(two <= 15e6),
        counted(&|i| format!("{:.1} M", i.fmu_mission / 1e6))
    );
    let _ = writeln!(
        s,
        "| the same / pure-Rust mission ({:.1} ms) | {:.2} | ≤ 1.2 | {} | {} |",
        pure / 1e6,
        two / pure,
        met(two <= 1.2 * pure),
        counted(&|i| format!(
            "{:.1} M / {:.1} M = {:.2}",
            i.fmu_mission / 1e6,
            i.pure_mission / 1e6,
            i.fmu_mission / i.pure_mission
        ))
    );
    for &(engine, threads, wall) in studies {
        let what = match engine {
            "fmu" => "through the FMUs",
            _ => "pure-Rust loop",
        };
        let goal = if engine == "fmu" && threads == 2 {
            ("≤ 10 s", met(wall <= 10.0))
        } else {
            ("", "")
        };
        let _ = writeln!(
            s,
            "| 1000 × 400 s missions (`studies/speed.toml`), {what}, {threads} thread{} | {wall:.1} s | {} | {} | |",
            if threads == 1 { "" } else { "s" },
            goal.0,
            goal.1
        );
    }
    Ok(s)
}

struct Baseline {
    lib: PathBuf,
    versions: String,
}

/// CasADi's C code for our equations, compiled into a static library.
fn build_baseline(root: &Path) -> Result<Baseline> {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let cc_version = capture(&cc, &["--version"])
        .map_err(|e| format!("no C compiler ({e})"))?
        .lines()
        .next()
        .unwrap_or("")
        .to_string();
    let python = bench_venv(root)?;
    let out = root.join("target/casadi");
    let py = python.to_string_lossy().to_string();
    run(
        &py,
        &[
            "model/benches/casadi/prestero.py",
            "model/src/vehicle/table.rs",
            "model/build.rs",
            &out.to_string_lossy(),
        ],
    )?;
    let casadi = capture(&py, &["-c", "import casadi; print(casadi.__version__)"])?;
    let c_file = out.join("prestero_casadi.c");
    let object = out.join("prestero_casadi.o");
    let lib = out.join("libprestero_casadi.a");
    run(
        &cc,
        &[
            "-O3",
            "-fPIC",
            "-c",
            &c_file.to_string_lossy(),
            "-o",
            &object.to_string_lossy(),
        ],
    )?;
    let _ = std::fs::remove_file(&lib);
    run(
        "ar",
        &["rcs", &lib.to_string_lossy(), &object.to_string_lossy()],
    )?;
    Ok(Baseline {
        lib,
        versions: format!(
            "CasADi {}, C compiled by `{cc} -O3` ({cc_version})",
            casadi.trim()
        ),
    })
}

/// `target/bench-venv` with CasADi, created or updated from `model/benches/casadi/requirements.txt`.
fn bench_venv(root: &Path) -> Result<PathBuf> {
    crate::python::install_into(
        &root.join("target/bench-venv"),
        "model/benches/casadi/requirements.txt",
        "requirements.stamp",
    )
    .map_err(|e| format!("cannot set up CasADi's venv ({e})"))
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

/// Criterion's median estimate of one benchmark, in nanoseconds.
fn median_ns(criterion: &Path, id: &str) -> Option<f64> {
    let text = std::fs::read_to_string(criterion.join(id).join("new/estimates.json")).ok()?;
    let after = &text[text.find("\"median\"")?..];
    let after = &after[after.find("\"point_estimate\":")? + "\"point_estimate\":".len()..];
    let end = after.find([',', '}'])?;
    after[..end].trim().parse().ok()
}

fn format_ns(ns: f64) -> String {
    if ns >= 1000.0 {
        format!("{:.2} µs", ns / 1000.0)
    } else {
        format!("{ns:.0} ns")
    }
}

fn tables(
    criterion: &Path,
    baseline: Option<&Baseline>,
    load_before: &str,
    load_after: &str,
) -> Result<String> {
    let mut s = String::new();
    let machine = format!(
        "{} cores {}",
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        std::env::consts::ARCH
    );
    let _ = writeln!(
        s,
        "Written by `cargo xtask bench` from one run (criterion medians): {machine}, load \
         average {load_before} before and {load_after} after (1, 5, 15 min). Compare ratios \
         within the run; absolute times move with the load.\n"
    );
    match baseline {
        Some(b) => {
            let _ = writeln!(
                s,
                "Ours beside CasADi's C code for the same equations (`model/benches/casadi/prestero.py`, \
                 all parameters run-time inputs, `M⁻¹` computed once per parameter set on both \
                 sides; {}). CasADi's code in two variants: for the general vehicle, and with \
                 the structural specialisation ours runs for REMUS (the parameters of \
                 `SYMMETRIC_ZERO_PARAMETERS` folded in as constant zeros, `M⁻¹` with the block \
                 structure they leave, every other parameter a run-time input). Both variants \
                 give our numbers (checked before timing, relative 1e-10).\n",
                b.versions
            );
            s.push_str("| work | CasADi | ours | ours / CasADi |\n|---|---|---|---|\n");
            for (theirs, ours, what) in CASADI_ROWS {
                let (Some(t), Some(o)) = (median_ns(criterion, theirs), median_ns(criterion, ours))
                else {
                    return Err(format!("no criterion result for {theirs} or {ours}"));
                };
                let _ = writeln!(
                    s,
                    "| {what} | {} | {} | {:.2} |",
                    format_ns(t),
                    format_ns(o),
                    o / t
                );
            }
            let (theirs, ours) = SYMMETRIC_TARGET;
            if let (Some(t), Some(o)) = (median_ns(criterion, theirs), median_ns(criterion, ours)) {
                let _ = writeln!(
                    s,
                    "\nTarget: our checked Jacobian ≤ 1.0× CasADi's with the same specialisation: \
                     **{:.2}×**, {}.",
                    o / t,
                    if o <= t { "met" } else { "not met" }
                );
            }
        }
        None => s.push_str(
            "The CasADi baseline was skipped in this run (no Python or no C compiler).\n",
        ),
    }
    s.push_str("\n| benchmark | what | time |\n|---|---|---|\n");
    for (id, what) in PHYSICS_ROWS {
        let t = median_ns(criterion, id).ok_or_else(|| format!("no criterion result for {id}"))?;
        let _ = writeln!(s, "| `{id}` | {what} | {} |", format_ns(t));
    }
    Ok(s)
}

/// `text` with what lies between the markers `begin` and `end` replaced by `section`.
fn replace_section(text: &str, begin: &str, end: &str, section: &str) -> Result<String> {
    let (Some(b), Some(e)) = (text.find(begin), text.find(end)) else {
        return Err(format!("BENCHMARKS.md lacks the markers {begin} … {end}"));
    };
    Ok(format!("{}{begin}\n{section}{}", &text[..b], &text[e..]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replace_section_keeps_the_text_around_the_markers() {
        let text = format!(
            "before\n{BEGIN}\nold table\n{END}\n{TARGETS_BEGIN}\nold targets\n{TARGETS_END}\n"
        );
        let new = replace_section(&text, BEGIN, END, "new table\n").unwrap();
        let new = replace_section(&new, TARGETS_BEGIN, TARGETS_END, "new targets\n").unwrap();
        assert_eq!(
            new,
            format!(
                "before\n{BEGIN}\nnew table\n{END}\n{TARGETS_BEGIN}\nnew targets\n{TARGETS_END}\n"
            )
        );
        assert!(replace_section("no markers", BEGIN, END, "x").is_err());
    }

    /// Criterion's estimates file with `median` as the median's point estimate.
    fn write_estimate(criterion: &Path, id: &str, median: f64) {
        let est = criterion.join(id).join("new");
        std::fs::create_dir_all(&est).unwrap();
        std::fs::write(
            est.join("estimates.json"),
            format!(r#"{{"median":{{"point_estimate":{median},"standard_error":0.1}}}}"#),
        )
        .unwrap();
    }

    #[test]
    fn the_like_for_like_target_compares_checked_jacobian_with_symmetric_casadi() {
        let dir = std::env::temp_dir().join(format!("xtask-bench-target-{}", std::process::id()));
        let baseline = Baseline {
            lib: dir.join("lib.a"),
            versions: "test".into(),
        };
        for (ours_checked, met) in [(90.0, "met"), (110.0, "not met")] {
            let ids = CASADI_ROWS
                .iter()
                .flat_map(|(theirs, ours, _)| [*theirs, *ours])
                .chain(PHYSICS_ROWS.iter().map(|(id, _)| *id));
            for id in ids {
                write_estimate(&dir, id, 500.0);
            }
            write_estimate(&dir, SYMMETRIC_TARGET.0, 100.0);
            write_estimate(&dir, SYMMETRIC_TARGET.1, ours_checked);
            let table = tables(&dir, Some(&baseline), "0 0 0", "0 0 0").unwrap();
            let ratio = ours_checked / 100.0;
            assert!(
                table.contains(&format!("**{ratio:.2}×**, {met}.")),
                "{table}"
            );
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_targets_table_puts_the_instruction_counts_beside_the_times() {
        let dir = std::env::temp_dir().join(format!("xtask-bench-targets-{}", std::process::id()));
        for (id, ns) in [
            ("controller_output_and_advance/plant_rk4_step_0.02s", 400.0),
            ("controller_output_and_advance/ac", 440.0),
            ("controller_output_and_advance/extended", 380.0),
            ("mission_400s/two_fmus_record_11_outputs", 16e6),
            ("mission_400s/pure_rust_closed_loop", 14e6),
        ] {
            write_estimate(&dir, id, ns);
        }
        let counts = Instructions {
            ac: 3_300.0,
            extended: 3_410.0,
            plant: 3_100.0,
            fmu_mission: 181.6e6,
            pure_mission: 138.3e6,
        };
        let studies = [("fmu", 2, 9.5)];
        let table = targets_table(&dir, &studies, Some(&counts), "0 0 0", "0 0 0").unwrap();
        let row = |start: &str| {
            table
                .lines()
                .find(|l| l.starts_with(start))
                .unwrap_or_else(|| panic!("no row {start}:\n{table}"))
                .to_string()
        };
        assert!(
            row("| controller output + advance, law 1")
                .ends_with("| 440 ns = 1.10× | ≤ 1.0× | not met | 3,300 / 3,100 = 1.06× |"),
            "{table}"
        );
        assert!(
            row("| controller output + advance, law 3")
                .ends_with("| 380 ns = 0.95× | ≤ 1.0× | met | 3,410 / 3,100 = 1.10× |"),
            "{table}"
        );
        assert!(
            row("| 400 s mission").ends_with("| 16.0 ms | ≤ 15 ms | not met | 181.6 M |"),
            "{table}"
        );
        assert!(
            row("| the same / pure-Rust")
                .ends_with("| 1.14 | ≤ 1.2 | met | 181.6 M / 138.3 M = 1.31 |"),
            "{table}"
        );
        // Without callgrind the column says so, the times are still there.
        let table = targets_table(&dir, &studies, None, "0 0 0", "0 0 0").unwrap();
        assert!(
            table.contains("| 16.0 ms | ≤ 15 ms | not met | — |"),
            "{table}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn median_is_read_from_criterion_estimates() {
        let dir = std::env::temp_dir().join(format!("xtask-bench-test-{}", std::process::id()));
        let est = dir.join("group/name/new");
        std::fs::create_dir_all(&est).unwrap();
        std::fs::write(
            est.join("estimates.json"),
            r#"{"mean":{"confidence_interval":{"lower_bound":1.0},"point_estimate":99.0},"median":{"confidence_interval":{"confidence_level":0.95,"lower_bound":40.0,"upper_bound":44.0},"point_estimate":42.5,"standard_error":0.1}}"#,
        )
        .unwrap();
        assert_eq!(median_ns(&dir, "group/name"), Some(42.5));
        assert_eq!(median_ns(&dir, "group/missing"), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
