//! Generic FMI layer shared by the plant and controller units.
//!
//! The crate is modelled on the Modelica Reference-FMUs: one generic layer holds the C ABI, the
//! life-cycle state machine, logging, argument checks and value-reference dispatch; a model crate
//! only provides
//!
//! 1. **one variable table** (`const VARIABLES: &[Variable]`, see [`variables`]), the single source
//!    of truth for value references, the settable-in-which-state rules, `modelDescription.xml` and
//!    the HTML documentation page, and
//! 2. **a small adapter** implementing [`CoSimModel`] (start values, get/set by value reference,
//!    `do_step`, optional FMU-state serialisation and directional derivatives).
//!
//! It then exports every FMI 2.0 function with one macro call, [`export_fmi2!`], and every FMI 3.0
//! function with [`export_fmi3!`] (both may be used in the same cdylib: the symbol names differ).
//! A model that also implements [`ModelExchange`] (continuous states = the variables its
//! `real_state_derivative` entries point to) and sets `ModelInfo::model_exchange` is exported
//! with `export_fmi2!(M, model_exchange)` / `export_fmi3!(M, model_exchange)`; the XML writers
//! (`xml::model_description_fmi2`, `xml::model_description_fmi3`, the `xml` feature) derive
//! both versions' `modelDescription.xml` from the same table:
//!
//! ```
//! use fmi_glue::{CoSimModel, ModelInfo, StepOutcome, ModelError, Logger, Variable, Capabilities};
//!
//! #[derive(Clone)]
//! pub struct Lag { u: f64, x: f64, tau: f64 }
//!
//! pub const VARIABLES: &[Variable] = &[
//!     Variable::real_input("u", 0, 0.0).description("set point"),
//!     Variable::real_output("x", 1, 0.0).depends_on(&[]).description("lagged value"),
//!     Variable::real_parameter("tau", 2, 1.0).unit("s").min(1e-6),
//! ];
//!
//! impl CoSimModel for Lag {
//!     const INFO: ModelInfo = ModelInfo {
//!         capabilities: Capabilities::ALL_BUT_DIRECTIONAL_DERIVATIVE,
//!         ..ModelInfo::new("lag", "first-order lag", "0.1.0")
//!     };
//!     const VARIABLES: &'static [Variable] = VARIABLES;
//!     fn new() -> Self { Lag { u: 0.0, x: 0.0, tau: 1.0 } }
//!     fn get_real(&self, vr: u32) -> Result<f64, String> {
//!         match vr { 0 => Ok(self.u), 1 => Ok(self.x), 2 => Ok(self.tau), _ => Err(fmi_glue::no_such_variable(vr)) }
//!     }
//!     fn set_real(&mut self, vr: u32, v: f64) -> Result<(), String> {
//!         match vr { 0 => self.u = v, 2 => self.tau = v, _ => return Err(fmi_glue::no_such_variable(vr)) }
//!         Ok(())
//!     }
//!     fn do_step(&mut self, _t: f64, h: f64, _log: &Logger) -> Result<StepOutcome, ModelError> {
//!         self.x = self.u + (self.x - self.u) * (-h / self.tau).exp();
//!         Ok(StepOutcome::Complete)
//!     }
//! }
//!
//! // In the FMU crate (crate-type = ["cdylib", "rlib"]):
//! fmi_glue::export_fmi2!(Lag);
//! # fn main() {}
//! ```
//!
//! **Architecture invariants**
//! - The glue holds no physics; a model holds no FFI. Every pointer, value reference, state and
//!   settability check is done here, from the table, before the model is called.
//! - No panic crosses the C ABI: every exported function runs inside `catch_unwind`; a panic is
//!   logged and becomes `fmi2Fatal`.
//! - The instantiation token (GUID) is a content hash of [`ModelInfo`] + the variable table,
//!   computed at compile time ([`CoSimModel::INSTANTIATION_TOKEN`]); the XML writer calls the same
//!   function, so the binary and its `modelDescription.xml` can never disagree.
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    unsafe_op_in_unsafe_fn
)]
#![warn(missing_docs)]

pub mod build_support;
mod core;
#[cfg(feature = "demo")]
pub mod demo;
mod exports;
pub mod fmi2;
pub mod fmi3;
mod instance;
mod logger;
mod model;
mod requests;
mod shared_api;
pub mod state_bytes;
#[cfg(feature = "testing")]
pub mod testing;
pub mod token;
pub mod unload;
pub mod variables;
#[cfg(feature = "xml")]
pub mod xml;

pub use instance::Interface;
pub use logger::{Category, Logger, Status};
pub use model::{
    no_such_variable, Capabilities, CoSimModel, DefaultExperiment, DirectReal, Experiment,
    ModelError, ModelExchange, ModelInfo, StepOutcome,
};
pub use variables::{
    BaseUnit, Causality, Initial, Unit, ValueReference, VarKind, VarType, Variability, Variable,
    STANDARD_UNITS,
};
