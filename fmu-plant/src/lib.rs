//! The vehicle as an FMI 2.0 co-simulation unit, `auv_plant`: a model adapter and its variable
//! table over [`fmi_glue`]. All physics is in [`model`].
//!
//! | value references | variables |
//! |---|---|
//! | 1–6 | inputs `thrust` (N), `stern_plane`, `rudder` (rad), `current_north/east/down` (m/s) |
//! | 11–22 | outputs `x y z` (m), `phi theta psi` (rad), `u v w` (m/s), `p q r` (rad/s) |
//! | 31–42 | parameters `x0 … r0`: the initial state |
//! | 61–72 | locals `der(x) … der(r)`: the state derivatives (Model Exchange) |
//! | 50 | parameter `step`: the internal RK4 step (s) |
//! | 100… | parameters: every vehicle coefficient, in `model::PARAMETERS` order |
//! | 7 | input `propeller_speed` (rev/s): the shaft-speed command when `propeller_model` = 2 |
//! | 200–206 | parameters: the actuator options, in `model::actuators::ACTUATOR_PARAMETERS` order |
//! | 207 | parameter `propeller_model` (Integer): 0 ideal thruster, 1 propeller map driven by `thrust`, 2 by `propeller_speed` |
//! | 211–213 | locals: the actuator states (`thruster_state`, `stern_plane_delivered`, `rudder_delivered`) |
//! | 214 | local `delivered_thrust` (N): the thrust the vehicle receives now |
//! | 215 | parameter `current_schedule` (String): a current over time, added to the `current_*` inputs |
//!
//! **Current**: the water's velocity the vehicle sees is the `current_north/east/down` inputs
//! plus, when `current_schedule` is set, the schedule's value at the time: a table
//! `"t,north,east,down;t,north,east,down;…"` (s, m/s NED; times increasing), linear between
//! its points and held at its first and last values outside them
//! ([`model::current::CurrentProfile`], the table a scenario's time-varying current is). In
//! Co-Simulation a step from `t` flies the value at `t`, held over the step, exactly as a master
//! setting the inputs to the schedule's values at every communication point would; in Model
//! Exchange and for `der(·)` it is the value at the unit's time (the experiment's start time,
//! then the end of the last step, or `SetTime`). So a master that cannot drive inputs over time
//! (an SSP parameter set alone) flies a time-varying current, and an empty schedule (the
//! default) leaves the inputs as they are: the plant is then the one without the parameter, bit
//! for bit.
//!
//! **Actuators** ([`model::actuators`]): with the defaults (every option off) the vehicle takes
//! `thrust`, `stern_plane` and `rudder` as they are, and the unit is Prestero's plant bit for
//! bit. The options add fin-servo and thruster first-order lags, a fin rate limit, and a
//! propeller map whose thrust falls with the advance speed; the command is then held over the
//! communication step and the actuator states (part of the FMU state) are integrated with the
//! vehicle's RK4 steps. `propeller_model` 1 keeps `thrust` as the command (converted to the
//! shaft speed that gives it at zero advance); 2 takes the shaft speed from `propeller_speed`
//! and ignores `thrust`. `der(·)` are then evaluated with the delivered actuator values.
//! Model Exchange has only the vehicle's 12 continuous states, so it refuses non-default
//! actuator options at `ExitInitializationMode` (with a message naming them); directional and
//! adjoint derivatives, which are of the vehicle with ideal actuators, are refused with them
//! too.
//!
//! A communication step of length `h` is integrated in the fewest equal RK4 steps no longer
//! than `step` ([`model::Vehicle::integrate`]), so any step size works. Outputs are states and
//! depend on no input (no algebraic loop for any master).
//!
//! **Initialization Mode**: every variable can be read. Outputs are the initial state `x0 … r0`,
//! `der(·)` and directional derivatives are computed at that state from the current parameters
//! and inputs (the vehicle `ExitInitializationMode` will build), so a master sees the values it
//! will get right after initialization.
//!
//! **Model Exchange** (FMI 2 and 3): the continuous states are the 12 outputs, their derivatives
//! `der(·)` come from the generated right-hand side ([`model::Vehicle::rhs`]); nominals 1 (m,
//! rad, m/s, rad/s); no event indicators. The pitch singularity (θ = ±90°) or a non-finite state
//! makes `GetDerivatives` return Error with the reason logged, never NaN.
//!
//! **Directional derivatives** (both versions, both interfaces) as seeded products of the
//! generated code, never a full Jacobian: `GetDirectionalDerivative` is one forward sweep `J v`
//! ([`model::Vehicle::jacobian_vector_product`]), `fmi3GetAdjointDerivative` one reverse sweep
//! `wᵀ J` ([`model::Vehicle::vector_jacobian_product`]); the vehicle is evaluated only if a
//! state derivative is among the unknowns. Unknowns are the derivatives `der(·)` and the
//! outputs (= states: identity rows); knowns are the states and the inputs `thrust`,
//! `stern_plane`, `rudder` (repeated knowns add their seeds). The current inputs are refused as
//! knowns (derivatives with respect to the current are not generated).

use std::borrow::Cow;
use std::cell::Cell;

use fmi_glue::state_bytes::{StateReader, StateWriter};
use fmi_glue::{
    no_such_variable, Capabilities, CoSimModel, DefaultExperiment, DirectReal, Logger, ModelError,
    ModelExchange, ModelInfo, StepOutcome, Variable,
};
use model::actuators::{
    ActuatorParams, ActuatorState, Actuators, PropellerModel, ACTUATOR_PARAMETERS,
    N_ACTUATOR_PARAMETERS,
};
use model::current::CurrentProfile;
use model::physics::{State, STATE_NAMES, STATE_UNITS};
use model::vehicle::REMUS100_VALUES;
use model::{Vehicle, VehicleParams, N_PARAMETERS, PARAMETERS};

/// Value references.
pub mod vr {
    pub const INPUTS: u32 = 1;
    pub const OUTPUTS: u32 = 11;
    pub const INITIAL_STATE: u32 = 31;
    pub const STEP: u32 = 50;
    pub const DERIVATIVES: u32 = 61;
    pub const PARAMETERS: u32 = 100;
    pub const PROPELLER_SPEED: u32 = 7;
    pub const ACTUATORS: u32 = 200;
    pub const PROPELLER_MODEL: u32 = 207;
    pub const ACTUATOR_STATES: u32 = 211;
    pub const DELIVERED_THRUST: u32 = 214;
    pub const CURRENT_SCHEDULE: u32 = 215;
}

const N_INPUTS: usize = 6;
/// The inputs the vehicle is controlled by (thrust, stern plane, rudder): the first three.
const N_CONTROLS: usize = 3;
/// The smallest internal RK4 step (the `min` of `step`).
const MIN_STEP: f64 = 1e-6;
/// The internal RK4 step of a new instance, s.
const DEFAULT_STEP: f64 = 0.02;
/// The most RK4 steps one `fmi2DoStep` may take (about a second of work): a huge communication
/// step is discarded instead of keeping the call busy for hours.
const MAX_SUBSTEPS: f64 = 1e6;
const N_VARIABLES: usize =
    N_INPUTS + 12 + 12 + 12 + 1 + N_PARAMETERS + 1 + N_ACTUATOR_PARAMETERS + 1 + 3 + 1 + 1;
const ACTUATOR_STATE_NAMES: [&str; 3] = [
    "thruster_state",
    "stern_plane_delivered",
    "rudder_delivered",
];
const ACTUATOR_STATE_UNITS: [&str; 3] = ["", "rad", "rad"];
const ACTUATOR_STATE_DOCS: [&str; 3] = [
    "the thruster's lagged state: the thrust (N) with propeller_model 0, the shaft speed (rev/s) with a propeller map",
    "stern-plane deflection the servo delivers (the command after lag and rate limit)",
    "rudder deflection the servo delivers",
];
const INPUT_NAMES: [&str; N_INPUTS] = [
    "thrust",
    "stern_plane",
    "rudder",
    "current_north",
    "current_east",
    "current_down",
];
const INPUT_UNITS: [&str; N_INPUTS] = ["N", "rad", "rad", "m/s", "m/s", "m/s"];
const INPUT_DOCS: [&str; N_INPUTS] = [
    "propeller thrust along body x",
    "stern-plane deflection (positive: trailing edge down, pitches the nose down)",
    "rudder deflection (positive: turns to port)",
    "ocean current, north component (NED; current_schedule, when set, adds to it)",
    "ocean current, east component",
    "ocean current, down component",
];
const STATE_DOCS: [&str; 12] = [
    "north position of the body origin (centre of buoyancy)",
    "east position",
    "depth (positive down)",
    "roll (ZYX Euler)",
    "pitch, positive nose up (ZYX Euler)",
    "heading from north, positive to starboard (ZYX Euler)",
    "surge velocity relative to the earth, body frame",
    "sway velocity relative to the earth, body frame",
    "heave velocity relative to the earth, body frame",
    "roll rate, body frame",
    "pitch rate, body frame",
    "yaw rate, body frame",
];
const INITIAL_NAMES: [&str; 12] = [
    "x0", "y0", "z0", "phi0", "theta0", "psi0", "u0", "v0", "w0", "p0", "q0", "r0",
];
const DERIVATIVE_NAMES: [&str; 12] = [
    "der(x)",
    "der(y)",
    "der(z)",
    "der(phi)",
    "der(theta)",
    "der(psi)",
    "der(u)",
    "der(v)",
    "der(w)",
    "der(p)",
    "der(q)",
    "der(r)",
];
const DERIVATIVE_UNITS: [&str; 12] = [
    "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s", "m/s2", "m/s2", "m/s2", "rad/s2", "rad/s2",
    "rad/s2",
];
const INITIAL_START: [f64; 12] = [0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
/// The value reference of each output's initial-state parameter (an output's initial value
/// depends on it).
static INITIAL_VRS: [u32; 12] = {
    let mut a = [0u32; 12];
    let mut i = 0;
    while i < 12 {
        a[i] = vr::INITIAL_STATE + i as u32;
        i += 1;
    }
    a
};

/// Whether state derivative `i` depends on the current (the water's velocity): the body-frame
/// velocity derivatives do, through the relative velocity `ν_r = ν − Rᵀ v_c`; the kinematics
/// `η' = J(η) ν` (ν over ground) do not. The `derivative_dependencies_are_the_structure` test
/// checks both against finite differences.
const fn depends_on_current(i: usize) -> bool {
    i >= 6
}

/// The knowns each state derivative depends on (`<ModelStructure><Derivatives>` dependencies),
/// as value references in ascending order: the states and controls `model`'s
/// `RHS_JACOBIAN_PATTERN` marks (columns `x … r thrust stern_plane rudder`) and the current for
/// the velocity derivatives. Row `i` uses the first `count[i]` entries of `knowns[i]`.
struct DerivativeKnowns {
    knowns: [[u32; N_INPUTS + 12]; 12],
    count: [usize; 12],
}

static DERIVATIVE_KNOWNS: DerivativeKnowns = {
    let pattern = model::generated::RHS_JACOBIAN_PATTERN;
    let mut d = DerivativeKnowns {
        knowns: [[0u32; N_INPUTS + 12]; 12],
        count: [0; 12],
    };
    let mut i = 0;
    while i < 12 {
        let marks = pattern[i].as_bytes();
        let mut n = 0;
        // Inputs first (their value references are the smallest), then the states.
        let mut j = 0;
        while j < N_INPUTS {
            let used = if j < N_CONTROLS {
                marks[12 + j] == b'x'
            } else {
                depends_on_current(i)
            };
            if used {
                d.knowns[i][n] = vr::INPUTS + j as u32;
                n += 1;
            }
            j += 1;
        }
        j = 0;
        while j < 12 {
            if marks[j] == b'x' {
                d.knowns[i][n] = vr::OUTPUTS + j as u32;
                n += 1;
            }
            j += 1;
        }
        d.count[i] = n;
        i += 1;
    }
    d
};

/// Where a variable's value lives in [`Plant`]. Every row of the table carries one, and get,
/// set, FMU-state serialisation and the start values of a new instance all go through it, so a
/// new variable is one row (and, for a new kind of value, one `Slot` arm).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Slot {
    /// `inputs[i]` (thrust, fins, current).
    Input(usize),
    /// State `i`: the integrated state after initialization, the initial state before.
    State(usize),
    /// The derivative of state `i` (computed, never stored).
    Derivative(usize),
    /// `initial[i]`, the parameter `x0 … r0`.
    InitialState(usize),
    /// The internal RK4 step.
    Step,
    /// Vehicle coefficient `params[i]`, in `model::PARAMETERS` order.
    Vehicle(usize),
    /// The shaft-speed command `propeller_speed` (rev/s).
    PropellerSpeed,
    /// Actuator option `actuator_params[i]`, in `ACTUATOR_PARAMETERS` order.
    Actuator(usize),
    /// `propeller_model` (Integer; kept as its value).
    PropellerModel,
    /// Actuator state `i` (thruster, stern plane, rudder).
    ActuatorState(usize),
    /// The thrust the vehicle receives (computed).
    DeliveredThrust,
    /// `current_schedule` (String; kept as its table).
    CurrentSchedule,
}

/// One row of the plant's table: the FMI variable and where its value lives.
#[derive(Clone, Copy, Debug)]
struct Row {
    variable: Variable,
    slot: Slot,
}

const fn rows() -> [Row; N_VARIABLES] {
    let mut t = [Row {
        variable: Variable::real_input("", 0, 0.0),
        slot: Slot::Step,
    }; N_VARIABLES];
    let mut k = 0;
    let mut i = 0;
    while i < N_INPUTS {
        t[k] = Row {
            variable: Variable::real_input(INPUT_NAMES[i], vr::INPUTS + i as u32, 0.0)
                .unit(INPUT_UNITS[i])
                .description(INPUT_DOCS[i]),
            slot: Slot::Input(i),
        };
        k += 1;
        i += 1;
    }
    i = 0;
    while i < 12 {
        t[k] = Row {
            variable: Variable::real_output(
                STATE_NAMES[i],
                vr::OUTPUTS + i as u32,
                INITIAL_START[i],
            )
            .unit(STATE_UNITS[i])
            .nominal(1.0)
            .depends_on(&[])
            .initial_depends_on(std::slice::from_ref(&INITIAL_VRS[i]))
            .description(STATE_DOCS[i]),
            slot: Slot::State(i),
        };
        k += 1;
        i += 1;
    }
    i = 0;
    while i < 12 {
        t[k] = Row {
            variable: Variable::real_state_derivative(
                DERIVATIVE_NAMES[i],
                vr::DERIVATIVES + i as u32,
                vr::OUTPUTS + i as u32,
            )
            .unit(DERIVATIVE_UNITS[i])
            .depends_on(
                DERIVATIVE_KNOWNS.knowns[i]
                    .split_at(DERIVATIVE_KNOWNS.count[i])
                    .0,
            )
            .description("time derivative of the state (Model Exchange)"),
            slot: Slot::Derivative(i),
        };
        k += 1;
        i += 1;
    }
    i = 0;
    while i < 12 {
        t[k] = Row {
            variable: Variable::real_parameter(
                INITIAL_NAMES[i],
                vr::INITIAL_STATE + i as u32,
                INITIAL_START[i],
            )
            .unit(STATE_UNITS[i])
            .description("initial value of the state of the same name without the 0"),
            slot: Slot::InitialState(i),
        };
        k += 1;
        i += 1;
    }
    t[k] = Row {
        variable: Variable::real_parameter("step", vr::STEP, DEFAULT_STEP)
            .unit("s")
            .min(MIN_STEP)
            .description("internal RK4 step: each communication step is split into equal steps no longer than this"),
        slot: Slot::Step,
    };
    k += 1;
    i = 0;
    while i < N_PARAMETERS {
        t[k] = Row {
            variable: Variable::real_parameter(
                PARAMETERS[i].name,
                vr::PARAMETERS + i as u32,
                REMUS100_VALUES[i],
            )
            .unit(PARAMETERS[i].unit)
            .description(PARAMETERS[i].description),
            slot: Slot::Vehicle(i),
        };
        k += 1;
        i += 1;
    }
    t[k] = Row {
        variable: Variable::real_input("propeller_speed", vr::PROPELLER_SPEED, 0.0)
            .unit("1/s")
            .description(
                "propeller shaft-speed command in revolutions per second, used with \
                 propeller_model 2 (thrust is then ignored)",
            ),
        slot: Slot::PropellerSpeed,
    };
    k += 1;
    i = 0;
    while i < N_ACTUATOR_PARAMETERS {
        t[k] = Row {
            variable: Variable::real_parameter(
                ACTUATOR_PARAMETERS[i].name,
                vr::ACTUATORS + i as u32,
                ACTUATOR_PARAMETERS[i].default,
            )
            .unit(ACTUATOR_PARAMETERS[i].unit)
            .description(ACTUATOR_PARAMETERS[i].description),
            slot: Slot::Actuator(i),
        };
        k += 1;
        i += 1;
    }
    t[k] = Row {
        variable: Variable::integer_parameter("propeller_model", vr::PROPELLER_MODEL, 0)
            .range(0, 2)
            .description(
                "0: thrust as commanded (no propeller map); 1: propeller map \
                 T = rho D^4 (K_T0 n|n| + k_J (u_a/D)|n|) driven by `thrust`, converted to the \
                 shaft speed giving it at zero advance; 2: the map driven by `propeller_speed`",
            ),
        slot: Slot::PropellerModel,
    };
    k += 1;
    i = 0;
    while i < 3 {
        let mut variable =
            Variable::real_local(ACTUATOR_STATE_NAMES[i], vr::ACTUATOR_STATES + i as u32, 0.0)
                .description(ACTUATOR_STATE_DOCS[i]);
        // The thruster state's unit depends on `propeller_model` (N or rev/s): none declared.
        if !ACTUATOR_STATE_UNITS[i].is_empty() {
            variable = variable.unit(ACTUATOR_STATE_UNITS[i]);
        }
        t[k] = Row {
            variable,
            slot: Slot::ActuatorState(i),
        };
        k += 1;
        i += 1;
    }
    t[k] = Row {
        variable: Variable::real_local("delivered_thrust", vr::DELIVERED_THRUST, 0.0)
            .unit("N")
            .description("the thrust the vehicle receives now (after lag and propeller map)"),
        slot: Slot::DeliveredThrust,
    };
    k += 1;
    t[k] = Row {
        variable: Variable::string_parameter("current_schedule", vr::CURRENT_SCHEDULE, "")
            .description(
            "ocean current over time, added to the current_* inputs: \"t,north,east,down;...\" \
                 (s, m/s NED, times increasing; linear between points, held outside them; a \
                 step from t flies the value at t); empty: none",
        ),
        slot: Slot::CurrentSchedule,
    };
    k += 1;
    assert!(k == N_VARIABLES, "every row filled");
    t
}

/// The plant's table: variables and where they live.
static ROWS: [Row; N_VARIABLES] = rows();

fmi_glue::variable_rows!(Row, ROWS, N_VARIABLES);

/// The slot of value reference `r`.
fn slot(r: u32) -> Option<Slot> {
    row(r).map(|row| row.slot)
}

/// One plant instance.
#[derive(Clone, Debug)]
pub struct Plant {
    params: [f64; N_PARAMETERS],
    initial: State,
    step: f64,
    inputs: [f64; N_INPUTS],
    state: State,
    vehicle: Option<Vehicle>,
    /// `propeller_speed` (rev/s).
    propeller_speed: f64,
    actuator_params: [f64; N_ACTUATOR_PARAMETERS],
    propeller_model: PropellerModel,
    /// The actuators built at initialization (with the vehicle).
    actuators: Actuators,
    actuator_state: ActuatorState,
    /// The derivatives at the current state and inputs, computed on first read after a change
    /// (cleared by `calculate_values`, which the glue calls after every change).
    derivatives: Cell<Option<State>>,
    /// `current_schedule` (`None`: empty).
    schedule: Option<CurrentProfile>,
    /// The unit's time (s): the experiment's start, then the end of the last step (or
    /// `SetTime`); where `der(·)` take the schedule's value.
    time: f64,
}

impl Plant {
    /// The control inputs and the current at the unit's time (the table's first `N_CONTROLS`
    /// inputs, then the current's north, east, down with the schedule's value added).
    fn input(&self) -> ([f64; N_CONTROLS], [f64; 3]) {
        let (u, _) = self.inputs.split_at(N_CONTROLS);
        let mut controls = [0.0; N_CONTROLS];
        controls.copy_from_slice(u);
        (controls, self.current_at(self.time))
    }

    /// The current the vehicle sees at `t`: the inputs, plus the schedule's value when there is
    /// one (without one, the inputs untouched).
    fn current_at(&self, t: f64) -> [f64; 3] {
        let mut current = [0.0; 3];
        current.copy_from_slice(&self.inputs[N_CONTROLS..]);
        if let Some(schedule) = &self.schedule {
            let scheduled = schedule.at(t);
            for (c, s) in current.iter_mut().zip(scheduled) {
                *c += s;
            }
        }
        current
    }

    /// The vehicle: after initialization the one built then; before (Initialization Mode, where
    /// a master may read derivatives and outputs) one built from the current parameters, the
    /// same one `exit_initialization` will build.
    fn vehicle(&self) -> Result<Cow<'_, Vehicle>, String> {
        match &self.vehicle {
            Some(v) => Ok(Cow::Borrowed(v)),
            None => Vehicle::new(VehicleParams::from_array(&self.params))
                .map(Cow::Owned)
                .map_err(|e| format!("the current parameters give no valid vehicle: {e}")),
        }
    }

    /// The state: after initialization the integrated one, before it the initial state `x0 … r0`
    /// (which is what the outputs read then).
    fn current_state(&self) -> &State {
        if self.vehicle.is_some() {
            &self.state
        } else {
            &self.initial
        }
    }

    /// The actuator options as set.
    fn actuator_params(&self) -> ActuatorParams {
        ActuatorParams::from_array(&self.actuator_params, self.propeller_model)
    }

    /// The actuators: after initialization the ones built then, before it from the current
    /// parameters.
    fn current_actuators(&self) -> Result<Actuators, String> {
        if self.vehicle.is_some() {
            Ok(self.actuators)
        } else {
            Actuators::new(self.actuator_params()).map_err(|e| e.to_string())
        }
    }

    /// The command the actuators follow: `[thrust or propeller_speed, stern_plane, rudder]`.
    fn command(&self) -> [f64; N_CONTROLS] {
        let ([thrust, stern_plane, rudder], _) = self.input();
        let propulsion = match self.propeller_model {
            PropellerModel::ShaftSpeedCommand => self.propeller_speed,
            PropellerModel::Ideal | PropellerModel::ThrustCommand => thrust,
        };
        [propulsion, stern_plane, rudder]
    }

    /// What the vehicle receives now: the inputs as they are with ideal actuators, else what
    /// the actuators deliver at the current state.
    fn delivered(&self) -> Result<([f64; N_CONTROLS], [f64; 3]), String> {
        let (u, c) = self.input();
        let actuators = self.current_actuators()?;
        if actuators.params().is_ideal() {
            return Ok((u, c));
        }
        Ok((
            actuators.delivered(&self.actuator_state, self.current_state(), &c),
            c,
        ))
    }

    /// Refuses the derivative products with actuator options (they are of the vehicle alone).
    fn check_ideal_actuators(&self, what: &str) -> Result<(), String> {
        if self.actuator_params().is_ideal() {
            Ok(())
        } else {
            Err(format!(
                "{what} are of the vehicle with ideal actuators; with actuator options \
                 (fin_time_constant, fin_rate_limit, thruster_time_constant, propeller_model) \
                 they are not available"
            ))
        }
    }

    /// `x' = f(x, u, v_c)` at the current point with the delivered inputs (cached until the
    /// next change).
    fn rhs(&self) -> Result<State, String> {
        if let Some(d) = self.derivatives.get() {
            return Ok(d);
        }
        let (u, c) = self.delivered()?;
        let d = self
            .vehicle()?
            .rhs(self.current_state(), &u, &c)
            .map_err(|e| e.to_string())?;
        self.derivatives.set(Some(d));
        Ok(d)
    }

    /// The Jacobian rows of the unknowns with respect to the knowns, row-major
    /// `unknowns.len() × knowns.len()` (the tests' reference for the seeded products).
    #[cfg(test)]
    fn jacobian(&self, unknowns: &[u32], knowns: &[u32]) -> Result<Vec<f64>, String> {
        let known = parse_knowns(knowns)?;
        let unknown = parse_unknowns(unknowns)?;
        let lin = if unknown.iter().any(|u| matches!(u, Unknown::Derivative(_))) {
            let (u, c) = self.input();
            Some(
                self.vehicle()?
                    .linearize(self.current_state(), &u, &c)
                    .map_err(|e| format!("Jacobian: {e}"))?,
            )
        } else {
            None
        };
        let mut jac = Vec::with_capacity(unknowns.len() * knowns.len());
        for u in &unknown {
            for k in &known {
                jac.push(match (u, k, &lin) {
                    (Unknown::Derivative(i), Known::State(j), Some(lin)) => lin.dfdx[12 * i + j],
                    (Unknown::Derivative(i), Known::Input(j), Some(lin)) => {
                        lin.dfdu[N_CONTROLS * i + j]
                    }
                    (Unknown::Derivative(_), _, None) => return Err("internal: no Jacobian".into()),
                    (Unknown::State(i), Known::State(j), _) if i == j => 1.0,
                    (Unknown::State(_), _, _) => 0.0,
                });
            }
        }
        Ok(jac)
    }

    /// `J v` for the seeds on the knowns, from one forward sweep of the generated code (the
    /// vehicle is evaluated only when a state derivative is among the unknowns).
    fn jacobian_times(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
    ) -> Result<Vec<f64>, String> {
        self.check_ideal_actuators("directional derivatives")?;
        let known = parse_knowns(knowns)?;
        let unknown = parse_unknowns(unknowns)?;
        let (mut x_dir, mut u_dir) = ([0.0; 12], [0.0; N_CONTROLS]);
        for (k, &s) in known.iter().zip(seed) {
            match *k {
                Known::State(j) => x_dir[j] += s,
                Known::Input(j) => u_dir[j] += s,
            }
        }
        let jv = if unknown.iter().any(|u| matches!(u, Unknown::Derivative(_))) {
            let (u, c) = self.input();
            self.vehicle()?
                .jacobian_vector_product(self.current_state(), &u, &c, &x_dir, &u_dir)
                .map_err(|e| format!("directional derivative: {e}"))?
                .1
        } else {
            [0.0; 12]
        };
        Ok(unknown
            .iter()
            .map(|u| match *u {
                Unknown::Derivative(i) => jv[i],
                Unknown::State(i) => x_dir[i],
            })
            .collect())
    }

    /// `wᵀ J` for the weights on the unknowns, from one reverse sweep of the generated code.
    fn times_jacobian(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        weight: &[f64],
    ) -> Result<Vec<f64>, String> {
        self.check_ideal_actuators("adjoint derivatives")?;
        let known = parse_knowns(knowns)?;
        let unknown = parse_unknowns(unknowns)?;
        // Weights of the state derivatives, and of the outputs (which are the states).
        let (mut w_der, mut w_state) = ([0.0; 12], [0.0; 12]);
        for (u, &w) in unknown.iter().zip(weight) {
            match *u {
                Unknown::Derivative(i) => w_der[i] += w,
                Unknown::State(i) => w_state[i] += w,
            }
        }
        let (wjx, wju) = if unknown.iter().any(|u| matches!(u, Unknown::Derivative(_))) {
            let (u, c) = self.input();
            let (_, wjx, wju) = self
                .vehicle()?
                .vector_jacobian_product(self.current_state(), &u, &c, &w_der)
                .map_err(|e| format!("adjoint derivative: {e}"))?;
            (wjx, wju)
        } else {
            ([0.0; 12], [0.0; N_CONTROLS])
        };
        Ok(known
            .iter()
            .map(|k| match *k {
                Known::State(j) => wjx[j] + w_state[j],
                Known::Input(j) => wju[j],
            })
            .collect())
    }
}

/// What a known of a derivative call is.
enum Known {
    State(usize),
    Input(usize),
}

/// What an unknown of a derivative call is.
enum Unknown {
    Derivative(usize),
    State(usize),
}

/// The knowns: states and control inputs (the current is refused, with the reason).
fn parse_knowns(knowns: &[u32]) -> Result<Vec<Known>, String> {
    knowns
        .iter()
        .map(|&r| match slot(r) {
            Some(Slot::State(j)) => Ok(Known::State(j)),
            Some(Slot::Input(j)) if j < N_CONTROLS => Ok(Known::Input(j)),
            Some(Slot::Input(_)) => Err(format!(
                "known {r} is an ocean-current input: derivatives with respect to the \
                 current are not generated (use thrust, stern_plane, rudder or the states)"
            )),
            _ => Err(format!(
                "known {r} is neither a state (11-22) nor a control input (1-3)"
            )),
        })
        .collect()
}

/// The unknowns: state derivatives and outputs (= states).
fn parse_unknowns(unknowns: &[u32]) -> Result<Vec<Unknown>, String> {
    unknowns
        .iter()
        .map(|&r| match slot(r) {
            Some(Slot::Derivative(i)) => Ok(Unknown::Derivative(i)),
            Some(Slot::State(i)) => Ok(Unknown::State(i)),
            _ => Err(format!(
                "unknown {r} is neither a state derivative (61-72) nor an output (11-22)"
            )),
        })
        .collect()
}

impl Plant {
    /// The value in `slot` (inline: every output read of a step comes here).
    #[inline(always)]
    fn read(&self, slot: Slot) -> Result<f64, String> {
        match slot {
            Slot::State(i) => Ok(self.current_state()[i]),
            Slot::Derivative(i) => self.derivative(i),
            Slot::DeliveredThrust => {
                let ([thrust, _, _], _) = self.delivered()?;
                Ok(thrust)
            }
            other => Ok(self.stored(other)),
        }
    }

    /// State derivative `i` (evaluates the vehicle on the first read after a change).
    #[inline(never)]
    fn derivative(&self, i: usize) -> Result<f64, String> {
        Ok(self.rhs()?[i])
    }

    /// The value kept in `slot` (for the states the integrated state, also before
    /// initialization; the derivatives are computed, so nothing is kept: 0).
    fn stored(&self, slot: Slot) -> f64 {
        match slot {
            Slot::Input(i) => self.inputs[i],
            Slot::State(i) => self.state[i],
            Slot::Derivative(_) => 0.0,
            Slot::InitialState(i) => self.initial[i],
            Slot::Step => self.step,
            Slot::Vehicle(i) => self.params[i],
            Slot::PropellerSpeed => self.propeller_speed,
            Slot::Actuator(i) => self.actuator_params[i],
            Slot::PropellerModel => f64::from(self.propeller_model.to_integer()),
            Slot::ActuatorState(i) => self.actuator_state.to_array()[i],
            Slot::DeliveredThrust | Slot::CurrentSchedule => 0.0,
        }
    }

    /// Set the Real variable of `row` (value reference `r`): finite values only, the step
    /// not below its minimum, never a state or derivative.
    #[inline(always)]
    fn write(&mut self, row: &Row, r: u32, v: f64) -> Result<(), String> {
        match row.slot {
            Slot::Input(_) | Slot::PropellerSpeed if !v.is_finite() => Err(format!(
                "input `{}` must be finite, got {v}",
                row.variable.name
            )),
            Slot::State(_)
            | Slot::Derivative(_)
            | Slot::PropellerModel
            | Slot::ActuatorState(_)
            | Slot::DeliveredThrust
            | Slot::CurrentSchedule => Err(no_such_variable(r)),
            Slot::Actuator(i) => {
                // The model's own validation, which names the parameter.
                let mut values = self.actuator_params;
                if let Some(slot) = values.get_mut(i) {
                    *slot = v;
                }
                ActuatorParams::from_array(&values, self.propeller_model)
                    .validate()
                    .map_err(|e| e.to_string())?;
                self.store(Slot::Actuator(i), v);
                Ok(())
            }
            _ if !v.is_finite() => Err(format!(
                "value reference {r}: parameters must be finite, got {v}"
            )),
            Slot::Step if v < MIN_STEP => {
                Err(format!("`step` must be at least {MIN_STEP} s, got {v}"))
            }
            s => {
                self.store(s, v);
                Ok(())
            }
        }
    }

    /// Store `v` in `slot` without checks (start values, deserialisation). The state slot
    /// holds the integrated state; derivatives are computed, never stored.
    fn store(&mut self, slot: Slot, v: f64) {
        match slot {
            Slot::Input(i) => self.inputs[i] = v,
            Slot::State(i) => self.state[i] = v,
            Slot::Derivative(_) => {}
            Slot::InitialState(i) => self.initial[i] = v,
            Slot::Step => self.step = v,
            Slot::Vehicle(i) => self.params[i] = v,
            Slot::PropellerSpeed => self.propeller_speed = v,
            Slot::Actuator(i) => self.actuator_params[i] = v,
            Slot::PropellerModel => {
                // Only values `write_integer` accepted or a start value reach here.
                if let Some(m) = PropellerModel::from_integer(v as i32) {
                    self.propeller_model = m;
                }
            }
            Slot::ActuatorState(i) => {
                let mut a = self.actuator_state.to_array();
                a[i] = v;
                self.actuator_state = ActuatorState::from_array(&a);
            }
            Slot::DeliveredThrust | Slot::CurrentSchedule => {}
        }
    }

    /// Sets `current_schedule` (parsed here, so a bad table is reported where it is set).
    fn set_schedule(&mut self, text: &str) -> Result<(), String> {
        self.schedule = if text.trim().is_empty() {
            None
        } else {
            Some(CurrentProfile::parse(text).map_err(|e| format!("`current_schedule`: {e}"))?)
        };
        self.derivatives.set(None);
        Ok(())
    }

    /// `current_schedule` as read back (the table in its text form; empty: none).
    fn schedule_text(&self) -> String {
        self.schedule
            .as_ref()
            .map(CurrentProfile::to_text)
            .unwrap_or_default()
    }
}

/// Whether a slot is part of the serialized FMU state (everything but what is computed: the
/// derivatives and the delivered thrust). The actuator states are.
fn serialized(slot: Slot) -> bool {
    !matches!(
        slot,
        Slot::Derivative(_) | Slot::DeliveredThrust | Slot::CurrentSchedule
    )
}

impl CoSimModel for Plant {
    const INFO: ModelInfo = ModelInfo {
        default_experiment: Some(DefaultExperiment {
            start_time: 0.0,
            stop_time: 400.0,
            step_size: 0.02,
            tolerance: None,
        }),
        capabilities: Capabilities::ALL,
        model_exchange: true,
        ..ModelInfo::new(
            "auv_plant",
            "REMUS 100 AUV, 6-DOF Fossen model with Prestero's coefficients (generated code, RK4)",
            concat!(env!("CARGO_PKG_VERSION"), "+", env!("FMU_CONTENT_HASH")),
        )
    };
    const VARIABLES: &'static [Variable] = &VARIABLES;

    /// Every value from its row's start value.
    fn new() -> Self {
        let mut p = Plant {
            params: [0.0; N_PARAMETERS],
            initial: [0.0; 12],
            step: 0.0,
            inputs: [0.0; N_INPUTS],
            state: [0.0; 12],
            vehicle: None,
            propeller_speed: 0.0,
            actuator_params: [0.0; N_ACTUATOR_PARAMETERS],
            propeller_model: PropellerModel::Ideal,
            actuators: Actuators::default(),
            actuator_state: ActuatorState::default(),
            derivatives: Cell::new(None),
            schedule: None,
            time: 0.0,
        };
        for row in &ROWS {
            match row.variable.kind {
                fmi_glue::VarKind::Real { start, .. } => p.store(row.slot, start),
                fmi_glue::VarKind::Integer { start, .. } => p.store(row.slot, f64::from(start)),
                fmi_glue::VarKind::String { start } if row.slot == Slot::CurrentSchedule => {
                    // The table's start value is the empty schedule.
                    let _ = p.set_schedule(start);
                }
                _ => {}
            }
        }
        p
    }

    fn get_string(&self, r: u32) -> Result<String, String> {
        match slot(r) {
            Some(Slot::CurrentSchedule) => Ok(self.schedule_text()),
            _ => Err(no_such_variable(r)),
        }
    }

    fn set_string(&mut self, r: u32, v: &str) -> Result<(), String> {
        match slot(r) {
            Some(Slot::CurrentSchedule) => self.set_schedule(v),
            _ => Err(no_such_variable(r)),
        }
    }

    fn enter_initialization(
        &mut self,
        experiment: &fmi_glue::Experiment,
        _log: &Logger,
    ) -> Result<(), ModelError> {
        self.time = experiment.start_time;
        self.derivatives.set(None);
        Ok(())
    }

    fn get_integer(&self, r: u32) -> Result<i32, String> {
        match slot(r) {
            Some(Slot::PropellerModel) => Ok(self.propeller_model.to_integer()),
            _ => Err(no_such_variable(r)),
        }
    }

    fn set_integer(&mut self, r: u32, v: i32) -> Result<(), String> {
        match slot(r) {
            Some(Slot::PropellerModel) => {
                self.propeller_model = PropellerModel::from_integer(v)
                    .ok_or_else(|| format!("`propeller_model` must be 0, 1 or 2, got {v}"))?;
                Ok(())
            }
            _ => Err(no_such_variable(r)),
        }
    }

    fn get_real(&self, r: u32) -> Result<f64, String> {
        match slot(r) {
            Some(s) => self.read(s),
            None => Err(no_such_variable(r)),
        }
    }

    #[inline(always)]
    fn get_real_at(&self, position: usize, r: u32) -> Result<f64, String> {
        match row_at(position, r) {
            Some(row) => self.read(row.slot),
            None => Err(no_such_variable(r)),
        }
    }

    #[inline(always)]
    fn set_real_at(&mut self, position: usize, r: u32, v: f64) -> Result<(), String> {
        let row = row_at(position, r).ok_or_else(|| no_such_variable(r))?;
        self.write(row, r, v)
    }

    /// The inputs are stored as they are set (finite values), the states read as they are
    /// integrated: the glue copies them (the other rows have checks or computations).
    #[inline]
    fn direct_real(position: usize) -> Option<DirectReal> {
        match ROWS.get(position)?.slot {
            Slot::Input(i) => DirectReal::at(DirectReal::SETTABLE, i),
            Slot::State(i) => DirectReal::at(DirectReal::COMPUTED, i),
            _ => None,
        }
    }

    #[inline(always)]
    fn real_banks(&self) -> [&[f64]; 2] {
        [&self.inputs, self.current_state()]
    }

    #[inline(always)]
    fn settable_bank(&mut self) -> &mut [f64] {
        &mut self.inputs
    }

    fn calculate_values(&mut self, _log: &Logger) -> Result<(), ModelError> {
        self.derivatives.set(None);
        Ok(())
    }

    fn set_real(&mut self, r: u32, v: f64) -> Result<(), String> {
        let row = row(r).ok_or_else(|| no_such_variable(r))?;
        self.write(row, r, v)
    }

    fn exit_initialization(&mut self, log: &Logger) -> Result<(), ModelError> {
        let params = VehicleParams::from_array(&self.params);
        let vehicle = Vehicle::new(params).map_err(|e| ModelError::Error(e.to_string()))?;
        let actuators =
            Actuators::new(self.actuator_params()).map_err(|e| ModelError::Error(e.to_string()))?;
        // Reject an initial state the physics cannot start from (NaN, pitch singularity).
        vehicle
            .rhs(&self.initial, &[0.0; 3], &[0.0; 3])
            .map_err(|e| ModelError::Error(format!("initial state: {e}")))?;
        log.event(format_args!(
            "auv_plant initialised (symmetric rhs: {}, ideal actuators: {})",
            vehicle.uses_symmetric_rhs(),
            actuators.params().is_ideal()
        ));
        self.state = self.initial;
        self.vehicle = Some(vehicle);
        self.actuators = actuators;
        // The actuators start at rest.
        self.actuator_state = ActuatorState::default();
        self.derivatives.set(None);
        Ok(())
    }

    fn reset(&mut self) {
        *self = Self::new();
    }

    fn do_step(&mut self, t: f64, h: f64, _log: &Logger) -> Result<StepOutcome, ModelError> {
        let vehicle = self
            .vehicle
            .as_ref()
            .ok_or_else(|| ModelError::Error("doStep before initialization".into()))?;
        // The current at the step's start, held over the step.
        let c = self.current_at(t);
        let command = self.command();
        if h / self.step > MAX_SUBSTEPS {
            return Ok(StepOutcome::Discard {
                message: format!(
                    "a communication step of {h} s needs {:.3e} RK4 steps of at most `step` = {} s, \
                     more than the {MAX_SUBSTEPS:e} one fmi2DoStep may take; use shorter \
                     communication steps",
                    h / self.step,
                    self.step
                ),
                reached_time: t,
                terminate: false,
            });
        }
        let mut actuator_state = self.actuator_state;
        match self.actuators.integrate(
            vehicle,
            &self.state,
            &mut actuator_state,
            &command,
            &c,
            h,
            self.step,
        ) {
            Ok(next) => {
                self.state = next;
                self.actuator_state = actuator_state;
                self.time = t + h;
                self.derivatives.set(None);
                Ok(StepOutcome::Complete)
            }
            Err(e) => Ok(StepOutcome::Discard {
                message: format!("step from t = {t} s: {e}"),
                reached_time: t,
                terminate: false,
            }),
        }
    }

    /// The current schedule and the unit's time, then the stored value of every Real and
    /// Integer row but the computed ones, in table order, then whether the vehicle was built.
    fn serialize_state(&self) -> Result<Vec<u8>, String> {
        let mut w = StateWriter::new();
        w.str(&self.schedule_text());
        w.f64(self.time);
        for row in ROWS.iter().filter(|row| serialized(row.slot)) {
            w.f64(self.stored(row.slot));
        }
        w.bool(self.vehicle.is_some());
        Ok(w.finish())
    }

    fn deserialize_state(bytes: &[u8]) -> Result<Self, String> {
        let mut r = StateReader::new(bytes);
        let mut p = Plant::new();
        p.set_schedule(&r.string()?)
            .map_err(|e| format!("serialized {e}"))?;
        p.time = r.f64()?;
        if !p.time.is_finite() {
            return Err(format!("serialized time is not finite: {}", p.time));
        }
        for row in ROWS.iter().filter(|row| serialized(row.slot)) {
            let v = r.f64()?;
            if !v.is_finite() {
                return Err(format!(
                    "serialized `{}` is not finite: {v}",
                    row.variable.name
                ));
            }
            p.store(row.slot, v);
        }
        let initialised = r.bool()?;
        r.finish()?;
        if initialised {
            p.vehicle = Some(
                Vehicle::new(VehicleParams::from_array(&p.params)).map_err(|e| e.to_string())?,
            );
            p.actuators = Actuators::new(p.actuator_params()).map_err(|e| e.to_string())?;
        }
        Ok(p)
    }

    /// Model Exchange has the vehicle's 12 continuous states only: actuator lags would be
    /// states it does not have, and a propeller map an input it does not declare.
    fn check_model_exchange(&self) -> Result<(), ModelError> {
        let p = self.actuator_params();
        if p.is_ideal() {
            return Ok(());
        }
        Err(ModelError::Error(format!(
            "Model Exchange supports only ideal actuators (its 12 continuous states are the \
             vehicle's): set fin_time_constant, fin_rate_limit and thruster_time_constant to 0 \
             and propeller_model to 0 (got {}, {}, {}, {}), or use Co-Simulation",
            p.fin_time_constant,
            p.fin_rate_limit,
            p.thruster_time_constant,
            p.propeller_model.to_integer()
        )))
    }

    fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), String> {
        if dv_known.len() != knowns.len() || dv_unknown.len() != unknowns.len() {
            return Err("internal: seed and result lengths differ from the references".into());
        }
        let jv = self.jacobian_times(unknowns, knowns, dv_known)?;
        dv_unknown.copy_from_slice(&jv);
        Ok(())
    }

    fn adjoint_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_unknown: &[f64],
        dv_known: &mut [f64],
    ) -> Result<(), String> {
        if dv_known.len() != knowns.len() || dv_unknown.len() != unknowns.len() {
            return Err("internal: seed and result lengths differ from the references".into());
        }
        let wj = self.times_jacobian(unknowns, knowns, dv_unknown)?;
        dv_known.copy_from_slice(&wj);
        Ok(())
    }
}

impl ModelExchange for Plant {
    fn continuous_states(&self, x: &mut [f64]) -> Result<(), String> {
        x.copy_from_slice(self.current_state());
        Ok(())
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "state `{}` must be finite, got {}",
                STATE_NAMES[i], x[i]
            ));
        }
        self.state.copy_from_slice(x);
        self.derivatives.set(None);
        Ok(())
    }

    fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), ModelError> {
        dx.copy_from_slice(&self.rhs()?);
        Ok(())
    }

    /// The time a `current_schedule` is read at.
    fn set_time(&mut self, time: f64) {
        self.time = time;
        self.derivatives.set(None);
    }
}

// One cdylib, both FMI versions: the fmi2* and fmi3* symbol sets do not overlap, and the same
// binary goes into auv_plant.fmu (FMI 2) and auv_plant-fmi3.fmu (FMI 3).
fmi_glue::export_fmi2!(Plant, model_exchange);
fmi_glue::export_fmi3!(Plant, model_exchange);
fmi_glue::release_at_unload!(model::process::release_process_caches);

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
            fmi_glue::fmi2::check_direct_access::<Plant>(&[0.5, -3.0, 1e-9, f64::NAN]).unwrap();
        assert!(direct >= 15, "only {direct} rows kept in banks");
    }

    #[test]
    fn positional_access_is_access_by_reference() {
        fmi_glue::fmi2::check_positional_access::<Plant>(&[
            0.5,
            -3.0,
            1e-9,
            f64::NAN,
            f64::INFINITY,
        ])
        .unwrap();
    }

    #[test]
    fn table_is_valid_and_names_are_the_bound_ones() {
        fmi_glue::variables::validate_variables(&VARIABLES).unwrap();
        fmi_glue::fmi2::check_start_values::<Plant>().unwrap();
        let outputs: Vec<_> = VARIABLES
            .iter()
            .filter(|v| v.causality == fmi_glue::Causality::Output)
            .map(|v| v.name)
            .collect();
        assert_eq!(outputs, STATE_NAMES);
    }

    /// The declared derivative dependencies are the rhs's structure for every vehicle a master
    /// may set: every state, control or current component that moves a derivative (central
    /// differences at states spread over the envelope, attitudes away from θ = ±90°, on the
    /// REMUS 100 and on perturbed vehicles whose zero coefficients are made non-zero, so that
    /// couplings the preset lacks show) is declared, and every declared one moves it on some.
    #[test]
    fn derivative_dependencies_are_the_structure() {
        let declared: Vec<Vec<u32>> = ROWS
            .iter()
            .filter(|r| matches!(r.slot, Slot::Derivative(_)))
            .map(|r| r.variable.depends_on.expect("declared").to_vec())
            .collect();
        assert_eq!(declared.len(), 12);
        // Knowns: inputs (controls, current) by value reference, then the states.
        let knowns: Vec<u32> = (0..N_INPUTS as u32)
            .map(|j| vr::INPUTS + j)
            .chain((0..12).map(|j| vr::OUTPUTS + j))
            .collect();
        let mut moved = vec![vec![false; knowns.len()]; 12];
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut draw = |lo: f64, hi: f64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            lo + (hi - lo) * (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let at = |name: &str| PARAMETERS.iter().position(|p| p.name == name).unwrap();
        let mut vehicles = vec![Vehicle::remus100()];
        for _ in 0..1000 {
            let mut p = REMUS100_VALUES;
            for v in p.iter_mut() {
                *v = if *v == 0.0 {
                    draw(-0.01, 0.01)
                } else {
                    *v * (1.0 + draw(-0.2, 0.2))
                };
            }
            // The added-mass matrix is symmetric.
            p[at("N_vdot")] = p[at("Y_rdot")];
            p[at("M_wdot")] = p[at("Z_qdot")];
            if let Ok(v) = Vehicle::new(VehicleParams::from_array(&p)) {
                vehicles.push(v);
            }
            if vehicles.len() == 20 {
                break;
            }
        }
        assert_eq!(vehicles.len(), 20, "perturbed vehicles are valid");
        for case in 0..100 {
            let vehicle = &vehicles[case % vehicles.len()];
            let mut x = [0.0; 12];
            for (k, v) in x.iter_mut().enumerate() {
                *v = match k {
                    0..=2 => draw(-50.0, 50.0),
                    3 | 5 => draw(-3.0, 3.0),
                    4 => draw(-1.2, 1.2),
                    6 => draw(0.5, 2.0),
                    7 | 8 => draw(-0.3, 0.3),
                    _ => draw(-0.3, 0.3),
                };
            }
            let inputs: Vec<f64> = (0..N_INPUTS)
                .map(|j| match j {
                    0 => draw(0.0, 10.0),
                    1 | 2 => draw(-0.2, 0.2),
                    _ => draw(-0.5, 0.5),
                })
                .collect();
            let f = |x: &[f64; 12], inputs: &[f64]| {
                let u = [inputs[0], inputs[1], inputs[2]];
                let c = [inputs[3], inputs[4], inputs[5]];
                vehicle.rhs(x, &u, &c).unwrap()
            };
            for (k, _) in knowns.iter().enumerate() {
                let h = 1e-6;
                let (mut xp, mut xm) = (x, x);
                let (mut ip, mut im) = (inputs.clone(), inputs.clone());
                if k < N_INPUTS {
                    ip[k] += h;
                    im[k] -= h;
                } else {
                    xp[k - N_INPUTS] += h;
                    xm[k - N_INPUTS] -= h;
                }
                let (a, b) = (f(&xp, &ip), f(&xm, &im));
                for i in 0..12 {
                    let d = (a[i] - b[i]) / (2.0 * h);
                    if d.abs() > 1e-9 {
                        moved[i][k] = true;
                    }
                }
            }
        }
        for i in 0..12 {
            for (k, known) in knowns.iter().enumerate() {
                let is_declared = declared[i].contains(known);
                assert_eq!(
                    is_declared, moved[i][k],
                    "derivative {i} and known {known}: declared {is_declared}, moves it {}",
                    moved[i][k]
                );
            }
            let mut sorted = declared[i].clone();
            sorted.sort_unstable();
            assert_eq!(sorted, declared[i], "ascending");
        }
    }

    fn start(row: &Row) -> f64 {
        match row.variable.kind {
            fmi_glue::VarKind::Real { start, .. } => start,
            fmi_glue::VarKind::String { start } => {
                assert_eq!(start, "", "{}: no schedule by default", row.variable.name);
                0.0
            }
            _ => panic!("{} is not Real", row.variable.name),
        }
    }

    /// The vehicle coefficients' start values are the model's REMUS 100 preset (parsed from
    /// its TOML here, by name), each initial-state parameter starts where its output does, the
    /// step is the default experiment's, and a new instance holds every start value.
    #[test]
    fn every_table_default_is_the_models_default() {
        let preset = VehicleParams::remus100().to_array();
        let plant = Plant::new();
        let mut vehicle_rows = 0;
        for row in &ROWS {
            let name = row.variable.name;
            match row.slot {
                Slot::Vehicle(i) => {
                    assert_eq!(PARAMETERS[i].name, name);
                    assert_eq!(start(row), preset[i], "{name}");
                    vehicle_rows += 1;
                }
                Slot::InitialState(i) => {
                    let output = ROWS.iter().find(|r| r.slot == Slot::State(i)).unwrap();
                    assert_eq!(start(row), start(output), "{name}");
                }
                Slot::Step => assert_eq!(
                    start(row),
                    Plant::INFO.default_experiment.unwrap().step_size
                ),
                Slot::Input(_) | Slot::PropellerSpeed => assert_eq!(start(row), 0.0, "{name}"),
                Slot::Actuator(i) => {
                    assert_eq!(ACTUATOR_PARAMETERS[i].name, name);
                    assert_eq!(
                        start(row),
                        ActuatorParams::default().to_array()[i],
                        "{name}"
                    );
                }
                Slot::PropellerModel => {
                    assert_eq!(plant.get_integer(row.variable.value_reference), Ok(0));
                    continue;
                }
                Slot::ActuatorState(_) | Slot::DeliveredThrust => {
                    assert_eq!(start(row), 0.0, "{name}")
                }
                Slot::CurrentSchedule => {
                    assert_eq!(plant.get_string(row.variable.value_reference).unwrap(), "");
                    assert_eq!(start(row), 0.0);
                    continue;
                }
                Slot::State(_) | Slot::Derivative(_) => {}
            }
            if !matches!(row.slot, Slot::Derivative(_)) {
                assert_eq!(plant.get_real(row.variable.value_reference), Ok(start(row)));
            }
        }
        assert_eq!(vehicle_rows, N_PARAMETERS);
    }

    /// Each settable row reaches its own slot: setting one changes that variable and no other.
    #[test]
    fn every_row_sets_and_gets_its_own_value() {
        let settable: Vec<_> = ROWS
            .iter()
            .filter(|r| {
                !matches!(
                    r.slot,
                    Slot::State(_)
                        | Slot::Derivative(_)
                        | Slot::PropellerModel
                        | Slot::ActuatorState(_)
                        | Slot::DeliveredThrust
                        | Slot::CurrentSchedule
                )
            })
            .map(|r| (r.variable.value_reference, r.variable.name))
            .collect();
        fmi_glue::testing::assert_each_real_sets_only_itself(&settable, |_: &Plant, _, _| {});
    }

    fn initialised(x: State, u: [f64; 3]) -> Plant {
        let mut p = Plant::new();
        p.exit_initialization(&Logger::silent()).unwrap();
        p.inputs[..3].copy_from_slice(&u);
        p.set_continuous_states(&x).unwrap();
        p
    }

    #[test]
    fn jacobian_matches_central_differences_and_adjoint_is_its_transpose() {
        let x = [
            3.0, -2.0, 12.0, 0.1, -0.15, 0.7, 1.4, 0.12, -0.08, 0.05, -0.04, 0.09,
        ];
        let u = [4.2, 0.05, -0.07];
        let mut p = initialised(x, u);
        let unknowns: Vec<u32> = (0..12).map(|i| vr::DERIVATIVES + i).collect();
        let knowns: Vec<u32> = (0..12).map(|i| vr::OUTPUTS + i).chain(1..=3).collect();
        let jac = p.jacobian(&unknowns, &knowns).unwrap();
        for j in 0..15 {
            let h = 1e-6;
            let eval = |s: f64| {
                let (mut xx, mut uu) = (x, u);
                if j < 12 {
                    xx[j] += s * h;
                } else {
                    uu[j - 12] += s * h;
                }
                let mut q = initialised(xx, uu);
                let mut d = [0.0; 12];
                q.derivatives(&mut d).unwrap();
                d
            };
            let (a, b) = (eval(1.0), eval(-1.0));
            for i in 0..12 {
                let fd = (a[i] - b[i]) / (2.0 * h);
                let e = (jac[i * 15 + j] - fd).abs() / fd.abs().max(1.0);
                assert!(
                    e < 1e-6,
                    "d der{i} / d known{j}: {} vs {fd}",
                    jac[i * 15 + j]
                );
            }
        }
        let w: Vec<f64> = (0..12).map(|i| i as f64 - 5.5).collect();
        let mut adj = vec![0.0; 15];
        p.adjoint_derivative(&unknowns, &knowns, &w, &mut adj)
            .unwrap();
        for j in 0..15 {
            let t: f64 = (0..12).map(|i| jac[i * 15 + j] * w[i]).sum();
            assert!((adj[j] - t).abs() <= 1e-9 * t.abs().max(1.0), "adjoint {j}");
        }
        // The directional derivative (one forward sweep) against the same matrix.
        let v: Vec<f64> = (0..15).map(|j| 0.3 * j as f64 - 2.0).collect();
        let mut jv = vec![0.0; 12];
        p.directional_derivative(&unknowns, &knowns, &v, &mut jv)
            .unwrap();
        for i in 0..12 {
            let t: f64 = (0..15).map(|j| jac[i * 15 + j] * v[j]).sum();
            assert!((jv[i] - t).abs() <= 1e-9 * t.abs().max(1.0), "J v [{i}]");
        }
        // Outputs (= states) as unknowns, repeated knowns: the identity rows, seeds summed.
        let mut out = vec![0.0; 2];
        p.directional_derivative(
            &[vr::OUTPUTS + 4, vr::DERIVATIVES + 6],
            &[vr::OUTPUTS + 4, vr::OUTPUTS + 4],
            &[1.0, 0.5],
            &mut out,
        )
        .unwrap();
        assert_eq!(out[0], 1.5);
        let d = jac[6 * 15 + 4];
        assert!(
            d.abs() > 1e-3 && (out[1] - 1.5 * d).abs() <= 1e-9 * d.abs(),
            "{out:?}"
        );
        let mut adj2 = vec![0.0; 2];
        p.adjoint_derivative(
            &[vr::OUTPUTS + 4, vr::DERIVATIVES + 6],
            &[vr::OUTPUTS + 4, 1],
            &[2.0, 1.0],
            &mut adj2,
        )
        .unwrap();
        assert!(
            (adj2[0] - (2.0 + d)).abs() <= 1e-9 * d.abs().max(1.0),
            "{adj2:?}"
        );
        let t = jac[6 * 15 + 12];
        assert!(
            t.abs() > 1e-6 && (adj2[1] - t).abs() <= 1e-9 * t.abs(),
            "{adj2:?}"
        );
        // Wrt the current: refused with a reason.
        let e = p.jacobian(&unknowns, &[4]).unwrap_err();
        assert!(e.contains("current"), "{e}");
    }

    #[test]
    fn pitch_singularity_is_an_error_not_nan() {
        let mut x = [0.0; 12];
        x[4] = std::f64::consts::FRAC_PI_2;
        let mut p = initialised([0.0; 12], [0.0; 3]);
        p.set_continuous_states(&x).unwrap();
        let mut d = [0.0; 12];
        match p.derivatives(&mut d) {
            Err(ModelError::Error(m)) => assert!(m.contains("singularity"), "{m}"),
            other => panic!("{other:?}"),
        }
        assert!(p.set_continuous_states(&[f64::NAN; 12]).is_err());
    }

    fn stepped(p: &mut Plant, steps: usize, h: f64) {
        for k in 0..steps {
            let outcome = p.do_step(k as f64 * h, h, &Logger::silent()).unwrap();
            assert!(matches!(outcome, StepOutcome::Complete));
        }
    }

    fn set(p: &mut Plant, name: &str, v: f64) {
        let r = ROWS.iter().find(|r| r.variable.name == name).unwrap();
        p.set_real(r.variable.value_reference, v).unwrap();
    }

    fn get(p: &Plant, name: &str) -> f64 {
        let r = ROWS.iter().find(|r| r.variable.name == name).unwrap();
        p.get_real(r.variable.value_reference).unwrap()
    }

    /// With the default actuator options the unit steps as the vehicle's own integration.
    #[test]
    fn default_actuators_step_as_the_vehicle_bit_for_bit() {
        let x = [
            0.0, 0.0, 5.0, 0.0, 0.02, 0.3, 1.2, 0.0, 0.01, 0.0, 0.0, 0.01,
        ];
        let u = [4.0, 0.1, -0.05];
        let mut p = initialised(x, u);
        stepped(&mut p, 7, 0.1);
        let vehicle = Vehicle::remus100();
        let mut expect = x;
        for _ in 0..7 {
            expect = vehicle
                .integrate(&expect, &u, &[0.0; 3], 0.1, 0.02)
                .unwrap();
        }
        assert_eq!(p.state.map(f64::to_bits), expect.map(f64::to_bits));
        assert_eq!(get(&p, "stern_plane_delivered"), 0.1);
    }

    /// A fin lag in the unit: the delivered fin follows `δ_c (1 − e^{−t/T})`, the FMU state
    /// carries the actuator states (a restored copy continues bit for bit), and the derivative
    /// products and Model Exchange are refused with the option named.
    #[test]
    fn actuator_options_in_the_unit() {
        let mut p = Plant::new();
        set(&mut p, "fin_time_constant", 0.1);
        match p.check_model_exchange() {
            Err(ModelError::Error(m)) => {
                assert!(
                    m.contains("Model Exchange") && m.contains("fin_time_constant"),
                    "{m}"
                )
            }
            other => panic!("{other:?}"),
        }
        p.exit_initialization(&Logger::silent()).unwrap();
        p.inputs[..3].copy_from_slice(&[5.0, 0.2, 0.0]);
        stepped(&mut p, 5, 0.02);
        let expect = 0.2 * (1.0 - (-1.0f64).exp());
        assert!((get(&p, "stern_plane_delivered") - expect).abs() < 1e-12);
        let copy = Plant::deserialize_state(&p.serialize_state().unwrap()).unwrap();
        assert_eq!(copy.actuator_state, p.actuator_state);
        let (mut a, mut b) = (p.clone(), copy);
        stepped(&mut a, 3, 0.02);
        stepped(&mut b, 3, 0.02);
        assert_eq!(a.state.map(f64::to_bits), b.state.map(f64::to_bits));
        assert_eq!(a.actuator_state, b.actuator_state);
        let e = a
            .jacobian_times(&[vr::DERIVATIVES], &[vr::OUTPUTS], &[1.0])
            .unwrap_err();
        assert!(e.contains("actuator options"), "{e}");
        // The defaults are accepted by Model Exchange.
        assert!(Plant::new().check_model_exchange().is_ok());
        // Bad option values are refused at the set.
        assert!(Plant::new().set_real(vr::ACTUATORS, -1.0).is_err());
        assert!(Plant::new().set_real(vr::ACTUATORS + 4, 0.0).is_err());
        assert!(Plant::new().set_real(vr::ACTUATORS + 1, f64::NAN).is_err());
        assert!(Plant::new().set_integer(vr::PROPELLER_MODEL, 3).is_err());
    }

    /// The propeller map driven by `propeller_speed`: the delivered thrust is the map's at the
    /// vehicle's surge speed, and `thrust` is ignored.
    #[test]
    fn shaft_speed_command_drives_the_map() {
        let mut p = Plant::new();
        p.set_integer(vr::PROPELLER_MODEL, 2).unwrap();
        let mut x = [0.0; 12];
        x[2] = 5.0;
        x[6] = 1.2;
        p.initial = x;
        p.exit_initialization(&Logger::silent()).unwrap();
        p.inputs[0] = 99.0;
        set(&mut p, "propeller_speed", 20.0);
        stepped(&mut p, 1, 0.02);
        let a = ActuatorParams::default();
        let expect = a.propeller_thrust(20.0, p.state[6]);
        assert!((get(&p, "delivered_thrust") - expect).abs() < 1e-12 * expect.abs());
        assert_eq!(get(&p, "thruster_state"), 20.0);
    }

    /// `current_schedule`: a plant reading the table flies, step for step and bit for bit, as
    /// one whose current inputs a master sets to the table's values at every communication
    /// point; the inputs add to it; the FMU state carries it and the time; a bad table is
    /// refused where it is set and an empty one removes it.
    #[test]
    fn a_current_schedule_flies_as_inputs_set_at_every_point() {
        let profile = CurrentProfile::new(vec![
            (0.2, [0.1, -0.3, 0.05]),
            (0.5, [-0.4, 0.2, 0.0]),
            (0.9, [0.3, 0.3, -0.1]),
        ])
        .unwrap();
        let text = profile.to_text();
        let r = vr::CURRENT_SCHEDULE;
        let x = [0.0, 0.0, 5.0, 0.0, 0.02, 0.3, 1.2, 0.0, 0.0, 0.0, 0.0, 0.0];
        let u = [10.0, 0.05, -0.1];
        let (h, steps) = (0.02, 60);
        let start = |schedule: &str| {
            let mut p = Plant::new();
            p.set_string(r, schedule).unwrap();
            for (i, v) in x.iter().enumerate() {
                p.set_real(vr::INITIAL_STATE + i as u32, *v).unwrap();
            }
            p.enter_initialization(
                &fmi_glue::Experiment {
                    start_time: 0.0,
                    stop_time: None,
                    tolerance: None,
                },
                &Logger::silent(),
            )
            .unwrap();
            p.exit_initialization(&Logger::silent()).unwrap();
            p.inputs[..3].copy_from_slice(&u);
            p
        };
        let mut scheduled = start(&text);
        assert_eq!(scheduled.get_string(r).unwrap(), text);
        let mut driven = start("");
        let mut still = start("");
        let mut restored = None;
        for k in 0..steps {
            let t = k as f64 * h;
            driven.inputs[N_CONTROLS..].copy_from_slice(&profile.at(t));
            still.inputs[N_CONTROLS..].copy_from_slice(&profile.at(0.0));
            for p in [&mut scheduled, &mut driven, &mut still] {
                assert!(matches!(
                    p.do_step(t, h, &Logger::silent()).unwrap(),
                    StepOutcome::Complete
                ));
            }
            if k == steps / 2 {
                restored =
                    Some(Plant::deserialize_state(&scheduled.serialize_state().unwrap()).unwrap());
            }
        }
        let bits = |p: &Plant| p.state.map(f64::to_bits);
        assert_eq!(bits(&scheduled), bits(&driven));
        assert_ne!(
            bits(&scheduled),
            bits(&still),
            "the schedule's changes reached the vehicle"
        );
        // The derivatives are at the unit's time: the end of the last step.
        driven.inputs[N_CONTROLS..].copy_from_slice(&profile.at(steps as f64 * h));
        assert_eq!(scheduled.rhs().unwrap(), driven.rhs().unwrap());
        // A restored state goes on as the original did.
        let mut q = restored.unwrap();
        assert_eq!(q.get_string(r).unwrap(), text);
        for k in steps / 2 + 1..steps {
            q.do_step(k as f64 * h, h, &Logger::silent()).unwrap();
        }
        assert_eq!(bits(&q), bits(&scheduled));
        // The inputs add to the schedule.
        let mut p = start(&text);
        p.set_real(vr::INPUTS + 4, 0.25).unwrap();
        let mut expected = profile.at(0.6);
        expected[1] += 0.25;
        assert_eq!(p.current_at(0.6), expected);
        p.set_time(0.6);
        assert_eq!(p.input().1, expected);
        // Refused where set (the old table stays), removed by an empty string.
        for bad in ["0,1,2", "1,0,0,0;0,0,0,0", "0,inf,0,0"] {
            let e = p.set_string(r, bad).unwrap_err();
            assert!(e.contains("current_schedule"), "{e}");
            assert_eq!(p.get_string(r).unwrap(), text);
        }
        p.set_string(r, " ").unwrap();
        assert_eq!(p.get_string(r).unwrap(), "");
        assert_eq!(p.current_at(0.6), [0.0, 0.25, 0.0]);
    }
}
