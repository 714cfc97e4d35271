//! Physical faults through the C ABI (see `reliability::physical`): singular pitch, envelope,
//! unstable parameters, absurd magnitudes. Never a non-finite output after `fmi2OK`; a clear
//! `fmi2Discard`/`fmi2Error` with a logged reason where the physics cannot go on.

#[test]
fn physical_faults_are_discards_or_errors_with_a_reason() {
    let outcomes = reliability::physical::run();
    for o in &outcomes {
        println!(
            "{:<55} {:>6} OK steps, then {} at {}: {}",
            o.name,
            o.ok_steps,
            reliability::abi::status_name(o.last),
            o.at,
            o.message
        );
    }
    let bad: Vec<_> = outcomes.iter().filter(|o| !o.pass).collect();
    assert!(bad.is_empty(), "{bad:#?}");
}
