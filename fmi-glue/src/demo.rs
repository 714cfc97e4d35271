//! A complete, small model to show (and test end to end) how an FMU crate uses the glue: a
//! first-order lag `x' = (u - x) / tau` with a feed-through output `y = k u`.
//!
//! Built as a real cdylib by the `lag_fmu` example (`cargo build --release -p fmi-glue --example
//! lag_fmu --features demo`), which the C-boundary tests (`tests/cabi.rs`, `tests/fmi3_cabi.rs`)
//! load.
//! Behind the `demo` feature so that the FMU binaries do not carry it.

use crate::state_bytes::{StateReader, StateWriter};
use crate::{
    no_such_variable, Capabilities, CoSimModel, DefaultExperiment, Experiment, Logger, ModelError,
    ModelInfo, StepOutcome, Variable,
};

/// Value references.
pub mod vr {
    /// Input.
    pub const U: u32 = 1;
    /// Lag state (output).
    pub const X: u32 = 2;
    /// Feed-through output.
    pub const Y: u32 = 3;
    /// Time constant.
    pub const TAU: u32 = 4;
    /// Initial state.
    pub const X0: u32 = 5;
    /// Gain (tunable).
    pub const K: u32 = 6;
    /// Label.
    pub const LABEL: u32 = 7;
    /// Completed steps.
    pub const STEPS: u32 = 8;
}

/// The variable table.
pub const VARIABLES: &[Variable] = &[
    Variable::real_input("u", vr::U, 1.0)
        .unit("m")
        .description("input signal"),
    Variable::real_output("x", vr::X, 0.0)
        .unit("m")
        .depends_on(&[])
        .initial_depends_on(&[vr::X0])
        .description("lagged signal (no direct feed-through)"),
    Variable::real_output("y", vr::Y, 0.0)
        .unit("m")
        .depends_on(&[vr::U])
        .description("k * u (direct feed-through)"),
    Variable::real_parameter("tau", vr::TAU, 0.5)
        .unit("s")
        .min(1e-9)
        .description("time constant"),
    Variable::real_parameter("x0", vr::X0, 0.0)
        .unit("m")
        .description("initial state"),
    Variable::real_parameter("k", vr::K, 2.0)
        .tunable()
        .description("feed-through gain"),
    Variable::string_parameter("label", vr::LABEL, "demo").description("free text"),
    Variable::integer_output("steps", vr::STEPS, 0)
        .depends_on(&[])
        .description("completed communication steps"),
];

/// The demo model's state.
#[derive(Clone, Debug, PartialEq)]
pub struct Lag {
    u: f64,
    x: f64,
    tau: f64,
    x0: f64,
    k: f64,
    label: String,
    steps: i32,
    initialized: bool,
}

impl CoSimModel for Lag {
    const INFO: ModelInfo = ModelInfo {
        default_experiment: Some(DefaultExperiment {
            start_time: 0.0,
            stop_time: 5.0,
            step_size: 0.01,
            tolerance: None,
        }),
        capabilities: Capabilities::ALL,
        ..ModelInfo::new(
            "lag",
            "First-order lag demo of fmi-glue",
            env!("CARGO_PKG_VERSION"),
        )
    };
    const VARIABLES: &'static [Variable] = VARIABLES;

    fn new() -> Self {
        Lag {
            u: 1.0,
            x: 0.0,
            tau: 0.5,
            x0: 0.0,
            k: 2.0,
            label: "demo".into(),
            steps: 0,
            initialized: false,
        }
    }

    fn get_real(&self, r: u32) -> Result<f64, String> {
        Ok(match r {
            vr::U => self.u,
            vr::X => {
                if self.initialized {
                    self.x
                } else {
                    self.x0
                }
            }
            vr::Y => self.k * self.u,
            vr::TAU => self.tau,
            vr::X0 => self.x0,
            vr::K => self.k,
            _ => return Err(no_such_variable(r)),
        })
    }

    fn set_real(&mut self, r: u32, v: f64) -> Result<(), String> {
        match r {
            vr::U => self.u = v,
            vr::TAU if v > 0.0 => self.tau = v,
            vr::TAU => return Err(format!("tau must be > 0, got {v}")),
            vr::X0 => self.x0 = v,
            vr::K => self.k = v,
            _ => return Err(no_such_variable(r)),
        }
        Ok(())
    }

    fn get_integer(&self, r: u32) -> Result<i32, String> {
        match r {
            vr::STEPS => Ok(self.steps),
            _ => Err(no_such_variable(r)),
        }
    }

    fn get_string(&self, r: u32) -> Result<String, String> {
        match r {
            vr::LABEL => Ok(self.label.clone()),
            _ => Err(no_such_variable(r)),
        }
    }

    fn set_string(&mut self, r: u32, v: &str) -> Result<(), String> {
        match r {
            vr::LABEL => self.label = v.to_string(),
            _ => return Err(no_such_variable(r)),
        }
        Ok(())
    }

    fn enter_initialization(&mut self, e: &Experiment, log: &Logger) -> Result<(), ModelError> {
        log.event(format_args!("initialization at t = {}", e.start_time));
        Ok(())
    }

    fn exit_initialization(&mut self, _log: &Logger) -> Result<(), ModelError> {
        self.x = self.x0;
        self.initialized = true;
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, _log: &Logger) -> Result<StepOutcome, ModelError> {
        if !self.u.is_finite() {
            return Ok(StepOutcome::Discard {
                message: format!("input u = {} is not finite", self.u),
                reached_time: t,
                terminate: false,
            });
        }
        self.x = self.u + (self.x - self.u) * (-h / self.tau).exp();
        self.steps += 1;
        Ok(StepOutcome::Complete)
    }

    fn serialize_state(&self) -> Result<Vec<u8>, String> {
        let mut w = StateWriter::new();
        w.f64(self.u)
            .f64(self.x)
            .f64(self.tau)
            .f64(self.x0)
            .f64(self.k)
            .str(&self.label)
            .i32(self.steps)
            .bool(self.initialized);
        Ok(w.finish())
    }

    fn deserialize_state(bytes: &[u8]) -> Result<Self, String> {
        let mut r = StateReader::new(bytes);
        let m = Lag {
            u: r.f64()?,
            x: r.f64()?,
            tau: r.f64()?,
            x0: r.f64()?,
            k: r.f64()?,
            label: r.string()?,
            steps: r.i32()?,
            initialized: r.bool()?,
        };
        r.finish()?;
        Ok(m)
    }

    fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), String> {
        for (out, &unk) in dv_unknown.iter_mut().zip(unknowns) {
            *out = knowns
                .iter()
                .zip(dv_known)
                .map(|(&kn, &s)| match (unk, kn) {
                    (vr::Y, vr::U) => self.k * s,
                    (vr::Y, vr::K) => self.u * s,
                    _ => 0.0,
                })
                .sum();
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_and_start_values() {
        let table = crate::variables::validate_variables(VARIABLES);
        assert!(table.is_ok(), "{table:?}");
        let starts = crate::fmi2::check_start_values::<Lag>();
        assert!(starts.is_ok(), "{starts:?}");
    }
}
