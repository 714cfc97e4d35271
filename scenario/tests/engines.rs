//! The two engines fly one scenario to the same numbers, and the start values the FMU engine
//! sets are the units' own variables. Needs the packaged FMUs (`cargo xtask fmu`).

use std::path::PathBuf;

use control::mission::{CurrentProfile, MissionLog};
use control::{ErrorPattern, Law};
use model::sensors::{SensorConfig, E4_NOISE};
use runner::{Causality, Unit, VarKind};
use scenario::{excitation_mission, Fmus, OpenFmus, PlantPreset, Role, Scenario, Value};

fn paths() -> Fmus {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.parent().map(|p| p.join("target")).unwrap_or_default());
    Fmus::in_dir(&target.join("fmu")).unwrap_or_else(|e| panic!("{e}"))
}

fn fmus() -> OpenFmus {
    paths().open().unwrap_or_else(|e| panic!("{e}"))
}

/// Scenarios that move every part of the description away from the paper's defaults.
fn scenarios() -> Vec<(&'static str, Scenario)> {
    let short = |s: Scenario| Scenario {
        duration: 30.0,
        ..s
    };
    let mut perturbed = short(Scenario::paper().with_law(Law::Adaptive));
    let nominal = |name: &str| {
        let i = model::PARAMETERS
            .iter()
            .position(|p| p.name == name)
            .unwrap();
        model::vehicle::REMUS100_VALUES[i]
    };
    perturbed.plant = vec![
        ("X_uu", 1.2 * nominal("X_uu")),
        ("M_qq", 1.3 * nominal("M_qq")),
    ];
    perturbed.model_error = 0.2;
    perturbed.model_error_pattern = ErrorPattern::MixedSign { seed: 5 };
    let mut noisy = short(Scenario::paper().with_law(Law::Pid));
    noisy.sensors = Some(SensorConfig::from_noise(E4_NOISE));
    // A current that turns and grows within the 30 s, on a ramp that is not a multiple of the
    // step, held past its last point.
    let profile = CurrentProfile::new(vec![
        (0.0, [0.0, -0.2, 0.0]),
        (7.31, [0.15, -0.35, 0.05]),
        (19.0, [0.3, 0.1, -0.05]),
        (25.0, [0.3, 0.1, -0.05]),
    ])
    .unwrap();
    let varying = short(
        Scenario::paper()
            .with_law(Law::Extended)
            .with_current_profile(profile),
    );
    // E6's first 30 s: its start state, the vertical current.
    let mss = short(Scenario::mss_remus100().with_law(Law::Pid));
    vec![
        ("paper", short(Scenario::paper())),
        (
            "current",
            short(
                Scenario::paper()
                    .with_law(Law::Extended)
                    .with_current([0.0, -0.3, 0.0]),
            ),
        ),
        ("perturbed", perturbed),
        ("noisy", noisy),
        ("varying current", varying),
        ("mss", mss),
        (
            "excitation mission",
            short(
                Scenario::paper()
                    .with_law(Law::Adaptive)
                    .with_mission(excitation_mission())
                    .unwrap(),
            ),
        ),
        (
            "combined plant preset",
            short(
                Scenario::paper()
                    .with_law(Law::Adaptive)
                    .with_plant_preset(PlantPreset::Combined),
            ),
        ),
        (
            "shaft-speed lag",
            short({
                let mut s = Scenario::paper()
                    .with_law(Law::Pid)
                    .with_plant_preset(PlantPreset::FinLag0p1);
                s.actuators.fin_rate_limit = 0.2;
                s.actuators.thruster_time_constant = 0.4;
                s
            }),
        ),
    ]
}

fn assert_same(name: &str, a: &MissionLog, b: &MissionLog) {
    assert_eq!(a.failure, b.failure, "{name}");
    assert_eq!(a.samples.len(), b.samples.len(), "{name}");
    for (x, y) in a.samples.iter().zip(&b.samples) {
        let bits = |s: &control::mission::Sample| {
            let d = &s.diagnostics;
            let mut v: Vec<u64> = s.state.iter().map(|v| v.to_bits()).collect();
            v.extend(s.command.as_array().map(f64::to_bits));
            v.extend(d.position_ref.map(f64::to_bits));
            v.extend([d.theta_ref, d.psi_ref, d.u_ref].map(f64::to_bits));
            v.extend(
                [
                    d.errors.along_track,
                    d.errors.cross_track,
                    d.errors.vertical,
                ]
                .map(f64::to_bits),
            );
            v.extend(d.saturated.map(u64::from));
            v
        };
        assert_eq!(x.time.to_bits(), y.time.to_bits(), "{name}");
        assert_eq!(bits(x), bits(y), "{name} at t = {}", x.time);
    }
}

#[test]
fn the_fmu_engine_flies_each_scenario_as_the_rust_loop_does() {
    let fmus = fmus();
    for (name, s) in scenarios() {
        let rust = s.run_rust().unwrap();
        let fmu = s.run_fmu(&fmus).unwrap();
        assert!(rust.failure.is_none(), "{name}: {:?}", rust.failure);
        assert_same(name, &fmu, &rust);
    }
}

#[test]
fn each_part_of_a_scenario_changes_the_mission() {
    // A knob that does not reach the loop would leave the log unchanged.
    let all = scenarios();
    let base = all[0].1.run_rust().unwrap();
    for (name, s) in &all[1..] {
        let log = s.run_rust().unwrap();
        let moved = log
            .samples
            .iter()
            .zip(&base.samples)
            .any(|(a, b)| a.state != b.state);
        assert!(moved, "{name} flies the paper's mission");
    }
}

#[test]
fn every_start_value_is_a_settable_variable_of_its_unit() {
    let fmus = paths();
    let (_, s) = scenarios()
        .into_iter()
        .find(|(n, _)| *n == "noisy")
        .unwrap();
    let mut perturbed = s.clone().with_plant_preset(PlantPreset::Combined);
    perturbed.plant.push(("X_uu", -2.0));
    perturbed.mission = Some(excitation_mission());
    for role in perturbed.roles() {
        let unit = Unit::load(fmus.path(role), role.instance_name()).unwrap();
        for v in perturbed.start_values().iter().filter(|v| v.unit == role) {
            let var = unit
                .variable(&v.name)
                .unwrap_or_else(|e| panic!("{:?} {}: {e}", role, v.name));
            assert!(
                matches!(var.causality, Causality::Parameter | Causality::Input),
                "{:?} {} is {:?}",
                role,
                v.name,
                var.causality
            );
            let kind_ok = match v.value {
                Value::Real(_) => var.kind == VarKind::Real,
                Value::Integer(_) => var.kind == VarKind::Integer,
                Value::String(_) => var.kind == VarKind::String,
            };
            assert!(kind_ok, "{:?} {}: {:?}", role, v.name, var.kind);
        }
    }
    assert!(perturbed.roles().contains(&Role::Sensors));
}

#[test]
fn a_current_profile_reaches_both_engines_and_a_constant_one_changes_nothing() {
    let fmus = fmus();
    let (_, varying) = scenarios()
        .into_iter()
        .find(|(n, _)| *n == "varying current")
        .unwrap();
    // The same start, the profile's first value held: a different mission after t = 0.
    let held = Scenario {
        current_profile: None,
        ..varying.clone()
    };
    let (a, b) = (varying.run_rust().unwrap(), held.run_rust().unwrap());
    assert_eq!(a.samples[0].state, b.samples[0].state);
    assert!(a
        .samples
        .iter()
        .zip(&b.samples)
        .any(|(x, y)| x.state != y.state));
    // A one-point profile is the constant current, bit for bit, in both engines.
    let constant = Scenario {
        current_profile: Some(CurrentProfile::constant(held.current)),
        ..held.clone()
    };
    assert_same("constant profile, Rust", &constant.run_rust().unwrap(), &b);
    assert_same(
        "constant profile, FMUs",
        &constant.run_fmu(&fmus).unwrap(),
        &b,
    );
}

/// A time-varying current flies the same when the plant reads it from its own
/// `current_schedule` (no input driven: what a master without a driver flies from parameter
/// values) as when the master drives the plant's current inputs: the scenarios' varying
/// current, and E6 with law 5 through the current's turn at 500 s, bit for bit.
#[test]
fn a_scheduled_current_flies_as_the_driven_one() {
    use scenario::{CurrentRoute, CURRENT_INPUTS, CURRENT_SCHEDULE};
    let fmus = fmus();
    let (_, varying) = scenarios()
        .into_iter()
        .find(|(n, _)| *n == "varying current")
        .unwrap();
    let e6 = Scenario {
        duration: 530.0,
        ..Scenario::mss_remus100().with_law(Law::Alos)
    };
    for (name, s) in [("varying current", varying), ("E6", e6)] {
        let values = s.start_values_for(CurrentRoute::Scheduled);
        let plant = |n: &str| {
            values
                .iter()
                .find(|v| v.unit == Role::Plant && v.name == n)
                .map(|v| v.value.clone())
        };
        for input in CURRENT_INPUTS {
            assert_eq!(plant(input), Some(Value::Real(0.0)), "{name}");
        }
        let Some(Value::String(text)) = plant(CURRENT_SCHEDULE) else {
            panic!("{name}: no schedule");
        };
        assert_eq!(
            CurrentProfile::parse(&text).unwrap(),
            *s.current_profile.as_ref().unwrap()
        );
        let driven = s.run_fmu(&fmus).unwrap();
        assert!(driven.failure.is_none(), "{name}: {:?}", driven.failure);
        assert_same(
            name,
            &s.run_fmu_via(&fmus, CurrentRoute::Scheduled).unwrap(),
            &driven,
        );
    }
    // Without a profile the routes are the same list.
    let paper = Scenario::paper().with_current([0.1, 0.2, 0.0]);
    assert_eq!(
        paper.start_values_for(CurrentRoute::Scheduled),
        paper.start_values()
    );
}
