//! The extraction cache through `Fmu::open`, with the packaged plant unit (`cargo xtask fmu`;
//! without it the tests say so and return): a changed archive is not served from the entry of
//! the old bytes, concurrent opens agree on one entry, a damaged entry is redone.

mod common;

use std::io::{Read as _, Write as _};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use runner::{Fmu, LoadOptions};

/// One cache root for this test binary (set before any open; the tests share it).
fn cache() -> &'static Path {
    static ROOT: OnceLock<PathBuf> = OnceLock::new();
    ROOT.get_or_init(|| {
        let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("runner-cache-tests");
        let _ = std::fs::remove_dir_all(&root);
        std::env::set_var(runner::CACHE_ENV, &root);
        root
    })
}

/// `source` rewritten with its model name replaced by `name` (everything else as it was).
fn renamed_copy(source: &Path, name: &str, out: &Path) {
    let mut zin = zip::ZipArchive::new(std::fs::File::open(source).unwrap()).unwrap();
    let mut zout = zip::ZipWriter::new(std::fs::File::create(out).unwrap());
    for i in 0..zin.len() {
        let mut f = zin.by_index(i).unwrap();
        let mut data = Vec::new();
        f.read_to_end(&mut data).unwrap();
        if f.name() == "modelDescription.xml" {
            let text = String::from_utf8(data).unwrap();
            let text = text.replacen(
                "modelName=\"auv_plant\"",
                &format!("modelName=\"{name}\""),
                1,
            );
            data = text.into_bytes();
        }
        zout.start_file(f.name(), zip::write::SimpleFileOptions::default())
            .unwrap();
        zout.write_all(&data).unwrap();
    }
    zout.finish().unwrap();
}

fn entries(root: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(root)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// The unit works (instantiated and read); its model name.
fn usable(fmu: &Fmu) -> String {
    let mut unit = fmu.instantiate("plant", LoadOptions::default()).unwrap();
    unit.setup_experiment(0.0, None).unwrap();
    unit.enter_initialization().unwrap();
    assert!(unit.get_real("x").unwrap().is_finite());
    unit.model_name().to_owned()
}

#[test]
fn a_changed_archive_is_extracted_again_not_served_from_the_old_entry() {
    let root = cache();
    let Some(plant) = common::packaged("auv_plant") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("unit.fmu");
    renamed_copy(&plant, "first_name", &path);
    let first = Fmu::open(&path).unwrap();
    assert_eq!(usable(&first), "first_name");
    // The same path, rewritten: other bytes, so another key.
    renamed_copy(&plant, "second_name", &path);
    let second = Fmu::open(&path).unwrap();
    assert_eq!(usable(&second), "second_name");
    assert_eq!(usable(&first), "first_name");
    let key1 = runner::content_key(&std::fs::read(dir.path().join("unit.fmu")).unwrap());
    assert!(entries(root).contains(&key1));
}

#[test]
fn concurrent_opens_agree_and_share_one_entry() {
    let root = cache();
    let Some(plant) = common::packaged("auv_plant") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("unit.fmu");
    renamed_copy(&plant, "concurrent", &path);
    let key = runner::content_key(&std::fs::read(&path).unwrap());
    let opened: Vec<Fmu> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|_| s.spawn(|| Fmu::open(&path).unwrap()))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for fmu in &opened {
        assert_eq!(usable(fmu), "concurrent");
    }
    assert!(entries(root).contains(&key));
    // No staging directory is left behind by the losers of the race. The other tests of this
    // binary share the root and may be extracting their own archives right now, so a staging
    // directory counts only if it holds this test's unit (its renamed model description).
    let ours = |name: &String| {
        std::fs::read_to_string(root.join(name).join("modelDescription.xml"))
            .is_ok_and(|xml| xml.contains("modelName=\"concurrent\""))
    };
    let left: Vec<String> = entries(root)
        .into_iter()
        .filter(|n| n.starts_with('.') && ours(n))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn a_damaged_entry_is_extracted_again() {
    let root = cache();
    let Some(plant) = common::packaged("auv_plant") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("unit.fmu");
    renamed_copy(&plant, "damaged", &path);
    drop(Fmu::open(&path).unwrap());
    let key = runner::content_key(&std::fs::read(&path).unwrap());
    let binary = root.join(&key).join("binaries/linux64/auv_plant.so");
    let full = std::fs::metadata(&binary).unwrap().len();
    // Cut the binary short (a partial copy): the open detects it and extracts again.
    std::fs::OpenOptions::new()
        .write(true)
        .open(&binary)
        .unwrap()
        .set_len(full / 2)
        .unwrap();
    let fmu = Fmu::open(&path).unwrap();
    assert_eq!(std::fs::metadata(&binary).unwrap().len(), full);
    assert_eq!(usable(&fmu), "damaged");
}
