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
//! **Directional derivatives** (both versions, both interfaces) from the symbolic Jacobian
//! ([`model::Vehicle::linearize`]): unknowns are the derivatives `der(·)` and the outputs (=
//! states); knowns are the states and the inputs `thrust`, `stern_plane`, `rudder`. The current
//! inputs are refused as knowns (the Jacobian with respect to the current is not generated).
//! `fmi3GetAdjointDerivative` is the transpose of the same matrix.

use std::borrow::Cow;
use std::cell::Cell;

use fmi_glue::state_bytes::{StateReader, StateWriter};
use fmi_glue::{
    no_such_variable, Capabilities, CoSimModel, DefaultExperiment, Logger, ModelError,
    ModelExchange, ModelInfo, StepOutcome, Variable,
};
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
}

const N_INPUTS: usize = 6;
/// The smallest internal RK4 step (the `min` of `step`).
const MIN_STEP: f64 = 1e-6;
/// The most RK4 steps one `fmi2DoStep` may take (about a second of work): a huge communication
/// step is discarded instead of keeping the call busy for hours.
const MAX_SUBSTEPS: f64 = 1e6;
const N_VARIABLES: usize = N_INPUTS + 12 + 12 + 12 + 1 + N_PARAMETERS;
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
    "ocean current, north component (constant in NED)",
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

const fn table() -> [Variable; N_VARIABLES] {
    let mut t = [Variable::real_input("", 0, 0.0); N_VARIABLES];
    let mut k = 0;
    let mut i = 0;
    while i < N_INPUTS {
        t[k] = Variable::real_input(INPUT_NAMES[i], vr::INPUTS + i as u32, 0.0)
            .unit(INPUT_UNITS[i])
            .description(INPUT_DOCS[i]);
        k += 1;
        i += 1;
    }
    i = 0;
    while i < 12 {
        t[k] = Variable::real_output(STATE_NAMES[i], vr::OUTPUTS + i as u32, INITIAL_START[i])
            .unit(STATE_UNITS[i])
            .nominal(1.0)
            .depends_on(&[])
            .initial_depends_on(std::slice::from_ref(&INITIAL_VRS[i]))
            .description(STATE_DOCS[i]);
        k += 1;
        i += 1;
    }
    i = 0;
    while i < 12 {
        t[k] = Variable::real_state_derivative(
            DERIVATIVE_NAMES[i],
            vr::DERIVATIVES + i as u32,
            vr::OUTPUTS + i as u32,
        )
        .unit(DERIVATIVE_UNITS[i])
        .description("time derivative of the state (Model Exchange)");
        k += 1;
        i += 1;
    }
    i = 0;
    while i < 12 {
        t[k] = Variable::real_parameter(
            INITIAL_NAMES[i],
            vr::INITIAL_STATE + i as u32,
            INITIAL_START[i],
        )
        .unit(STATE_UNITS[i])
        .description("initial value of the state of the same name without the 0");
        k += 1;
        i += 1;
    }
    t[k] = Variable::real_parameter("step", vr::STEP, 0.02)
        .unit("s")
        .min(MIN_STEP)
        .description("internal RK4 step: each communication step is split into equal steps no longer than this");
    k += 1;
    i = 0;
    while i < N_PARAMETERS {
        t[k] = Variable::real_parameter(
            PARAMETERS[i].name,
            vr::PARAMETERS + i as u32,
            REMUS100_VALUES[i],
        )
        .unit(PARAMETERS[i].unit)
        .description(PARAMETERS[i].description);
        k += 1;
        i += 1;
    }
    t
}

/// The variable table: the single source of value references, the XML and the docs.
pub static VARIABLES: [Variable; N_VARIABLES] = table();

/// One plant instance.
#[derive(Clone, Debug)]
pub struct Plant {
    params: [f64; N_PARAMETERS],
    initial: State,
    step: f64,
    inputs: [f64; N_INPUTS],
    state: State,
    vehicle: Option<Vehicle>,
    /// The derivatives at the current state and inputs, computed on first read after a change
    /// (cleared by `calculate_values`, which the glue calls after every change).
    derivatives: Cell<Option<State>>,
}

impl Plant {
    fn input(&self) -> ([f64; 3], [f64; 3]) {
        let i = &self.inputs;
        ([i[0], i[1], i[2]], [i[3], i[4], i[5]])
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

    /// `x' = f(x, u, v_c)` at the current point (cached until the next change).
    fn rhs(&self) -> Result<State, String> {
        if let Some(d) = self.derivatives.get() {
            return Ok(d);
        }
        let (u, c) = self.input();
        let d = self
            .vehicle()?
            .rhs(self.current_state(), &u, &c)
            .map_err(|e| e.to_string())?;
        self.derivatives.set(Some(d));
        Ok(d)
    }

    /// The Jacobian rows of the unknowns with respect to the knowns, row-major
    /// `unknowns.len() × knowns.len()`.
    fn jacobian(&self, unknowns: &[u32], knowns: &[u32]) -> Result<Vec<f64>, String> {
        enum Known {
            State(usize),
            Input(usize),
        }
        let known: Vec<Known> = knowns
            .iter()
            .map(|&r| {
                if let Some(j) = index(r, vr::OUTPUTS, 12) {
                    Ok(Known::State(j))
                } else if let Some(j) = index(r, vr::INPUTS, 3) {
                    Ok(Known::Input(j))
                } else if index(r, vr::INPUTS + 3, 3).is_some() {
                    Err(format!(
                        "known {r} is an ocean-current input: derivatives with respect to the \
                         current are not generated (use thrust, stern_plane, rudder or the states)"
                    ))
                } else {
                    Err(format!(
                        "known {r} is neither a state (11-22) nor a control input (1-3)"
                    ))
                }
            })
            .collect::<Result<_, _>>()?;
        let needs_lin = unknowns
            .iter()
            .any(|&r| index(r, vr::DERIVATIVES, 12).is_some());
        let lin = if needs_lin {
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
        for &r in unknowns {
            if let Some(i) = index(r, vr::DERIVATIVES, 12) {
                let lin = lin.as_ref().ok_or("internal: no linearization")?;
                for k in &known {
                    jac.push(match *k {
                        Known::State(j) => lin.dfdx[12 * i + j],
                        Known::Input(j) => lin.dfdu[3 * i + j],
                    });
                }
            } else if let Some(i) = index(r, vr::OUTPUTS, 12) {
                for k in &known {
                    jac.push(match *k {
                        Known::State(j) if j == i => 1.0,
                        _ => 0.0,
                    });
                }
            } else {
                return Err(format!(
                    "unknown {r} is neither a state derivative (61-72) nor an output (11-22)"
                ));
            }
        }
        Ok(jac)
    }
}

fn index(vr: u32, base: u32, len: usize) -> Option<usize> {
    vr.checked_sub(base)
        .map(|i| i as usize)
        .filter(|&i| i < len)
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

    fn new() -> Self {
        let mut initial = [0.0; 12];
        initial.copy_from_slice(&INITIAL_START);
        Plant {
            params: REMUS100_VALUES,
            initial,
            step: 0.02,
            inputs: [0.0; N_INPUTS],
            state: initial,
            vehicle: None,
            derivatives: Cell::new(None),
        }
    }

    fn get_real(&self, r: u32) -> Result<f64, String> {
        if let Some(i) = index(r, vr::INPUTS, N_INPUTS) {
            return Ok(self.inputs[i]);
        }
        if let Some(i) = index(r, vr::OUTPUTS, 12) {
            return Ok(self.current_state()[i]);
        }
        if let Some(i) = index(r, vr::INITIAL_STATE, 12) {
            return Ok(self.initial[i]);
        }
        if r == vr::STEP {
            return Ok(self.step);
        }
        if let Some(i) = index(r, vr::PARAMETERS, N_PARAMETERS) {
            return Ok(self.params[i]);
        }
        if let Some(i) = index(r, vr::DERIVATIVES, 12) {
            return Ok(self.rhs()?[i]);
        }
        Err(no_such_variable(r))
    }

    fn calculate_values(&mut self, _log: &Logger) -> Result<(), ModelError> {
        self.derivatives.set(None);
        Ok(())
    }

    fn set_real(&mut self, r: u32, v: f64) -> Result<(), String> {
        if let Some(i) = index(r, vr::INPUTS, N_INPUTS) {
            if !v.is_finite() {
                return Err(format!(
                    "input `{}` must be finite, got {v}",
                    INPUT_NAMES[i]
                ));
            }
            self.inputs[i] = v;
            return Ok(());
        }
        if !v.is_finite() {
            return Err(format!(
                "value reference {r}: parameters must be finite, got {v}"
            ));
        }
        if let Some(i) = index(r, vr::INITIAL_STATE, 12) {
            self.initial[i] = v;
            return Ok(());
        }
        if r == vr::STEP {
            if v < MIN_STEP {
                return Err(format!("`step` must be at least {MIN_STEP} s, got {v}"));
            }
            self.step = v;
            return Ok(());
        }
        if let Some(i) = index(r, vr::PARAMETERS, N_PARAMETERS) {
            self.params[i] = v;
            return Ok(());
        }
        Err(no_such_variable(r))
    }

    fn exit_initialization(&mut self, log: &Logger) -> Result<(), ModelError> {
        let params = VehicleParams::from_array(&self.params);
        let vehicle = Vehicle::new(params).map_err(|e| ModelError::Error(e.to_string()))?;
        // Reject an initial state the physics cannot start from (NaN, pitch singularity).
        vehicle
            .rhs(&self.initial, &[0.0; 3], &[0.0; 3])
            .map_err(|e| ModelError::Error(format!("initial state: {e}")))?;
        log.event(format_args!(
            "auv_plant initialised (symmetric rhs: {})",
            vehicle.uses_symmetric_rhs()
        ));
        self.state = self.initial;
        self.vehicle = Some(vehicle);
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
        let (u, c) = self.input();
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
        match vehicle.integrate(&self.state, &u, &c, h, self.step) {
            Ok(next) => {
                self.state = next;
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

    fn serialize_state(&self) -> Result<Vec<u8>, String> {
        let mut w = StateWriter::new();
        w.f64_slice(&self.params)
            .f64_slice(&self.initial)
            .f64(self.step)
            .f64_slice(&self.inputs)
            .f64_slice(&self.state)
            .bool(self.vehicle.is_some());
        Ok(w.finish())
    }

    fn deserialize_state(bytes: &[u8]) -> Result<Self, String> {
        let mut r = StateReader::new(bytes);
        let array = |v: Vec<f64>, what: &str| -> Result<Vec<f64>, String> {
            if v.iter().all(|x| x.is_finite()) {
                Ok(v)
            } else {
                Err(format!("serialized {what} is not finite"))
            }
        };
        let params: [f64; N_PARAMETERS] = array(r.f64_vec()?, "parameters")?
            .try_into()
            .map_err(|_| "wrong parameter count in the serialized state".to_string())?;
        let initial: State = array(r.f64_vec()?, "initial state")?
            .try_into()
            .map_err(|_| "wrong initial-state length".to_string())?;
        let step = r.f64()?;
        let inputs: [f64; N_INPUTS] = array(r.f64_vec()?, "inputs")?
            .try_into()
            .map_err(|_| "wrong input count".to_string())?;
        let state: State = array(r.f64_vec()?, "state")?
            .try_into()
            .map_err(|_| "wrong state length".to_string())?;
        let initialised = r.bool()?;
        r.finish()?;
        let vehicle = if initialised {
            Some(Vehicle::new(VehicleParams::from_array(&params)).map_err(|e| e.to_string())?)
        } else {
            None
        };
        Ok(Plant {
            params,
            initial,
            step,
            inputs,
            state,
            vehicle,
            derivatives: Cell::new(None),
        })
    }

    fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), String> {
        let jac = self.jacobian(unknowns, knowns)?;
        let n = knowns.len();
        for (i, out) in dv_unknown.iter_mut().enumerate() {
            *out = (0..n).map(|j| jac[i * n + j] * dv_known[j]).sum();
        }
        Ok(())
    }

    fn adjoint_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_unknown: &[f64],
        dv_known: &mut [f64],
    ) -> Result<(), String> {
        let jac = self.jacobian(unknowns, knowns)?;
        let n = knowns.len();
        for (j, out) in dv_known.iter_mut().enumerate() {
            *out = (0..unknowns.len())
                .map(|i| jac[i * n + j] * dv_unknown[i])
                .sum();
        }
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
}

// One cdylib, both FMI versions: the fmi2* and fmi3* symbol sets do not overlap, and the same
// binary goes into auv_plant.fmu (FMI 2) and auv_plant-fmi3.fmu (FMI 3).
fmi_glue::export_fmi2!(Plant, model_exchange);
fmi_glue::export_fmi3!(Plant, model_exchange);

#[cfg(test)]
mod tests {
    use super::*;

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
            assert!((adj[j] - t).abs() < 1e-12);
        }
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
}
