//! The study pipeline: study-file errors, the sample table's determinism and statistics, the
//! metrics format, and a handful of short runs through the packaged FMUs against the pure-Rust
//! loop (`cargo xtask fmu` first).

mod common;

use std::path::PathBuf;

use common::fmus;
use study::engine::{run_all, run_one, EngineKind, Progress};
use study::metrics::{self, Accumulator, MetricsRow};
use study::sample::{generate, generate_cases, SampleTable};
use study::summary::{percentile, percentiles};
use study::Study;

const BASE: &str = r#"
name = "t"
cases = 4
seed = 3
duration = 20.0
metrics_from = 5.0
controllers = ["AC", "PID", "extended"]
"#;

fn with(extra: &str) -> String {
    format!("{BASE}\n{extra}")
}

fn err_field(text: &str) -> String {
    let e = Study::from_toml_str(text).expect_err("should be rejected");
    assert!(!e.message.is_empty());
    e.field
}

#[test]
fn bad_study_files_name_the_field() {
    let cases: Vec<(String, &str)> = vec![
        (BASE.replace("cases = 4", "cases = 0"), "cases"),
        (BASE.replace("duration = 20.0", "duration = 20.01"), "duration"),
        (BASE.replace("metrics_from = 5.0", "metrics_from = 30.0"), "metrics_from"),
        (BASE.replace("\"PID\"", "\"LQR\""), "controllers[1]"),
        (BASE.replace("\"PID\"", "\"AC\""), "controllers[1]"),
        (with("[perturbation]\nrelative = 1.2\nindependent = [\"X_uu\"]"), "perturbation.relative"),
        (
            with("[perturbation]\nrelative = 0.4\ndistribution = \"normal\"\nindependent = [\"X_uu\"]"),
            "perturbation.relative",
        ),
        (with("[perturbation]\nrelative = 0.2\nindependent = [\"X_uuu\"]"), "perturbation.independent[0]"),
        (with("[perturbation]\nrelative = 0.2\nindependent = [\"x_b\"]"), "perturbation.independent"),
        (
            with("[perturbation]\nrelative = 0.2\nindependent = [\"X_uu\"]\n[[perturbation.group]]\nname = \"g\"\ncoefficients = [\"damping\"]\ncorrelation = 0.5"),
            "perturbation.group[0] (`g`)",
        ),
        (
            with("[perturbation]\nrelative = 0.2\nindependent = [\"Y_rdot\"]\n[[perturbation.group]]\nname = \"g\"\ncoefficients = [\"N_vdot\"]\ncorrelation = 0.5"),
            "perturbation.group[0] (`g`)",
        ),
        (
            with("[perturbation]\nrelative = 0.2\n[[perturbation.group]]\nname = \"g\"\ncoefficients = [\"lift\"]\ncorrelation = 1.5"),
            "perturbation.group[0].correlation",
        ),
        (with("[current]\nspeed = [0.3, 0.1]"), "current.speed"),
        (with("[current]\nspeed = 3.0"), "current.speed"),
        (with("[noise]\nscales = []\nposition = 0.1\nattitude_deg = 0.5\nvelocity = 0.02\nrate_deg = 0.2"), "noise.scales"),
        (with("[noise]\nscales = [1.0]\nposition = -0.1\nattitude_deg = 0.5\nvelocity = 0.02\nrate_deg = 0.2"), "noise.position"),
        (with("[controller_model]\nerror = 0.95\npattern = 3"), "controller_model.error"),
        (with("[controller_model]\nerror = 0.2\npattern = \"random\""), "controller_model.pattern"),
        (with("[controller_model]\nerror = 0.2\npattern = 0"), "controller_model.pattern"),
    ];
    for (text, field) in cases {
        assert_eq!(err_field(&text), field, "{text}");
    }
    // Unknown keys and wrong types: toml's message names the key.
    let e = Study::from_toml_str(&with("[current]\nspeeed = 0.1")).unwrap_err();
    assert!(e.message.contains("speeed"), "{e}");
    let e = Study::from_toml_str(&BASE.replace("cases = 4", "cases = \"many\"")).unwrap_err();
    assert!(e.message.contains("cases"), "{e}");
}

#[test]
fn the_controller_model_error_reaches_every_run_and_round_trips() {
    for (spec, expected) in [
        ("", (0.0, 0)),
        ("[controller_model]\nerror = -0.3", (-0.3, 0)),
        (
            "[controller_model]\nerror = 0.2\npattern = \"uniform\"",
            (0.2, 0),
        ),
        ("[controller_model]\nerror = 0.5\npattern = 7", (0.5, 7)),
    ] {
        let plan = Study::from_toml_str(&with(spec)).unwrap();
        let table = generate(&plan).unwrap();
        assert!(table
            .runs
            .iter()
            .all(|r| (r.model_error, r.model_error_pattern.to_integer()) == expected));
        let back = SampleTable::from_csv(&table.to_csv()).unwrap();
        assert_eq!(back.runs, table.runs);
    }
}

#[test]
fn the_example_studies_are_valid() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../studies");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            let plan = Study::from_toml_file(&p).unwrap_or_else(|e| panic!("{e}"));
            generate_cases(&plan, 20).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            n += 1;
        }
    }
    assert!(n >= 1);
}

const FULL: &str = r#"
[perturbation]
relative = 0.2
independent = ["damping", "lift", "Y_rdot"]
[[perturbation.group]]
name = "fins"
coefficients = ["control"]
correlation = 0.9
[[perturbation.group]]
name = "heave"
coefficients = ["Z_wdot", "Z_qdot"]
correlation = 0.0
distribution = "normal"
relative = 0.1
[current]
speed = [0.1, 0.3]
toward_deg = [90.0, 180.0]
[noise]
scales = [0.0, 0.5, 1.0]
position = 0.1
attitude_deg = 0.5
velocity = 0.02
rate_deg = 0.2
"#;

#[test]
fn the_table_is_deterministic_ranged_and_round_trips() {
    let plan = Study::from_toml_str(&with(FULL)).unwrap();
    let a = generate(&plan).unwrap();
    assert_eq!(a, generate(&plan).unwrap());
    assert_eq!(a.runs.len(), 12);
    // More cases: the first ones are unchanged.
    let big = generate_cases(&plan, 50).unwrap();
    assert_eq!(&big.runs[..12], &a.runs[..]);
    // Another seed: other values.
    let mut other = plan.clone();
    other.study.seed = 4;
    assert_ne!(generate(&other).unwrap().runs[0].plant, a.runs[0].plant);
    // CSV round trip is exact.
    let back = SampleTable::from_csv(&big.to_csv()).unwrap();
    assert_eq!(back, big);
    let nominal = model::vehicle::REMUS100_VALUES;
    let idx = |n: &str| model::PARAMETERS.iter().position(|p| p.name == n).unwrap();
    for r in &big.runs {
        // Every controller of a case flies the same plant, current and noise.
        let first = &big.runs[r.case * 3];
        assert_eq!(
            (&r.plant, r.current, r.noise),
            (&first.plant, first.current, first.noise)
        );
        assert!((0.1..=0.3).contains(&r.current_speed));
        assert!((90.0..=180.0).contains(&r.current_toward_deg));
        assert!(
            r.current[0] <= 1e-12 && r.current[1] >= -1e-12,
            "{:?}",
            r.current
        );
        assert!([0.0, 0.5, 1.0].contains(&r.noise_scale));
        let v = |n: &str| r.plant.iter().find(|(i, _)| *i == idx(n)).unwrap().1;
        // Tied partners follow.
        assert_eq!(v("Y_rdot"), v("N_vdot"));
        assert_eq!(v("Z_qdot"), v("M_wdot"));
        for &(i, value) in &r.plant {
            let rel = value / nominal[i] - 1.0;
            let bound = if ["Z_wdot", "Z_qdot", "M_wdot"].contains(&model::PARAMETERS[i].name) {
                0.3 + 1e-12 // normal σ = 10 %, truncated at 3σ
            } else {
                0.2 + 1e-12
            };
            assert!(rel.abs() <= bound, "{} {rel}", model::PARAMETERS[i].name);
        }
        r.plant_params().unwrap();
    }
}

fn corr(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

#[test]
fn groups_are_correlated_and_independents_are_not() {
    let text = with(
        "[perturbation]\nrelative = 0.2\nindependent = [\"X_uu\", \"Y_vv\"]\n[[perturbation.group]]\nname = \"fins\"\ncoefficients = [\"Y_uudr\", \"Z_uuds\"]\ncorrelation = 0.9\n",
    )
    .replace("controllers = [\"AC\", \"PID\", \"extended\"]", "controllers = [\"PID\"]");
    let plan = Study::from_toml_str(&text).unwrap();
    let t = generate_cases(&plan, 4000).unwrap();
    let nominal = model::vehicle::REMUS100_VALUES;
    let rel = |name: &str| -> Vec<f64> {
        let i = model::PARAMETERS
            .iter()
            .position(|p| p.name == name)
            .unwrap();
        t.runs
            .iter()
            .map(|r| r.plant.iter().find(|(j, _)| *j == i).unwrap().1 / nominal[i] - 1.0)
            .collect()
    };
    let (x, y, f1, f2) = (rel("X_uu"), rel("Y_vv"), rel("Y_uudr"), rel("Z_uuds"));
    assert!(corr(&x, &y).abs() < 0.05, "{}", corr(&x, &y));
    // Gaussian copula: Pearson correlation of the uniforms = (6/π) asin(ρ/2) = 0.891 for 0.9.
    let c = corr(&f1, &f2);
    assert!((c - 0.891).abs() < 0.02, "{c}");
    // Uniform: mean 0, variance relative²/3.
    let m = x.iter().sum::<f64>() / x.len() as f64;
    let v = x.iter().map(|e| (e - m).powi(2)).sum::<f64>() / x.len() as f64;
    assert!(m.abs() < 0.01 && (v - 0.04 / 3.0).abs() < 0.001, "{m} {v}");
}

#[test]
fn metrics_accumulate_and_round_trip() {
    let mut acc = Accumulator::new(1.0, 0.2);
    acc.push(0.0, 100.0, 100.0, 100.0, 0.3, 0.0); // before metrics_from: ignored
    acc.push(1.0, 3.0, 0.0, 4.0, 0.2, 0.0); // fin at the limit
    acc.push(2.0, -3.0, 0.0, -4.0, 0.0, -0.1);
    let m = acc.finish(None, 10.0);
    assert_eq!(m.samples, 2);
    assert_eq!(
        (m.rms_3d, m.max_3d, m.along_max, m.vertical_mean),
        (5.0, 5.0, 3.0, 0.0)
    );
    assert_eq!(m.fin_saturation, 0.5);
    assert!(!m.failed);
    assert_eq!(acc.finish(None, 4.0).failure_kind, "lost_path");
    let e = acc.finish(Some("doStep failed, \"badly\"\nat t = 2".into()), 10.0);
    assert_eq!(e.failure_kind, "error");
    let rows = vec![
        MetricsRow {
            run: 0,
            case: 0,
            law: "AC".into(),
            engine: "fmu".into(),
            metrics: m,
        },
        MetricsRow {
            run: 1,
            case: 0,
            law: "PID".into(),
            engine: "rust".into(),
            metrics: Accumulator::new(0.0, 0.2).finish(Some("x, y".into()), 10.0),
        },
    ];
    let back = metrics::from_csv(&metrics::to_csv(&rows)).unwrap();
    assert_eq!(back[0], rows[0]);
    assert_eq!(back[1].metrics.failure, "x, y");
    assert!(back[1].metrics.rms_3d.is_nan());
}

#[test]
fn percentiles_interpolate_and_rank_unfinished_runs_last() {
    let v = [1.0, 2.0, 3.0, 4.0, 5.0];
    assert_eq!(percentile(&v, 50.0), 3.0);
    assert_eq!(percentile(&v, 5.0), 1.2);
    assert_eq!(percentile(&v, 100.0), 5.0);
    let p = percentiles([1.0, f64::INFINITY, 2.0].into_iter());
    assert_eq!((p.p50, p.max), (2.0, f64::INFINITY));
}

#[test]
fn fmu_engine_equals_the_rust_loop_on_a_few_short_runs() {
    let plan = Study::from_toml_str(&with(
        "[perturbation]\nrelative = 0.3\nindependent = [\"hydrodynamic\"]\n[current]\nspeed = [0.0, 0.3]\n[noise]\nscales = [0.0, 1.0]\nposition = 0.1\nattitude_deg = 0.5\nvelocity = 0.02\nrate_deg = 0.2\n",
    ))
    .unwrap();
    let mut plan = plan;
    plan.study.seed = 4; // clean and noisy cases among the first four
    let table = generate_cases(&plan, 4).unwrap();
    let opened = fmus().open().unwrap();
    let quiet = Progress::new(table.runs.len(), "test", true);
    let fmu = run_all(&table.runs, EngineKind::Fmu, Some(&opened), 2, &quiet).unwrap();
    let one = run_all(&table.runs, EngineKind::Fmu, Some(&opened), 1, &quiet).unwrap();
    let rust = run_all(&table.runs, EngineKind::Rust, None, 2, &quiet).unwrap();
    let mut noisy = 0;
    for ((r, (a, b)), c) in table.runs.iter().zip(fmu.iter().zip(&rust)).zip(&one) {
        // Thread count changes nothing.
        assert_eq!(a.metrics, c.metrics);
        // Noisy rows too fly through the FMUs (with the sensor unit).
        noisy += r.sensor_noise().is_some() as usize;
        assert_eq!(a.engine, "fmu");
        assert_eq!(b.engine, "rust");
        assert!(!a.metrics.failed, "{:?}", a.metrics);
        for (x, y) in [
            (a.metrics.rms_3d, b.metrics.rms_3d),
            (a.metrics.max_3d, b.metrics.max_3d),
            (a.metrics.along_rms, b.metrics.along_rms),
            (a.metrics.cross_rms, b.metrics.cross_rms),
            (a.metrics.vertical_rms, b.metrics.vertical_rms),
            (a.metrics.vertical_mean, b.metrics.vertical_mean),
            (a.metrics.fin_saturation, b.metrics.fin_saturation),
        ] {
            // The same numbers: the FMUs and the pure-Rust loop agree bit for bit.
            assert_eq!(x.to_bits(), y.to_bits(), "run {}: {x} vs {y}", r.run);
        }
        assert_eq!(a.metrics.samples, 751);
    }
    assert!(noisy > 0 && noisy < table.runs.len());
    // A trace for the plots.
    let t = run_one(&table.runs[0], EngineKind::Fmu, Some(&opened), true)
        .unwrap()
        .trace
        .unwrap();
    assert_eq!(t.time.len(), 201);
}

const STRUCTURE: &str = r#"
[perturbation]
relative = 0.2
independent = ["damping"]
[structure]
factors = { control = [0.5, 1.5], buoyancy = [0.977, 1.0] }
fin_time_constant = [0.05, 0.3]
thruster_time_constant = 0.2
propeller_kj = [-0.1, 0.0]
propeller_model = 1
max_thrust = 30.0
"#;

/// `[structure]`: each knob in its range, one factor for a whole set, the same plant for every
/// controller of a case, the rest of the table unchanged by the section, the CSV round trip
/// exact, and the scenario carrying the values to the units.
#[test]
fn structural_knobs_are_drawn_in_their_ranges_and_reach_the_scenario() {
    let plan = Study::from_toml_str(&with(STRUCTURE)).unwrap();
    let table = generate_cases(&plan, 40).unwrap();
    let without =
        Study::from_toml_str(&with(&STRUCTURE[..STRUCTURE.find("[structure]").unwrap()])).unwrap();
    let plain = generate_cases(&without, 40).unwrap();
    let idx = |n: &str| model::PARAMETERS.iter().position(|p| p.name == n).unwrap();
    let nominal = model::vehicle::REMUS100_VALUES;
    let mut lags = Vec::new();
    for (r, p) in table.runs.iter().zip(&plain.runs) {
        // The perturbation draws are those of the table without the section.
        assert_eq!(r.plant[..p.plant.len()], p.plant[..]);
        let factor =
            |n: &str| r.plant.iter().find(|(i, _)| *i == idx(n)).unwrap().1 / nominal[idx(n)];
        let fin = factor("Y_uudr");
        assert!((0.5..=1.5).contains(&fin));
        for n in ["Z_uuds", "M_uuds", "N_uudr"] {
            assert!(
                (factor(n) - fin).abs() < 1e-12,
                "{n}: one factor for the set"
            );
        }
        assert!((0.977..=1.0).contains(&factor("buoyancy")));
        let a = &r.actuators;
        assert!((0.05..=0.3).contains(&a.fin_time_constant));
        assert_eq!(a.thruster_time_constant, 0.2);
        assert!((-0.1..=0.0).contains(&a.propeller_kj));
        assert_eq!(
            a.propeller_model,
            model::actuators::PropellerModel::ThrustCommand
        );
        assert_eq!(r.max_thrust, 30.0);
        let first = &table.runs[r.case * 3];
        assert_eq!((&r.plant, r.actuators), (&first.plant, first.actuators));
        let sc = r.scenario();
        assert_eq!(sc.actuators, r.actuators);
        assert_eq!(sc.controller_params().limits.max_thrust, 30.0);
        lags.push(a.fin_time_constant);
    }
    lags.dedup();
    assert!(lags.len() > 10, "the lag is drawn per case");
    assert_eq!(SampleTable::from_csv(&table.to_csv()).unwrap(), table);
    // A knob already perturbed, or a shaft-speed propeller, is refused with the field named.
    assert_eq!(
        err_field(&with("[perturbation]\nrelative = 0.1\nindependent = [\"X_uu\"]\n[structure]\nfactors = { X_uu = [1.0, 3.0] }")),
        "structure.factors.X_uu"
    );
    assert_eq!(
        err_field(&with("[structure]\npropeller_model = 2")),
        "structure.propeller_model"
    );
    assert_eq!(
        err_field(&with("[structure]\nfin_time_constant = [-0.1, 0.2]")),
        "structure.fin_time_constant"
    );
}

#[test]
fn warm_started_runs_give_the_metrics_of_fresh_instances_bit_for_bit() {
    let mut plan = Study::from_toml_str(&with(
        "[perturbation]\nrelative = 0.3\nindependent = [\"hydrodynamic\"]\n[noise]\nscales = [0.0, 1.0]\nposition = 0.1\nattitude_deg = 0.5\nvelocity = 0.02\nrate_deg = 0.2\n",
    ))
    .unwrap();
    plan.study.seed = 4;
    let table = generate_cases(&plan, 6).unwrap();
    let cold = fmus().open().unwrap();
    let warm = cold.clone().with_warm_starts();
    let store = warm.warm_starts.clone().unwrap();
    let quiet = Progress::new(table.runs.len(), "test", true);
    let fresh = run_all(&table.runs, EngineKind::Fmu, Some(&cold), 2, &quiet).unwrap();
    // Twice: the second pass finds every keyed unit's state stored by the first.
    let first = run_all(&table.runs, EngineKind::Fmu, Some(&warm), 2, &quiet).unwrap();
    let stored = store.initialized();
    let restored_before = store.restored();
    let second = run_all(&table.runs, EngineKind::Fmu, Some(&warm), 2, &quiet).unwrap();
    assert!(stored > 0, "no unit was keyed");
    assert!(
        store.restored() - restored_before >= table.runs.len(),
        "the second pass restored {} units for {} runs",
        store.restored() - restored_before,
        table.runs.len()
    );
    for ((r, a), (b, c)) in table.runs.iter().zip(&fresh).zip(first.iter().zip(&second)) {
        assert!(!a.metrics.failed, "{:?}", a.metrics);
        // RunMetrics compares every field (f64 by value; none is NaN for a finished run).
        assert_eq!(a.metrics, b.metrics, "run {}", r.run);
        assert_eq!(a.metrics, c.metrics, "run {}", r.run);
        assert_eq!(
            a.metrics.rms_3d.to_bits(),
            c.metrics.rms_3d.to_bits(),
            "run {}",
            r.run
        );
    }
}
