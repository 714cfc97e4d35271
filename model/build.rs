//! Generates the vehicle's straight-line code from its symbolic equations.
//!
//! Inputs: `build/physics.rs` (the equations), `src/vehicle/table.rs` (parameter order),
//! `presets/remus100.toml` (only for the `baked` benchmark variant), and the `codegen` crate's
//! templates (a change there rebuilds `codegen`, which reruns this script).
//! Output: `$OUT_DIR/vehicle_generated.rs`, written only when its text changes. Set
//! `MODEL_CODEGEN_DUMP=<dir>` to also copy it somewhere visible.

#[path = "build/physics.rs"]
mod physics;

use std::path::PathBuf;

use codegen::{
    emit, Argument, ConstValue, Constant, Function, Mode, Module, Output, Sym, SymMatrix, VarKind,
};

include!("src/vehicle/table.rs");

macro_rules! parameter_names {
    ($($field:ident, $unit:literal, $doc:literal;)*) => {
        const PARAMETER_NAMES: &[&str] = &[$(stringify!($field),)*];
        const PARAMETER_DOCS: &[&str] = &[$($doc,)*];
    };
}
vehicle_parameter_table!(parameter_names);

/// Parameters that are zero for a port/starboard-symmetric vehicle with its body origin at the
/// centre of buoyancy (see `rhs_symmetric`).
const SYMMETRIC_ZERO_PARAMETERS: &[&str] = &["y_g", "x_b", "y_b", "z_b", "I_xy", "I_yz"];

fn arg(name: &str, doc: &str, vars: &[Sym]) -> Argument {
    Argument {
        name: name.into(),
        doc: doc.into(),
        vars: vars.to_vec(),
    }
}

fn main() {
    for path in [
        "build.rs",
        "build/physics.rs",
        "src/vehicle/table.rs",
        "presets/remus100.toml",
        "presets/waypoints.txt",
    ] {
        println!("cargo:rerun-if-changed={path}");
    }
    println!("cargo:rerun-if-env-changed=MODEL_CODEGEN_DUMP");
    casadi_baseline();

    let v = physics::Vehicle::new(PARAMETER_NAMES);
    let params = arg(
        "params",
        "vehicle parameters in `PARAMETERS` order",
        &v.params,
    );
    let state = v.state();
    let x = arg(
        "x",
        "state `[x y z φ θ ψ u v w p q r]` (m, rad, m/s, rad/s)",
        &state,
    );
    let u_in = arg(
        "u_in",
        "inputs `[thrust (N), stern_plane (rad), rudder (rad)]`",
        &v.u_in,
    );
    let current = arg(
        "current",
        "ocean current in NED `[north, east, down]` (m/s)",
        &v.current,
    );
    let eta = arg("eta", "pose `[x y z φ θ ψ]` (m, rad)", &v.eta);
    let nu = arg("nu", "body velocity `[u v w p q r]` (m/s, rad/s)", &v.nu);

    let rhs = v.rhs();
    let (m_eta, c_eta, d_eta, g_eta, b_eta) = v.earth_fixed();
    let eta_dot = v.kinematics();

    // Law 4's regressor: τ = Y(η, ν, η̇_r, η̈_r) θ + τ_0, by symbolic differentiation of the
    // earth-fixed force with respect to the estimated coefficients (no hand-derived Y).
    let runtime_vars = |prefix: &str| -> Vec<Sym> {
        ["x", "y", "z", "phi", "theta", "psi"]
            .iter()
            .map(|c| v.graph.var(&format!("{prefix}_{c}"), VarKind::Runtime))
            .collect()
    };
    let eta_dot_r = runtime_vars("eta_dot_r");
    let eta_ddot_r = runtime_vars("eta_ddot_r");
    let theta = v.adaptive_coefficients();
    let tau_r = v.reference_force(&eta_dot_r, &eta_ddot_r);
    let tau_known = v.known_force(&tau_r, &theta);

    // The same rhs with the REMUS 100 preset baked in as constants: a benchmark baseline that
    // shows what the precompute split costs.
    let preset: toml::Table = std::fs::read_to_string("presets/remus100.toml")
        .expect("read presets/remus100.toml")
        .parse()
        .expect("presets/remus100.toml is TOML");
    let bake: Vec<(Sym, Sym)> = PARAMETER_NAMES
        .iter()
        .zip(&v.params)
        .map(|(name, sym)| {
            let value = preset
                .get(*name)
                .and_then(|t| t.as_float().or(t.as_integer().map(|i| i as f64)))
                .unwrap_or_else(|| panic!("preset lacks `{name}`"));
            (sym.clone(), v.graph.constant(value))
        })
        .collect();
    let rhs_baked = v.graph.substitute(&rhs, &bake);

    // Most vehicles are port/starboard symmetric with the origin at the centre of buoyancy.
    // Folding those zeros in (values of all other parameters stay run-time inputs) decouples
    // the lateral and longitudinal blocks of M⁻¹; `Vehicle::new` picks this variant when the
    // parameters fit the pattern.
    let symmetric_zeros: Vec<(Sym, Sym)> = SYMMETRIC_ZERO_PARAMETERS
        .iter()
        .map(|name| (v.p(name), v.graph.constant(0.0)))
        .collect();
    let rhs_symmetric = v.graph.substitute(&rhs, &symmetric_zeros);
    // The same zeros in the Jacobian: differentiating the specialised rhs is the same as
    // specialising the Jacobian, and folds away what the zeros remove.
    let rhs_jacobian_symmetric_outputs = jacobian_outputs(&v, &rhs_symmetric, &state);

    // Seeded products for the FMUs' directional and adjoint derivatives: one forward sweep for
    // `J v`, one reverse sweep for `wᵀ J`, instead of the whole Jacobian.
    let seeds = |prefix: &str, of: &[Sym]| -> Vec<Sym> {
        of.iter()
            .map(|s| {
                v.graph
                    .var(&format!("{prefix}_{}", s.to_text()), VarKind::Runtime)
            })
            .collect()
    };
    let x_dir = seeds("dir", &state);
    let u_dir = seeds("dir", &v.u_in);
    let weight = seeds("weight", &state);
    let tangent_seeds: Vec<(Sym, Sym)> = state
        .iter()
        .chain(&v.u_in)
        .cloned()
        .zip(x_dir.iter().chain(&u_dir).cloned())
        .collect();
    let jvp = v.graph.forward(&rhs, &tangent_seeds, "dir");
    let wrt: Vec<Sym> = state.iter().chain(&v.u_in).cloned().collect();
    let vjp = v.graph.reverse(&rhs, &weight, &wrt);
    let jvp_symmetric = v.graph.substitute(&jvp, &symmetric_zeros);
    let vjp_symmetric = v.graph.substitute(&vjp, &symmetric_zeros);
    let x_dir_arg = arg("x_dir", "state direction `v_x`", &x_dir);
    let u_dir_arg = arg("u_dir", "input direction `v_u`", &u_dir);
    let weight_arg = arg("weight", "weights `w` of the state derivatives", &weight);
    let jvp_function = |name: &str, doc: &str, f: &[Sym], jv: &[Sym]| Function {
        name: name.into(),
        doc: doc.into(),
        params: Some(params.clone()),
        inputs: vec![
            x.clone(),
            u_in.clone(),
            current.clone(),
            x_dir_arg.clone(),
            u_dir_arg.clone(),
        ],
        outputs: vec![
            Output::vector("dx", "state derivative `x'`", f.to_vec()),
            Output {
                labels: f
                    .iter()
                    .map(|fi| format!("J v of {}", fi.name().unwrap_or_default()))
                    .collect(),
                sources: f.to_vec(),
                ..Output::vector("jv", "`∂f/∂x v_x + ∂f/∂u_in v_u`", jv.to_vec())
            },
        ],
    };
    let vjp_function = |name: &str, doc: &str, f: &[Sym], wj: &[Sym]| Function {
        name: name.into(),
        doc: doc.into(),
        params: Some(params.clone()),
        inputs: vec![x.clone(), u_in.clone(), current.clone(), weight_arg.clone()],
        outputs: vec![
            Output::vector("dx", "state derivative `x'`", f.to_vec()),
            adjoint_output("wjx", "`wᵀ ∂f/∂x`", f, &wj[..12], &state),
            adjoint_output("wju", "`wᵀ ∂f/∂u_in`", f, &wj[12..], &v.u_in),
        ],
    };
    let seeded_products = vec![
        jvp_function(
            "rhs_jvp",
            "The right-hand side and its directional derivative `J v` (one forward sweep).",
            &rhs,
            &jvp,
        ),
        jvp_function(
            "rhs_jvp_symmetric",
            "`rhs_jvp` for a port/starboard-symmetric vehicle (see `rhs_symmetric`).",
            &rhs_symmetric,
            &jvp_symmetric,
        ),
        vjp_function(
            "rhs_vjp",
            "The right-hand side and the adjoint product `wᵀ J` (one reverse sweep).",
            &rhs,
            &vjp,
        ),
        vjp_function(
            "rhs_vjp_symmetric",
            "`rhs_vjp` for a port/starboard-symmetric vehicle (see `rhs_symmetric`).",
            &rhs_symmetric,
            &vjp_symmetric,
        ),
    ];

    let mut functions = vec![
        Function {
            name: "rhs".into(),
            doc: "The plant right-hand side `x' = f(x, u_in, v_c)`.".into(),
            params: Some(params.clone()),
            inputs: vec![x.clone(), u_in.clone(), current.clone()],
            outputs: vec![Output::vector("dx", "state derivative `x'`", rhs.clone())],
        },
        Function {
            name: "rhs_symmetric".into(),
            doc: "`rhs` for a port/starboard-symmetric vehicle with its origin at the centre of \
                  buoyancy (the parameters in `SYMMETRIC_ZERO_PARAMETERS` are zero)."
                .into(),
            params: Some(params.clone()),
            inputs: vec![x.clone(), u_in.clone(), current.clone()],
            outputs: vec![Output::vector("dx", "state derivative `x'`", rhs_symmetric)],
        },
        Function {
            name: "rhs_jacobian".into(),
            doc: "The right-hand side with its Jacobians `∂f/∂x` and `∂f/∂u_in` (forward-mode AD \
                  through the relative velocity and the down axis; structural zeros are \
                  constants)."
                .into(),
            params: Some(params.clone()),
            inputs: vec![x.clone(), u_in.clone(), current.clone()],
            outputs: jacobian_outputs(&v, &rhs, &state),
        },
        Function {
            name: "rhs_jacobian_symmetric".into(),
            doc: "`rhs_jacobian` for a port/starboard-symmetric vehicle with its origin at the \
                  centre of buoyancy (the parameters in `SYMMETRIC_ZERO_PARAMETERS` are zero)."
                .into(),
            params: Some(params.clone()),
            inputs: vec![x.clone(), u_in.clone(), current.clone()],
            outputs: rhs_jacobian_symmetric_outputs,
        },
        Function {
            name: "earth_fixed".into(),
            doc: "Earth-fixed terms `M_η, C_η, D_η, g_η, B_η` at `(η, ν)`, no current.".into(),
            params: Some(params.clone()),
            inputs: vec![eta.clone(), nu.clone()],
            outputs: vec![
                Output::matrix("m_eta", "`M_η = J⁻ᵀ M J⁻¹`", &m_eta),
                Output::matrix("c_eta", "`C_η = J⁻ᵀ (C − M J⁻¹ J') J⁻¹`", &c_eta),
                Output::matrix("d_eta", "`D_η = J⁻ᵀ D J⁻¹`", &d_eta),
                Output::vector("g_eta", "`g_η = J⁻ᵀ g`", g_eta),
                Output::matrix(
                    "b_eta",
                    "`B_η = J⁻ᵀ B` (columns thrust, stern plane, rudder)",
                    &b_eta,
                ),
            ],
        },
        Function {
            name: "adaptive_regressor".into(),
            doc: "Law 4's regressor: `τ = M_η η̈_r + (C_η + D_η) η̇_r + g_η = Y θ + τ_0` at \
                  `(η, ν)`, with `θ` the coefficients in `ADAPTIVE_COEFFICIENTS` (symbolic \
                  `Y = ∂τ/∂θ`; `τ_0` is the rigid-body and restoring part)."
                .into(),
            params: Some(params.clone()),
            inputs: vec![
                eta.clone(),
                nu.clone(),
                arg(
                    "eta_dot_r",
                    "reference velocity `η̇_r` (m/s, rad/s)",
                    &eta_dot_r,
                ),
                arg(
                    "eta_ddot_r",
                    "reference acceleration `η̈_r` (m/s², rad/s²)",
                    &eta_ddot_r,
                ),
            ],
            outputs: vec![
                Output::jacobian("y", "`Y = ∂τ/∂θ` (6 × N_θ, row-major)", &tau_r, &theta),
                Output::vector("tau_known", "`τ_0 = τ|_{θ=0}` (N, N·m)", tau_known),
            ],
        },
        Function {
            name: "kinematics".into(),
            doc: "Kinematics `η' = J(η) ν` (no parameters).".into(),
            params: None,
            inputs: vec![eta.clone(), nu.clone()],
            outputs: vec![Output::vector(
                "eta_dot",
                "`η' = J(η) ν` (m/s, rad/s)",
                eta_dot,
            )],
        },
        Function {
            name: "rhs_baked_remus100".into(),
            doc: "`rhs` with the REMUS 100 preset folded in as constants (benchmark baseline)."
                .into(),
            params: None,
            inputs: vec![x, u_in, current],
            outputs: vec![Output::vector("dx", "state derivative `x'`", rhs_baked)],
        },
    ];

    functions.extend(seeded_products);
    let (actuated, actuated_constants) =
        actuated_functions(&v, &params, &nu, &eta_dot_r, &eta_ddot_r);
    functions.extend(actuated);

    // The default mission as one "x,y,z;..." line (comments and line breaks removed), the form
    // an FMU String parameter carries.
    let mission =
        std::fs::read_to_string("presets/waypoints.txt").expect("read presets/waypoints.txt");
    let compact: String = mission
        .lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("");
    // The controller FMU's estimate outputs: every estimated coefficient, then the tied
    // partners; (output name, parameter index, description).
    let estimates: Vec<(String, usize, String)> = physics::ADAPTIVE_COEFFICIENTS
        .iter()
        .copied()
        .chain(physics::ADAPTIVE_TIES.iter().map(|(_, follow)| *follow))
        .map(|name| {
            let i = PARAMETER_NAMES
                .iter()
                .position(|n| *n == name)
                .unwrap_or_else(|| panic!("`{name}` is not a parameter"));
            (
                format!("estimate_{name}"),
                i,
                format!("law 4's estimate of {}", PARAMETER_DOCS[i]),
            )
        })
        .collect();
    // The structure of `[∂f/∂x ∂f/∂u_in]` of the general vehicle: what may be non-zero for some
    // vehicle and state (structural zeros are zero for every vehicle and state).
    let wrt: Vec<Sym> = state.iter().chain(&v.u_in).cloned().collect();
    let jacobian = SymMatrix::jacobian_through(&rhs, &wrt, &v.jacobian_hubs(), Mode::Forward);
    let reachable = v.graph.sparsity(&rhs, &wrt);
    let pattern: Vec<(String, String)> = (0..rhs.len())
        .map(|i| {
            let row: String = (0..wrt.len())
                .map(|j| {
                    let nonzero = !jacobian.get(i, j).is_zero();
                    // Folding may cancel a path; it never creates one.
                    assert!(!nonzero || reachable[i][j], "pattern: ({i}, {j})");
                    if nonzero {
                        'x'
                    } else {
                        '.'
                    }
                })
                .collect();
            (row, format!("∂{}", rhs[i].name().unwrap_or_default()))
        })
        .collect();
    let mut constants = vec![
        Constant {
            name: "REMUS100_VALUES".into(),
            doc: "The REMUS 100 preset's values in parameter order (as parsed from the TOML at \
                  build time)."
                .into(),
            value: ConstValue::F64Array(
                PARAMETER_NAMES
                    .iter()
                    .zip(&bake)
                    .map(|(name, (_, value))| {
                        let value = value.as_const().expect("baked values are constants");
                        (value, (*name).to_string())
                    })
                    .collect(),
            ),
        },
        Constant {
            name: "DEFAULT_WAYPOINTS".into(),
            doc: "`presets/waypoints.txt` as one line, for the FMU `waypoints` parameter.".into(),
            value: ConstValue::Str {
                text: compact,
                break_after: ';',
            },
        },
        Constant {
            name: "SYMMETRIC_ZERO_PARAMETERS".into(),
            doc: "Parameters that `rhs_symmetric` assumes to be zero.".into(),
            value: ConstValue::StrList(
                SYMMETRIC_ZERO_PARAMETERS
                    .iter()
                    .map(|s| s.to_string())
                    .collect(),
            ),
        },
        Constant {
            name: "ADAPTIVE_COEFFICIENTS".into(),
            doc: "The coefficients `adaptive_regressor` differentiates by, in the order of its \
                  columns."
                .into(),
            value: ConstValue::CommentedStrList(
                physics::ADAPTIVE_COEFFICIENTS
                    .iter()
                    .map(|name| {
                        let i = PARAMETER_NAMES
                            .iter()
                            .position(|n| n == name)
                            .unwrap_or_else(|| panic!("`{name}` is not a parameter"));
                        (name.to_string(), PARAMETER_DOCS[i].to_string())
                    })
                    .collect(),
            ),
        },
        Constant {
            name: "ADAPTIVE_ESTIMATES".into(),
            doc: "The controller FMU's estimate outputs `(name, parameter index, description)`: \
                  the estimated coefficients, then their tied partners."
                .into(),
            value: ConstValue::TupleList {
                item_type: "(&str, usize, &str)".into(),
                items: estimates
                    .iter()
                    .map(|(name, i, doc)| {
                        vec![format!("{name:?}"), i.to_string(), format!("{doc:?}")]
                    })
                    .collect(),
            },
        },
        Constant {
            name: "ADAPTIVE_TIES".into(),
            doc: "Symmetric added-mass pairs `(estimated, follows)` of `adaptive_regressor`."
                .into(),
            value: ConstValue::TupleList {
                item_type: "(&str, &str)".into(),
                items: physics::ADAPTIVE_TIES
                    .iter()
                    .map(|(a, b)| vec![format!("{a:?}"), format!("{b:?}")])
                    .collect(),
            },
        },
    ];

    constants.push(Constant {
        name: "RHS_JACOBIAN_PATTERN".into(),
        doc: "Structural non-zeros of `[∂f/∂x ∂f/∂u_in]` (`rhs_jacobian`), a row per state \
              derivative, columns `x y z φ θ ψ u v w p q r thrust stern_plane rudder`: `x` may be \
              non-zero, `.` is zero for every vehicle and state."
            .into(),
        value: ConstValue::CommentedStrList(pattern),
    });
    constants.extend(actuated_constants);

    let module = Module {
        header: "Generated by model/build.rs from model/build/physics.rs through the codegen \
                 templates.\nDo not edit: change the equations or the templates instead. Each \
                 output line cites the line of model/build/physics.rs its equation is on."
            .into(),
        functions,
        constants,
        stats_name: Some("STATS".into()),
        elementary: Some(physics::ELEMENTARY_FUNCTIONS.into()),
    };
    let (text, _) = emit(&module).unwrap_or_else(|e| panic!("codegen: {e}"));

    let out =
        PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR")).join("vehicle_generated.rs");
    write_if_changed(&out, &text);
    if let Some(dir) = std::env::var_os("MODEL_CODEGEN_DUMP") {
        let dir = PathBuf::from(dir);
        std::fs::create_dir_all(&dir).expect("create MODEL_CODEGEN_DUMP");
        write_if_changed(&dir.join("vehicle_generated.rs"), &text);
    }
}

/// `dx`, `∂f/∂x` and `∂f/∂u_in` of a right-hand side `f`: forward sweeps preaccumulated through
/// [`physics::Vehicle::jacobian_hubs`] (the force terms are differentiated once per hub, not once
/// per state; `ν' = M⁻¹ τ` is differentiated as `M⁻¹ ∂τ`, with `M⁻¹` precomputed).
fn jacobian_outputs(v: &physics::Vehicle, f: &[Sym], state: &[Sym]) -> Vec<Output> {
    let wrt: Vec<Sym> = state.iter().chain(&v.u_in).cloned().collect();
    let j = SymMatrix::jacobian_through(f, &wrt, &v.jacobian_hubs(), Mode::Forward);
    let (n, m) = (state.len(), v.u_in.len());
    vec![
        Output::vector("dx", "state derivative `x'`", f.to_vec()),
        Output::jacobian_matrix("dfdx", "`∂f/∂x`", f, state, &j.block(0, 0, f.len(), n)),
        Output::jacobian_matrix("dfdu", "`∂f/∂u_in`", f, &v.u_in, &j.block(0, n, f.len(), m)),
    ]
}

/// `wᵀ ∂f/∂wrt`, each entry labelled with its variable and citing the equation of the
/// accelerations (the rows of `f` that the adjoint sums over are named there and in the
/// kinematics).
fn adjoint_output(name: &str, doc: &str, f: &[Sym], entries: &[Sym], wrt: &[Sym]) -> Output {
    Output {
        labels: wrt
            .iter()
            .map(|x| format!("wᵀ ∂f/∂{}", x.to_text()))
            .collect(),
        sources: vec![f[6].clone(); entries.len()],
        ..Output::vector(name, doc, entries.to_vec())
    }
}

/// The CasADi baseline of the `casadi` bench: `cargo xtask bench` builds a static library of
/// CasADi's C code for the same equations and names it in `CASADI_BASELINE_LIB`; only the benches
/// link it. Without it the bench reports that it skipped the comparison.
fn casadi_baseline() {
    println!("cargo:rustc-check-cfg=cfg(casadi_baseline)");
    println!("cargo:rerun-if-env-changed=CASADI_BASELINE_LIB");
    if let Some(lib) = std::env::var_os("CASADI_BASELINE_LIB").filter(|l| !l.is_empty()) {
        let lib = PathBuf::from(lib);
        println!("cargo:rerun-if-changed={}", lib.display());
        println!("cargo:rustc-link-arg-benches={}", lib.display());
        println!("cargo:rustc-cfg=casadi_baseline");
    }
}

fn write_if_changed(path: &std::path::Path, text: &str) {
    if std::fs::read_to_string(path).ok().as_deref() != Some(text) {
        std::fs::write(path, text).unwrap_or_else(|e| panic!("write {}: {e}", path.display()));
    }
}

/// The controller's terms in the actuated coordinates (see `Vehicle::actuated_terms` in
/// `build/physics.rs`): what laws 1 and 3 need, and the input matrix alone for the laws that
/// need nothing else (PID, law 4), law 4's regressor, and the regressor's structural non-zeros
/// (constants).
fn actuated_functions(
    v: &physics::Vehicle,
    params: &Argument,
    nu: &Argument,
    eta_dot_r: &[Sym],
    eta_ddot_r: &[Sym],
) -> (Vec<Function>, Vec<Constant>) {
    let tangent = v.path_tangent();
    let surge = v.graph.var("b_surge", VarKind::Runtime);
    // The Euler angles' sines and cosines as inputs: the controller computes them once per
    // output for these terms, the kinematics and the reference velocity.
    let trig_names = [
        "trig_sin_phi",
        "trig_cos_phi",
        "trig_sin_theta",
        "trig_cos_theta",
        "trig_sin_psi",
        "trig_cos_psi",
    ];
    let trig: Vec<Sym> = trig_names
        .iter()
        .map(|n| v.graph.var(n, VarKind::Runtime))
        .collect();
    let angles_to_trig: Vec<(Sym, Sym)> = (3..6)
        .flat_map(|k| [(v.eta[k].sin(), k), (v.eta[k].cos(), k)])
        .zip(&trig)
        .map(|((from, _), to)| (from, to.clone()))
        .collect();
    let with_trig = |m: &codegen::SymMatrix| {
        codegen::SymMatrix::from_vec(
            m.rows(),
            m.cols(),
            v.graph.substitute(m.entries(), &angles_to_trig),
        )
    };
    // Laws 1 and 3: the force for the controller's shaped acceleration and γ filter state.
    let shaped: Vec<Sym> = ["shaped_along", "shaped_pitch", "shaped_yaw"]
        .iter()
        .map(|n| v.graph.var(n, VarKind::Runtime))
        .collect();
    let gamma: Vec<Sym> = ["gamma_along", "gamma_pitch", "gamma_yaw"]
        .iter()
        .map(|n| v.graph.var(n, VarKind::Runtime))
        .collect();
    let tau_a = v.graph.substitute(
        &v.actuated_force(&tangent, &shaped, &gamma),
        &angles_to_trig,
    );
    let b_a = with_trig(&v.actuated_input_matrix(&tangent, &surge));
    let eta_dot = v.graph.substitute(&v.kinematics(), &angles_to_trig);
    // The same zeros as `rhs_symmetric` (REMUS and most vehicles): picked by `Vehicle::new`.
    let zeros: Vec<(Sym, Sym)> = SYMMETRIC_ZERO_PARAMETERS
        .iter()
        .map(|name| (v.p(name), v.graph.constant(0.0)))
        .collect();
    let symmetric = |m: &codegen::SymMatrix| {
        codegen::SymMatrix::from_vec(m.rows(), m.cols(), v.graph.substitute(m.entries(), &zeros))
    };
    let tau_a_sym = v.graph.substitute(&tau_a, &zeros);
    let b_a_sym = symmetric(&b_a);
    // Law 4's regressor in the actuated coordinates: `S τ = Y_a θ + τ_0,a`.
    let theta = v.adaptive_coefficients();
    let tau_r_a = v.graph.substitute(
        &v.reference_force_actuated(&tangent, eta_dot_r, eta_ddot_r),
        &angles_to_trig,
    );
    let theta_zero: Vec<(Sym, Sym)> = theta
        .iter()
        .map(|t| (t.clone(), v.graph.constant(0.0)))
        .collect();
    let tau_known_a: Vec<Sym> = v
        .graph
        .substitute(&tau_r_a, &theta_zero)
        .into_iter()
        .zip(["along", "pitch", "yaw"])
        .map(|(t, axis)| t.named(&format!("tau_known_a_{axis}")))
        .collect();
    let tau_r_a_sym = v.graph.substitute(&tau_r_a, &zeros);
    let tau_known_a_sym = v.graph.substitute(&tau_known_a, &zeros);
    // The structural non-zeros of `Y_a`: zero for
    // every vehicle of the variant and every argument, so law 4's Gram matrix skips them.
    let regressor_pattern = |name: &str, variant: &str, tau: &[Sym]| {
        let y = SymMatrix::jacobian(tau, &theta);
        let rows = (0..3)
            .zip(["along-track", "pitch", "yaw"])
            .map(|(r, axis)| {
                let row: String = (0..theta.len())
                    .map(|j| if y.get(r, j).is_zero() { '.' } else { 'x' })
                    .collect();
                (row, format!("{axis} row"))
            })
            .collect();
        Constant {
            name: name.into(),
            doc: format!(
                "Structural non-zeros of `Y_a` ({variant}), a row per actuated row, columns \
                 `ADAPTIVE_COEFFICIENTS`: `x` may be non-zero, `.` is zero for every argument."
            ),
            value: ConstValue::CommentedStrList(rows),
        }
    };
    // The general vehicle's (a symmetric vehicle's regressor has these zeros and more).
    let constants = vec![regressor_pattern(
        "ACTUATED_REGRESSOR_PATTERN",
        "`actuated_regressor`",
        &tau_r_a,
    )];
    let eta_dot_r = arg(
        "eta_dot_r",
        "reference velocity `η̇_r` (m/s, rad/s)",
        eta_dot_r,
    );
    let eta_ddot_r = arg(
        "eta_ddot_r",
        "reference acceleration `η̈_r` (m/s², rad/s²)",
        eta_ddot_r,
    );
    let tangent = arg("tangent", "unit path tangent `t` (NED)", &tangent);
    let shaped = arg(
        "shaped",
        "shaped acceleration `a` in the actuated coordinates (m/s², rad/s², rad/s²)",
        &shaped,
    );
    let gamma = arg(
        "gamma",
        "velocity error `γ` of the controller's filter (m/s, rad/s, rad/s)",
        &gamma,
    );
    let trig = arg(
        "trig",
        "`[sin φ, cos φ, sin θ, cos θ, sin ψ, cos ψ]` of the pose's Euler angles",
        &trig,
    );
    let surge = arg(
        "b_surge",
        "surge speed `B` is evaluated at (m/s, floored by the caller)",
        std::slice::from_ref(&surge),
    );
    let b_a_output = || {
        Output::matrix(
            "b_a",
            "`B_a = S B_η` at the surge `b_surge` (columns thrust, stern plane, rudder)",
            &b_a,
        )
    };
    let functions = vec![
        Function {
            name: "actuated_force".into(),
            doc: "Laws 1 and 3: `τ_a = M_a a + S (C_η + D_η) η' + S g_η − (C_a + D_a) γ` and \
                  `B_a` in the actuated coordinates at `(η, ν)`, no current (`S` from the path \
                  tangent)."
                .into(),
            params: Some(params.clone()),
            inputs: vec![
                trig.clone(),
                nu.clone(),
                tangent.clone(),
                surge.clone(),
                shaped.clone(),
                gamma.clone(),
            ],
            outputs: vec![
                Output::vector("tau_a", "`τ_a` (N, N·m)", tau_a),
                b_a_output(),
            ],
        },
        Function {
            name: "actuated_force_symmetric".into(),
            doc: "`actuated_force` for a port/starboard-symmetric vehicle with its origin at the \
                  centre of buoyancy (the parameters in `SYMMETRIC_ZERO_PARAMETERS` are zero)."
                .into(),
            params: Some(params.clone()),
            inputs: vec![
                trig.clone(),
                nu.clone(),
                tangent.clone(),
                surge.clone(),
                shaped,
                gamma,
            ],
            outputs: vec![
                Output::vector("tau_a", "`τ_a` (N, N·m)", tau_a_sym),
                Output::matrix(
                    "b_a",
                    "`B_a = S B_η` at the surge `b_surge` (columns thrust, stern plane, rudder)",
                    &b_a_sym,
                ),
            ],
        },
        Function {
            name: "actuated_input_matrix".into(),
            doc: "`B_a = S B_η` alone (PID and law 4).".into(),
            params: Some(params.clone()),
            inputs: vec![trig.clone(), tangent.clone(), surge],
            outputs: vec![b_a_output()],
        },
        Function {
            name: "actuated_regressor".into(),
            doc: "Law 4's regressor in the actuated coordinates: `S τ = Y_a θ + τ_0,a` with \
                  `τ = M_η η̈_r + (C_η + D_η) η̇_r + g_η` at `(η, ν)` (`θ` as in \
                  `ADAPTIVE_COEFFICIENTS`, `S` from the path tangent)."
                .into(),
            params: Some(params.clone()),
            inputs: vec![
                trig.clone(),
                nu.clone(),
                eta_dot_r.clone(),
                eta_ddot_r.clone(),
                tangent.clone(),
            ],
            outputs: vec![
                Output::jacobian(
                    "y_a",
                    "`Y_a = ∂(S τ)/∂θ` (3 × N_θ, row-major)",
                    &tau_r_a,
                    &theta,
                ),
                Output::vector("tau_known_a", "`τ_0,a = S τ|_{θ=0}` (N, N·m)", tau_known_a),
            ],
        },
        Function {
            name: "actuated_regressor_symmetric".into(),
            doc: "`actuated_regressor` for a port/starboard-symmetric vehicle with its \
                  origin at the centre of buoyancy (`SYMMETRIC_ZERO_PARAMETERS` are zero)."
                .into(),
            params: Some(params.clone()),
            inputs: vec![
                trig.clone(),
                nu.clone(),
                eta_dot_r,
                eta_ddot_r.clone(),
                tangent.clone(),
            ],
            outputs: vec![
                Output::jacobian(
                    "y_a",
                    "`Y_a = ∂(S τ)/∂θ` (3 × N_θ, row-major)",
                    &tau_r_a_sym,
                    &theta,
                ),
                Output::vector(
                    "tau_known_a",
                    "`τ_0,a = S τ|_{θ=0}` (N, N·m)",
                    tau_known_a_sym,
                ),
            ],
        },
        Function {
            name: "kinematics_trig".into(),
            doc: "`kinematics` from the Euler angles' sines and cosines (no parameters).".into(),
            params: None,
            inputs: vec![trig, nu.clone()],
            outputs: vec![Output::vector(
                "eta_dot",
                "`η' = J(η) ν` (m/s, rad/s)",
                eta_dot,
            )],
        },
    ];
    (functions, constants)
}
