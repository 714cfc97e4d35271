//! Normal use through the generic FMI functions, called with raw pointers as a C master. The
//! tests of `both!` run once against FMI 2.0 (`::fmi2`) and once against FMI 3.0 (`::fmi3`);
//! the others exercise FMI 2.0-only functions.

mod common;

use std::ffi::c_void;

use common::*;
use fmi_glue::fmi2::api;
use fmi_glue::fmi2::types::*;
use fmi_glue::CoSimModel;

#[test]
fn table_is_valid_and_start_values_match_the_model() {
    fmi_glue::variables::validate_variables(Lag::VARIABLES).unwrap();
    api::check_start_values::<Lag>().unwrap();
}

#[test]
fn start_value_mismatch_is_reported() {
    #[derive(Clone)]
    struct Bad;
    impl CoSimModel for Bad {
        const INFO: fmi_glue::ModelInfo = fmi_glue::ModelInfo::new("bad", "", "1");
        const VARIABLES: &'static [fmi_glue::Variable] =
            &[fmi_glue::Variable::real_input("v", 0, 1.0)];
        fn new() -> Self {
            Bad
        }
        fn get_real(&self, _vr: u32) -> Result<f64, String> {
            Ok(2.0)
        }
        fn do_step(
            &mut self,
            _: f64,
            _: f64,
            _: &fmi_glue::Logger,
        ) -> Result<fmi_glue::StepOutcome, fmi_glue::ModelError> {
            Ok(fmi_glue::StepOutcome::Complete)
        }
    }
    let e = api::check_start_values::<Bad>().unwrap_err();
    assert_eq!(e.len(), 1);
    assert!(e[0].contains("\"v\""), "{e:?}");
}

#[test]
fn version_and_platform() {
    assert_eq!(api_str(api::get_version()), "2.0");
    assert_eq!(api_str(api::get_types_platform()), "default");
}

fn api_str(p: *const std::ffi::c_char) -> String {
    // SAFETY: callers pass the glue's version and platform strings, static NUL-terminated literals.
    unsafe { std::ffi::CStr::from_ptr(p) }
        .to_str()
        .unwrap()
        .to_string()
}

fn normal_life_cycle_matches_analytic_solution<M: Fmi>() {
    let m = M::new("lag1");
    // Parameters before initialization (fixed, initial exact).
    assert_eq!(m.set_real(&[vr::TAU, vr::X0], &[0.5, 1.0]), OK);
    assert_eq!(m.setup(0.0, Some(10.0)), OK);
    assert_eq!(m.enter_init(), OK);
    // Inputs and exact parameters may be set in initialization mode; outputs may be read.
    assert_eq!(m.set_real(&[vr::U], &[2.0]), OK);
    assert_eq!(m.real(vr::X), 1.0);
    assert_eq!(m.real(vr::Y), 6.0);
    assert_eq!(m.real(vr::RATE), 2.0);
    assert_eq!(m.exit_init(), OK);

    let h = 0.01;
    for n in 0..100 {
        // Master computes t0 + n*h, the FMU accumulates t += h: the tolerance absorbs the gap.
        assert_eq!(m.step(n as f64 * h, h), OK, "{:?}", m.messages());
    }
    let t = 100.0 * h;
    let x = m.real(vr::X);
    assert!((x - lag(1.0, 2.0, 0.5, t)).abs() < 1e-12, "x = {x}");
    assert!((m.real(vr::TIME) - t).abs() < 1e-12);
    assert_eq!(m.get_integer(&[vr::STEPS]), (OK, vec![100]));
    assert_eq!(m.terminate(), OK);
    // Getters stay allowed after terminate.
    assert_eq!(m.get_real(&[vr::X]).0, OK);
    assert!(m.errors().is_empty(), "{:?}", m.errors());
    m.free();
}

fn accumulated_and_variable_step_sizes_are_accepted<M: Fmi>() {
    let m = M::new("var");
    m.init(0.0, None);
    assert_eq!(m.set_real(&[vr::U], &[1.0]), OK);
    let mut t = 0.0;
    for h in [0.1, 0.05, 0.3, 0.001, 0.1].iter().cycle().take(200) {
        assert_eq!(m.step(t, *h), OK, "{:?}", m.messages());
        t += h;
    }
    let x = m.real(vr::X);
    assert!((x - lag(0.5, 1.0, 2.0, t)).abs() < 1e-12);
}

fn inputs_and_tunable_parameters_while_stepping<M: Fmi>() {
    let m = M::new("tune");
    m.init(0.0, None);
    assert_eq!(m.set_real(&[vr::U], &[2.0]), OK);
    assert_eq!(m.real(vr::Y), 6.0);
    assert_eq!(m.set_real(&[vr::K], &[-1.5]), OK);
    assert_eq!(m.real(vr::Y), -3.0, "calculate_values runs after a set");
    // Boolean tunable: freeze the state.
    assert_eq!(m.step(0.0, 0.1), OK);
    let x1 = m.real(vr::X);
    assert_eq!(m.set_boolean(&[vr::ENABLED], &[fmi2False]), OK);
    assert_eq!(m.get_boolean(&[vr::ENABLED]), (OK, vec![fmi2False]));
    assert_eq!(m.step(0.1, 0.1), OK);
    assert_eq!(m.real(vr::X), x1);
    // Any non-zero fmi2Boolean is true.
    assert_eq!(m.set_boolean(&[vr::ENABLED], &[42]), OK);
    assert_eq!(m.get_boolean(&[vr::ENABLED]), (OK, vec![fmi2True]));
    // Integer tunable.
    assert_eq!(m.set_integer(&[vr::MODE], &[1]), OK);
}

fn strings_round_trip_and_pointers_stay_valid_until_next_call<M: Fmi>() {
    let m = M::new("str");
    assert_eq!(m.set_string(&[vr::LABEL], &["héllo wörld"]), OK);
    m.init(0.0, None);
    let (s, raw) = m.get_string_raw(&[vr::LABEL, vr::LABEL]);
    assert_eq!(s, OK);
    assert_ne!(raw[0], raw[1], "each entry has its own buffer");
    // Other calls in between leave the strings alone.
    assert_eq!(m.step(0.0, 0.1), OK);
    let _ = m.real(vr::X);
    for p in &raw {
        // SAFETY: the getter returned non-NULL pointers into the instance's string buffers, which
        // stay valid until its next fmi2GetString (the calls in between are not that), and the
        // strings are NUL-terminated.
        let text = unsafe { std::ffi::CStr::from_ptr(*p) }.to_str().unwrap();
        assert_eq!(text, "héllo wörld");
    }
    assert_eq!(m.get_string(&[vr::LABEL]), (OK, vec!["héllo wörld".into()]));
    // Fresh instance: table start value.
    let m2 = M::new("str2");
    m2.init(0.0, None);
    assert_eq!(m2.get_string(&[vr::LABEL]), (OK, vec![LABEL_START.into()]));
}

#[test]
fn empty_value_arrays_are_fine() {
    let m = Master::new("empty");
    m.init(0.0, None);
    // SAFETY: `m.c` is a live instance; with `nvr == 0` the glue never looks at the arrays.
    let s = unsafe { api::get_real::<Lag>(m.c, std::ptr::null(), 0, std::ptr::null_mut()) };
    assert_eq!(s, OK);
    // SAFETY: `m.c` is a live instance; with `nvr == 0` the glue never looks at the arrays.
    let s = unsafe { api::set_real::<Lag>(m.c, std::ptr::null(), 0, std::ptr::null()) };
    assert_eq!(s, OK);
}

fn fmu_state_get_set_round_trip<M: Fmi>() {
    let m = M::new("state");
    m.init(0.0, None);
    assert_eq!(m.set_real(&[vr::U], &[1.0]), OK);
    let h = 0.05;
    for n in 0..10 {
        assert_eq!(m.step(n as f64 * h, h), OK);
    }
    let x10 = m.real(vr::X);
    let mut s: *mut c_void = std::ptr::null_mut();
    assert_eq!(m.get_fmu_state(&mut s), OK);
    assert!(!s.is_null());
    for n in 10..20 {
        assert_eq!(m.step(n as f64 * h, h), OK);
    }
    let x20 = m.real(vr::X);
    assert_ne!(x10, x20);

    assert_eq!(m.set_fmu_state(s), OK);
    assert_eq!(m.real(vr::X), x10);
    assert_eq!(m.get_integer(&[vr::STEPS]), (OK, vec![10]));
    // The clock went back too: stepping from t = 10 h is legal again, from 20 h not.
    for n in 10..20 {
        assert_eq!(m.step(n as f64 * h, h), OK, "{:?}", m.messages());
    }
    assert_eq!(m.real(vr::X), x20, "bit-identical replay");

    // Overwrite the same state handle, then free it.
    let before = s;
    assert_eq!(m.get_fmu_state(&mut s), OK);
    assert_eq!(s, before);
    assert_eq!(m.free_fmu_state(&mut s), OK);
    assert!(s.is_null());
    // Freeing NULL is a no-op.
    assert_eq!(m.free_fmu_state(&mut s), OK);
    // The freed handle is no longer accepted.
    assert_eq!(m.set_fmu_state(before), ERROR);
    assert!(m.logged("not an FMU state of this instance"));
}

fn fmu_state_restores_from_step_failed<M: Fmi>() {
    let m = M::new("restore");
    m.init(0.0, None);
    let mut s: *mut c_void = std::ptr::null_mut();
    assert_eq!(m.get_fmu_state(&mut s), OK);
    assert_eq!(
        m.set_real(&[vr::U], &[f64::NAN]),
        OK,
        "the glue passes NaN on"
    );
    assert_eq!(m.step(0.0, 0.1), DISCARD);
    assert!(m.logged("input u is NaN"));
    // StepFailed (FMI 3: still Step Mode): outputs and status readable.
    assert_eq!(m.last_successful_time(), 0.0);
    assert!(!m.terminate_requested());
    assert_eq!(m.get_real(&[vr::X]).0, OK);
    // Back to the saved state: StepComplete again, stepping works.
    assert_eq!(m.set_fmu_state(s), OK);
    assert!(m.real(vr::U) == 0.0);
    assert_eq!(m.step(0.0, 0.1), OK);
}

fn discard_with_terminate_request<M: Fmi>() {
    let m = M::new("term");
    m.init(0.0, None);
    assert_eq!(m.step(0.0, 0.1), OK);
    assert_eq!(m.set_integer(&[vr::MODE], &[2]), OK);
    assert_eq!(m.step(0.1, 0.1), DISCARD);
    let t = m.last_successful_time();
    assert!((t - 0.1).abs() < 1e-15);
    assert!(m.terminate_requested());
    // Terminate is allowed from StepFailed (FMI 3: Step Mode).
    assert_eq!(m.terminate(), OK);
}

fn serialize_round_trip_into_another_instance<M: Fmi>() {
    let a = M::new("a");
    let b = M::new("b");
    assert_eq!(a.set_real(&[vr::TAU], &[0.3]), OK);
    assert_eq!(a.set_string(&[vr::LABEL], &["from a"]), OK);
    a.init(1.0, None);
    b.init(0.0, None);
    assert_eq!(a.set_real(&[vr::U], &[-2.0]), OK);
    for n in 0..7 {
        assert_eq!(a.step(1.0 + n as f64 * 0.1, 0.1), OK);
    }
    let mut sa: *mut c_void = std::ptr::null_mut();
    assert_eq!(a.get_fmu_state(&mut sa), OK);
    let (st, bytes) = a.serialize(sa);
    assert_eq!(st, OK, "{:?}", a.messages());
    assert!(!bytes.is_empty());

    let mut sb: *mut c_void = std::ptr::null_mut();
    assert_eq!(b.deserialize(&bytes, &mut sb), OK, "{:?}", b.messages());
    assert_eq!(b.set_fmu_state(sb), OK);
    assert_eq!(b.real(vr::X), a.real(vr::X));
    assert_eq!(b.get_string(&[vr::LABEL]).1, vec!["from a".to_string()]);
    // b now lives at a's time.
    let t = 1.0 + 7.0 * 0.1;
    assert_eq!(a.step(t, 0.1), OK);
    assert_eq!(b.step(t, 0.1), OK, "{:?}", b.messages());
    assert_eq!(b.real(vr::X), a.real(vr::X));

    // Re-serializing the deserialized state gives the same bytes.
    assert_eq!(b.serialize(sb), (OK, bytes.clone()));

    // Corrupt inputs are rejected with a message.
    let c = M::new("c");
    let mut sc: *mut c_void = std::ptr::null_mut();
    assert_eq!(c.deserialize(&bytes[..bytes.len() - 1], &mut sc), ERROR);
    assert!(
        c.logged("truncated") || c.logged("trailing"),
        "{:?}",
        c.messages()
    );
    let c = M::new("c2");
    let mut bad = bytes.clone();
    bad[0] ^= 0xff;
    assert_eq!(c.deserialize(&bad, &mut sc), ERROR);
    assert!(c.logged("bad magic"));
    assert!(sc.is_null());
    // A start time (1.0 here, the header's first 1.0: the token is text) that is not a number.
    let c = M::new("c3");
    let mut bad = bytes.clone();
    let one = 1.0f64.to_le_bytes();
    let at = bad
        .windows(8)
        .position(|w| w == one)
        .expect("the start time 1.0 is in the state");
    bad[at..at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    assert_eq!(c.deserialize(&bad, &mut sc), ERROR);
    assert!(
        c.logged("start time NaN is not finite"),
        "{:?}",
        c.messages()
    );
    assert!(sc.is_null());
    // Too small a buffer.
    assert_eq!(a.serialize_sized(sa, -1).0, ERROR);
    assert!(a.logged("smaller than the serialized state"));
}

fn two_instances_are_independent<M: Fmi>() {
    let a = M::new("a");
    let b = M::new("b");
    assert_eq!(a.set_real(&[vr::TAU], &[1.0]), OK);
    assert_eq!(b.set_real(&[vr::TAU], &[4.0]), OK);
    a.init(0.0, None);
    b.init(0.0, None);
    assert_eq!(a.set_real(&[vr::U], &[1.0]), OK);
    assert_eq!(b.set_real(&[vr::U], &[-1.0]), OK);
    for n in 0..50 {
        assert_eq!(a.step(n as f64 * 0.02, 0.02), OK);
        assert_eq!(b.step(n as f64 * 0.02, 0.02), OK);
    }
    assert!((a.real(vr::X) - lag(0.5, 1.0, 1.0, 1.0)).abs() < 1e-12);
    assert!((b.real(vr::X) - lag(0.5, -1.0, 4.0, 1.0)).abs() < 1e-12);
    // An error in one leaves the other alone.
    assert_eq!(a.step(0.0, 0.02), ERROR);
    assert_eq!(b.step(1.0, 0.02), OK);
    assert!(b.errors().is_empty());
    // Log messages carry the right instance name (FMI 3's logMessage has no name argument).
    if M::VERSION == "2.0" {
        assert!(a.records().iter().all(|r| r.instance == "a"));
    }
}

fn reset_goes_back_to_instantiated<M: Fmi>() {
    let m = M::new("reset");
    m.init(0.0, None);
    assert_eq!(m.set_real(&[vr::U], &[1.0]), OK);
    assert_eq!(m.step(0.0, 0.5), OK);
    assert_eq!(m.reset(), OK);
    // Fixed parameters are settable again; a new start time is accepted.
    assert_eq!(m.set_real(&[vr::TAU], &[1.0]), OK);
    m.init(5.0, None);
    assert_eq!(m.real(vr::U), 0.0, "start values restored");
    assert_eq!(m.get_integer(&[vr::STEPS]), (OK, vec![0]));
    assert_eq!(m.step(5.0, 0.5), OK);
    assert_eq!(m.step(0.5, 0.5), ERROR, "old clock is gone");
}

#[test]
fn directional_derivative() {
    let m = Master::new("dd");
    m.init(0.0, None);
    assert_eq!(m.set_real(&[vr::U, vr::K], &[2.0, 3.0]), OK);
    let unknown = [vr::Y, vr::X];
    let known = [vr::U, vr::K];
    let seed = [1.0, 10.0];
    let mut out = [f64::NAN; 2];
    // SAFETY: `m.c` is a live instance; every array is a live local of the length passed.
    let s = unsafe {
        api::get_directional_derivative::<Lag>(
            m.c,
            unknown.as_ptr(),
            2,
            known.as_ptr(),
            2,
            seed.as_ptr(),
            out.as_mut_ptr(),
        )
    };
    assert_eq!(s, OK);
    assert_eq!(out, [3.0 * 1.0 + 2.0 * 10.0, 0.0]);
    // A non-Real reference is rejected by the glue.
    let bad = [vr::STEPS];
    // SAFETY: `m.c` is a live instance; every array is a live local of the length passed.
    let s = unsafe {
        api::get_directional_derivative::<Lag>(
            m.c,
            bad.as_ptr(),
            1,
            known.as_ptr(),
            2,
            seed.as_ptr(),
            out.as_mut_ptr(),
        )
    };
    assert_eq!(s, ERROR);
    assert!(m.logged("not of type Real"));
}

#[test]
fn logging_policy() {
    // loggingOn = false: events are dropped, errors still reported.
    let m = Master::with_logging("quiet", false);
    m.init(0.0, None);
    assert!(m.records().is_empty(), "{:?}", m.messages());
    assert_eq!(m.step(3.0, 0.1), ERROR);
    assert_eq!(m.errors().len(), 1);

    // Switch on one category.
    let m = Master::with_logging("loud", false);
    let cats = [c"logEvents".as_ptr()];
    // SAFETY: `m.c` is a live instance; `cats` holds one NUL-terminated literal.
    let s = unsafe { api::set_debug_logging::<Lag>(m.c, fmi2True, 1, cats.as_ptr()) };
    assert_eq!(s, OK);
    m.init(0.0, None);
    let recs = m.records();
    assert_eq!(recs.len(), 1, "{recs:?}");
    assert_eq!(recs[0].category, "logEvents");
    assert_eq!(recs[0].status, 0);
    // '%' in a message is passed verbatim: the format is always "%s".
    assert_eq!(recs[0].format, "%s");
    assert!(
        recs[0].message.contains("100% sure"),
        "{:?}",
        recs[0].message
    );

    // Model warning raises the status to fmi2Warning.
    assert_eq!(m.set_real(&[vr::U], &[1e7]), OK);
    assert_eq!(m.step(0.0, 0.1), WARNING);

    // Unknown category: warning (logged, since logStatusWarning is switched on in the same
    // call), instance stays usable.
    let cats = [c"logStatusWarning".as_ptr(), c"logNonsense".as_ptr()];
    // SAFETY: `m.c` is a live instance; `cats` holds two NUL-terminated literals.
    let s = unsafe { api::set_debug_logging::<Lag>(m.c, fmi2True, 2, cats.as_ptr()) };
    assert_eq!(s, WARNING);
    assert!(m.logged("logNonsense"));
    // All off.
    // SAFETY: `m.c` is a live instance; with `n == 0` the category array is not read.
    let s = unsafe { api::set_debug_logging::<Lag>(m.c, fmi2False, 0, std::ptr::null()) };
    assert_eq!(s, OK);
    m.clear_log();
    assert_eq!(m.step(0.1, 0.1), WARNING);
    assert!(m.records().is_empty());
    // logAll switches everything on.
    let cats = [c"logAll".as_ptr()];
    // SAFETY: `m.c` is a live instance; `cats` holds one NUL-terminated literal.
    let s = unsafe { api::set_debug_logging::<Lag>(m.c, fmi2True, 1, cats.as_ptr()) };
    assert_eq!(s, OK);
    assert_eq!(m.step(0.2, 0.1), WARNING);
    assert!(m.records().iter().any(|r| r.category == "logStatusWarning"));
}

#[test]
fn null_logger_is_allowed() {
    let log = Log::default();
    let mut cb = callbacks(&log);
    cb.logger = None;
    let g = token();
    // SAFETY: the name literal and token CString are live during the call, and `cb` is a local the
    // glue copies (its logger NULL on purpose).
    let c = unsafe {
        api::instantiate::<Lag>(
            c"nolog".as_ptr(),
            fmi2CoSimulation,
            g.as_ptr(),
            std::ptr::null(),
            &cb,
            fmi2False,
            fmi2True,
        )
    };
    assert!(!c.is_null());
    // SAFETY: `c` is a live instance of `Lag` until the free at the end; the other arguments are
    // plain numbers.
    unsafe {
        assert_eq!(api::enter_initialization_mode::<Lag>(c), OK);
        assert_eq!(api::exit_initialization_mode::<Lag>(c), OK);
        // Errors without a logger are still just errors.
        assert_eq!(api::do_step::<Lag>(c, 5.0, 0.1, fmi2False), ERROR);
        api::free_instance::<Lag>(c);
    }
}

fn instances_on_several_threads<M: Fmi>() {
    let handles: Vec<_> = (0..4)
        .map(|i| {
            std::thread::spawn(move || {
                let m = M::new(&format!("t{i}"));
                let tau = 0.5 + i as f64;
                assert_eq!(m.set_real(&[vr::TAU], &[tau]), OK);
                m.init(0.0, None);
                assert_eq!(m.set_real(&[vr::U], &[i as f64]), OK);
                for n in 0..1000 {
                    assert_eq!(m.step(n as f64 * 0.001, 0.001), OK);
                }
                let x = m.real(vr::X);
                assert!((x - lag(0.5, i as f64, tau, 1.0)).abs() < 1e-11);
            })
        })
        .collect();
    for h in handles {
        h.join().unwrap();
    }
}

both!(
    normal_life_cycle_matches_analytic_solution,
    accumulated_and_variable_step_sizes_are_accepted,
    inputs_and_tunable_parameters_while_stepping,
    strings_round_trip_and_pointers_stay_valid_until_next_call,
    fmu_state_get_set_round_trip,
    fmu_state_restores_from_step_failed,
    discard_with_terminate_request,
    serialize_round_trip_into_another_instance,
    two_instances_are_independent,
    reset_goes_back_to_instantiated,
    instances_on_several_threads,
);

/// `fmi2Instantiate` checks a unit's table once per process: a valid table is remembered, an
/// invalid one is checked (and refused) on every call.
#[test]
fn a_valid_table_is_remembered_and_an_invalid_one_refused_every_time() {
    use fmi_glue::variables::{table_remembered, validate_variables_once};
    use fmi_glue::Variable;
    static VALID: [Variable; 2] = [
        Variable::real_input("a", 0, 1.0),
        Variable::real_input("b", 1, 2.0),
    ];
    // Two variables named alike: the table is invalid.
    static INVALID: [Variable; 2] = [
        Variable::real_input("a", 0, 1.0),
        Variable::real_input("a", 1, 2.0),
    ];
    assert!(!table_remembered(&VALID));
    validate_variables_once(&VALID).unwrap();
    assert!(table_remembered(&VALID));
    validate_variables_once(&VALID).unwrap();
    // A prefix of a valid table starts at the same address but is another table.
    assert!(!table_remembered(&VALID[..1]));
    for _ in 0..2 {
        let errors = validate_variables_once(&INVALID).unwrap_err();
        assert!(
            errors.iter().any(|e| e.contains("used twice")),
            "{errors:?}"
        );
        assert!(!table_remembered(&INVALID));
    }
}
