//! The named coefficient groups are one partition of the hydrodynamic coefficients, in the
//! parameter table's order, so a coefficient added to the table lands in exactly one group.

use model::vehicle::{
    parameter_index, COEFFICIENT_SETS, HYDRODYNAMIC_COEFFICIENTS, TIED_COEFFICIENTS,
};
use model::PARAMETERS;

fn set(name: &str) -> &'static [&'static str] {
    COEFFICIENT_SETS
        .iter()
        .find(|(n, _)| *n == name)
        .unwrap_or_else(|| panic!("no set {name}"))
        .1
}

#[test]
fn the_groups_partition_the_hydrodynamic_coefficients_in_table_order() {
    let mut joined: Vec<&str> = ["added_mass", "damping", "lift", "control"]
        .iter()
        .flat_map(|g| set(g).iter().copied())
        .collect();
    assert_eq!(joined, set("hydrodynamic"));
    assert_eq!(joined, HYDRODYNAMIC_COEFFICIENTS);
    let indices: Vec<usize> = joined
        .iter()
        .map(|n| parameter_index(n).unwrap_or_else(|| panic!("{n} is not a parameter")))
        .collect();
    assert!(
        indices.windows(2).all(|w| w[0] < w[1]),
        "not in table order: {joined:?}"
    );
    joined.sort_unstable();
    joined.dedup();
    assert_eq!(
        joined.len(),
        HYDRODYNAMIC_COEFFICIENTS.len(),
        "a coefficient in two groups"
    );
}

#[test]
fn tied_pairs_are_added_masses() {
    for (a, b) in TIED_COEFFICIENTS {
        assert!(
            set("added_mass").contains(a) && set("added_mass").contains(b),
            "{a}, {b}"
        );
    }
}

/// A coefficient added to the table in SNAME notation (`X_…` … `N_…`) must join a group, or
/// the studies, the model-error patterns and law 4 would silently leave it out. The propeller's
/// `X_prop` and `K_prop` are measured, not hydrodynamic.
#[test]
fn every_sname_coefficient_is_in_a_group() {
    for p in PARAMETERS.iter() {
        let sname = matches!(p.name.split_once('_'), Some((f, _)) if ["X", "Y", "Z", "K", "M", "N"].contains(&f));
        if sname && !["X_prop", "K_prop"].contains(&p.name) {
            assert!(
                HYDRODYNAMIC_COEFFICIENTS.contains(&p.name),
                "{} is in no coefficient group (model/src/vehicle/mod.rs)",
                p.name
            );
        }
    }
}
