//! The layout checks of emitted code, shared by this crate's tests and the vehicle's
//! (`model/tests/generated_code.rs`): what the generator promises about its text.

use std::path::Path;
use std::process::Command;

/// Asserts that every line of `text` is within 100 columns.
pub fn assert_within_100_columns(text: &str, what: &str) {
    for (k, line) in text.lines().enumerate() {
        let width = line.chars().count();
        assert!(width <= 100, "{what}:{}: {width} columns: {line}", k + 1);
    }
}

/// Asserts that rustfmt leaves `text` unchanged (written to `dir/<what>.rs`, a test's scratch
/// directory); skips with a message where rustfmt cannot run.
pub fn assert_rustfmt_fixed_point(text: &str, what: &str, dir: &Path) {
    std::fs::create_dir_all(dir).expect("the scratch directory");
    let file = dir.join(format!("{what}.rs"));
    std::fs::write(&file, text).expect("the text is written");
    let out = match Command::new("rustfmt")
        .args(["--edition", "2021", "--check"])
        .arg(&file)
        .output()
    {
        Ok(out) => out,
        Err(e) => {
            eprintln!("rustfmt not runnable ({e}): formatting check skipped");
            return;
        }
    };
    let diff = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "rustfmt would change {what}:\n{}{}",
        diff.chars().take(3000).collect::<String>(),
        String::from_utf8_lossy(&out.stderr)
    );
}
