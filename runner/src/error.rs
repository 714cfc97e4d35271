//! The one error type of the runner.

use std::fmt;
use std::path::PathBuf;

use crate::unit::{Causality, VarKind};

/// Everything that can go wrong while loading, wiring or running FMUs.
///
/// FMU-side failures carry the messages the FMU logged through the FMI logger callback
/// (the most recent ones, see [`crate::unit::MESSAGES_ATTACHED`]), so an error from a
/// `doStep` explains itself without a separate log file.
#[derive(Debug)]
pub enum RunnerError {
    /// The FMU file does not exist.
    FileNotFound { path: PathBuf },
    /// The file exists but is not an FMU (not a ZIP archive, no or unreadable
    /// `modelDescription.xml`).
    NotAnFmu { path: PathBuf, reason: String },
    /// A valid FMU this runner cannot use (not FMI 2.0, no Co-Simulation interface, no
    /// binary for this platform).
    Unsupported { path: PathBuf, reason: String },
    /// The platform binary could not be loaded (dlopen or a missing FMI symbol).
    Load { path: PathBuf, reason: String },
    /// `fmi2Instantiate` returned NULL.
    Instantiate { unit: String, messages: Vec<String> },
    /// An FMI call returned `fmi2Discard`, `fmi2Error`, `fmi2Fatal` or `fmi2Pending`.
    Fmi {
        unit: String,
        call: &'static str,
        status: String,
        time: Option<f64>,
        messages: Vec<String>,
    },
    /// No unit with this instance name.
    UnitNotFound { name: String },
    /// The unit has no variable with this name.
    VariableNotFound { unit: String, name: String },
    /// The variable exists but has another type than the call or connection needs.
    TypeMismatch {
        unit: String,
        name: String,
        expected: VarKind,
        actual: VarKind,
    },
    /// The variable may not be set now (an output, a constant, a fixed parameter after
    /// initialization).
    NotSettable {
        unit: String,
        name: String,
        causality: Causality,
        reason: &'static str,
    },
    /// A textual value (from `--set`) does not parse as the variable's type.
    InvalidValue {
        unit: String,
        name: String,
        value: String,
        kind: VarKind,
    },
    /// A connection that cannot be made (unknown ends, wrong causality, an input fed twice).
    Connection(String),
    /// A bad argument to the master (step, stop time, order, unit names).
    InvalidArgument(String),
    /// A call in the wrong life-cycle state (setting a parameter after initialization,
    /// stepping an uninitialised unit, running a master twice).
    State { unit: String, message: String },
    /// Reading or writing a file (the CSV output, the FMU, the extraction directory).
    Io {
        path: Option<PathBuf>,
        source: std::io::Error,
    },
}

impl RunnerError {
    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> RunnerError {
        let path = path.into();
        move |source| RunnerError::Io {
            path: Some(path),
            source,
        }
    }

    /// The FMU's log messages attached to this error (empty for errors that did not come
    /// from an FMU).
    pub fn messages(&self) -> &[String] {
        match self {
            RunnerError::Instantiate { messages, .. } | RunnerError::Fmi { messages, .. } => {
                messages
            }
            _ => &[],
        }
    }
}

fn write_messages(f: &mut fmt::Formatter<'_>, messages: &[String]) -> fmt::Result {
    if messages.is_empty() {
        return Ok(());
    }
    write!(f, "; the FMU logged:")?;
    for m in messages {
        write!(f, "\n  {m}")?;
    }
    Ok(())
}

impl fmt::Display for RunnerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunnerError::FileNotFound { path } => {
                write!(f, "FMU file not found: {}", path.display())
            }
            RunnerError::NotAnFmu { path, reason } => {
                write!(f, "{} is not an FMU: {reason}", path.display())
            }
            RunnerError::Unsupported { path, reason } => {
                write!(f, "{} cannot be used: {reason}", path.display())
            }
            RunnerError::Load { path, reason } => {
                write!(f, "cannot load the binary of {}: {reason}", path.display())
            }
            RunnerError::Instantiate { unit, messages } => {
                write!(f, "fmi2Instantiate failed for unit '{unit}'")?;
                write_messages(f, messages)
            }
            RunnerError::Fmi {
                unit,
                call,
                status,
                time,
                messages,
            } => {
                write!(f, "{call} returned {status} in unit '{unit}'")?;
                if let Some(t) = time {
                    write!(f, " at t = {t}")?;
                }
                write_messages(f, messages)
            }
            RunnerError::UnitNotFound { name } => write!(f, "no unit named '{name}'"),
            RunnerError::VariableNotFound { unit, name } => {
                write!(f, "unit '{unit}' has no variable '{name}'")
            }
            RunnerError::TypeMismatch {
                unit,
                name,
                expected,
                actual,
            } => write!(
                f,
                "type mismatch for '{unit}.{name}': expected {expected:?}, the variable is {actual:?}"
            ),
            RunnerError::NotSettable {
                unit,
                name,
                causality,
                reason,
            } => write!(
                f,
                "'{unit}.{name}' ({causality:?}) cannot be set: {reason}"
            ),
            RunnerError::InvalidValue {
                unit,
                name,
                value,
                kind,
            } => write!(
                f,
                "'{value}' is not a valid {kind:?} value for '{unit}.{name}'"
            ),
            RunnerError::Connection(m) => write!(f, "invalid connection: {m}"),
            RunnerError::InvalidArgument(m) => write!(f, "invalid argument: {m}"),
            RunnerError::State { unit, message } => write!(f, "unit '{unit}': {message}"),
            RunnerError::Io { path, source } => match path {
                Some(p) => write!(f, "I/O error on {}: {source}", p.display()),
                None => write!(f, "I/O error: {source}"),
            },
        }
    }
}

impl std::error::Error for RunnerError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RunnerError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}
