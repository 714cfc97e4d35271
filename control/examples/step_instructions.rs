//! The controller bench's per-step work (`benches/control.rs`, group
//! `controller_output_and_advance`) repeated `n` times, for instruction counts: under
//! `valgrind --tool=callgrind`, the difference of two runs with different `n` divided by the
//! difference of `n` is the work of one iteration, without the set-up.
//! `cargo run --release -p control --example step_instructions -- <ac|pid|extended|adaptive|plant> <n> [--composite-every N] [--composite-gamma G]`
use std::hint::black_box;

use control::mission::default_trajectory;
use control::{Controller, ControllerParams, Law};
use model::VehicleParams;

#[path = "../benches/shared/state.rs"]
mod state;

/// The bench's per-step work `n` times.
#[derive(clap::Parser)]
struct Args {
    /// A law's file stem (`ac`, `pid`, `extended`, `adaptive`) or `plant` (one RK4 step of 0.02 s)
    what: String,
    /// How many iterations
    n: u64,
    /// Law 4's composite-fit schedule `adapt_composite_every` (default: the controller's)
    #[arg(long)]
    composite_every: Option<f64>,
    /// Law 4's `adapt_composite_gamma` (0 = no composite fit; default: the controller's)
    #[arg(long)]
    composite_gamma: Option<f64>,
}

fn main() {
    let args: Args = cmdline::parse();
    let traj = default_trajectory();
    let x = state_at_bench(&traj);
    if args.what == "plant" {
        let plant = model::Vehicle::remus100();
        for _ in 0..args.n {
            black_box(
                plant
                    .rk4_step(black_box(&x), &[3.86, 0.0, 0.0], &[0.0; 3], 0.02)
                    .unwrap(),
            );
        }
        return;
    }
    let law = Law::ALL
        .iter()
        .copied()
        .find(|l| l.file_stem() == args.what)
        .unwrap_or_else(|| {
            eprintln!(
                "step_instructions: `{}` is not a law's file stem or `plant`",
                args.what
            );
            std::process::exit(2)
        });
    let mut params = ControllerParams {
        law,
        ..Default::default()
    };
    if let Some(n) = args.composite_every {
        params.adaptive.hold.composite_every = n;
    }
    if let Some(g) = args.composite_gamma {
        params.adaptive.hold.composite_gamma = g;
    }
    let mut ctl = Controller::new(params, &VehicleParams::remus100(), traj).unwrap();
    for _ in 0..args.n {
        let out = ctl.output(80.0, black_box(&x)).unwrap();
        ctl.advance(0.02).unwrap();
        black_box(out);
    }
}

/// The bench's state (t = 80 s, mid-path).
fn state_at_bench(traj: &control::trajectory::Trajectory) -> [f64; 12] {
    state::state_at(traj, 80.0)
}
