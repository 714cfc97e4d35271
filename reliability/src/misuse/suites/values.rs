//! Bad values: variables set when they may no longer change, non-finite and out-of-range values,
//! values only caught at initialization, the pitch singularity.

use std::ffi::c_int;

use crate::abi::{self, Unit, ERROR, OK};
use crate::misuse::record::Recorder;
use crate::misuse::states::{in_state, St};

pub(super) fn values(rec: &mut Recorder, u: &Unit) {
    let plant = u.id == abi::PLANT;
    let (input, output, param) = if plant {
        ("thrust", "x", "mass")
    } else {
        ("x", "thrust", "k_p_along")
    };
    for st in [St::Instantiated, St::StepComplete] {
        let i = in_state(u, st);
        let s = i.set_real(&[u.vr(output)], &[1.0]);
        let when = if st == St::Instantiated {
            "before initialization"
        } else {
            "after initialization"
        };
        rec.status(u, &format!("set output `{output}` {when}"), &format!("fmi2SetReal(c, [{output}], [1])"), ERROR, s, &[&i.log], &format!("variable \"{output}\" (causality output, variability continuous, initial calculated) cannot be set {when}"));
    }
    let i = in_state(u, St::StepComplete);
    let s = i.set_real(&[u.vr(param)], &[1.0]);
    rec.status(u, &format!("set fixed parameter `{param}` after initialization"), &format!("fmi2SetReal(c, [{param}], [1])"), ERROR, s, &[&i.log], &format!("variable \"{param}\" (causality parameter, variability fixed, initial exact) cannot be set after initialization"));
    if plant {
        let i = in_state(u, St::StepComplete);
        let s = i.set_real(&[u.vr("theta0")], &[0.1]);
        rec.status(
            u,
            "set initial state `theta0` after initialization",
            "fmi2SetReal(c, [theta0], [0.1])",
            ERROR,
            s,
            &[&i.log],
            "cannot be set after initialization",
        );
    } else {
        let i = in_state(u, St::StepComplete);
        let s = i.set_integer(&[u.vr("law")], &[2]);
        rec.status(u, "set fixed parameter `law` after initialization", "fmi2SetInteger(c, [law], [2])", ERROR, s, &[&i.log], "variable \"law\" (causality parameter, variability fixed, initial exact) cannot be set after initialization");
        let i = in_state(u, St::StepComplete);
        let s = i.set_string(&[u.vr("waypoints")], &["0,0,5;100,0,5"]);
        rec.status(u, "set fixed parameter `waypoints` after initialization", "fmi2SetString(c, [waypoints], [\"0,0,5;100,0,5\"])", ERROR, s, &[&i.log], "variable \"waypoints\" (causality parameter, variability fixed, initial exact) cannot be set after initialization");
    }
    // Non-finite values.
    for (what, v) in [
        ("NaN", f64::NAN),
        ("+inf", f64::INFINITY),
        ("-inf", f64::NEG_INFINITY),
    ] {
        let i = in_state(u, St::StepComplete);
        let s = i.set_real(&[u.vr(input)], &[v]);
        let needle = if plant {
            "input `thrust` must be finite".to_string()
        } else {
            format!("value must be finite, got {v}")
        };
        rec.status(
            u,
            &format!("{what} input `{input}`"),
            &format!("fmi2SetReal(c, [{input}], [{what}])"),
            ERROR,
            s,
            &[&i.log],
            &needle,
        );
        let i = in_state(u, St::Instantiated);
        let s = i.set_real(&[u.vr(param)], &[v]);
        rec.status(
            u,
            &format!("{what} parameter `{param}`"),
            &format!("fmi2SetReal(c, [{param}], [{what}])"),
            ERROR,
            s,
            &[&i.log],
            "must be finite",
        );
    }
    // A NaN after valid values in the same call: an error, and the instance is in Error.
    let i = in_state(u, St::StepComplete);
    let s = i.set_real(&[u.vr(input), u.vr(input)], &[1.0, f64::NAN]);
    rec.status(
        u,
        "NaN after a valid value in one call",
        &format!("fmi2SetReal(c, [{input}, {input}], [1, NaN])"),
        ERROR,
        s,
        &[&i.log],
        "must be finite",
    );
    if plant {
        for (what, v, needle) in [
            ("zero", 0.0, "`step` must be at least 0.000001 s, got 0"),
            (
                "negative",
                -0.02,
                "`step` must be at least 0.000001 s, got -0.02",
            ),
            (
                "below its min (1e-300)",
                1e-300,
                "`step` must be at least 0.000001 s, got 0.000",
            ),
        ] {
            let i = in_state(u, St::Instantiated);
            let s = i.set_real(&[u.vr("step")], &[v]);
            rec.status(
                u,
                &format!("internal `step` {what}"),
                &format!("fmi2SetReal(c, [step], [{v:e}])"),
                ERROR,
                s,
                &[&i.log],
                needle,
            );
        }
        let i = in_state(u, St::Instantiated);
        assert_eq!(i.set_real(&[u.vr("mass")], &[-30.0]), OK);
        assert_eq!(i.setup(0.0, None).max(i.enter()), OK);
        rec.status(
            u,
            "negative mass (caught at initialization)",
            "fmi2SetReal(mass, -30); fmi2ExitInitializationMode",
            ERROR,
            i.exit(),
            &[&i.log],
            "mass",
        );
        let i = in_state(u, St::Instantiated);
        // 1.5707 rad (89.9945 deg), as a master would type it: not the exact constant.
        #[allow(clippy::approx_constant)]
        let theta0 = 1.5707;
        assert_eq!(i.set_real(&[u.vr("theta0")], &[theta0]), OK);
        assert_eq!(i.setup(0.0, None).max(i.enter()), OK);
        rec.status(
            u,
            "initial pitch theta0 = 1.5707 (89.99 deg)",
            "fmi2SetReal(theta0, 1.5707); fmi2ExitInitializationMode",
            ERROR,
            i.exit(),
            &[&i.log],
            "singularity of the Euler-angle kinematics",
        );
    } else {
        // 1..=N are the laws (N from the `law` range the unit declares); these are outside.
        for v in [0, law_max(u) + 1, -1, c_int::MAX] {
            let i = in_state(u, St::Instantiated);
            let s = i.set_integer(&[u.vr("law")], &[v]);
            rec.status(
                u,
                &format!("`law` = {v}"),
                &format!("fmi2SetInteger(c, [law], [{v}])"),
                ERROR,
                s,
                &[&i.log],
                "`law` must be one of",
            );
        }
        let i = in_state(u, St::Instantiated);
        assert_eq!(i.set_real(&[u.vr("cruise_speed")], &[-1.0]), OK);
        assert_eq!(i.setup(0.0, None).max(i.enter()), OK);
        rec.status(
            u,
            "negative cruise speed (caught at initialization)",
            "fmi2SetReal(cruise_speed, -1); fmi2ExitInitializationMode",
            ERROR,
            i.exit(),
            &[&i.log],
            "fmi2ExitInitializationMode: ",
        );
        let i = in_state(u, St::StepComplete);
        assert_eq!(
            i.set_real(&[u.vr("theta")], &[std::f64::consts::FRAC_PI_2]),
            OK
        );
        let (s, _) = i.outputs();
        rec.status(
            u,
            "measured pitch at 90 deg, outputs read",
            "fmi2SetReal(theta, pi/2); fmi2GetReal(outputs)",
            ERROR,
            s,
            &[&i.log],
            "singularity",
        );
    }
}

/// The highest law number the unit declares (`max` of its `law` variable).
fn law_max(u: &Unit) -> c_int {
    u.var("law")
        .max
        .as_deref()
        .and_then(|m| m.parse().ok())
        .expect("the controller declares the range of `law`")
}
