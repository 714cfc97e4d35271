//! `reliability`: the long runs and the report behind `cargo xtask reliability`.
//!
//! ```text
//! reliability report [--fuzz-seconds N] [--cycles N] [--valgrind] [--out FILE] [--quiet]
//! reliability fuzz-child SEED SEQUENCES [--fmi3]
//!                                           one fuzz chunk (run by `report` in a child)
//! reliability cycles N                      instantiate/free cycles with RSS (in a child)
//! reliability unload-cycles SUBJECT N       load/unload cycles of one library with RSS (in a
//!                                           child; subjects in `reliability::unload`)
//! reliability driver                        a small C-ABI workout of both units (valgrind)
//! reliability valgrind                      the driver under valgrind; fails on any error or
//!                                           definite leak
//! ```

use std::process::{Command, ExitCode};
use std::time::{Duration, Instant};

use clap::{Parser, Subcommand};
use reliability::{abi, fuzz, fuzz3, misuse, physical, report, resources, unload};

/// The long runs and the report behind `cargo xtask reliability`.
#[derive(Parser)]
#[command(name = "reliability", version)]
struct Cli {
    #[command(subcommand)]
    command: Task,
}

#[derive(Subcommand)]
enum Task {
    /// Every check, then the report (RELIABILITY.md)
    Report(ReportArgs),
    /// One fuzz chunk (run by `report` in a child)
    FuzzChild {
        seed: u64,
        sequences: u64,
        /// The FMI 3 fuzzer
        #[arg(long)]
        fmi3: bool,
    },
    /// Instantiate/free cycles with RSS (in a child)
    Cycles { n: usize },
    /// Load/unload cycles of one library with RSS (in a child; subjects in `reliability::unload`)
    UnloadCycles { subject: String, n: usize },
    /// A small C-ABI workout of both units (valgrind)
    Driver,
    /// The driver under valgrind; fails on any error or definite leak
    Valgrind,
}

#[derive(clap::Args)]
struct ReportArgs {
    /// Seconds of fuzzing per FMI version
    #[arg(long, value_name = "N", default_value_t = 60.0)]
    fuzz_seconds: f64,
    /// Instantiate/free cycles
    #[arg(long, value_name = "N", default_value_t = 100_000)]
    cycles: usize,
    /// Also run the driver under valgrind
    #[arg(long)]
    valgrind: bool,
    /// Where the report goes
    #[arg(long, value_name = "FILE", default_value = "RELIABILITY.md")]
    out: String,
    /// No progress output
    #[arg(long)]
    quiet: bool,
}

fn main() -> ExitCode {
    let cli: Cli = cmdline::parse();
    let result = match cli.command {
        Task::Report(args) => run_report(&args),
        Task::FuzzChild {
            seed,
            sequences,
            fmi3,
        } => fuzz_child(seed, sequences, fmi3),
        Task::Cycles { n } => cycles(n),
        Task::UnloadCycles { subject, n } => unload_cycles(&subject, n),
        Task::Driver => {
            driver();
            Ok(())
        }
        Task::Valgrind => valgrind().and_then(|v| {
            println!("{}", v.summary());
            if v.clean() {
                Ok(())
            } else {
                Err(format!("valgrind found problems:\n{}", v.tail))
            }
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("reliability: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `1234567` → `1,234,567`.
fn thousands(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (k, c) in s.chars().enumerate() {
        if k > 0 && (s.len() - k).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

fn fuzz_child(seed: u64, n: u64, fmi3: bool) -> Result<(), String> {
    let stats = if fmi3 {
        fuzz3::run(seed, n, true)
    } else {
        fuzz::run(seed, n, true)
    };
    for v in &stats.violations {
        println!("FUZZ-VIOLATION {v}");
    }
    println!("{}", stats.result_line());
    Ok(())
}

fn cycles(n: usize) -> Result<(), String> {
    let r = resources::cycles(500, n);
    println!(
        "CYCLES {} {} {} {}",
        r.cycles, r.rss_before_kb, r.rss_after_kb, r.seconds
    );
    Ok(())
}

fn unload_cycles(subject: &str, n: usize) -> Result<(), String> {
    let subject = unload::Subject::from_name(subject)?;
    println!("{}", unload::cycles(subject, unload::WARMUP, n)?.line());
    Ok(())
}

/// Exercise both units through every path once, for valgrind: the misuse suite (which also
/// steps a closed loop), the physical scenarios, a few fuzz sequences, threads, cycles.
fn driver() {
    let m = misuse::run();
    let p = physical::run();
    let f = fuzz::run(7, 40, false);
    let c = resources::concurrency(4, 4, 50);
    let r = resources::cycles(10, 100);
    // Load/unload cycles: whatever a library allocates and leaves behind at dlclose is
    // definitely lost once its mapping is gone.
    let subjects = unload::Subject::all();
    for &subject in &subjects {
        if let Err(e) = unload::cycles(subject, 0, 3) {
            panic!("{e}");
        }
    }
    println!(
        "driver: {} misuse cases ({} failed), {} physical scenarios ({} failed), {} fuzz calls \
         ({} violations), {} threaded instances ({} differ), {} cycles, {} load/unload cycles \
         (3 of each unit through FMI 2 and 3 and of the C test unit)",
        m.cases.len(),
        m.cases.iter().filter(|c| !c.pass).count(),
        p.len(),
        p.iter().filter(|o| !o.pass).count(),
        f.executions,
        f.violations.len(),
        c.instances,
        c.differing_pairs,
        r.cycles,
        3 * subjects.len()
    );
}

/// What valgrind said.
struct Valgrind {
    code: Option<i32>,
    errors: Option<u64>,
    definitely: Option<u64>,
    indirectly: Option<u64>,
    possibly: Option<u64>,
    reachable: Option<u64>,
    seconds: f64,
    driver_line: String,
    tail: String,
}

impl Valgrind {
    fn clean(&self) -> bool {
        self.code == Some(0) && self.errors == Some(0) && self.definitely.unwrap_or(0) == 0
    }

    fn summary(&self) -> String {
        let b = |v: Option<u64>| v.map_or("?".into(), |v| format!("{v} bytes"));
        format!(
            "valgrind --leak-check=full --error-exitcode=1: exit {}, {} errors; definitely \
             lost {}, indirectly lost {}, possibly lost {}, still reachable {} ({:.0} s). {}",
            self.code.map_or("by signal".into(), |c| c.to_string()),
            self.errors.map_or("?".into(), |e| e.to_string()),
            b(self.definitely),
            b(self.indirectly),
            b(self.possibly),
            b(self.reachable),
            self.seconds,
            self.driver_line
        )
    }
}

fn number_after(text: &str, key: &str) -> Option<u64> {
    let line = text.lines().rev().find(|l| l.contains(key))?;
    let rest = &line[line.find(key)? + key.len()..];
    rest.split_whitespace()
        .next()
        .map(|n| n.replace(',', ""))
        .and_then(|n| n.parse().ok())
}

fn valgrind() -> Result<Valgrind, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let t = Instant::now();
    let out = Command::new("valgrind")
        .args([
            "--leak-check=full",
            "--error-exitcode=1",
            "--num-callers=30",
        ])
        .arg(&exe)
        .arg("driver")
        .env("RELIABILITY_FMU_DIR", abi::fmu_dir())
        .output()
        .map_err(|e| format!("cannot run valgrind (apt-get install valgrind): {e}"))?;
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let lost = |what: &str| {
        // "definitely lost: 0 bytes in 0 blocks"; absent when there are no leaks at all.
        number_after(&err, &format!("{what}:")).or(Some(0))
    };
    let no_leaks = err.contains("All heap blocks were freed");
    Ok(Valgrind {
        code: out.status.code(),
        errors: number_after(&err, "ERROR SUMMARY:"),
        definitely: lost("definitely lost"),
        indirectly: lost("indirectly lost"),
        possibly: lost("possibly lost"),
        reachable: if no_leaks {
            Some(0)
        } else {
            lost("still reachable")
        },
        seconds: t.elapsed().as_secs_f64(),
        driver_line: stdout.lines().last().unwrap_or_default().to_string(),
        tail: err
            .lines()
            .rev()
            .take(40)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect::<Vec<_>>()
            .join("\n"),
    })
}

struct FuzzRun {
    stats: fuzz::Stats,
    chunks: u64,
    crashes: Vec<String>,
    seconds: f64,
    first_seed: u64,
}

fn fuzz_for(seconds: f64, first_seed: u64, fmi3: bool) -> Result<FuzzRun, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let t = Instant::now();
    let mut run = FuzzRun {
        stats: fuzz::Stats::default(),
        chunks: 0,
        crashes: Vec::new(),
        seconds: 0.0,
        first_seed,
    };
    let chunk = 1_000u64;
    // The archives inflated once here (inside the timed window), not in every child.
    let unpacked = abi::Unpacked::units(fmi3)?;
    loop {
        let seed = first_seed + run.chunks;
        let mut cmd = Command::new(&exe);
        cmd.args(["fuzz-child", &seed.to_string(), &chunk.to_string()])
            .env(abi::UNPACKED_DIR_ENV, unpacked.dir());
        if fmi3 {
            cmd.arg("--fmi3");
        }
        let out = fuzz::spawn_child(cmd, Duration::from_secs(300)).map_err(|e| e.to_string())?;
        run.chunks += 1;
        match fuzz::Stats::parse(&out.stdout) {
            Some(s) if out.code == Some(0) => run.stats.merge(&s),
            _ => run.crashes.push(format!(
                "seed {seed}: exit {:?}, signal {:?}, timed out {}, at {:?}",
                out.code,
                out.signal,
                out.timed_out,
                out.last_sequence()
            )),
        }
        if t.elapsed().as_secs_f64() >= seconds {
            break;
        }
    }
    run.seconds = t.elapsed().as_secs_f64();
    Ok(run)
}

fn run_report(args: &ReportArgs) -> Result<(), String> {
    let fuzz_seconds = args.fuzz_seconds;
    let n_cycles = args.cycles;
    let out_path = args.out.clone();
    let with_valgrind = args.valgrind;
    let n_unload = unload::FULL_CYCLES;
    let started = Instant::now();
    // The stages below, each a step of the progress (the fuzzing ones take the most).
    let stages = 8 + u64::from(with_valgrind);
    let progress = cmdline::Progress::new(stages, "reliability", "stages", args.quiet);
    let stage = |what: &str| {
        progress.set_message(what);
        progress.println(&format!("{what} ..."));
    };

    stage("misuse cases and state matrix");
    let m = misuse::run();
    let (cells, cells_ok) = report::matrix_counts(&m.matrix);
    let cases_ok = m.cases.iter().filter(|c| c.pass).count();
    progress.inc(1);
    stage("FMI 3 misuse cases and state matrix");
    let mc3 = reliability::misuse3::run();
    let cases3_ok = mc3.cases.iter().filter(|c| c.pass).count();
    let m3 = reliability::matrix3::run();
    let (cells3, cells3_ok) = report::matrix3_counts(&m3.rows);

    progress.inc(1);
    stage("physical faults");
    let phys = physical::run();
    let phys_ok = phys.iter().filter(|o| o.pass).count();
    // The same scenarios through the FMI 3 archives: passing, and ending as through FMI 2.
    let phys3 = physical::run_version(reliability::master::Version::Fmi3);
    let phys3_ok = phys3.iter().filter(|o| o.pass).count();
    let phys3_same = phys
        .iter()
        .zip(&phys3)
        .filter(|(a, b)| (a.ok_steps, a.last, &a.at) == (b.ok_steps, b.last, &b.at))
        .count();

    progress.inc(1);
    stage(&format!("fuzzing for {fuzz_seconds} s"));
    let fz = fuzz_for(fuzz_seconds, 1_000, false)?;
    progress.inc(1);
    stage(&format!("fuzzing FMI 3 for {fuzz_seconds} s"));
    let fz3 = fuzz_for(fuzz_seconds, 1_000, true)?;

    progress.inc(1);
    stage("64 instances on 8 threads");
    let conc = resources::concurrency(32, 8, 500);
    let conc3 = resources::concurrency_of(reliability::master::Version::Fmi3, 32, 8, 500);

    progress.inc(1);
    stage(&format!("{n_cycles} instantiate/free cycles"));
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let cyc_out = Command::new(&exe)
        .args(["cycles", &n_cycles.to_string()])
        .output()
        .map_err(|e| e.to_string())?;
    let cyc_text = String::from_utf8_lossy(&cyc_out.stdout).into_owned();
    let cyc: Vec<f64> = cyc_text
        .lines()
        .find_map(|l| l.strip_prefix("CYCLES "))
        .ok_or_else(|| format!("cycles child failed: {cyc_text}"))?
        .split_whitespace()
        .filter_map(|x| x.parse().ok())
        .collect();

    progress.inc(1);
    stage(&format!("{n_unload} load/unload cycles per library"));
    let unloads = unload::measure_in_children(|s| {
        let mut cmd = Command::new(&exe);
        cmd.args(["unload-cycles", &s.name(), &n_unload.to_string()]);
        cmd
    })?;
    let unloads_over = unload::over_baseline(&unloads)?;
    progress.inc(1);

    let vg = if with_valgrind {
        stage("valgrind");
        let v = valgrind()?;
        progress.inc(1);
        Some(v)
    } else {
        None
    };
    progress.finish();

    let date = Command::new("date")
        .args(["-u", "+%Y-%m-%d"])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    let mut md = String::new();
    md.push_str(&format!(
        "# Reliability of the FMI boundary\n\n\
         Generated by `cargo xtask reliability --fuzz-seconds {fuzz_seconds} --cycles {n_cycles}{}` \
         on {date} (do not edit; rerun it). Everything below goes through the real C ABI of the \
         packaged units: `target/fmu/auv_plant.fmu`, `auv_controller.fmu` and `auv_sensors.fmu` \
         (the sensor unit: state matrix, fuzzer, cycles and its own misuse cases) are unzipped, their \
         libraries loaded with `dlopen`, every `fmi2*` function resolved with `dlsym` and called \
         as a C master calls it (crate `reliability/`, harness in `reliability/src/abi.rs`). \
         The physical faults and the concurrency run also through the FMI 3 archives \
         (`<id>-fmi3.fmu`, `fmi3*` functions, harness in `reliability/src/abi3.rs`); so does a state \
         matrix of every `fmi3*` function (`reliability/src/matrix3.rs`); and the fuzzer \
         (`reliability/src/fuzz3.rs`) and targeted misuse cases (`reliability/src/misuse3.rs`).\n\n",
        if with_valgrind { "" } else { " --no-valgrind" }
    ));
    md.push_str("## Summary\n\n| what | result |\n|---|---|\n");
    md.push_str(&format!(
        "| misuse cases (plant, controller, sensors) | {cases_ok} of {} as the standard requires, each with the problem named in the log |\n",
        m.cases.len()
    ));
    md.push_str(&format!(
        "| state matrix: functions in states where FMI 2.0 forbids them, NULL and freed handles | {cells_ok} of {cells} cells fmi2Error with the reason logged (nothing logged for NULL/freed handles) |\n"
    ));
    md.push_str(&format!(
        "| FMI 3 misuse cases (plant and controller) | {cases3_ok} of {} as the standard requires, each with the problem named in the log; FMI 3 bystander {} steps, {} error messages, {} an undisturbed run bit for bit |\n",
        mc3.cases.len(),
        mc3.bystander_steps,
        mc3.bystander_errors.len(),
        if mc3.bystander_equal { "equal to" } else { "**differs from**" }
    ));
    md.push_str(&format!(
        "| FMI 3 state matrix: every `fmi3*` function with an instance, NULL and freed handles, and the states where the Co-Simulation state machine forbids it | {cells3_ok} of {cells3} cells fmi3Error with the reason logged (nothing logged for NULL/freed handles); FMI 3 bystander {} steps, {} error messages, {} an undisturbed run bit for bit |\n",
        m3.bystander_steps,
        m3.bystander_errors.len(),
        if m3.bystander_equal { "equal to" } else { "**differs from**" }
    ));
    md.push_str(&format!(
        "| healthy closed loop stepped beside the misuse | {} steps, {} error messages received, {} an undisturbed run bit for bit |\n",
        m.bystander_steps,
        m.bystander_errors.len(),
        if m.bystander_equal { "equal to" } else { "**differs from**" }
    ));
    md.push_str(&format!(
        "| physical-fault scenarios | {phys_ok} of {} as required (finite outputs after every fmi2OK; fmi2Discard/fmi2Error with a reason otherwise); through FMI 3: {phys3_ok} of {} as required, {phys3_same} ending with the same steps and status as through FMI 2 |\n",
        phys.len(),
        phys3.len()
    ));
    for (version, fz) in [("FMI 2", &fz), ("FMI 3", &fz3)] {
        let st = &fz.stats.statuses;
        md.push_str(&format!(
            "| fuzzing through {version} (seeds {}..{}, {:.0} s in {} child processes) | {} calls in {} sequences; statuses OK {} / Warning {} / Discard {} / Error {} / Fatal {} / Pending {}; {} invariant violations, {} crashes or hangs |\n",
            fz.first_seed,
            fz.first_seed + fz.chunks - 1,
            fz.seconds,
            fz.chunks,
            thousands(fz.stats.executions),
            thousands(fz.stats.sequences),
            thousands(st[0]),
            thousands(st[1]),
            thousands(st[2]),
            thousands(st[3]),
            st[4],
            st[5],
            fz.stats.violations.len(),
            fz.crashes.len()
        ));
    }
    md.push_str(&format!(
        "| concurrency | {} instances ({} closed loops) stepped {} times from {} threads, beside a thread that made {} instantiate/error/free cycles: {} of {} loops differ from one-at-a-time (bitwise) |\n",
        conc.instances,
        conc.instances / 2,
        conc.steps,
        conc.threads,
        conc.churn_cycles,
        conc.differing_pairs,
        conc.instances / 2
    ));
    md.push_str(&format!(
        "| concurrency, FMI 3 archives | the same: {} of {} loops differ from one-at-a-time (bitwise), {} churn cycles |\n",
        conc3.differing_pairs,
        conc3.instances / 2,
        conc3.churn_cycles
    ));
    if cyc.len() == 4 {
        md.push_str(&format!(
            "| instantiate/free cycles (both units: instantiate, initialize, step, FMU state get/set/serialize/free, an error, reset, terminate, free) | {} cycles after 500 warm-up: RSS {} kB → {} kB ({:+} kB), {:.1} s |\n",
            thousands(cyc[0] as u64), cyc[1], cyc[2], cyc[2] - cyc[1], cyc[3]
        ));
    }
    md.push_str(&format!(
        "| load/unload cycles (dlopen, instantiate, initialise, step, terminate, free, dlclose; every unit, FMI 2 and 3) | {} cycles per library: {} above the C test unit's growth per cycle + {} kB (section \"Load/unload cycles\") |\n",
        thousands(n_unload as u64),
        if unloads_over.is_empty() { "none".to_string() } else { format!("**{unloads_over:?}**") },
        unload::ALLOWANCE_KB
    ));
    if let Some(v) = &vg {
        md.push_str(&format!(
            "| valgrind on the C-ABI driver (`reliability driver`) | {} |\n",
            v.summary()
        ));
    } else {
        md.push_str("| valgrind | not run (`--no-valgrind`) |\n");
    }
    md.push_str(&format!(
        "\nTotal time {:.0} s.\n\n",
        started.elapsed().as_secs_f64()
    ));
    for c in fz.crashes.iter().chain(&fz3.crashes) {
        md.push_str(&format!("- fuzz crash/hang: {c}\n"));
    }
    for v in fz
        .stats
        .violations
        .iter()
        .chain(&fz3.stats.violations)
        .take(50)
    {
        md.push_str(&format!("- fuzz violation: {v}\n"));
    }
    md.push_str(&unload::section(&unloads));
    md.push_str(FINDINGS);
    md.push_str(POINTERS);
    md.push_str(COMMANDS);
    md.push_str("\n## Misuse cases\n\nExpected statuses follow FMI 2.0: a call with a handle that is not a live instance of this unit returns fmi2Error and cannot log (the logger belongs to the instance; nothing may reach any other instance's logger); an illegal call sequence, a bad argument or a refused value returns fmi2Error and moves the instance to the Error state; a step that cannot be computed returns fmi2Discard; fmi2Instantiate returns NULL and logs the reason when it has a logger.\n\n");
    md.push_str(&report::cases_table(&m.cases));
    md.push_str("\n## State matrix\n\n`E`: fmi2Error with \"Illegal call sequence: fmi2X is not allowed in state Y\" (Model Exchange functions: \"Model Exchange is not supported\") logged; for NULL and freed handles fmi2Error with nothing logged anywhere. `·`: allowed by the standard in that state (exercised by the cases, the fuzzer and the closed loops). `✗`: wrong. States are reached through the API: StepFailed by a step into the pitch singularity (plant) or a singular measured state (controller), Error by an illegal call.\n\n");
    md.push_str(&report::matrix_table(&m.matrix));
    md.push_str("\n## FMI 3 misuse cases\n\nWhat FMI 3 adds or words differently (instantiation arguments, `nValues`, the arguments of fmi3EnterInitializationMode and fmi3DoStep, Model Exchange instantiation of a Co-Simulation-only unit) and the value, string and FMU-state cases of the FMI 2 suite asked again through FMI 3 (`reliability/src/misuse3.rs`).\n\n");
    md.push_str(&report::cases_table(&mc3.cases));
    md.push_str("\n## FMI 3 state matrix\n\n`E`: fmi3Error with \"Illegal call sequence: fmi3X is not allowed in state Y\" logged, or, for a Model Exchange function on a Co-Simulation instance, the mismatch named; NULL and freed handles: fmi3Error with nothing logged anywhere. `·`: allowed, or not unambiguous for a unit without event mode, clocks or structural parameters (not called here; the allowed calls are exercised by the closed loops and `fmi-glue`'s FMI 3 tests). `✗`: wrong. Error is reached by an illegal call (fmi3DoStep before initialization); after a discarded step an FMI 3 instance stays in Step Mode.\n\n");
    md.push_str(&report::matrix3_table(&m3.rows));
    md.push_str("\n## Physical faults\n\n");
    md.push_str(&report::physical_table(&phys));
    std::fs::write(&out_path, md).map_err(|e| format!("write {out_path}: {e}"))?;
    println!("wrote {out_path}");
    let all_ok = cases3_ok == mc3.cases.len()
        && mc3.bystander_equal
        && mc3.bystander_errors.is_empty()
        && cells3_ok == cells3
        && m3.bystander_equal
        && m3.bystander_errors.is_empty()
        && cases_ok == m.cases.len()
        && cells_ok == cells
        && m.bystander_equal
        && phys_ok == phys.len()
        && phys3_ok == phys3.len()
        && phys3_same == phys.len()
        && conc3.differing_pairs == 0
        && fz.stats.violations.is_empty()
        && fz.crashes.is_empty()
        && fz3.stats.violations.is_empty()
        && fz3.crashes.is_empty()
        && conc.differing_pairs == 0
        && unloads_over.is_empty()
        && vg.as_ref().is_none_or(Valgrind::clean);
    if all_ok {
        Ok(())
    } else {
        Err(format!("some checks failed: see {out_path}"))
    }
}

const FINDINGS: &str = "
## Findings fixed

Each fix is its own minimal commit.

1. **Handles of two units collided** (`fmi-glue`, commit `f0115f7`). Every FMU binary has its own
   copy of the glue and so its own handle counter, and both started at the same base: the
   plant's first instance and the controller's first instance had the same `fmi2Component`
   value. A master that mixed up its units (`fmi2DoStep(plant_component)` called through the
   controller's library) operated on the controller's instance, which logged the error and went
   to the Error state. Handles now carry the library's own page number in their upper half;
   the case \"handle of a live auv_controller instance\" checks it, and the fuzzer calls every
   function with the other unit's live handle.
2. **A fast pitch-over across ±90° was reported fmi2OK** (`model`, commit `c060b20`). The
   singularity check caught only a step that *landed* within |cos θ| < 1e-3; θ0 = 1.4 rad with
   q0 = 10 rad/s gave θ = −97° after one 0.02 s step and θ = −2.5e32 rad after the next, both
   fmi2OK. An RK4 step during which cos θ changes sign is now a pitch-singularity error, so the
   plant discards it with that reason (scenarios \"fast pitch-over across ±90 deg\").
3. **fmi2DoStep could run for hours** (`fmu-plant`, commit `7404285`). `step` = 1e-300 was
   accepted although the XML declares min 1e-6 (only ≤ 0 was refused): the next fmi2DoStep
   needed 2e298 RK4 steps. fmi2DoStep(h = 1e9) with the default step needed 5e10. `step` below
   1e-6 is now fmi2Error, and a communication step that needs more than 1e6 RK4 steps (about a
   second of work) is fmi2Discard with the reason, so the master can retry shorter steps.
4. **NaN derivatives after an OK fmi2GetReal** (`model`, after the FMI 3 / Model Exchange
   merge added `der(·)` outputs; found by the fuzzer, seed 1197). A finite but absurd state
   (velocities ~1e200 m/s) made the quadratic terms overflow, and `der(w)`, `der(q)` came back
   NaN with fmi2OK. `Vehicle::rhs`, `linearize` and `earth_fixed` now return
   `PhysicsError::Overflow` for a non-finite result, so the call is fmi2Error with the reason
   (and an initial state that overflows is refused at initialization).
5. **The controller lost 83 kB at every unload** (`model`, `control`, `fmi-glue`, the units,
   commit `49bef0f`; issue 28). The default mission's trajectory was cached for the process and
   never freed, so a host that loads and unloads the unit once per run (fmpy's sweeps) lost it
   with the library each time: +82.8 kB per load/unload cycle through FMI 2 and FMI 3 (the other
   units +0.2 kB: the handle registry's emptied node), 84 kB definitely lost per load under
   valgrind. The caches are now released by each unit's unload hook (section \"Load/unload
   cycles\").

No crash, panic (fmi2Fatal), non-finite output after fmi2OK, or leak was found by the fuzzer,
the threads, the cycles or valgrind after these fixes.

## Known limits (not bugs; left as they are)

- The plant integrates Fossen's equations wherever they are finite: it has no free surface, so a
  vehicle driven with reversed thrust or saturated fins ends kilometres above the sea (depth
  −2 km) or tumbling, with finite states and fmi2OK. Near (not across) θ = ±90° the Euler-angle
  rates are large (|cos θ| down to 0.01 in the reversed-thrust run: φ changes by 1.25 rad in one
  0.02 s step); the results there are as accurate as RK4 at that step size allows.
- Unstable parameter sets (negative damping) are not refused at initialization (only
  non-finite values, non-positive mass/inertia, asymmetric or indefinite mass matrices are):
  the vehicle accelerates or tumbles until a step is discarded (here: into the pitch
  singularity after 1.7 s and 16.5 s), never with non-finite outputs.
- A master that passes an array shorter than the count it states (e.g. `nvr` larger than its
  buffers) is undefined behaviour in C and cannot be detected; only NULL, misaligned and
  absurd (`SIZE_MAX`) arguments are.
- Reaching the Fatal state needs a panic inside a unit; none was found, so the Fatal state is
  not in the state matrix here: `fmi-glue`'s own tests cover it (a test model that panics).
";

/// The audit of pointer lifetimes across the C boundary (hand-written, kept beside the code).
const POINTERS: &str = include_str!("../pointer-lifetimes.md");

const COMMANDS: &str = "
## Commands

| command | what | time |
|---|---|---|
| `cargo test -p reliability` (part of `cargo test --workspace`, after `cargo xtask fmu`) | misuse cases and state matrix, physical faults, 2,000-sequence (FMI 2) and 1,000-sequence (FMI 3) fuzz passes in child processes, the FMI 3 state matrix, 64 instances on 8 threads, 5,000 instantiate/free cycles with an RSS bound of 1 MB, 1,000 load/unload cycles per library (every unit, FMI 2 and 3) within the C test unit's growth + 0.5 kB per cycle | ~30 s |
| `cargo xtask test` | the above in debug and release builds, the valgrind run of the driver, and `cosim` (release) under valgrind with pythonfmu units swapped in both ways | + ~2 min |
| `cargo xtask reliability --fuzz-seconds N --cycles M` | this file: everything above, N seconds of fuzzing in 1,000-sequence child processes, M cycles (100,000 by default), 10,000 load/unload cycles per library, valgrind (`--no-valgrind` to skip) | N + ~5 min |
| `target/release/reliability fuzz-child SEED N` | replay one fuzz chunk (deterministic per seed) | |
| `target/release/reliability valgrind` | valgrind --leak-check=full --error-exitcode=1 on `reliability driver` | ~1 min |
";
