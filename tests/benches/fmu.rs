//! The packaged FMUs through the C ABI (fmi-rs) beside the pure-Rust loop, in one run.
//! `cargo xtask fmu && cargo bench -p integration-tests --bench fmu`; results in BENCHMARKS.md.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use integration_tests::packaged_fmu;
use model::control::{Controller, ControllerParams};
use model::mission::{default_trajectory, run, MissionConfig};
use model::{Vehicle, VehicleParams};
use runner::{connect_by_name, Master, Unit};

fn benches(c: &mut Criterion) {
    let plant_path = packaged_fmu("auv_plant.fmu");
    let controller_path = packaged_fmu("auv_controller.fmu");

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

    let mut g = c.benchmark_group("mission_400s");
    g.sample_size(10);
    let load = || {
        let p = Unit::load(&plant_path, "plant").unwrap();
        let ctl = Unit::load(&controller_path, "controller").unwrap();
        let conns = connect_by_name(&p, &ctl);
        Master::new(vec![p, ctl], conns).unwrap()
    };
    g.bench_function("two_fmus_in_rust_master", |b| {
        b.iter_batched(
            load,
            |mut m| {
                let mut sink = |_t: f64, _v: &[f64]| {};
                m.run(0.0, 400.0, 0.02, &mut sink).unwrap()
            },
            BatchSize::PerIteration,
        )
    });
    g.bench_function("load_and_instantiate_both_fmus", |b| b.iter(load));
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
