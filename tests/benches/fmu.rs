//! The packaged FMUs through the C ABI (fmi-rs) beside the pure-Rust loop, in one run.
//! `cargo xtask fmu && cargo bench -p integration-tests --bench fmu`; results in BENCHMARKS.md.

use std::hint::black_box;

use control::mission::{default_trajectory, run, MissionConfig};
use control::{Controller, ControllerParams};
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use integration_tests::{packaged_fmu, TWENTY_WAYPOINTS};
use model::sensors::{SensorConfig, Sensors, E4_NOISE};
use model::{Vehicle, VehicleParams};
use runner::{connect_by_name, connect_system, Fmu, LoadOptions, Master, Unit};

fn benches(c: &mut Criterion) {
    let plant_path = packaged_fmu("auv_plant.fmu");
    let controller_path = packaged_fmu("auv_controller.fmu");

    // One instance on an opened unit: fmi2Instantiate, fmi2SetupExperiment and the
    // initialization (for the custom mission, the controller's `waypoints` set before it);
    // freeing is outside (`tests/examples/instances.rs` gives the instruction counts).
    let mut g = c.benchmark_group("instantiate_setup_initialise");
    for (name, file, waypoints) in [
        ("plant", "auv_plant.fmu", None),
        ("controller_default_mission", "auv_controller.fmu", None),
        (
            "controller_20_waypoints",
            "auv_controller.fmu",
            Some(TWENTY_WAYPOINTS),
        ),
        ("sensors", "auv_sensors.fmu", None),
    ] {
        let fmu = Fmu::open(&packaged_fmu(file)).unwrap();
        g.bench_function(name, |b| {
            b.iter_with_large_drop(|| {
                let mut unit = fmu.instantiate("unit", LoadOptions::default()).unwrap();
                if let Some(w) = waypoints {
                    unit.set_string("waypoints", w).unwrap();
                }
                unit.setup(0.0, 400.0).unwrap();
                unit
            })
        });
    }
    g.finish();

    let mut g = c.benchmark_group("plant_step_0.02s");
    let mut plant = Unit::load(&plant_path, "plant").unwrap();
    plant.set_real("u0", 1.5).unwrap();
    plant.setup(0.0, 1e9).unwrap();
    plant.set_real("thrust", 3.86).unwrap();
    let mut t = 0.0;
    g.bench_function("fmu_do_step_via_runner", |b| {
        b.iter(|| {
            plant.do_step(black_box(t), 0.02).unwrap();
            t += 0.02;
        })
    });
    let vehicle = Vehicle::remus100();
    let mut x = [0.0; 12];
    x[6] = 1.5;
    g.bench_function("pure_rust_integrate", |b| {
        b.iter(|| {
            x = vehicle
                .integrate(black_box(&x), &[3.86, 0.0, 0.0], &[0.0; 3], 0.02, 0.02)
                .unwrap();
        })
    });
    g.finish();

    // One sensor step (reading at a communication point, then the step to the next one) of the
    // model the sensor unit runs, per preset.
    let mut g = c.benchmark_group("sensors_step_0.02s");
    for (name, config) in [
        ("ideal", SensorConfig::IDEAL),
        ("e4", SensorConfig::from_noise(E4_NOISE)),
        ("remus100", SensorConfig::remus100(7)),
    ] {
        let mut s = Sensors::new(config, 0.0).unwrap();
        let mut x = [0.0; 12];
        x[2] = 5.0;
        let mut t = 0.0;
        g.bench_function(name, |b| {
            b.iter(|| {
                let m = s.output(black_box(&x));
                s.step(t, 0.02, &x).unwrap();
                t += 0.02;
                x[0] += 0.03;
                black_box(m)
            })
        });
    }
    g.finish();

    // The missions through the FMUs time `Master::run` only: loading, instantiating, freeing
    // and unloading the units are outside (`load_and_instantiate_both_fmus` times the first two).
    let mut g = c.benchmark_group("mission_400s");
    g.sample_size(10);
    let sensors_path = packaged_fmu("auv_sensors.fmu");
    for (name, preset) in [
        ("three_fmus_ideal_sensors", 0),
        ("three_fmus_e4_sensors", 1),
        ("three_fmus_remus100_sensors", 2),
    ] {
        g.bench_function(name, |b| {
            b.iter_batched(
                || {
                    let p = Unit::load(&plant_path, "plant").unwrap();
                    let ctl = Unit::load(&controller_path, "controller").unwrap();
                    let mut s = Unit::load(&sensors_path, "sensors").unwrap();
                    s.set_integer("preset", preset).unwrap();
                    let units = vec![p, ctl, s];
                    let conns = connect_system(&units.iter().collect::<Vec<_>>());
                    Master::new(units, conns).unwrap()
                },
                |mut m| {
                    let mut sink = |_t: f64, _v: &[f64]| {};
                    let summary = m.run(0.0, 400.0, 0.02, &mut sink).unwrap();
                    // Returned, so that freeing and unloading the units is not timed.
                    (summary, m)
                },
                BatchSize::PerIteration,
            )
        });
    }
    let load = || {
        let p = Unit::load(&plant_path, "plant").unwrap();
        let ctl = Unit::load(&controller_path, "controller").unwrap();
        let conns = connect_by_name(&p, &ctl);
        Master::new(vec![p, ctl], conns).unwrap()
    };
    // Recording every output (the master reads all of them at every point), the eleven a
    // study's metrics need, and none (only the connected outputs are read).
    let study_columns = [
        "controller.along_track_error",
        "controller.cross_track_error",
        "controller.vertical_error",
        "controller.stern_plane",
        "controller.rudder",
        "plant.x",
        "plant.y",
        "plant.z",
        "controller.x_ref",
        "controller.y_ref",
        "controller.z_ref",
    ];
    for (name, columns) in [
        ("two_fmus_in_rust_master", None),
        ("two_fmus_record_11_outputs", Some(&study_columns[..])),
        ("two_fmus_record_nothing", Some(&[][..])),
    ] {
        g.bench_function(name, |b| {
            b.iter_batched(
                || {
                    let mut m = load();
                    if let Some(columns) = columns {
                        m.record(columns).unwrap();
                    }
                    m
                },
                |mut m| {
                    let mut sink = |_t: f64, _v: &[f64]| {};
                    let summary = m.run(0.0, 400.0, 0.02, &mut sink).unwrap();
                    // Returned, so that freeing and unloading the units is not timed.
                    (summary, m)
                },
                BatchSize::PerIteration,
            )
        });
    }
    g.bench_function("load_and_instantiate_both_fmus", |b| b.iter(load));
    // What one run of a study pays: load, instantiate, the mission recording the eleven
    // outputs of its metrics, free and unload.
    g.bench_function("two_fmus_load_run_free", |b| {
        b.iter(|| {
            let mut m = load();
            m.record(&study_columns).unwrap();
            let mut sink = |_t: f64, _v: &[f64]| {};
            m.run(0.0, 400.0, 0.02, &mut sink).unwrap()
        })
    });
    g.bench_function("pure_rust_closed_loop", |b| {
        b.iter(|| {
            let traj = default_trajectory();
            let cfg = MissionConfig::for_trajectory(&traj);
            let mut ctl = Controller::new(
                ControllerParams::default(),
                &VehicleParams::remus100(),
                traj,
            )
            .unwrap();
            run(&Vehicle::remus100(), &mut ctl, &cfg)
        })
    });
    g.finish();
}

criterion_group!(fmu, benches);
criterion_main!(fmu);
