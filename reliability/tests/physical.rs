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

/// The same scenarios through the FMI 3 archives end the same way as through FMI 2: the same
/// number of OK steps, the same status where they stop, the same logged reason (the FMI 3
/// function name where the message carries one).
#[test]
fn fmi3_physical_faults_end_as_in_fmi2() {
    use reliability::master::Version;
    let fmi2 = reliability::physical::run_version(Version::Fmi2);
    let fmi3 = reliability::physical::run_version(Version::Fmi3);
    assert_eq!(fmi2.len(), fmi3.len());
    let bad: Vec<_> = fmi3.iter().filter(|o| !o.pass).collect();
    assert!(bad.is_empty(), "{bad:#?}");
    for (a, b) in fmi2.iter().zip(&fmi3) {
        assert_eq!(
            (a.ok_steps, a.last, &a.at),
            (b.ok_steps, b.last, &b.at),
            "{}",
            a.name
        );
        assert_eq!(
            a.message
                .replace("fmi2GetReal", "fmi3GetFloat64")
                .replace("fmi2", "fmi3"),
            b.message,
            "{}: {} vs {}",
            a.name,
            a.message,
            b.message
        );
    }
}
