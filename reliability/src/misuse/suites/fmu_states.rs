//! Bad FMU states.

use std::ffi::{c_char, c_int};
use std::ptr;

use crate::abi::{self, Handle, Instance, Unit, ERROR, OK};
use crate::misuse::record::Recorder;
use crate::misuse::states::{in_state, St};

pub(super) fn fmu_states(rec: &mut Recorder, u: &Unit) {
    let a = &u.api;
    let i = in_state(u, St::StepComplete);
    // SAFETY: NULL out pointer on purpose.
    let s = unsafe { (a.get_fmu_state)(i.c, ptr::null_mut()) };
    rec.status(
        u,
        "NULL FMU-state pointer",
        "fmi2GetFMUstate(c, NULL)",
        ERROR,
        s,
        &[&i.log],
        "argument FMUstate is NULL",
    );
    let i = in_state(u, St::StepComplete);
    let s = i.set_fmu_state(0xdead_beef_usize as Handle);
    rec.status(
        u,
        "dangling FMU state",
        "fmi2SetFMUstate(c, 0xdeadbeef)",
        ERROR,
        s,
        &[&i.log],
        "FMUstate is not an FMU state of this instance",
    );
    // A state of another instance.
    let other = in_state(u, St::StepComplete);
    let (_, st) = other.get_fmu_state();
    let i = in_state(u, St::StepComplete);
    let s = i.set_fmu_state(st);
    rec.status(
        u,
        "FMU state of another instance",
        "fmi2SetFMUstate(c, state_of_other)",
        ERROR,
        s,
        &[&i.log],
        "not an FMU state of this instance",
    );
    // Freed state: the master's copy of the handle is stale.
    let i = in_state(u, St::StepComplete);
    let (_, st) = i.get_fmu_state();
    let mut copy = st;
    let mut st2 = st;
    assert_eq!(i.free_fmu_state(&mut st2), OK);
    assert!(st2.is_null(), "fmi2FreeFMUstate sets *state to NULL");
    let s = i.free_fmu_state(&mut copy);
    rec.status(
        u,
        "FMU state freed twice (stale copy)",
        "fmi2FreeFMUstate(c, &s); fmi2FreeFMUstate(c, &stale)",
        ERROR,
        s,
        &[&i.log],
        "*FMUstate is not an FMU state of this instance",
    );
    let s = i.set_fmu_state(copy);
    rec.status(
        u,
        "freed FMU state",
        "fmi2FreeFMUstate(&s); fmi2SetFMUstate(c, s)",
        ERROR,
        s,
        &[&i.log],
        "not an FMU state of this instance",
    );
    // Restoring a saved state twice gives the same step result (exact).
    let i = in_state(u, St::StepComplete);
    let (_, st) = i.get_fmu_state();
    let _ = i.set_real(
        &[u.vars
            .iter()
            .find(|v| v.causality == "input")
            .map_or(0, |v| v.vr)],
        &[1.0],
    );
    let run = |i: &Instance<'_>| {
        assert_eq!(i.set_fmu_state(st), OK);
        let mut t = 0.0;
        for _ in 0..10 {
            assert_eq!(i.do_step(t, 0.02), OK);
            t += 0.02;
        }
        i.outputs().1
    };
    let (r1, r2) = (run(&i), run(&i));
    rec.outcome(
        u,
        "state restored twice (control)",
        "fmi2SetFMUstate; 10 steps; again",
        "identical",
        if r1 == r2 { "identical" } else { "different" },
        &[&i.log],
        "",
    );
    // Both units serialize their FMU state (canSerializeFMUstate="true").
    {
        let i = in_state(u, St::StepComplete);
        let (_, st) = i.get_fmu_state();
        let (s, bytes) = i.serialize(st);
        assert_eq!(s, OK);
        let (s, _) = i.deserialize(&[0u8; 16]);
        rec.status(
            u,
            "garbage serialized state",
            "fmi2DeSerializeFMUstate(c, zeros, 16, &s)",
            ERROR,
            s,
            &[&i.log],
            "bad magic",
        );
        let i = in_state(u, St::StepComplete);
        let (s, _) = i.deserialize(&bytes[..bytes.len() / 2]);
        rec.status(
            u,
            "truncated serialized state",
            "fmi2DeSerializeFMUstate(c, half, n/2, &s)",
            ERROR,
            s,
            &[&i.log],
            "fmi2DeSerializeFMUstate: ",
        );
        if u.id == abi::PLANT {
            let i = in_state(u, St::StepComplete);
            // Overwrite the last state value (r) with NaN.
            let mut bad = bytes.clone();
            let n = bad.len();
            bad[n - 9..n - 1].copy_from_slice(&f64::NAN.to_le_bytes());
            let (s, _) = i.deserialize(&bad);
            rec.status(
                u,
                "serialized state with a NaN",
                "fmi2DeSerializeFMUstate(c, bytes with NaN, ...)",
                ERROR,
                s,
                &[&i.log],
                "is not finite",
            );
        }
        let i = in_state(u, St::StepComplete);
        let (_, st) = i.get_fmu_state();
        let mut size = 0usize;
        let mut small = [0 as c_char; 4];
        // SAFETY: `small` has 4 bytes and 4 is passed.
        let s = unsafe {
            (a.serialized_fmu_state_size)(i.c, st, &mut size);
            (a.serialize_fmu_state)(i.c, st, small.as_mut_ptr(), small.len())
        };
        rec.status(
            u,
            "serialization buffer too small",
            "fmi2SerializeFMUstate(c, s, buf, 4)",
            ERROR,
            s,
            &[&i.log],
            "is smaller than the serialized state",
        );
    }
    let i = in_state(u, St::StepComplete);
    let vr = u.outputs()[0];
    let mut d = [0.0f64; 1];
    // SAFETY: one-element arrays.
    let s =
        unsafe { (a.get_directional_derivative)(i.c, &vr, 1, &vr, 1, d.as_ptr(), d.as_mut_ptr()) };
    if u.id == abi::PLANT {
        // The plant provides directional derivatives (outputs = states w.r.t. states).
        rec.status(
            u,
            "directional derivative provided",
            "fmi2GetDirectionalDerivative(c, ...)",
            OK,
            s,
            &[&i.log],
            "",
        );
    } else {
        rec.status(
            u,
            "directional derivative not provided",
            "fmi2GetDirectionalDerivative(c, ...)",
            ERROR,
            s,
            &[&i.log],
            "providesDirectionalDerivative=\"false\"",
        );
    }
    let i = in_state(u, St::StepComplete);
    let order = [1 as c_int];
    // SAFETY: one-element arrays.
    let s = unsafe { (a.set_real_input_derivatives)(i.c, &vr, 1, order.as_ptr(), d.as_ptr()) };
    rec.status(
        u,
        "input derivatives not supported",
        "fmi2SetRealInputDerivatives(c, ...)",
        ERROR,
        s,
        &[&i.log],
        "canInterpolateInputs=\"false\"",
    );
    let i = in_state(u, St::StepComplete);
    // SAFETY: one-element arrays.
    let s = unsafe { (a.get_real_output_derivatives)(i.c, &vr, 1, order.as_ptr(), d.as_mut_ptr()) };
    rec.status(
        u,
        "output derivatives not supported",
        "fmi2GetRealOutputDerivatives(c, ...)",
        ERROR,
        s,
        &[&i.log],
        "maxOutputDerivativeOrder=\"0\"",
    );
}
