//! Actuator dynamics between a command and the vehicle: fin servos, the thruster and an optional
//! propeller map. With the defaults ([`ActuatorParams::default`], every option off) the vehicle
//! receives the command as it is, and [`Actuators::integrate`] is [`Vehicle::integrate`] bit for
//! bit; the options make a plant the controller was not derived from.
//!
//! # Model
//! - **Fin servos** (stern plane and rudder, each): a first-order lag of time constant
//!   `T_f` (`fin_time_constant`, s) with a rate limit `R` (`fin_rate_limit`, rad/s):
//!   `δ' = sat_R((δ_c − δ) / T_f)`. `T_f = 0` is no lag (with a rate limit: a pure rate
//!   limiter), `R = 0` is no rate limit.
//! - **Thruster**: a first-order lag of time constant `T_t` (`thruster_time_constant`, s) on the
//!   thrust (no propeller map) or on the shaft speed (with one).
//! - **Propeller map** (`propeller_model` ≥ 1): thrust from the shaft speed `n` (rev/s) and the
//!   advance speed `u_a` (m/s, the surge speed relative to the water):
//!   `T = ρ D⁴ (K_T0 n|n| + k_J (u_a / D) |n|)` — the open-water curve
//!   `K_T(J) = K_T0 + k_J J`, `J = u_a / (n D)`, times `ρ n² D⁴`, written so that it is
//!   continuous through `n = 0`. With `k_J < 0` the thrust falls as the vehicle goes faster.
//!   The command is either a **thrust** (`propeller_model` = 1, what a controller outputs):
//!   it is converted to the shaft speed that gives that thrust at zero advance,
//!   `n_c = sign(T_c) √(|T_c| / (ρ D⁴ K_T0))`, and the map is then evaluated at the actual
//!   advance speed; or a **shaft speed** (`propeller_model` = 2) in rev/s.
//!
//! # Integration
//! The command is held over a communication step (zero-order hold), so each actuator's state is
//! known in closed form over the step: the lag is `δ_c + (δ₀ − δ_c) e^{−t/T}`, and with a rate
//! limit a ramp at the limit until `|δ_c − δ| = R T_f`, then that exponential. The vehicle's RK4
//! stages take the actuators at the stage times (`t`, `t + h/2`, `t + h`) and, with a propeller
//! map, the thrust at the stage's own surge speed; after each RK4 step the actuator states move
//! to its end. So the actuator states are exact, the rate limit holds for any command, and the
//! vehicle's 12 states are integrated as before.
//!
//! The actuator states start at rest (fins at 0, no thrust, shaft stopped): [`ActuatorState`].

use std::fmt;

use crate::physics::{index, Current, Input, PhysicsError, State, Vehicle};

/// What drives the propeller, and whether thrust depends on the advance speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PropellerModel {
    /// No map: the thrust is the (lagged) commanded thrust (the default, Prestero's plant).
    #[default]
    Ideal,
    /// The map, driven by a thrust command converted to the shaft speed that gives it at zero
    /// advance.
    ThrustCommand,
    /// The map, driven by a shaft-speed command (rev/s).
    ShaftSpeedCommand,
}

impl PropellerModel {
    /// The plant unit's `propeller_model` value: 0, 1, 2.
    pub const fn to_integer(self) -> i32 {
        match self {
            PropellerModel::Ideal => 0,
            PropellerModel::ThrustCommand => 1,
            PropellerModel::ShaftSpeedCommand => 2,
        }
    }

    /// The inverse of [`PropellerModel::to_integer`].
    pub const fn from_integer(value: i32) -> Option<Self> {
        match value {
            0 => Some(PropellerModel::Ideal),
            1 => Some(PropellerModel::ThrustCommand),
            2 => Some(PropellerModel::ShaftSpeedCommand),
            _ => None,
        }
    }
}

/// Name, SI unit, description and default of a Real actuator parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorParameterInfo {
    pub name: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
    pub default: f64,
}

/// The Real actuator parameters, in [`ActuatorParams::to_array`] order (the plant unit's rows
/// and `docs/VARIABLES.md` derive from this table).
pub const ACTUATOR_PARAMETERS: [ActuatorParameterInfo; N_ACTUATOR_PARAMETERS] = [
    ActuatorParameterInfo {
        name: "fin_time_constant",
        unit: "s",
        description: "fin servo first-order lag time constant (stern plane and rudder); 0: no lag",
        default: 0.0,
    },
    ActuatorParameterInfo {
        name: "fin_rate_limit",
        unit: "rad/s",
        description: "fin servo rate limit; 0: no limit",
        default: 0.0,
    },
    ActuatorParameterInfo {
        name: "thruster_time_constant",
        unit: "s",
        description: "thruster first-order lag time constant (on the thrust, or on the shaft speed with a propeller map); 0: no lag",
        default: 0.0,
    },
    ActuatorParameterInfo {
        name: "water_density",
        unit: "kg/m3",
        description: "water density rho of the propeller map",
        default: 1025.0,
    },
    ActuatorParameterInfo {
        name: "propeller_diameter",
        unit: "m",
        description: "propeller diameter D of the propeller map",
        default: 0.14,
    },
    ActuatorParameterInfo {
        name: "propeller_kt0",
        unit: "1",
        description: "thrust coefficient at zero advance K_T0 of the propeller map (K_T = K_T0 + k_J J)",
        default: 0.4,
    },
    ActuatorParameterInfo {
        name: "propeller_kj",
        unit: "1",
        description: "slope k_J of the thrust coefficient over the advance ratio J = u_a/(n D) (negative: thrust falls with advance speed)",
        default: -0.05,
    },
];

/// Number of Real actuator parameters.
pub const N_ACTUATOR_PARAMETERS: usize = 7;

/// The actuator options of a plant (see the module docs). `Default`: every option off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorParams {
    /// Fin servo lag time constant `T_f` (s); 0: none.
    pub fin_time_constant: f64,
    /// Fin rate limit `R` (rad/s); 0: none.
    pub fin_rate_limit: f64,
    /// Thruster lag time constant `T_t` (s); 0: none.
    pub thruster_time_constant: f64,
    /// Water density `ρ` (kg/m³) of the map.
    pub water_density: f64,
    /// Propeller diameter `D` (m).
    pub propeller_diameter: f64,
    /// `K_T0` (dimensionless).
    pub propeller_kt0: f64,
    /// `k_J` (dimensionless).
    pub propeller_kj: f64,
    pub propeller_model: PropellerModel,
}

impl Default for ActuatorParams {
    fn default() -> Self {
        let mut values = [0.0; N_ACTUATOR_PARAMETERS];
        for (v, info) in values.iter_mut().zip(&ACTUATOR_PARAMETERS) {
            *v = info.default;
        }
        Self::from_array(&values, PropellerModel::Ideal)
    }
}

/// Why actuator options were refused (the message names the parameter).
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatorParamError {
    pub field: &'static str,
    pub value: f64,
    pub requirement: &'static str,
}

impl fmt::Display for ActuatorParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "actuator parameter `{}` {}, got {}",
            self.field, self.requirement, self.value
        )
    }
}

impl std::error::Error for ActuatorParamError {}

impl ActuatorParams {
    /// The Real parameters in [`ACTUATOR_PARAMETERS`] order.
    pub fn to_array(&self) -> [f64; N_ACTUATOR_PARAMETERS] {
        [
            self.fin_time_constant,
            self.fin_rate_limit,
            self.thruster_time_constant,
            self.water_density,
            self.propeller_diameter,
            self.propeller_kt0,
            self.propeller_kj,
        ]
    }

    /// The inverse of [`ActuatorParams::to_array`]. Does not validate.
    pub fn from_array(values: &[f64; N_ACTUATOR_PARAMETERS], model: PropellerModel) -> Self {
        Self {
            fin_time_constant: values[0],
            fin_rate_limit: values[1],
            thruster_time_constant: values[2],
            water_density: values[3],
            propeller_diameter: values[4],
            propeller_kt0: values[5],
            propeller_kj: values[6],
            propeller_model: model,
        }
    }

    /// Whether every option is off: the command reaches the vehicle as it is.
    pub fn is_ideal(&self) -> bool {
        self.fin_time_constant == 0.0
            && self.fin_rate_limit == 0.0
            && self.thruster_time_constant == 0.0
            && self.propeller_model == PropellerModel::Ideal
    }

    /// Finite values; time constants and the rate limit not negative; the map's `ρ`, `D` and
    /// `K_T0` positive (checked whatever the model, so a parameter set is valid or not by
    /// itself).
    pub fn validate(&self) -> Result<(), ActuatorParamError> {
        for (info, &value) in ACTUATOR_PARAMETERS.iter().zip(&self.to_array()) {
            if !value.is_finite() {
                return Err(ActuatorParamError {
                    field: info.name,
                    value,
                    requirement: "must be finite",
                });
            }
        }
        for (field, value) in [
            ("fin_time_constant", self.fin_time_constant),
            ("fin_rate_limit", self.fin_rate_limit),
            ("thruster_time_constant", self.thruster_time_constant),
        ] {
            if value < 0.0 {
                return Err(ActuatorParamError {
                    field,
                    value,
                    requirement: "must not be negative (0: off)",
                });
            }
        }
        for (field, value) in [
            ("water_density", self.water_density),
            ("propeller_diameter", self.propeller_diameter),
            ("propeller_kt0", self.propeller_kt0),
        ] {
            if value <= 0.0 {
                return Err(ActuatorParamError {
                    field,
                    value,
                    requirement: "must be positive",
                });
            }
        }
        Ok(())
    }

    /// `ρ D⁴` (kg·m).
    fn rho_d4(&self) -> f64 {
        let d2 = self.propeller_diameter * self.propeller_diameter;
        self.water_density * d2 * d2
    }

    /// The map's thrust (N) at shaft speed `n` (rev/s) and advance speed `u_a` (m/s).
    pub fn propeller_thrust(&self, n: f64, advance_speed: f64) -> f64 {
        self.rho_d4()
            * (self.propeller_kt0 * n * n.abs()
                + self.propeller_kj * (advance_speed / self.propeller_diameter) * n.abs())
    }

    /// The shaft speed (rev/s) that gives `thrust` (N) at zero advance.
    fn shaft_speed_for_thrust(&self, thrust: f64) -> f64 {
        (thrust.abs() / (self.rho_d4() * self.propeller_kt0))
            .sqrt()
            .copysign(thrust)
    }

    /// The thruster state's target for a command's first entry: the thrust itself without a
    /// map, the shaft speed with one.
    fn thruster_target(&self, propulsion_command: f64) -> f64 {
        match self.propeller_model {
            PropellerModel::Ideal | PropellerModel::ShaftSpeedCommand => propulsion_command,
            PropellerModel::ThrustCommand => self.shaft_speed_for_thrust(propulsion_command),
        }
    }
}

/// Where a lag with rate limit is `elapsed` seconds after `start`, the target held: the closed
/// form of `y' = sat_R((target − y) / T)` (`T = 0`: no lag; `R = 0`: no limit).
pub fn lag_response(
    start: f64,
    target: f64,
    time_constant: f64,
    rate_limit: f64,
    elapsed: f64,
) -> f64 {
    let error = target - start;
    if error == 0.0 {
        return target;
    }
    let limited = rate_limit > 0.0;
    if time_constant == 0.0 {
        if !limited {
            return target;
        }
        // A pure rate limiter: a ramp that stops at the target.
        let ramp = rate_limit * elapsed;
        return if ramp >= error.abs() {
            target
        } else {
            start + ramp.copysign(error)
        };
    }
    // While |error| > R T the rate is at the limit; below it the plain exponential.
    let (mut e, mut t) = (error.abs(), elapsed);
    if limited && e > rate_limit * time_constant {
        let ramp_time = (e - rate_limit * time_constant) / rate_limit;
        if t <= ramp_time {
            // From the start, so that the step is the limit's to the rounding of one sum.
            return start + (rate_limit * t).copysign(error);
        }
        e = rate_limit * time_constant;
        t -= ramp_time;
    }
    target - (e * libm::exp(-t / time_constant)).copysign(error)
}

/// The actuators' states: what the servos and the thruster deliver now.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ActuatorState {
    /// The thrust (N) without a propeller map, the shaft speed (rev/s) with one.
    pub thruster: f64,
    /// Stern-plane deflection (rad).
    pub stern_plane: f64,
    /// Rudder deflection (rad).
    pub rudder: f64,
}

impl ActuatorState {
    pub fn to_array(&self) -> [f64; 3] {
        [self.thruster, self.stern_plane, self.rudder]
    }

    pub fn from_array(values: &[f64; 3]) -> Self {
        Self {
            thruster: values[0],
            stern_plane: values[1],
            rudder: values[2],
        }
    }
}

/// A vehicle's actuators: validated [`ActuatorParams`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Actuators {
    params: ActuatorParams,
}

/// The surge speed relative to the water (m/s): `u − (Rᵀ v_c)_x`.
fn relative_surge(x: &State, current: &Current) -> f64 {
    let r = crate::physics::rotation(x[index::PHI], x[index::THETA], x[index::PSI]);
    let body_current_x: f64 = (0..3).map(|k| r[k][0] * current[k]).sum();
    x[index::U] - body_current_x
}

impl Actuators {
    pub fn new(params: ActuatorParams) -> Result<Self, ActuatorParamError> {
        params.validate()?;
        Ok(Self { params })
    }

    pub fn params(&self) -> &ActuatorParams {
        &self.params
    }

    /// The actuator states after `elapsed` seconds with `command` held.
    pub fn advance(&self, state: &ActuatorState, command: &Input, elapsed: f64) -> ActuatorState {
        let p = &self.params;
        let fin = |start, target| {
            lag_response(
                start,
                target,
                p.fin_time_constant,
                p.fin_rate_limit,
                elapsed,
            )
        };
        ActuatorState {
            thruster: lag_response(
                state.thruster,
                p.thruster_target(command[0]),
                p.thruster_time_constant,
                0.0,
                elapsed,
            ),
            stern_plane: fin(state.stern_plane, command[1]),
            rudder: fin(state.rudder, command[2]),
        }
    }

    /// What the vehicle receives from actuators in `state` at the vehicle state `x`:
    /// `[thrust (N), stern plane, rudder (rad)]` (with a map, the thrust at `x`'s advance speed).
    pub fn delivered(&self, state: &ActuatorState, x: &State, current: &Current) -> Input {
        let thrust = match self.params.propeller_model {
            PropellerModel::Ideal => state.thruster,
            _ => self
                .params
                .propeller_thrust(state.thruster, relative_surge(x, current)),
        };
        [thrust, state.stern_plane, state.rudder]
    }

    /// Integrates vehicle and actuators over `duration` (s) with `command` held, in the fewest
    /// equal RK4 steps no longer than `max_step` (as [`Vehicle::integrate`], which this is when
    /// every option is off). `command[0]` is a thrust (N), or with `propeller_model` 2 a shaft
    /// speed (rev/s). Returns the new vehicle state and moves `actuators` to the step's end.
    #[allow(clippy::too_many_arguments)]
    pub fn integrate(
        &self,
        vehicle: &Vehicle,
        x: &State,
        actuators: &mut ActuatorState,
        command: &Input,
        current: &Current,
        duration: f64,
        max_step: f64,
    ) -> Result<State, PhysicsError> {
        if self.params.is_ideal() {
            *actuators = ActuatorState {
                thruster: command[0],
                stern_plane: command[1],
                rudder: command[2],
            };
            return vehicle.integrate(x, command, current, duration, max_step);
        }
        if !(max_step.is_finite() && max_step > 0.0) {
            return Err(PhysicsError::BadStep { step: max_step });
        }
        if !(duration.is_finite() && duration > 0.0) {
            return Err(PhysicsError::BadStep { step: duration });
        }
        crate::physics::check_input(command)?;
        let n = (duration / max_step - 1e-9).ceil().max(1.0) as u64;
        let h = duration / n as f64;
        let mut state = *x;
        for _ in 0..n {
            let start = *actuators;
            let middle = self.advance(&start, command, 0.5 * h);
            let end = self.advance(&start, command, h);
            state = vehicle.rk4_step_with(&state, current, h, |stage, s| {
                let a = match stage {
                    0 => &start,
                    3 => &end,
                    _ => &middle,
                };
                self.delivered(a, s, current)
            })?;
            *actuators = end;
        }
        Ok(state)
    }
}
