//! The packaged FMUs in the project's Rust master (fmi-rs): the closed loop reproduces the
//! pure-Rust mission, instances are independent, and life cycles repeat cleanly.

use control::mission::{default_trajectory, run, MissionConfig};
use control::{Controller, ControllerParams, Law};
use integration_tests::packaged_fmu;
use model::physics::STATE_NAMES;
use model::{Vehicle, VehicleParams};
use runner::{connect_by_name, Master, Trajectory, Unit};

fn load(id: &str, name: &str) -> Unit {
    Unit::load(&packaged_fmu(&format!("{id}.fmu")), name).expect("load FMU")
}

fn fmu_mission(law: i32, stop: f64) -> Trajectory {
    let plant = load("auv_plant", "plant");
    let mut controller = load("auv_controller", "controller");
    controller.set_integer("law", law).unwrap();
    let connections = connect_by_name(&plant, &controller);
    assert_eq!(
        connections.len(),
        15,
        "12 states + 3 commands connect by name"
    );
    let mut master = Master::new(vec![plant, controller], connections).unwrap();
    assert_eq!(master.order(), ["plant", "controller"]);
    let mut rec = Trajectory::new(master.columns().to_vec());
    master.run(0.0, stop, 0.02, &mut rec).unwrap();
    rec
}

fn rust_mission(law: Law, stop: f64) -> control::mission::MissionLog {
    let traj = default_trajectory();
    let mut cfg = MissionConfig::for_trajectory(&traj);
    cfg.duration = stop;
    let params = ControllerParams {
        law,
        ..Default::default()
    };
    let mut c = Controller::new(params, &VehicleParams::remus100(), traj).unwrap();
    run(&Vehicle::remus100(), &mut c, &cfg)
}

#[test]
fn fmu_closed_loop_equals_the_pure_rust_mission() {
    for (law, index) in [
        (Law::DynamicStateFeedback, 1),
        (Law::Pid, 2),
        (Law::Extended, 3),
        (Law::Adaptive, 4),
    ] {
        let stop = 200.0;
        let fmu = fmu_mission(index, stop);
        let rust = rust_mission(law, stop);
        assert!(rust.failure.is_none(), "{:?}", rust.failure);
        assert_eq!(fmu.time.len(), rust.samples.len());
        let mut worst = 0.0f64;
        for (i, name) in STATE_NAMES.iter().enumerate() {
            let col = fmu.column(&format!("plant.{name}")).unwrap();
            for (k, s) in rust.samples.iter().enumerate() {
                worst = worst.max((col[k] - s.state[i]).abs());
            }
        }
        let thrust = fmu.column("controller.thrust").unwrap();
        for (k, s) in rust.samples.iter().enumerate() {
            worst = worst.max((thrust[k] - s.command.thrust).abs());
        }
        println!("law {index}: max |FMU - pure Rust| over states and thrust = {worst:e}");
        // The same arithmetic in the same order, on the controller unit's clock: bit for bit.
        assert_eq!(worst, 0.0, "law {index}");
    }
}

#[test]
fn two_plant_instances_in_one_process_stay_independent() {
    let mut a = load("auv_plant", "a");
    let mut b = load("auv_plant", "b");
    a.set_real("u0", 1.0).unwrap();
    b.set_real("u0", 0.5).unwrap();
    a.setup(0.0, 400.0).unwrap();
    b.setup(0.0, 400.0).unwrap();
    a.set_real("thrust", 5.0).unwrap();
    a.set_real("rudder", 0.1).unwrap();
    b.set_real("thrust", 1.0).unwrap();
    let vehicle = Vehicle::remus100();
    let (mut xa, mut xb) = ([0.0; 12], [0.0; 12]);
    xa[2] = 5.0;
    xb[2] = 5.0;
    xa[6] = 1.0;
    xb[6] = 0.5;
    for k in 0..500 {
        let t = k as f64 * 0.02;
        // Interleave the two instances' calls.
        a.do_step(t, 0.02).unwrap();
        b.do_step(t, 0.02).unwrap();
        xa = vehicle
            .integrate(&xa, &[5.0, 0.0, 0.1], &[0.0; 3], 0.02, 0.02)
            .unwrap();
        xb = vehicle
            .integrate(&xb, &[1.0, 0.0, 0.0], &[0.0; 3], 0.02, 0.02)
            .unwrap();
    }
    for (i, name) in STATE_NAMES.iter().enumerate() {
        assert_eq!(a.get_real(name).unwrap(), xa[i], "a.{name}");
        assert_eq!(b.get_real(name).unwrap(), xb[i], "b.{name}");
    }
}

#[test]
fn repeated_instantiate_initialize_step_free_cycles() {
    for k in 0..50 {
        let mut p = load("auv_plant", &format!("plant{k}"));
        p.setup(0.0, 400.0).unwrap();
        p.set_real("thrust", 3.0).unwrap();
        for j in 0..10 {
            p.do_step(j as f64 * 0.1, 0.1).unwrap();
        }
        assert!(p.get_real("x").unwrap() > 0.0);
        let mut c = load("auv_controller", &format!("controller{k}"));
        c.set_string("waypoints", "0,0,5;100,0,5").unwrap();
        c.setup(0.0, 400.0).unwrap();
        c.do_step(0.0, 0.02).unwrap();
        // Dropping terminates and frees both.
    }
}

#[test]
fn bad_parameters_fail_initialization_with_a_message() {
    let mut p = load("auv_plant", "bad");
    p.set_real("mass", -1.0).unwrap();
    let e = p.setup(0.0, 400.0).unwrap_err().to_string();
    assert!(e.contains("mass"), "{e}");
    let mut c = load("auv_controller", "bad");
    let e = c.set_string("waypoints", "0,0,5").unwrap_err().to_string();
    assert!(e.contains("waypoints"), "{e}");
}
