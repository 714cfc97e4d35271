//! The FMI 3.0 state matrix of the three packaged units (see `reliability::matrix3`): NULL and freed
//! handles and every call the Co-Simulation state machine forbids are `fmi3Error` with the
//! problem logged (nothing logged without a valid instance), and a closed loop stepped between
//! the cells is bit-identical to an undisturbed one.

use reliability::matrix3;

#[test]
fn fmi3_state_matrix() {
    let m = matrix3::run();
    let mut tested = 0;
    let mut failed = Vec::new();
    for row in &m.rows {
        for cell in row.cells.iter().filter(|c| c.tested()) {
            tested += 1;
            if !cell.pass {
                failed.push(format!(
                    "{} {} in {:?} (freed: {}, rule {:?}): got {}, logged {:?}",
                    row.unit, row.func, cell.state, cell.freed, cell.rule, cell.got, cell.message
                ));
            }
        }
    }
    println!("{tested} cells, bystander {} steps", m.bystander_steps);
    assert!(
        failed.is_empty(),
        "{} failed cells:\n{}",
        failed.len(),
        failed.join("\n")
    );
    // Every function with an instance, both units, NULL and freed at least.
    assert!(m.rows.len() >= 3 * 70, "{} rows", m.rows.len());
    assert!(tested >= 2 * m.rows.len(), "{tested}");
    assert!(m.bystander_errors.is_empty(), "{:?}", m.bystander_errors);
    assert!(m.bystander_equal, "the bystander was disturbed");
}

/// The matrix calls every FMI 3 function with an instance that the glue exports: a function
/// added to the glue without a row here fails.
#[test]
fn matrix_covers_every_exported_function_with_an_instance() {
    let names = matrix3::function_names();
    let without_instance = [
        "fmi3GetVersion",
        "fmi3InstantiateModelExchange",
        "fmi3InstantiateCoSimulation",
        "fmi3InstantiateScheduledExecution",
        "fmi3FreeInstance",
    ];
    for f in fmi_glue::fmi3::EXPORTED_FUNCTIONS {
        if !without_instance.contains(f) {
            assert!(names.contains(f), "{f} has no row in the FMI 3 matrix");
        }
    }
    assert_eq!(
        names.len() + without_instance.len(),
        fmi_glue::fmi3::EXPORTED_FUNCTIONS.len()
    );
}
