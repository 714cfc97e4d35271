//! Concurrency and resources through the C ABI (see `reliability::resources`). The long
//! version (100,000 cycles, valgrind) is `cargo xtask reliability`.

use reliability::resources;

#[test]
fn instances_on_threads_equal_one_at_a_time() {
    let r = resources::concurrency(32, 8, 500);
    println!("{r:?}");
    assert_eq!(r.instances, 64);
    assert_eq!(r.differing_pairs, 0, "{r:?}");
    assert!(r.churn_cycles > 0);
}

#[test]
fn fmi3_instances_on_threads_equal_one_at_a_time() {
    let r = resources::concurrency_of(reliability::master::Version::Fmi3, 32, 8, 500);
    println!("{r:?}");
    assert_eq!(r.instances, 64);
    assert_eq!(r.differing_pairs, 0, "{r:?}");
    assert!(r.churn_cycles > 0);
}

/// Own test binary section: RSS is per process, and the other test of this file may run in
/// parallel, so this one measures in a child process.
#[test]
fn instantiate_free_cycles_keep_memory_flat() {
    if std::env::var_os("RELIABILITY_CYCLES_CHILD").is_some() {
        let r = resources::cycles(500, 5_000);
        println!(
            "CYCLES {} {} {} {}",
            r.cycles, r.rss_before_kb, r.rss_after_kb, r.seconds
        );
        return;
    }
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "instantiate_free_cycles_keep_memory_flat",
            "--exact",
            "--nocapture",
        ])
        .env("RELIABILITY_CYCLES_CHILD", "1")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = text
        .lines()
        .find_map(|l| l.find("CYCLES ").map(|k| &l[k + 7..]))
        .expect("CYCLES line");
    let v: Vec<f64> = line
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    let growth = v[2] - v[1];
    println!(
        "5,000 cycles of both units: RSS {} kB -> {} kB ({growth:+} kB) in {:.1} s",
        v[1], v[2], v[3]
    );
    assert!(growth < 1024.0, "RSS grew by {growth} kB over 5,000 cycles");
}
