//! The controller as an FMI 2.0 co-simulation unit, `auv_controller`: a model adapter and its
//! variable table over [`fmi_glue`]. All control is in the `control` crate.
//!
//! | value references | variables |
//! |---|---|
//! | 1–12 | inputs: the plant's 12 outputs, same names |
//! | 21–23 | outputs `thrust` (N), `stern_plane`, `rudder` (rad): the plant's inputs |
//! | 24–32 | diagnostics `x_ref y_ref z_ref theta_ref psi_ref u_ref`, `along_track_error`, `cross_track_error`, `vertical_error` |
//! | 40–61 | parameters: `law`, gains, λ, guidance, `model_error`, speed profile, limits, `waypoints` |
//! | 62 | parameter `model_error_pattern` (0 = uniform, n ≥ 1 = mixed signs with seed n) |
//! | 70–79 | parameters of law 4: `adapt_lambda_*`, `adapt_k_*`, `adapt_gamma`, `adapt_sigma`, `adapt_dead_zone`, `adapt_bound` |
//! | 80–94 | parameters of law 4's composite adaptation, input gains, current observer, known lags, speed governor, current detector and buoyancy estimate (`adapt_composite_gamma` … `governor_width`, `adapt_detector_gain` … `adapt_buoyancy_bound`) |
//! | 95–99 | parameters of law 4's current feed-forward and noise detector: `adapt_current_feedforward` … `adapt_noise_memory` |
//! | 333–335 | parameters of law 4: `adapt_limited_allocation` (the thrust solved with the fins clipped to their range), `adapt_freeze_saturated_fins`, `adapt_composite_every` (the composite fit's schedule) |
//! | 345–347 | parameters of law 4's current feed-forward below the detector's threshold: `adapt_weak_current`, `adapt_weak_current_full`, `adapt_weak_yaw_rate` |
//! | 100… | parameters: the controller's own (nominal) vehicle model, same names as the plant's |
//! | 200… | outputs `estimate_<coefficient>`: law 4's current estimates (other laws: the fixed model) |
//! | 229 | output `gram_smallest_eigenvalue`: the smallest eigenvalue of law 4's composite Gram matrix (other laws: 0) |
//! | 300–302 | outputs of law 5: `alos_crab_horizontal`, `alos_crab_vertical` (rad), `alos_active_waypoint` (other laws: 0) |
//! | 310–332 | parameters of law 5: `alos_*` (lookaheads, adaptation, projection, acceptance radius, LOS observer, heading, pitch and speed gains) |
//!
//! The rows, one per line with their value references, are in [`table`] (append-only).
//!
//! The outputs at a communication point are computed from the inputs set at that point
//! (direct feed-through, declared in `ModelStructure`), so a Gauss–Seidel master that reads the
//! plant first gets the command without delay; `doStep` then advances the controller's
//! internal states (γ filter, integrals, guidance filter) with those inputs held.

use control::trajectory::{
    EndOfPath, Trajectory, Waypoints, DEFAULT_ACCEL_TIME, DEFAULT_CRUISE_SPEED, DEFAULT_WAYPOINTS,
};
use control::{Controller, ControllerParams, ErrorPattern, Law};
use fmi_glue::state_bytes::{StateReader, StateWriter};
use fmi_glue::{
    no_such_variable, BaseUnit, Capabilities, CoSimModel, DefaultExperiment, DirectReal, Logger,
    ModelError, ModelInfo, StepOutcome, Unit, VarKind, Variable,
};
use model::physics::{State, ADAPTIVE_COEFFICIENTS, ADAPTIVE_ESTIMATES, ADAPTIVE_TIES};
use model::physics::{STATE_NAMES, STATE_UNITS};
use model::vehicle::REMUS100_VALUES;
use model::{VehicleParams, N_PARAMETERS, PARAMETERS};

mod table;
use table::{OUTPUTS, SATURATED, SETTINGS};

/// Value references of the families generated from other tables (each numbered from its first
/// reference), and of the rows the tests and messages name. The other rows carry theirs in
/// [`table`].
pub mod vr {
    /// The measured state, `STATE_NAMES` order.
    pub const INPUTS: u32 = 1;
    pub const SATURATED: u32 = 33;
    pub const LAW: u32 = 40;
    pub const WAYPOINTS: u32 = 61;
    pub const MODEL_ERROR_PATTERN: u32 = 62;
    /// The controller's vehicle model, `model::PARAMETERS` order.
    pub const MODEL: u32 = 100;
    /// Law 4's estimates, `ADAPTIVE_ESTIMATES` order.
    pub const ESTIMATES: u32 = 200;
    /// The smallest eigenvalue of law 4's composite Gram matrix.
    pub const GRAM_SMALLEST_EIGENVALUE: u32 = 229;
}

/// Everything a master can set before initialization, typed: the controller's parameters as
/// `control` takes them, the speed profile, the waypoints and the vehicle model.
#[derive(Clone, Debug, PartialEq)]
struct Settings {
    params: ControllerParams,
    /// Cruise speed (m/s) and acceleration time (s) of the reference.
    cruise_speed: f64,
    accel_time: f64,
    waypoints: String,
    /// The controller's nominal vehicle model, in `model::PARAMETERS` order.
    model: [f64; N_PARAMETERS],
}

impl Settings {
    /// The model crate's defaults (what the table's start values must equal).
    fn model_defaults() -> Self {
        Settings {
            params: ControllerParams::default(),
            cruise_speed: DEFAULT_CRUISE_SPEED,
            accel_time: DEFAULT_ACCEL_TIME,
            waypoints: DEFAULT_WAYPOINTS.to_string(),
            model: VehicleParams::remus100().to_array(),
        }
    }
}

/// How a Real parameter is read from and written to [`Settings`].
#[derive(Clone, Copy, Debug)]
struct Field {
    get: fn(&Settings) -> f64,
    set: fn(&mut Settings, f64),
}

const N_OUTPUTS: usize = OUTPUTS.len();

const N_ESTIMATES: usize = ADAPTIVE_ESTIMATES.len();
const N_VARIABLES: usize =
    12 + N_OUTPUTS + SATURATED.len() + SETTINGS.len() + N_PARAMETERS + N_ESTIMATES + 1;

/// Where a variable's value lives in [`ControllerUnit`]. Every row of the table carries one;
/// get, set, FMU-state serialisation and the start values of a new instance all go through it.
#[derive(Clone, Copy, Debug)]
enum Slot {
    /// Measured plant state `inputs[i]`.
    Input(usize),
    /// Output `i` of [`OUTPUTS`], read from the outputs computed once per communication point.
    Output(usize),
    /// Boolean output `i` of [`SATURATED`], computed with the outputs.
    Saturated(usize),
    /// A Real parameter in [`Settings`].
    Real(Field),
    /// Vehicle coefficient `model[i]` of [`Settings`], in `model::PARAMETERS` order.
    Vehicle(usize),
    /// Law 4's estimate `theta` (index into the estimates), reporting vehicle parameter
    /// `parameter` before initialization.
    Estimate {
        theta: usize,
        parameter: usize,
    },
    /// Law 4's smallest Gram eigenvalue, computed when read (once per communication point).
    GramEigenvalue,
    Law,
    ModelErrorPattern,
    Waypoints,
}

/// One row of the controller's table: the FMI variable and where its value lives.
#[derive(Clone, Copy, Debug)]
struct Row {
    variable: Variable,
    slot: Slot,
}

const fn same_str(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// Position of `name` in the estimated coefficients.
const fn theta_index(name: &str) -> usize {
    let mut i = 0;
    while i < ADAPTIVE_COEFFICIENTS.len() {
        if same_str(ADAPTIVE_COEFFICIENTS[i], name) {
            return i;
        }
        i += 1;
    }
    panic!("an estimate output names no estimated coefficient");
}

/// The estimate an estimate output reports: its own coefficient, or for a tied partner
/// (`estimate_N_vdot` = `estimate_Y_rdot`) the one it follows.
const fn estimate_theta(parameter: usize) -> usize {
    let name = PARAMETERS[parameter].name;
    let mut i = 0;
    while i < ADAPTIVE_TIES.len() {
        if same_str(ADAPTIVE_TIES[i].1, name) {
            return theta_index(ADAPTIVE_TIES[i].0);
        }
        i += 1;
    }
    theta_index(name)
}

const fn rows() -> [Row; N_VARIABLES] {
    let mut t = [Row {
        variable: Variable::real_input("", 0, 0.0),
        slot: Slot::Law,
    }; N_VARIABLES];
    let mut k = 0;
    let mut i = 0;
    while i < 12 {
        t[k] = Row {
            variable: Variable::real_input(STATE_NAMES[i], vr::INPUTS + i as u32, 0.0)
                .unit(STATE_UNITS[i])
                .description("measured plant state (connect to the plant output of the same name)"),
            slot: Slot::Input(i),
        };
        k += 1;
        i += 1;
    }
    i = 0;
    while i < N_OUTPUTS {
        let o = &OUTPUTS[i];
        // No `depends_on`: every output depends on the inputs (direct feed-through).
        t[k] = Row {
            variable: Variable::real_output(o.name, o.vr, 0.0)
                .unit(o.unit)
                .description(o.description),
            slot: Slot::Output(i),
        };
        k += 1;
        i += 1;
    }
    i = 0;
    while i < SATURATED.len() {
        let (vr, name, description) = SATURATED[i];
        t[k] = Row {
            variable: Variable::boolean_output(name, vr, false).description(description),
            slot: Slot::Saturated(i),
        };
        k += 1;
        i += 1;
    }
    i = 0;
    while i < SETTINGS.len() {
        t[k] = SETTINGS[i];
        k += 1;
        i += 1;
    }
    i = 0;
    while i < N_PARAMETERS {
        t[k] = Row {
            variable: Variable::real_parameter(
                PARAMETERS[i].name,
                vr::MODEL + i as u32,
                REMUS100_VALUES[i],
            )
            .unit(PARAMETERS[i].unit)
            .description(PARAMETERS[i].description),
            slot: Slot::Vehicle(i),
        };
        k += 1;
        i += 1;
    }
    i = 0;
    while i < N_ESTIMATES {
        let (name, parameter, doc) = ADAPTIVE_ESTIMATES[i];
        t[k] = Row {
            variable: Variable::real_output(
                name,
                vr::ESTIMATES + i as u32,
                REMUS100_VALUES[parameter],
            )
            .unit(PARAMETERS[parameter].unit)
            .description(doc),
            slot: Slot::Estimate {
                theta: estimate_theta(parameter),
                parameter,
            },
        };
        k += 1;
        i += 1;
    }
    t[k] = Row {
        variable: Variable::real_output(
            "gram_smallest_eigenvalue",
            vr::GRAM_SMALLEST_EIGENVALUE,
            0.0,
        )
        .unit("N2.s")
        .description(
            "law 4: smallest eigenvalue of the Gram matrix of the composite adaptation's \
             filtered regressor (how well its least-excited direction is known; 0 until every \
             direction is excited, and with composite adaptation off; other laws: 0)",
        ),
        slot: Slot::GramEigenvalue,
    };
    k += 1;
    assert!(k == N_VARIABLES);
    t
}

/// The controller's table: variables and where they live.
static ROWS: [Row; N_VARIABLES] = rows();

fmi_glue::variable_rows!(Row, ROWS, N_VARIABLES);

/// One controller instance.
#[derive(Clone, Debug)]
pub struct ControllerUnit {
    settings: Settings,
    inputs: State,
    time: f64,
    controller: Option<Controller>,
    /// The outputs computed from the current inputs at the current time, in [`OUTPUTS`] order
    /// (None: stale). Computed once per communication point, however often they are read.
    outputs: Option<[f64; N_OUTPUTS]>,
    /// [`SATURATED`] of the same computation (meaningful while `outputs` is Some).
    saturated: [bool; 3],
    /// Law 4's smallest Gram eigenvalue, once computed for the controller's current state (a
    /// 29×29 symmetric eigendecomposition: only when read, at most once per communication
    /// point; None: not computed since the controller last changed).
    gram_eigenvalue: std::cell::Cell<Option<f64>>,
}

fn law_range_message(v: i32) -> String {
    format!("`law` must be one of {}, got {v}", Law::CATALOGUE)
}

impl ControllerUnit {
    /// The output cache from the controller of the run (its own function: the step loop's
    /// calls do not pay the initialization path's stack frame).
    #[inline(never)]
    fn compute_outputs(&mut self) -> Result<(), ModelError> {
        let Some(controller) = self.controller.as_mut() else {
            return self.compute_initial_outputs();
        };
        let (command, diagnostics) = controller
            .output(self.time, &self.inputs)
            .map_err(|e| ModelError::Error(e.to_string()))?;
        self.store_outputs(&command, &diagnostics);
        Ok(())
    }

    /// Initialization Mode: the outputs of the controller `exit_initialization` will build
    /// from the current parameters (recomputed on every change, never cached).
    #[cold]
    #[inline(never)]
    fn compute_initial_outputs(&mut self) -> Result<(), ModelError> {
        let (command, diagnostics) = self
            .build()
            .map_err(ModelError::Error)?
            .output(self.time, &self.inputs)
            .map_err(|e| ModelError::Error(e.to_string()))?;
        self.store_outputs(&command, &diagnostics);
        Ok(())
    }

    #[inline(always)]
    fn store_outputs(&mut self, command: &control::Command, diagnostics: &control::Diagnostics) {
        self.outputs = Some(std::array::from_fn(|i| {
            (OUTPUTS[i].value)(command, diagnostics)
        }));
        self.saturated = diagnostics.saturated;
    }

    fn build(&self) -> Result<Controller, String> {
        let s = &self.settings;
        let waypoints = Waypoints::parse(&s.waypoints).map_err(|e| format!("`waypoints`: {e}"))?;
        let trajectory = Trajectory::new(waypoints, s.cruise_speed, s.accel_time)
            .map_err(|e| format!("trajectory: {e}"))?
            .with_end_of_path(EndOfPath::Continue);
        let nominal = VehicleParams::from_array(&s.model);
        Controller::new(s.params, &nominal, trajectory).map_err(|e| e.to_string())
    }

    /// The value of a Real slot.
    #[inline(always)]
    fn read_real(&self, slot: Slot) -> Option<f64> {
        Some(match slot {
            Slot::Input(i) => self.inputs[i],
            // Before the first computation (a fresh instance): the start value.
            Slot::Output(i) => self.outputs.as_ref().map_or(0.0, |o| o[i]),
            Slot::Real(f) => (f.get)(&self.settings),
            Slot::Vehicle(i) => self.settings.model[i],
            Slot::Estimate { theta, parameter } => match &self.controller {
                Some(c) => c.estimates()[theta],
                // Before initialization: the model as set.
                None => self.settings.model[parameter],
            },
            Slot::GramEigenvalue => match &self.controller {
                Some(c) => match self.gram_eigenvalue.get() {
                    Some(v) => v,
                    None => {
                        let v = c.gram_smallest_eigenvalue().unwrap_or(0.0);
                        self.gram_eigenvalue.set(Some(v));
                        v
                    }
                },
                None => 0.0,
            },
            Slot::Saturated(_) | Slot::Law | Slot::ModelErrorPattern | Slot::Waypoints => {
                return None
            }
        })
    }

    /// Stores a Real value in a settable slot (finite values only).
    #[inline(always)]
    fn write_real(&mut self, slot: Slot, r: u32, v: f64) -> Result<(), String> {
        if !v.is_finite() {
            return Err(format!(
                "value reference {r}: value must be finite, got {v}"
            ));
        }
        match slot {
            Slot::Input(i) => self.inputs[i] = v,
            Slot::Real(f) => (f.set)(&mut self.settings, v),
            Slot::Vehicle(i) => self.settings.model[i] = v,
            _ => return Err(no_such_variable(r)),
        }
        self.outputs = None;
        Ok(())
    }

    fn write_integer(&mut self, slot: Slot, r: u32, v: i32) -> Result<(), String> {
        match slot {
            Slot::Law => {
                self.settings.params.law =
                    Law::from_number(v).ok_or_else(|| law_range_message(v))?
            }
            Slot::ModelErrorPattern => {
                self.settings.params.model_error_pattern = ErrorPattern::from_integer(v)
                    .ok_or_else(|| format!("`model_error_pattern` must be >= 0, got {v}"))?
            }
            _ => return Err(no_such_variable(r)),
        }
        self.outputs = None;
        Ok(())
    }

    fn read_integer(&self, slot: Slot) -> Option<i32> {
        match slot {
            Slot::Law => Some(self.settings.params.law.number()),
            Slot::ModelErrorPattern => Some(self.settings.params.model_error_pattern.to_integer()),
            _ => None,
        }
    }

    fn write_string(&mut self, slot: Slot, r: u32, v: &str) -> Result<(), String> {
        match slot {
            Slot::Waypoints => {
                // Parse now so a bad string is reported where it is set (the shipped default,
                // every new instance's start value, parses: `default_waypoints_parse`).
                if v != DEFAULT_WAYPOINTS {
                    Waypoints::parse(v).map_err(|e| format!("`waypoints`: {e}"))?;
                }
                self.settings.waypoints = v.to_string();
                self.outputs = None;
                Ok(())
            }
            _ => Err(no_such_variable(r)),
        }
    }
}

/// Whether a slot holds a value the FMU state must carry (inputs and everything settable;
/// outputs and estimates are computed or in the controller's own state).
fn serialized(slot: Slot) -> bool {
    !matches!(
        slot,
        Slot::Output(_) | Slot::Saturated(_) | Slot::Estimate { .. } | Slot::GramEigenvalue
    )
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
            // Law 5's gains.
            Unit::new("1/(m.s)", BaseUnit::mech(0, -1, -1, 0)),
            Unit::new("N.s/m", BaseUnit::mech(1, 0, -1, 0)),
            Unit::new("N/m", BaseUnit::mech(1, 0, -2, 0)),
            Unit::new("s/m", BaseUnit::mech(0, -1, 1, 0)),
            // Law 4's Gram matrix (rows in N, parameters relative: N²·s).
            Unit::new("N2.s", BaseUnit::mech(2, 2, -3, 0)),
        ],
        ..ModelInfo::new(
            "auv_controller",
            "Dynamic state feedback (Santhakumar & Asokan, corrected), PID, extended, adaptive and ALOS path-following controllers for a REMUS 100 AUV",
            concat!(env!("CARGO_PKG_VERSION"), "+", env!("FMU_CONTENT_HASH")),
        )
    };
    const VARIABLES: &'static [Variable] = &VARIABLES;

    /// Every value from its row's start value.
    fn new() -> Self {
        let mut unit = ControllerUnit {
            settings: Settings::model_defaults(),
            inputs: [0.0; 12],
            time: 0.0,
            controller: None,
            outputs: None,
            saturated: [false; 3],
            gram_eigenvalue: std::cell::Cell::new(None),
        };
        for row in &ROWS {
            let r = row.variable.value_reference;
            let stored = match row.variable.kind {
                VarKind::Real { start, .. } if serialized(row.slot) => {
                    unit.write_real(row.slot, r, start)
                }
                VarKind::Integer { start, .. } => unit.write_integer(row.slot, r, start),
                VarKind::String { start } => unit.write_string(row.slot, r, start),
                _ => Ok(()),
            };
            stored.expect("the table's start values are valid");
        }
        unit
    }

    fn get_real(&self, r: u32) -> Result<f64, String> {
        row(r)
            .and_then(|row| self.read_real(row.slot))
            .ok_or_else(|| no_such_variable(r))
    }

    fn set_real(&mut self, r: u32, v: f64) -> Result<(), String> {
        let row = row(r).ok_or_else(|| no_such_variable(r))?;
        self.write_real(row.slot, r, v)
    }

    /// The inputs are stored as they are set (finite values; a set drops the outputs), the
    /// outputs read from those computed at the communication point: the glue copies them.
    #[inline]
    fn direct_real(position: usize) -> Option<DirectReal> {
        match ROWS.get(position)?.slot {
            Slot::Input(i) => DirectReal::at(DirectReal::SETTABLE, i),
            Slot::Output(i) => DirectReal::at(DirectReal::COMPUTED, i),
            _ => None,
        }
    }

    /// The outputs bank is empty until they are computed (a read then gives the start value
    /// through `get_real_at`).
    #[inline(always)]
    fn real_banks(&self) -> [&[f64]; 2] {
        [&self.inputs, self.outputs.as_ref().map_or(&[], |o| &o[..])]
    }

    #[inline(always)]
    fn settable_bank(&mut self) -> &mut [f64] {
        &mut self.inputs
    }

    #[inline(always)]
    fn settable_bank_written(&mut self) {
        self.outputs = None;
    }

    #[inline(always)]
    fn get_real_at(&self, position: usize, r: u32) -> Result<f64, String> {
        row_at(position, r)
            .and_then(|row| self.read_real(row.slot))
            .ok_or_else(|| no_such_variable(r))
    }

    #[inline(always)]
    fn set_real_at(&mut self, position: usize, r: u32, v: f64) -> Result<(), String> {
        let row = row_at(position, r).ok_or_else(|| no_such_variable(r))?;
        self.write_real(row.slot, r, v)
    }

    fn get_boolean(&self, r: u32) -> Result<bool, String> {
        match row(r).map(|row| row.slot) {
            // Before the first computation (a fresh instance): the start value, false.
            Some(Slot::Saturated(i)) => Ok(self.outputs.is_some() && self.saturated[i]),
            _ => Err(no_such_variable(r)),
        }
    }

    fn get_integer(&self, r: u32) -> Result<i32, String> {
        row(r)
            .and_then(|row| self.read_integer(row.slot))
            .ok_or_else(|| no_such_variable(r))
    }

    fn set_integer(&mut self, r: u32, v: i32) -> Result<(), String> {
        let row = row(r).ok_or_else(|| no_such_variable(r))?;
        self.write_integer(row.slot, r, v)
    }

    fn get_string(&self, r: u32) -> Result<String, String> {
        match row(r).map(|row| row.slot) {
            Some(Slot::Waypoints) => Ok(self.settings.waypoints.clone()),
            _ => Err(no_such_variable(r)),
        }
    }

    fn set_string(&mut self, r: u32, v: &str) -> Result<(), String> {
        let row = row(r).ok_or_else(|| no_such_variable(r))?;
        self.write_string(row.slot, r, v)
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
            "auv_controller initialised: law {}",
            controller.params().law.short_name()
        ));
        self.controller = Some(controller);
        self.outputs = None;
        self.gram_eigenvalue.set(None);
        Ok(())
    }

    #[inline(always)]
    fn calculate_values(&mut self, _log: &Logger) -> Result<(), ModelError> {
        match &self.controller {
            Some(_) if self.outputs.is_some() => Ok(()),
            Some(_) => self.compute_outputs(),
            None => self.compute_initial_outputs(),
        }
    }

    fn reset(&mut self) {
        *self = Self::new();
    }

    /// The stored value of every input and settable row, in table order, then the time and
    /// the controller's own state (if it was built).
    fn serialize_state(&self) -> Result<Vec<u8>, String> {
        let mut w = StateWriter::new();
        for row in ROWS.iter().filter(|row| serialized(row.slot)) {
            match row.slot {
                Slot::Law | Slot::ModelErrorPattern => {
                    w.i32(self.read_integer(row.slot).unwrap_or_default());
                }
                Slot::Waypoints => {
                    w.str(&self.settings.waypoints);
                }
                slot => {
                    w.f64(self.read_real(slot).unwrap_or_default());
                }
            }
        }
        w.f64(self.time).bool(self.controller.is_some());
        if let Some(c) = &self.controller {
            w.f64_slice(&c.dynamic_state());
        }
        Ok(w.finish())
    }

    fn deserialize_state(bytes: &[u8]) -> Result<Self, String> {
        let mut r = StateReader::new(bytes);
        let mut unit = Self::new();
        for row in ROWS.iter().filter(|row| serialized(row.slot)) {
            let vr = row.variable.value_reference;
            let stored = match row.slot {
                Slot::Law | Slot::ModelErrorPattern => unit.write_integer(row.slot, vr, r.i32()?),
                Slot::Waypoints => unit.write_string(row.slot, vr, &r.string()?),
                slot => unit.write_real(slot, vr, r.f64()?),
            };
            stored.map_err(|e| format!("serialized `{}`: {e}", row.variable.name))?;
        }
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
        // Law 4's speed governor says once that it holds the reference back.
        if let Some(warning) = controller.take_warning() {
            log.warning(warning);
        }
        self.time = t + h;
        self.outputs = None;
        self.gram_eigenvalue.set(None);
        Ok(StepOutcome::Complete)
    }
}

// One cdylib, both FMI versions (the symbol sets do not overlap); Co-Simulation only.
fmi_glue::export_fmi2!(ControllerUnit);
fmi_glue::export_fmi3!(ControllerUnit);
// The default mission's trajectory and the recent missions' are cached for the process: released
// when the library is unloaded (hosts that load the unit once per run would lose them with the
// mapping otherwise).
fmi_glue::release_at_unload!(control::release_process_caches);

#[cfg(test)]
mod tests {
    use super::*;

    /// The glue reads and sets by table position: every Real row answers there as by its
    /// value reference (finite, non-finite and out-of-range values alike).
    /// The rows the glue copies (inputs and what is read as outputs) hold what the model's
    /// own access reads and sets.
    #[test]
    fn direct_access_is_the_models_access() {
        let direct =
            fmi_glue::fmi2::check_direct_access::<ControllerUnit>(&[0.5, -3.0, 1e-9, f64::NAN])
                .unwrap();
        assert!(direct >= 15, "only {direct} rows kept in banks");
    }

    #[test]
    fn positional_access_is_access_by_reference() {
        fmi_glue::fmi2::check_positional_access::<ControllerUnit>(&[
            0.5,
            -3.0,
            1e-9,
            f64::NAN,
            f64::INFINITY,
        ])
        .unwrap();
    }

    fn vr_of(name: &str) -> u32 {
        ROWS.iter()
            .find(|r| r.variable.name == name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .variable
            .value_reference
    }

    fn real_start(row: &Row) -> f64 {
        match row.variable.kind {
            VarKind::Real { start, .. } => start,
            _ => panic!("{} is not Real", row.variable.name),
        }
    }

    /// Value references never move (masters, `.ssv` files and scripts hold them) and no two
    /// rows share one: every variable of the table as it stood when the rows got their
    /// references written out keeps its reference. A new row adds a line here; none changes.
    #[test]
    fn value_references_never_move() {
        #[rustfmt::skip]
        const FROZEN: &[(&str, u32)] = &[
        ("x", 1),
        ("y", 2),
        ("z", 3),
        ("phi", 4),
        ("theta", 5),
        ("psi", 6),
        ("u", 7),
        ("v", 8),
        ("w", 9),
        ("p", 10),
        ("q", 11),
        ("r", 12),
        ("thrust", 21),
        ("stern_plane", 22),
        ("rudder", 23),
        ("x_ref", 24),
        ("y_ref", 25),
        ("z_ref", 26),
        ("theta_ref", 27),
        ("psi_ref", 28),
        ("u_ref", 29),
        ("along_track_error", 30),
        ("cross_track_error", 31),
        ("vertical_error", 32),
        ("saturated_thrust", 33),
        ("saturated_stern_plane", 34),
        ("saturated_rudder", 35),
        ("law", 40),
        ("k_p_along", 41),
        ("k_p_pitch", 42),
        ("k_p_yaw", 43),
        ("k_d_along", 44),
        ("k_d_pitch", 45),
        ("k_d_yaw", 46),
        ("lambda_along", 47),
        ("lambda_pitch", 48),
        ("lambda_yaw", 49),
        ("ilos_gain", 50),
        ("lookahead", 51),
        ("max_pitch", 52),
        ("model_error", 53),
        ("cruise_speed", 54),
        ("accel_time", 55),
        ("max_fin", 56),
        ("max_fin_rate", 57),
        ("min_thrust", 58),
        ("max_thrust", 59),
        ("speed_floor", 60),
        ("waypoints", 61),
        ("model_error_pattern", 62),
        ("adapt_lambda_along", 70),
        ("adapt_lambda_pitch", 71),
        ("adapt_lambda_yaw", 72),
        ("adapt_k_along", 73),
        ("adapt_k_pitch", 74),
        ("adapt_k_yaw", 75),
        ("adapt_gamma", 76),
        ("adapt_sigma", 77),
        ("adapt_dead_zone", 78),
        ("adapt_bound", 79),
        ("mass", 100),
        ("gravity", 101),
        ("buoyancy", 102),
        ("x_g", 103),
        ("y_g", 104),
        ("z_g", 105),
        ("x_b", 106),
        ("y_b", 107),
        ("z_b", 108),
        ("I_xx", 109),
        ("I_yy", 110),
        ("I_zz", 111),
        ("I_xy", 112),
        ("I_xz", 113),
        ("I_yz", 114),
        ("X_udot", 115),
        ("Y_vdot", 116),
        ("Y_rdot", 117),
        ("Z_wdot", 118),
        ("Z_qdot", 119),
        ("K_pdot", 120),
        ("M_wdot", 121),
        ("M_qdot", 122),
        ("N_vdot", 123),
        ("N_rdot", 124),
        ("X_uu", 125),
        ("Y_vv", 126),
        ("Y_rr", 127),
        ("Z_ww", 128),
        ("Z_qq", 129),
        ("K_pp", 130),
        ("M_ww", 131),
        ("M_qq", 132),
        ("N_vv", 133),
        ("N_rr", 134),
        ("Y_uv", 135),
        ("Y_ur", 136),
        ("Z_uw", 137),
        ("Z_uq", 138),
        ("M_uw", 139),
        ("M_uq", 140),
        ("N_uv", 141),
        ("N_ur", 142),
        ("Y_uudr", 143),
        ("Z_uuds", 144),
        ("M_uuds", 145),
        ("N_uudr", 146),
        ("X_prop", 147),
        ("K_prop", 148),
        ("estimate_X_udot", 200),
        ("estimate_Y_vdot", 201),
        ("estimate_Y_rdot", 202),
        ("estimate_Z_wdot", 203),
        ("estimate_Z_qdot", 204),
        ("estimate_K_pdot", 205),
        ("estimate_M_qdot", 206),
        ("estimate_N_rdot", 207),
        ("estimate_X_uu", 208),
        ("estimate_Y_vv", 209),
        ("estimate_Y_rr", 210),
        ("estimate_Z_ww", 211),
        ("estimate_Z_qq", 212),
        ("estimate_K_pp", 213),
        ("estimate_M_ww", 214),
        ("estimate_M_qq", 215),
        ("estimate_N_vv", 216),
        ("estimate_N_rr", 217),
        ("estimate_Y_uv", 218),
        ("estimate_Y_ur", 219),
        ("estimate_Z_uw", 220),
        ("estimate_Z_uq", 221),
        ("estimate_M_uw", 222),
        ("estimate_M_uq", 223),
        ("estimate_N_uv", 224),
        ("estimate_N_ur", 225),
        ("estimate_N_vdot", 226),
        ("estimate_M_wdot", 227),
        ("gram_smallest_eigenvalue", 229),
        ("adapt_detector_gain", 91),
        ("adapt_composite_max_current", 92),
        ("adapt_frozen_gamma", 93),
        ("adapt_buoyancy_bound", 94),
        ("alos_crab_horizontal", 300),
        ("alos_crab_vertical", 301),
        ("alos_active_waypoint", 302),
        ("alos_lookahead_horizontal", 310),
        ("alos_lookahead_vertical", 311),
        ("alos_adaptation_horizontal", 312),
        ("alos_adaptation_vertical", 313),
        ("alos_crab_bound", 314),
        ("alos_projection_margin", 315),
        ("alos_acceptance_radius", 316),
        ("alos_observer_gain", 317),
        ("alos_differentiator_time", 318),
        ("alos_max_yaw_rate", 319),
        ("alos_nomoto_gain", 320),
        ("alos_nomoto_time", 321),
        ("alos_heading_lambda", 322),
        ("alos_heading_kd", 323),
        ("alos_heading_k_sigma", 324),
        ("alos_boundary_layer", 325),
        ("alos_pitch_kp", 326),
        ("alos_pitch_kd", 327),
        ("alos_pitch_ki", 328),
        ("alos_heave_gain", 329),
        ("alos_cruise_speed", 330),
        ("alos_speed_kp", 331),
        ("alos_speed_ki", 332),
        ("adapt_current_feedforward", 95),
        ("adapt_current_speed", 96),
        ("adapt_max_crab", 97),
        ("adapt_composite_max_noise", 98),
        ("adapt_noise_memory", 99),
        ("adapt_limited_allocation", 333),
        ("adapt_freeze_saturated_fins", 334),
        ("adapt_composite_every", 335),
        ("adapt_weak_current", 345),
        ("adapt_weak_current_full", 346),
        ("adapt_weak_yaw_rate", 347),
        ];
        let mut seen = std::collections::BTreeMap::new();
        for row in &ROWS {
            let r = row.variable.value_reference;
            if let Some(other) = seen.insert(r, row.variable.name) {
                panic!(
                    "{} and {other} share value reference {r}",
                    row.variable.name
                );
            }
        }
        for (name, r) in FROZEN {
            assert_eq!(vr_of(name), *r, "`{name}` moved");
        }
        assert!(FROZEN.len() <= ROWS.len());
    }

    #[test]
    fn table_is_valid() {
        fmi_glue::variables::validate_variables(&VARIABLES).unwrap();
        fmi_glue::fmi2::check_start_values::<ControllerUnit>().unwrap();
    }

    /// A new instance stores the shipped waypoints without parsing them (`write_string`): they
    /// parse, and they and the default speeds are the default mission's.
    #[test]
    fn default_waypoints_parse() {
        let parsed = Waypoints::parse(DEFAULT_WAYPOINTS).unwrap();
        let default = Trajectory::default_mission();
        assert_eq!(&parsed, default.waypoints());
        let speed = default.speed_profile();
        assert_eq!(
            speed.cruise_speed().to_bits(),
            DEFAULT_CRUISE_SPEED.to_bits()
        );
        assert_eq!(speed.accel_time().to_bits(), DEFAULT_ACCEL_TIME.to_bits());
        // Any other string is still parsed when it is set.
        let mut unit = ControllerUnit::new();
        let r = vr_of("waypoints");
        assert!(unit.write_string(Slot::Waypoints, r, "0,0,0;x").is_err());
        assert_eq!(unit.settings.waypoints, DEFAULT_WAYPOINTS);
    }

    /// Every start value in the table is the model crate's default, by name: the controller's
    /// parameters (`ControllerParams::default()`), the default mission's speed profile and
    /// waypoints, the REMUS 100 preset; and a new instance holds exactly those settings.
    #[test]
    fn every_table_default_is_the_models_default() {
        let defaults = Settings::model_defaults();
        let unit = ControllerUnit::new();
        let mut checked = 0;
        for row in &ROWS {
            let name = row.variable.name;
            match row.slot {
                Slot::Real(f) => {
                    assert_eq!(real_start(row), (f.get)(&defaults), "{name}");
                    checked += 1;
                }
                Slot::Vehicle(i) => {
                    assert_eq!(PARAMETERS[i].name, name);
                    assert_eq!(real_start(row), defaults.model[i], "{name}");
                    checked += 1;
                }
                Slot::Estimate { parameter, .. } => {
                    assert_eq!(real_start(row), defaults.model[parameter], "{name}");
                }
                Slot::Law => {
                    assert_eq!(
                        row.variable.kind,
                        VarKind::Integer {
                            start: defaults.params.law.number(),
                            min: Some(Law::NUMBER_RANGE.0),
                            max: Some(Law::NUMBER_RANGE.1),
                        }
                    );
                    checked += 1;
                }
                Slot::ModelErrorPattern => {
                    let VarKind::Integer { start, .. } = row.variable.kind else {
                        panic!("{name} is not Integer")
                    };
                    assert_eq!(start, defaults.params.model_error_pattern.to_integer());
                    checked += 1;
                }
                Slot::Waypoints => {
                    let VarKind::String { start } = row.variable.kind else {
                        panic!("{name} is not String")
                    };
                    assert_eq!(start, defaults.waypoints);
                    checked += 1;
                }
                Slot::Input(_) | Slot::Output(_) | Slot::GramEigenvalue => {
                    assert_eq!(real_start(row), 0.0, "{name}")
                }
                Slot::Saturated(i) => {
                    assert_eq!(
                        row.variable.kind,
                        VarKind::Boolean { start: false },
                        "{name}"
                    );
                    assert!(!unit.get_boolean(vr::SATURATED + i as u32).unwrap());
                }
            }
        }
        assert_eq!(checked, SETTINGS.len() + N_PARAMETERS);
        assert_eq!(unit.settings, defaults);
        assert_eq!(unit.build().unwrap().params(), &ControllerParams::default());
    }

    /// Every estimate output reports its own coefficient, or the one its tied partner follows.
    #[test]
    fn estimate_rows_read_their_coefficient() {
        for row in &ROWS {
            if let Slot::Estimate { theta, parameter } = row.slot {
                let name = row.variable.name;
                assert_eq!(name, format!("estimate_{}", PARAMETERS[parameter].name));
                let lead = ADAPTIVE_TIES
                    .iter()
                    .find(|(_, follow)| *follow == PARAMETERS[parameter].name)
                    .map_or(PARAMETERS[parameter].name, |(lead, _)| *lead);
                assert_eq!(ADAPTIVE_COEFFICIENTS[theta], lead, "{name}");
            }
        }
    }

    fn settable(row: &Row) -> bool {
        matches!(row.slot, Slot::Input(_) | Slot::Real(_) | Slot::Vehicle(_))
    }

    /// Each settable Real row reaches its own place: setting one changes that variable and no
    /// other, and the FMU state carries it.
    #[test]
    fn every_row_sets_and_gets_its_own_value() {
        let rows: Vec<_> = ROWS
            .iter()
            .filter(|r| settable(r))
            .map(|r| (r.variable.value_reference, r.variable.name))
            .collect();
        fmi_glue::testing::assert_each_real_sets_only_itself(
            &rows,
            |u: &ControllerUnit, w: &ControllerUnit, name| {
                assert_eq!(w.settings, u.settings, "{name}")
            },
        );
        // The integers and the string too.
        let mut u = ControllerUnit::new();
        u.set_integer(vr::LAW, Law::Pid.number()).unwrap();
        u.set_integer(vr::MODEL_ERROR_PATTERN, 7).unwrap();
        u.set_string(vr::WAYPOINTS, "0,0,5;100,0,5;100,100,10")
            .unwrap();
        let w = ControllerUnit::deserialize_state(&u.serialize_state().unwrap()).unwrap();
        assert_eq!(w.settings, u.settings);
        assert_eq!(w.get_integer(vr::LAW), Ok(Law::Pid.number()));
        assert_eq!(w.get_integer(vr::MODEL_ERROR_PATTERN), Ok(7));
        assert!(u.set_integer(vr::LAW, 99).is_err());
        assert!(u.set_integer(vr::MODEL_ERROR_PATTERN, -1).is_err());
        assert!(u.set_real(vr_of("k_p_yaw"), f64::NAN).is_err());
        assert!(
            u.set_real(vr_of("thrust"), 1.0).is_err(),
            "outputs are not settable"
        );
        assert!(u.set_real(vr_of("estimate_X_udot"), 1.0).is_err());
    }

    /// A unit flown for some steps with law 4 from a wrong model, so its estimates moved.
    fn flown_unit() -> ControllerUnit {
        flown_unit_with(|_| {})
    }

    /// [`flown_unit`] with more settings made before initialization.
    fn flown_unit_with(settings: impl FnOnce(&mut ControllerUnit)) -> ControllerUnit {
        let log = Logger::silent();
        let mut u = ControllerUnit::new();
        settings(&mut u);
        u.set_integer(vr::LAW, Law::Adaptive.number()).unwrap();
        u.set_real(vr_of("model_error"), 0.3).unwrap();
        u.set_integer(vr::MODEL_ERROR_PATTERN, 4).unwrap();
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
            let x = [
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
            for (i, v) in x.iter().enumerate() {
                u.set_real(vr_of(STATE_NAMES[i]), *v).unwrap();
            }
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
        let prior = u.controller.as_ref().unwrap().estimator().prior.to_vec();
        assert!(e.iter().zip(&prior).any(|(a, b)| a != b), "law 4 adapted");
        let bytes = u.serialize_state().unwrap();
        let mut v = ControllerUnit::deserialize_state(&bytes).unwrap();
        assert_eq!(estimates(&v), e);
        // Both continue identically.
        let x0 = vr_of("x");
        for unit in [&mut u, &mut v] {
            let x = unit.get_real(x0).unwrap();
            unit.set_real(x0, x + 0.1).unwrap();
            unit.calculate_values(&log).unwrap();
        }
        assert!(u.outputs.is_some());
        assert_eq!(u.outputs, v.outputs);
        u.do_step(8.0, 0.02, &log).unwrap();
        v.do_step(8.0, 0.02, &log).unwrap();
        assert_eq!(estimates(&u), estimates(&v));
        assert!(ControllerUnit::deserialize_state(&bytes[..bytes.len() - 3]).is_err());
    }

    /// The Gram output is the controller's smallest Gram eigenvalue for the state it is in:
    /// 0 before initialization, for a law without one and with composite adaptation off; the
    /// controller's own number otherwise, the same after a restored FMU state, and computed
    /// anew after a step (never a stale value).
    #[test]
    fn gram_output_is_the_controllers_smallest_eigenvalue() {
        let log = Logger::silent();
        let gram = vr::GRAM_SMALLEST_EIGENVALUE;
        let mut fresh = ControllerUnit::new();
        assert_eq!(fresh.get_real(gram).unwrap(), 0.0);
        assert!(
            fresh.set_real(gram, 1.0).is_err(),
            "an output is not settable"
        );
        fresh.exit_initialization(&log).unwrap();
        assert_eq!(
            fresh.get_real(gram).unwrap(),
            0.0,
            "law 1 has no Gram matrix"
        );
        // Law 4 with composite adaptation off: nothing accumulates.
        let u = flown_unit_with(|u| {
            u.set_real(vr_of("adapt_composite_gamma"), 0.0).unwrap();
        });
        assert_eq!(u.get_real(gram).unwrap(), 0.0);
        // On (the default): the controller's own number.
        let mut u = flown_unit();
        let direct = |u: &ControllerUnit| {
            let c = u.controller.as_ref().unwrap();
            let g = c.hold().unwrap().gram();
            assert!(g.iter().any(|&x| x != 0.0), "the Gram matrix took data");
            c.gram_smallest_eigenvalue().unwrap()
        };
        let before = direct(&u);
        assert!(before.is_finite() && before >= 0.0, "{before}");
        assert_eq!(u.get_real(gram).unwrap(), before);
        let v = ControllerUnit::deserialize_state(&u.serialize_state().unwrap()).unwrap();
        assert_eq!(v.get_real(gram).unwrap(), before);
        // A step changes the Gram matrix; the output is computed again for it.
        let g0 = u.controller.as_ref().unwrap().hold().unwrap().gram();
        u.do_step(8.0, 0.02, &log).unwrap();
        assert_ne!(g0, u.controller.as_ref().unwrap().hold().unwrap().gram());
        assert!(
            u.gram_eigenvalue.get().is_none(),
            "a step drops the computed value"
        );
        assert_eq!(u.get_real(gram).unwrap(), direct(&u));
    }

    /// The outputs are computed once from the inputs and read from that: a read after a set
    /// input sees the new command, repeated reads see the same one.
    #[test]
    fn outputs_follow_the_inputs() {
        let log = Logger::silent();
        let mut u = ControllerUnit::new();
        u.exit_initialization(&log).unwrap();
        u.set_real(vr_of("x"), 1.0).unwrap();
        u.calculate_values(&log).unwrap();
        let error = vr_of("along_track_error");
        let first = u.get_real(error).unwrap();
        assert_eq!(u.get_real(error).unwrap(), first);
        u.set_real(vr_of("x"), 3.0).unwrap();
        assert!(u.outputs.is_none(), "a set input invalidates the outputs");
        u.calculate_values(&log).unwrap();
        assert_ne!(u.get_real(error).unwrap(), first);
        let (c, d) = u.build().unwrap().output(0.0, &u.inputs).unwrap();
        let o = u.outputs.unwrap();
        assert_eq!(o[0], c.thrust);
        assert_eq!(o[11], d.errors.vertical);
    }

    #[test]
    fn saturation_outputs_are_the_diagnostics() {
        let log = Logger::silent();
        let mut u = ControllerUnit::new();
        u.exit_initialization(&log).unwrap();
        let flags = |u: &ControllerUnit| -> [bool; 3] {
            std::array::from_fn(|i| u.get_boolean(vr::SATURATED + i as u32).unwrap())
        };
        // On the path at cruise: nothing at a limit. 30 m east of it, heading the wrong way:
        // the rudder goes to its limit.
        for (east, heading) in [(0.0, 0.0), (30.0, std::f64::consts::PI)] {
            u.set_real(vr_of("y"), east).unwrap();
            u.set_real(vr_of("psi"), heading).unwrap();
            u.set_real(vr_of("u"), 1.5).unwrap();
            u.calculate_values(&log).unwrap();
            let (_, d) = u.build().unwrap().output(0.0, &u.inputs).unwrap();
            assert_eq!(flags(&u), d.saturated, "east {east}, heading {heading}");
        }
        assert!(
            flags(&u)[2],
            "the rudder saturates 30 m off the path, heading away"
        );
        assert!(
            u.get_boolean(vr_of("x")).is_err(),
            "a Real is not a Boolean"
        );
    }
}
