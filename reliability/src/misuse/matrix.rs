//! The FMI 2 state matrix: every function in every state where the standard forbids it, and on a
//! NULL and a freed handle.

use std::ffi::c_int;
use std::ptr;

use super::bystander::Healthy;
use super::oracle::{call_plausible, Func};
use super::states::{in_state, St};
use crate::abi::{self, Unit, ERROR, OK};

/// One cell of the state matrix.
#[derive(Clone, Debug)]
pub struct Cell {
    /// The state (`None`: a NULL handle; the column "freed" is [`Cell::freed`]).
    pub state: Option<St>,
    /// A freed handle.
    pub freed: bool,
    /// Allowed by the standard (not asserted here).
    pub allowed: bool,
    /// Status got (for disallowed cells).
    pub got: c_int,
    /// Status and message as required.
    pub pass: bool,
    /// The message logged.
    pub message: String,
}

/// One row of the state matrix: a function of one unit.
#[derive(Clone, Debug)]
pub struct MatrixRow {
    /// Unit.
    pub unit: &'static str,
    /// Function.
    pub func: Func,
    /// Cells for [`St::ALL`], then the NULL handle, then the freed handle.
    pub cells: Vec<Cell>,
}

/// The state matrix of one unit; the bystander is stepped after every cell.
pub fn state_matrix(u: &Unit, healthy: &mut Healthy) -> Vec<MatrixRow> {
    let mut rows = Vec::new();
    for f in Func::ALL {
        let mut cells = Vec::new();
        for st in St::ALL {
            if f.allowed_in(st) {
                cells.push(Cell {
                    state: Some(st),
                    freed: false,
                    allowed: true,
                    got: OK,
                    pass: true,
                    message: String::new(),
                });
                continue;
            }
            let i = in_state(u, st);
            let got = call_plausible(u, i.c, f);
            let messages = i.messages();
            let needle = if f.is_model_exchange() && u.id == abi::PLANT {
                // The plant implements ME, but these instances were made for Co-Simulation.
                format!(
                    "{}: this is a Model Exchange function, but the instance was instantiated for Co-Simulation",
                    f.name()
                )
            } else if f.is_model_exchange() {
                format!("{}: Model Exchange is not supported", f.name())
            } else {
                format!(
                    "Illegal call sequence: {} is not allowed in state {}",
                    f.name(),
                    st.name()
                )
            };
            let hit = messages.iter().find(|m| m.contains(&needle));
            cells.push(Cell {
                state: Some(st),
                freed: false,
                allowed: false,
                got,
                pass: got == ERROR && hit.is_some(),
                message: hit.or(messages.first()).cloned().unwrap_or_default(),
            });
            drop(i);
            healthy.step();
        }
        // NULL and freed handles: fmi2Error, and no logger anywhere may be called.
        for freed in [false, true] {
            let (c, log_len) = if freed {
                let mut i = u.instantiate("to-be-freed");
                i.free();
                let c = i.c;
                let got = call_plausible(u, c, f);
                (got, i.log.len())
            } else {
                (call_plausible(u, ptr::null_mut(), f), 0)
            };
            cells.push(Cell {
                state: None,
                freed,
                allowed: false,
                got: c,
                pass: c == ERROR && log_len == 0 && healthy.errors().is_empty(),
                message: String::new(),
            });
            healthy.step();
        }
        rows.push(MatrixRow {
            unit: u.id,
            func: f,
            cells,
        });
    }
    rows
}

// ---------------------------------------------------------------------------------------------
