//! One closed-loop mission, described once, flown by every engine.
//!
//! A [`Scenario`] is everything that decides a mission's outcome: the communication step and
//! length, the plant's start state and coefficients, the ocean current, the control law and the
//! error of its model, and the navigation sensors between plant and controller. The experiments
//! (E1–E4), the many-run studies and the Python/Dask engine all describe their runs with it, and
//! fly them through the two engines here:
//!
//! - [`Scenario::run_rust`]: the pure-Rust closed loop ([`control::mission`]);
//! - [`Scenario::master`] / [`Scenario::run_fmu`]: the packaged units (`auv_plant`,
//!   `auv_controller`, and `auv_sensors` when the scenario has sensors) in the runner's master.
//!
//! The mapping from a scenario to the units' variables is [`Scenario::start_values`], and only
//! there: the Rust FMU engine applies it, and [`Scenario::to_json`] hands the same list to the
//! Python engine (`python/auv_study`), which sets each value by name without knowing what it
//! means. Both loops fly the same path: the default mission ([`default_trajectory`], the
//! controller unit's default `waypoints`), continuing straight past its end.
//!
//! Units: SI throughout (m, s, rad, m/s, rad/s); the state is `[x y z φ θ ψ u v w p q r]`
//! (NED position, ZYX Euler angles, body-frame velocities), as in [`model::physics`].

use std::path::{Path, PathBuf};

use control::guidance::wrap_to_pi;
use control::mission::{default_trajectory, CurrentProfile, MissionConfig, MissionLog, Sample};
use control::trajectory::{
    EndOfPath, PathErrors, Trajectory, Waypoints, DEFAULT_ACCEL_TIME, DEFAULT_CRUISE_SPEED,
};
use control::{Command, Controller, ControllerParams, Diagnostics, ErrorPattern, Law};
use model::actuators::{ActuatorParams, Actuators, ACTUATOR_PARAMETERS};
use model::physics::{Current, State, STATE_NAMES};
use model::sensors::SensorConfig;
use model::{Vehicle, VehicleParams, PARAMETERS};

mod presets;
pub use presets::PlantPreset;
mod true_errors;
pub use true_errors::TrueErrors;

/// The excitation mission (`missions/excitation.txt`: turns both ways, a dive and climbs), in
/// the project's waypoint format.
pub const EXCITATION_MISSION: &str = include_str!("../../missions/excitation.txt");

/// [`EXCITATION_MISSION`]'s waypoints.
pub fn excitation_mission() -> Waypoints {
    Waypoints::parse(EXCITATION_MISSION).expect("the shipped excitation mission parses")
}
use runner::{connect_system, Fmu, LoadOptions, Master, Recorder, RunnerError, WarmStarts};

pub mod mss;

/// The plant's current inputs, north, east, down (m/s).
pub const CURRENT_INPUTS: [&str; 3] = ["current_north", "current_east", "current_down"];

/// The three units a scenario uses, under their instance names in a master.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Role {
    Plant,
    Controller,
    Sensors,
}

impl Role {
    /// The instance name (also the prefix of the master's columns: `plant.x`).
    pub const fn instance_name(self) -> &'static str {
        match self {
            Role::Plant => "plant",
            Role::Controller => "controller",
            Role::Sensors => "sensors",
        }
    }

    /// The packaged unit's file name (`cargo xtask fmu` writes them to `target/fmu`).
    pub const fn file_name(self) -> &'static str {
        match self {
            Role::Plant => "auv_plant.fmu",
            Role::Controller => "auv_controller.fmu",
            Role::Sensors => "auv_sensors.fmu",
        }
    }
}

/// A start value of a unit's parameter or input, as the unit's variable type wants it.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    String(String),
}

/// How a time-varying current ([`Scenario::current_profile`]) reaches the plant unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CurrentRoute {
    /// The master sets the plant's [`CURRENT_INPUTS`] to the profile's value at every
    /// communication point ([`Master::drive`]).
    #[default]
    Driven,
    /// The plant reads the profile itself from its `current_schedule` parameter (a start
    /// value; the inputs stay 0): what a master that cannot drive inputs over time flies, from
    /// parameter values alone (the SSP's E6 parameter sets).
    Scheduled,
}

/// The plant unit's parameter that holds a current over time (`model::current::CurrentProfile`'s
/// text form), added to its current inputs.
pub const CURRENT_SCHEDULE: &str = "current_schedule";

/// One value to set on one unit before initialization.
#[derive(Debug, Clone, PartialEq)]
pub struct StartValue {
    pub unit: Role,
    /// The unit's variable name (its model description's, e.g. `x0`, `law`, `q_white`).
    pub name: String,
    pub value: Value,
}

/// A closed-loop mission. [`Scenario::paper`] is the paper's nominal one.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Mission length (s).
    pub duration: f64,
    /// Communication step (s): the controller's sample time.
    pub step: f64,
    /// The plant's RK4 step (s): each communication step is split into equal steps no longer
    /// than this (the plant unit's `step`).
    pub plant_step: f64,
    /// The plant's state at `t = 0`.
    pub initial_state: State,
    /// Constant ocean current, NED (m/s): the velocity of the water.
    pub current: Current,
    /// A current that varies in time (piecewise linear), in place of [`Self::current`]: both
    /// engines set the plant's current to its value at every communication point (the FMU
    /// engine drives the plant's `current_*` inputs, [`Master::drive`]). `None`: the constant
    /// `current`, exactly as without this field.
    pub current_profile: Option<CurrentProfile>,
    /// Plant coefficients that differ from the REMUS 100 preset: (name in [`PARAMETERS`],
    /// value in its unit). The controller's model stays the preset (with [`Self::model_error`]).
    pub plant: Vec<(&'static str, f64)>,
    pub law: Law,
    /// Relative error ε of the hydrodynamic coefficients of the controller's model (0.1 =
    /// 10 %), spread by [`Self::model_error_pattern`].
    pub model_error: f64,
    pub model_error_pattern: ErrorPattern,
    /// The navigation sensors between plant and controller; `None`: the controller reads the
    /// plant's true state (two units).
    pub sensors: Option<SensorConfig>,
    /// The plant's actuator options (fin and thruster lags, propeller map); the default is every
    /// option off, Prestero's plant ([`model::actuators`]).
    pub actuators: ActuatorParams,
    /// The controller's thrust limit (N, its `max_thrust`).
    pub max_thrust: f64,
    /// The waypoints flown (the controller unit's `waypoints`); `None`: the default mission.
    pub mission: Option<Waypoints>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self::paper()
    }
}

impl Scenario {
    /// The paper's nominal mission: 400 s with 0.02 s steps, the extended law on an exact model,
    /// starting at rest at the first waypoint heading along the path, no current, ideal sensors.
    pub fn paper() -> Self {
        let config = MissionConfig::for_trajectory(&default_trajectory());
        Self {
            duration: config.duration,
            step: config.step,
            plant_step: config.plant_step,
            initial_state: config.initial_state,
            current: config.current,
            current_profile: None,
            plant: Vec::new(),
            law: Law::DynamicStateFeedback,
            model_error: 0.0,
            model_error_pattern: ErrorPattern::Uniform,
            sensors: None,
            actuators: ActuatorParams::default(),
            max_thrust: ControllerParams::default().limits.max_thrust,
            mission: None,
        }
    }

    /// This scenario on the path through `waypoints` (the default speed profile, continuing
    /// straight past the end), starting at rest at the first waypoint heading along the path.
    pub fn with_mission(mut self, waypoints: Waypoints) -> Result<Self, String> {
        self.mission = Some(waypoints);
        let config = MissionConfig::for_trajectory(&self.trajectory()?);
        self.initial_state = config.initial_state;
        let current = self.current;
        Ok(self.with_current(current))
    }

    /// The path and speed profile flown: the default mission's, or [`Self::mission`]'s with the
    /// default speed profile (as the controller unit builds it from `waypoints`).
    pub fn trajectory(&self) -> Result<Trajectory, String> {
        match &self.mission {
            None => Ok(default_trajectory()),
            Some(w) => Trajectory::new(w.clone(), DEFAULT_CRUISE_SPEED, DEFAULT_ACCEL_TIME)
                .map(|t| t.with_end_of_path(EndOfPath::Continue))
                .map_err(|e| format!("mission: {e}")),
        }
    }

    /// This scenario flown with `law`.
    pub fn with_law(mut self, law: Law) -> Self {
        self.law = law;
        self
    }

    /// Sets a constant current and starts the vehicle at rest in the water, drifting with it
    /// ([`MissionConfig::with_current`]).
    pub fn with_current(mut self, current: Current) -> Self {
        self.current = current;
        self.initial_state = self.mission_config().with_current(current).initial_state;
        self
    }

    /// Sets a time-varying current and starts the vehicle at rest in the water at `t = 0`,
    /// drifting with the profile's first value; [`Self::current`] becomes that value too.
    pub fn with_current_profile(mut self, profile: CurrentProfile) -> Self {
        self = self.with_current(profile.at(0.0));
        self.current_profile = Some(profile);
        self
    }

    /// The current the mission flies in: the profile, or the constant current as a profile.
    pub fn current_over_time(&self) -> CurrentProfile {
        self.current_profile
            .clone()
            .unwrap_or_else(|| CurrentProfile::constant(self.current))
    }

    /// The pure-Rust loop's settings.
    pub fn mission_config(&self) -> MissionConfig {
        // The start state is the scenario's own, so the trajectory only sets defaults here.
        let mut config = MissionConfig::for_trajectory(
            &self.trajectory().unwrap_or_else(|_| default_trajectory()),
        );
        config.duration = self.duration;
        config.step = self.step;
        config.plant_step = self.plant_step;
        config.current = self.current;
        config.initial_state = self.initial_state;
        config.noise = None; // the sensors are `self.sensors`
        config
    }

    /// The controller's settings: the defaults (the unit's defaults) with this law and model
    /// error.
    pub fn controller_params(&self) -> ControllerParams {
        let mut params = ControllerParams {
            law: self.law,
            model_error: self.model_error,
            model_error_pattern: self.model_error_pattern,
            ..Default::default()
        };
        params.limits.max_thrust = self.max_thrust;
        params
    }

    /// This scenario on the plant of `preset` ([`PlantPreset::apply`]).
    pub fn with_plant_preset(mut self, preset: PlantPreset) -> Self {
        preset.apply(&mut self);
        self
    }

    /// The plant's full, validated parameter set: the REMUS 100 preset with [`Self::plant`].
    pub fn plant_params(&self) -> Result<VehicleParams, String> {
        let mut values = model::vehicle::REMUS100_VALUES;
        for &(name, v) in &self.plant {
            let i = PARAMETERS
                .iter()
                .position(|p| p.name == name)
                .ok_or_else(|| format!("plant: no coefficient `{name}`"))?;
            values[i] = v;
        }
        let p = VehicleParams::from_array(&values);
        p.validate().map_err(|e| format!("plant: {e}"))?;
        Ok(p)
    }

    /// The units this scenario needs, in the master's order.
    pub fn roles(&self) -> Vec<Role> {
        let mut roles = vec![Role::Plant, Role::Controller];
        if self.sensors.is_some() {
            roles.push(Role::Sensors);
        }
        roles
    }

    /// What every unit must be set to before initialization for this scenario: the one
    /// mapping from a scenario to the units' variables (the FMU engines of Rust and Python both
    /// apply exactly this list). Values equal to a unit's default are included too, so the list
    /// does not depend on the defaults of the unit it is applied to.
    pub fn start_values(&self) -> Vec<StartValue> {
        self.start_values_for(CurrentRoute::Driven)
    }

    /// [`Self::start_values`] for a time-varying current delivered by `route`: with
    /// [`CurrentRoute::Scheduled`] the plant's current inputs are 0 and its
    /// [`CURRENT_SCHEDULE`] is the profile (a constant current stays on the inputs).
    pub fn start_values_for(&self, route: CurrentRoute) -> Vec<StartValue> {
        let scheduled = match (&self.current_profile, route) {
            (Some(profile), CurrentRoute::Scheduled) => Some(profile),
            _ => None,
        };
        let mut out = Vec::new();
        let mut put = |unit, name: String, value| out.push(StartValue { unit, name, value });
        for (name, &v) in STATE_NAMES.iter().zip(&self.initial_state) {
            put(Role::Plant, format!("{name}0"), Value::Real(v));
        }
        put(Role::Plant, "step".into(), Value::Real(self.plant_step));
        // With a profile, the inputs start at its first value (the master drives them on), or
        // are 0 and the plant reads the profile from its schedule.
        let current = match scheduled {
            None => self.current_over_time().at(0.0),
            Some(_) => [0.0; 3],
        };
        for (name, &v) in CURRENT_INPUTS.iter().zip(&current) {
            put(Role::Plant, (*name).to_owned(), Value::Real(v));
        }
        if let Some(profile) = scheduled {
            put(
                Role::Plant,
                CURRENT_SCHEDULE.to_owned(),
                Value::String(profile.to_text()),
            );
        }
        for &(name, v) in &self.plant {
            put(Role::Plant, name.to_owned(), Value::Real(v));
        }
        for (info, v) in ACTUATOR_PARAMETERS.iter().zip(self.actuators.to_array()) {
            put(Role::Plant, info.name.to_owned(), Value::Real(v));
        }
        put(
            Role::Plant,
            "propeller_model".into(),
            Value::Integer(self.actuators.propeller_model.to_integer()),
        );
        put(
            Role::Controller,
            "max_thrust".into(),
            Value::Real(self.max_thrust),
        );
        if let Some(w) = &self.mission {
            put(
                Role::Controller,
                "waypoints".into(),
                Value::String(w.to_fmu_string()),
            );
        }
        put(
            Role::Controller,
            "law".into(),
            Value::Integer(self.law.number()),
        );
        put(
            Role::Controller,
            "model_error".into(),
            Value::Real(self.model_error),
        );
        put(
            Role::Controller,
            "model_error_pattern".into(),
            Value::Integer(self.model_error_pattern.to_integer()),
        );
        if let Some(config) = &self.sensors {
            // Per-channel parameters, not a preset.
            put(Role::Sensors, "preset".into(), Value::Integer(0));
            let (low, high) = config.seed_halves();
            put(Role::Sensors, "seed".into(), Value::Integer(low));
            put(Role::Sensors, "seed_high".into(), Value::Integer(high));
            for (name, v) in config.named_values() {
                put(Role::Sensors, name, Value::Real(v));
            }
        }
        out
    }

    /// The scenario as the Python engine reads it: `{"duration", "step", "units": {instance
    /// name: {variable: value}}}` (Integer values as JSON integers; floats in shortest
    /// round-trip form, so Python reads the same `f64`), and with a time-varying current
    /// `"current_profile": [[t, north, east, down], …]`, the table that drives the plant's
    /// [`CURRENT_INPUTS`] at every communication point, and `"current_inputs"`, their names;
    /// `"true_error_meter"`: {controller variable: value}, [`TrueErrors::METER_VALUES`], how
    /// that engine measures the true errors of a run with sensor noise.
    pub fn to_json(&self) -> serde_json::Value {
        let mut units = serde_json::Map::new();
        for role in self.roles() {
            units.insert(
                role.instance_name().to_owned(),
                serde_json::Value::Object(serde_json::Map::new()),
            );
        }
        for s in self.start_values() {
            let value = match s.value {
                Value::Real(v) => serde_json::Value::from(v),
                Value::Integer(i) => serde_json::Value::from(i),
                Value::String(text) => serde_json::Value::from(text),
            };
            if let Some(serde_json::Value::Object(m)) = units.get_mut(s.unit.instance_name()) {
                m.insert(s.name, value);
            }
        }
        let mut json = serde_json::json!({
            "duration": self.duration,
            "step": self.step,
            "units": units,
            "true_error_meter": TrueErrors::METER_VALUES
                .iter()
                .map(|&(name, v)| (name.to_owned(), serde_json::Value::from(v)))
                .collect::<serde_json::Map<_, _>>(),
        });
        if let Some(profile) = &self.current_profile {
            let table: Vec<[f64; 4]> = profile
                .points()
                .iter()
                .map(|&(t, c)| [t, c[0], c[1], c[2]])
                .collect();
            json["current_profile"] = serde_json::json!(table);
            // The plant inputs the table drives, in its columns' order.
            json["current_inputs"] = serde_json::json!(CURRENT_INPUTS);
        }
        json
    }

    /// Flies the scenario in the pure-Rust closed loop: the plant of [`Self::plant_params`],
    /// the controller of [`Self::controller_params`] on the REMUS 100 model, the sensors of
    /// [`Self::sensors`]. A plant or controller error mid-mission is the log's `failure`; an
    /// error before the first step (an invalid plant or controller) is `Err`.
    pub fn run_rust(&self) -> Result<MissionLog, String> {
        self.run_rust_observed(&mut |_, _| {})
    }

    /// [`Self::run_rust`] handing `observe` each sample with the controller right after its
    /// output there ([`control::mission::run_observed`]).
    pub fn run_rust_observed(
        &self,
        observe: &mut dyn FnMut(&Sample, &Controller),
    ) -> Result<MissionLog, String> {
        let plant = Vehicle::new(self.plant_params()?).map_err(|e| format!("plant: {e}"))?;
        let actuators = Actuators::new(self.actuators).map_err(|e| format!("plant: {e}"))?;
        let mut controller = Controller::new(
            self.controller_params(),
            &VehicleParams::remus100(),
            self.trajectory()?,
        )
        .map_err(|e| format!("controller: {e}"))?;
        Ok(control::mission::run_observed(
            &plant,
            &actuators,
            &mut controller,
            &self.mission_config(),
            self.sensors.as_ref(),
            &self.current_over_time(),
            observe,
        ))
    }

    /// Instantiates the units of `fmus`, sets [`Self::start_values`] and wires them
    /// ([`connect_system`]: with sensors, the controller's `x` is fed by `measured_x`); a
    /// [`Self::current_profile`] drives the plant's [`CURRENT_INPUTS`]. Run it
    /// with [`Self::fly`] (or `master.run(0.0, duration, step, …)`).
    pub fn master(&self, fmus: &OpenFmus, options: LoadOptions) -> Result<Master, String> {
        self.master_via(fmus, options, CurrentRoute::Driven)
    }

    /// [`Self::master`] with a time-varying current delivered by `route`
    /// ([`CurrentRoute::Scheduled`]: no input is driven, the plant reads its schedule).
    pub fn master_via(
        &self,
        fmus: &OpenFmus,
        options: LoadOptions,
        route: CurrentRoute,
    ) -> Result<Master, String> {
        let e = |e: RunnerError| e.to_string();
        let roles = self.roles();
        let mut units = Vec::new();
        for &role in &roles {
            units.push(
                fmus.get(role)
                    .instantiate(role.instance_name(), options)
                    .map_err(e)?,
            );
        }
        for s in self.start_values_for(route) {
            let Some(k) = roles.iter().position(|&r| r == s.unit) else {
                continue; // start_values only names units of `roles`
            };
            let unit = &mut units[k];
            match &s.value {
                Value::Real(v) => unit.set_real(&s.name, *v),
                Value::Integer(i) => unit.set_integer(&s.name, *i),
                Value::String(text) => unit.set_string(&s.name, text),
            }
            .map_err(e)?;
        }
        let connections = connect_system(&units.iter().collect::<Vec<_>>());
        let mut master = Master::new(units, connections).map_err(e)?;
        if let Some(profile) = self
            .current_profile
            .as_ref()
            .filter(|_| route == CurrentRoute::Driven)
        {
            let profile = std::sync::Arc::new(profile.clone());
            for (k, name) in CURRENT_INPUTS.iter().enumerate() {
                let profile = std::sync::Arc::clone(&profile);
                master
                    .drive(Role::Plant.instance_name(), name, move |t| profile.at(t)[k])
                    .map_err(e)?;
            }
        }
        if let Some(store) = &fmus.warm_starts {
            master.set_warm_starts(store.clone());
        }
        Ok(master)
    }

    /// Runs `master` (from [`Self::master`]) over the scenario, `recorder` receiving the
    /// outputs at every communication point (`0, h, 2h, …, duration`).
    pub fn fly<R: Recorder + ?Sized>(
        &self,
        master: &mut Master,
        recorder: &mut R,
    ) -> Result<(), RunnerError> {
        master
            .run(0.0, self.duration, self.step, recorder)
            .map(|_| ())
    }

    /// Flies the scenario through the packaged units and rebuilds the mission log from their
    /// outputs ([`LOG_COLUMNS`]), so it compares sample by sample with [`Self::run_rust`]
    /// (`γ` is not a unit output and stays 0). A unit error mid-mission is the log's
    /// `failure`.
    pub fn run_fmu(&self, fmus: &OpenFmus) -> Result<MissionLog, String> {
        self.run_fmu_via(fmus, CurrentRoute::Driven)
    }

    /// [`Self::run_fmu`] with a time-varying current delivered by `route`.
    pub fn run_fmu_via(&self, fmus: &OpenFmus, route: CurrentRoute) -> Result<MissionLog, String> {
        let mut master = self.master_via(fmus, LoadOptions::default(), route)?;
        // Only what the log needs is read from the units (and what they feed each other).
        master.record(&LOG_COLUMNS).map_err(|e| e.to_string())?;
        let mut log = LogRecorder::new();
        let result = self.fly(&mut master, &mut log);
        Ok(MissionLog {
            samples: log.samples,
            failure: result.err().map(|err| err.to_string()),
        })
    }
}

/// The packaged units, by role.
#[derive(Debug, Clone)]
pub struct Fmus {
    pub plant: PathBuf,
    pub controller: PathBuf,
    pub sensors: PathBuf,
}

impl Fmus {
    /// `auv_plant.fmu`, `auv_controller.fmu` and `auv_sensors.fmu` in `dir` (`target/fmu` after
    /// `cargo xtask fmu`); each must exist.
    pub fn in_dir(dir: &Path) -> Result<Self, String> {
        let f = Self {
            plant: dir.join(Role::Plant.file_name()),
            controller: dir.join(Role::Controller.file_name()),
            sensors: dir.join(Role::Sensors.file_name()),
        };
        for p in [&f.plant, &f.controller, &f.sensors] {
            if !p.is_file() {
                return Err(format!("{} is missing: run `cargo xtask fmu`", p.display()));
            }
        }
        Ok(f)
    }

    pub fn path(&self, role: Role) -> &Path {
        match role {
            Role::Plant => &self.plant,
            Role::Controller => &self.controller,
            Role::Sensors => &self.sensors,
        }
    }

    /// Unpacks and loads the three units once ([`runner::Fmu::open`]): every scenario flown
    /// from the result instantiates them without unzipping, parsing or linking again.
    pub fn open(&self) -> Result<OpenFmus, String> {
        let open = |p: &Path| Fmu::open(p).map_err(|e| e.to_string());
        Ok(OpenFmus {
            plant: open(&self.plant)?,
            controller: open(&self.controller)?,
            sensors: open(&self.sensors)?,
            warm_starts: None,
        })
    }
}

/// The packaged units unpacked and loaded ([`Fmus::open`]), shared by any number of scenarios
/// and threads.
#[derive(Clone)]
pub struct OpenFmus {
    pub plant: Fmu,
    pub controller: Fmu,
    pub sensors: Fmu,
    /// When set, every master of [`Scenario::master`] restores units from these post-
    /// initialization states where it can ([`runner::Master::set_warm_starts`]).
    pub warm_starts: Option<WarmStarts>,
}

impl OpenFmus {
    /// The same units, their masters warm-started from one shared store.
    pub fn with_warm_starts(mut self) -> Self {
        self.warm_starts = Some(WarmStarts::new());
        self
    }

    pub fn get(&self, role: Role) -> &Fmu {
        match role {
            Role::Plant => &self.plant,
            Role::Controller => &self.controller,
            Role::Sensors => &self.sensors,
        }
    }
}

/// The master's columns a mission log is rebuilt from (the plant's true state, the
/// controller's command, references, path errors and saturation flags).
pub const LOG_COLUMNS: [&str; 27] = [
    "plant.x",
    "plant.y",
    "plant.z",
    "plant.phi",
    "plant.theta",
    "plant.psi",
    "plant.u",
    "plant.v",
    "plant.w",
    "plant.p",
    "plant.q",
    "plant.r",
    "controller.thrust",
    "controller.stern_plane",
    "controller.rudder",
    "controller.x_ref",
    "controller.y_ref",
    "controller.z_ref",
    "controller.theta_ref",
    "controller.psi_ref",
    "controller.u_ref",
    "controller.along_track_error",
    "controller.cross_track_error",
    "controller.vertical_error",
    "controller.saturated_thrust",
    "controller.saturated_stern_plane",
    "controller.saturated_rudder",
];

/// A [`Recorder`] that builds the mission's [`Sample`]s from the units' outputs, recorded as
/// [`LOG_COLUMNS`] in that order ([`Master::record`]; the master checks the columns it names).
struct LogRecorder {
    columns: Vec<String>,
    samples: Vec<Sample>,
}

impl LogRecorder {
    fn new() -> Self {
        Self {
            columns: LOG_COLUMNS.iter().map(|c| c.to_string()).collect(),
            samples: Vec::new(),
        }
    }
}

impl Recorder for LogRecorder {
    fn columns(&self) -> Option<&[String]> {
        Some(&self.columns)
    }

    fn record(&mut self, time: f64, values: &[f64]) -> Result<(), RunnerError> {
        let v: [f64; LOG_COLUMNS.len()] = std::array::from_fn(|i| values[i]);
        let state: State = std::array::from_fn(|i| v[i]);
        let [thrust, stern_plane, rudder, x_ref, y_ref, z_ref, theta_ref, psi_ref, u_ref, along_track, cross_track, vertical, sat_thrust, sat_stern, sat_rudder] =
            std::array::from_fn(|i| v[12 + i]);
        self.samples.push(Sample {
            time,
            state,
            command: Command {
                thrust,
                stern_plane,
                rudder,
            },
            diagnostics: Diagnostics {
                position_ref: [x_ref, y_ref, z_ref],
                theta_ref,
                psi_ref,
                u_ref,
                errors: PathErrors {
                    along_track,
                    cross_track,
                    vertical,
                },
                pitch_error: theta_ref - state[4],
                yaw_error: wrap_to_pi(psi_ref - state[5]),
                // The controller's own flags (Boolean outputs, exchanged as 0 / 1).
                saturated: [sat_thrust != 0.0, sat_stern != 0.0, sat_rudder != 0.0],
                gamma: [0.0; 3], // not a unit output
                waypoint_guidance: None,
            },
        });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_or_invalid_plant_coefficient_is_refused() {
        let mut s = Scenario::paper();
        s.plant = vec![("X_nonexistent", 1.0)];
        assert!(s.plant_params().unwrap_err().contains("X_nonexistent"));
        s.plant = vec![("mass", f64::NAN)];
        assert!(s.plant_params().is_err());
        assert!(s.run_rust().is_err());
    }

    #[test]
    fn the_json_form_carries_every_start_value_with_its_type() {
        let mut s = Scenario::paper()
            .with_law(Law::Adaptive)
            .with_current([0.1, -0.2, 0.0]);
        s.plant = vec![("X_uu", -2.0)];
        s.model_error_pattern = ErrorPattern::MixedSign { seed: 3 };
        s.sensors = Some(SensorConfig::from_noise(model::sensors::E4_NOISE));
        s = s.with_plant_preset(PlantPreset::Combined);
        s = s.with_mission(excitation_mission()).unwrap();
        let json = s.to_json();
        let values = s.start_values();
        let n: usize = ["plant", "controller", "sensors"]
            .iter()
            .map(|u| json["units"][u].as_object().map_or(0, |m| m.len()))
            .sum();
        assert_eq!(n, values.len(), "a start value is named twice");
        for v in &values {
            let j = &json["units"][v.unit.instance_name()][&v.name];
            match &v.value {
                Value::Real(x) => assert_eq!(j.as_f64().map(f64::to_bits), Some(x.to_bits())),
                Value::Integer(i) => assert_eq!(j.as_i64(), Some(i64::from(*i)), "{}", v.name),
                Value::String(text) => assert_eq!(j.as_str(), Some(text.as_str()), "{}", v.name),
            }
        }
        for (name, v) in TrueErrors::METER_VALUES {
            assert_eq!(json["true_error_meter"][name].as_f64(), Some(v), "{name}");
        }
        assert_eq!(json["duration"].as_f64(), Some(s.duration));
        assert_eq!(json["step"].as_f64(), Some(s.step));
        // Without sensors there is no sensor unit at all.
        s.sensors = None;
        assert!(s.to_json()["units"].get("sensors").is_none());
        assert_eq!(s.roles(), [Role::Plant, Role::Controller]);
    }

    /// A mission starts at its first waypoint heading along its path, and the controller
    /// flies it (its reference starts there too).
    #[test]
    fn a_mission_is_flown_from_its_start() {
        let s = Scenario::paper()
            .with_mission(excitation_mission())
            .unwrap();
        let tr = s.trajectory().unwrap();
        let r0 = tr.reference(0.0);
        assert_eq!(s.initial_state[..3], r0.position);
        assert_eq!(s.initial_state[5], r0.psi_path);
        assert!(s.start_values().iter().any(|v| v.name == "waypoints"
            && v.value == Value::String(s.mission.as_ref().unwrap().to_fmu_string())));
        let log = Scenario { duration: 2.0, ..s }.run_rust().unwrap();
        assert!(log.failure.is_none());
        assert_eq!(log.samples[0].diagnostics.position_ref, r0.position);
        // The default mission sets no waypoints (the unit's default).
        assert!(!Scenario::paper()
            .start_values()
            .iter()
            .any(|v| v.name == "waypoints"));
    }

    #[test]
    fn a_current_starts_the_vehicle_drifting_with_the_water() {
        let s = Scenario::paper().with_current([0.0, -0.5, 0.0]);
        let psi = s.initial_state[5];
        // Body-frame velocity of the water at heading ψ (level attitude).
        assert!((s.initial_state[6] - (-0.5 * psi.sin())).abs() < 1e-15);
        assert!((s.initial_state[7] - (-0.5 * psi.cos())).abs() < 1e-15);
        assert_eq!(s.initial_state[..6], Scenario::paper().initial_state[..6]);
    }
}
