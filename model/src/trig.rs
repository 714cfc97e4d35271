//! The elementary functions of the plant's and the controller's hot paths, in one place: the
//! generated code (through `codegen::Module::elementary`, see `build/physics.rs`'s
//! `ELEMENTARY_FUNCTIONS`), the pose's [`euler_trig`](crate::physics::euler_trig), the rotation,
//! and the `control` crate's guidance and path evaluation all call these, so the choice of
//! implementation lives here only.
//!
//! The implementation is the `libm` crate (a pure-Rust port of musl's, itself FreeBSD's msun):
//! - **same bits on every platform**: plain IEEE arithmetic, no FMA contraction, no call into the
//!   platform's C library, so a Linux and a Windows build of a unit give the same trajectories;
//! - **cheaper** than glibc's `sincos`, which saves and restores the rounding mode on every call
//!   (BENCHMARKS.md, "Trigonometry"): one argument reduction shared by sine and cosine, the
//!   reduction skipped for |x| ≤ π/4 (roll and pitch, nearly always);
//! - **as accurate**: within 1 ULP of the platform's `f64` methods (tested at millions of points
//!   over the ranges the vehicle and the path use and far beyond, `tests/trig.rs`), with their
//!   special values: ±0 keep their sign, NaN and ±∞ give NaN (`atan(±∞) = ±π/2`).
//!
//! `reference.rs` (the independent nalgebra implementation) keeps the `f64` methods on purpose.

/// `(sin x, cos x)` of `x` \[rad\].
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// `sin x` of `x` \[rad\] (the generated code calls it for a sine without its cosine).
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// `cos x` of `x` \[rad\].
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// `tan x` of `x` \[rad\].
#[inline]
pub fn tan(x: f64) -> f64 {
    libm::tan(x)
}

/// `atan x` \[rad\], in `[−π/2, π/2]`.
#[inline]
pub fn atan(x: f64) -> f64 {
    libm::atan(x)
}

/// `atan2(y, x)` \[rad\], in `[−π, π]`, the angle of the point `(x, y)`.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}
