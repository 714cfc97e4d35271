//! The controller as an FMI 2.0 co-simulation unit, `auv_controller`: a model adapter and its
//! variable table over [`fmi_glue`]. All control is in [`model::control`].
//!
//! | value references | variables |
//! |---|---|
//! | 1–12 | inputs: the plant's 12 outputs, same names |
//! | 21–23 | outputs `thrust` (N), `stern_plane`, `rudder` (rad): the plant's inputs |
//! | 24–32 | diagnostics `x_ref y_ref z_ref theta_ref psi_ref u_ref`, `along_track_error`, `cross_track_error`, `vertical_error` |
//! | 40–61 | parameters: `law`, gains, λ, guidance, `model_error`, speed profile, limits, `waypoints` |
//! | 62 | parameter `model_error_pattern` (0 = uniform, n ≥ 1 = mixed signs with seed n) |
//! | 70–79 | parameters of law 4: `adapt_lambda_*`, `adapt_k_*`, `adapt_gamma`, `adapt_sigma`, `adapt_dead_zone`, `adapt_bound` |
//! | 100… | parameters: the controller's own (nominal) vehicle model, same names as the plant's |
//! | 200… | outputs `estimate_<coefficient>`: law 4's current estimates (other laws: the fixed model) |
//!
//! The outputs at a communication point are computed from the inputs set at that point
//! (direct feed-through, declared in `ModelStructure`), so a Gauss–Seidel master that reads the
//! plant first gets the command without delay; `doStep` then advances the controller's
//! internal states (γ filter, integrals, guidance filter) with those inputs held.

use fmi_glue::state_bytes::{StateReader, StateWriter};
use fmi_glue::{
    no_such_variable, BaseUnit, Capabilities, CoSimModel, DefaultExperiment, Logger, ModelError,
    ModelInfo, StepOutcome, Unit, Variable,
};
use model::control::{
    AdaptiveParams, Command, Controller, ControllerParams, Diagnostics, ErrorPattern, Law,
};
use model::physics::ADAPTIVE_ESTIMATES;
use model::physics::{State, STATE_NAMES, STATE_UNITS};
use model::trajectory::{EndOfPath, Trajectory, Waypoints, DEFAULT_WAYPOINTS};
use model::vehicle::REMUS100_VALUES;
use model::{VehicleParams, N_PARAMETERS, PARAMETERS};

/// Value references.
pub mod vr {
    pub const INPUTS: u32 = 1;
    pub const OUTPUTS: u32 = 21;
    pub const LAW: u32 = 40;
    pub const REALS: u32 = 41;
    pub const WAYPOINTS: u32 = 61;
    pub const MODEL_ERROR_PATTERN: u32 = 62;
    pub const ADAPTIVE: u32 = 70;
    pub const MODEL: u32 = 100;
    pub const ESTIMATES: u32 = 200;
}

const OUTPUT_NAMES: [&str; 12] = [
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
];
const OUTPUT_UNITS: [&str; 12] = [
    "N", "rad", "rad", "m", "m", "m", "rad", "rad", "m/s", "m", "m", "m",
];
const OUTPUT_DOCS: [&str; 12] = [
    "propeller thrust command",
    "stern-plane command (positive pitches the nose down)",
    "rudder command (positive turns to port)",
    "reference position, north",
    "reference position, east",
    "reference position, down",
    "pitch reference after LOS guidance",
    "heading reference after LOS guidance (unwrapped)",
    "reference speed along the path",
    "along-track error t'(p_ref - p): positive when behind",
    "cross-track error: positive when to starboard of the path",
    "vertical error: positive when below the path",
];

/// Real parameters: name, unit, description, default (from `ControllerParams::default()`).
const REAL_PARAMS: [(&str, &str, &str, f64); 20] = [
    (
        "k_p_along",
        "1/s2",
        "error stiffness K_P, along-track",
        0.16,
    ),
    ("k_p_pitch", "1/s2", "error stiffness K_P, pitch", 1.0),
    ("k_p_yaw", "1/s2", "error stiffness K_P, yaw", 1.0),
    ("k_d_along", "1/s", "error damping K_D, along-track", 0.8),
    ("k_d_pitch", "1/s", "error damping K_D, pitch", 2.0),
    ("k_d_yaw", "1/s", "error damping K_D, yaw", 2.0),
    (
        "lambda_along",
        "1/s",
        "gamma-filter pole lambda, along-track",
        1.0,
    ),
    (
        "lambda_pitch",
        "1/s",
        "gamma-filter pole lambda, pitch",
        2.0,
    ),
    ("lambda_yaw", "1/s", "gamma-filter pole lambda, yaw", 2.0),
    (
        "ilos_gain",
        "1",
        "integral-LOS gain kappa (law 3 only)",
        0.1,
    ),
    (
        "lookahead",
        "m",
        "LOS lookahead distance (horizontal and vertical)",
        10.0,
    ),
    (
        "max_pitch",
        "rad",
        "limit of the pitch reference",
        0.5235987755982988,
    ),
    (
        "model_error",
        "1",
        "relative error of the controller's model (0.1 = +10 %)",
        0.0,
    ),
    ("cruise_speed", "m/s", "cruise speed of the reference", 1.5),
    (
        "accel_time",
        "s",
        "time of the smooth acceleration from rest to cruise",
        50.0,
    ),
    (
        "max_fin",
        "rad",
        "fin deflection limit (both fins)",
        0.23736477827122882,
    ),
    (
        "max_fin_rate",
        "rad/s",
        "fin rate limit",
        0.5235987755982988,
    ),
    ("min_thrust", "N", "thrust lower limit", 0.0),
    ("max_thrust", "N", "thrust upper limit", 10.0),
    (
        "speed_floor",
        "m/s",
        "surge speed floor used in B_a (fins have no authority at rest)",
        0.5,
    ),
];
const N_REALS: usize = REAL_PARAMS.len();

/// Law 4's real parameters (defaults from `AdaptiveParams::default()`, checked by a test).
const ADAPTIVE_PARAMS: [(&str, &str, &str, f64); 10] = [
    (
        "adapt_lambda_along",
        "1/s",
        "law 4: sliding-surface pole Lambda, along-track",
        0.4,
    ),
    (
        "adapt_lambda_pitch",
        "1/s",
        "law 4: sliding-surface pole Lambda, pitch",
        1.0,
    ),
    (
        "adapt_lambda_yaw",
        "1/s",
        "law 4: sliding-surface pole Lambda, yaw",
        1.0,
    ),
    (
        "adapt_k_along",
        "1/s",
        "law 4: sliding-variable gain k (K = m_ii k), along-track",
        0.4,
    ),
    (
        "adapt_k_pitch",
        "1/s",
        "law 4: sliding-variable gain k (K = m_ii k), pitch",
        1.0,
    ),
    (
        "adapt_k_yaw",
        "1/s",
        "law 4: sliding-variable gain k (K = m_ii k), yaw",
        1.0,
    ),
    (
        "adapt_gamma",
        "1/J",
        "law 4: adaptation rate gamma (Gamma = gamma diag(theta_0^2)); 0 = no adaptation",
        1.0,
    ),
    (
        "adapt_sigma",
        "1/s",
        "law 4: sigma-modification (leakage of the estimates to the prior)",
        1e-3,
    ),
    (
        "adapt_dead_zone",
        "1",
        "law 4: dead zone on the normalised sliding variable",
        0.01,
    ),
    (
        "adapt_bound",
        "1",
        "law 4: each estimate stays within this factor of its prior (same sign)",
        4.0,
    ),
];
const N_ADAPTIVE_PARAMS: usize = ADAPTIVE_PARAMS.len();
const N_ESTIMATES: usize = ADAPTIVE_ESTIMATES.len();
const N_VARIABLES: usize =
    12 + 12 + 1 + N_REALS + 1 + 1 + N_ADAPTIVE_PARAMS + N_PARAMETERS + N_ESTIMATES;

const fn table() -> [Variable; N_VARIABLES] {
    let mut t = [Variable::real_input("", 0, 0.0); N_VARIABLES];
    let mut k = 0;
    let mut i = 0;
    while i < 12 {
        t[k] = Variable::real_input(STATE_NAMES[i], vr::INPUTS + i as u32, 0.0)
            .unit(STATE_UNITS[i])
            .description("measured plant state (connect to the plant output of the same name)");
        k += 1;
        i += 1;
    }
    i = 0;
    while i < 12 {
        // No `depends_on`: every output depends on the inputs (direct feed-through).
        t[k] = Variable::real_output(OUTPUT_NAMES[i], vr::OUTPUTS + i as u32, 0.0)
            .unit(OUTPUT_UNITS[i])
            .description(OUTPUT_DOCS[i]);
        k += 1;
        i += 1;
    }
    t[k] = Variable::integer_parameter("law", vr::LAW, 1)
        .range(Law::NUMBER_RANGE.0, Law::NUMBER_RANGE.1)
        .description(Law::CATALOGUE);
    k += 1;
    i = 0;
    while i < N_REALS {
        let (name, unit, doc, start) = REAL_PARAMS[i];
        t[k] = Variable::real_parameter(name, vr::REALS + i as u32, start)
            .unit(unit)
            .description(doc);
        k += 1;
        i += 1;
    }
    t[k] = Variable::string_parameter("waypoints", vr::WAYPOINTS, DEFAULT_WAYPOINTS).description(
        "waypoints in NED (m) as \"x,y,z;x,y,z;...\"; the vehicle starts at the first",
    );
    k += 1;
    t[k] = Variable::integer_parameter("model_error_pattern", vr::MODEL_ERROR_PATTERN, 0)
        .range(0, i32::MAX)
        .description(
            "how model_error spreads over the hydrodynamic coefficients: 0 = all by 1 + eps, \
             n >= 1 = each by 1 +- eps with signs from seed n",
        );
    k += 1;
    i = 0;
    while i < N_ADAPTIVE_PARAMS {
        let (name, unit, doc, start) = ADAPTIVE_PARAMS[i];
        t[k] = Variable::real_parameter(name, vr::ADAPTIVE + i as u32, start)
            .unit(unit)
            .description(doc);
        k += 1;
        i += 1;
    }
    i = 0;
    while i < N_PARAMETERS {
        t[k] =
            Variable::real_parameter(PARAMETERS[i].name, vr::MODEL + i as u32, REMUS100_VALUES[i])
                .unit(PARAMETERS[i].unit)
                .description(PARAMETERS[i].description);
        k += 1;
        i += 1;
    }
    i = 0;
    while i < N_ESTIMATES {
        let (name, param, doc) = ADAPTIVE_ESTIMATES[i];
        t[k] = Variable::real_output(name, vr::ESTIMATES + i as u32, REMUS100_VALUES[param])
            .unit(PARAMETERS[param].unit)
            .description(doc);
        k += 1;
        i += 1;
    }
    t
}

/// The variable table: the single source of value references, the XML and the docs.
pub static VARIABLES: [Variable; N_VARIABLES] = table();

/// One controller instance.
#[derive(Clone, Debug)]
pub struct ControllerUnit {
    law: i32,
    model_error_pattern: i32,
    reals: [f64; N_REALS],
    adaptive: [f64; N_ADAPTIVE_PARAMS],
    waypoints: String,
    model: [f64; N_PARAMETERS],
    inputs: State,
    time: f64,
    controller: Option<Controller>,
    /// Outputs computed from the current inputs at the current time (None: stale).
    outputs: Option<(Command, Diagnostics)>,
}

fn law_range_message(v: i32) -> String {
    format!("`law` must be one of {}, got {v}", Law::CATALOGUE)
}

fn index(vr: u32, base: u32, len: usize) -> Option<usize> {
    vr.checked_sub(base)
        .map(|i| i as usize)
        .filter(|&i| i < len)
}

impl ControllerUnit {
    fn params(&self) -> Result<ControllerParams, String> {
        let law = Law::from_number(self.law).ok_or_else(|| law_range_message(self.law))?;
        let r = &self.reals;
        let mut p = ControllerParams {
            law,
            k_p: [r[0], r[1], r[2]],
            k_d: [r[3], r[4], r[5]],
            lambda: [r[6], r[7], r[8]],
            ilos_gain: r[9],
            model_error: r[12],
            model_error_pattern: ErrorPattern::from_integer(self.model_error_pattern).ok_or_else(
                || {
                    format!(
                        "`model_error_pattern` must be >= 0, got {}",
                        self.model_error_pattern
                    )
                },
            )?,
            speed_floor: r[19],
            ..ControllerParams::default()
        };
        let a = &self.adaptive;
        p.adaptive = AdaptiveParams {
            lambda: [a[0], a[1], a[2]],
            k_s: [a[3], a[4], a[5]],
            gamma: a[6],
            sigma: a[7],
            dead_zone: a[8],
            bound: a[9],
            ..AdaptiveParams::default()
        };
        p.los.lookahead_horizontal = r[10];
        p.los.lookahead_vertical = r[10];
        p.los.max_pitch = r[11];
        p.limits.max_fin = r[15];
        p.limits.max_fin_rate = r[16];
        p.limits.min_thrust = r[17];
        p.limits.max_thrust = r[18];
        Ok(p)
    }

    fn build(&self) -> Result<Controller, String> {
        let params = self.params()?;
        let waypoints =
            Waypoints::parse(&self.waypoints).map_err(|e| format!("`waypoints`: {e}"))?;
        let trajectory = Trajectory::new(waypoints, self.reals[13], self.reals[14])
            .map_err(|e| format!("trajectory: {e}"))?
            .with_end_of_path(EndOfPath::Continue);
        let nominal = VehicleParams::from_array(&self.model);
        Controller::new(params, &nominal, trajectory).map_err(|e| e.to_string())
    }
}

impl CoSimModel for ControllerUnit {
    const INFO: ModelInfo = ModelInfo {
        default_experiment: Some(DefaultExperiment {
            start_time: 0.0,
            stop_time: 400.0,
            step_size: 0.02,
            tolerance: None,
        }),
        capabilities: Capabilities::ALL_BUT_DIRECTIONAL_DERIVATIVE,
        extra_units: &[
            Unit::new("1/s2", BaseUnit::mech(0, 0, -2, 0)),
            Unit::new("1/J", BaseUnit::mech(-1, -2, 2, 0)),
        ],
        ..ModelInfo::new(
            "auv_controller",
            "Dynamic state feedback (Santhakumar & Asokan, corrected), PID, extended and adaptive path-following controllers for a REMUS 100 AUV",
            concat!(env!("CARGO_PKG_VERSION"), "+", env!("FMU_CONTENT_HASH")),
        )
    };
    const VARIABLES: &'static [Variable] = &VARIABLES;

    fn new() -> Self {
        let mut reals = [0.0; N_REALS];
        for (v, p) in reals.iter_mut().zip(REAL_PARAMS.iter()) {
            *v = p.3;
        }
        let mut adaptive = [0.0; N_ADAPTIVE_PARAMS];
        for (v, p) in adaptive.iter_mut().zip(ADAPTIVE_PARAMS.iter()) {
            *v = p.3;
        }
        ControllerUnit {
            law: 1,
            model_error_pattern: 0,
            reals,
            adaptive,
            waypoints: DEFAULT_WAYPOINTS.to_string(),
            model: REMUS100_VALUES,
            inputs: [0.0; 12],
            time: 0.0,
            controller: None,
            outputs: None,
        }
    }

    fn get_real(&self, r: u32) -> Result<f64, String> {
        if let Some(i) = index(r, vr::INPUTS, 12) {
            return Ok(self.inputs[i]);
        }
        if let Some(i) = index(r, vr::OUTPUTS, 12) {
            let Some((c, d)) = self.outputs.as_ref() else {
                return Ok(0.0); // before initialization
            };
            return Ok(match i {
                0 => c.thrust,
                1 => c.stern_plane,
                2 => c.rudder,
                3..=5 => d.position_ref[i - 3],
                6 => d.theta_ref,
                7 => d.psi_ref,
                8 => d.u_ref,
                9 => d.errors.along_track,
                10 => d.errors.cross_track,
                _ => d.errors.vertical,
            });
        }
        if let Some(i) = index(r, vr::REALS, N_REALS) {
            return Ok(self.reals[i]);
        }
        if let Some(i) = index(r, vr::ADAPTIVE, N_ADAPTIVE_PARAMS) {
            return Ok(self.adaptive[i]);
        }
        if let Some(i) = index(r, vr::ESTIMATES, N_ESTIMATES) {
            return Ok(match &self.controller {
                // The estimate itself (a tied partner reports its lead's), not a whole model
                // rebuilt per read: masters read every output at every step.
                Some(c) => model::adaptive::estimate_source(i)
                    .map(|j| c.estimates()[j])
                    .ok_or_else(|| no_such_variable(r))?,
                // Before initialization: the model as set.
                None => self.model[ADAPTIVE_ESTIMATES[i].1],
            });
        }
        if let Some(i) = index(r, vr::MODEL, N_PARAMETERS) {
            return Ok(self.model[i]);
        }
        Err(no_such_variable(r))
    }

    fn set_real(&mut self, r: u32, v: f64) -> Result<(), String> {
        if !v.is_finite() {
            return Err(format!(
                "value reference {r}: value must be finite, got {v}"
            ));
        }
        if let Some(i) = index(r, vr::INPUTS, 12) {
            self.inputs[i] = v;
            self.outputs = None;
            return Ok(());
        }
        if let Some(i) = index(r, vr::REALS, N_REALS) {
            self.reals[i] = v;
            return Ok(());
        }
        if let Some(i) = index(r, vr::ADAPTIVE, N_ADAPTIVE_PARAMS) {
            self.adaptive[i] = v;
            return Ok(());
        }
        if let Some(i) = index(r, vr::MODEL, N_PARAMETERS) {
            self.model[i] = v;
            return Ok(());
        }
        Err(no_such_variable(r))
    }

    fn get_integer(&self, r: u32) -> Result<i32, String> {
        match r {
            vr::LAW => Ok(self.law),
            vr::MODEL_ERROR_PATTERN => Ok(self.model_error_pattern),
            _ => Err(no_such_variable(r)),
        }
    }

    fn set_integer(&mut self, r: u32, v: i32) -> Result<(), String> {
        match r {
            vr::LAW if Law::from_number(v).is_some() => self.law = v,
            vr::LAW => return Err(law_range_message(v)),
            vr::MODEL_ERROR_PATTERN if v >= 0 => self.model_error_pattern = v,
            vr::MODEL_ERROR_PATTERN => {
                return Err(format!("`model_error_pattern` must be >= 0, got {v}"))
            }
            _ => return Err(no_such_variable(r)),
        }
        Ok(())
    }

    fn get_string(&self, r: u32) -> Result<String, String> {
        match r {
            vr::WAYPOINTS => Ok(self.waypoints.clone()),
            _ => Err(no_such_variable(r)),
        }
    }

    fn set_string(&mut self, r: u32, v: &str) -> Result<(), String> {
        match r {
            vr::WAYPOINTS => {
                // Parse now so a bad string is reported where it is set.
                Waypoints::parse(v).map_err(|e| format!("`waypoints`: {e}"))?;
                self.waypoints = v.to_string();
                Ok(())
            }
            _ => Err(no_such_variable(r)),
        }
    }

    fn enter_initialization(
        &mut self,
        experiment: &fmi_glue::Experiment,
        _log: &Logger,
    ) -> Result<(), ModelError> {
        self.time = experiment.start_time;
        Ok(())
    }

    fn exit_initialization(&mut self, log: &Logger) -> Result<(), ModelError> {
        let controller = self.build().map_err(ModelError::Error)?;
        log.event(format_args!(
            "auv_controller initialised: law {}, PID gains {:?}",
            controller.params().law.short_name(),
            controller.pid_gains()
        ));
        self.controller = Some(controller);
        self.outputs = None;
        Ok(())
    }

    fn calculate_values(&mut self, _log: &Logger) -> Result<(), ModelError> {
        let out = match self.controller.as_mut() {
            Some(_) if self.outputs.is_some() => return Ok(()),
            Some(controller) => controller.output(self.time, &self.inputs),
            // Initialization Mode: the outputs of the controller `exit_initialization` will
            // build from the current parameters (recomputed on every change, never cached).
            None => self
                .build()
                .map_err(ModelError::Error)?
                .output(self.time, &self.inputs),
        }
        .map_err(|e| ModelError::Error(e.to_string()))?;
        self.outputs = Some(out);
        Ok(())
    }

    fn reset(&mut self) {
        *self = Self::new();
    }

    fn serialize_state(&self) -> Result<Vec<u8>, String> {
        let mut w = StateWriter::new();
        w.i32(self.law)
            .i32(self.model_error_pattern)
            .f64_slice(&self.reals)
            .f64_slice(&self.adaptive)
            .str(&self.waypoints)
            .f64_slice(&self.model)
            .f64_slice(&self.inputs)
            .f64(self.time)
            .bool(self.controller.is_some());
        if let Some(c) = &self.controller {
            w.f64_slice(&c.dynamic_state());
        }
        Ok(w.finish())
    }

    fn deserialize_state(bytes: &[u8]) -> Result<Self, String> {
        let mut r = StateReader::new(bytes);
        let mut unit = Self::new();
        let fixed = |v: Vec<f64>, out: &mut [f64], what: &str| -> Result<(), String> {
            if v.len() != out.len() || !v.iter().all(|x| x.is_finite()) {
                return Err(format!("serialized {what}: wrong length or not finite"));
            }
            out.copy_from_slice(&v);
            Ok(())
        };
        unit.law = r.i32()?;
        unit.model_error_pattern = r.i32()?;
        fixed(r.f64_vec()?, &mut unit.reals, "parameters")?;
        fixed(r.f64_vec()?, &mut unit.adaptive, "law 4 parameters")?;
        unit.waypoints = r.string()?;
        fixed(r.f64_vec()?, &mut unit.model, "vehicle model")?;
        fixed(r.f64_vec()?, &mut unit.inputs, "inputs")?;
        unit.time = r.f64()?;
        if !unit.time.is_finite() {
            return Err("serialized time is not finite".into());
        }
        if r.bool()? {
            let mut c = unit.build()?;
            c.set_dynamic_state(&r.f64_vec()?)?;
            unit.controller = Some(c);
        }
        r.finish()?;
        Ok(unit)
    }

    fn do_step(&mut self, t: f64, h: f64, log: &Logger) -> Result<StepOutcome, ModelError> {
        // The command for [t, t + h] comes from the inputs at t, whether or not it was read.
        if let Err(e) = self.calculate_values(log) {
            let (ModelError::Error(message) | ModelError::Fatal(message)) = e;
            return Ok(StepOutcome::Discard {
                message,
                reached_time: t,
                terminate: false,
            });
        }
        let controller = self
            .controller
            .as_mut()
            .ok_or_else(|| ModelError::Error("doStep before initialization".into()))?;
        controller
            .advance(h)
            .map_err(|e| ModelError::Error(e.to_string()))?;
        self.time = t + h;
        self.outputs = None;
        Ok(StepOutcome::Complete)
    }
}

// One cdylib, both FMI versions (the symbol sets do not overlap); Co-Simulation only.
fmi_glue::export_fmi2!(ControllerUnit);
fmi_glue::export_fmi3!(ControllerUnit);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_valid_and_defaults_match_the_library() {
        fmi_glue::variables::validate_variables(&VARIABLES).unwrap();
        fmi_glue::fmi2::check_start_values::<ControllerUnit>().unwrap();
        let unit = ControllerUnit::new();
        let p = unit.params().unwrap();
        let d = ControllerParams::default();
        assert_eq!(
            (p.k_p, p.k_d, p.lambda, p.ilos_gain),
            (d.k_p, d.k_d, d.lambda, d.ilos_gain)
        );
        assert_eq!(p.limits, d.limits);
        assert_eq!(
            (p.los.lookahead_horizontal, p.los.max_pitch),
            (d.los.lookahead_horizontal, d.los.max_pitch)
        );
        assert_eq!(p.speed_floor, d.speed_floor);
        assert_eq!(p.model_error, d.model_error);
        assert_eq!(p.model_error_pattern, d.model_error_pattern);
        assert_eq!(p.adaptive, d.adaptive);
        assert_eq!(
            (unit.reals[13], unit.reals[14]),
            (1.5, 50.0),
            "cruise speed and acceleration time as in the default trajectory"
        );
    }

    /// A unit flown for some steps with law 4 from a wrong model, so its estimates moved.
    fn flown_unit() -> ControllerUnit {
        let log = Logger::silent();
        let mut u = ControllerUnit::new();
        u.law = Law::Adaptive.number();
        u.reals[12] = 0.3;
        u.model_error_pattern = 4;
        u.enter_initialization(
            &fmi_glue::Experiment {
                start_time: 0.0,
                stop_time: None,
                tolerance: None,
            },
            &log,
        )
        .unwrap();
        u.exit_initialization(&log).unwrap();
        let mut t = 0.0;
        for k in 0..400 {
            // A measured state that moves, off the reference.
            let s = f64::from(k) * 0.02;
            u.inputs = [
                s * 1.2,
                0.3 * s.sin(),
                0.2,
                0.0,
                0.05 * s.cos(),
                0.02 * s,
                1.2,
                0.05,
                0.0,
                0.0,
                0.01,
                0.02,
            ];
            u.outputs = None;
            u.do_step(t, 0.02, &log).unwrap();
            t += 0.02;
        }
        u
    }

    #[test]
    fn estimates_are_outputs_and_survive_serialisation() {
        let log = Logger::silent();
        let mut u = flown_unit();
        let estimates = |u: &ControllerUnit| -> Vec<f64> {
            (0..N_ESTIMATES as u32)
                .map(|i| u.get_real(vr::ESTIMATES + i).unwrap())
                .collect()
        };
        let e = estimates(&u);
        let prior = {
            let c = u.controller.as_ref().unwrap();
            let p = c.estimator().prior;
            p.to_vec()
        };
        assert!(e.iter().zip(&prior).any(|(a, b)| a != b), "law 4 adapted");
        let bytes = u.serialize_state().unwrap();
        let mut v = ControllerUnit::deserialize_state(&bytes).unwrap();
        assert_eq!(estimates(&v), e);
        // Both continue identically.
        for unit in [&mut u, &mut v] {
            unit.inputs[0] += 0.1;
            unit.outputs = None;
            unit.calculate_values(&log).unwrap();
        }
        assert_eq!(u.outputs, v.outputs);
        u.do_step(8.0, 0.02, &log).unwrap();
        v.do_step(8.0, 0.02, &log).unwrap();
        assert_eq!(estimates(&u), estimates(&v));
        assert!(ControllerUnit::deserialize_state(&bytes[..bytes.len() - 3]).is_err());
    }
}
