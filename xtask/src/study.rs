//! `cargo xtask study STUDY.toml [--engine fmu|rust] [--out DIR] [--scheduler ADDR] [...]`:
//! builds the FMUs and the `study` binary, then either flies the study on all cores (rayon,
//! `study run`) or, with `--scheduler`, samples it (`study sample`), runs the table on that Dask
//! scheduler with the venv's `python -m auv_study`, and writes the report (`study report`).

use std::path::{Path, PathBuf};

use crate::python;
use crate::util::{cargo, project_root, run, Result};

/// The venv's python with `python/` (the `auv_study` package) on its path.
fn run_python(python: &Path, args: &[&str]) -> Result<()> {
    println!("$ {} {}", python.display(), args.join(" "));
    let status = std::process::Command::new(python)
        .args(args)
        .env("PYTHONPATH", project_root().join("python"))
        .current_dir(project_root())
        .status()
        .map_err(|e| format!("cannot start {}: {e}", python.display()))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("python -m auv_study failed ({status})"))
    }
}

pub const USAGE: &str = "\
cargo xtask study STUDY.toml [--engine fmu|rust] [--out DIR] [--scheduler ADDR]
                             [--threads N] [--cases N] [--no-plots] [--quiet] [--resume]

  locally (default): every run on all cores (rayon) through the packaged FMUs, progress + ETA
  on stderr; --scheduler tcp://host:8786: the same sample table on that Dask scheduler
  (python -m auv_study in .venv), then the same report. --scheduler local starts a
  LocalCluster on this machine instead. Output: results/study/<name>/ unless --out.
  Every finished run is journaled (DIR/metrics.partial.csv) as it ends; --resume continues an
  interrupted study (killed, Ctrl-C, lost cluster) from it, locally or on Dask, and gives the
  same metrics.csv as an uninterrupted one.";

struct Args {
    study: String,
    out: Option<String>,
    scheduler: Option<String>,
    /// `--engine X`, `--no-plots`, `--quiet`: passed to `study run` and `study report`.
    pass: Vec<String>,
    /// `--threads N`: `study run` only.
    threads: Vec<String>,
    /// Passed through to `study sample` too.
    sample_pass: Vec<String>,
    resume: bool,
}

fn parse(args: &[String]) -> Result<Args> {
    let mut it = args.iter();
    let study = it
        .next()
        .filter(|s| !s.starts_with("--"))
        .ok_or_else(|| format!("no study file\n\n{USAGE}"))?
        .clone();
    let mut a = Args {
        study,
        out: None,
        scheduler: None,
        pass: Vec::new(),
        threads: Vec::new(),
        sample_pass: Vec::new(),
        resume: false,
    };
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{flag} needs a value\n\n{USAGE}"))
        };
        match flag.as_str() {
            "--out" => a.out = Some(value()?),
            "--scheduler" => a.scheduler = Some(value()?),
            "--engine" => {
                let v = value()?;
                a.pass.extend([flag.clone(), v]);
            }
            "--threads" => {
                let v = value()?;
                a.threads.extend([flag.clone(), v]);
            }
            "--cases" => {
                let v = value()?;
                a.sample_pass.extend([flag.clone(), v]);
            }
            "--no-plots" | "--quiet" => a.pass.push(flag.clone()),
            "--resume" => {
                a.resume = true;
                a.sample_pass.push(flag.clone());
            }
            other => return Err(format!("unknown option `{other}`\n\n{USAGE}")),
        }
    }
    Ok(a)
}

/// The study's name (for the default output directory), read the way the binary reads it.
fn default_out(study: &Path) -> Result<PathBuf> {
    let text = std::fs::read_to_string(study).map_err(|e| format!("{}: {e}", study.display()))?;
    let name = text
        .lines()
        .find_map(|l| {
            let l = l.trim();
            let rest = l.strip_prefix("name")?.trim_start().strip_prefix('=')?;
            Some(rest.trim().trim_matches('"').to_owned())
        })
        .ok_or_else(|| format!("{}: no `name = \"...\"`", study.display()))?;
    Ok(Path::new("results/study").join(name))
}

pub fn study(args: &[String], build_fmus: impl Fn() -> Result<()>) -> Result<()> {
    let a = parse(args)?;
    build_fmus()?;
    cargo(&["build", "--release", "-q", "-p", "study", "--bin", "study"])?;
    let bin = xtask::fmu::target_dir().join("release/study");
    let bin = bin.to_string_lossy().to_string();
    let study_path = project_root().join(&a.study);
    let study_arg = if study_path.exists() {
        study_path.to_string_lossy().to_string()
    } else {
        a.study.clone()
    };
    let out = match &a.out {
        Some(o) => PathBuf::from(o),
        None => default_out(Path::new(&study_arg))?,
    };
    let out_s = out.to_string_lossy().to_string();
    let fmu_dir = xtask::fmu::target_dir().join("fmu");
    let fmu_dir = fmu_dir.to_string_lossy().to_string();
    let mut command = format!("cargo xtask study {}", args.join(" "));
    command = command.trim_end().to_owned();
    let base = |cmd: &str| -> Vec<String> {
        vec![
            cmd.to_owned(),
            study_arg.clone(),
            "--out".into(),
            out_s.clone(),
            "--fmu-dir".into(),
            fmu_dir.clone(),
        ]
    };
    let call = |v: Vec<String>| {
        let refs: Vec<&str> = v.iter().map(String::as_str).collect();
        run(&bin, &refs)
    };
    match &a.scheduler {
        None => {
            let mut v = base("run");
            v.extend(a.pass.iter().cloned());
            v.extend(a.threads.iter().cloned());
            v.extend(a.sample_pass.iter().cloned());
            v.extend(["--command".into(), command]);
            call(v)
        }
        Some(addr) => {
            let mut v = base("sample");
            v.extend(a.sample_pass.iter().cloned());
            call(v)?;
            let python = python::venv()?;
            let samples = out.join("samples.csv").to_string_lossy().to_string();
            let mut py = vec![
                "-m".to_string(),
                "auv_study".into(),
                "run".into(),
                "--samples".into(),
                samples,
                "--fmu-dir".into(),
                fmu_dir.clone(),
            ];
            if a.resume {
                py.push("--resume".into());
            }
            if addr == "local" {
                py.push("--local-workers".into());
                py.push(
                    std::thread::available_parallelism()
                        .map(|n| n.get())
                        .unwrap_or(1)
                        .to_string(),
                );
            } else {
                py.extend(["--scheduler".into(), addr.clone()]);
            }
            let refs: Vec<&str> = py.iter().map(String::as_str).collect();
            run_python(&python, &refs)?;
            let mut v = base("report");
            // The engine for the worst-case trajectories and the plot switches.
            v.extend(a.pass.iter().cloned());
            v.extend(a.sample_pass.iter().cloned());
            v.extend(["--command".into(), command]);
            call(v)
        }
    }
}
