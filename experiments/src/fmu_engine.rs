//! The engine that flies each case through the packaged FMUs (`target/fmu/*.fmu`) in the
//! project's Rust master ([`runner`]), so the paper's plots come from the real units.
//!
//! A case without sensor noise is plant → controller (two units); a case with noise (E4) puts
//! the sensor unit `auv_sensors` between them (three units, wired by [`connect_system`]: the
//! controller's `x` is fed by the sensors' `measured_x`), configured with the case's noise, so
//! the controller sees the same readings as in the pure-Rust loop ([`model::sensors`], the same
//! seed). The pure-Rust loop stays the cross-check (`tests/tests/fmu_sensors.rs`).

use std::path::{Path, PathBuf};

use control::guidance::wrap_to_pi;
use control::mission::{MissionConfig, MissionLog, Sample};
use control::trajectory::PathErrors;
use control::{Command, Diagnostics};
use model::physics::STATE_NAMES;
use model::sensors::SensorConfig;
use runner::{connect_system, Master, Trajectory, Unit};

use crate::{trajectory, Case};

const STEP: f64 = 0.02;

/// An engine over the FMUs in `dir` (`auv_plant.fmu`, `auv_controller.fmu`, `auv_sensors.fmu`).
pub struct FmuEngine {
    plant: PathBuf,
    controller: PathBuf,
    sensors: PathBuf,
}

/// Sets the sensor unit's parameters to `config` (per-channel parameters, `preset` 0).
pub fn configure_sensors(unit: &mut Unit, config: &SensorConfig) -> Result<(), String> {
    let e = |e: runner::RunnerError| e.to_string();
    unit.set_integer("preset", 0).map_err(e)?;
    let (low, high) = config.seed_halves();
    unit.set_integer("seed", low).map_err(e)?;
    unit.set_integer("seed_high", high).map_err(e)?;
    for (name, value) in config.named_values() {
        unit.set_real(&name, value).map_err(e)?;
    }
    Ok(())
}

impl FmuEngine {
    pub fn new(dir: &Path) -> Result<Self, String> {
        let plant = dir.join("auv_plant.fmu");
        let controller = dir.join("auv_controller.fmu");
        let sensors = dir.join("auv_sensors.fmu");
        for p in [&plant, &controller, &sensors] {
            if !p.exists() {
                return Err(format!("{} is missing: run `cargo xtask fmu`", p.display()));
            }
        }
        Ok(Self {
            plant,
            controller,
            sensors,
        })
    }

    /// One case through the FMUs: with the sensor unit between plant and controller when the
    /// case has sensor noise.
    pub fn run(&self, case: &Case) -> Result<MissionLog, String> {
        self.run_with_sensors(case, case.noise.map(SensorConfig::from_noise).as_ref())
    }

    /// One case through the FMUs, with the sensor unit configured as `sensors` between plant and
    /// controller (`None`: plant → controller directly; the case's own noise is not used).
    pub fn run_with_sensors(
        &self,
        case: &Case,
        sensors: Option<&SensorConfig>,
    ) -> Result<MissionLog, String> {
        let e = |e: runner::RunnerError| e.to_string();
        let mut plant = Unit::load(&self.plant, "plant").map_err(e)?;
        let mut controller = Unit::load(&self.controller, "controller").map_err(e)?;
        // Start as the pure-Rust missions do: at the first waypoint, drifting with the current.
        let x0 = MissionConfig::for_trajectory(&trajectory())
            .with_current(case.current)
            .initial_state;
        for (name, value) in STATE_NAMES.iter().zip(x0) {
            plant.set_real(&format!("{name}0"), value).map_err(e)?;
        }
        for (name, value) in ["current_north", "current_east", "current_down"]
            .iter()
            .zip(case.current)
        {
            plant.set_real(name, value).map_err(e)?;
        }
        controller
            .set_integer("law", case.law.number())
            .map_err(e)?;
        controller
            .set_real("model_error", case.model_error)
            .map_err(e)?;
        controller
            .set_integer("model_error_pattern", case.model_error_pattern.to_integer())
            .map_err(e)?;
        let mut units = vec![plant, controller];
        if let Some(config) = sensors {
            let mut unit = Unit::load(&self.sensors, "sensors").map_err(e)?;
            configure_sensors(&mut unit, config)?;
            units.push(unit);
        }
        let connections = connect_system(&units.iter().collect::<Vec<_>>());
        let mut master = Master::new(units, connections).map_err(e)?;
        master.record(&recorded_columns()).map_err(e)?;
        let mut rec = master.trajectory();
        let result = master.run(0.0, case.duration, STEP, &mut rec);
        let samples = samples(&rec)?;
        Ok(MissionLog {
            samples,
            failure: result.err().map(|err| err.to_string()),
        })
    }
}

/// The outputs [`samples`] reads (the master reads only these and the connected ones).
fn recorded_columns() -> Vec<String> {
    let plant = STATE_NAMES.iter().map(|n| format!("plant.{n}"));
    let controller = [
        "thrust",
        "stern_plane",
        "rudder",
        "x_ref",
        "y_ref",
        "z_ref",
        "theta_ref",
        "psi_ref",
        "u_ref",
        "along_track_error",
        "cross_track_error",
        "vertical_error",
        "saturated_thrust",
        "saturated_stern_plane",
        "saturated_rudder",
    ]
    .iter()
    .map(|n| format!("controller.{n}"));
    plant.chain(controller).collect()
}

/// Rebuilds the mission samples from the recorded FMU outputs.
fn samples(rec: &Trajectory) -> Result<Vec<Sample>, String> {
    let col = |name: &str| {
        rec.column(name)
            .ok_or_else(|| format!("no column `{name}` in the recording"))
    };
    let states: Vec<Vec<f64>> = STATE_NAMES
        .iter()
        .map(|n| col(&format!("plant.{n}")))
        .collect::<Result<_, _>>()?;
    let c = |n: &str| col(&format!("controller.{n}"));
    let (thrust, stern, rudder) = (c("thrust")?, c("stern_plane")?, c("rudder")?);
    let refs = [c("x_ref")?, c("y_ref")?, c("z_ref")?];
    let (theta_ref, psi_ref, u_ref) = (c("theta_ref")?, c("psi_ref")?, c("u_ref")?);
    let (along, cross, vertical) = (
        c("along_track_error")?,
        c("cross_track_error")?,
        c("vertical_error")?,
    );
    let saturated = [
        c("saturated_thrust")?,
        c("saturated_stern_plane")?,
        c("saturated_rudder")?,
    ];
    Ok((0..rec.time.len())
        .map(|k| {
            let state: [f64; 12] = std::array::from_fn(|i| states[i][k]);
            let command = Command {
                thrust: thrust[k],
                stern_plane: stern[k],
                rudder: rudder[k],
            };
            let diagnostics = Diagnostics {
                position_ref: [refs[0][k], refs[1][k], refs[2][k]],
                theta_ref: theta_ref[k],
                psi_ref: psi_ref[k],
                u_ref: u_ref[k],
                errors: PathErrors {
                    along_track: along[k],
                    cross_track: cross[k],
                    vertical: vertical[k],
                },
                pitch_error: theta_ref[k] - state[4],
                yaw_error: wrap_to_pi(psi_ref[k] - state[5]),
                // The controller's own flags (Boolean outputs, recorded as 0 / 1).
                saturated: std::array::from_fn(|i| saturated[i][k] != 0.0),
                gamma: [0.0; 3], // not an FMU output
            };
            Sample {
                time: rec.time[k],
                state,
                command,
                diagnostics,
            }
        })
        .collect())
}
