//! The `export_fmi2!` macro: the exported `extern "C"` functions forward correctly, including
//! the Model Exchange stubs.

mod common;

use std::ffi::CStr;
use std::ptr;

use common::*;
use fmi_glue::fmi2::types::*;

fmi_glue::export_fmi2!(Lag);

use __fmi2_exports as x;

#[test]
fn life_cycle_through_the_exported_symbols() {
    let log = Box::<Log>::default();
    let cb = callbacks(&log);
    let g = token();
    // SAFETY: the exported functions are the glue's own (same signatures as the header); every
    // pointer passed is a live literal, local or CString, and `cb` (on `log`) outlives the
    // instance.
    unsafe {
        assert_eq!(CStr::from_ptr(x::fmi2GetVersion()).to_str().unwrap(), "2.0");
        assert_eq!(
            CStr::from_ptr(x::fmi2GetTypesPlatform()).to_str().unwrap(),
            "default"
        );
        let c = x::fmi2Instantiate(
            c"exp".as_ptr(),
            fmi2CoSimulation,
            g.as_ptr(),
            ptr::null(),
            &cb,
            fmi2False,
            fmi2True,
        );
        assert!(!c.is_null());
        assert_eq!(x::fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 1.0), OK);
        let vrs = [vr::U];
        assert_eq!(x::fmi2SetReal(c, vrs.as_ptr(), 1, [1.0].as_ptr()), OK);
        assert_eq!(x::fmi2EnterInitializationMode(c), OK);
        assert_eq!(x::fmi2ExitInitializationMode(c), OK);
        let mut state: fmi2FMUstate = ptr::null_mut();
        assert_eq!(x::fmi2GetFMUstate(c, &mut state), OK);
        for n in 0..10 {
            assert_eq!(x::fmi2DoStep(c, n as f64 * 0.1, 0.1, fmi2True), OK);
        }
        let mut out = [0.0];
        assert_eq!(x::fmi2GetReal(c, [vr::X].as_ptr(), 1, out.as_mut_ptr()), OK);
        assert!((out[0] - lag(0.5, 1.0, 2.0, 1.0)).abs() < 1e-12);
        let mut size = 0;
        assert_eq!(x::fmi2SerializedFMUstateSize(c, state, &mut size), OK);
        let mut buf = vec![0 as fmi2Byte; size];
        assert_eq!(
            x::fmi2SerializeFMUstate(c, state, buf.as_mut_ptr(), size),
            OK
        );
        let mut s2: fmi2FMUstate = ptr::null_mut();
        assert_eq!(
            x::fmi2DeSerializeFMUstate(c, buf.as_ptr(), size, &mut s2),
            OK
        );
        assert_eq!(x::fmi2SetFMUstate(c, s2), OK);
        assert_eq!(x::fmi2GetReal(c, [vr::X].as_ptr(), 1, out.as_mut_ptr()), OK);
        assert_eq!(out[0], 0.5);
        assert_eq!(x::fmi2FreeFMUstate(c, &mut s2), OK);
        assert_eq!(x::fmi2FreeFMUstate(c, &mut state), OK);
        let mut t = 0.0;
        assert_eq!(x::fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut t), OK);
        assert_eq!(x::fmi2Terminate(c), OK);
        assert_eq!(x::fmi2Reset(c), OK);
        assert_eq!(x::fmi2SetDebugLogging(c, fmi2False, 0, ptr::null()), OK);
        x::fmi2FreeInstance(c);
        assert_eq!(x::fmi2Terminate(c), ERROR, "freed");
    }
}

#[test]
fn model_exchange_functions_return_error_with_a_message() {
    let log = Box::<Log>::default();
    let cb = callbacks(&log);
    let g = token();
    // SAFETY: the exported functions are the glue's own (same signatures as the header); every
    // pointer passed is a live literal, local or CString, and `cb` (on `log`) outlives the
    // instance.
    unsafe {
        let c = x::fmi2Instantiate(
            c"me".as_ptr(),
            fmi2CoSimulation,
            g.as_ptr(),
            ptr::null(),
            &cb,
            fmi2False,
            fmi2False,
        );
        assert!(!c.is_null());
        let mut info = fmi2EventInfo::default();
        let mut b = 0;
        let mut v = [0.0; 2];
        let calls: Vec<(&str, fmi2Status)> = vec![
            ("fmi2EnterEventMode", x::fmi2EnterEventMode(c)),
            (
                "fmi2NewDiscreteStates",
                x::fmi2NewDiscreteStates(c, &mut info),
            ),
            (
                "fmi2EnterContinuousTimeMode",
                x::fmi2EnterContinuousTimeMode(c),
            ),
            (
                "fmi2CompletedIntegratorStep",
                x::fmi2CompletedIntegratorStep(c, 0, &mut b, &mut b),
            ),
            ("fmi2SetTime", x::fmi2SetTime(c, 1.0)),
            (
                "fmi2SetContinuousStates",
                x::fmi2SetContinuousStates(c, v.as_ptr(), 2),
            ),
            (
                "fmi2GetDerivatives",
                x::fmi2GetDerivatives(c, v.as_mut_ptr(), 2),
            ),
            (
                "fmi2GetEventIndicators",
                x::fmi2GetEventIndicators(c, v.as_mut_ptr(), 2),
            ),
            (
                "fmi2GetContinuousStates",
                x::fmi2GetContinuousStates(c, v.as_mut_ptr(), 2),
            ),
            (
                "fmi2GetNominalsOfContinuousStates",
                x::fmi2GetNominalsOfContinuousStates(c, v.as_mut_ptr(), 2),
            ),
        ];
        for (name, status) in &calls {
            assert_eq!(*status, ERROR, "{name}");
            let msgs = log.records.lock().unwrap();
            assert!(
                msgs.iter().any(|r| r.message
                    == format!(
                        "{name}: Model Exchange is not supported, this FMU implements Co-Simulation only"
                    )),
                "{name}"
            );
        }
        assert_eq!(v, [0.0; 2], "arguments untouched");
        // The other unsupported ones.
        assert_eq!(x::fmi2Reset(c), OK);
        assert_eq!(x::fmi2CancelStep(c), ERROR);
        let mut st = OK;
        assert_eq!(x::fmi2Reset(c), OK);
        assert_eq!(
            x::fmi2GetStatus(c, fmi2DoStepStatus, &mut st),
            ERROR,
            "not before init"
        );
        x::fmi2FreeInstance(c);
        // NULL everywhere: errors, no crash.
        assert_eq!(x::fmi2DoStep(ptr::null_mut(), 0.0, 1.0, 0), ERROR);
        assert_eq!(
            x::fmi2GetDerivatives(ptr::null_mut(), ptr::null_mut(), 0),
            ERROR
        );
        assert!(
            x::fmi2Instantiate(ptr::null(), 0, ptr::null(), ptr::null(), ptr::null(), 0, 0)
                .is_null()
        );
        x::fmi2FreeInstance(ptr::null_mut());
    }
}

#[test]
fn every_standard_function_is_exported() {
    // The list the xtask checks built binaries against names all 44 FMI 2.0 functions.
    assert_eq!(fmi_glue::fmi2::EXPORTED_FUNCTIONS.len(), 44);
    let mut sorted = fmi_glue::fmi2::EXPORTED_FUNCTIONS.to_vec();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), 44);
}
