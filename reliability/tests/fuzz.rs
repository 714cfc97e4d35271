//! A short bounded fuzz pass (see `reliability::fuzz`), run in a child process so that a crash
//! or a hang of a unit is reported (with its seed and sequence) instead of killing the test
//! runner. The long run: `cargo xtask reliability --fuzz-seconds N`.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use reliability::abi::{Unpacked, UNPACKED_DIR_ENV};
use reliability::fuzz::{self, ChildOutcome, Stats};
use reliability::fuzz3;

const CHILD: &str = "RELIABILITY_FUZZ_CHILD";

/// In the child: run the sequences named by the environment, print the result lines.
#[test]
fn fuzz_child() {
    let Ok(spec) = std::env::var(CHILD) else {
        return; // only does something when re-executed by `bounded_fuzz_pass`
    };
    let mut parts = spec.split(':');
    let (seed, sequences, version) = (
        parts.next().expect("seed").parse().unwrap(),
        parts.next().expect("sequences").parse().unwrap(),
        parts.next().expect("version"),
    );
    let stats = if version == "3" {
        fuzz3::run(seed, sequences, true)
    } else {
        fuzz::run(seed, sequences, true)
    };
    for v in &stats.violations {
        println!("FUZZ-VIOLATION {v}");
    }
    println!("{}", stats.result_line());
}

#[test]
fn bounded_fuzz_pass() {
    bounded_pass(2, 2_000);
}

#[test]
fn bounded_fuzz_pass_fmi3() {
    bounded_pass(3, 1_000);
}

/// Sequences where `cargo xtask reliability` once found a violation, flown again up to and
/// including the sequence that showed it: (FMI version, seed, sequences).
const FOUND: [(u32, u64, u64); 1] = [
    // Law 4's Gram matrix overflowed on an absurd but finite state, so that the controller's
    // `gram_smallest_eigenvalue` was infinite after an OK step (seed 1069, sequence 521).
    (3, 1069, 522),
];

#[test]
fn sequences_that_once_found_a_violation_find_none() {
    for (version, seed, sequences) in FOUND {
        pass(version, seed, sequences);
    }
}

/// `sequences` sequences through FMI `version` in a child process.
fn bounded_pass(version: u32, sequences: u64) {
    let seed: u64 = std::env::var("RELIABILITY_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_261_213);
    pass(version, seed, sequences);
}

/// The children of a fuzz run read the units unpacked once by the parent: the same statuses
/// call for call as children that inflate the archives themselves, and what they load is the
/// unpacked file (a library swapped there is what runs), which is removed with the guard.
#[test]
fn children_read_the_units_unpacked_once() {
    for (version, fmi3) in [(2, false), (3, true)] {
        let (seed, sequences) = (4_242, 60);
        let own = Stats::parse(&child(version, seed, sequences, None).stdout).unwrap();
        let unpacked = Unpacked::units(fmi3).unwrap();
        let dir = unpacked.dir().to_path_buf();
        let shared = Stats::parse(&child(version, seed, sequences, Some(&dir)).stdout).unwrap();
        assert_eq!(shared.result_line(), own.result_line());
        assert!(shared.executions > 10 * sequences && shared.violations.is_empty());
        // The plant's library replaced by the sensor unit's in the unpacked directory: the
        // child loads that one (the plant's symbols are missing), so it cannot fuzz normally.
        let (plant, sensors) = if fmi3 {
            (
                "auv_plant-fmi3.fmu/binaries/x86_64-linux/auv_plant.so",
                "auv_sensors-fmi3.fmu/binaries/x86_64-linux/auv_sensors.so",
            )
        } else {
            (
                "auv_plant.fmu/binaries/linux64/auv_plant.so",
                "auv_sensors.fmu/binaries/linux64/auv_sensors.so",
            )
        };
        std::fs::copy(dir.join(sensors), dir.join(plant)).unwrap();
        let swapped = child(version, seed, sequences, Some(&dir));
        assert!(
            swapped.code != Some(0)
                || Stats::parse(&swapped.stdout).map(|s| s.result_line())
                    != Some(own.result_line()),
            "a swapped library in the unpacked directory changed nothing"
        );
        drop(unpacked);
        assert!(!dir.exists(), "{} left behind", dir.display());
    }
}

/// A child running `sequences` sequences from `seed` through FMI `version`, with the units
/// unpacked in `unpacked` if given.
fn child(version: u32, seed: u64, sequences: u64, unpacked: Option<&Path>) -> ChildOutcome {
    let mut cmd = Command::new(std::env::current_exe().unwrap());
    cmd.args(["fuzz_child", "--exact", "--nocapture", "--test-threads=1"])
        .env(CHILD, format!("{seed}:{sequences}:{version}"));
    match unpacked {
        Some(dir) => cmd.env(UNPACKED_DIR_ENV, dir),
        None => cmd.env_remove(UNPACKED_DIR_ENV),
    };
    fuzz::spawn_child(cmd, Duration::from_secs(120)).unwrap()
}

/// `sequences` sequences from `seed` through FMI `version` in a child process: no violation.
fn pass(version: u32, seed: u64, sequences: u64) {
    let out = child(version, seed, sequences, None);
    assert!(
        !out.timed_out && out.code == Some(0),
        "the fuzz child died (code {:?}, signal {:?}, timed out {}) in {:?}\n{}",
        out.code,
        out.signal,
        out.timed_out,
        out.last_sequence(),
        out.stderr
            .lines()
            .rev()
            .take(20)
            .collect::<Vec<_>>()
            .join("\n")
    );
    let stats = Stats::parse(&out.stdout)
        .unwrap_or_else(|| panic!("no FUZZ-RESULT line:\n{}\n{}", out.stdout, out.stderr));
    println!("{}", stats.result_line());
    assert_eq!(stats.sequences, sequences);
    assert!(stats.executions > 10 * sequences, "{}", stats.executions);
    assert!(
        stats.violations.is_empty(),
        "{} violations:\n{}",
        stats.violations.len(),
        stats.violations.join("\n")
    );
}

/// The fuzzer's waypoint strings are written as `f64`'s `Display` writes them (so a seed's
/// sequences are what they were): over the three ranges it draws from, every binade, integers
/// and the special values.
#[test]
fn waypoint_numbers_are_written_as_display_writes_them() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut digits = ryu::Buffer::new();
    let mut check = |x: f64| {
        let mut ours = String::new();
        fuzz::push_display(&mut ours, x, &mut digits);
        assert_eq!(ours, format!("{x}"), "{x:e} ({:#x})", x.to_bits());
    };
    for _ in 0..300_000 {
        check(f64::from(rng.gen_range(0..20)) * rng.gen_range(1.0..80.0));
        check(rng.gen_range(-50.0..50.0));
        check(rng.gen_range(0.0..30.0));
        check(f64::from_bits(rng.gen()));
        check(rng.gen_range(-1e6..1e6_f64).round());
    }
    for e in -1074..1024 {
        let x = 2f64.powi(e);
        for y in [x, -x, x * 1.1, x.next_up(), x.next_down()] {
            check(y);
        }
    }
    for x in [
        0.0,
        -0.0,
        1e-5,
        9.999e-6,
        1e16,
        1e15,
        123456789012345680.0,
        f64::MAX,
        f64::MIN_POSITIVE,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ] {
        check(x);
    }
}
