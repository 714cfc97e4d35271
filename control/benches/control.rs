//! Per-output cost of the controllers: one `output` (command at the measured state) and one
//! `advance` (internal states over a 0.02 s step), at a state off the reference at cruise, and
//! beside them one plant RK4 step of 0.02 s at the same state.
//! `cargo bench -p control --bench control`

use std::hint::black_box;

use control::mission::default_trajectory;
use control::{Controller, ControllerParams, Law};
use criterion::{criterion_group, criterion_main, Criterion};
use model::VehicleParams;

#[path = "shared/state.rs"]
mod state;
use state::state_at;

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
    // Law 4 with composite adaptation off (`adapt_composite_gamma = 0`), in the same run.
    let defaults = control::adaptive::AdaptiveParams::DEFAULT;
    let params = ControllerParams {
        law: Law::Adaptive,
        adaptive: control::adaptive::AdaptiveParams {
            hold: control::adaptive::HoldParams {
                composite_gamma: 0.0,
                ..defaults.hold
            },
            ..defaults
        },
        ..Default::default()
    };
    let mut ctl = Controller::new(params, &VehicleParams::remus100(), traj.clone()).unwrap();
    g.bench_function("adaptive_composite_off", |b| {
        b.iter(|| {
            let out = ctl.output(80.0, black_box(&x)).unwrap();
            ctl.advance(0.02).unwrap();
            black_box(out)
        })
    });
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

    // The pieces of one law-3 output at the same state, each alone: where the time goes
    // (instruction counts from callgrind do not show the divisions', square roots' and libm
    // calls' latency).
    let mut g = c.benchmark_group("output_pieces");
    let t = 80.0;
    let reference = traj.reference(t);
    g.bench_function("trajectory_reference", |b| {
        b.iter(|| traj.reference(black_box(t)))
    });
    g.bench_function("path_sample", |b| {
        b.iter(|| traj.path().sample(black_box(reference.arc_length)))
    });
    g.bench_function("path_sigma_at", |b| {
        b.iter(|| traj.path().sigma_at(black_box(reference.arc_length)))
    });
    let sigma = traj.path().sigma_at(reference.arc_length);
    g.bench_function("spline_evaluate", |b| {
        b.iter(|| traj.path().spline().evaluate(black_box(sigma)))
    });
    g.bench_function("speed_profile_at", |b| {
        b.iter(|| traj.speed_profile().at(black_box(t)))
    });
    let eta: [f64; 6] = std::array::from_fn(|i| x[i]);
    let nu: [f64; 6] = std::array::from_fn(|i| x[6 + i]);
    g.bench_function("euler_trig_kinematics", |b| {
        b.iter(|| {
            let trig = model::physics::euler_trig(black_box(&eta));
            model::physics::kinematics_trig(&trig, black_box(&nu))
        })
    });
    let trig = model::physics::euler_trig(&eta);
    let eta_dot = model::physics::kinematics_trig(&trig, &nu);
    let guidance = control::guidance::Guidance::new(control::guidance::LosParams {
        integral_gain: 0.1,
        ..Default::default()
    })
    .unwrap();
    let position = [x[0], x[1], x[2]];
    let velocity = [eta_dot[0], eta_dot[1], eta_dot[2]];
    g.bench_function("guidance_prepare", |b| {
        b.iter(|| guidance.prepare(black_box(&reference), black_box(position), velocity))
    });
    let inputs = guidance.prepare(&reference, position, velocity);
    let mut stepped = guidance.clone();
    stepped.step(0.0, &inputs);
    g.bench_function("guidance_step", |b| {
        b.iter(|| stepped.step(black_box(0.02), black_box(&inputs)))
    });
    let model = model::Vehicle::remus100();
    let mut force = model::physics::ActuatedForce {
        tau_a: [0.0; 3],
        b_a: [0.0; 9],
    };
    g.bench_function("actuated_force", |b| {
        b.iter(|| {
            model
                .actuated_force_into(
                    black_box(&trig),
                    black_box(&nu),
                    &reference.tangent,
                    1.45,
                    &[0.01, 0.02, -0.01],
                    &[0.001, 0.0, 0.002],
                    &mut force,
                )
                .unwrap();
            force.tau_a[0]
        })
    });
    let params = ControllerParams {
        law: Law::Extended,
        ..Default::default()
    };
    let mut ctl = Controller::new(params, &VehicleParams::remus100(), traj.clone()).unwrap();
    ctl.output(t, &x).unwrap();
    ctl.advance(0.02).unwrap();
    g.bench_function("extended_output_only", |b| {
        b.iter(|| ctl.output(t, black_box(&x)).unwrap())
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
