//! The engine that flies each case through the packaged FMUs (`target/fmu/*.fmu`) in the
//! project's Rust master ([`runner`]), so the paper's plots come from the real units.
//!
//! A case without sensor noise is plant → controller (two units); a case with noise (E4) puts
//! the sensor unit `auv_sensors` between them (three units: the controller's `x` is fed by the
//! sensors' `measured_x`), configured with the case's noise, so the controller sees the same
//! readings as in the pure-Rust loop ([`model::sensors`], the same seed). How a case becomes
//! the units' start values and wiring is [`Scenario::master`]'s business, shared with the study
//! and the Python engine; the pure-Rust loop stays the cross-check (`tests/fmu_e4.rs`).

use std::path::Path;

use control::mission::MissionLog;
#[cfg(doc)]
use scenario::Scenario;
use scenario::{Fmus, OpenFmus};

use crate::Case;

/// An engine over the FMUs in a directory (`auv_plant.fmu`, `auv_controller.fmu`,
/// `auv_sensors.fmu`).
pub struct FmuEngine {
    fmus: OpenFmus,
}

impl FmuEngine {
    /// Unpacks and loads the units once; every case instantiates them.
    pub fn new(dir: &Path) -> Result<Self, String> {
        Ok(Self {
            fmus: Fmus::in_dir(dir)?.open()?,
        })
    }

    /// One case through the FMUs: with the sensor unit between plant and controller when the
    /// case has sensor noise.
    pub fn run(&self, case: &Case) -> Result<MissionLog, String> {
        case.scenario.run_fmu(&self.fmus)
    }
}
