//! `scenario = "mss_remus100"`: a study of E6, MSS's REMUS 100 mission in its time-varying
//! current, with the current's start drawn per case, flown the same by both local engines
//! (`cargo xtask fmu` first for the packaged units).

mod common;

use common::fmus;
use control::Law;
use study::engine::{run_all, EngineKind, Progress};
use study::sample::{generate, generate_cases, SampleTable, SCENARIO_COLUMN};
use study::spec::ScenarioName;
use study::Study;

const MSS: &str = r#"
name = "mss"
cases = 3
seed = 7
duration = 40.0
metrics_from = 5.0
lost_path = 50.0
controllers = ["ALOS", "extended"]
scenario = "mss_remus100"

[current]
speed = [0.2, 0.6]
toward_deg = [120.0, 180.0]
"#;

fn err_field(text: &str) -> String {
    Study::from_toml_str(text)
        .expect_err("should be rejected")
        .field
}

#[test]
fn the_scenario_knob_is_checked_and_alos_is_a_controller() {
    let plan = Study::from_toml_str(MSS).unwrap();
    assert_eq!(plan.laws, vec![Law::Alos, Law::Extended]);
    assert_eq!(plan.study.scenario, ScenarioName::MssRemus100);
    // The default is the paper's mission.
    let paper = Study::from_toml_str(&MSS.replace("scenario = \"mss_remus100\"\n", "")).unwrap();
    assert_eq!(paper.study.scenario, ScenarioName::Paper);
    assert_eq!(
        err_field(&MSS.replace("\"mss_remus100\"", "\"mss\"")),
        "file"
    );
    // The current grows by 1.3: a start of 1.6 m/s would reach 2.08 m/s.
    assert_eq!(
        err_field(&MSS.replace("[0.2, 0.6]", "[0.2, 1.6]")),
        "current.speed"
    );
    Study::from_toml_str(&MSS.replace("[0.2, 0.6]", "[0.2, 1.5]")).unwrap();
    let noisy = format!(
        "{MSS}\n[noise]\nscales = [1.0]\nposition = 0.1\nattitude_deg = 0.5\nvelocity = 0.02\nrate_deg = 0.2\n"
    );
    assert_eq!(err_field(&noisy), "noise");
}

#[test]
fn every_run_flies_e6_from_its_drawn_current_and_the_table_round_trips() {
    let plan = Study::from_toml_str(MSS).unwrap();
    let table = generate(&plan).unwrap();
    assert_eq!(table.runs.len(), 6);
    assert_eq!(table.header().last().unwrap(), SCENARIO_COLUMN);
    let csv = table.to_csv();
    assert_eq!(SampleTable::from_csv(&csv).unwrap(), table);
    let e6 = scenario::Scenario::mss_remus100();
    for r in &table.runs {
        assert!((0.2..=0.6).contains(&r.current_speed));
        assert!((120.0..=180.0).contains(&r.current_toward_deg));
        let s = r.scenario();
        assert_eq!(s.law, r.law);
        assert_eq!(s.duration, 40.0);
        assert_eq!(
            (&s.mission, s.initial_state),
            (&e6.mission, e6.initial_state)
        );
        let profile = s
            .current_profile
            .as_ref()
            .expect("E6's current is a profile");
        assert_eq!(s.current, profile.at(0.0));
        assert_eq!(r.current, s.current);
        // Its start is the draw; it turns by 10 degrees and grows by 1.3 later on.
        let (start, end) = (profile.at(0.0), profile.at(scenario::mss::DURATION));
        let speed = |c: [f64; 3]| c[0].hypot(c[1]);
        let toward = |c: [f64; 3]| c[1].atan2(c[0]).to_degrees();
        assert!((speed(start) - r.current_speed).abs() < 1e-12);
        assert!((toward(start) - r.current_toward_deg).abs() < 1e-9);
        assert!((speed(end) - 1.3 * r.current_speed).abs() < 1e-12);
        assert!((toward(end) - r.current_toward_deg - 10.0).abs() < 1e-9);
        assert_eq!(start[2], scenario::mss::VERTICAL_CURRENT);
        // The Python engine gets the same table.
        assert!(s.to_json()["current_profile"].as_array().unwrap().len() > 2);
    }
    // Every controller of a case flies the same current.
    assert_eq!(table.runs[0].current, table.runs[1].current);
    assert_ne!(table.runs[0].current, table.runs[2].current);
    // Without [current], MSS's own current, to the bit.
    let own = Study::from_toml_str(
        &MSS.replace("[current]", "[nothing]")
            .replace("speed = [0.2, 0.6]\ntoward_deg = [120.0, 180.0]\n", ""),
    );
    assert!(own.is_err(), "an unknown section is refused");
    let own = Study::from_toml_str(MSS.split("[current]").next().unwrap()).unwrap();
    for r in &generate_cases(&own, 2).unwrap().runs {
        assert_eq!(r.scenario().current_profile, e6.current_profile);
    }
}

/// Through the current's turn at 500 s: the FMU engine drives the plant's current inputs from
/// the profile, the Rust loop applies it, and the metrics agree to the bit.
#[test]
fn both_engines_fly_the_time_varying_current_to_the_same_bits() {
    let mut plan = Study::from_toml_str(MSS).unwrap();
    plan.study.duration = 530.0;
    plan.study.metrics_from = 490.0;
    let table = generate_cases(&plan, 1).unwrap();
    let profile = table.runs[0].scenario().current_profile.unwrap();
    assert_ne!(
        profile.at(0.0),
        profile.at(530.0),
        "the current changes in the run"
    );
    let opened = fmus().open().unwrap();
    let quiet = Progress::new(table.runs.len(), "test", true);
    let fmu = run_all(&table.runs, EngineKind::Fmu, Some(&opened), 2, &quiet).unwrap();
    let rust = run_all(&table.runs, EngineKind::Rust, None, 2, &quiet).unwrap();
    for (r, (a, b)) in table.runs.iter().zip(fmu.iter().zip(&rust)) {
        assert!(!a.metrics.failed, "{:?}", a.metrics);
        assert_eq!(a.metrics.samples, 2001);
        for (x, y) in [
            (a.metrics.rms_3d, b.metrics.rms_3d),
            (a.metrics.max_3d, b.metrics.max_3d),
            (a.metrics.cross_rms, b.metrics.cross_rms),
            (a.metrics.vertical_rms, b.metrics.vertical_rms),
            (a.metrics.vertical_mean, b.metrics.vertical_mean),
            (a.metrics.fin_saturation, b.metrics.fin_saturation),
        ] {
            assert_eq!(
                x.to_bits(),
                y.to_bits(),
                "run {} ({}): {x} vs {y}",
                r.run,
                r.law
            );
        }
    }
}
