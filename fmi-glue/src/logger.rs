//! Logging through the master's `fmi2CallbackLogger`, with FMI log categories.
//!
//! Policy: messages of status Error and Fatal are always passed to the master's logger (an
//! `fmi2Error` without its reason helps nobody); Ok-level events, warnings and discards only when
//! their category is enabled (`loggingOn` at instantiation enables all; `fmi2SetDebugLogging`
//! switches all or the named ones). The C logger is called with the format `"%s"` and the message
//! as its one argument, so a `%` in a message is never interpreted.

use std::cell::Cell;
use std::ffi::{c_void, CStr, CString};
use std::fmt::Display;

use crate::fmi2::types::{fmi2CallbackLogger, fmi2Status};
use crate::fmi3::types::{fmi3LogMessageCallback, fmi3Status};

/// Status of a call, ordered by severity (worst wins when merging).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    /// All well.
    Ok,
    /// Things are not quite right; computation can continue.
    Warning,
    /// The call was not successful; the master may retry differently.
    Discard,
    /// The instance cannot continue.
    Error,
    /// The instance is corrupted.
    Fatal,
}

impl Status {
    /// The worse of two statuses.
    #[inline]
    pub fn worst(self, other: Status) -> Status {
        self.max(other)
    }
}

impl From<Status> for fmi2Status {
    #[inline]
    fn from(s: Status) -> fmi2Status {
        match s {
            Status::Ok => fmi2Status::OK,
            Status::Warning => fmi2Status::Warning,
            Status::Discard => fmi2Status::Discard,
            Status::Error => fmi2Status::Error,
            Status::Fatal => fmi2Status::Fatal,
        }
    }
}

impl From<Status> for fmi3Status {
    #[inline]
    fn from(s: Status) -> fmi3Status {
        match s {
            Status::Ok => fmi3Status::OK,
            Status::Warning => fmi3Status::Warning,
            Status::Discard => fmi3Status::Discard,
            Status::Error => fmi3Status::Error,
            Status::Fatal => fmi3Status::Fatal,
        }
    }
}

/// Log categories declared in `<LogCategories>` (plus `logAll`, which switches all of them).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Category {
    /// Model events and informational messages (status OK).
    Events,
    /// Messages with status Warning.
    StatusWarning,
    /// Messages with status Discard.
    StatusDiscard,
    /// Messages with status Error (always passed on).
    StatusError,
    /// Messages with status Fatal (always passed on).
    StatusFatal,
}

impl Category {
    /// All categories, in the order of the XML.
    pub const ALL: [Category; 5] = [
        Category::Events,
        Category::StatusWarning,
        Category::StatusDiscard,
        Category::StatusError,
        Category::StatusFatal,
    ];
    /// The pseudo-category that switches all categories in `fmi2SetDebugLogging`.
    pub const LOG_ALL: &'static str = "logAll";

    /// Name in the XML and in `fmi2SetDebugLogging`.
    pub fn name(self) -> &'static str {
        self.c_name().to_str().unwrap_or_default()
    }

    fn c_name(self) -> &'static CStr {
        match self {
            Category::Events => c"logEvents",
            Category::StatusWarning => c"logStatusWarning",
            Category::StatusDiscard => c"logStatusDiscard",
            Category::StatusError => c"logStatusError",
            Category::StatusFatal => c"logStatusFatal",
        }
    }

    /// Description for `<LogCategories>`.
    pub fn description(self) -> &'static str {
        match self {
            Category::Events => "Model events and informational messages",
            Category::StatusWarning => "Messages with status fmi2Warning",
            Category::StatusDiscard => "Messages with status fmi2Discard (e.g. why a step failed)",
            Category::StatusError => "Messages with status fmi2Error (always logged)",
            Category::StatusFatal => "Messages with status fmi2Fatal (always logged)",
        }
    }

    fn index(self) -> usize {
        self as usize
    }

    fn from_name(name: &str) -> Option<Category> {
        Category::ALL.into_iter().find(|c| c.name() == name)
    }

    fn for_status(s: Status) -> Category {
        match s {
            Status::Ok => Category::Events,
            Status::Warning => Category::StatusWarning,
            Status::Discard => Category::StatusDiscard,
            Status::Error => Category::StatusError,
            Status::Fatal => Category::StatusFatal,
        }
    }
}

enum Sink {
    Silent,
    Fmi2 {
        callback: fmi2CallbackLogger,
        environment: *mut c_void,
        instance_name: CString,
    },
    Fmi3 {
        callback: fmi3LogMessageCallback,
        environment: *mut c_void,
    },
}

/// The logger handed to model callbacks. Also records the worst status a model reported through
/// it ([`Logger::warning`] makes the FMI call return at least `fmi2Warning`).
pub struct Logger {
    sink: Sink,
    enabled: [bool; 5],
    worst: Cell<Status>,
}

impl Logger {
    /// A logger that drops everything (for tests of model code).
    pub fn silent() -> Logger {
        Logger {
            sink: Sink::Silent,
            enabled: [false; 5],
            worst: Cell::new(Status::Ok),
        }
    }

    /// A logger forwarding to an FMI 2 master. `callback` may be `None` (then nothing is logged).
    pub(crate) fn fmi2(
        callback: fmi2CallbackLogger,
        environment: *mut c_void,
        instance_name: &str,
        logging_on: bool,
    ) -> Logger {
        Logger {
            sink: match callback {
                None => Sink::Silent,
                Some(_) => Sink::Fmi2 {
                    callback,
                    environment,
                    instance_name: to_cstring(instance_name),
                },
            },
            enabled: [logging_on; 5],
            worst: Cell::new(Status::Ok),
        }
    }

    /// A logger forwarding to an FMI 3 master's `logMessage` (may be `None`: nothing is logged).
    pub(crate) fn fmi3(
        callback: fmi3LogMessageCallback,
        environment: *mut c_void,
        logging_on: bool,
    ) -> Logger {
        Logger {
            sink: match callback {
                None => Sink::Silent,
                Some(_) => Sink::Fmi3 {
                    callback,
                    environment,
                },
            },
            enabled: [logging_on; 5],
            worst: Cell::new(Status::Ok),
        }
    }

    /// Whether messages of `category` are passed on (use it to skip expensive formatting).
    pub fn is_enabled(&self, category: Category) -> bool {
        matches!(category, Category::StatusError | Category::StatusFatal)
            || self.enabled[category.index()]
    }

    /// An informational message (category `logEvents`, status OK).
    pub fn event(&self, message: impl Display) {
        self.log(Status::Ok, Category::Events, message);
    }

    /// A warning (category `logStatusWarning`); the current FMI call returns at least
    /// `fmi2Warning`.
    pub fn warning(&self, message: impl Display) {
        self.raise(Status::Warning);
        self.log(Status::Warning, Category::StatusWarning, message);
    }

    /// Log `message` with `status` in the category of that status.
    pub(crate) fn status(&self, status: Status, message: impl Display) {
        self.log(status, Category::for_status(status), message);
    }

    /// Log if the category is enabled. Does not change the call's status.
    pub fn log(&self, status: Status, category: Category, message: impl Display) {
        if !self.is_enabled(category) {
            return;
        }
        match &self.sink {
            Sink::Silent => {}
            Sink::Fmi2 {
                callback: Some(cb),
                environment,
                instance_name,
            } => {
                let text = to_cstring(&message.to_string());
                // SAFETY: the callback was supplied by the master in fmi2Instantiate; every
                // pointer passed is a valid NUL-terminated string that outlives the call, and the
                // "%s" format consumes exactly the one vararg that follows.
                unsafe {
                    (*cb)(
                        *environment,
                        instance_name.as_ptr(),
                        status.into(),
                        category.c_name().as_ptr(),
                        c"%s".as_ptr(),
                        text.as_ptr(),
                    );
                }
            }
            Sink::Fmi2 { callback: None, .. } => {}
            Sink::Fmi3 {
                callback: Some(cb),
                environment,
            } => {
                let text = to_cstring(&message.to_string());
                // SAFETY: the callback was supplied by the master at instantiation; both strings
                // are valid NUL-terminated strings that outlive the call.
                unsafe {
                    (*cb)(
                        *environment,
                        status.into(),
                        category.c_name().as_ptr(),
                        text.as_ptr(),
                    );
                }
            }
            Sink::Fmi3 { callback: None, .. } => {}
        }
    }

    pub(crate) fn raise(&self, status: Status) {
        self.worst.set(self.worst.get().worst(status));
    }

    #[inline]
    pub(crate) fn take_worst(&self) -> Status {
        self.worst.replace(Status::Ok)
    }

    /// `fmi2SetDebugLogging`: no categories = all; `logAll` = all. Unknown names are reported
    /// back (the caller turns them into a warning).
    pub(crate) fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Vec<String> {
        let mut unknown = Vec::new();
        if categories.is_empty() {
            self.enabled = [on; 5];
        }
        for &name in categories {
            if name == Category::LOG_ALL {
                self.enabled = [on; 5];
            } else if let Some(c) = Category::from_name(name) {
                self.enabled[c.index()] = on;
            } else {
                unknown.push(name.to_string());
            }
        }
        unknown
    }
}

/// A C string from Rust text; interior NULs are shown as `\0`.
pub(crate) fn to_cstring(s: &str) -> CString {
    CString::new(s.replace('\0', "\\0")).unwrap_or_default()
}
