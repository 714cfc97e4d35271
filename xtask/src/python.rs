//! The local venv: the Python side of the tests (fmpy, pythonfmu, pytest, Dask and the
//! third-party masters libcosim (`libcosimpy`) and Ecos (`ecospy`)) and the FMU build tools
//! (cargo-zigbuild, zig), all from PyPI.

use std::path::PathBuf;

use crate::util::{project_root, run, Result};

/// `.venv` in the project root, created and filled from `tests/python/requirements.txt` when
/// missing or when the requirements changed.
pub fn venv() -> Result<PathBuf> {
    install("tests/python/requirements.txt", "requirements.stamp")
}

/// The build tools of `cargo xtask fmu` (cargo-zigbuild and zig, `xtask/build-requirements.txt`)
/// in the same `.venv`; returns the venv's interpreter (the tools are in its `bin/`).
pub fn build_tools() -> Result<PathBuf> {
    install("xtask/build-requirements.txt", "build-requirements.stamp")
}

/// Creates `.venv` if missing and installs `requirements` (relative to the project root) unless
/// `stamp` (in the venv) says that exact file is already installed.
fn install(requirements: &str, stamp: &str) -> Result<PathBuf> {
    install_into(&project_root().join(".venv"), requirements, stamp)
}

/// [`install`] into another venv (`venv`, created if missing); returns its interpreter.
pub fn install_into(venv: &std::path::Path, requirements: &str, stamp: &str) -> Result<PathBuf> {
    let root = project_root();
    let python = venv.join("bin/python");
    let req = root.join(requirements);
    let stamp = venv.join(stamp);
    let wanted =
        std::fs::read_to_string(&req).map_err(|e| format!("read {}: {e}", req.display()))?;
    if !python.exists() {
        run("python3", &["-m", "venv", &venv.to_string_lossy()])?;
    }
    if std::fs::read_to_string(&stamp).ok().as_deref() != Some(wanted.as_str()) {
        let py = python.to_string_lossy().to_string();
        run(
            &py,
            &["-m", "pip", "install", "--quiet", "--upgrade", "pip"],
        )?;
        run(
            &py,
            &[
                "-m",
                "pip",
                "install",
                "--quiet",
                "-r",
                &req.to_string_lossy(),
            ],
        )?;
        std::fs::write(&stamp, wanted).map_err(|e| e.to_string())?;
    }
    Ok(python)
}

/// Ecos's wheel links Debian's oneTBB runtime (`libtbb.so.12`), which it does not bundle:
/// install `libtbb12` when it is missing and we may (root), else say what to install.
fn ensure_libtbb() -> Result<()> {
    let found = [
        "/usr/lib/x86_64-linux-gnu/libtbb.so.12",
        "/usr/lib/libtbb.so.12",
    ]
    .iter()
    .any(|p| std::path::Path::new(p).exists());
    if found {
        return Ok(());
    }
    let root = crate::util::capture("id", &["-u"])
        .map(|s| s.trim() == "0")
        .unwrap_or(false);
    if !root {
        return Err("the Ecos tests need libtbb.so.12: install Debian's libtbb12".into());
    }
    run("apt-get", &["update", "-qq"])?;
    run("apt-get", &["install", "-y", "-qq", "libtbb12"])
}

/// Runs the pytest suite under `tests/python` with the venv's interpreter.
pub fn pytest() -> Result<()> {
    ensure_libtbb()?;
    let python = venv()?;
    run(
        &python.to_string_lossy(),
        &["-m", "pytest", "-q", "tests/python"],
    )
}
