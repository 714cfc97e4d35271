//! The sensor unit `auv_sensors` between the packaged plant and controller in the project's Rust
//! master: three units wire themselves by name, ideal sensors change nothing (bit for bit), and
//! noisy sensors give the controller the readings of `model::sensors` for the same seed.

use control::mission::{default_trajectory, run_with_sensors, MissionConfig};
use control::{Controller, ControllerParams, Law};
use integration_tests::packaged_fmu;
use model::physics::STATE_NAMES;
use model::sensors::{SensorConfig, Sensors, E4_NOISE};
use model::{Vehicle, VehicleParams};
use runner::{connect_system, Master, Trajectory, Unit};

const STEP: f64 = 0.02;

fn load(id: &str, name: &str) -> Unit {
    Unit::load(&packaged_fmu(&format!("{id}.fmu")), name).expect("load FMU")
}

fn sensors_unit(config: &SensorConfig) -> Unit {
    let mut s = load("auv_sensors", "sensors");
    let (low, high) = config.seed_halves();
    s.set_integer("seed", low).unwrap();
    s.set_integer("seed_high", high).unwrap();
    for (name, v) in config.named_values() {
        s.set_real(&name, v).unwrap();
    }
    s
}

/// The default mission through the FMUs, with the sensor unit when `sensors` is given.
fn fmu_mission(law: i32, stop: f64, sensors: Option<&SensorConfig>) -> Trajectory {
    fmu_mission_recording(law, stop, sensors, None)
}

/// [`fmu_mission`] recording only `columns` (every output when `None`).
fn fmu_mission_recording(
    law: i32,
    stop: f64,
    sensors: Option<&SensorConfig>,
    columns: Option<&[&str]>,
) -> Trajectory {
    let plant = load("auv_plant", "plant");
    let mut controller = load("auv_controller", "controller");
    controller.set_integer("law", law).unwrap();
    let mut units = vec![plant, controller];
    if let Some(c) = sensors {
        units.push(sensors_unit(c));
    }
    let connections = connect_system(&units.iter().collect::<Vec<_>>());
    let expected = if sensors.is_some() { 12 + 12 + 3 } else { 15 };
    assert_eq!(connections.len(), expected, "{connections:?}");
    let mut master = Master::new(units, connections).unwrap();
    if let Some(columns) = columns {
        master.record(columns).unwrap();
    }
    let mut rec = master.trajectory();
    master.run(0.0, stop, STEP, &mut rec).unwrap();
    rec
}

/// A master recording a few columns reads only those and the connected outputs (not the sensor
/// unit's validity flags, not law 4's other estimates, not the controller's diagnostics): the
/// selected columns are those of the full recording, bit for bit, with noisy sensors too.
#[test]
fn recording_a_few_columns_gives_the_values_of_the_full_recording() {
    let columns = [
        "controller.cross_track_error",
        "plant.z",
        "controller.thrust",
        "sensors.measured_psi",
        "controller.estimate_X_udot",
        "plant.x",
    ];
    for sensors in [None, Some(SensorConfig::from_noise(E4_NOISE))] {
        let full = fmu_mission(4, 60.0, sensors.as_ref());
        let columns: Vec<&str> = columns
            .iter()
            .copied()
            .filter(|c| sensors.is_some() || !c.starts_with("sensors."))
            .collect();
        let some = fmu_mission_recording(4, 60.0, sensors.as_ref(), Some(&columns));
        assert_eq!(some.columns, columns);
        assert_eq!(some.time, full.time);
        for column in &columns {
            let a = full.column(column).unwrap();
            let b = some.column(column).unwrap();
            for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                assert_eq!(x.to_bits(), y.to_bits(), "{column}[{k}]");
            }
        }
    }
}

#[test]
fn three_units_connect_plant_to_sensors_to_controller() {
    let units = [
        load("auv_plant", "plant"),
        load("auv_controller", "controller"),
        load("auv_sensors", "sensors"),
    ];
    let connections = connect_system(&units.iter().collect::<Vec<_>>());
    for name in STATE_NAMES {
        let feeds: Vec<String> = connections
            .iter()
            .filter(|c| c.to_var == name)
            .map(|c| c.to_string())
            .collect();
        assert_eq!(
            feeds,
            [
                format!("plant.{name} -> sensors.{name}"),
                format!("sensors.measured_{name} -> controller.{name}"),
            ]
        );
    }
    let master = Master::new(units.into_iter().collect(), connections).unwrap();
    assert_eq!(master.order(), ["plant", "sensors", "controller"]);
}

#[test]
fn with_ideal_sensors_the_three_unit_loop_is_the_two_unit_loop_bit_for_bit() {
    for law in [1, 4] {
        let two = fmu_mission(law, 100.0, None);
        let three = fmu_mission(law, 100.0, Some(&SensorConfig::IDEAL));
        assert_eq!(two.time, three.time);
        let mut compared = 0;
        for column in &two.columns {
            let a = two.column(column).unwrap();
            let b = three.column(column).unwrap();
            for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                assert_eq!(x.to_bits(), y.to_bits(), "law {law}: {column}[{k}]");
            }
            compared += 1;
        }
        assert!(compared > 20, "{compared} columns");
    }
}

/// Replays the recorded true state through the model: the unit's readings at every point are
/// the model's, bit for bit, for the E4 noise and for the REMUS 100 preset (rates, latency,
/// dropouts, random walks).
#[test]
fn the_sensor_unit_in_the_loop_reads_what_the_model_reads() {
    for config in [
        SensorConfig::from_noise(E4_NOISE),
        SensorConfig::remus100(0x0123_4567_89ab_cdef),
    ] {
        let rec = fmu_mission(3, 60.0, Some(&config));
        let truth: Vec<Vec<f64>> = STATE_NAMES
            .iter()
            .map(|n| rec.column(&format!("plant.{n}")).unwrap())
            .collect();
        let measured: Vec<Vec<f64>> = STATE_NAMES
            .iter()
            .map(|n| rec.column(&format!("sensors.measured_{n}")).unwrap())
            .collect();
        let valid: Vec<Vec<f64>> = STATE_NAMES
            .iter()
            .map(|n| rec.column(&format!("sensors.valid_{n}")).unwrap())
            .collect();
        let mut model = Sensors::new(config, 0.0).unwrap();
        let mut noisy = 0;
        for (k, &t) in rec.time.iter().enumerate() {
            let x: [f64; 12] = std::array::from_fn(|i| truth[i][k]);
            let m = model.output(&x);
            for i in 0..12 {
                assert_eq!(m.value[i].to_bits(), measured[i][k].to_bits(), "{i} at {t}");
                assert_eq!(m.valid[i] as u8 as f64, valid[i][k], "valid {i} at {t}");
                noisy += (m.value[i] != x[i]) as usize;
            }
            if k + 1 < rec.time.len() {
                model.step(t, STEP, &x).unwrap();
            }
        }
        assert!(noisy > rec.time.len(), "the readings are noisy: {noisy}");
    }
}

/// The pure-Rust loop with the same sensors flies the same mission as the three FMUs, bit for
/// bit: states and commands at every point (so every metric is the same to the last bit).
#[test]
fn noisy_three_unit_loop_equals_the_pure_rust_loop_with_the_same_seed() {
    let stop = 100.0;
    for (law, number, config) in [
        (Law::Extended, 3, SensorConfig::from_noise(E4_NOISE)),
        (Law::Adaptive, 4, SensorConfig::remus100(5)),
    ] {
        let fmu = fmu_mission(number, stop, Some(&config));
        let traj = default_trajectory();
        let mut cfg = MissionConfig::for_trajectory(&traj);
        cfg.duration = stop;
        let params = ControllerParams {
            law,
            ..Default::default()
        };
        let mut c = Controller::new(params, &VehicleParams::remus100(), traj).unwrap();
        let rust = run_with_sensors(&Vehicle::remus100(), &mut c, &cfg, Some(&config));
        assert!(rust.failure.is_none(), "{:?}", rust.failure);
        assert_eq!(fmu.time.len(), rust.samples.len());
        for (i, name) in STATE_NAMES.iter().enumerate() {
            let col = fmu.column(&format!("plant.{name}")).unwrap();
            for (k, s) in rust.samples.iter().enumerate() {
                assert_eq!(
                    col[k].to_bits(),
                    s.state[i].to_bits(),
                    "law {number}: {name}[{k}]"
                );
            }
        }
        for (n, name) in ["thrust", "stern_plane", "rudder"].iter().enumerate() {
            let col = fmu.column(&format!("controller.{name}")).unwrap();
            for (k, s) in rust.samples.iter().enumerate() {
                let want = s.command.as_array()[n];
                assert_eq!(
                    col[k].to_bits(),
                    want.to_bits(),
                    "law {number}: {name}[{k}]"
                );
            }
        }
    }
}

/// The sensor unit alone, fed a state that changes only every 0.3 s, at communication steps of
/// 0.02 s and 0.3 s: with sample rates set (instants every 0.1 s, inside the long steps) the
/// readings at the common points are the same bit for bit, random walks and dropouts included.
#[test]
fn with_sample_rates_the_unit_does_not_depend_on_the_master_step() {
    let mut config = SensorConfig::remus100(11);
    for c in &mut config.channels {
        c.rate = 10.0;
    }
    let truth = |t: f64| -> [f64; 12] {
        let k = (t / 0.3 + 1e-6).floor();
        std::array::from_fn(|i| (0.7 * k + i as f64).sin())
    };
    let fly = |h: f64| -> Vec<(f64, Vec<f64>)> {
        let mut s = sensors_unit(&config);
        s.setup(0.0, 30.0).unwrap();
        let n = (30.0 / h).round() as usize;
        let mut out = Vec::new();
        for k in 0..=n {
            let t = k as f64 * h;
            for (name, v) in STATE_NAMES.iter().zip(truth(t)) {
                s.set_real(name, v).unwrap();
            }
            let m: Vec<f64> = STATE_NAMES
                .iter()
                .map(|n| s.get_real(&format!("measured_{n}")).unwrap())
                .collect();
            out.push((t, m));
            if k < n {
                s.do_step(t, h).unwrap();
            }
        }
        out
    };
    let fine = fly(0.02);
    let coarse = fly(0.3);
    assert_eq!(coarse.len(), 101);
    for (t, m) in &coarse {
        let (_, f) = fine.iter().find(|(tf, _)| (tf - t).abs() < 1e-9).unwrap();
        for (a, b) in f.iter().zip(m) {
            assert_eq!(a.to_bits(), b.to_bits(), "t = {t}");
        }
    }
}
