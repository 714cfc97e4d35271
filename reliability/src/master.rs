//! One view of an instance over both FMI versions, for the scenarios that mean the same in
//! both ([`crate::physical`]): FMI 2 through [`crate::abi`], FMI 3 through [`crate::abi3`].
//! Statuses are the plain codes both versions share (OK 0 … Fatal 4).

use std::ffi::c_int;

use crate::abi::{self, Record};
use crate::abi3;

/// Which FMI version a run uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Version {
    /// FMI 2.0 (`<id>.fmu`).
    Fmi2,
    /// FMI 3.0 (`<id>-fmi3.fmu`).
    Fmi3,
}

impl Version {
    /// Both, FMI 2 first.
    pub const ALL: [Version; 2] = [Version::Fmi2, Version::Fmi3];

    /// `"FMI 2"` or `"FMI 3"`.
    pub fn name(self) -> &'static str {
        match self {
            Version::Fmi2 => "FMI 2",
            Version::Fmi3 => "FMI 3",
        }
    }

    /// A Co-Simulation instance of the plant (`plant`) or the controller.
    pub fn instantiate(self, plant: bool, name: &str) -> Box<dyn Master> {
        match (self, plant) {
            (Version::Fmi2, true) => Box::new(abi::plant().instantiate(name)),
            (Version::Fmi2, false) => Box::new(abi::controller().instantiate(name)),
            (Version::Fmi3, true) => Box::new(abi3::plant().instantiate(name, false)),
            (Version::Fmi3, false) => Box::new(abi3::controller().instantiate(name, false)),
        }
    }
}

/// What the scenarios do with an instance.
pub trait Master {
    /// The unit's `modelIdentifier`.
    fn id(&self) -> &'static str;
    /// Value reference of a variable.
    fn vr(&self, name: &str) -> u32;
    /// Set Real / Float64 values.
    fn set_real(&self, vrs: &[u32], values: &[f64]) -> c_int;
    /// Get Real / Float64 values (NaN where nothing was written).
    fn get_real(&self, vrs: &[u32]) -> (c_int, Vec<f64>);
    /// Set Integer / Int32 values.
    fn set_integer(&self, vrs: &[u32], values: &[i32]) -> c_int;
    /// Set String values.
    fn set_string(&self, vrs: &[u32], values: &[&str]) -> c_int;
    /// Into Initialization Mode (start 0, no stop time).
    fn enter(&self) -> c_int;
    /// Enter and exit initialization; the worst status.
    fn initialize(&self) -> c_int;
    /// One communication step.
    fn do_step(&self, t: f64, h: f64) -> c_int;
    /// `lastSuccessfulTime` after a discarded step (FMI 2: `fmi2GetRealStatus`; FMI 3: the
    /// out-argument of `fmi3DoStep`).
    fn last_successful_time(&self) -> (c_int, f64);
    /// Every output.
    fn outputs(&self) -> (c_int, Vec<f64>);
    /// What the instance logged.
    fn records(&self) -> Vec<Record>;
}

impl Master for abi::Instance<'static> {
    fn id(&self) -> &'static str {
        self.unit.id
    }
    fn vr(&self, name: &str) -> u32 {
        self.unit.vr(name)
    }
    fn set_real(&self, vrs: &[u32], values: &[f64]) -> c_int {
        abi::Instance::set_real(self, vrs, values)
    }
    fn get_real(&self, vrs: &[u32]) -> (c_int, Vec<f64>) {
        abi::Instance::get_real(self, vrs)
    }
    fn set_integer(&self, vrs: &[u32], values: &[i32]) -> c_int {
        abi::Instance::set_integer(self, vrs, values)
    }
    fn set_string(&self, vrs: &[u32], values: &[&str]) -> c_int {
        abi::Instance::set_string(self, vrs, values)
    }
    fn enter(&self) -> c_int {
        self.setup(0.0, None).max(abi::Instance::enter(self))
    }
    fn initialize(&self) -> c_int {
        abi::Instance::initialize(self)
    }
    fn do_step(&self, t: f64, h: f64) -> c_int {
        abi::Instance::do_step(self, t, h)
    }
    fn last_successful_time(&self) -> (c_int, f64) {
        self.real_status(abi::kind::LAST_SUCCESSFUL_TIME)
    }
    fn outputs(&self) -> (c_int, Vec<f64>) {
        abi::Instance::outputs(self)
    }
    fn records(&self) -> Vec<Record> {
        self.log.records()
    }
}

impl Master for abi3::Instance<'static> {
    fn id(&self) -> &'static str {
        self.unit.id
    }
    fn vr(&self, name: &str) -> u32 {
        self.unit.vr(name)
    }
    fn set_real(&self, vrs: &[u32], values: &[f64]) -> c_int {
        self.set_float64(vrs, values)
    }
    fn get_real(&self, vrs: &[u32]) -> (c_int, Vec<f64>) {
        self.get_float64(vrs)
    }
    fn set_integer(&self, vrs: &[u32], values: &[i32]) -> c_int {
        self.set_int32(vrs, values)
    }
    fn set_string(&self, vrs: &[u32], values: &[&str]) -> c_int {
        abi3::Instance::set_string(self, vrs, values)
    }
    fn enter(&self) -> c_int {
        abi3::Instance::enter(self)
    }
    fn initialize(&self) -> c_int {
        abi3::Instance::initialize(self)
    }
    fn do_step(&self, t: f64, h: f64) -> c_int {
        abi3::Instance::do_step(self, t, h).0
    }
    fn last_successful_time(&self) -> (c_int, f64) {
        (abi3::OK, self.last_successful_time.get())
    }
    fn outputs(&self) -> (c_int, Vec<f64>) {
        abi3::Instance::outputs(self)
    }
    fn records(&self) -> Vec<Record> {
        self.log.records()
    }
}
