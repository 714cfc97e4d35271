//! Targeted misuse of both units through the FMI 3.0 ABI: what FMI 3 adds or words differently
//! from FMI 2 (instantiation arguments, `nValues` beside `nValueReferences`, the arguments of
//! `fmi3EnterInitializationMode` and `fmi3DoStep`, Model Exchange instantiation of a
//! Co-Simulation-only unit), and the FMI 2 suite's value, string and FMU-state cases asked
//! again through FMI 3 (the same checks must hold whichever version a master speaks).
//!
//! Each case passes when the status is the one the standard asks for and a logged message
//! contains the case's needle; between cases the FMI 3 bystander of [`crate::matrix3`] steps,
//! and at the end it must equal an undisturbed run bit for bit.

use std::ffi::{c_char, c_int, c_void, CString};
use std::ptr;

use crate::abi::{self, status_name, Log};
use crate::abi3::{self, Handle, Unit, ERROR, OK};
use crate::matrix3::{in_state, Healthy3, St3};
use crate::misuse::{bad_waypoints, judge, shorten, CaseResult};

/// `fmi3Discard`.
const DISCARD: c_int = 2;

struct Recorder3 {
    results: Vec<CaseResult>,
    healthy: Healthy3,
}

impl Recorder3 {
    /// Record a call: `expected` and `got` as text, the logs it could have written to.
    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        u: &Unit,
        case: &str,
        call: &str,
        expected: &str,
        got: &str,
        logs: &[&Log],
        needle: &str,
    ) {
        let ok = expected == got;
        self.results.push(judge(
            u.id,
            case,
            call,
            expected.into(),
            got.into(),
            ok,
            logs,
            needle,
        ));
        self.healthy.step();
    }

    /// Record a status-returning call.
    #[allow(clippy::too_many_arguments)]
    fn status(
        &mut self,
        u: &Unit,
        case: &str,
        call: &str,
        expected: c_int,
        got: c_int,
        logs: &[&Log],
        needle: &str,
    ) {
        self.push(
            u,
            case,
            call,
            &fmi3_name(expected),
            &fmi3_name(got),
            logs,
            needle,
        );
    }
}

/// `fmi3OK` … from a status code.
fn fmi3_name(s: c_int) -> String {
    status_name(s).replace("fmi2", "fmi3")
}

/// `fmi3InstantiateCoSimulation` with raw arguments and a recording logger (the log must
/// outlive the instance); frees a non-NULL result and says whether it was NULL.
#[allow(clippy::too_many_arguments)]
fn instantiate_cs_raw(
    u: &Unit,
    log: &Log,
    name: *const c_char,
    token: *const c_char,
    event_mode_used: u8,
    required: &[u32],
) -> bool {
    let env = log as *const Log as *mut c_void;
    // SAFETY: NULL or NUL-terminated strings; a logger that records into `log`.
    let c = unsafe {
        (u.api.instantiate_co_simulation)(
            name,
            token,
            ptr::null(),
            0,
            1,
            event_mode_used,
            0,
            if required.is_empty() {
                ptr::null()
            } else {
                required.as_ptr()
            },
            required.len(),
            env,
            abi3::record_logger(),
            ptr::null(),
        )
    };
    let null = c.is_null();
    if !null {
        // SAFETY: a live instance of this unit, freed once.
        unsafe { (u.api.free_instance)(c) };
    }
    null
}

fn instantiation(rec: &mut Recorder3, u: &Unit) {
    let name = CString::new("misuse3").unwrap_or_default();
    let wrong = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap_or_default();
    // (case, call, name, token, eventModeUsed, requiredIntermediateVariables, needle)
    type Case<'a> = (
        &'a str,
        &'a str,
        *const c_char,
        *const c_char,
        u8,
        &'a [u32],
        &'a str,
    );
    let cases: [Case; 5] = [
        (
            "NULL instance name",
            "fmi3InstantiateCoSimulation(NULL, token, …)",
            ptr::null(),
            u.token.as_ptr(),
            0,
            &[],
            "missing instance name",
        ),
        (
            "NULL instantiation token",
            "fmi3InstantiateCoSimulation(name, NULL, …)",
            name.as_ptr(),
            ptr::null(),
            0,
            &[],
            "instantiationToken",
        ),
        (
            "wrong instantiation token",
            "fmi3InstantiateCoSimulation(name, \"{0000…}\", …)",
            name.as_ptr(),
            wrong.as_ptr(),
            0,
            &[],
            "instantiationToken",
        ),
        (
            "event mode asked of a unit without it",
            "fmi3InstantiateCoSimulation(…, eventModeUsed = true, …)",
            name.as_ptr(),
            u.token.as_ptr(),
            1,
            &[],
            "eventModeUsed",
        ),
        (
            "intermediate variables asked of a unit without intermediate update",
            "fmi3InstantiateCoSimulation(…, requiredIntermediateVariables = [1], 1, …)",
            name.as_ptr(),
            u.token.as_ptr(),
            0,
            &[1],
            "no intermediate update",
        ),
    ];
    for (case, call, n, token, event, required, needle) in cases {
        let log = Log::new();
        let null = instantiate_cs_raw(u, &log, n, token, event, required);
        rec.push(
            u,
            case,
            call,
            "NULL",
            if null { "NULL" } else { "an instance" },
            &[&log],
            needle,
        );
    }
    if !u.model_exchange {
        let log = Log::new();
        let env = &*log as *const Log as *mut c_void;
        // SAFETY: valid strings; a logger that records into `log`.
        let c = unsafe {
            (u.api.instantiate_model_exchange)(
                name.as_ptr(),
                u.token.as_ptr(),
                ptr::null(),
                0,
                1,
                env,
                abi3::record_logger(),
            )
        };
        let null = c.is_null();
        if !null {
            // SAFETY: a live instance, freed once.
            unsafe { (u.api.free_instance)(c) };
        }
        rec.push(
            u,
            "Model Exchange instance of a Co-Simulation-only unit",
            "fmi3InstantiateModelExchange(…)",
            "NULL",
            if null { "NULL" } else { "an instance" },
            &[&log],
            "Model Exchange",
        );
    }
}

fn arrays(rec: &mut Recorder3, u: &Unit) {
    let a = &u.api;
    let out = u.outputs()[0];
    let vrs = [out, out];
    let mut values = [0.0f64; 2];
    let i = in_state(u, St3::StepMode);
    // SAFETY: a NULL value-reference array on purpose; the count is what the unit must check.
    let s = unsafe { (a.get_float64)(i.c, ptr::null(), 1, values.as_mut_ptr(), 1) };
    rec.status(
        u,
        "NULL value-reference array",
        "fmi3GetFloat64(c, NULL, 1, v, 1)",
        ERROR,
        s,
        &[&i.log],
        "NULL",
    );
    let i = in_state(u, St3::StepMode);
    // SAFETY: a NULL value array on purpose.
    let s = unsafe { (a.get_float64)(i.c, vrs.as_ptr(), 1, ptr::null_mut(), 1) };
    rec.status(
        u,
        "NULL value array",
        "fmi3GetFloat64(c, [vr], 1, NULL, 1)",
        ERROR,
        s,
        &[&i.log],
        "NULL",
    );
    let i = in_state(u, St3::StepMode);
    // SAFETY: both arrays have two elements; nValues (1) disagrees with nValueReferences (2).
    let s = unsafe { (a.get_float64)(i.c, vrs.as_ptr(), 2, values.as_mut_ptr(), 1) };
    rec.status(
        u,
        "nValues differs from nValueReferences (scalars)",
        "fmi3GetFloat64(c, [vr, vr], 2, v, 1)",
        ERROR,
        s,
        &[&i.log],
        "nValues",
    );
    let i = in_state(u, St3::StepMode);
    // SAFETY: both arrays have two elements.
    let s = unsafe { (a.set_float64)(i.c, vrs.as_ptr(), 1, values.as_ptr(), 2) };
    rec.status(
        u,
        "nValues differs from nValueReferences (set)",
        "fmi3SetFloat64(c, [vr], 1, v, 2)",
        ERROR,
        s,
        &[&i.log],
        "nValues",
    );
    let i = in_state(u, St3::StepMode);
    let (s, _) = i.get_float64(&[999_999]);
    rec.status(
        u,
        "unknown value reference",
        "fmi3GetFloat64(c, [999999], 1, v, 1)",
        ERROR,
        s,
        &[&i.log],
        "999999",
    );
    let i = in_state(u, St3::StepMode);
    let (s, _) = i.get_int32(&[out]);
    rec.status(
        u,
        "Float64 variable read as Int32",
        "fmi3GetInt32(c, [Float64 vr], …)",
        ERROR,
        s,
        &[&i.log],
        "is the Float64 variable",
    );
    let i = in_state(u, St3::StepMode);
    // SAFETY: zero counts with NULL arrays: nothing is read or written.
    let s = unsafe { (a.get_float64)(i.c, ptr::null(), 0, ptr::null_mut(), 0) };
    rec.status(
        u,
        "zero values with NULL arrays",
        "fmi3GetFloat64(c, NULL, 0, NULL, 0)",
        OK,
        s,
        &[&i.log],
        "",
    );
}

fn values(rec: &mut Recorder3, u: &Unit) {
    let plant = u.id == abi::PLANT;
    let (input, output, param) = if plant {
        ("thrust", "x", "mass")
    } else {
        ("x", "thrust", "k_p_along")
    };
    for (what, v) in [
        ("NaN", f64::NAN),
        ("+inf", f64::INFINITY),
        ("-inf", f64::NEG_INFINITY),
    ] {
        let i = in_state(u, St3::StepMode);
        let s = i.set_float64(&[u.vr(input)], &[v]);
        rec.status(
            u,
            &format!("{what} input `{input}`"),
            &format!("fmi3SetFloat64(c, [{input}], [{what}])"),
            ERROR,
            s,
            &[&i.log],
            "finite",
        );
        let i = in_state(u, St3::Instantiated);
        let s = i.set_float64(&[u.vr(param)], &[v]);
        rec.status(
            u,
            &format!("{what} parameter `{param}`"),
            &format!("fmi3SetFloat64(c, [{param}], [{what}])"),
            ERROR,
            s,
            &[&i.log],
            "finite",
        );
    }
    let i = in_state(u, St3::StepMode);
    let s = i.set_float64(&[u.vr(output)], &[1.0]);
    rec.status(
        u,
        &format!("set output `{output}`"),
        &format!("fmi3SetFloat64(c, [{output}], [1])"),
        ERROR,
        s,
        &[&i.log],
        "cannot be set",
    );
    let i = in_state(u, St3::StepMode);
    let s = i.set_float64(&[u.vr(param)], &[1.0]);
    rec.status(
        u,
        &format!("set fixed parameter `{param}` after initialization"),
        &format!("fmi3SetFloat64(c, [{param}], [1])"),
        ERROR,
        s,
        &[&i.log],
        "cannot be set after initialization",
    );
    if !plant {
        for law in [0, -1, i32::MAX] {
            let i = in_state(u, St3::Instantiated);
            let s = i.set_int32(&[u.vr("law")], &[law]);
            rec.status(
                u,
                &format!("law {law}"),
                &format!("fmi3SetInt32(c, [law], [{law}])"),
                ERROR,
                s,
                &[&i.log],
                "law",
            );
        }
        for (case, text, needle) in bad_waypoints().into_iter().take(9) {
            let i = in_state(u, St3::Instantiated);
            let s = i.set_string(&[u.vr("waypoints")], &[text.as_str()]);
            let call = format!(
                "fmi3SetString(c, [waypoints], [\"{}\"])",
                shorten(&text.replace('\n', "\\n"), 24)
            );
            rec.status(u, case, &call, ERROR, s, &[&i.log], needle);
        }
        // The measured pitch at the singularity: the command cannot be computed.
        let i = in_state(u, St3::StepMode);
        let s = i
            .set_float64(&[u.vr("theta")], &[std::f64::consts::FRAC_PI_2])
            .max(i.do_step(0.0, 0.02).0);
        rec.status(
            u,
            "measured pitch at ±90°",
            "fmi3SetFloat64(c, [theta], [π/2]); fmi3DoStep",
            DISCARD,
            s,
            &[&i.log],
            "90",
        );
    } else {
        // Pitching up fast at 86°: a step reaches the singularity; lastSuccessfulTime says where.
        let i = in_state(u, St3::Instantiated);
        let set = i.set_float64(&[u.vr("theta0"), u.vr("q0"), u.vr("u0")], &[1.5, 3.0, 1.0]);
        let init = i.initialize();
        let (mut t, mut s, mut last) = (0.0, OK, 0.0);
        for _ in 0..50 {
            (s, last) = i.do_step(t, 0.02);
            if s != OK {
                break;
            }
            t += 0.02;
        }
        let got = if set.max(init) != OK {
            set.max(init)
        } else {
            s
        };
        let ok_time = s != DISCARD || (last.is_finite() && last >= t - 1e-12 && last <= t + 0.02);
        rec.status(
            u,
            "step into the pitch singularity",
            "fmi3DoStep(…) from θ = 86°, q = 3 rad/s",
            DISCARD,
            if ok_time { got } else { ERROR },
            &[&i.log],
            "90",
        );
    }
}

fn stepping(rec: &mut Recorder3, u: &Unit) {
    // (case, call, tolerance, start, stop, needle)
    type Enter<'a> = (&'a str, &'a str, Option<f64>, f64, Option<f64>, &'a str);
    let bad_enter: [Enter; 4] = [
        (
            "start time NaN",
            "fmi3EnterInitializationMode(c, F, 0, NaN, F, 0)",
            None,
            f64::NAN,
            None,
            "startTime",
        ),
        (
            "stop time before start",
            "fmi3EnterInitializationMode(c, F, 0, 10, T, 5)",
            None,
            10.0,
            Some(5.0),
            "stopTime",
        ),
        (
            "stop time NaN",
            "fmi3EnterInitializationMode(c, F, 0, 0, T, NaN)",
            None,
            0.0,
            Some(f64::NAN),
            "stopTime",
        ),
        (
            "negative tolerance",
            "fmi3EnterInitializationMode(c, T, -1e-6, 0, F, 0)",
            Some(-1e-6),
            0.0,
            None,
            "tolerance",
        ),
    ];
    for (case, call, tol, start, stop, needle) in bad_enter {
        let i = in_state(u, St3::Instantiated);
        let s = i.enter_with(tol, start, stop);
        rec.status(u, case, call, ERROR, s, &[&i.log], needle);
    }
    let bad_steps: [(&str, &str, f64, f64, &str); 5] = [
        (
            "zero step size",
            "fmi3DoStep(c, 0, 0, …)",
            0.0,
            0.0,
            "communicationStepSize",
        ),
        (
            "negative step size",
            "fmi3DoStep(c, 0, -0.02, …)",
            0.0,
            -0.02,
            "communicationStepSize",
        ),
        (
            "NaN step size",
            "fmi3DoStep(c, 0, NaN, …)",
            0.0,
            f64::NAN,
            "communicationStepSize",
        ),
        (
            "NaN communication point",
            "fmi3DoStep(c, NaN, 0.02, …)",
            f64::NAN,
            0.02,
            "currentCommunicationPoint",
        ),
        (
            "communication point ahead of the unit's time",
            "fmi3DoStep(c, 5, 0.02, …)",
            5.0,
            0.02,
            "currentCommunicationPoint",
        ),
    ];
    for (case, call, t, h, needle) in bad_steps {
        let i = in_state(u, St3::StepMode);
        let (s, _) = i.do_step(t, h);
        rec.status(u, case, call, ERROR, s, &[&i.log], needle);
    }
    // NULL out-arguments of fmi3DoStep: the step is made and nothing is written through them.
    let i = in_state(u, St3::StepMode);
    // SAFETY: NULL out pointers on purpose; the unit must not write through them.
    let s = unsafe {
        (u.api.do_step)(
            i.c,
            0.0,
            0.02,
            0,
            ptr::null_mut(),
            ptr::null_mut(),
            ptr::null_mut(),
            ptr::null_mut(),
        )
    };
    rec.status(
        u,
        "NULL out-arguments of fmi3DoStep (not written through)",
        "fmi3DoStep(c, 0, 0.02, F, NULL, NULL, NULL, NULL)",
        OK,
        s,
        &[&i.log],
        "",
    );
}

fn fmu_states(rec: &mut Recorder3, u: &Unit, other: &Unit) {
    let i = in_state(u, St3::StepMode);
    let s = i.set_fmu_state(0x1000 as Handle);
    rec.status(
        u,
        "bogus FMU state",
        "fmi3SetFMUState(c, 0x1000)",
        ERROR,
        s,
        &[&i.log],
        "FMU state",
    );
    let i = in_state(u, St3::StepMode);
    let (s, _) = i.deserialize(&[0u8; 16]);
    rec.status(
        u,
        "deserialize 16 zero bytes",
        "fmi3DeserializeFMUState(c, zeros, 16, &s)",
        ERROR,
        s,
        &[&i.log],
        "serialized",
    );
    // Another unit's serialized state.
    let o = in_state(other, St3::StepMode);
    let (so, st) = o.get_fmu_state();
    let (ss, bytes) = if so == OK {
        o.serialize(st)
    } else {
        (so, Vec::new())
    };
    if ss == OK && !bytes.is_empty() {
        let i = in_state(u, St3::StepMode);
        let (s, _) = i.deserialize(&bytes);
        rec.status(
            u,
            "another unit's serialized state",
            &format!("fmi3DeserializeFMUState(c, <{} state>, …)", other.id),
            ERROR,
            s,
            &[&i.log],
            "serialized",
        );
    }
    if !st.is_null() {
        let mut st = st;
        let _ = o.free_fmu_state(&mut st);
    }
    // An FMU state belongs to the instance that made it: another instance refuses it.
    let a = in_state(u, St3::StepMode);
    let b = in_state(u, St3::StepMode);
    let (sa, mut st) = a.get_fmu_state();
    let s = if sa == OK { b.set_fmu_state(st) } else { sa };
    if sa == OK {
        let _ = a.free_fmu_state(&mut st);
    }
    rec.status(
        u,
        "state of another instance of the same unit",
        "fmi3GetFMUState(a, &s); fmi3SetFMUState(b, s)",
        ERROR,
        s,
        &[&a.log, &b.log],
        "not an FMU state of this instance",
    );
}

/// The targeted FMI 3 cases of both units and the bystander's verdict.
pub struct Report3 {
    /// Cases.
    pub cases: Vec<CaseResult>,
    /// Bystander steps.
    pub bystander_steps: usize,
    /// The bystander equals an undisturbed run bit for bit.
    pub bystander_equal: bool,
    /// Error messages the bystander got (must be none).
    pub bystander_errors: Vec<String>,
}

/// Run the FMI 3 misuse cases.
pub fn run() -> Report3 {
    let mut rec = Recorder3 {
        results: Vec::new(),
        healthy: Healthy3::new("bystander3-misuse"),
    };
    let [plant, controller] = abi3::units();
    for (u, other) in [(plant, controller), (controller, plant)] {
        instantiation(&mut rec, u);
        arrays(&mut rec, u);
        values(&mut rec, u);
        stepping(&mut rec, u);
        fmu_states(&mut rec, u, other);
    }
    Report3 {
        bystander_equal: rec.healthy.undisturbed(),
        bystander_errors: rec.healthy.errors(),
        bystander_steps: rec.healthy.trace.len(),
        cases: rec.results,
    }
}
