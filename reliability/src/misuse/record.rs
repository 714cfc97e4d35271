//! The case machinery both versions' targeted suites share: a case's result, its verdict from
//! what the call returned and logged ([`judge`]), and the FMI 2 [`Recorder`] that steps the
//! bystander after every case.

use std::ffi::c_int;

use super::bystander::Healthy;
use crate::abi::{self, status_name, Log, Unit};

/// One misuse case and its outcome.
#[derive(Clone, Debug)]
pub struct CaseResult {
    /// `auv_plant` or `auv_controller`.
    pub unit: &'static str,
    /// What is wrong.
    pub case: String,
    /// The call made.
    pub call: String,
    /// Expected status (or `NULL` for `fmi2Instantiate`).
    pub expected: String,
    /// Status got.
    pub got: String,
    /// Text a logged message must contain (empty: nothing may be logged).
    pub needle: String,
    /// The matching logged message (or the first one), shortened.
    pub excerpt: String,
    /// Status and message as required.
    pub pass: bool,
}

/// `s` cut to `n` characters (an ellipsis marks the cut).
pub fn shorten(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(n).collect();
        t.push('…');
        t
    }
}

/// Collects case results and steps the bystander after each.
pub struct Recorder {
    /// Results so far.
    pub results: Vec<CaseResult>,
    /// The bystander.
    pub healthy: Healthy,
}

impl Recorder {
    /// With a fresh bystander.
    pub fn new() -> Recorder {
        Recorder {
            results: Vec::new(),
            healthy: Healthy::new("bystander"),
        }
    }

    /// Record a status-returning call. `logs` are every log the call could have written to.
    #[allow(clippy::too_many_arguments)]
    pub fn status(
        &mut self,
        u: &Unit,
        case: &str,
        call: &str,
        expected: c_int,
        got: c_int,
        logs: &[&Log],
        needle: &str,
    ) {
        self.push(
            u,
            case,
            call,
            status_name(expected),
            status_name(got),
            expected == got,
            logs,
            needle,
        );
    }

    /// Record a call judged by a condition (e.g. `fmi2Instantiate` returning NULL).
    #[allow(clippy::too_many_arguments)]
    pub fn outcome(
        &mut self,
        u: &Unit,
        case: &str,
        call: &str,
        expected: &str,
        got: &str,
        logs: &[&Log],
        needle: &str,
    ) {
        self.push(
            u,
            case,
            call,
            expected.into(),
            got.into(),
            expected == got,
            logs,
            needle,
        );
    }

    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        u: &Unit,
        case: &str,
        call: &str,
        expected: String,
        got: String,
        status_ok: bool,
        logs: &[&Log],
        needle: &str,
    ) {
        // FMI 2's logger is variadic: the units pass every message as data behind "%s".
        for r in logs.iter().flat_map(|l| l.records()) {
            assert_eq!(r.format, "%s", "the message format must be \"%s\"");
        }
        self.results.push(judge(
            u.id, case, call, expected, got, status_ok, logs, needle,
        ));
        self.healthy.step();
    }
}

/// One case's verdict from what the call returned and logged: the status (or outcome) must be
/// the expected one and a message in `logs` must contain `needle` (with no needle, nothing of
/// status Warning or worse may have been logged). The logs are cleared for the next case.
#[allow(clippy::too_many_arguments)]
pub fn judge(
    unit: &'static str,
    case: &str,
    call: &str,
    expected: String,
    got: String,
    status_ok: bool,
    logs: &[&Log],
    needle: &str,
) -> CaseResult {
    let messages: Vec<String> = logs
        .iter()
        .flat_map(|l| l.records())
        .map(|r| r.message)
        .collect();
    let hit = if needle.is_empty() {
        None
    } else {
        messages.iter().find(|m| m.contains(needle))
    };
    // Without a needle, nothing of status Warning or worse may have been logged (events of
    // the instances' own initialization are fine).
    let message_ok = if needle.is_empty() {
        logs.iter()
            .flat_map(|l| l.records())
            .all(|r| r.status < abi::WARNING)
    } else {
        hit.is_some()
    };
    let excerpt = match (hit, messages.first()) {
        (Some(m), _) => shorten(m, 110),
        (None, Some(m)) => shorten(m, 110),
        (None, None) => "— (nothing logged)".into(),
    };
    for l in logs {
        l.clear();
    }
    CaseResult {
        unit,
        case: case.into(),
        call: call.into(),
        expected,
        got,
        needle: needle.into(),
        excerpt,
        pass: status_ok && message_ok,
    }
}

impl Default for Recorder {
    fn default() -> Self {
        Recorder::new()
    }
}
