//! Project tasks: `cargo xtask <task>`. Run `cargo xtask help` for the list.
//!
//! Every task runs from the workspace root and shells out only to cargo, rustc's tools and the
//! project's Python venv; nothing here needs a shell script.

mod python;
mod util;

use std::process::ExitCode;

use util::{cargo, project_root, Result};

const HELP: &str = "\
cargo xtask <task>

tasks:
  test        everything CI runs: fmt check, clippy -D warnings, all Rust tests,
              then the Python (fmpy) tests in a local venv (.venv, created if missing)
  open-loop   regenerate docs/OPEN-LOOP.md (Prestero's manoeuvres, plane eigenvalues)
  help        this text
";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let task = args.first().map(String::as_str).unwrap_or("help");
    let result = match task {
        "test" => test(),
        "open-loop" => open_loop(),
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

fn test() -> Result<()> {
    cargo(&["fmt", "--all", "--", "--check"])?;
    cargo(&[
        "clippy",
        "--workspace",
        "--all-targets",
        "--",
        "-D",
        "warnings",
    ])?;
    cargo(&["test", "--workspace"])?;
    python::pytest()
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
