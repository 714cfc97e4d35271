//! The house rules of ARCHITECTURE.md ("Invariants"), checked on the sources.
//!
//! Each check reads the tracked files of the workspace and names the file and line that breaks a
//! rule, so a failure says what to move where. The rules are about where things live, not about
//! style (rustfmt and clippy see to that).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace root")
        .to_path_buf()
}

/// Files tracked by git (so build output and the virtual environment are never scanned).
fn tracked() -> Vec<PathBuf> {
    let out = Command::new("git")
        .args(["ls-files", "-z"])
        .current_dir(root())
        .output()
        .expect("git runs");
    assert!(out.status.success(), "git ls-files failed");
    String::from_utf8(out.stdout)
        .expect("paths are UTF-8")
        .split('\0')
        .filter(|p| !p.is_empty())
        .map(PathBuf::from)
        .collect()
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(root().join(path)).unwrap_or_default()
}

/// The part of a Rust source before its first `#[cfg(test)]` (the house puts unit tests last).
fn non_test(source: &str) -> &str {
    match source.find("#[cfg(test)]") {
        Some(i) => &source[..i],
        None => source,
    }
}

/// Library and binary sources of a crate (`src/**.rs`), without tests, benches and examples.
fn crate_sources<'a>(files: &'a [PathBuf], krate: &str) -> impl Iterator<Item = &'a PathBuf> {
    let prefix = format!("{krate}/src/");
    files.iter().filter(move |p| {
        let s = p.to_string_lossy();
        s.starts_with(&prefix) && s.ends_with(".rs")
    })
}

/// The crates that build FMUs: a cdylib whose model callbacks sit on the glue.
fn fmu_crates(files: &[PathBuf]) -> Vec<String> {
    let mut crates: BTreeSet<String> = BTreeSet::new();
    for p in files {
        let s = p.to_string_lossy();
        if let Some(name) = s.strip_suffix("/Cargo.toml") {
            if name.starts_with("fmu-") && !name.contains('/') {
                crates.insert(name.to_string());
            }
        }
    }
    assert!(
        crates.len() >= 2,
        "expected the FMU crates fmu-*, found {crates:?}"
    );
    crates.into_iter().collect()
}

/// Lines of `text` (1-based numbers) for which `bad` holds, outside `//` comments.
fn offending_lines(text: &str, bad: impl Fn(&str) -> bool) -> Vec<(usize, String)> {
    text.lines()
        .enumerate()
        .filter_map(|(i, line)| {
            let code = line.split("//").next().unwrap_or("");
            bad(code).then(|| (i + 1, line.trim().to_string()))
        })
        .collect()
}

fn report(rule: &str, hits: &[(String, usize, String)]) {
    if hits.is_empty() {
        return;
    }
    let list: Vec<String> = hits
        .iter()
        .map(|(f, n, l)| format!("  {f}:{n}: {l}"))
        .collect();
    panic!("{rule}:\n{}", list.join("\n"));
}

/// Whether `code` indexes something with an integer literal: `r[12]`, `params[0]`.
fn literal_index(code: &str) -> bool {
    let b = code.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'['
            && i > 0
            && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b')')
        {
            let mut j = i + 1;
            while j < b.len() && b[j].is_ascii_digit() {
                j += 1;
            }
            if j > i + 1 && j < b.len() && b[j] == b']' {
                return true;
            }
        }
        i += 1;
    }
    false
}

#[test]
fn literal_index_detects_positional_access() {
    assert!(literal_index("k_p: [r[0], r[1], r[2]],"));
    assert!(literal_index("let x = self.params[12];"));
    assert!(literal_index("f()[3]"));
    assert!(!literal_index("let a: [f64; 12] = [0.0; 12];"));
    assert!(!literal_index("x[i] = v;"));
    assert!(!literal_index("&[4]"));
}

/// FMU crates read and write their values through their table rows, never by position: an
/// integer literal index in a unit's (non-test) sources is a value found by counting.
#[test]
fn fmu_crates_index_nothing_by_position() {
    let files = tracked();
    let mut hits = Vec::new();
    for krate in fmu_crates(&files) {
        for path in crate_sources(&files, &krate) {
            let text = read(path);
            for (n, line) in offending_lines(non_test(&text), literal_index) {
                hits.push((path.display().to_string(), n, line));
            }
        }
    }
    report(
        "positional indexing in an FMU crate (give the value a table row or a named field)",
        &hits,
    );
}

/// Physics lives in `model` (generated or hand-written there); the FMU crates and the glue
/// only move values. Elementary functions in their sources mean an equation has leaked. (The
/// glue's `demo` model, a first-order lag behind a feature, is its test unit, not physics.)
#[test]
fn no_physics_outside_model() {
    const MATH: &[&str] = &[
        ".sin()",
        ".cos()",
        ".tan()",
        ".sin_cos()",
        ".atan2(",
        ".asin()",
        ".acos()",
        ".sqrt()",
        ".powi(",
        ".powf(",
        ".exp()",
        ".ln()",
        ".hypot(",
    ];
    let files = tracked();
    let mut crates = fmu_crates(&files);
    crates.push("fmi-glue".into());
    let mut hits = Vec::new();
    for krate in &crates {
        for path in crate_sources(&files, krate) {
            if path.ends_with("fmi-glue/src/demo.rs") {
                continue;
            }
            let text = read(path);
            for (n, line) in
                offending_lines(non_test(&text), |c| MATH.iter().any(|m| c.contains(m)))
            {
                hits.push((path.display().to_string(), n, line));
            }
        }
    }
    report("an equation outside `model` (move it into model)", &hits);
}

/// Model descriptions come from the variable tables through `fmi-glue/src/xml.rs`; nothing
/// else in the Rust sources writes one. (Test fixtures such as the C test unit of the runner
/// carry their own hand-written XML on purpose.)
#[test]
fn model_descriptions_only_from_the_tables() {
    const TAGS: &[&str] = &["<fmiModelDescription", "<ScalarVariable", "<ModelVariables"];
    let files = tracked();
    let mut hits = Vec::new();
    for path in &files {
        let s = path.to_string_lossy();
        let source = s.ends_with(".rs") && s.contains("/src/");
        if !source || s == "fmi-glue/src/xml.rs" {
            continue;
        }
        let text = read(path);
        for (n, line) in offending_lines(non_test(&text), |c| TAGS.iter().any(|t| c.contains(t))) {
            hits.push((s.to_string(), n, line));
        }
    }
    report(
        "a model description written outside fmi-glue/src/xml.rs (derive it from the table)",
        &hits,
    );
}

/// A mission reaches the units through `scenario::Scenario::start_values` only: the front ends
/// (experiments, studies, the Python engine) describe a scenario and never set a unit's
/// variables themselves, so there is one mapping from a mission to the units to keep right.
#[test]
fn front_ends_set_no_unit_variables() {
    const RUST: &[&str] = &["set_real(", "set_integer(", "set_boolean(", "set_from_str("];
    const PYTHON: &[&str] = &[
        "current_north",
        "_white",
        "model_error_pattern\"",
        ".set(\"law\"",
    ];
    let files = tracked();
    let mut hits = Vec::new();
    for path in &files {
        let s = path.to_string_lossy();
        let bad: &[&str] = if (s.starts_with("experiments/src/") || s.starts_with("study/src/"))
            && s.ends_with(".rs")
        {
            RUST
        } else if s.starts_with("python/auv_study/") && s.ends_with(".py") {
            if s.ends_with("/table.py") || s.ends_with("/_generated.py") {
                continue; // the sample table's CSV columns, not the units' variables
            }
            PYTHON
        } else {
            continue;
        };
        let text = read(path);
        for (n, line) in offending_lines(non_test(&text), |c| bad.iter().any(|t| c.contains(t))) {
            hits.push((s.to_string(), n, line));
        }
    }
    report(
        "a front end sets unit variables itself (describe it in scenario::Scenario)",
        &hits,
    );
}

/// The generated vehicle code is build output: it is regenerated from the equations and never
/// committed. Golden files (which say so in their first line) are the only tracked excerpts.
#[test]
fn generated_code_is_not_committed() {
    let files = tracked();
    let mut hits = Vec::new();
    for path in &files {
        let s = path.to_string_lossy();
        if !s.ends_with(".rs") {
            continue;
        }
        let text = read(path);
        let first = text.lines().next().unwrap_or("");
        let generated = first.contains("Generated by model/build.rs");
        let golden = s.contains("/tests/golden/") && first.starts_with("// Golden file");
        if generated && !golden {
            hits.push((s.to_string(), 1, first.to_string()));
        }
        if s.ends_with("vehicle_generated.rs") {
            hits.push((s.to_string(), 1, "the generator's output file".into()));
        }
    }
    report("generated code committed (it belongs in OUT_DIR)", &hits);
}

/// The C ABI is exported by the glue's macros only: a unit writes no `extern "C"` function and
/// no `#[no_mangle]` of its own, so every entry point gets the glue's checks.
#[test]
fn units_export_only_through_the_glue() {
    let files = tracked();
    let mut hits = Vec::new();
    for krate in fmu_crates(&files) {
        for path in crate_sources(&files, &krate) {
            let text = read(path);
            for (n, line) in offending_lines(&text, |c| {
                c.contains("no_mangle") || c.contains("extern \"C\"")
            }) {
                hits.push((path.display().to_string(), n, line));
            }
        }
    }
    report(
        "an FMU crate exports a C function itself (use the glue's export macros)",
        &hits,
    );
}

/// Which way dependencies point (ARCHITECTURE.md, "Bird's eye view"): `codegen` knows nothing
/// of vehicles, `model` nothing of FMI or control, `control` nothing of FMI, the glue no physics, no crate links an FMU crate (their
/// exports would clash), the units reach the vehicle only through `model`, and the experiments
/// and the studies share their figures through `plotting`.
#[test]
fn dependencies_point_one_way() {
    let files = tracked();
    let units = fmu_crates(&files);
    let mut forbidden: Vec<(String, Vec<String>)> = vec![
        ("codegen".into(), vec!["model".into(), "fmi-glue".into()]),
        (
            "model".into(),
            vec!["fmi-glue".into(), "runner".into(), "control".into()],
        ),
        (
            "control".into(),
            vec!["fmi-glue".into(), "runner".into(), "codegen".into()],
        ),
        ("fmi-glue".into(), vec!["model".into(), "codegen".into()]),
        ("runner".into(), vec!["model".into(), "fmi-glue".into()]),
        // The two front ends share figures through `plotting`, not through each other.
        ("study".into(), vec!["experiments".into()]),
        // The mission description sits under the front ends, above the engines it drives.
        (
            "scenario".into(),
            vec![
                "experiments".into(),
                "study".into(),
                "plotting".into(),
                "fmi-glue".into(),
            ],
        ),
        (
            "plotting".into(),
            vec!["experiments".into(), "study".into(), "runner".into()],
        ),
    ];
    for u in &units {
        forbidden.push((
            u.clone(),
            vec!["nalgebra".into(), "codegen".into(), "runner".into()],
        ));
    }
    let mut hits = Vec::new();
    for path in &files {
        let s = path.to_string_lossy();
        let Some(krate) = s.strip_suffix("/Cargo.toml") else {
            continue;
        };
        let manifest: toml::Table = read(path).parse().expect("Cargo.toml parses");
        for section in ["dependencies", "build-dependencies"] {
            let Some(deps) = manifest.get(section).and_then(|d| d.as_table()) else {
                continue;
            };
            for dep in deps.keys() {
                if units.contains(dep) {
                    hits.push((
                        s.to_string(),
                        0,
                        format!("[{section}] {dep}: links an FMU crate"),
                    ));
                }
                for (k, bad) in &forbidden {
                    if k == krate && bad.contains(dep) {
                        hits.push((s.to_string(), 0, format!("[{section}] {dep}")));
                    }
                }
            }
        }
    }
    report(
        "a dependency against the direction in ARCHITECTURE.md",
        &hits,
    );
}

/// Every binary, example and bench reads its command line through clap (`cmdline::parse`, or
/// clap itself in the glue's `describe_main`), never by hand: a hand-parsed command line runs a
/// build on `--help` and ignores unknown flags. Only `cmdline` touches the process's arguments.
#[test]
fn no_binary_reads_its_arguments_by_hand() {
    // Split so that this file does not match itself.
    let needle = ["env", "::args"].concat();
    let mut hits = Vec::new();
    for path in tracked() {
        let s = path.to_string_lossy();
        if !s.ends_with(".rs") || s.starts_with("cmdline/") {
            continue;
        }
        let text = read(&path);
        for (n, line) in offending_lines(&text, |code| code.contains(&needle)) {
            hits.push((s.to_string(), n, line));
        }
    }
    report(
        "command lines are parsed by clap through `cmdline::parse`, not read by hand",
        &hits,
    );
}

/// The workspace crates linked into the units: the FMU crates and, transitively, the workspace
/// crates in their `[dependencies]`.
fn unit_linked_crates(files: &[PathBuf]) -> Vec<String> {
    let members: BTreeSet<String> = files
        .iter()
        .filter_map(|p| {
            let s = p.to_string_lossy();
            let name = s.strip_suffix("/Cargo.toml")?;
            (!name.contains('/')).then(|| name.to_string())
        })
        .collect();
    let mut linked: BTreeSet<String> = fmu_crates(files).into_iter().collect();
    let mut todo: Vec<String> = linked.iter().cloned().collect();
    while let Some(krate) = todo.pop() {
        let manifest: toml::Table = read(Path::new(&format!("{krate}/Cargo.toml")))
            .parse()
            .expect("Cargo.toml parses");
        let Some(deps) = manifest.get("dependencies").and_then(|d| d.as_table()) else {
            continue;
        };
        for dep in deps.keys() {
            if members.contains(dep) && linked.insert(dep.clone()) {
                todo.push(dep.clone());
            }
        }
    }
    linked.into_iter().collect()
}

/// The name `code` declares a `static` of (`static NAME:`, `pub(crate) static NAME:`).
fn static_name(code: &str) -> Option<&str> {
    let at = code.find("static ")?;
    let before = code[..at].trim();
    let declared = before.is_empty()
        || before == "pub"
        || (before.starts_with("pub(") && before.ends_with(')'));
    let rest = &code[at + "static ".len()..];
    let name = rest
        .split(':')
        .next()?
        .trim()
        .trim_start_matches("mut ")
        .trim();
    (declared && rest.contains(':')).then_some(name)
}

/// Whether `code` declares process-wide state that could own heap memory.
fn process_static(code: &str) -> bool {
    const LAZY: &[&str] = &[
        "OnceLock",
        "OnceCell",
        "LazyLock",
        "LazyCell",
        "lazy_static!",
        "thread_local!",
        "static mut ",
    ];
    let locked_static =
        static_name(code).is_some() && (code.contains("Mutex<") || code.contains("RwLock<"));
    locked_static || LAZY.iter().any(|p| code.contains(p))
}

#[test]
fn process_static_detects_lazy_state() {
    assert!(process_static(
        "    static DEFAULT: std::sync::OnceLock<Trajectory> = std::sync::OnceLock::new();"
    ));
    assert!(process_static(
        "static REGISTRY: Mutex<BTreeMap<usize, Entry>> = Mutex::new(BTreeMap::new());"
    ));
    assert!(process_static("thread_local! {"));
    assert!(process_static(
        "pub static LOCKED: RwLock<Vec<u8>> = RwLock::new(Vec::new());"
    ));
    assert!(!process_static(
        "    static DEFAULT: ProcessCache<Trajectory> = ProcessCache::new();"
    ));
    assert!(!process_static("let guard = self.slot.lock();"));
    assert_eq!(
        static_name("pub(crate) static DEFAULT_TRAJECTORY: ProcessCache<Trajectory> ="),
        Some("DEFAULT_TRAJECTORY")
    );
    assert_eq!(static_name("fn tables() -> &'static Tables {"), None);
}

/// The units are loaded and unloaded once per run by some hosts (fmpy's sweeps), and whatever
/// a library allocates for the process and still holds at `dlclose` is lost with its mapping
/// (ARCHITECTURE.md, "Process-wide state in the units"). So in the crates the units link,
/// process-wide state is a `model::process::ProcessCache` (released by the unit's unload hook)
/// or a `model::process::ProcessConstant` (`Copy` data, which owns no heap); nothing else
/// declares a lazy static, a thread-local or a locked static, except these, each with why it
/// holds nothing at unload:
const PROCESS_STATE_ALLOWED: &[(&str, &str, &str)] = &[
    (
        "model/src/process.rs",
        "OnceLock",
        "the two kinds of process state themselves",
    ),
    (
        "model/src/process.rs",
        "Mutex<",
        "the two kinds of process state themselves",
    ),
    (
        "fmi-glue/src/instance.rs",
        "REGISTRY: Mutex<",
        "the handle registry: emptied by the last free, its map dropped by the unload hook",
    ),
    (
        "fmi-glue/src/instance.rs",
        "INDEXES: Mutex<",
        "the model types' value-reference indexes: dropped by the unload hook",
    ),
];

#[test]
fn process_state_in_the_units_is_released_at_unload() {
    let files = tracked();
    let mut hits = Vec::new();
    for krate in unit_linked_crates(&files) {
        for path in crate_sources(&files, &krate) {
            let s = path.to_string_lossy();
            if s.contains("/src/bin/") {
                continue; // the `<id>-describe` binaries are not linked into the library
            }
            let text = read(path);
            for (n, line) in offending_lines(non_test(&text), |c| {
                process_static(c)
                    && !PROCESS_STATE_ALLOWED
                        .iter()
                        .any(|(f, p, _)| s == *f && c.contains(p))
            }) {
                hits.push((s.to_string(), n, line));
            }
        }
    }
    report(
        "process-wide state in code the units link that an unload would leak (make it a \
         model::process::ProcessCache released by its crate's release_process_caches, or a \
         ProcessConstant of Copy data)",
        &hits,
    );
}

/// Every `ProcessCache` and `ProcessMemo` static is released by its crate's
/// `release_process_caches`, and every
/// unit registers the unload hook that calls them.
#[test]
fn process_caches_are_released_by_the_unload_hook() {
    let files = tracked();
    let mut hits = Vec::new();
    for krate in unit_linked_crates(&files) {
        let sources: Vec<(String, String)> = crate_sources(&files, &krate)
            .map(|p| (p.display().to_string(), read(p)))
            .collect();
        let all: String = sources.iter().map(|(_, t)| t.as_str()).collect();
        for (file, text) in &sources {
            for (n, line) in offending_lines(non_test(text), |c| {
                static_name(c).is_some()
                    && (c.contains("ProcessCache<") || c.contains("ProcessMemo<"))
            }) {
                let name = static_name(&line).unwrap_or_default();
                if !all.contains(&format!("{name}.release()")) {
                    hits.push((file.clone(), n, format!("{line} (never released)")));
                }
            }
        }
    }
    for krate in fmu_crates(&files) {
        let lib = format!("{krate}/src/lib.rs");
        if !read(Path::new(&lib)).contains("fmi_glue::release_at_unload!(") {
            hits.push((lib, 0, "no `fmi_glue::release_at_unload!` hook".into()));
        }
    }
    report("a process cache that no unload hook releases", &hits);
}

/// The laws' short names as the registration in `control/src/laws/mod.rs` writes them
/// (`Name = <number>, "<short name>", …`).
fn registered_law_names() -> Vec<String> {
    let text = read(Path::new("control/src/laws/mod.rs"));
    let start = text
        .find("control_laws! {")
        .expect("the registration invocation `control_laws! {`");
    let mut names = Vec::new();
    for line in text[start..].lines().skip(1) {
        let code = line.trim();
        if code == "}" {
            break;
        }
        // `Variant = 1, "AC", …`
        if let Some((_, rest)) = code.split_once(" = ") {
            if let Some(name) = rest.split('"').nth(1) {
                names.push(name.to_string());
            }
        }
    }
    assert!(names.len() >= 2, "no laws read from the registration");
    names
}

/// A law is decided by exhaustive matches only: no `_ =>` arm in a `match` whose arm patterns
/// name a `Law` or a `LawState` (a new law must fail to compile where it has to be decided, not
/// silently take a default), and in `control` no `matches!(…, Law::…)` or `== Law::` test (the
/// law's own module decides).
#[test]
fn no_fallback_arm_where_a_law_is_decided() {
    let files = tracked();
    let mut hits = Vec::new();
    for path in files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "rs"))
    {
        let s = path.to_string_lossy().to_string();
        let text = read(path);
        let code = non_test(&text);
        let lines: Vec<&str> = code.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let part = line.split("//").next().unwrap_or("");
            if !part.trim_start().starts_with("_ =>") {
                continue;
            }
            // The arms of the same match: back to the line with less indentation (the match).
            let indent = line.len() - line.trim_start().len();
            let mut j = i;
            while j > 0 {
                j -= 1;
                let l = lines[j];
                if l.trim().is_empty() {
                    continue;
                }
                if l.len() - l.trim_start().len() < indent {
                    break;
                }
                // An arm whose pattern names a law.
                let pattern = l.split("//").next().unwrap_or("");
                let pattern = pattern.split("=>").next().unwrap_or("");
                if l.contains("=>") && (pattern.contains("Law::") || pattern.contains("LawState::"))
                {
                    hits.push((s.clone(), i + 1, line.trim().to_string()));
                    break;
                }
            }
        }
        if s.starts_with("control/src/") {
            for (n, l) in offending_lines(code, |c| {
                (c.contains("matches!(") && c.contains("Law::"))
                    || c.contains("== Law::")
                    || c.contains("!= Law::")
            }) {
                hits.push((s.clone(), n, l));
            }
        }
    }
    report(
        "a law decided outside an exhaustive match (control/src/laws/)",
        &hits,
    );
}

/// The laws are listed once, in the registration: no other tracked source (Rust, Python) writes
/// two of their short names as string literals within a few lines (a second list of laws, which
/// a new law would not join). Tests may name laws.
#[test]
fn no_second_law_list() {
    let names = registered_law_names();
    let files = tracked();
    let mut hits = Vec::new();
    for path in &files {
        let s = path.to_string_lossy().to_string();
        let is_rust = s.ends_with(".rs");
        let is_python = s.ends_with(".py");
        if !(is_rust || is_python) || s == "control/src/laws/mod.rs" {
            continue;
        }
        if s.contains("/tests/") || s.contains("/test_") || s.starts_with("tests/") {
            continue;
        }
        let text = read(path);
        let code = if is_rust { non_test(&text) } else { &text };
        // Code only: comments (doc examples of a study file, say) may name laws.
        let comment = if is_rust { "//" } else { "#" };
        let lines: Vec<&str> = code
            .lines()
            .map(|l| l.split(comment).next().unwrap_or(""))
            .collect();
        for (i, window) in lines.windows(4).enumerate() {
            let joined = window.join("\n");
            let quoted = names
                .iter()
                .filter(|n| {
                    joined.contains(&format!("\"{n}\"")) || joined.contains(&format!("'{n}'"))
                })
                .count();
            if quoted >= 2 {
                hits.push((s.clone(), i + 1, window[0].trim().to_string()));
            }
        }
    }
    hits.dedup_by(|a, b| a.0 == b.0 && a.1 <= b.1 + 4);
    report(
        "a second list of the laws (read control::Law::ALL or the FMU's `law` description)",
        &hits,
    );
}

/// One idea per file: no tracked source (Rust, without its unit tests; Python) is over about
/// 1,200 lines. Integration tests and generated code are exempt.
#[test]
fn no_file_over_1200_lines() {
    const LIMIT: usize = 1_200;
    let mut hits = Vec::new();
    for path in tracked() {
        let s = path.to_string_lossy().to_string();
        let is_rust = s.ends_with(".rs");
        if !(is_rust || s.ends_with(".py")) || s.contains("/tests/") || s.starts_with("tests/") {
            continue;
        }
        let text = read(&path);
        let code = if is_rust { non_test(&text) } else { &text };
        let lines = code.lines().count();
        if lines > LIMIT {
            hits.push((s, lines, format!("{lines} lines")));
        }
    }
    report("a file over ~1,200 lines (split it by idea)", &hits);
}

/// Every `unsafe` block says why it is sound: a `// SAFETY:` comment right above it (or above
/// the `let … =` it is the value of, as rustfmt wraps it). Clippy's `undocumented_unsafe_blocks`
/// checks the same in each crate's own code; this also reaches the blocks that macros write into
/// other crates (the glue's exports), which clippy does not look at.
#[test]
fn every_unsafe_block_says_why() {
    let mut hits = Vec::new();
    for path in tracked() {
        let s = path.to_string_lossy().to_string();
        if !s.ends_with(".rs") {
            continue;
        }
        let text = read(&path);
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            if !opens_unsafe_block(code) {
                continue;
            }
            let mut start = i;
            while start > 0 && lines[start - 1].trim_end().ends_with('=') {
                start -= 1;
            }
            let documented = lines[..start]
                .iter()
                .rev()
                .map(|l| l.trim())
                .take_while(|l| l.starts_with("//"))
                .any(|l| l.contains("SAFETY:"));
            if !documented {
                hits.push((s.clone(), i + 1, line.trim().to_string()));
            }
        }
    }
    report(
        "an unsafe block without a `// SAFETY:` comment above it saying why it is sound",
        &hits,
    );
}

/// Whether `code` opens an `unsafe { … }` block (not an `unsafe fn`, `impl` or `extern`).
fn opens_unsafe_block(code: &str) -> bool {
    code.match_indices("unsafe").any(|(at, word)| {
        let word_start = code[..at]
            .chars()
            .next_back()
            .is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
        word_start && code[at + word.len()..].trim_start().starts_with('{')
    })
}
