//! Helpers for the integration tests: where the packaged FMUs are.

use std::path::PathBuf;

/// `target/fmu/<name>`, or a panic that says how to build it.
pub fn packaged_fmu(name: &str) -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.parent().map(|p| p.join("target")).unwrap_or_default());
    let path = target.join("fmu").join(name);
    assert!(
        path.exists(),
        "{} is missing: run `cargo xtask fmu` first",
        path.display()
    );
    path
}
