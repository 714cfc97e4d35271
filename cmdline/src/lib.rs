//! What every binary of the workspace shares on its command line.
//!
//! - [`parse`]: the arguments by clap (derive). `-h/--help` and `--version` print and exit 0
//!   before the binary does anything else; a usage error (an unknown flag, a missing value, a
//!   value that does not parse) prints the error naming it and the usage, and exits 2.
//! - [`Progress`]: a job's progress on stderr, an indicatif bar with count and ETA on a
//!   terminal, a plain line every few seconds otherwise (logs, CI), nothing when quiet.

use std::io::{IsTerminal, Write as _};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use clap::Parser;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// The exit status of a usage error (the convention of clap, getopt and the BSD tools).
pub const USAGE_ERROR: i32 = 2;

/// The process's arguments parsed as `T`; exits on help, version and usage errors.
pub fn parse<T: Parser>() -> T {
    let args: Vec<String> = std::env::args_os()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    T::try_parse_from(&args).unwrap_or_else(|e| exit_on(e, T::command(), &args))
}

/// [`parse`] of given arguments (the first one is the program name), for tests.
pub fn parse_from<T: Parser>(args: impl IntoIterator<Item = String>) -> Result<T, String> {
    let args: Vec<String> = args.into_iter().collect();
    T::try_parse_from(&args).map_err(|e| render(&e, T::command(), &args))
}

/// The (sub)command the arguments name: `study run --x` is `study run`'s usage error.
fn named_command(mut command: clap::Command, args: &[String]) -> clap::Command {
    command.build();
    for a in args.iter().skip(1) {
        match command.find_subcommand(a) {
            Some(sub) => command = sub.clone(),
            None if a.starts_with('-') => continue,
            None => break,
        }
    }
    command
}

fn render(e: &clap::Error, command: clap::Command, args: &[String]) -> String {
    let mut command = named_command(command, args);
    let text = e.render().to_string();
    if text.contains("Usage:") {
        text
    } else {
        // clap names the flag but leaves the usage out of some errors (a missing value).
        let usage = command.render_usage();
        match text.split_once("\n\nFor more information") {
            Some((error, more)) => format!("{error}\n\n{usage}\n\nFor more information{more}"),
            None => format!("{}\n\n{usage}\n", text.trim_end()),
        }
    }
}

fn exit_on(e: clap::Error, command: clap::Command, args: &[String]) -> ! {
    if !e.use_stderr() {
        // --help, --version: to stdout, exit 0.
        e.exit()
    }
    eprint!("{}", render(&e, command, args));
    std::process::exit(USAGE_ERROR)
}

/// How often the plain progress line is printed.
const PLAIN_EVERY: Duration = Duration::from_secs(10);

/// Progress of a job of `total` steps on stderr: a bar with count, rate and ETA on a terminal,
/// else a plain line every 10 s and at the end, nothing when quiet. Shared by threads.
pub struct Progress {
    bar: ProgressBar,
    plain: Option<Mutex<(Instant, u64)>>,
    total: u64,
    start: Instant,
    label: String,
    unit: String,
}

impl Progress {
    /// `label`: what the job is (`study robustness`); `unit`: what a step is (`runs`).
    pub fn new(total: u64, label: &str, unit: &str, quiet: bool) -> Self {
        let tty = std::io::stderr().is_terminal();
        let bar = if quiet || !tty {
            ProgressBar::hidden()
        } else {
            let b = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template(&format!(
                    "{{prefix}} [{{elapsed_precise}}] {{wide_bar}} {{pos}}/{{len}} {unit}, \
                     {{per_sec}}, ETA {{eta}} {{msg}}"
                ))
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b.set_prefix(label.to_owned());
            b
        };
        Self {
            bar,
            plain: (!quiet && !tty).then(|| Mutex::new((Instant::now(), 0))),
            total,
            start: Instant::now(),
            label: label.to_owned(),
            unit: unit.to_owned(),
        }
    }

    /// What the job is doing now (the bar's message; named on the next plain line).
    pub fn set_message(&self, message: &str) {
        self.bar.set_message(message.to_owned());
    }

    /// A line above the bar (or a plain line), unless quiet.
    pub fn println(&self, line: &str) {
        if self.plain.is_some() {
            let _ = writeln!(std::io::stderr().lock(), "{line}");
        } else {
            self.bar.println(line);
        }
    }

    /// `n` more steps done.
    pub fn inc(&self, n: u64) {
        self.bar.inc(n);
        if let Some(m) = &self.plain {
            let mut g = m.lock().unwrap_or_else(|e| e.into_inner());
            g.1 += n;
            let done = g.1;
            if g.0.elapsed() >= PLAIN_EVERY || done == self.total {
                g.0 = Instant::now();
                let _ = writeln!(std::io::stderr().lock(), "{}", self.plain_line(done));
            }
        }
    }

    fn plain_line(&self, done: u64) -> String {
        let elapsed = self.start.elapsed().as_secs_f64();
        let rate = done as f64 / elapsed.max(1e-9);
        let eta = self.total.saturating_sub(done) as f64 / rate.max(1e-9);
        format!(
            "{} {done}/{} {}, {rate:.1} {}/s, elapsed {}, ETA {}",
            self.label,
            self.total,
            self.unit,
            self.unit,
            hms(elapsed),
            if done == 0 { "?".into() } else { hms(eta) }
        )
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// `1h02m03s` / `2m03s` / `3.2s`.
pub fn hms(secs: f64) -> String {
    if !secs.is_finite() {
        return "?".into();
    }
    let s = secs.round() as u64;
    match s {
        0..=59 => format!("{secs:.1}s"),
        60..=3599 => format!("{}m{:02}s", s / 60, s % 60),
        _ => format!("{}h{:02}m{:02}s", s / 3600, (s % 3600) / 60, s % 60),
    }
}

/// What the binaries' command-line tests check: `--help` does nothing else, a bad flag is a
/// usage error.
pub mod testing {
    use std::collections::BTreeMap;
    use std::path::{Path, PathBuf};
    use std::process::{Command, Output};
    use std::time::SystemTime;

    /// Length and modification time of every file under `dir`, skipping the build output,
    /// git's and the venv's directories.
    pub fn snapshot(dir: &Path) -> BTreeMap<PathBuf, (u64, Option<SystemTime>)> {
        let mut files = BTreeMap::new();
        let mut stack = vec![dir.to_path_buf()];
        while let Some(d) = stack.pop() {
            let Ok(entries) = std::fs::read_dir(&d) else {
                continue;
            };
            for e in entries.flatten() {
                let path = e.path();
                let name = e.file_name();
                let Ok(meta) = e.metadata() else { continue };
                if meta.is_dir() {
                    if !matches!(name.to_str(), Some("target" | ".git" | ".venv")) {
                        stack.push(path);
                    }
                } else {
                    files.insert(path, (meta.len(), meta.modified().ok()));
                }
            }
        }
        files
    }

    /// A fresh empty directory under the system's temporary directory.
    pub fn empty_dir(tag: &str) -> PathBuf {
        let nanos = SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let dir = std::env::temp_dir().join(format!("cli-{tag}-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("create a temporary directory");
        dir
    }

    /// Runs `exe args` from an empty directory, with `CARGO_TARGET_DIR` at a path that does not
    /// exist yet; returns the output, the directory and that target path.
    pub fn run_isolated(exe: &str, args: &[&str], tag: &str) -> (Output, PathBuf, PathBuf) {
        let dir = empty_dir(tag);
        let target = dir.join("target-must-not-appear");
        let work = dir.join("work");
        std::fs::create_dir_all(&work).expect("create the working directory");
        let out = Command::new(exe)
            .args(args)
            .current_dir(&work)
            .env("CARGO_TARGET_DIR", &target)
            .output()
            .expect("the binary runs");
        (out, work, target)
    }

    /// `exe args` (ending in `--help` or `-h`) prints a usage on stdout, exits 0, and leaves
    /// every file under `project` (build output aside), its working directory and the target
    /// directory it is given untouched.
    pub fn assert_help_has_no_side_effects(exe: &str, args: &[&str], project: &Path) {
        let before = snapshot(project);
        let (out, work, target) = run_isolated(exe, args, "help");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{exe} {args:?}: {stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            stdout.contains("Usage:"),
            "{exe} {args:?}: no usage in {stdout}"
        );
        let written: Vec<_> = std::fs::read_dir(&work)
            .expect("the working directory")
            .flatten()
            .map(|e| e.path())
            .collect();
        assert!(written.is_empty(), "{exe} {args:?} wrote {written:?}");
        assert!(
            !target.exists(),
            "{exe} {args:?} created {}",
            target.display()
        );
        let after = snapshot(project);
        let changed: Vec<_> = after
            .iter()
            .filter(|(p, m)| before.get(*p) != Some(m))
            .map(|(p, _)| p)
            .chain(before.keys().filter(|p| !after.contains_key(*p)))
            .collect();
        assert!(changed.is_empty(), "{exe} {args:?} changed {changed:?}");
        let _ = std::fs::remove_dir_all(work.parent().unwrap_or(&work));
    }

    /// `exe args` is a usage error: exit 2, the error names `offending`, the usage follows,
    /// and nothing is written to the working or target directory.
    pub fn assert_usage_error(exe: &str, args: &[&str], offending: &str) {
        let (out, work, target) = run_isolated(exe, args, "bad");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(super::USAGE_ERROR),
            "{exe} {args:?}: {stderr}"
        );
        assert!(
            stderr.contains(offending),
            "{exe} {args:?}: `{offending}` not named in {stderr}"
        );
        assert!(
            stderr.contains("Usage:"),
            "{exe} {args:?}: no usage in {stderr}"
        );
        assert!(
            out.stdout.is_empty(),
            "{exe} {args:?} printed {:?}",
            out.stdout
        );
        assert!(
            !target.exists(),
            "{exe} {args:?} created {}",
            target.display()
        );
        let written = std::fs::read_dir(&work).map(|d| d.count()).unwrap_or(0);
        assert_eq!(
            written, 0,
            "{exe} {args:?} wrote into its working directory"
        );
        let _ = std::fs::remove_dir_all(work.parent().unwrap_or(&work));
    }

    /// A unit's `<id>-describe` binary (`fmi_glue::xml::describe_main`): `--help` prints the
    /// usage and writes nothing in the workspace (the parent of the crate's `manifest_dir`), an
    /// unknown flag (`--fmi4`) and a flag of the other version (`--html` with `--fmi3`) are
    /// usage errors that name it. Each FMU crate's command-line test calls it with its binary.
    pub fn assert_describe_command_line(exe: &str, manifest_dir: &str) {
        let project = Path::new(manifest_dir)
            .parent()
            .unwrap_or(Path::new(manifest_dir));
        assert_help_has_no_side_effects(exe, &["--help"], project);
        assert_usage_error(exe, &["--fmi4"], "--fmi4");
        assert_usage_error(exe, &["--fmi3", "--html"], "--html");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Parser, Debug)]
    #[command(name = "demo")]
    struct Demo {
        #[arg(long)]
        count: u32,
    }

    #[derive(Parser, Debug)]
    #[command(name = "tool")]
    enum Tool {
        Run(Demo),
    }

    fn args(a: &[&str]) -> Vec<String> {
        std::iter::once("demo")
            .chain(a.iter().copied())
            .map(String::from)
            .collect()
    }

    #[test]
    fn a_missing_value_names_the_flag_and_shows_the_usage() {
        let e = parse_from::<Demo>(args(&["--count"])).unwrap_err();
        assert!(e.contains("--count"), "{e}");
        assert!(e.contains("Usage: demo"), "{e}");
    }

    #[test]
    fn a_subcommand_error_shows_the_subcommand_usage() {
        let args = ["tool", "run", "--count"].map(String::from);
        let e = parse_from::<Tool>(args).unwrap_err();
        assert!(e.contains("Usage: tool run --count"), "{e}");
    }

    #[test]
    fn an_unknown_flag_is_named_with_the_usage_once() {
        let e = parse_from::<Demo>(args(&["--count", "1", "--bogus"])).unwrap_err();
        assert!(e.contains("--bogus"), "{e}");
        assert_eq!(e.matches("Usage:").count(), 1, "{e}");
        assert_eq!(
            parse_from::<Demo>(args(&["--count", "3"])).unwrap().count,
            3
        );
    }

    #[test]
    fn the_plain_line_counts_and_estimates() {
        let p = Progress::new(10, "job", "runs", true);
        assert!(p.plain_line(0).contains("0/10 runs"));
        assert!(p.plain_line(0).ends_with("ETA ?"));
        assert!(p.plain_line(5).contains("5/10 runs"));
        assert_eq!(hms(61.0), "1m01s");
        assert_eq!(hms(3723.0), "1h02m03s");
    }
}
