//! What one instance of a packaged unit costs: `fmi2Instantiate`, `fmi2SetupExperiment`,
//! `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode` (with the controller's
//! `waypoints` set before it for the custom mission), then `fmi2FreeInstance`, `n` times on
//! one opened unit. For instruction counts, run it twice under callgrind and subtract (the
//! difference over the difference in `n` is the cost of one instance, without opening):
//! `cargo run --release -p integration-tests --example instances -- controller custom 100`.
use integration_tests::{packaged_fmu, TWENTY_WAYPOINTS};
use runner::{Fmu, LoadOptions};

#[derive(Clone, Copy, clap::ValueEnum)]
enum Which {
    Plant,
    Controller,
    Sensors,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Mission {
    /// The shipped waypoints (the unit's start value)
    Default,
    /// `integration_tests::TWENTY_WAYPOINTS` (controller only)
    Custom,
}

/// Instantiate, set up, initialise and free one unit `n` times.
#[derive(clap::Parser)]
struct Args {
    #[arg(value_enum)]
    unit: Which,
    #[arg(value_enum)]
    mission: Mission,
    /// Instances
    n: u32,
}

fn main() {
    let args: Args = cmdline::parse();
    let file = match args.unit {
        Which::Plant => "auv_plant.fmu",
        Which::Controller => "auv_controller.fmu",
        Which::Sensors => "auv_sensors.fmu",
    };
    let fmu = Fmu::open(&packaged_fmu(file)).expect("open the unit");
    for _ in 0..args.n {
        let mut unit = fmu
            .instantiate("unit", LoadOptions::default())
            .expect("instantiate");
        if let (Which::Controller, Mission::Custom) = (args.unit, args.mission) {
            unit.set_string("waypoints", TWENTY_WAYPOINTS)
                .expect("set the waypoints");
        }
        unit.setup(0.0, 400.0).expect("set up and initialise");
    }
    println!("{} instances", args.n);
}
