//! Per-output cost of the controllers: one `output` (command at the measured state) and one
//! `advance` (internal states over a 0.02 s step), at a state off the reference at cruise, and
//! beside them one plant RK4 step of 0.02 s at the same state.
//! `cargo bench -p control --bench control`

use std::hint::black_box;

use control::mission::default_trajectory;
use control::{Controller, ControllerParams, Law};
use criterion::{criterion_group, criterion_main, Criterion};
use model::VehicleParams;

fn state_at(traj: &control::trajectory::Trajectory, t: f64) -> [f64; 12] {
    let r = traj.reference(t);
    let tan = r.tangent;
    let mut x = [0.0; 12];
    x[0] = r.position[0] - 0.05;
    x[1] = r.position[1] + 0.08;
    x[2] = r.position[2] + 0.04;
    x[3] = 0.01;
    x[4] = (-tan[2]).atan2(tan[0].hypot(tan[1])) + 0.01;
    x[5] = tan[1].atan2(tan[0]) + 0.01;
    x[6] = 1.45;
    x[7] = 0.02;
    x[8] = -0.01;
    x[10] = -0.004;
    x[11] = 0.003;
    x
}

fn benches(c: &mut Criterion) {
    let traj = default_trajectory();
    let x = state_at(&traj, 80.0);
    let mut g = c.benchmark_group("controller_output_and_advance");
    for law in Law::ALL {
        let params = ControllerParams {
            law: *law,
            ..Default::default()
        };
        let mut ctl = Controller::new(params, &VehicleParams::remus100(), traj.clone()).unwrap();
        // The same time and state every iteration: the work per call does not drift.
        g.bench_function(law.file_stem(), |b| {
            b.iter(|| {
                let out = ctl.output(80.0, black_box(&x)).unwrap();
                ctl.advance(0.02).unwrap();
                black_box(out)
            })
        });
    }
    // The plant's step of the same length at the same state, in the same run: the target is
    // "controller output plus advance at most one plant step".
    let plant = model::Vehicle::remus100();
    g.bench_function("plant_rk4_step_0.02s", |b| {
        b.iter(|| {
            plant
                .rk4_step(black_box(&x), &[3.86, 0.0, 0.0], &[0.0; 3], 0.02)
                .unwrap()
        })
    });
    g.finish();

    // What a controller instance pays once: the default trajectory and a controller on it
    // (its two vehicles, the PID gain matching, law 4's gains).
    let mut g = c.benchmark_group("construction");
    g.bench_function("default_trajectory", |b| b.iter(default_trajectory));
    g.bench_function("controller_new", |b| {
        b.iter(|| {
            Controller::new(
                ControllerParams::default(),
                &VehicleParams::remus100(),
                traj.clone(),
            )
            .unwrap()
        })
    });
    g.finish();
}

criterion_group!(control, benches);
criterion_main!(control);
