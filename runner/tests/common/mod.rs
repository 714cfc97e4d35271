//! Test FMUs built with pythonfmu from `tests/fmus/*.py` into the target directory.
//!
//! The Python venv with pythonfmu is `<workspace>/.venv` (what `cargo xtask test` makes);
//! `RUNNER_TEST_VENV` overrides it. Without it, the tests that need FMUs print why and
//! return early.

#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, MutexGuard, OnceLock};

pub struct Fmus {
    pub venv: PathBuf,
    /// `LIBDIR/LDLIBRARY` of the venv's Python: pythonfmu binaries need its symbols.
    pub libpython: PathBuf,
    pub plant: PathBuf,
    pub controller: PathBuf,
    pub plant_declared: PathBuf,
    pub controller_declared: PathBuf,
    pub faulty: PathBuf,
    pub no_model_description: PathBuf,
    pub model_exchange_only: PathBuf,
    pub fmi3: PathBuf,
    pub fmi1: PathBuf,
    pub no_binary: PathBuf,
}

pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")))
}

pub fn out_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("runner-test-fmus")
}

/// Prints to the real stderr (not captured by the test harness).
pub fn note(message: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{message}");
}

/// The packaged unit `target/fmu/<name>.fmu` (`cargo xtask fmu`), or `None` with a note saying
/// why the test is skipped.
pub fn packaged(name: &str) -> Option<PathBuf> {
    let p = workspace_root().join(format!("target/fmu/{name}.fmu"));
    if p.is_file() {
        Some(p)
    } else {
        note(&format!(
            "{} missing (run `cargo xtask fmu`): skipped",
            p.display()
        ));
        None
    }
}

fn venv() -> PathBuf {
    match std::env::var_os("RUNNER_TEST_VENV") {
        Some(v) => PathBuf::from(v),
        None => workspace_root().join(".venv"),
    }
}

fn build() -> Result<Fmus, String> {
    let venv = venv();
    let python = venv.join("bin/python");
    let pythonfmu = venv.join("bin/pythonfmu");
    if !pythonfmu.exists() {
        return Err(format!(
            "{} not found (run `cargo xtask test` once to create the venv, or set RUNNER_TEST_VENV)",
            pythonfmu.display()
        ));
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fmus/build_fmus.py");
    let out = out_dir();
    let status = Command::new(&python)
        .arg(&script)
        .arg(&out)
        .status()
        .map_err(|e| format!("cannot run {}: {e}", python.display()))?;
    assert!(status.success(), "building the test FMUs failed: {status}");
    let libpython = Command::new(&python)
        .args([
            "-c",
            "import sysconfig as s; print(s.get_config_var('LIBDIR') + '/' + s.get_config_var('LDLIBRARY'))",
        ])
        .output()
        .map_err(|e| format!("cannot run {}: {e}", python.display()))?;
    let libpython = PathBuf::from(String::from_utf8_lossy(&libpython.stdout).trim());
    if !libpython.is_file() {
        return Err(format!(
            "the venv's Python has no shared libpython ({})",
            libpython.display()
        ));
    }
    // pythonfmu's binaries do not link libpython; load it with RTLD_GLOBAL so that they
    // find its symbols, and keep it loaded for the life of the process.
    // SAFETY: loading libpython runs no initialisation beyond its constructors.
    let lib = unsafe {
        libloading::os::unix::Library::open(
            Some(&libpython),
            libloading::os::unix::RTLD_NOW | libloading::os::unix::RTLD_GLOBAL,
        )
    }
    .map_err(|e| format!("cannot load {}: {e}", libpython.display()))?;
    std::mem::forget(lib);
    Ok(Fmus {
        venv,
        libpython,
        plant: out.join("Plant.fmu"),
        controller: out.join("Controller.fmu"),
        plant_declared: out.join("PlantDeclared.fmu"),
        controller_declared: out.join("ControllerDeclared.fmu"),
        faulty: out.join("Faulty.fmu"),
        no_model_description: out.join("NoModelDescription.fmu"),
        model_exchange_only: out.join("ModelExchangeOnly.fmu"),
        fmi3: out.join("Fmi3.fmu"),
        fmi1: out.join("Fmi1.fmu"),
        no_binary: out.join("NoBinary.fmu"),
    })
}

/// The test FMUs, built once per test binary; `None` (with the reason printed) when the
/// venv is missing.
pub fn fmus() -> Option<&'static Fmus> {
    static FMUS: OnceLock<Result<Fmus, String>> = OnceLock::new();
    match FMUS.get_or_init(build) {
        Ok(f) => Some(f),
        Err(reason) => {
            note(&format!("skipped: needs pythonfmu: {reason}"));
            None
        }
    }
}

/// pythonfmu FMUs share one embedded interpreter: run the tests that use them one at a time.
pub fn serial() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

/// `let f = require_fmus!();` — the FMUs, or return from the test (skipped).
#[macro_export]
macro_rules! require_fmus {
    () => {
        match common::fmus() {
            Some(f) => f,
            None => return,
        }
    };
}

/// `KeepsCallbacks.fmu`, built once per test binary from `tests/fmus/keeps_callbacks/` with
/// the system C compiler (`$CC`, else `cc`; the runner's own build needs one too). The unit
/// keeps the callback pointer it was instantiated with and logs through it from every step
/// and from `fmi2FreeInstance`.
pub fn keeps_callbacks() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| {
        let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fmus/keeps_callbacks");
        let dir = out_dir().join("keeps_callbacks");
        std::fs::create_dir_all(&dir).unwrap();
        let so = dir.join("KeepsCallbacks.so");
        let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
        let status = Command::new(&cc)
            .args(["-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-o"])
            .arg(&so)
            .arg(src.join("keeps_callbacks.c"))
            .status()
            .unwrap_or_else(|e| panic!("cannot run the C compiler {cc}: {e}"));
        assert!(
            status.success(),
            "compiling the C test unit failed: {status}"
        );
        let fmu = dir.join("KeepsCallbacks.fmu");
        let file = std::fs::File::create(&fmu).unwrap();
        let mut zip = zip::ZipWriter::new(file);
        let options = zip::write::SimpleFileOptions::default();
        zip.start_file("modelDescription.xml", options).unwrap();
        zip.write_all(&std::fs::read(src.join("modelDescription.xml")).unwrap())
            .unwrap();
        zip.start_file("binaries/linux64/KeepsCallbacks.so", options)
            .unwrap();
        zip.write_all(&std::fs::read(&so).unwrap()).unwrap();
        zip.finish().unwrap();
        fmu
    })
}
