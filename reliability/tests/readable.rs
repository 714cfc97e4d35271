//! Every variable of both units can be read, FMI 2 and FMI 3, Co-Simulation and (plant) Model
//! Exchange, in every state in which the standard allows a get: OK and finite, one call per
//! variable so that a failure names it. In Initialization Mode the values are those computed
//! from the current start values and parameters, equal to the values right after
//! initialization; where a get is not allowed, the message names the variable, the state and
//! the states the standard allows.

use std::collections::BTreeMap;
use std::ffi::CString;
use std::ptr;

use reliability::abi::{self, Instance, VarType, MODEL_EXCHANGE, OK};
use reliability::abi3;
use reliability::misuse::{in_state, St};

/// The Real values by name (other types are only checked to be readable).
type Reals = BTreeMap<String, f64>;

fn read_all2(i: &Instance, state: &str) -> Reals {
    let mut reals = Reals::new();
    for v in &i.unit.vars {
        let r = [v.vr];
        let (status, real) = match v.ty {
            VarType::Real => {
                let (s, x) = i.get_real(&r);
                (s, Some(x[0]))
            }
            VarType::Integer => (i.get_integer(&r).0, None),
            VarType::Boolean => (i.get_boolean(&r).0, None),
            VarType::String => (i.get_string(&r).0, None),
        };
        assert_eq!(
            status,
            OK,
            "FMI 2 {} in {state}: {} not readable: {:?}",
            i.unit.id,
            v.name,
            i.messages()
        );
        if let Some(x) = real {
            assert!(
                x.is_finite(),
                "FMI 2 {} in {state}: {} = {x}",
                i.unit.id,
                v.name
            );
            reals.insert(v.name.clone(), x);
        }
    }
    reals
}

fn read_all3(i: &abi3::Instance, state: &str) -> Reals {
    let mut reals = Reals::new();
    for v in &i.unit.vars {
        let r = [v.vr];
        let (status, real) = match v.ty {
            VarType::Real => {
                let (s, x) = i.get_float64(&r);
                (s, Some(x[0]))
            }
            VarType::Integer => (i.get_int32(&r).0, None),
            VarType::Boolean => (i.get_boolean(&r).0, None),
            VarType::String => (i.get_string(&r).0, None),
        };
        assert_eq!(
            status,
            abi3::OK,
            "FMI 3 {} in {state}: {} not readable: {:?}",
            i.unit.id,
            v.name,
            i.messages()
        );
        if let Some(x) = real {
            assert!(
                x.is_finite(),
                "FMI 3 {} in {state}: {} = {x}",
                i.unit.id,
                v.name
            );
            reals.insert(v.name.clone(), x);
        }
    }
    reals
}

/// Values read in Initialization Mode are the ones the unit has right after it.
fn assert_same(before: &Reals, after: &Reals, what: &str) {
    for (name, x) in before {
        assert_eq!(
            x.to_bits(),
            after[name].to_bits(),
            "{what}: {name} is {x} in Initialization Mode, {} after it",
            after[name]
        );
    }
}

fn me_instance2(u: &'static abi::Unit) -> Instance<'static> {
    let log = abi::Log::new();
    let name = CString::new("readable-me").unwrap();
    // SAFETY: valid strings; the callbacks live in `log`, which the instance keeps.
    let c = unsafe {
        (u.api.instantiate)(
            name.as_ptr(),
            MODEL_EXCHANGE,
            u.guid.as_ptr(),
            ptr::null(),
            log.callbacks(),
            0,
            1,
        )
    };
    assert!(!c.is_null());
    Instance {
        unit: u,
        c,
        log,
        freed: false,
    }
}

#[test]
fn fmi2_co_simulation_every_variable_in_every_state_that_allows_a_get() {
    for u in abi::all_units() {
        let init = in_state(u, St::InitializationMode);
        let before = read_all2(&init, "InitializationMode");
        assert_eq!(init.exit(), OK);
        assert_same(&before, &read_all2(&init, "StepComplete"), u.id);
        assert_eq!(init.do_step(0.0, 0.02), OK, "{:?}", init.messages());
        read_all2(&init, "StepComplete after a step");
        for st in [St::StepComplete, St::Terminated, St::Error] {
            read_all2(&in_state(u, st), st.name());
        }
    }
    // StepFailed: the plant's step stopped before the pitch singularity, everything readable;
    // the sensor unit's step refused (too many sample instants).
    let plant = abi::plant();
    read_all2(&in_state(plant, St::StepFailed), "StepFailed");
    read_all2(&in_state(abi::sensors(), St::StepFailed), "StepFailed");
}

#[test]
fn fmi2_model_exchange_every_variable_in_every_state_that_allows_a_get() {
    let u = abi::plant();
    let i = me_instance2(u);
    assert_eq!(i.setup(0.0, None), OK);
    assert_eq!(i.enter(), OK);
    let before = read_all2(&i, "InitializationMode");
    assert_eq!(i.exit(), OK);
    assert_same(&before, &read_all2(&i, "EventMode"), "ME plant");
    // SAFETY: handle from this unit.
    assert_eq!(unsafe { (u.api.enter_continuous_time_mode)(i.c) }, OK);
    read_all2(&i, "ContinuousTimeMode");
    assert_eq!(i.terminate(), OK);
    read_all2(&i, "Terminated");
}

#[test]
fn fmi3_co_simulation_every_variable_in_every_state_that_allows_a_get() {
    for u in abi3::all_units() {
        let i = u.instantiate("readable3", false);
        assert_eq!(i.enter(), abi3::OK);
        let before = read_all3(&i, "InitializationMode");
        assert_eq!(i.exit(), abi3::OK, "{:?}", i.messages());
        assert_same(&before, &read_all3(&i, "StepMode"), u.id);
        assert_eq!(i.do_step(0.0, 0.02).0, abi3::OK, "{:?}", i.messages());
        read_all3(&i, "StepMode after a step");
        assert_eq!(i.terminate(), abi3::OK);
        read_all3(&i, "Terminated");
        // Error, by an illegal call.
        let e = u.instantiate("readable3-error", false);
        assert_eq!(e.exit(), abi3::ERROR);
        read_all3(&e, "Error");
    }
}

#[test]
fn fmi3_model_exchange_every_variable_in_every_state_that_allows_a_get() {
    let u = abi3::plant();
    assert!(u.model_exchange);
    let i = u.instantiate("readable3-me", true);
    assert_eq!(i.enter(), abi3::OK);
    let before = read_all3(&i, "InitializationMode");
    assert_eq!(i.exit(), abi3::OK);
    assert_same(&before, &read_all3(&i, "EventMode"), "ME plant");
    assert_eq!(i.update_discrete_states(), abi3::OK);
    assert_eq!(i.enter_continuous_time_mode(), abi3::OK);
    read_all3(&i, "ContinuousTimeMode");
    assert_eq!(i.enter_event_mode(), abi3::OK);
    read_all3(&i, "EventMode");
    assert_eq!(i.terminate(), abi3::OK);
    read_all3(&i, "Terminated");
}

/// The derivatives in Initialization Mode follow the start values set there: a vehicle started
/// at surge `u0` and pitch `theta0` moves at `ẋ = u0 cos θ0`, `ż = −u0 sin θ0`.
#[test]
fn derivatives_in_initialization_mode_follow_the_current_start_values() {
    let (u0, theta0) = (1.3, 0.2);
    let p = abi::plant();
    let i = in_state(p, St::InitializationMode);
    assert_eq!(i.set_real(&[p.vr("u0"), p.vr("theta0")], &[u0, theta0]), OK);
    let (s, d) = i.get_real(&[p.vr("der(x)"), p.vr("der(z)"), p.vr("theta")]);
    assert_eq!(s, OK, "{:?}", i.messages());
    assert!(
        (d[0] - u0 * theta0.cos()).abs() < 1e-12,
        "der(x) = {}",
        d[0]
    );
    assert!(
        (d[1] + u0 * theta0.sin()).abs() < 1e-12,
        "der(z) = {}",
        d[1]
    );
    assert_eq!(d[2], theta0);

    let p3 = abi3::plant();
    let i = p3.instantiate("start-values", false);
    assert_eq!(i.enter(), abi3::OK);
    let vr = |n: &str| p3.var(n).vr;
    assert_eq!(
        i.set_float64(&[vr("u0"), vr("theta0")], &[u0, theta0]),
        abi3::OK
    );
    let (s, d) = i.get_float64(&[vr("der(x)"), vr("der(z)")]);
    assert_eq!(s, abi3::OK, "{:?}", i.messages());
    assert!(
        (d[0] - u0 * theta0.cos()).abs() < 1e-12,
        "der(x) = {}",
        d[0]
    );
    assert!(
        (d[1] + u0 * theta0.sin()).abs() < 1e-12,
        "der(z) = {}",
        d[1]
    );
}

/// Before Initialization Mode no value may be read (FMI 2.0 and 3.0): the message names the
/// variable, the state and where the standard allows the call.
#[test]
fn a_get_before_initialization_names_the_variable_the_state_and_the_rule() {
    let p = abi::plant();
    let i = in_state(p, St::Instantiated);
    let (s, _) = i.get_real(&[p.vr("der(x)")]);
    assert_eq!(s, abi::ERROR);
    let m = i.messages().join("\n");
    for part in [
        "fmi2GetReal is not allowed in state Instantiated",
        "\"der(x)\"",
        "InitializationMode",
    ] {
        assert!(m.contains(part), "{part:?} missing from {m}");
    }
    let p3 = abi3::plant();
    let i = p3.instantiate("before-init", false);
    let (s, _) = i.get_float64(&[p3.var("der(x)").vr]);
    assert_eq!(s, abi3::ERROR);
    let m = i.messages().join("\n");
    for part in [
        "fmi3GetFloat64 is not allowed in state Instantiated",
        "\"der(x)\"",
        "InitializationMode",
    ] {
        assert!(m.contains(part), "{part:?} missing from {m}");
    }
}
