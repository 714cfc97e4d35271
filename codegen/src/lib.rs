//! A small symbolic engine that turns equations into straight-line Rust at build time.
//!
//! - [`Graph`] / [`Sym`]: a hash-consed expression graph (constants, variables, `+ − × ÷`,
//!   negation, `sin cos tan abs sign sqrt`, integer powers). Building an expression twice
//!   yields the same node, so common subexpressions are shared by construction; constructors
//!   fold constants and the usual identities.
//! - [`Sym::diff`] / [`SymMatrix::jacobian`]: memoised symbolic differentiation.
//! - [`Graph::forward`] / [`Graph::reverse`]: graph-level forward and reverse mode (seeded
//!   products `J v` and `wᵀ J` in one sweep), [`Graph::sparsity`] (structural dependence),
//!   [`SymMatrix::jacobian_ad`] and [`SymMatrix::jacobian_through`] (Jacobians by sweeps,
//!   optionally preaccumulated through intermediate "hub" nodes).
//! - [`SymMatrix`]: small dense matrices (product, transpose, skew, blocks, SPD inverse) whose
//!   structural zeros cost nothing.
//! - [`emit_module`]: dead-node removal, the split of parameter-only work into a
//!   `precompute(params)` step, and emission in SSA form through tera templates.
//! - [`evaluate`]: a numeric evaluator of the same graph, the independent check of all of it.
//!
//! ```
//! use codegen::{Graph, VarKind, evaluate};
//! let g = Graph::new();
//! let x = g.var("x", VarKind::Runtime);
//! let f = x.sin() * &x;               // f = x sin x
//! let df = f.diff(&x);                 // f' = sin x + x cos x
//! let v = evaluate(&[df], &[(&x, 0.5)]);
//! assert!((v[0] - (0.5f64.sin() + 0.5 * 0.5f64.cos())).abs() < 1e-15);
//! ```

mod ad;
mod emit;
mod eval;
mod graph;
mod matrix;
mod sym;
pub mod testing;

pub use ad::Mode;
pub use emit::{
    emit, emit_module, Argument, ConstValue, Constant, EmitError, Function, Module, Output, Stats,
};
pub use eval::evaluate;
pub use graph::{sign, Graph, Sym, VarKind};
pub use matrix::SymMatrix;
