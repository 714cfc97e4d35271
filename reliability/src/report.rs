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
/// fuzzer), `✗` = wrong.
pub fn matrix_table(rows: &[MatrixRow]) -> String {
    let mut t = String::from("| unit | function |");
    for st in St::ALL {
        t.push_str(&format!(" {} |", st.name()));
    }
    t.push_str(" NULL | freed |\n|---|---|");
    for _ in 0..St::ALL.len() + 2 {
        t.push_str("---|");
    }
    t.push('\n');
    for r in rows {
        t.push_str(&format!(
            "| {} | {} |",
            r.unit.trim_start_matches("auv_"),
            r.func.name()
        ));
        for c in &r.cells {
            let mark = if c.allowed {
                "·"
            } else if c.pass {
                "E"
            } else {
                "✗"
            };
            t.push_str(&format!(" {mark} |"));
        }
        t.push('\n');
    }
    t
}

/// The FMI 3 state matrix as a markdown table.
pub fn matrix3_table(rows: &[crate::matrix3::Row3]) -> String {
    use crate::matrix3::St3;
    let mut t = String::from("| unit | function |");
    for st in St3::ALL {
        t.push_str(&format!(" {} |", st.name()));
    }
    t.push_str(" NULL | freed |\n|---|---|");
    for _ in 0..St3::ALL.len() + 2 {
        t.push_str("---|");
    }
    t.push('\n');
    for r in rows {
        t.push_str(&format!(
            "| {} | {} |",
            r.unit.trim_start_matches("auv_"),
            r.func
        ));
        for c in &r.cells {
            let mark = if !c.tested() {
                "·"
            } else if c.pass {
                "E"
            } else {
                "✗"
            };
            t.push_str(&format!(" {mark} |"));
        }
        t.push('\n');
    }
    t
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
