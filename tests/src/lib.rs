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

/// A custom mission of 20 waypoints (a weave across a 1.1 km line, 5–11 m deep) in the
/// controller unit's `waypoints` format: what a user's own mission costs an instance, beside
/// the shipped default (whose trajectory the process builds once).
pub const TWENTY_WAYPOINTS: &str = "0.0,0.0,8.0;60.0,25.1,9.4;120.0,35.0,10.5;180.0,23.6,11.0;\
    240.0,-2.0,10.7;300.0,-26.5,9.8;360.0,-34.9,8.4;420.0,-22.1,6.9;480.0,4.1,5.7;\
    540.0,27.8,5.1;600.0,34.6,5.1;660.0,20.5,5.9;720.0,-6.1,7.2;780.0,-29.0,8.6;\
    840.0,-34.3,10.0;900.0,-18.8,10.8;960.0,8.1,11.0;1020.0,30.1,10.4;1080.0,33.8,9.2;\
    1140.0,17.0,7.8";
