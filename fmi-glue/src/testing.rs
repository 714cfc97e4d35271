//! Checks a unit's own tests share: written once here, called by each FMU crate with its model
//! and its rows (the `testing` feature, which the FMU crates enable for their tests only).
#![allow(clippy::panic, clippy::expect_used)] // test assertions: a failure is the finding

use crate::{CoSimModel, ValueReference};

/// Each of `variables` (settable Real variables of `M`: value reference and name) reaches its
/// own place: on a new instance, setting one to a new value changes that variable and no other
/// of the list, and the serialized FMU state carries it. `restored(set, restored, name)` may
/// compare more of an instance and the one deserialized from its state.
pub fn assert_each_real_sets_only_itself<M: CoSimModel>(
    variables: &[(ValueReference, &str)],
    restored: impl Fn(&M, &M, &str),
) {
    let all = |m: &M| -> Vec<f64> {
        variables
            .iter()
            .map(|&(vr, name)| m.get_real(vr).unwrap_or_else(|e| panic!("get {name}: {e}")))
            .collect()
    };
    for (k, &(vr, name)) in variables.iter().enumerate() {
        let mut m = M::new();
        let before = all(&m);
        let v = before[k] + 0.25 + k as f64;
        m.set_real(vr, v)
            .unwrap_or_else(|e| panic!("set {name}: {e}"));
        let after = all(&m);
        for (j, (a, b)) in before.iter().zip(&after).enumerate() {
            let expect = if j == k { v } else { *a };
            assert_eq!(*b, expect, "set {name} changed {}", variables[j].1);
        }
        let state = m.serialize_state().expect("the state serializes");
        let w = M::deserialize_state(&state).expect("the state deserializes");
        assert_eq!(all(&w), after, "{name}: the FMU state does not carry it");
        restored(&m, &w, name);
    }
}
