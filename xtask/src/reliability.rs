//! `cargo xtask reliability`: the long hardening runs of issue 6 (crate `reliability/`), and the
//! valgrind step of `cargo xtask test`.

use crate::util::{self, cargo, project_root, Result};

const USAGE: &str = "\
cargo xtask reliability [--fuzz-seconds N] [--cycles M] [--no-valgrind]

  builds the FMUs and the `reliability` tool (release), then runs the misuse cases and the
  state matrix, the physical-fault scenarios, N seconds of fuzzing (default 60) in child
  processes, 64 instances on 8 threads, M instantiate/free cycles with RSS (default 100000)
  and valgrind on the C-ABI driver, and writes RELIABILITY.md; fails if any check fails";

/// `cargo xtask reliability ...`.
pub fn run(args: &[String], build_fmus: impl FnOnce() -> Result<()>) -> Result<()> {
    let mut fuzz_seconds = "60".to_string();
    let mut cycles = "100000".to_string();
    let mut valgrind = true;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--fuzz-seconds" => fuzz_seconds = it.next().ok_or(USAGE)?.clone(),
            "--cycles" => cycles = it.next().ok_or(USAGE)?.clone(),
            "--no-valgrind" => valgrind = false,
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(());
            }
            other => return Err(format!("unknown argument `{other}`\n\n{USAGE}")),
        }
    }
    for (name, v) in [("--fuzz-seconds", &fuzz_seconds), ("--cycles", &cycles)] {
        v.parse::<f64>()
            .map_err(|_| format!("{name} needs a number, got `{v}`"))?;
    }
    build_fmus()?;
    if valgrind {
        ensure_valgrind()?;
    }
    cargo(&["build", "--release", "-p", "reliability"])?;
    let tool = tool_path();
    let mut cmd = vec![
        "report",
        "--fuzz-seconds",
        &fuzz_seconds,
        "--cycles",
        &cycles,
        "--out",
        "RELIABILITY.md",
    ];
    if valgrind {
        cmd.push("--valgrind");
    }
    util::run(&tool, &cmd)
}

/// The valgrind step of `cargo xtask test` (the FMUs are built already).
pub fn valgrind_check() -> Result<()> {
    ensure_valgrind()?;
    cargo(&["build", "--release", "-p", "reliability"])?;
    util::run(&tool_path(), &["valgrind"])
}

fn tool_path() -> String {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| project_root().join("target"));
    target
        .join("release/reliability")
        .to_string_lossy()
        .into_owned()
}

/// valgrind, installed from Debian's package when missing and we may (root).
fn ensure_valgrind() -> Result<()> {
    if util::capture("valgrind", &["--version"]).is_ok() {
        return Ok(());
    }
    let root = util::capture("id", &["-u"])
        .map(|s| s.trim() == "0")
        .unwrap_or(false);
    if !root {
        return Err("valgrind is missing: install it (apt-get install valgrind)".into());
    }
    util::run("apt-get", &["update", "-qq"])?;
    util::run("apt-get", &["install", "-y", "-qq", "valgrind"])
}
