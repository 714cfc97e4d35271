//! What the study's integration tests share.

use std::path::PathBuf;

use study::engine::Fmus;

/// The packaged units `cargo xtask fmu` wrote (under `CARGO_TARGET_DIR` when it is set).
pub fn fmus() -> Fmus {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target"));
    Fmus::in_dir(&target.join("fmu")).unwrap_or_else(|e| panic!("{e}"))
}
