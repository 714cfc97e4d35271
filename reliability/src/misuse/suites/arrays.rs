//! NULL and misaligned arrays, unknown value references and wrong types.

use std::ptr;

use crate::abi::{Unit, VarType, ERROR, OK};
use crate::misuse::record::Recorder;
use crate::misuse::states::{in_state, St};

pub(super) fn arrays_and_references(rec: &mut Recorder, u: &Unit) {
    // Any unit: its first Real output and first Real input stand for every variable (the
    // checks are the glue's, the same code for every unit).
    let (input, input_vr) = u
        .vars
        .iter()
        .find(|v| v.causality == "input" && v.ty == VarType::Real)
        .map(|v| (v.name.clone(), v.vr))
        .expect("a Real input");
    let i = in_state(u, St::StepComplete);
    let vr = u.outputs()[0];
    let mut v = [0.0f64; 2];
    let a = &u.api;
    // SAFETY: every non-NULL pointer points to a live buffer of the length passed; the NULL
    // arrays are refused by the unit before any access.
    unsafe {
        rec.status(
            u,
            "NULL value-reference array",
            "fmi2GetReal(c, NULL, 1, v)",
            ERROR,
            (a.get_real)(i.c, ptr::null(), 1, v.as_mut_ptr()),
            &[&i.log],
            "argument vr[] is NULL (n = 1)",
        );
        let i = in_state(u, St::StepComplete);
        rec.status(
            u,
            "NULL value array",
            "fmi2GetReal(c, vr, 1, NULL)",
            ERROR,
            (a.get_real)(i.c, &vr, 1, ptr::null_mut()),
            &[&i.log],
            "argument value[] is NULL (n = 1)",
        );
        let i = in_state(u, St::StepComplete);
        rec.status(
            u,
            "NULL value array to fmi2SetReal",
            "fmi2SetReal(c, vr, 1, NULL)",
            ERROR,
            (a.set_real)(i.c, &vr, 1, ptr::null()),
            &[&i.log],
            "argument value[] is NULL (n = 1)",
        );
    }
    let i = in_state(u, St::StepComplete);
    // SAFETY: with `nvr = 0` the unit never looks at the arrays; `odd` points one byte into
    // the live `buf`, and the unit refuses it as misaligned before reading.
    unsafe {
        rec.status(
            u,
            "nvr = 0 with NULL arrays (allowed)",
            "fmi2GetReal(c, NULL, 0, NULL)",
            OK,
            (a.get_real)(i.c, ptr::null(), 0, ptr::null_mut()),
            &[&i.log],
            "",
        );
        let buf = [0u32; 4];
        let odd = (buf.as_ptr() as *const u8).add(1).cast::<u32>();
        rec.status(
            u,
            "misaligned value-reference array",
            "fmi2GetReal(c, vr+1 byte, 1, v)",
            ERROR,
            (a.get_real)(i.c, odd, 1, v.as_mut_ptr()),
            &[&i.log],
            "argument vr[] is misaligned",
        );
    }
    let i = in_state(u, St::StepComplete);
    // SAFETY: `vr` and `v` are live, and the unit refuses `nvr = SIZE_MAX` by its length
    // check before reading any element.
    unsafe {
        rec.status(
            u,
            "nvr = SIZE_MAX",
            "fmi2GetReal(c, vr, SIZE_MAX, v)",
            ERROR,
            (a.get_real)(i.c, &vr, usize::MAX, v.as_mut_ptr()),
            &[&i.log],
            "is too large",
        );
    }
    let unknown = u.unknown_vr();
    let i = in_state(u, St::StepComplete);
    let (s, _) = i.get_real(&[unknown]);
    rec.status(
        u,
        "unknown value reference",
        &format!("fmi2GetReal(c, [{unknown}], 1, v)"),
        ERROR,
        s,
        &[&i.log],
        &format!("unknown value reference {unknown}"),
    );
    let i = in_state(u, St::StepComplete);
    let s = i.set_real(&[input_vr.min(vr) + 10_000], &[0.0]);
    rec.status(
        u,
        "unknown value reference to fmi2SetReal",
        "fmi2SetReal(c, [vr + 10000], 1, v)",
        ERROR,
        s,
        &[&i.log],
        "unknown value reference",
    );
    let i = in_state(u, St::StepComplete);
    let (s, _) = i.get_real(&[vr, unknown]);
    rec.status(
        u,
        "unknown value reference after a valid one",
        &format!("fmi2GetReal(c, [{vr}, {unknown}], 2, v)"),
        ERROR,
        s,
        &[&i.log],
        "unknown value reference",
    );
    // Wrong variable types.
    let x = u
        .vars
        .iter()
        .find(|v| v.causality == "output")
        .map(|v| v.name.clone())
        .unwrap_or_default();
    let i = in_state(u, St::StepComplete);
    let (s, _) = i.get_integer(&[vr]);
    rec.status(
        u,
        "Real variable read as Integer",
        &format!("fmi2GetInteger(c, [{vr}], ...)"),
        ERROR,
        s,
        &[&i.log],
        &format!("is the Real variable \"{x}\", not of type Integer"),
    );
    let i = in_state(u, St::StepComplete);
    let (s, _) = i.get_boolean(&[vr]);
    rec.status(
        u,
        "Real variable read as Boolean",
        &format!("fmi2GetBoolean(c, [{vr}], ...)"),
        ERROR,
        s,
        &[&i.log],
        "not of type Boolean",
    );
    let i = in_state(u, St::StepComplete);
    let (s, _) = i.get_string(&[vr]);
    rec.status(
        u,
        "Real variable read as String",
        &format!("fmi2GetString(c, [{vr}], ...)"),
        ERROR,
        s,
        &[&i.log],
        "not of type String",
    );
    let i = in_state(u, St::Instantiated);
    let s = i.set_integer(&[input_vr], &[1]);
    rec.status(
        u,
        "Real input set as Integer",
        &format!("fmi2SetInteger(c, [{input}], [1])"),
        ERROR,
        s,
        &[&i.log],
        "not of type Integer",
    );
    let i = in_state(u, St::Instantiated);
    let s = i.set_boolean(&[input_vr], &[1]);
    rec.status(
        u,
        "Real input set as Boolean",
        &format!("fmi2SetBoolean(c, [{input}], [true])"),
        ERROR,
        s,
        &[&i.log],
        "not of type Boolean",
    );
}
