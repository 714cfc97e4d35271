//! E1 and E2 with `--quick` missions (150 s): properties of the runs, and what was written.

use std::path::{Path, PathBuf};

use control::Law;
use experiments::{run_experiments, rust_engine, Options, QUICK_DURATION};

fn out_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("experiments-quick");
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn position_rms(r: &experiments::ExperimentResult, law: Law) -> f64 {
    r.run(law)
        .and_then(|run| run.metrics())
        .unwrap_or_else(|| panic!("{}: no {} run", r.experiment.name, law.short_name()))
        .position
        .rms
}

#[test]
fn quick_e1_e2() {
    let out = out_dir();
    let options = Options {
        out: out.clone(),
        quick: true,
        results_md: Some(out.join("RESULTS.md")),
        only: vec!["e1".into(), "e2".into()],
        command: "cargo test -p experiments".into(),
        csv_every: experiments::DEFAULT_CSV_EVERY,
        mixed_seeds: 2,
    };
    let start = std::time::Instant::now();
    let report = run_experiments(&rust_engine, &options).expect("experiments run");
    eprintln!(
        "E1 + E2 quick: {:.1} s (missions {:.1} s, outputs {:.1} s)",
        start.elapsed().as_secs_f64(),
        report.mission_time.as_secs_f64(),
        report.output_time.as_secs_f64()
    );
    assert!(report.problems.is_empty(), "{:?}", report.problems);
    assert_eq!(report.results.len(), 7, "E1 and six E2 cases");

    // Properties, not rankings (who wins is a finding, in RESULTS.md): every law finishes
    // every case, and the model error reaches the commands of every model-based law (the
    // degeneracy of a uniformly scaled model, whose error cancelled in B_a⁻¹ τ_a, is gone).
    let e1 = &report.results[0];
    assert_eq!(e1.experiment.name, "e1_nominal");
    for r in &report.results {
        for &law in Law::ALL {
            assert!(
                position_rms(r, law).is_finite(),
                "{} {law}",
                r.experiment.name
            );
        }
    }
    for r in &report.results[1..] {
        assert_eq!(r.experiment.group, "E2");
        for &law in Law::ALL.iter().filter(|l| l.is_model_based()) {
            let (a, b) = (position_rms(e1, law), position_rms(r, law));
            assert!(
                (a - b).abs() > 1e-4 * a,
                "{} {law}: {b} m, identical to E1's {a} m",
                r.experiment.name
            );
        }
    }
    assert_eq!(
        report.mixed.len(),
        experiments::E2_MIXED_LEVELS.len() * Law::ALL.len()
    );
    assert!(report.mixed.iter().all(|m| m.runs.len() == 2));

    // CSV files: header and one row per written sample (0, 5h, …, duration).
    let samples = (QUICK_DURATION / 0.02).round() as usize + 1;
    let rows = samples.div_ceil(experiments::DEFAULT_CSV_EVERY);
    for r in &report.results {
        for law in Law::ALL {
            let path = out
                .join(&r.experiment.name)
                .join(format!("{}.csv", law.file_stem()));
            let text = std::fs::read_to_string(&path).expect("csv exists");
            let mut lines = text.lines();
            assert_eq!(lines.next(), Some(experiments::csv::HEADER));
            let data: Vec<&str> = lines.collect();
            assert_eq!(data.len(), rows, "{}", path.display());
            let cols = experiments::csv::columns();
            assert!(data.iter().all(|l| l.split(',').count() == cols));
            let last_time: f64 = data[rows - 1].split(',').next().unwrap().parse().unwrap();
            assert!(
                (last_time - QUICK_DURATION).abs() < 1e-9,
                "{}",
                path.display()
            );
        }
    }

    // Plots: valid PNG signature and not trivially small.
    for r in &report.results {
        for kind in experiments::plots::PLOTS {
            let path = out.join(&r.experiment.name).join(kind.file);
            let bytes = std::fs::read(&path).expect("png exists");
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
            assert!(
                bytes.len() > 10_000,
                "{}: {} bytes",
                path.display(),
                bytes.len()
            );
        }
    }
    let summary = std::fs::read(out.join("e2_model_error_summary.png")).expect("summary plot");
    assert!(summary.len() > 10_000);

    // The tables.
    let md = std::fs::read_to_string(out.join("results.md")).unwrap();
    assert!(md.contains("cargo test -p experiments"));
    assert!(md.contains("AC vs PID:"));
    assert!(md.contains("](e1_nominal/position_errors.png)"));
    let root_md = std::fs::read_to_string(out.join("RESULTS.md")).unwrap();
    assert_eq!(root_md, md, "same directory, same links");
}
