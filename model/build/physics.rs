//! The vehicle's equations, written once, symbolically (see the crate docs for the math).
//!
//! Everything here builds expressions in a `codegen::Graph`; nothing is evaluated. The
//! parameters are symbols too, so the emitted code works for any vehicle of this form, and the
//! emitter moves the parameter-only work (for example `M⁻¹`) into a precompute step.

use std::collections::HashMap;

use codegen::{Graph, Sym, SymMatrix, VarKind};

/// The module whose `sin_cos`, `sin`, `cos` and `tan` the generated code calls
/// (`codegen::Module::elementary`): the crate's one choice of trigonometry, shared with the
/// hand-written plant and controller code.
pub const ELEMENTARY_FUNCTIONS: &str = "crate::trig";

/// All symbols of the vehicle model.
pub struct Vehicle {
    pub graph: Graph,
    /// Parameters in table order.
    pub params: Vec<Sym>,
    by_name: HashMap<&'static str, Sym>,
    /// `η = [x y z φ θ ψ]`.
    pub eta: Vec<Sym>,
    /// `ν = [u v w p q r]` (relative to the earth).
    pub nu: Vec<Sym>,
    /// `[thrust, stern_plane, rudder]`.
    pub u_in: Vec<Sym>,
    /// Current in NED `[north, east, down]`.
    pub current: Vec<Sym>,
}

impl Vehicle {
    pub fn new(parameter_names: &[&'static str]) -> Self {
        let graph = Graph::new();
        let params: Vec<Sym> = parameter_names
            .iter()
            .map(|n| graph.var(n, VarKind::Parameter))
            .collect();
        let by_name = parameter_names
            .iter()
            .copied()
            .zip(params.iter().cloned())
            .collect();
        let vars = |names: &[&str]| -> Vec<Sym> {
            names
                .iter()
                .map(|n| graph.var(n, VarKind::Runtime))
                .collect()
        };
        let eta = vars(&["x", "y", "z", "phi", "theta", "psi"]);
        let nu = vars(&["u", "v", "w", "p", "q", "r"]);
        let u_in = vars(&["thrust", "stern_plane", "rudder"]);
        let current = vars(&["current_north", "current_east", "current_down"]);
        Self {
            graph,
            params,
            by_name,
            eta,
            nu,
            u_in,
            current,
        }
    }

    /// A parameter by its table name.
    ///
    /// # Panics
    /// On a name that is not in the table: a bug in this file, caught at build time.
    pub fn p(&self, name: &str) -> Sym {
        self.by_name
            .get(name)
            .cloned()
            .unwrap_or_else(|| panic!("no parameter `{name}`"))
    }

    fn zero(&self) -> Sym {
        self.graph.constant(0.0)
    }

    /// Trigonometric terms of the Euler angles, each computed once.
    fn trig(&self) -> Trig {
        let (phi, theta, psi) = (&self.eta[3], &self.eta[4], &self.eta[5]);
        let ct = theta.cos();
        let inv_ct = (1.0 / &ct).named("inv_cos_theta");
        let st = theta.sin();
        // Named here, before any matrix that holds them names them after an entry.
        Trig {
            sphi: phi.sin().named("sin_phi"),
            cphi: phi.cos().named("cos_phi"),
            tt: (&st * &inv_ct).named("tan_theta"),
            sth: st.named("sin_theta"),
            cth: ct.named("cos_theta"),
            inv_ct,
            spsi: psi.sin().named("sin_psi"),
            cpsi: psi.cos().named("cos_psi"),
        }
    }

    /// `R(Θ)`, body to NED, ZYX Euler angles (Fossen 2011, eq. 2.18).
    pub fn rotation(&self) -> SymMatrix {
        let t = self.trig();
        let (sf, cf, st, ct, sp, cp) = (&t.sphi, &t.cphi, &t.sth, &t.cth, &t.spsi, &t.cpsi);
        SymMatrix::from_vec(
            3,
            3,
            vec![
                cp * ct,
                -(sp * cf) + cp * st * sf,
                sp * sf + cp * cf * st,
                sp * ct,
                cp * cf + sf * st * sp,
                -(cp * sf) + st * sp * cf,
                -st,
                ct * sf,
                ct * cf,
            ],
        )
    }

    /// `T(Θ)`: body rates to Euler-angle rates; singular at θ = ±90°.
    pub fn transform_t(&self) -> SymMatrix {
        let t = self.trig();
        let (sf, cf, tt, ic) = (&t.sphi, &t.cphi, &t.tt, &t.inv_ct);
        let (one, z) = (self.graph.constant(1.0), self.zero());
        SymMatrix::from_vec(
            3,
            3,
            vec![
                one,
                sf * tt,
                cf * tt,
                z.clone(),
                cf.clone(),
                -sf,
                z,
                sf * ic,
                cf * ic,
            ],
        )
    }

    /// `T(Θ)⁻¹` in closed form.
    pub fn transform_t_inverse(&self) -> SymMatrix {
        let t = self.trig();
        let (sf, cf, st, ct) = (&t.sphi, &t.cphi, &t.sth, &t.cth);
        let (one, z) = (self.graph.constant(1.0), self.zero());
        SymMatrix::from_vec(
            3,
            3,
            vec![
                one,
                z.clone(),
                -st,
                z.clone(),
                cf.clone(),
                ct * sf,
                z,
                -sf,
                ct * cf,
            ],
        )
    }

    /// `J(η) = diag(R, T)`.
    pub fn jacobian_j(&self) -> SymMatrix {
        let z = SymMatrix::zeros(&self.graph, 3, 3);
        SymMatrix::from_blocks(&[&[&self.rotation(), &z], &[&z, &self.transform_t()]])
    }

    /// `J(η)⁻¹ = diag(Rᵀ, T⁻¹)`.
    pub fn jacobian_j_inverse(&self) -> SymMatrix {
        let z = SymMatrix::zeros(&self.graph, 3, 3);
        SymMatrix::from_blocks(&[
            &[&self.rotation().transpose(), &z],
            &[&z, &self.transform_t_inverse()],
        ])
    }

    /// `M_RB = [m I, −m S(r_G); m S(r_G), I_o]`.
    pub fn rigid_body_mass(&self) -> SymMatrix {
        let m = self.p("mass");
        let r_g = [self.p("x_g"), self.p("y_g"), self.p("z_g")];
        let ms = SymMatrix::skew(&r_g).scale(&m);
        let mi = SymMatrix::identity(&self.graph, 3).scale(&m);
        let (ixy, ixz, iyz) = (self.p("I_xy"), self.p("I_xz"), self.p("I_yz"));
        let io = SymMatrix::from_vec(
            3,
            3,
            vec![
                self.p("I_xx"),
                -&ixy,
                -&ixz,
                -&ixy,
                self.p("I_yy"),
                -&iyz,
                -&ixz,
                -&iyz,
                self.p("I_zz"),
            ],
        );
        SymMatrix::from_blocks(&[&[&mi, &(-&ms)], &[&ms, &io]])
    }

    /// `M_A = −[hydrodynamic derivatives]` (Prestero's ten non-zero entries).
    pub fn added_mass(&self) -> SymMatrix {
        let mut a = SymMatrix::zeros(&self.graph, 6, 6);
        for (i, j, name) in [
            (0, 0, "X_udot"),
            (1, 1, "Y_vdot"),
            (1, 5, "Y_rdot"),
            (2, 2, "Z_wdot"),
            (2, 4, "Z_qdot"),
            (3, 3, "K_pdot"),
            (4, 2, "M_wdot"),
            (4, 4, "M_qdot"),
            (5, 1, "N_vdot"),
            (5, 5, "N_rdot"),
        ] {
            a.set(i, j, -self.p(name));
        }
        a
    }

    /// `M = M_RB + M_A`.
    pub fn mass(&self) -> SymMatrix {
        &self.rigid_body_mass() + &self.added_mass()
    }

    /// Fossen's momentum construction of the Coriolis–centripetal matrix of a mass matrix; it
    /// is linear in the mass matrix, so `C_RB + C_A = coriolis(M_RB + M_A)`.
    pub fn coriolis(&self, mass: &SymMatrix, nu: &[Sym]) -> SymMatrix {
        let nu1 = SymMatrix::column(nu[0..3].to_vec());
        let nu2 = SymMatrix::column(nu[3..6].to_vec());
        let m11 = mass.block(0, 0, 3, 3);
        let m12 = mass.block(0, 3, 3, 3);
        let m21 = mass.block(3, 0, 3, 3);
        let m22 = mass.block(3, 3, 3, 3);
        let a = &(&m11 * &nu1) + &(&m12 * &nu2);
        let b = &(&m21 * &nu1) + &(&m22 * &nu2);
        let sa = -&SymMatrix::skew(a.entries());
        let sb = -&SymMatrix::skew(b.entries());
        let z = SymMatrix::zeros(&self.graph, 3, 3);
        SymMatrix::from_blocks(&[&[&z, &sa], &[&sa, &sb]])
    }

    /// The lift coefficients `D` uses: Prestero's combined values minus the part `C_A`
    /// already produces (derived from the momentum construction; see the crate docs).
    /// Parameter-only, so they end up in the precompute step.
    pub fn lift_for_damping(&self) -> HashMap<&'static str, Sym> {
        let p = |n: &str| self.p(n);
        HashMap::from([
            ("Y_uv", p("Y_uv")),
            ("Y_ur", (p("Y_ur") - p("X_udot")).named("Y_ur_lift")),
            ("Z_uw", p("Z_uw")),
            ("Z_uq", (p("Z_uq") + p("X_udot")).named("Z_uq_lift")),
            (
                "M_uw",
                (p("M_uw") - p("X_udot") + p("Z_wdot")).named("M_uw_lift"),
            ),
            ("M_uq", (p("M_uq") + p("Z_qdot")).named("M_uq_lift")),
            (
                "N_uv",
                (p("N_uv") - p("Y_vdot") + p("X_udot")).named("N_uv_lift"),
            ),
            ("N_ur", (p("N_ur") - p("Y_rdot")).named("N_ur_lift")),
        ])
    }

    /// `D(ν)`: quadratic drag and lift, factored so that the force is `−D(ν) ν`.
    pub fn damping(&self, nu: &[Sym]) -> SymMatrix {
        let l = self.lift_for_damping();
        let p = |n: &str| self.p(n);
        let (u, v, w, pp, q, r) = (&nu[0], &nu[1], &nu[2], &nu[3], &nu[4], &nu[5]);
        let mut d = SymMatrix::zeros(&self.graph, 6, 6);
        d.set(0, 0, -(p("X_uu") * u.abs()));
        d.set(1, 1, -(p("Y_vv") * v.abs() + &l["Y_uv"] * u));
        d.set(1, 5, -(p("Y_rr") * r.abs() + &l["Y_ur"] * u));
        d.set(2, 2, -(p("Z_ww") * w.abs() + &l["Z_uw"] * u));
        d.set(2, 4, -(p("Z_qq") * q.abs() + &l["Z_uq"] * u));
        d.set(3, 3, -(p("K_pp") * pp.abs()));
        d.set(4, 2, -(p("M_ww") * w.abs() + &l["M_uw"] * u));
        d.set(4, 4, -(p("M_qq") * q.abs() + &l["M_uq"] * u));
        d.set(5, 1, -(p("N_vv") * v.abs() + &l["N_uv"] * u));
        d.set(5, 5, -(p("N_rr") * r.abs() + &l["N_ur"] * u));
        d
    }

    /// `g(η) = −[f_g + f_b; r_G × f_g + r_B × f_b]` with `f_g = W k`, `f_b = −B k` and `k = Rᵀ[0,0,1]`
    /// the NED "down" axis in body coordinates; written as `−[(W − B) k; (W r_G − B r_B) × k]` so
    /// the parameter-only factors are precomputed.
    pub fn restoring(&self) -> Vec<Sym> {
        let rt = self.rotation().transpose();
        let down = SymMatrix::column(vec![self.zero(), self.zero(), self.graph.constant(1.0)]);
        let k = &rt * &down;
        let weight = (self.p("mass") * self.p("gravity")).named("weight");
        let buoyancy = self.p("buoyancy");
        let net = (&weight - &buoyancy).named("net_weight");
        let arm: Vec<Sym> = ["x", "y", "z"]
            .iter()
            .map(|a| {
                (&weight * self.p(&format!("{a}_g")) - &buoyancy * self.p(&format!("{a}_b")))
                    .named(&format!("restoring_arm_{a}"))
            })
            .collect();
        let force = k.scale(&net);
        let moment = &SymMatrix::skew(&arm) * &k;
        let names = ["g_x", "g_y", "g_z", "g_k", "g_m", "g_n"];
        force
            .entries()
            .iter()
            .chain(moment.entries())
            .zip(names)
            .map(|(e, name)| (-e).named(name))
            .collect()
    }

    /// `B(ν)` (6×3): columns thrust, stern plane, rudder; fins act as `u² δ`.
    pub fn input_matrix(&self, nu: &[Sym]) -> SymMatrix {
        let u2 = nu[0].powi(2);
        let p = |n: &str| self.p(n);
        let mut b = SymMatrix::zeros(&self.graph, 6, 3);
        b.set(0, 0, self.graph.constant(1.0));
        b.set(
            3,
            0,
            (p("K_prop") / p("X_prop")).named("roll_torque_per_thrust"),
        );
        b.set(2, 1, p("Z_uuds") * &u2);
        b.set(4, 1, p("M_uuds") * &u2);
        b.set(1, 2, p("Y_uudr") * &u2);
        b.set(5, 2, p("N_uudr") * &u2);
        b
    }

    /// The plant right-hand side `x' = f(x, u_in, v_c)` (see the crate docs).
    pub fn rhs(&self) -> Vec<Sym> {
        let rt = self.rotation().transpose();
        let current_body = &rt * &SymMatrix::column(self.current.clone());
        let mut nu_r: Vec<Sym> = Vec::with_capacity(6);
        let current_body = current_body.named("current_body");
        for (i, name) in ["u_r", "v_r", "w_r"].iter().enumerate() {
            nu_r.push((&self.nu[i] - current_body.get(i, 0)).named(name));
        }
        nu_r.extend(self.nu[3..6].iter().cloned());
        let nu_r_col = SymMatrix::column(nu_r.clone());
        let m = self.mass();
        let c = self.coriolis(&m, &nu_r);
        let d = self.damping(&nu_r);
        let g = self.restoring();
        let b = self.input_matrix(&nu_r);
        let control = (&b * &SymMatrix::column(self.u_in.clone())).named("control_force");
        let cv = (&c * &nu_r_col).named("coriolis_force");
        let dv = (&d * &nu_r_col).named("damping_force");
        let names = [
            "tau_surge",
            "tau_sway",
            "tau_heave",
            "tau_roll",
            "tau_pitch",
            "tau_yaw",
        ];
        let tau: Vec<Sym> = (0..6)
            .map(|i| (control.get(i, 0) - cv.get(i, 0) - dv.get(i, 0) - &g[i]).named(names[i]))
            .collect();
        let m_inv = m.inverse_spd();
        let m_inv = SymMatrix::from_fn(6, 6, |i, j| {
            m_inv.get(i, j).clone().named(&format!("m_inv_{i}{j}"))
        });
        let nu_r_dot = &m_inv * &SymMatrix::column(tau);
        // The body-frame current turns with the body: d/dt (Rᵀ v_c) = −ω × (Rᵀ v_c).
        let omega = SymMatrix::column(self.nu[3..6].to_vec());
        let turn = &SymMatrix::skew(omega.entries()) * &current_body;
        let eta_dot = self.kinematics();
        let mut out: Vec<Sym> = eta_dot;
        let names = ["u_dot", "v_dot", "w_dot", "p_dot", "q_dot", "r_dot"];
        for i in 0..6 {
            let acc = if i < 3 {
                nu_r_dot.get(i, 0) - turn.get(i, 0)
            } else {
                nu_r_dot.get(i, 0).clone()
            };
            out.push(acc.named(names[i]));
        }
        out
    }

    /// Kinematics `η' = J(η) ν`.
    pub fn kinematics(&self) -> Vec<Sym> {
        let eta_dot = &self.jacobian_j() * &SymMatrix::column(self.nu.clone());
        let names = ["x_dot", "y_dot", "z_dot", "phi_dot", "theta_dot", "psi_dot"];
        eta_dot
            .entries()
            .iter()
            .zip(names)
            .map(|(e, name)| e.clone().named(name))
            .collect()
    }

    /// The state vector `[η, ν]`.
    pub fn state(&self) -> Vec<Sym> {
        self.eta.iter().chain(self.nu.iter()).cloned().collect()
    }

    /// Earth-fixed terms for the controller, at `ν` with no current:
    /// `(M_η, C_η, D_η, g_η, B_η)` (see DESIGN §4).
    pub fn earth_fixed(&self) -> (SymMatrix, SymMatrix, SymMatrix, Vec<Sym>, SymMatrix) {
        let j = self.jacobian_j().named("j");
        let j_inv = self.jacobian_j_inverse().named("j_inv");
        let j_inv_t = j_inv.transpose();
        let eta_dot = SymMatrix::column(self.kinematics());
        // J' = Σ_k ∂J/∂η_k η'_k (only the angles appear in J).
        let mut j_dot = SymMatrix::zeros(&self.graph, 6, 6);
        for k in 3..6 {
            let dj = j.diff(&self.eta[k]).scale(eta_dot.get(k, 0));
            j_dot = &j_dot + &dj;
        }
        let j_dot = j_dot.named("j_dot");
        let m = self.mass().named("m");
        let c = self.coriolis(&m, &self.nu).named("c");
        let d = self.damping(&self.nu).named("d");
        let g = SymMatrix::column(self.restoring());
        let b = self.input_matrix(&self.nu).named("b");
        let jit_m = (&j_inv_t * &m).named("jit_m");
        let m_eta = (&jit_m * &j_inv).named("m_eta");
        let m_j_inv = (&m * &j_inv).named("m_j_inv");
        let c_inner = (&c - &(&m_j_inv * &j_dot)).named("c_inner");
        let c_eta = (&(&j_inv_t * &c_inner).named("jit_c_inner") * &j_inv).named("c_eta");
        let d_eta = (&(&j_inv_t * &d).named("jit_d") * &j_inv).named("d_eta");
        let g_eta = (&j_inv_t * &g).named("g_eta").entries().to_vec();
        let b_eta = (&j_inv_t * &b).named("b_eta");
        (m_eta, c_eta, d_eta, g_eta, b_eta)
    }
}

/// The coefficients law 4 estimates: added mass (one of each symmetric pair), drag and lift.
/// Fin lift (in `B`) multiplies the command the law solves for, so it is not in the regressor.
pub const ADAPTIVE_COEFFICIENTS: &[&str] = &[
    "X_udot", "Y_vdot", "Y_rdot", "Z_wdot", "Z_qdot", "K_pdot", "M_qdot", "N_rdot", "X_uu", "Y_vv",
    "Y_rr", "Z_ww", "Z_qq", "K_pp", "M_ww", "M_qq", "N_vv", "N_rr", "Y_uv", "Y_ur", "Z_uw", "Z_uq",
    "M_uw", "M_uq", "N_uv", "N_ur",
];

/// The earth-fixed axes, for names of per-axis quantities.
const AXES: [&str; 6] = ["x", "y", "z", "phi", "theta", "psi"];

/// Symmetric added-mass pairs `(estimated, follows)`: the second is the first.
pub const ADAPTIVE_TIES: &[(&str, &str)] = &[("Y_rdot", "N_vdot"), ("Z_qdot", "M_wdot")];

impl Vehicle {
    /// The earth-fixed force of Slotine and Li's passivity-based law along a reference motion,
    /// `τ = M_η η̈_r + C_η(η, ν) η̇_r + D_η(η, ν) η̇_r + g_η` (N, N·m), with the tied
    /// added-mass partners replaced by the coefficient that stands for them. It is linear in
    /// [`ADAPTIVE_COEFFICIENTS`]: `τ = Y θ + τ_0` with `Y = ∂τ/∂θ` and `τ_0 = τ|_{θ=0}`
    /// (the rigid-body and restoring part), both obtained symbolically by the caller.
    pub fn reference_force(&self, eta_dot_r: &[Sym], eta_ddot_r: &[Sym]) -> Vec<Sym> {
        let (m_eta, c_eta, d_eta, g_eta, _) = self.earth_fixed();
        let v = SymMatrix::column(eta_dot_r.to_vec());
        let a = SymMatrix::column(eta_ddot_r.to_vec());
        let cd = &c_eta + &d_eta;
        let tau = &(&(&m_eta * &a) + &(&cd * &v)) + &SymMatrix::column(g_eta);
        let ties: Vec<(Sym, Sym)> = ADAPTIVE_TIES
            .iter()
            .map(|(lead, follow)| (self.p(follow), self.p(lead)))
            .collect();
        let tau = self.graph.substitute(tau.entries(), &ties);
        tau.into_iter()
            .zip(AXES)
            .map(|(t, axis)| t.named(&format!("tau_ref_{axis}")))
            .collect()
    }

    /// The estimated coefficients `θ` as parameter symbols, in [`ADAPTIVE_COEFFICIENTS`] order.
    pub fn adaptive_coefficients(&self) -> Vec<Sym> {
        ADAPTIVE_COEFFICIENTS.iter().map(|n| self.p(n)).collect()
    }

    /// `τ_0 = τ|_{θ=0}`: the part of `tau` that no estimated coefficient multiplies (rigid
    /// body, restoring, fin lift), since `tau` is linear in `θ`.
    pub fn known_force(&self, tau: &[Sym], theta: &[Sym]) -> Vec<Sym> {
        let zero: Vec<(Sym, Sym)> = theta
            .iter()
            .map(|t| (t.clone(), self.graph.constant(0.0)))
            .collect();
        self.graph
            .substitute(tau, &zero)
            .into_iter()
            .zip(AXES)
            .map(|(t, axis)| t.named(&format!("tau_known_{axis}")))
            .collect()
    }
}

impl Vehicle {
    /// The nodes through which most of [`Vehicle::rhs`] depends on the state, for a Jacobian
    /// preaccumulated through them (`SymMatrix::jacobian_through`): the linear part of the
    /// relative velocity `ν_r = ν − Rᵀ v_c` (every force term's argument) and the NED down axis
    /// in body coordinates `k = Rᵀ e_z` (the restoring forces' only dependence on the state, so
    /// that `∂ν'/∂k = −M⁻¹ [(W − B) I; S(W r_G − B r_B)]` is a parameter-only, precomputed
    /// factor). The same nodes as in `rhs`, by hash-consing.
    pub fn jacobian_hubs(&self) -> Vec<Sym> {
        let rt = self.rotation().transpose();
        let current_body = &rt * &SymMatrix::column(self.current.clone());
        let down = SymMatrix::column(vec![self.zero(), self.zero(), self.graph.constant(1.0)]);
        let k = &rt * &down;
        (0..3)
            .map(|i| &self.nu[i] - current_body.get(i, 0))
            .chain(k.entries().iter().cloned())
            .collect()
    }
}

struct Trig {
    sphi: Sym,
    cphi: Sym,
    sth: Sym,
    cth: Sym,
    tt: Sym,
    inv_ct: Sym,
    spsi: Sym,
    cpsi: Sym,
}

// -------------------------------------------------------------------------------------------
// Controller terms in the actuated coordinates (`actuated_force`, `actuated_input_matrix`).
// -------------------------------------------------------------------------------------------

impl Vehicle {
    /// The unit path tangent `t` (NED) as run-time symbols, the input of the selection `S`.
    pub fn path_tangent(&self) -> Vec<Sym> {
        ["tangent_x", "tangent_y", "tangent_z"]
            .iter()
            .map(|n| self.graph.var(n, VarKind::Runtime))
            .collect()
    }

    /// `P = J⁻¹ Sᵀ` (6×3), so that `S J⁻ᵀ = Pᵀ` and every actuated term is `Pᵀ (body term) P`:
    /// `S = [tᵀ 0; 0 0 0 0 1 0; 0 0 0 0 0 1]` picks the along-track position, θ and ψ.
    pub fn actuated_projection(&self, tangent: &[Sym]) -> SymMatrix {
        let one = self.graph.constant(1.0);
        let mut s_t = SymMatrix::zeros(&self.graph, 6, 3);
        for (i, t) in tangent.iter().enumerate() {
            s_t.set(i, 0, t.clone());
        }
        s_t.set(4, 1, one.clone());
        s_t.set(5, 2, one);
        (&self.jacobian_j_inverse() * &s_t).named("p_act")
    }

    /// Laws 1 and 3's force in the actuated coordinates in one pass, for the shaped
    /// acceleration `a` and the filter's velocity error `γ` as inputs:
    /// `τ_a = M_a a + S (C_η + D_η) η' + S g_η − (C_a + D_a) γ`
    /// `    = Pᵀ (M (P a − L w) + (C + D) w + g)` with `w = ν − P γ`, `L = J⁻¹ J'`:
    /// with `C_η + D_η = J⁻ᵀ (C + D − M J⁻¹ J') J⁻¹` and `J⁻¹ η' = ν`, `M_a = Pᵀ M P`,
    /// `C_a + D_a = Pᵀ (C + D − M L) P`, `S (C_η + D_η) η' = Pᵀ (C + D − M L) ν` and
    /// `S g_η = Pᵀ g`, applied to their vectors: only matrix–vector products, no 3×3 matrix
    /// is formed.
    pub fn actuated_force(&self, tangent: &[Sym], shaped: &[Sym], gamma: &[Sym]) -> Vec<Sym> {
        let p = self.actuated_projection(tangent);
        let l = self.jacobian_j_inverse_rate();
        let m = self.mass();
        let cd = &self.coriolis(&m, &self.nu) + &self.damping(&self.nu);
        let p_gamma = &p * &SymMatrix::column(gamma.to_vec());
        let w = SymMatrix::column((0..6).map(|i| &self.nu[i] - p_gamma.get(i, 0)).collect());
        let p_a = &p * &SymMatrix::column(shaped.to_vec());
        let body = &(&m * &(&p_a - &(&l * &w))) + &(&cd * &w);
        let body = &body + &SymMatrix::column(self.restoring());
        (&p.transpose() * &body)
            .entries()
            .iter()
            .zip(["along", "pitch", "yaw"])
            .map(|(t, axis)| t.clone().named(&format!("tau_a_{axis}")))
            .collect()
    }

    /// `J⁻¹ J' = diag(Rᵀ Ṙ, T⁻¹ Ṫ)` along `η' = J ν`: `Rᵀ Ṙ = S(ω)` with `ω = [p q r]`
    /// (Fossen 2011, eq. 2.56), `Ṫ = ∂T/∂φ φ' + ∂T/∂θ θ'` differentiated by the graph.
    pub fn jacobian_j_inverse_rate(&self) -> SymMatrix {
        let t = self.transform_t();
        let eta_dot = self.kinematics();
        let t_dot =
            &t.diff(&self.eta[3]).scale(&eta_dot[3]) + &t.diff(&self.eta[4]).scale(&eta_dot[4]);
        let t_inv_t_dot = (&self.transform_t_inverse() * &t_dot).named("t_inv_t_dot");
        let omega_skew = SymMatrix::skew(&self.nu[3..6]);
        let z = SymMatrix::zeros(&self.graph, 3, 3);
        SymMatrix::from_blocks(&[&[&omega_skew, &z], &[&z, &t_inv_t_dot]])
    }

    /// `B_a = S B_η = Pᵀ B(u_b)` (3×3) with `B` evaluated at the surge speed `surge` (the
    /// controller floors it: fins have no authority at rest).
    pub fn actuated_input_matrix(&self, tangent: &[Sym], surge: &Sym) -> SymMatrix {
        let p = self.actuated_projection(tangent);
        let mut nu_b = self.nu.clone();
        nu_b[0] = surge.clone();
        (&p.transpose() * &self.input_matrix(&nu_b)).named("b_a")
    }
}

impl Vehicle {
    /// Law 4's force in the actuated coordinates, `S τ` of [`Vehicle::reference_force`], from
    /// the body-frame equations: with `P = J⁻¹ Sᵀ` and `L = J⁻¹ J'`,
    /// `S τ = Pᵀ (M J⁻¹ η̈_r + (C + D − M L) J⁻¹ η̇_r + g)` (tied partners replaced as there).
    pub fn reference_force_actuated(
        &self,
        tangent: &[Sym],
        eta_dot_r: &[Sym],
        eta_ddot_r: &[Sym],
    ) -> Vec<Sym> {
        let p = self.actuated_projection(tangent);
        let j_inv = self.jacobian_j_inverse();
        let l = self.jacobian_j_inverse_rate();
        let m = self.mass();
        let cd = &self.coriolis(&m, &self.nu) + &self.damping(&self.nu);
        let nu_r = &j_inv * &SymMatrix::column(eta_dot_r.to_vec());
        let nu_r_dot = &j_inv * &SymMatrix::column(eta_ddot_r.to_vec());
        let body = &(&(&m * &nu_r_dot) + &(&cd * &nu_r)) - &(&m * &(&l * &nu_r));
        let body = &body + &SymMatrix::column(self.restoring());
        let tau = &p.transpose() * &body;
        let ties: Vec<(Sym, Sym)> = ADAPTIVE_TIES
            .iter()
            .map(|(lead, follow)| (self.p(follow), self.p(lead)))
            .collect();
        self.graph
            .substitute(tau.entries(), &ties)
            .into_iter()
            .zip(["along", "pitch", "yaw"])
            .map(|(t, axis)| t.named(&format!("tau_ref_a_{axis}")))
            .collect()
    }
}
