//! One 400 s pure-Rust closed loop of the default mission (the benches' `pure_rust_closed_loop`)
//! with one law, for instruction counts, and a fingerprint of every logged bit (commands,
//! diagnostics, states) so that two builds can be compared for bit identity:
//! `cargo run --release -p control --example closed_loop [law] [model_error] [current_east]`
//! (`current_east` in m/s, negative: from the east), e.g. under `valgrind --tool=callgrind`.
//! With `CLOSED_LOOP_DUMP=FILE` the fingerprinted numbers are also written to `FILE`, one line
//! per sample, in full precision (`{:e}` round-trips), to measure how far two builds differ.
use control::mission::{default_trajectory, metrics, run, MissionConfig};
use control::{Controller, ControllerParams, Law};
use model::{Vehicle, VehicleParams};

/// How many numbers [`logged`] gives per sample.
const LOGGED: usize = 32;

/// The logged numbers of one sample: state, command, diagnostics, saturation flags.
fn logged(s: &control::mission::Sample) -> [f64; LOGGED] {
    let d = &s.diagnostics;
    let mut v = [0.0; LOGGED];
    let parts: [&[f64]; 6] = [
        &s.state[..],
        &s.command.as_array(),
        &d.position_ref,
        &[d.theta_ref, d.psi_ref, d.u_ref, d.pitch_error, d.yaw_error],
        &[
            d.errors.along_track,
            d.errors.cross_track,
            d.errors.vertical,
        ],
        &d.gamma,
    ];
    let mut k = 0;
    for x in parts.into_iter().flatten() {
        v[k] = *x;
        k += 1;
    }
    for b in d.saturated {
        v[k] = f64::from(u8::from(b));
        k += 1;
    }
    assert_eq!(k, LOGGED);
    v
}

/// FNV-1a over the bit patterns of the logged numbers.
fn fingerprint(rows: &[[f64; LOGGED]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for x in rows.iter().flatten() {
        for byte in x.to_bits().to_le_bytes() {
            h = (h ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// One 400 s pure-Rust closed loop of the default mission, with a fingerprint of every logged bit.
#[derive(clap::Parser)]
#[command(allow_negative_numbers = true)]
struct Args {
    /// The law, by name or number (default: the paper's AC law)
    #[arg(value_parser = law)]
    law: Option<Law>,
    /// Relative error of the controller's model (0.1 = 10 %)
    #[arg(default_value_t = 0.0)]
    model_error: f64,
    /// Ocean current east (m/s; negative: from the east)
    #[arg(default_value_t = 0.0)]
    current_east: f64,
    /// Law 4's composite-fit schedule `adapt_composite_every` (default: the controller's)
    #[arg(long)]
    composite_every: Option<f64>,
}

fn law(s: &str) -> Result<Law, String> {
    Law::parse(s).ok_or_else(|| format!("`{s}` is not a law name or number"))
}

fn main() {
    let args: Args = cmdline::parse();
    let law = args.law.unwrap_or(Law::DynamicStateFeedback);
    let (model_error, current_east) = (args.model_error, args.current_east);
    let traj = default_trajectory();
    let mut cfg = MissionConfig::for_trajectory(&traj);
    if current_east != 0.0 {
        cfg = cfg.with_current([0.0, current_east, 0.0]);
    }
    let mut params = ControllerParams {
        law,
        model_error,
        ..Default::default()
    };
    if let Some(n) = args.composite_every {
        params.adaptive.hold.composite_every = n;
    }
    let mut ctl = Controller::new(params, &VehicleParams::remus100(), traj).expect("controller");
    let log = run(&Vehicle::remus100(), &mut ctl, &cfg);
    let m = metrics(&log.samples, 50.0);
    let rows: Vec<[f64; LOGGED]> = log.samples.iter().map(logged).collect();
    let print = fingerprint(&rows);
    if let Some(path) = std::env::var_os("CLOSED_LOOP_DUMP") {
        let text: String = rows
            .iter()
            .map(|r| r.iter().map(|x| format!("{x:e} ")).collect::<String>() + "\n")
            .collect();
        std::fs::write(&path, text).expect("write the dump");
    }
    println!(
        "{} samples {} failure {:?} fingerprint {:016x} cross RMS {:.6} m, vertical max {:.6} m, \
         fin saturation {:.4} %",
        law.short_name(),
        log.samples.len(),
        log.failure,
        print,
        m.cross.rms,
        m.vertical.max,
        100.0 * m.fin_saturation
    );
}
