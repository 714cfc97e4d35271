//! The controller's waypoint strings: malformed, not UTF-8, NULL, and a refused string that
//! keeps the old value.

use std::ffi::c_char;
use std::ptr;

use crate::abi::{status_name, Unit, ERROR};
use crate::misuse::record::shorten;
use crate::misuse::record::Recorder;
use crate::misuse::states::{in_state, St};

/// Waypoint strings that must be refused: (case, text, needle).
pub fn bad_waypoints() -> Vec<(&'static str, String, &'static str)> {
    let five_mb = "100,0,5;".repeat(5 * 1024 * 1024 / 8);
    let many = (0..10_001)
        .map(|k| format!("{},0,5", k * 10))
        .collect::<Vec<_>>()
        .join(";");
    vec![
        ("waypoints empty", String::new(), "`waypoints`"),
        ("waypoints blank", "   \n  ".into(), "`waypoints`"),
        ("waypoints one point", "0,0,5".into(), "`waypoints`"),
        (
            "waypoints two coordinates",
            "0,0;100,0".into(),
            "`waypoints`",
        ),
        ("waypoints not numbers", "a,b,c;d,e,f".into(), "`waypoints`"),
        (
            "waypoints NaN coordinate",
            "0,0,5;nan,0,5".into(),
            "`waypoints`",
        ),
        (
            "waypoints inf coordinate",
            "0,0,5;inf,0,5".into(),
            "`waypoints`",
        ),
        (
            "waypoints empty point",
            "0,0,5;;100,0,5".into(),
            "`waypoints`",
        ),
        (
            "waypoints repeated point",
            "0,0,5;0,0,5".into(),
            "`waypoints`",
        ),
        ("waypoints 10,001 points", many, "`waypoints`"),
        ("waypoints 5 MB", five_mb, "`waypoints`"),
    ]
}

pub(super) fn controller_strings(rec: &mut Recorder, u: &Unit) {
    for (case, text, needle) in bad_waypoints() {
        let i = in_state(u, St::Instantiated);
        let s = i.set_string(&[u.vr("waypoints")], &[text.as_str()]);
        let call = format!(
            "fmi2SetString(c, [waypoints], [\"{}\"]) ({} bytes)",
            shorten(&text.replace('\n', "\\n"), 24),
            text.len()
        );
        rec.status(u, case, &call, ERROR, s, &[&i.log], needle);
    }
    let i = in_state(u, St::Instantiated);
    let s = i.set_string_bytes(u.vr("waypoints"), b"0,0,5;\xff\xfe,0,5");
    rec.status(
        u,
        "waypoints not UTF-8",
        "fmi2SetString(c, [waypoints], [\"0,0,5;\\xff\\xfe,0,5\"])",
        ERROR,
        s,
        &[&i.log],
        "argument value[] is not valid UTF-8",
    );
    let i = in_state(u, St::Instantiated);
    let p: *const c_char = ptr::null();
    let vr = u.vr("waypoints");
    // SAFETY: one vr, one (NULL) string pointer.
    let s = unsafe { (u.api.set_string)(i.c, &vr, 1, &p) };
    rec.status(
        u,
        "NULL string",
        "fmi2SetString(c, [waypoints], [NULL])",
        ERROR,
        s,
        &[&i.log],
        "value[0] is NULL",
    );
    // A refused string leaves the previous value in place.
    let i = in_state(u, St::Instantiated);
    let (_, before) = i.get_string(&[vr]);
    let _ = i.reset();
    let s = i.set_string(&[vr], &["0,0,5;broken"]);
    let _ = i.reset();
    let (s2, after) = i.get_string(&[vr]);
    let _ = s2;
    rec.outcome(
        u,
        "refused string keeps the old value",
        "fmi2SetString(bad) → Error; fmi2Reset; fmi2GetString",
        "unchanged",
        if s == ERROR && before == after {
            "unchanged"
        } else {
            "changed"
        },
        &[&i.log],
        "`waypoints`",
    );
    // printf directives in a refused string are passed as data (the log format is "%s").
    let i = in_state(u, St::Instantiated);
    let s = i.set_string(&[vr], &["%s%n%s%n;%x,%p,%n"]);
    rec.status(
        u,
        "printf directives in a waypoint string",
        "fmi2SetString(c, [waypoints], [\"%s%n%s%n;%x,%p,%n\"])",
        ERROR,
        s,
        &[&i.log],
        "%",
    );
    // A long valid string (9,000 waypoints, ~150 kB) is accepted and the mission initialises.
    let long = (0..9_000)
        .map(|k| format!("{},{},5", k * 20, if k % 2 == 0 { 0 } else { 20 }))
        .collect::<Vec<_>>()
        .join(";");
    let i = in_state(u, St::Instantiated);
    let s = i.set_string(&[vr], &[long.as_str()]).max(i.initialize());
    let stepped = i.do_step(0.0, 0.02);
    rec.outcome(
        u,
        "9,000 valid waypoints (150 kB)",
        "fmi2SetString(c, [waypoints], [...]); initialize; fmi2DoStep",
        "fmi2OK",
        &status_name(s.max(stepped)),
        &[&i.log],
        "",
    );
}
