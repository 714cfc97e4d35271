//! The sensor unit's own value checks.

use crate::abi::{self, Unit, ERROR, OK};
use crate::misuse::record::Recorder;
use crate::misuse::states::{in_state, St};

/// The sensor unit's own value checks: outputs are not settable, inputs and parameters are
/// checked (named in the message), a step past too many sample instants is discarded.
pub(super) fn sensor_values(rec: &mut Recorder, u: &Unit) {
    let i = in_state(u, St::Instantiated);
    let s = i.set_real(&[u.vr("measured_x")], &[1.0]);
    rec.status(
        u,
        "set an output (measured_x)",
        "fmi2SetReal(c, [measured_x], [1.0])",
        ERROR,
        s,
        &[&i.log],
        "variable \"measured_x\" (causality output",
    );
    for (case, name, value, needle) in [
        ("NaN input", "z", f64::NAN, "must be finite"),
        ("dropout probability 1.5", "u_dropout", 1.5, "`u_dropout`"),
        (
            "negative white-noise sigma",
            "psi_white",
            -0.1,
            "`psi_white`",
        ),
        ("latency of an hour", "x_latency", 3600.0, "`x_latency`"),
    ] {
        let i = in_state(u, St::Instantiated);
        let s = i.set_real(&[u.vr(name)], &[value]);
        rec.status(
            u,
            case,
            &format!("fmi2SetReal(c, [{name}], [{value}])"),
            ERROR,
            s,
            &[&i.log],
            needle,
        );
    }
    let i = in_state(u, St::Instantiated);
    let s = i.set_integer(&[u.vr("preset")], &[7]);
    rec.status(
        u,
        "unknown preset 7",
        "fmi2SetInteger(c, [preset], [7])",
        ERROR,
        s,
        &[&i.log],
        "`preset`",
    );
    let i = in_state(u, St::Instantiated);
    assert_eq!(i.set_integer(&[u.vr("preset")], &[2]), OK);
    assert_eq!(i.initialize(), OK);
    let s = i.do_step(0.0, 1e9);
    rec.status(
        u,
        "step past 5e10 sample instants (REMUS preset, 1e9 s)",
        "fmi2DoStep(c, 0, 1e9, F)",
        abi::DISCARD,
        s,
        &[&i.log],
        "sample instants",
    );
}
