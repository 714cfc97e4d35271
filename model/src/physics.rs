//! Safe API over the generated vehicle code: checked inputs, precomputed parameter work, RK4.
//!
//! A [`Vehicle`] holds one validated parameter set and the parameter-only values the generated
//! functions need (computed once in [`Vehicle::new`]). Every call checks its inputs: NaN or
//! infinite values and the pitch singularity of the Euler-angle kinematics (θ = ±90°) come back
//! as a [`PhysicsError`], never as NaN.

use std::fmt;

use crate::generated as gen;
use crate::trig;
use crate::vehicle::{ParamError, VehicleParams};

/// Names of the 12 states, in vector order (also the plant FMU's output names).
pub const STATE_NAMES: [&str; 12] = [
    "x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
];

/// SI units of the 12 states, in vector order.
pub const STATE_UNITS: [&str; 12] = [
    "m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s",
];

/// Names of the 3 inputs, in vector order (also the plant FMU's input names).
pub const INPUT_NAMES: [&str; 3] = ["thrust", "stern_plane", "rudder"];

/// `[x y z φ θ ψ u v w p q r]`: NED position (m), ZYX Euler angles (rad), body velocity
/// relative to the earth (m/s) and body angular rate (rad/s).
pub type State = [f64; 12];

/// `[thrust (N), stern_plane δs (rad), rudder δr (rad)]`.
pub type Input = [f64; 3];

/// Ocean current in NED `[north, east, down]` (m/s), constant in the earth frame.
pub type Current = [f64; 3];

/// Indices into [`State`].
pub mod index {
    pub const X: usize = 0;
    pub const Y: usize = 1;
    pub const Z: usize = 2;
    pub const PHI: usize = 3;
    pub const THETA: usize = 4;
    pub const PSI: usize = 5;
    pub const U: usize = 6;
    pub const V: usize = 7;
    pub const W: usize = 8;
    pub const P: usize = 9;
    pub const Q: usize = 10;
    pub const R: usize = 11;
}

/// |cos θ| below this is treated as the pitch singularity (θ within about 0.06° of ±90°).
pub const PITCH_SINGULARITY_COS: f64 = 1e-3;

/// Why a physics call was refused or failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PhysicsError {
    /// θ is (numerically) at ±90°, where the Euler-angle rates are undefined.
    PitchSingularity { theta: f64 },
    /// An argument is NaN or infinite.
    NotFinite {
        argument: &'static str,
        index: usize,
        value: f64,
    },
    /// A step produced a non-finite state: the integration diverged.
    Diverged { step: f64 },
    /// The time step is not positive and finite.
    BadStep { step: f64 },
    /// Finite arguments gave a non-finite result (a state so far outside the model's range
    /// that its terms overflow, e.g. velocities of 1e200 m/s).
    Overflow { what: &'static str },
}

impl fmt::Display for PhysicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            PhysicsError::PitchSingularity { theta } => write!(
                f,
                "pitch theta = {:.4} deg is at the +-90 deg singularity of the Euler-angle kinematics",
                theta.to_degrees()
            ),
            PhysicsError::NotFinite { argument, index, value } => {
                let name = match argument {
                    "state" => STATE_NAMES.get(index).copied().unwrap_or("?"),
                    "input" => INPUT_NAMES.get(index).copied().unwrap_or("?"),
                    "current" => ["current_north", "current_east", "current_down"]
                        .get(index)
                        .copied()
                        .unwrap_or("?"),
                    _ => "?",
                };
                write!(f, "{argument} `{name}` is not finite ({value})")
            }
            PhysicsError::Diverged { step } => {
                write!(f, "the integration diverged (non-finite state) in a step of {step} s")
            }
            PhysicsError::BadStep { step } => {
                write!(f, "the time step must be positive and finite, got {step}")
            }
            PhysicsError::Overflow { what } => write!(
                f,
                "{what} overflowed (not finite) for finite arguments: the state is far outside the model's range"
            ),
        }
    }
}

impl std::error::Error for PhysicsError {}

/// Earth-fixed terms of the vehicle at one `(η, ν)` (DESIGN §4), row-major arrays.
#[derive(Debug, Clone, PartialEq)]
pub struct EarthFixed {
    /// `M_η = J⁻ᵀ M J⁻¹` (6×6).
    pub m_eta: [f64; 36],
    /// `C_η = J⁻ᵀ (C − M J⁻¹ J') J⁻¹` (6×6).
    pub c_eta: [f64; 36],
    /// `D_η = J⁻ᵀ D J⁻¹` (6×6).
    pub d_eta: [f64; 36],
    /// `g_η = J⁻ᵀ g`.
    pub g_eta: [f64; 6],
    /// `B_η = J⁻ᵀ B` (6×3; columns thrust, stern plane, rudder).
    pub b_eta: [f64; 18],
}

/// What laws 1 and 3 need per output, in the actuated coordinates of a path tangent `t`
/// (`S = [tᵀ 0; 0 0 0 0 1 0; 0 0 0 0 0 1]`, see the `control` crate). Generated directly (see
/// `build.rs`), not from [`EarthFixed`].
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatedForce {
    /// `τ_a = M_a a + S (C_η + D_η) η' + S g_η − (C_a + D_a) γ` (N, N·m) for the shaped
    /// acceleration `a` and the filter's velocity error `γ`, with `M_a = S M_η Sᵀ`,
    /// `C_a + D_a = S (C_η + D_η) Sᵀ` and `η' = J(η) ν`.
    pub tau_a: [f64; 3],
    /// `B_a = S B_η` at the given surge speed (row-major 3×3; columns thrust, stern plane,
    /// rudder).
    pub b_a: [f64; 9],
}

/// The hydrodynamic coefficients the adaptive law estimates, in the order of the regressor's
/// columns (added mass with one of each symmetric pair, drag, lift; see `build/physics.rs`).
pub const ADAPTIVE_COEFFICIENTS: &[&str] = gen::ADAPTIVE_COEFFICIENTS;

/// Number of estimated coefficients.
pub const N_ADAPTIVE: usize = gen::ADAPTIVE_COEFFICIENTS.len();

/// The controller's estimate outputs `(name, index in PARAMETERS, description)`: every
/// estimated coefficient, then the tied partners (`estimate_N_vdot` = `estimate_Y_rdot`).
pub const ADAPTIVE_ESTIMATES: &[(&str, usize, &str)] = gen::ADAPTIVE_ESTIMATES;

/// Symmetric added-mass pairs `(estimated, follows)`: the second equals the first.
pub const ADAPTIVE_TIES: &[(&str, &str)] = gen::ADAPTIVE_TIES;

/// Structural non-zeros of [`ActuatedRegressor::y`] (`Y_a`): a row of [`N_ADAPTIVE`] characters per
/// actuated row, `x` where an entry may be non-zero, `.` where it is exactly zero for every
/// vehicle and argument (from the generator; a symmetric vehicle's regressor has these zeros
/// and more).
pub const ACTUATED_REGRESSOR_PATTERN: &[&str] = gen::ACTUATED_REGRESSOR_PATTERN;

/// `Y` and `τ_0` of [`Vehicle::adaptive_regressor`].
#[derive(Debug, Clone, PartialEq)]
pub struct Regressor {
    /// `Y = ∂τ/∂θ`, 6 × [`N_ADAPTIVE`], row-major.
    pub y: [f64; 6 * N_ADAPTIVE],
    /// `τ_0`: the part that does not depend on `θ` (rigid body and restoring), N and N·m.
    pub tau_known: [f64; 6],
}

/// `Y_a` and `τ_0,a` of [`Vehicle::adaptive_regressor_actuated`]: law 4's regressor selected by
/// `S`, so that `S τ = Y_a θ + τ_0,a`.
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatedRegressor {
    /// `Y_a = S ∂τ/∂θ`, 3 × [`N_ADAPTIVE`], row-major.
    pub y: [f64; 3 * N_ADAPTIVE],
    /// `τ_0,a` (N, N·m).
    pub tau_known: [f64; 3],
}

/// The right-hand side and its Jacobians at one point.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearization {
    pub dx: State,
    /// `∂f/∂x`, row-major 12×12.
    pub dfdx: [f64; 144],
    /// `∂f/∂u_in`, row-major 12×3.
    pub dfdu: [f64; 36],
}

/// A vehicle: validated parameters plus the precomputed parameter-only values.
#[derive(Debug, Clone)]
pub struct Vehicle {
    params: VehicleParams,
    rhs: RhsVariant,
    jacobian: JacobianVariant,
    earth_fixed_pc: [f64; gen::EARTH_FIXED_PRECOMPUTED_LEN],
    regressor_pc: [f64; gen::ADAPTIVE_REGRESSOR_PRECOMPUTED_LEN],
    products: ProductVariant,
    actuated: ActuatedVariant,
    actuated_regressor: ActuatedRegressorVariant,
    actuated_input_pc: [f64; gen::ACTUATED_INPUT_MATRIX_PRECOMPUTED_LEN],
}

/// The generated seeded products `J v` and `wᵀ J` a vehicle uses, with their precomputed values
/// (as [`RhsVariant`]).
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum ProductVariant {
    General {
        jvp: [f64; gen::RHS_JVP_PRECOMPUTED_LEN],
        vjp: [f64; gen::RHS_VJP_PRECOMPUTED_LEN],
    },
    Symmetric {
        jvp: [f64; gen::RHS_JVP_SYMMETRIC_PRECOMPUTED_LEN],
        vjp: [f64; gen::RHS_VJP_SYMMETRIC_PRECOMPUTED_LEN],
    },
}

impl ProductVariant {
    fn for_params(params: &VehicleParams) -> Self {
        let p = params.to_array();
        if is_symmetric(&p) {
            ProductVariant::Symmetric {
                jvp: gen::rhs_jvp_symmetric_precompute(&p),
                vjp: gen::rhs_vjp_symmetric_precompute(&p),
            }
        } else {
            ProductVariant::General {
                jvp: gen::rhs_jvp_precompute(&p),
                vjp: gen::rhs_vjp_precompute(&p),
            }
        }
    }
}

/// Which generated right-hand side a vehicle uses, with its precomputed values.
// Both variants are inline arrays on purpose: no indirection on the hot path.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum RhsVariant {
    General([f64; gen::RHS_PRECOMPUTED_LEN]),
    /// The parameters in `SYMMETRIC_ZERO_PARAMETERS` are exactly zero.
    Symmetric([f64; gen::RHS_SYMMETRIC_PRECOMPUTED_LEN]),
}

/// Whether the parameters in `SYMMETRIC_ZERO_PARAMETERS` are all exactly zero.
fn is_symmetric(p: &[f64; crate::vehicle::N_PARAMETERS]) -> bool {
    gen::SYMMETRIC_ZERO_PARAMETERS.iter().all(|name| {
        crate::PARAMETERS
            .iter()
            .position(|info| info.name == *name)
            .map(|i| p[i])
            == Some(0.0)
    })
}

/// Which generated Jacobian a vehicle uses, with its precomputed values (as [`RhsVariant`]).
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum JacobianVariant {
    General([f64; gen::RHS_JACOBIAN_PRECOMPUTED_LEN]),
    Symmetric([f64; gen::RHS_JACOBIAN_SYMMETRIC_PRECOMPUTED_LEN]),
}

impl JacobianVariant {
    fn for_params(params: &VehicleParams) -> Self {
        let p = params.to_array();
        if is_symmetric(&p) {
            JacobianVariant::Symmetric(gen::rhs_jacobian_symmetric_precompute(&p))
        } else {
            JacobianVariant::General(gen::rhs_jacobian_precompute(&p))
        }
    }

    #[inline(always)]
    fn eval(&self, x: &State, u_in: &Input, current: &Current, lin: &mut Linearization) {
        let (dx, dfdx, dfdu) = (&mut lin.dx, &mut lin.dfdx, &mut lin.dfdu);
        match self {
            JacobianVariant::General(pc) => gen::rhs_jacobian(x, u_in, current, pc, dx, dfdx, dfdu),
            JacobianVariant::Symmetric(pc) => {
                gen::rhs_jacobian_symmetric(x, u_in, current, pc, dx, dfdx, dfdu)
            }
        }
    }
}

/// Which generated actuated terms a vehicle uses, with their precomputed values (as
/// [`RhsVariant`]).
#[derive(Debug, Clone)]
enum ActuatedVariant {
    General([f64; gen::ACTUATED_FORCE_PRECOMPUTED_LEN]),
    Symmetric([f64; gen::ACTUATED_FORCE_SYMMETRIC_PRECOMPUTED_LEN]),
}

impl ActuatedVariant {
    fn for_params(params: &VehicleParams) -> Self {
        let p = params.to_array();
        if is_symmetric(&p) {
            ActuatedVariant::Symmetric(gen::actuated_force_symmetric_precompute(&p))
        } else {
            ActuatedVariant::General(gen::actuated_force_precompute(&p))
        }
    }
}

/// Which generated actuated regressor a vehicle uses (as [`RhsVariant`]).
#[derive(Debug, Clone)]
enum ActuatedRegressorVariant {
    General([f64; gen::ACTUATED_REGRESSOR_PRECOMPUTED_LEN]),
    Symmetric([f64; gen::ACTUATED_REGRESSOR_SYMMETRIC_PRECOMPUTED_LEN]),
}

impl ActuatedRegressorVariant {
    fn for_params(params: &VehicleParams) -> Self {
        let p = params.to_array();
        if is_symmetric(&p) {
            Self::Symmetric(gen::actuated_regressor_symmetric_precompute(&p))
        } else {
            Self::General(gen::actuated_regressor_precompute(&p))
        }
    }
}

impl RhsVariant {
    fn for_params(params: &VehicleParams) -> Self {
        let p = params.to_array();
        if is_symmetric(&p) {
            RhsVariant::Symmetric(gen::rhs_symmetric_precompute(&p))
        } else {
            RhsVariant::General(gen::rhs_precompute(&p))
        }
    }

    #[inline(always)]
    fn eval(&self, x: &State, u_in: &Input, current: &Current, dx: &mut State) {
        match self {
            RhsVariant::General(pc) => gen::rhs(x, u_in, current, pc, dx),
            RhsVariant::Symmetric(pc) => gen::rhs_symmetric(x, u_in, current, pc, dx),
        }
    }
}

/// Whether every value is finite. Fast path: the plain sum in four lanes (which the compiler
/// keeps in SIMD registers, one addition per value) is finite whenever every value is, and a
/// NaN or infinity makes it NaN or infinite; only a non-finite sum (a non-finite value, or
/// finite values whose sum overflows) takes the exact per-value test. Half the instructions of
/// a per-value test on the Jacobian's 192 values.
#[inline(always)]
fn all_finite(values: &[f64]) -> bool {
    let mut lanes = [0.0f64; 4];
    let chunks = values.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..4 {
            lanes[k] += c[k];
        }
    }
    for (l, v) in lanes.iter_mut().zip(rest) {
        *l += v;
    }
    if lanes.iter().all(|l| l.is_finite()) {
        return true;
    }
    values.iter().all(|v| v.is_finite())
}

#[inline]
fn check_finite(argument: &'static str, values: &[f64]) -> Result<(), PhysicsError> {
    if all_finite(values) {
        return Ok(());
    }
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(PhysicsError::NotFinite {
            argument,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

#[inline]
fn finite_result(what: &'static str, values: &[f64]) -> Result<(), PhysicsError> {
    if all_finite(values) {
        Ok(())
    } else {
        Err(PhysicsError::Overflow { what })
    }
}

/// Checks a state given as `(η, ν)` halves, naming entries by their state index (public for the
/// `control` crate, which checks a measured state once and then calls the `*_unchecked`
/// entry points below on its hot path).
#[doc(hidden)]
pub fn check_pose_velocity(eta: &[f64; 6], nu: &[f64; 6]) -> Result<(), PhysicsError> {
    // The common case in one sum of the 12 values (see `all_finite`) and the pitch test's
    // first comparison; anything else takes the checks that name the entry.
    let sum: f64 = (0..6).map(|k| eta[k] + nu[k]).sum();
    if sum.is_finite() && eta[4].abs() < 1.5 {
        return Ok(());
    }
    check_finite("state", eta)?;
    check_finite("state", nu).map_err(|e| match e {
        PhysicsError::NotFinite {
            argument,
            index,
            value,
        } => PhysicsError::NotFinite {
            argument,
            index: index + 6,
            value,
        },
        other => other,
    })?;
    check_pitch(eta[4])
}

/// Checks a command `[thrust, stern_plane, rudder]` is finite (for [`crate::actuators`]).
#[doc(hidden)]
pub fn check_input(u_in: &Input) -> Result<(), PhysicsError> {
    check_finite("input", u_in)
}

#[inline]
fn check_pitch(theta: f64) -> Result<(), PhysicsError> {
    // |θ| < 1.5 rad is far from the singularity: skip the cosine on the hot path.
    if theta.abs() >= 1.5 && trig::cos(theta).abs() < PITCH_SINGULARITY_COS {
        Err(PhysicsError::PitchSingularity { theta })
    } else {
        Ok(())
    }
}

impl Vehicle {
    /// Validates the parameters and runs the precompute steps.
    pub fn new(params: VehicleParams) -> Result<Self, ParamError> {
        params.validate()?;
        let p = params.to_array();
        Ok(Self {
            params,
            rhs: RhsVariant::for_params(&params),
            jacobian: JacobianVariant::for_params(&params),
            earth_fixed_pc: gen::earth_fixed_precompute(&p),
            regressor_pc: gen::adaptive_regressor_precompute(&p),
            products: ProductVariant::for_params(&params),
            actuated: ActuatedVariant::for_params(&params),
            actuated_regressor: ActuatedRegressorVariant::for_params(&params),
            actuated_input_pc: gen::actuated_input_matrix_precompute(&p),
        })
    }

    /// The default vehicle, REMUS 100 (Prestero 2001).
    pub fn remus100() -> Self {
        Self::new(VehicleParams::remus100()).expect("the shipped preset is valid")
    }

    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// Whether this vehicle runs the port/starboard-symmetric specialisation of the rhs.
    pub fn uses_symmetric_rhs(&self) -> bool {
        matches!(self.rhs, RhsVariant::Symmetric(_))
    }

    #[inline]
    fn check(x: &State, u_in: &Input, current: &Current) -> Result<(), PhysicsError> {
        check_finite("state", x)?;
        check_finite("input", u_in)?;
        check_finite("current", current)?;
        check_pitch(x[index::THETA])
    }

    /// `x' = f(x, u_in, v_c)`.
    pub fn rhs(&self, x: &State, u_in: &Input, current: &Current) -> Result<State, PhysicsError> {
        Self::check(x, u_in, current)?;
        let mut dx = [0.0; 12];
        self.rhs.eval(x, u_in, current, &mut dx);
        finite_result("the right-hand side", &dx)?;
        Ok(dx)
    }

    /// `x'` with `∂f/∂x` and `∂f/∂u_in` from the generated Jacobian (forward-mode AD).
    pub fn linearize(
        &self,
        x: &State,
        u_in: &Input,
        current: &Current,
    ) -> Result<Linearization, PhysicsError> {
        let mut lin = Linearization {
            dx: [0.0; 12],
            dfdx: [0.0; 144],
            dfdu: [0.0; 36],
        };
        self.linearize_into(x, u_in, current, &mut lin)?;
        Ok(lin)
    }

    /// [`Vehicle::linearize`] into the caller's `lin`, with the same checks: for a caller that
    /// linearizes again and again (and the like-for-like comparison with code generators that
    /// write into output buffers), it skips clearing and copying out the 1.5 kB result. The
    /// generated Jacobians write every entry, so `lin` need not be cleared; after an error it
    /// holds nothing meaningful.
    #[inline]
    pub fn linearize_into(
        &self,
        x: &State,
        u_in: &Input,
        current: &Current,
        lin: &mut Linearization,
    ) -> Result<(), PhysicsError> {
        Self::check(x, u_in, current)?;
        self.jacobian.eval(x, u_in, current, lin);
        finite_result("the right-hand side", &lin.dx)?;
        finite_result("the Jacobian", &lin.dfdx)?;
        finite_result("the Jacobian", &lin.dfdu)
    }

    /// `x'` and the directional derivative `J v = ∂f/∂x v_x + ∂f/∂u_in v_u` in one forward
    /// sweep (cheaper than [`Vehicle::linearize`] when one product is all that is needed).
    pub fn jacobian_vector_product(
        &self,
        x: &State,
        u_in: &Input,
        current: &Current,
        x_dir: &State,
        u_dir: &Input,
    ) -> Result<(State, State), PhysicsError> {
        Self::check(x, u_in, current)?;
        check_finite("state direction", x_dir)?;
        check_finite("input direction", u_dir)?;
        let (mut dx, mut jv) = ([0.0; 12], [0.0; 12]);
        match &self.products {
            ProductVariant::General { jvp, .. } => {
                gen::rhs_jvp(x, u_in, current, x_dir, u_dir, jvp, &mut dx, &mut jv)
            }
            ProductVariant::Symmetric { jvp, .. } => {
                gen::rhs_jvp_symmetric(x, u_in, current, x_dir, u_dir, jvp, &mut dx, &mut jv)
            }
        }
        finite_result("the right-hand side", &dx)?;
        finite_result("the directional derivative", &jv)?;
        Ok((dx, jv))
    }

    /// `x'` and the adjoint products `(wᵀ ∂f/∂x, wᵀ ∂f/∂u_in)` for weights `w` of the state
    /// derivatives, in one reverse sweep.
    pub fn vector_jacobian_product(
        &self,
        x: &State,
        u_in: &Input,
        current: &Current,
        weight: &State,
    ) -> Result<(State, State, Input), PhysicsError> {
        Self::check(x, u_in, current)?;
        check_finite("weight", weight)?;
        let (mut dx, mut wjx, mut wju) = ([0.0; 12], [0.0; 12], [0.0; 3]);
        match &self.products {
            ProductVariant::General { vjp, .. } => {
                gen::rhs_vjp(x, u_in, current, weight, vjp, &mut dx, &mut wjx, &mut wju)
            }
            ProductVariant::Symmetric { vjp, .. } => {
                gen::rhs_vjp_symmetric(x, u_in, current, weight, vjp, &mut dx, &mut wjx, &mut wju)
            }
        }
        finite_result("the right-hand side", &dx)?;
        finite_result("the adjoint derivative", &wjx)?;
        finite_result("the adjoint derivative", &wju)?;
        Ok((dx, wjx, wju))
    }

    /// Earth-fixed terms at `(η, ν)` for a controller that neglects the current.
    pub fn earth_fixed(&self, eta: &[f64; 6], nu: &[f64; 6]) -> Result<EarthFixed, PhysicsError> {
        check_pose_velocity(eta, nu)?;
        let mut ef = EarthFixed {
            m_eta: [0.0; 36],
            c_eta: [0.0; 36],
            d_eta: [0.0; 36],
            g_eta: [0.0; 6],
            b_eta: [0.0; 18],
        };
        gen::earth_fixed(
            eta,
            nu,
            &self.earth_fixed_pc,
            &mut ef.m_eta,
            &mut ef.c_eta,
            &mut ef.d_eta,
            &mut ef.g_eta,
            &mut ef.b_eta,
        );
        // One pass without early exits (each part's fold vectorises).
        let finite = all_finite(&ef.m_eta)
            & all_finite(&ef.c_eta)
            & all_finite(&ef.d_eta)
            & all_finite(&ef.g_eta)
            & all_finite(&ef.b_eta);
        if !finite {
            return Err(PhysicsError::Overflow {
                what: "the earth-fixed terms",
            });
        }
        Ok(ef)
    }

    /// Laws 1 and 3's actuated force at `(η, ν)` for the unit path tangent `tangent`, the
    /// shaped acceleration `shaped` (m/s², rad/s², rad/s²) and the filter's velocity error
    /// `gamma` (m/s, rad/s, rad/s), with `B_a` evaluated at the surge speed `b_surge` (m/s), no
    /// current.
    pub fn actuated_force(
        &self,
        eta: &[f64; 6],
        nu: &[f64; 6],
        tangent: &[f64; 3],
        b_surge: f64,
        shaped: &[f64; 3],
        gamma: &[f64; 3],
    ) -> Result<ActuatedForce, PhysicsError> {
        check_pose_velocity(eta, nu)?;
        check_finite("path tangent", tangent)?;
        check_finite("surge speed of B", &[b_surge])?;
        check_finite("shaped acceleration", shaped)?;
        check_finite("filter velocity error", gamma)?;
        let mut out = ActuatedForce {
            tau_a: [0.0; 3],
            b_a: [0.0; 9],
        };
        self.actuated_force_into(
            &euler_trig(eta),
            nu,
            tangent,
            b_surge,
            shaped,
            gamma,
            &mut out,
        )?;
        Ok(out)
    }

    /// [`Vehicle::actuated_force`] for arguments the caller checked, from the pose's
    /// [`euler_trig`], into `out` (every entry overwritten; the results are checked, and on an
    /// error `out` holds the non-finite values).
    #[doc(hidden)]
    #[allow(clippy::too_many_arguments)]
    pub fn actuated_force_into(
        &self,
        trig: &[f64; 6],
        nu: &[f64; 6],
        tangent: &[f64; 3],
        b_surge: f64,
        shaped: &[f64; 3],
        gamma: &[f64; 3],
        out: &mut ActuatedForce,
    ) -> Result<(), PhysicsError> {
        let b = [b_surge];
        let ActuatedForce { tau_a, b_a } = out;
        match &self.actuated {
            ActuatedVariant::General(pc) => {
                gen::actuated_force(trig, nu, tangent, &b, shaped, gamma, pc, tau_a, b_a)
            }
            ActuatedVariant::Symmetric(pc) => {
                gen::actuated_force_symmetric(trig, nu, tangent, &b, shaped, gamma, pc, tau_a, b_a)
            }
        }
        if !(all_finite(tau_a) & all_finite(b_a)) {
            return Err(PhysicsError::Overflow {
                what: "the actuated force",
            });
        }
        Ok(())
    }

    /// `B_a = S B_η` alone (row-major 3×3), at the pose `eta`, the surge speed `b_surge` (m/s) and
    /// the unit path tangent `tangent`.
    pub fn actuated_input_matrix(
        &self,
        eta: &[f64; 6],
        tangent: &[f64; 3],
        b_surge: f64,
    ) -> Result<[f64; 9], PhysicsError> {
        check_finite("state", eta)?;
        check_pitch(eta[4])?;
        check_finite("path tangent", tangent)?;
        check_finite("surge speed of B", &[b_surge])?;
        self.actuated_input_matrix_unchecked(&euler_trig(eta), tangent, b_surge)
    }

    /// [`Vehicle::actuated_input_matrix`] for arguments the caller checked, from the pose's
    /// [`euler_trig`].
    #[doc(hidden)]
    pub fn actuated_input_matrix_unchecked(
        &self,
        trig: &[f64; 6],
        tangent: &[f64; 3],
        b_surge: f64,
    ) -> Result<[f64; 9], PhysicsError> {
        let mut b_a = [0.0; 9];
        gen::actuated_input_matrix(trig, tangent, &[b_surge], &self.actuated_input_pc, &mut b_a);
        finite_result("the actuated input matrix", &b_a)?;
        Ok(b_a)
    }

    /// Law 4's regressor selected by `S` for the unit path tangent `tangent`:
    /// `S (M_η η̈_r + (C_η + D_η) η̇_r + g_η) = Y_a θ + τ_0,a` at `(η, ν)` (what
    /// [`Vehicle::adaptive_regressor`] gives, times `S`, generated directly).
    pub fn adaptive_regressor_actuated(
        &self,
        eta: &[f64; 6],
        nu: &[f64; 6],
        eta_dot_r: &[f64; 6],
        eta_ddot_r: &[f64; 6],
        tangent: &[f64; 3],
    ) -> Result<ActuatedRegressor, PhysicsError> {
        check_pose_velocity(eta, nu)?;
        check_finite("reference velocity", eta_dot_r)?;
        check_finite("reference acceleration", eta_ddot_r)?;
        check_finite("path tangent", tangent)?;
        self.adaptive_regressor_actuated_unchecked(
            &euler_trig(eta),
            nu,
            eta_dot_r,
            eta_ddot_r,
            tangent,
        )
    }

    /// [`Vehicle::adaptive_regressor_actuated`] for arguments the caller checked, from the pose's
    /// [`euler_trig`] (the results are checked).
    #[doc(hidden)]
    #[inline]
    pub fn adaptive_regressor_actuated_unchecked(
        &self,
        trig: &[f64; 6],
        nu: &[f64; 6],
        eta_dot_r: &[f64; 6],
        eta_ddot_r: &[f64; 6],
        tangent: &[f64; 3],
    ) -> Result<ActuatedRegressor, PhysicsError> {
        let mut r = ActuatedRegressor {
            y: [0.0; 3 * N_ADAPTIVE],
            tau_known: [0.0; 3],
        };
        self.adaptive_regressor_actuated_into(trig, nu, eta_dot_r, eta_ddot_r, tangent, &mut r)?;
        Ok(r)
    }

    /// [`Vehicle::adaptive_regressor_actuated_unchecked`] written into `out` (every entry; not
    /// moved through the result). On an error `out` holds the non-finite evaluation.
    #[doc(hidden)]
    #[inline]
    pub fn adaptive_regressor_actuated_into(
        &self,
        trig: &[f64; 6],
        nu: &[f64; 6],
        eta_dot_r: &[f64; 6],
        eta_ddot_r: &[f64; 6],
        tangent: &[f64; 3],
        out: &mut ActuatedRegressor,
    ) -> Result<(), PhysicsError> {
        let (y, tau) = (&mut out.y, &mut out.tau_known);
        match &self.actuated_regressor {
            ActuatedRegressorVariant::General(pc) => {
                gen::actuated_regressor(trig, nu, eta_dot_r, eta_ddot_r, tangent, pc, y, tau)
            }
            ActuatedRegressorVariant::Symmetric(pc) => gen::actuated_regressor_symmetric(
                trig, nu, eta_dot_r, eta_ddot_r, tangent, pc, y, tau,
            ),
        }
        if !(all_finite(&out.y) & all_finite(&out.tau_known)) {
            return Err(PhysicsError::Overflow {
                what: "the regressor",
            });
        }
        Ok(())
    }

    /// The adaptive law's regressor at `(η, ν)` along the reference motion `(η̇_r, η̈_r)`:
    /// `M_η η̈_r + (C_η + D_η) η̇_r + g_η = Y θ + τ_0`, with `θ` the values of
    /// [`ADAPTIVE_COEFFICIENTS`] (generated by symbolic differentiation, see `build.rs`).
    pub fn adaptive_regressor(
        &self,
        eta: &[f64; 6],
        nu: &[f64; 6],
        eta_dot_r: &[f64; 6],
        eta_ddot_r: &[f64; 6],
    ) -> Result<Regressor, PhysicsError> {
        check_pose_velocity(eta, nu)?;
        check_finite("reference velocity", eta_dot_r)?;
        check_finite("reference acceleration", eta_ddot_r)?;
        let mut r = Regressor {
            y: [0.0; 6 * N_ADAPTIVE],
            tau_known: [0.0; 6],
        };
        gen::adaptive_regressor(
            eta,
            nu,
            eta_dot_r,
            eta_ddot_r,
            &self.regressor_pc,
            &mut r.y,
            &mut r.tau_known,
        );
        finite_result("the regressor", &r.y)?;
        finite_result("the regressor", &r.tau_known)?;
        Ok(r)
    }

    /// One classical fourth-order Runge–Kutta step of length `h` (s) with inputs and current
    /// held constant over the step (zero-order hold, as a co-simulation master applies them).
    ///
    /// Checks the arguments once, then runs the four stages unchecked and checks that the new
    /// state is finite; a stage that crosses the pitch singularity shows up there.
    pub fn rk4_step(
        &self,
        x: &State,
        u_in: &Input,
        current: &Current,
        h: f64,
    ) -> Result<State, PhysicsError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(PhysicsError::BadStep { step: h });
        }
        Self::check(x, u_in, current)?;
        let x_next = self.rk4_unchecked(x, u_in, current, h);
        Self::check_step_result(x, &x_next, h)
    }

    /// One RK4 step of length `h` (s) whose input depends on the stage: `input(k, x_k)` for
    /// stage `k` = 0 (at `t`), 1 and 2 (at `t + h/2`), 3 (at `t + h`) and the stage's state
    /// (the actuators of [`crate::actuators`]). Every stage's input is checked to be finite.
    #[doc(hidden)]
    pub fn rk4_step_with(
        &self,
        x: &State,
        current: &Current,
        h: f64,
        input: impl Fn(usize, &State) -> Input,
    ) -> Result<State, PhysicsError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(PhysicsError::BadStep { step: h });
        }
        Self::check(x, &[0.0; 3], current)?;
        let f = |stage: usize, s: &State| -> Result<State, PhysicsError> {
            let u = input(stage, s);
            check_finite("input", &u)?;
            let mut d = [0.0; 12];
            self.rhs.eval(s, &u, current, &mut d);
            Ok(d)
        };
        let axpy = |a: &State, k: &State, c: f64| -> State {
            let mut out = [0.0; 12];
            for i in 0..12 {
                out[i] = a[i] + c * k[i];
            }
            out
        };
        let k1 = f(0, x)?;
        let k2 = f(1, &axpy(x, &k1, 0.5 * h))?;
        let k3 = f(2, &axpy(x, &k2, 0.5 * h))?;
        let k4 = f(3, &axpy(x, &k3, h))?;
        let mut out = [0.0; 12];
        for i in 0..12 {
            out[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        Self::check_step_result(x, &out, h)
    }

    /// The checks of a step's result: finite, not at or across the pitch singularity.
    #[inline]
    fn check_step_result(x: &State, x_next: &State, h: f64) -> Result<State, PhysicsError> {
        let x_next = *x_next;
        check_finite("state", &x_next).map_err(|_| PhysicsError::Diverged { step: h })?;
        check_pitch(x_next[index::THETA])?;
        // A step that carries θ across ±90° (cos θ changes sign) went through the singularity,
        // where the Euler rates are unbounded: its result is meaningless even when finite.
        let (t0, t1) = (x[index::THETA], x_next[index::THETA]);
        if t0.abs().max(t1.abs()) >= 1.0 && (trig::cos(t0) < 0.0) != (trig::cos(t1) < 0.0) {
            return Err(PhysicsError::PitchSingularity {
                theta: std::f64::consts::FRAC_PI_2.copysign(t0),
            });
        }
        Ok(x_next)
    }

    #[inline]
    fn rk4_unchecked(&self, x: &State, u_in: &Input, current: &Current, h: f64) -> State {
        let f = |s: &State| {
            let mut d = [0.0; 12];
            self.rhs.eval(s, u_in, current, &mut d);
            d
        };
        let axpy = |a: &State, k: &State, c: f64| -> State {
            let mut out = [0.0; 12];
            for i in 0..12 {
                out[i] = a[i] + c * k[i];
            }
            out
        };
        let k1 = f(x);
        let k2 = f(&axpy(x, &k1, 0.5 * h));
        let k3 = f(&axpy(x, &k2, 0.5 * h));
        let k4 = f(&axpy(x, &k3, h));
        let mut out = [0.0; 12];
        for i in 0..12 {
            out[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        out
    }

    /// Integrates over `duration` (s) in the fewest equal RK4 steps no longer than `max_step`
    /// (how the plant FMU sub-steps a communication step: 0.02 s steps for a 0.02 s or 0.1 s
    /// step; a 0.03 s step becomes two of 0.015 s, never 0.02 + 0.01).
    pub fn integrate(
        &self,
        x: &State,
        u_in: &Input,
        current: &Current,
        duration: f64,
        max_step: f64,
    ) -> Result<State, PhysicsError> {
        if !(max_step.is_finite() && max_step > 0.0) {
            return Err(PhysicsError::BadStep { step: max_step });
        }
        if !(duration.is_finite() && duration > 0.0) {
            return Err(PhysicsError::BadStep { step: duration });
        }
        // Steps of equal length no longer than max_step (a tiny remainder would be ill-conditioned).
        let n = (duration / max_step - 1e-9).ceil().max(1.0) as u64;
        let h = duration / n as f64;
        let mut state = *x;
        for _ in 0..n {
            state = self.rk4_step(&state, u_in, current, h)?;
        }
        Ok(state)
    }

    /// Kinetic energy `½ νᵀ M ν` (J) of a state (with `M` from the parameters).
    pub fn kinetic_energy(&self, x: &State) -> f64 {
        let m = self.params.mass_matrix();
        let nu = &x[6..12];
        let mut e = 0.0;
        for i in 0..6 {
            for j in 0..6 {
                e += nu[i] * m[i][j] * nu[j];
            }
        }
        0.5 * e
    }
}

/// The rotation `R(Θ)` from body to NED (ZYX Euler angles, Fossen 2011 eq. 2.18), row-major:
/// `v_ned = R v_body`.
pub fn rotation(phi: f64, theta: f64, psi: f64) -> [[f64; 3]; 3] {
    let (sf, cf) = trig::sin_cos(phi);
    let (st, ct) = trig::sin_cos(theta);
    let (sp, cp) = trig::sin_cos(psi);
    [
        [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
        [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
        [-st, ct * sf, ct * cf],
    ]
}

/// Kinematics `η' = J(η) ν` (position rates in NED, Euler-angle rates).
/// `[sin φ, cos φ, sin θ, cos θ, sin ψ, cos ψ]` of a pose, computed as the generated code does
/// ([`trig::sin_cos`]), for the functions that take them instead of the angles.
#[inline]
pub fn euler_trig(eta: &[f64; 6]) -> [f64; 6] {
    let (sf, cf) = trig::sin_cos(eta[3]);
    let (st, ct) = trig::sin_cos(eta[4]);
    let (sp, cp) = trig::sin_cos(eta[5]);
    [sf, cf, st, ct, sp, cp]
}

/// [`kinematics`] from the pose's [`euler_trig`], for a state the caller checked.
#[doc(hidden)]
#[inline]
pub fn kinematics_trig(trig: &[f64; 6], nu: &[f64; 6]) -> [f64; 6] {
    let mut out = [0.0; 6];
    gen::kinematics_trig(trig, nu, &mut out);
    out
}

pub fn kinematics(eta: &[f64; 6], nu: &[f64; 6]) -> Result<[f64; 6], PhysicsError> {
    check_pose_velocity(eta, nu)?;
    let mut out = [0.0; 6];
    gen::kinematics(eta, nu, &mut out);
    Ok(out)
}

/// The generated `rhs` with the REMUS 100 preset baked in as constants (benchmarks only).
#[doc(hidden)]
pub fn rhs_baked_remus100(x: &State, u_in: &Input, current: &Current) -> State {
    let mut d = [0.0; 12];
    gen::rhs_baked_remus100(x, u_in, current, &mut d);
    d
}
