//! Misuse of both units through the C ABI, as a careless or broken master would do it.
//!
//! Two parts:
//! - [`state_matrix`]: every FMI 2.0 function with an instance argument, called in every state
//!   in which the standard (FMI 2.0, section 4.2.4, the Co-Simulation state machine) does not
//!   allow it, on a fresh instance brought into that state, and on a NULL and a freed handle.
//! - [`cases`]: targeted cases — bad handles, bad `fmi2Instantiate` arguments, NULL and
//!   misaligned arrays, unknown value references, wrong types, outputs and fixed parameters set,
//!   bad step sizes and times, NaN/inf values, bad waypoint strings (empty, malformed, 5 MB),
//!   bad FMU states.
//!
//! Each case records the status expected by the standard, the status got and what was logged;
//! it passes when both statuses agree and a logged message contains the case's needle (for a
//! call without a valid instance, which has no logger, the case passes when nothing was logged
//! anywhere). Between cases a healthy closed loop ([`Healthy`]) is stepped; at the end it must
//! equal an undisturbed run exactly.

mod bystander;
mod matrix;
mod oracle;
mod record;
mod states;
mod suites;

pub use bystander::{error_messages, Healthy, H};
pub use matrix::{state_matrix, Cell, MatrixRow};
pub use oracle::{call_plausible, Func};
pub use record::{judge, shorten, CaseResult, Recorder};
pub use states::{in_state, St};
pub use suites::{bad_waypoints, cases};

use crate::abi;

/// Everything of the misuse suite.
pub struct Report {
    /// Targeted cases.
    pub cases: Vec<CaseResult>,
    /// The state matrices of both units.
    pub matrix: Vec<MatrixRow>,
    /// Steps the bystander took.
    pub bystander_steps: usize,
    /// The bystander's trajectory equals an undisturbed run, bit for bit.
    pub bystander_equal: bool,
    /// Error messages the bystander received (must be none).
    pub bystander_errors: Vec<String>,
}

/// Run the whole misuse suite.
pub fn run() -> Report {
    let mut rec = Recorder::new();
    cases(&mut rec);
    let mut matrix = Vec::new();
    for u in abi::all_units() {
        matrix.extend(state_matrix(u, &mut rec.healthy));
    }
    let n = rec.healthy.trace.len();
    let reference = Healthy::reference(n);
    Report {
        bystander_equal: reference == rec.healthy.trace,
        bystander_errors: rec.healthy.errors(),
        bystander_steps: n,
        cases: rec.results,
        matrix,
    }
}
