//! Misuse of both units through the C ABI (see `reliability::misuse`): every case returns the
//! status the standard asks for and logs a message naming the problem; a healthy closed loop
//! stepped between the cases is bit-identical to an undisturbed run.

use reliability::misuse;

#[test]
fn misuse_cases_and_state_matrix() {
    let report = misuse::run();
    let failed: Vec<String> = report
        .cases
        .iter()
        .filter(|c| !c.pass)
        .map(|c| {
            format!(
                "{} / {} / {}: expected {}, got {}, needle {:?}, logged {:?}",
                c.unit, c.case, c.call, c.expected, c.got, c.needle, c.excerpt
            )
        })
        .collect();
    let mut cells = 0;
    let mut failed_cells = Vec::new();
    for row in &report.matrix {
        for cell in row.cells.iter().filter(|c| !c.allowed) {
            cells += 1;
            if !cell.pass {
                failed_cells.push(format!(
                    "{} {} in {:?} (freed: {}): got {}, logged {:?}",
                    row.unit,
                    row.func.name(),
                    cell.state,
                    cell.freed,
                    cell.got,
                    cell.message
                ));
            }
        }
    }
    println!(
        "{} cases, {cells} state-matrix cells, bystander {} steps",
        report.cases.len(),
        report.bystander_steps
    );
    assert!(
        failed.is_empty(),
        "{} failed cases:\n{}",
        failed.len(),
        failed.join("\n")
    );
    assert!(
        failed_cells.is_empty(),
        "{} failed cells:\n{}",
        failed_cells.len(),
        failed_cells.join("\n")
    );
    assert!(report.cases.len() >= 100, "{}", report.cases.len());
    assert!(
        report.bystander_errors.is_empty(),
        "{:?}",
        report.bystander_errors
    );
    assert!(
        report.bystander_equal,
        "the bystander's run differs from an undisturbed one"
    );
}
