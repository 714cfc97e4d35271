//! For the build scripts of FMU crates: a content hash of the sources a unit is built from.
//!
//! The instantiation token is a hash of the model info and the variable table, computed at
//! compile time. Folding a hash of the sources into the model's `version` (as
//! `"<crate version>+<hash>"`) makes the token change with every change of content — equations,
//! presets, templates, glue — and stay the same when nothing changed, so a master can tell two
//! builds apart by their GUID alone.

use std::path::{Path, PathBuf};

/// FNV-1a over the relative paths and bytes of every file below `roots` (sorted, so the
/// result does not depend on directory order), printed as 16 hex digits. Also tells cargo to
/// rerun the build script when any of them changes.
pub fn content_hash(roots: &[&Path]) -> String {
    let mut files: Vec<PathBuf> = Vec::new();
    for root in roots {
        collect(root, &mut files);
        println!("cargo:rerun-if-changed={}", root.display());
    }
    files.sort();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for f in &files {
        // Hash the path relative to the first common ancestor-free form: its components after
        // the root they were found under keep the hash independent of the checkout location.
        let rel = roots
            .iter()
            .find_map(|r| f.strip_prefix(r).ok().map(|p| (r, p)))
            .map(|(r, p)| {
                format!(
                    "{}/{}",
                    r.file_name()
                        .map(|n| n.to_string_lossy())
                        .unwrap_or_default(),
                    p.display()
                )
            })
            .unwrap_or_default();
        eat(rel.as_bytes());
        if let Ok(bytes) = std::fs::read(f) {
            eat(&bytes);
        }
    }
    format!("{h:016x}")
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        if dir.is_file() {
            out.push(dir.to_path_buf());
        }
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            collect(&p, out);
        } else {
            out.push(p);
        }
    }
}
