//! The harness's view of the ABI agrees with the glue's one list of exported functions per FMI
//! version: the FMI 2 misuse suite drives every function that takes an instance, the FMI 3
//! master resolves only exported names, and both units export every name of both lists.

use std::collections::BTreeSet;

use reliability::abi;
use reliability::abi3;
use reliability::misuse::Func;

#[test]
fn fmi2_misuse_suite_covers_every_exported_function() {
    let mut harness: BTreeSet<String> = Func::ALL.iter().map(|f| f.name()).collect();
    // The functions the suite exercises separately (no instance, or freeing it).
    for f in [
        "fmi2GetTypesPlatform",
        "fmi2GetVersion",
        "fmi2Instantiate",
        "fmi2FreeInstance",
    ] {
        harness.insert(f.to_string());
    }
    let glue: BTreeSet<String> = fmi_glue::fmi2::EXPORTED_FUNCTIONS
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(harness, glue);
    // Loading resolves every one of them (Unit::load fails on a missing symbol).
    for u in abi::all_units() {
        assert!(!u.guid.as_bytes().is_empty(), "{}", u.id);
    }
}

#[test]
fn fmi3_master_resolves_exported_functions_and_the_units_export_all_of_them() {
    let glue: BTreeSet<&str> = fmi_glue::fmi3::EXPORTED_FUNCTIONS.iter().copied().collect();
    for u in abi3::all_units() {
        for name in &u.resolved {
            assert!(
                glue.contains(name),
                "{} resolves {name}, not in the list",
                u.id
            );
        }
        let missing: Vec<&&str> = glue.iter().filter(|n| !u.exports(n)).collect();
        assert!(missing.is_empty(), "{} does not export {missing:?}", u.id);
        // And nothing FMI 2 leaks into the FMI 3 list.
        assert!(glue.iter().all(|n| n.starts_with("fmi3")));
    }
}
