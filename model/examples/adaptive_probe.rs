use model::control::{Controller, ControllerParams, ErrorPattern, Law};
use model::mission::{metrics, run, MissionConfig};
use model::{Vehicle, VehicleParams};

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    let (err, gamma, seed) = (args[0], args[1], args[2] as u64);
    let plant = Vehicle::remus100();
    let traj = model::mission::default_trajectory();
    let mut cfg = MissionConfig::for_trajectory(&traj);
    cfg.duration = 400.0;
    let mut params = ControllerParams {
        law: if std::env::var("LAW").is_ok() {
            Law::Extended
        } else {
            Law::Adaptive
        },
        model_error: err,
        model_error_pattern: if seed == 0 {
            ErrorPattern::Uniform
        } else {
            ErrorPattern::MixedSign { seed }
        },
        ..Default::default()
    };
    params.adaptive.gamma = gamma;
    if std::env::var("MEAS").is_ok() {
        params.adaptive.velocity = model::control::AdaptiveVelocity::Measured;
    }
    if std::env::var("NOILOS").is_ok() {
        params.ilos_gain = 0.0;
    }
    if args.len() > 3 {
        params.adaptive.k_s = [args[3]; 3];
        params.adaptive.k_s[0] = args[3] * 0.4;
    }
    let mut c = Controller::new(params, &VehicleParams::remus100(), traj).unwrap();
    let log = run(&plant, &mut c, &cfg);
    let every: usize = std::env::var("EVERY")
        .map(|v| v.parse().unwrap())
        .unwrap_or(500);
    for s in log.samples.iter().step_by(every).filter(|s| {
        s.time
            < std::env::var("TMAX")
                .map(|v| v.parse().unwrap())
                .unwrap_or(1e9)
    }) {
        let d = &s.diagnostics;
        println!("{:6.1} e {:7.3} {:7.3} {:7.3} th {:6.3} ps {:6.3} u {:5.2} th {:6.3} q {:6.3} cmd {:?} sat {:?}", s.time, d.errors.along_track, d.errors.cross_track, d.errors.vertical, d.pitch_error, d.yaw_error, s.state[6], s.state[4], s.state[10], s.command.as_array().map(|v| (v * 1000.0).round() / 1000.0), d.saturated);
    }
    let m = metrics(&log.samples, 50.0);
    println!("3D rms {:.3} fail {:?}", m.position.rms, log.failure);
    let truth = model::adaptive::coefficients(&VehicleParams::remus100());
    for (i, n) in model::physics::ADAPTIVE_COEFFICIENTS.iter().enumerate() {
        println!(
            "{n:8} prior {:9.3} est {:9.3} true {:9.3}",
            c.estimator().prior[i],
            c.estimates()[i],
            truth[i]
        );
    }
}
