//! Physical faults: the pitch singularity, a vehicle driven outside its envelope, unstable
//! parameter sets, absurd magnitudes. The rule for every run: after every `fmi2OK` step every
//! output is read and must be finite; a step that cannot be computed returns `fmi2Discard` (or
//! `fmi2Error`) and logs the reason; a refused parameter set fails initialization with a message.

use std::ffi::c_int;

use crate::abi::{DISCARD, ERROR, OK};
use crate::master::{Master, Version};

/// How a scenario ended.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Scenario.
    pub name: String,
    /// What the inputs/parameters were.
    pub setup: String,
    /// What the standard and the model require.
    pub expected: String,
    /// Steps completed with `fmi2OK`.
    pub ok_steps: usize,
    /// The status that ended the run (`fmi2OK` if it ran to the end).
    pub last: c_int,
    /// Where (`init` or the time of the failed step).
    pub at: String,
    /// The reason logged (or a summary of the end state).
    pub message: String,
    /// Every `fmi2OK` step had finite outputs, every non-OK status had a logged reason.
    pub rule_kept: bool,
    /// The outcome is the expected one.
    pub pass: bool,
}

/// What a scenario must end with.
#[derive(Clone, Copy, Debug)]
pub enum Expect {
    /// `fmi2ExitInitializationMode` returns `fmi2Error` with this text in the log.
    InitError(&'static str),
    /// A step returns `fmi2Discard` with this text in the log, within the run.
    Discard(&'static str),
    /// A step returns `fmi2Discard` with one of these texts in the log: a run that blows up
    /// exponentially, where which check meets the blow-up first (a non-finite state or the
    /// pitch singularity) depends on the last bits of the arithmetic.
    DiscardOneOf(&'static [&'static str]),
    /// Every step `fmi2OK` (finite outputs).
    AllOk,
    /// Either all `fmi2OK` or a `fmi2Discard` with a logged reason (a physically meaningless but
    /// well-defined run, e.g. the vehicle flying above the surface of a model without one).
    OkOrDiscard,
}

impl Expect {
    fn describe(self) -> String {
        match self {
            Expect::InitError(n) => format!("init fmi2Error: \"{n}\""),
            Expect::Discard(n) => format!("fmi2Discard: \"{n}\""),
            Expect::DiscardOneOf(n) => format!("fmi2Discard: \"{}\"", n.join("\" or \"")),
            Expect::AllOk => "fmi2OK, finite outputs".into(),
            Expect::OkOrDiscard => {
                "fmi2OK with finite outputs, or fmi2Discard with a reason".into()
            }
        }
    }
}

fn reason(i: &dyn Master) -> String {
    i.records()
        .into_iter()
        .rev()
        .find(|r| r.status >= DISCARD)
        .map(|r| r.message)
        .unwrap_or_default()
}

/// Run the plant alone: parameters (name, value) before initialization, constant inputs, `steps`
/// steps of `h`.
pub fn plant_run(
    v: Version,
    name: &str,
    params: &[(&str, f64)],
    inputs: &[(&str, f64)],
    steps: usize,
    h: f64,
    expect: Expect,
) -> Outcome {
    let i = v.instantiate(true, name);
    let i = &*i;
    let mut setup: Vec<String> = params.iter().map(|(n, v)| format!("{n} = {v}")).collect();
    for (n, v) in params {
        assert_eq!(i.set_real(&[i.vr(n)], &[*v]), OK, "{n}: {}", reason(i));
    }
    setup.extend(inputs.iter().map(|(n, v)| format!("{n} = {v}")));
    setup.push(format!("{steps} steps of {h} s"));
    let init = i.initialize();
    let mut out = Outcome {
        name: name.into(),
        setup: setup.join(", "),
        expected: expect.describe(),
        ok_steps: 0,
        last: init,
        at: "init".into(),
        message: String::new(),
        rule_kept: true,
        pass: false,
    };
    if init != OK {
        out.message = reason(i);
        out.rule_kept = !out.message.is_empty();
        out.pass =
            matches!(expect, Expect::InitError(n) if init == ERROR && out.message.contains(n));
        return out;
    }
    for (n, v) in inputs {
        assert_eq!(i.set_real(&[i.vr(n)], &[*v]), OK);
    }
    let mut t = 0.0;
    for _ in 0..steps {
        let s = i.do_step(t, h);
        if s != OK {
            out.last = s;
            out.at = format!("t = {t:.2} s");
            out.message = reason(i);
            // After a discard the outputs are those of the last good step: still finite.
            let (so, x) = i.outputs();
            out.rule_kept &= (s == DISCARD || s == ERROR)
                && !out.message.is_empty()
                && (so != OK || x.iter().all(|v| v.is_finite()));
            if s == DISCARD {
                let (sr, last_t) = i.last_successful_time();
                out.rule_kept &= sr == OK && (last_t - t).abs() < 1e-9;
            }
            break;
        }
        t += h;
        out.ok_steps += 1;
        let (so, x) = i.outputs();
        if so != OK || !x.iter().all(|v| v.is_finite()) {
            out.rule_kept = false;
            out.last = so;
            out.at = format!("t = {t:.2} s");
            out.message = format!("fmi2OK step with outputs {x:?}");
            break;
        }
    }
    if out.last == OK {
        out.at = format!("end, t = {t:.0} s");
        let (_, x) = i.outputs();
        out.message = format!(
            "end state: depth {:.1} m, theta {:.1} deg, u {:.2} m/s",
            x[2],
            x[4].to_degrees(),
            x[6]
        );
    }
    out.pass = out.rule_kept
        && match expect {
            Expect::InitError(_) => false,
            Expect::Discard(n) => out.last == DISCARD && out.message.contains(n),
            Expect::DiscardOneOf(n) => {
                out.last == DISCARD && n.iter().any(|n| out.message.contains(n))
            }
            Expect::AllOk => out.last == OK,
            Expect::OkOrDiscard => out.last == OK || out.last == DISCARD,
        };
    out
}

/// The plant and the controller in closed loop for `steps` steps of 0.02 s; `plant_params` and
/// `controller_reals` are set before initialization. After every OK step of both, every output
/// of both is read and must be finite.
pub fn closed_loop_run(
    v: Version,
    name: &str,
    plant_params: &[(&str, f64)],
    controller_reals: &[(&str, f64)],
    steps: usize,
    expect: Expect,
) -> Outcome {
    let pi = v.instantiate(true, &format!("{name}-plant"));
    let ci = v.instantiate(false, &format!("{name}-controller"));
    let (pi, ci) = (&*pi, &*ci);
    for (n, v) in plant_params {
        assert_eq!(pi.set_real(&[pi.vr(n)], &[*v]), OK);
    }
    for (n, v) in controller_reals {
        assert_eq!(ci.set_real(&[ci.vr(n)], &[*v]), OK);
    }
    let mut setup: Vec<String> = plant_params
        .iter()
        .map(|(n, v)| format!("plant {n} = {v}"))
        .chain(
            controller_reals
                .iter()
                .map(|(n, v)| format!("controller {n} = {v}")),
        )
        .collect();
    setup.push(format!("closed loop, {steps} steps of 0.02 s"));
    let mut out = Outcome {
        name: name.into(),
        setup: setup.join(", "),
        expected: expect.describe(),
        ok_steps: 0,
        last: OK,
        at: String::new(),
        message: String::new(),
        rule_kept: true,
        pass: false,
    };
    for i in [pi, ci] {
        let s = i.initialize();
        if s != OK {
            out.last = s;
            out.at = format!("init ({})", i.id());
            out.message = reason(i);
            out.rule_kept = !out.message.is_empty();
            out.pass =
                matches!(expect, Expect::InitError(n) if s == ERROR && out.message.contains(n));
            return out;
        }
    }
    let states: Vec<u32> = (1..=12).collect();
    let cmd = [ci.vr("thrust"), ci.vr("stern_plane"), ci.vr("rudder")];
    let act = [pi.vr("thrust"), pi.vr("stern_plane"), pi.vr("rudder")];
    let mut t = 0.0;
    'run: for _ in 0..steps {
        let (_, x) = pi.outputs();
        assert_eq!(ci.set_real(&states, &x), OK);
        let (s, u) = ci.get_real(&cmd);
        let fail = |s: c_int, who: &dyn Master, out: &mut Outcome| {
            out.last = s;
            out.at = format!("t = {t:.2} s ({})", who.id());
            out.message = reason(who);
            out.rule_kept &= (s == DISCARD || s == ERROR) && !out.message.is_empty();
        };
        if s != OK {
            fail(s, ci, &mut out);
            break;
        }
        assert_eq!(pi.set_real(&act, &u), OK);
        for i in [pi, ci] {
            let s = i.do_step(t, 0.02);
            if s != OK {
                fail(s, i, &mut out);
                break 'run;
            }
        }
        t += 0.02;
        out.ok_steps += 1;
        for i in [pi, ci] {
            let (so, y) = i.outputs();
            if so == OK && !y.iter().all(|v| v.is_finite()) {
                out.rule_kept = false;
                out.last = so;
                out.message = format!("fmi2OK with non-finite outputs {y:?}");
                break 'run;
            }
        }
    }
    if out.last == OK {
        out.at = format!("end, t = {t:.0} s");
        let (_, x) = pi.outputs();
        out.message = format!(
            "end state: depth {:.1} m, theta {:.1} deg, u {:.2} m/s",
            x[2],
            x[4].to_degrees(),
            x[6]
        );
    }
    out.pass = out.rule_kept
        && match expect {
            Expect::InitError(_) => false,
            Expect::Discard(n) => out.last == DISCARD && out.message.contains(n),
            Expect::DiscardOneOf(n) => {
                out.last == DISCARD && n.iter().any(|n| out.message.contains(n))
            }
            Expect::AllOk => out.last == OK,
            Expect::OkOrDiscard => out.last == OK || out.last == DISCARD,
        };
    out
}

/// The controller alone with one measured state held (inputs by index 0..12).
pub fn controller_held(v: Version, name: &str, state: [f64; 12], expect_needle: &str) -> Outcome {
    let i = v.instantiate(false, name);
    let i = &*i;
    assert_eq!(i.initialize(), OK);
    let inputs: Vec<u32> = (1..=12).collect();
    assert_eq!(i.set_real(&inputs, &state), OK);
    let (sg, y) = i.outputs();
    let message = reason(i);
    let s = i.do_step(0.0, 0.02);
    let rule_kept = (sg == OK && y.iter().all(|v| v.is_finite()) && s == OK)
        || (sg == ERROR && !message.is_empty());
    let pass = rule_kept
        && if expect_needle.is_empty() {
            sg == OK && s == OK
        } else {
            sg == ERROR && message.contains(expect_needle)
        };
    Outcome {
        name: name.into(),
        setup: format!("measured state {state:?}"),
        expected: if expect_needle.is_empty() {
            "fmi2OK, finite command".into()
        } else {
            format!("fmi2GetReal fmi2Error: \"{expect_needle}\"")
        },
        ok_steps: usize::from(s == OK),
        last: if sg != OK { sg } else { s },
        at: "t = 0".into(),
        message: if message.is_empty() {
            format!("command {:?}", &y[..3])
        } else {
            message
        },
        rule_kept,
        pass,
    }
}

fn flipped_damping(v: Version) -> Vec<(&'static str, f64)> {
    let i = v.instantiate(true, "read-defaults");
    // Values can be read from initialization mode on.
    assert_eq!(i.enter(), OK);
    [
        "X_uu", "Y_vv", "Y_rr", "Z_ww", "Z_qq", "K_pp", "M_ww", "M_qq", "N_vv", "N_rr",
    ]
    .into_iter()
    .map(|n| {
        let (_, x) = i.get_real(&[i.vr(n)]);
        (n, -x[0])
    })
    .collect()
}

/// Every scenario, FMI 2.
pub fn run() -> Vec<Outcome> {
    run_version(Version::Fmi2)
}

/// Every scenario through the units of FMI version `version`.
pub fn run_version(version: Version) -> Vec<Outcome> {
    let mut v = vec![
        #[allow(clippy::approx_constant)]
        plant_run(
            version,
            "initial pitch 89.99 deg",
            &[("theta0", 1.5707)],
            &[],
            10,
            0.02,
            Expect::InitError("singularity of the Euler-angle kinematics"),
        ),
        plant_run(
            version,
            "pitching up into 90 deg",
            &[("theta0", 1.5), ("q0", 1.0), ("u0", 1.0)],
            &[],
            100,
            0.02,
            Expect::Discard("singularity"),
        ),
        plant_run(
            version,
            "fast pitch-over across 90 deg in one step",
            &[("theta0", 1.4), ("q0", 10.0), ("u0", 1.0)],
            &[],
            100,
            0.02,
            Expect::Discard("singularity"),
        ),
        plant_run(
            version,
            "nose-down pitch-over across -90 deg",
            &[("theta0", -1.4), ("q0", -10.0), ("u0", 1.0)],
            &[],
            100,
            0.02,
            Expect::Discard("singularity"),
        ),
        plant_run(
            version,
            "fins saturated nose-down and to port for 10 min",
            &[("u0", 1.5)],
            &[("thrust", 10.0), ("stern_plane", 0.4), ("rudder", 0.4)],
            30_000,
            0.02,
            Expect::OkOrDiscard,
        ),
        plant_run(
            version,
            "stern plane saturated nose-up for 10 min",
            &[("u0", 1.5)],
            &[("thrust", 10.0), ("stern_plane", -0.4)],
            30_000,
            0.02,
            Expect::OkOrDiscard,
        ),
        plant_run(
            version,
            "thrust reversed to -50 N for 10 min",
            &[("u0", 1.5)],
            &[("thrust", -50.0)],
            30_000,
            0.02,
            Expect::OkOrDiscard,
        ),
        plant_run(
            version,
            "thrust reversed, one 600 s communication step",
            &[("u0", 1.5)],
            &[("thrust", -50.0)],
            1,
            600.0,
            Expect::OkOrDiscard,
        ),
        plant_run(
            version,
            "thrust 1e200 N",
            &[("u0", 1.5)],
            &[("thrust", 1e200)],
            100,
            0.02,
            Expect::Discard("diverged"),
        ),
        plant_run(
            version,
            "current 1e150 m/s",
            &[],
            &[("current_north", 1e150)],
            100,
            0.02,
            Expect::Discard("diverged"),
        ),
        plant_run(
            version,
            "initial surge 1e160 m/s",
            &[("u0", 1e160)],
            &[],
            100,
            0.02,
            // Its drag overflows already in the initial right-hand side.
            Expect::InitError("overflowed"),
        ),
    ];
    let mut neg = flipped_damping(version);
    v.push(plant_run(
        version,
        "negative damping (every quadratic drag sign-flipped)",
        &neg,
        &[("thrust", 10.0)],
        30_000,
        0.02,
        Expect::Discard("singularity"),
    ));
    neg.truncate(1);
    v.push(plant_run(
        version,
        "negative surge damping only (X_uu > 0)",
        &neg,
        &[("thrust", 10.0)],
        30_000,
        0.02,
        // After 16.5 s the surge speed is ~1e17 m/s and the pitch ~1e7 rad: a thrust one ULP
        // different ends it one step earlier or later, at the singularity or non-finite.
        Expect::DiscardOneOf(&["singularity", "diverged"]),
    ));
    v.push(plant_run(
        version,
        "zero inertia I_yy",
        &[("I_yy", 0.0)],
        &[],
        10,
        0.02,
        Expect::InitError("I_yy"),
    ));
    v.push(plant_run(
        version,
        "added mass making M indefinite (X_udot = +100)",
        &[("X_udot", 100.0)],
        &[],
        10,
        0.02,
        Expect::InitError("not positive definite"),
    ));
    v.push(closed_loop_run(
        version,
        "closed loop, plant with negative surge damping",
        &flipped_damping(version)[..1],
        &[],
        20_000,
        Expect::OkOrDiscard,
    ));
    v.push(closed_loop_run(
        version,
        "controller model error -0.9 (out of its range)",
        &[],
        &[("model_error", -0.9)],
        10,
        Expect::InitError("`model_error`"),
    ));
    v.push(closed_loop_run(
        version,
        "closed loop, controller model 50 % light",
        &[],
        &[("model_error", -0.5)],
        20_000,
        Expect::OkOrDiscard,
    ));
    v.push(closed_loop_run(
        version,
        "closed loop, start pitched at 80 deg",
        &[("theta0", 1.4)],
        &[],
        20_000,
        Expect::OkOrDiscard,
    ));
    let mut s = [0.0; 12];
    s[2] = 5.0;
    s[6] = 1.5;
    s[4] = std::f64::consts::FRAC_PI_2;
    v.push(controller_held(
        version,
        "controller: measured pitch 90 deg",
        s,
        "singularity",
    ));
    s[4] = 0.0;
    s[0] = 1e300;
    v.push(controller_held(
        version,
        "controller: measured position 1e300 m",
        s,
        "",
    ));
    s[0] = 0.0;
    s[6] = 1e150;
    v.push(controller_held(
        version,
        "controller: measured surge 1e150 m/s",
        s,
        "B_a is singular",
    ));
    v
}
