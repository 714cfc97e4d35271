//! Markdown tables for `RELIABILITY.md`.

use crate::misuse::{CaseResult, MatrixRow, St};

fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// The misuse cases: case, call, expected, got, logged message excerpt.
pub fn cases_table(cases: &[CaseResult]) -> String {
    let mut t = String::from(
        "| # | unit | case | call | expected | got | logged message (excerpt) |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for (k, c) in cases.iter().enumerate() {
        let got = if c.pass {
            c.got.clone()
        } else {
            format!("**{}** (FAILED)", c.got)
        };
        t.push_str(&format!(
            "| {} | {} | {} | `{}` | {} | {} | {} |\n",
            k + 1,
            c.unit.trim_start_matches("auv_"),
            cell(&c.case),
            cell(&c.call).replace('`', "'"),
            cell(&c.expected),
            cell(&got),
            cell(&c.excerpt)
        ));
    }
    t
}

/// The state matrix: one row per function, one column per state (plus NULL and freed handles).
/// `E` = fmi2Error with the "Illegal call sequence" (or "Model Exchange is not supported")
/// message as required, `·` = allowed by the standard (exercised by the other cases and the
/// A state matrix as a markdown table: one row per (unit, function), one column per state and
/// then the NULL and freed handles; `·` allowed (not called), `E` refused as required, `✗` wrong.
fn grid<'r>(
    states: &[&str],
    rows: impl Iterator<Item = (&'r str, String, Vec<&'static str>)>,
) -> String {
    let mut t = String::from("| unit | function |");
    for st in states {
        t.push_str(&format!(" {st} |"));
    }
    t.push_str(" NULL | freed |\n|---|---|");
    for _ in 0..states.len() + 2 {
        t.push_str("---|");
    }
    t.push('\n');
    for (unit, func, marks) in rows {
        t.push_str(&format!("| {} | {func} |", unit.trim_start_matches("auv_")));
        for mark in marks {
            t.push_str(&format!(" {mark} |"));
        }
        t.push('\n');
    }
    t
}

fn mark(called: bool, pass: bool) -> &'static str {
    match (called, pass) {
        (false, _) => "·",
        (true, true) => "E",
        (true, false) => "✗",
    }
}

/// The FMI 2 state matrix as a markdown table.
pub fn matrix_table(rows: &[MatrixRow]) -> String {
    let states: Vec<&str> = St::ALL.iter().map(|s| s.name()).collect();
    grid(
        &states,
        rows.iter().map(|r| {
            let marks = r.cells.iter().map(|c| mark(!c.allowed, c.pass)).collect();
            (r.unit, r.func.name(), marks)
        }),
    )
}

/// The FMI 3 state matrix as a markdown table.
pub fn matrix3_table(rows: &[crate::matrix3::Row3]) -> String {
    let states: Vec<&str> = crate::matrix3::St3::ALL.iter().map(|s| s.name()).collect();
    grid(
        &states,
        rows.iter().map(|r| {
            let marks = r.cells.iter().map(|c| mark(c.tested(), c.pass)).collect();
            (r.unit, r.func.to_string(), marks)
        }),
    )
}

/// Cells of the FMI 3 matrix that were called, and how many passed.
pub fn matrix3_counts(rows: &[crate::matrix3::Row3]) -> (usize, usize) {
    let cells: Vec<_> = rows
        .iter()
        .flat_map(|r| r.cells.iter())
        .filter(|c| c.tested())
        .collect();
    (cells.len(), cells.iter().filter(|c| c.pass).count())
}

/// Disallowed cells and how many passed.
pub fn matrix_counts(rows: &[MatrixRow]) -> (usize, usize) {
    let cells: Vec<_> = rows
        .iter()
        .flat_map(|r| r.cells.iter())
        .filter(|c| !c.allowed)
        .collect();
    (cells.len(), cells.iter().filter(|c| c.pass).count())
}

/// The physical-fault scenarios.
pub fn physical_table(outcomes: &[crate::physical::Outcome]) -> String {
    let mut t = String::from(
        "| # | scenario | setup | expected | fmi2OK steps | ended with | at | reason logged / end state |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for (k, o) in outcomes.iter().enumerate() {
        let status = crate::abi::status_name(o.last);
        t.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} |\n",
            k + 1,
            cell(&o.name),
            cell(&o.setup),
            cell(&o.expected),
            o.ok_steps,
            if o.pass {
                status
            } else {
                format!("**{status}** (FAILED)")
            },
            cell(&o.at),
            cell(&o.message)
        ));
    }
    t
}
