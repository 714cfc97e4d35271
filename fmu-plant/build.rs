//! Folds a hash of the unit's sources into its model version (shared by both FMU crates), so the instantiation token
//! changes exactly when the content does (see `fmi_glue::build_support`).

use std::path::Path;

fn main() {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let root = here.parent().unwrap_or(here);
    let dirs = [
        "codegen/src",
        "codegen/templates",
        "model/src",
        "control/src",
        "model/build",
        "model/build.rs",
        "model/presets",
        "fmi-glue/src",
    ];
    let mut roots: Vec<std::path::PathBuf> = dirs.iter().map(|d| root.join(d)).collect();
    roots.push(here.join("src"));
    let refs: Vec<&Path> = roots.iter().map(|p| p.as_path()).collect();
    println!(
        "cargo:rustc-env=FMU_CONTENT_HASH={}",
        fmi_glue::build_support::content_hash(&refs)
    );
}
