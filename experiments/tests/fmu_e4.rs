//! E4 (sensor noise) through the packaged FMUs, plant → sensors → controller, against the
//! pure-Rust loop with the same seed: the same metrics to the last bit, for every law, the
//! saturation fractions included (the controller unit outputs its saturation flags).

use std::path::PathBuf;

use control::mission::metrics;
use experiments::fmu_engine::FmuEngine;
use experiments::{rust_engine, scenarios, use_true_errors, LAWS, METRICS_FROM, QUICK_DURATION};

fn fmu_dir() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.parent().map(|p| p.join("target")).unwrap_or_default());
    target.join("fmu")
}

#[test]
fn e4_through_three_fmus_has_the_pure_rust_metrics_to_the_last_bit() {
    let engine = FmuEngine::new(&fmu_dir()).expect("packaged FMUs (cargo xtask fmu)");
    let e4 = scenarios(QUICK_DURATION)
        .into_iter()
        .find(|s| s.name.starts_with("e4"))
        .expect("an E4 scenario");
    assert!(e4.noise.is_some());
    let traj = experiments::trajectory();
    for &law in LAWS {
        let case = e4.case(law);
        let mut fmu = engine.run(&case).unwrap();
        let mut rust = rust_engine(&case).unwrap();
        assert!(fmu.failure.is_none(), "{:?}", fmu.failure);
        use_true_errors(&mut fmu, &traj);
        use_true_errors(&mut rust, &traj);
        let (a, b) = (
            metrics(&fmu.samples, METRICS_FROM),
            metrics(&rust.samples, METRICS_FROM),
        );
        let errors = |m: &control::mission::Metrics| {
            [
                m.along,
                m.cross,
                m.vertical,
                m.position,
                m.pitch,
                m.yaw,
                control::mission::Stat {
                    rms: m.thrust_rms,
                    max: m.stern_plane_rms,
                },
                control::mission::Stat {
                    rms: m.rudder_rms,
                    max: 0.0,
                },
            ]
            .map(|s| (s.rms.to_bits(), s.max.to_bits()))
        };
        assert_eq!(errors(&a), errors(&b), "{}", law.short_name());
        // The controller's own saturation flags, through its Boolean outputs.
        assert_eq!(a.fin_saturation.to_bits(), b.fin_saturation.to_bits());
        assert_eq!(a.thrust_saturation.to_bits(), b.thrust_saturation.to_bits());
        // The noise reached the controller: its commands differ from the noise-free run's.
        let mut clean = case.clone();
        clean.scenario.sensors = None;
        let clean = rust_engine(&clean).unwrap();
        assert_ne!(
            metrics(&clean.samples, METRICS_FROM),
            a,
            "{}",
            law.short_name()
        );
    }
}
