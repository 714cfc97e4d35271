//! The generated vehicle code is meant to be read: it is laid out as rustfmt would, within 100
//! columns, every output line cites the equation it comes from, and a small real piece of the
//! vehicle (kinematics and restoring forces with their Jacobian) is pinned in a golden file
//! (regenerate with `BLESS=1 cargo test -p model --test generated_code`).

use std::path::{Path, PathBuf};

use codegen::{emit, Argument, Function, Module, Output};

#[path = "../build/physics.rs"]
#[allow(dead_code)]
mod physics;

include!("../src/vehicle/table.rs");

macro_rules! parameter_names {
    ($($field:ident, $unit:literal, $doc:literal;)*) => {
        const PARAMETER_NAMES: &[&str] = &[$(stringify!($field),)*];
    };
}
vehicle_parameter_table!(parameter_names);

const GENERATED: &str = include_str!(concat!(env!("OUT_DIR"), "/vehicle_generated.rs"));
const PHYSICS: &str = include_str!("../build/physics.rs");

fn manifest_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// rustfmt leaves `text` unchanged.
fn assert_rustfmt_fixed_point(text: &str, what: &str) {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("model_rustfmt_check");
    codegen::testing::assert_rustfmt_fixed_point(text, what, &dir);
}

#[test]
fn generated_module_is_rustfmt_formatted_within_100_columns() {
    codegen::testing::assert_within_100_columns(GENERATED, "vehicle_generated.rs");
    assert_rustfmt_fixed_point(GENERATED, "vehicle_generated");
}

/// Every assignment to an output cites `model/build/physics.rs:N`, and line N is where an
/// expression is named (the equation), so the citations cannot silently drift.
#[test]
fn every_output_line_cites_a_named_equation_of_physics_rs() {
    let physics_lines: Vec<&str> = PHYSICS.lines().collect();
    let mut outputs = 0;
    let mut previous = "";
    for line in GENERATED.lines() {
        let t = line.trim_start();
        let is_output = t.contains("] = ")
            && !t.starts_with("let ")
            && !t.starts_with("//")
            && t.split('[').next().is_some_and(|n| !n.contains(' '));
        if is_output {
            outputs += 1;
            let comment = t
                .split_once("; // ")
                .map(|(_, c)| c)
                .or_else(|| previous.trim_start().strip_prefix("// "))
                .unwrap_or_else(|| panic!("output line without a comment: {line}"));
            // Constant entries and plain variables have no equation; everything else does.
            let value = t.split(" = ").nth(1).unwrap_or("").trim_end_matches(';');
            let value = value.split(';').next().unwrap_or("");
            let is_constant = value.parse::<f64>().is_ok() || value.starts_with('(');
            if let Some((_, at)) = comment.rsplit_once("model/build/physics.rs:") {
                let n: usize = at.trim().parse().expect("a line number");
                let cited = physics_lines
                    .get(n - 1)
                    .unwrap_or_else(|| panic!("{line}: physics.rs has no line {n}"));
                assert!(
                    cited.contains(".named("),
                    "{line}: physics.rs:{n} names no expression: {cited}"
                );
            } else {
                assert!(is_constant, "output without an equation: {line}");
            }
        }
        previous = line;
    }
    assert!(outputs > 300, "only {outputs} output lines found");
}

/// Kinematics `η' = J(η) ν` and the restoring forces `g(η)` with `∂g/∂(φ, θ)`: small, but the
/// real equations, parameters, precompute split, fused `sin_cos` and carried names.
fn vehicle_piece() -> String {
    let v = physics::Vehicle::new(PARAMETER_NAMES);
    let arg = |name: &str, doc: &str, vars: &[codegen::Sym]| Argument {
        name: name.into(),
        doc: doc.into(),
        vars: vars.to_vec(),
    };
    let g = v.restoring();
    let angles = [v.eta[3].clone(), v.eta[4].clone()];
    let functions = vec![
        Function {
            name: "kinematics".into(),
            doc: "Kinematics `η' = J(η) ν` (no parameters).".into(),
            params: None,
            inputs: vec![
                arg("eta", "pose `[x y z φ θ ψ]` (m, rad)", &v.eta),
                arg("nu", "body velocity `[u v w p q r]` (m/s, rad/s)", &v.nu),
            ],
            outputs: vec![Output::vector(
                "eta_dot",
                "`η'` (m/s, rad/s)",
                v.kinematics(),
            )],
        },
        Function {
            name: "restoring".into(),
            doc: "Restoring forces `g(η)` (N, N·m) and their derivatives by roll and pitch.".into(),
            params: Some(arg(
                "params",
                "vehicle parameters in table order",
                &v.params,
            )),
            inputs: vec![arg("eta", "pose `[x y z φ θ ψ]` (m, rad)", &v.eta)],
            outputs: vec![
                Output::vector("g", "`g(η)`", g.clone()),
                Output::jacobian("dg", "`∂g/∂(φ, θ)`", &g, &angles),
            ],
        },
    ];
    let module = Module {
        header: "Golden file of model/tests/generated_code.rs: a piece of the vehicle as the \
                 generator emits it. Do not edit; rerun the test with BLESS=1."
            .into(),
        functions,
        elementary: Some(physics::ELEMENTARY_FUNCTIONS.into()),
        ..Module::default()
    };
    emit(&module).expect("emits").0
}

#[test]
fn vehicle_piece_matches_golden_file() {
    let text = vehicle_piece();
    let golden = manifest_dir().join("tests/golden/kinematics_restoring.rs");
    if std::env::var_os("BLESS").is_some() {
        std::fs::write(&golden, &text).unwrap();
    }
    let want = std::fs::read_to_string(&golden).expect("golden file (run with BLESS=1)");
    assert_eq!(
        text, want,
        "emitted text changed; inspect and rerun with BLESS=1 if intended"
    );
    codegen::testing::assert_within_100_columns(&text, "golden");
    assert_rustfmt_fixed_point(&text, "kinematics_restoring");
    assert!(Path::new(&golden).exists());
}

/// The generated vehicle code takes its trigonometry from `crate::trig` only (the crate's one
/// choice, shared with the hand-written plant and controller code), never from `f64`'s methods.
#[test]
fn generated_code_calls_the_crates_trig_only() {
    for method in [
        ".sin_cos()",
        ".sin()",
        ".cos()",
        ".tan()",
        ".atan(",
        ".atan2(",
    ] {
        assert!(
            !GENERATED.contains(method),
            "generated code calls `{method}`"
        );
    }
    let calls = GENERATED
        .matches(&format!("{}::sin_cos(", physics::ELEMENTARY_FUNCTIONS))
        .count();
    assert!(
        calls >= 20,
        "only {calls} sin_cos calls through the crate's trig"
    );
}
