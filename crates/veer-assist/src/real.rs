//! The scalar type of the whole crate, and the `libm` functions for it.
//!
//! [`Real`] is `f64` in the `veer-assist` package and `f32` in its twin `veer-assist-f32`,
//! which builds the same source with the `f32` feature for single-precision FPUs
//! (Cortex-M4F, ESP32). Every quantity, configuration field and output is a `Real`; the
//! f32 build agrees with the f64 one within the tolerance stated in
//! `crates/veer-assist-f32/tests/agree.rs` (and DESIGN.md "f32 and f64").

/// The crate's scalar: `f64` here (`f32` with the `f32` feature).
#[cfg(not(feature = "f32"))]
pub type Real = f64;
/// The crate's scalar: `f32` with the `f32` feature (`f64` without).
#[cfg(feature = "f32")]
pub type Real = f32;

/// The unsigned integer of [`Real`]'s bit pattern.
#[cfg(not(feature = "f32"))]
pub(crate) type Bits = u64;
#[cfg(feature = "f32")]
pub(crate) type Bits = u32;

/// Mathematical constants of [`Real`] (`core::f64::consts` or `core::f32::consts`).
#[cfg(not(feature = "f32"))]
pub mod consts {
    pub use core::f64::consts::*;
}
/// Mathematical constants of [`Real`] (`core::f64::consts` or `core::f32::consts`).
#[cfg(feature = "f32")]
pub mod consts {
    pub use core::f32::consts::*;
}

/// Inputs within these bounds keep the bit-level root guesses (`shaping`) and their cubes
/// in the normal range; outside, the roots fall back to `libm`.
#[cfg(not(feature = "f32"))]
pub(crate) const ROOT_DOMAIN: (Real, Real) = (1e-300, 1e300);
#[cfg(feature = "f32")]
pub(crate) const ROOT_DOMAIN: (Real, Real) = (1e-30, 1e30);

macro_rules! unary {
    ($($name:ident => $d:ident / $f:ident),* $(,)?) => {$(
        #[inline]
        pub(crate) fn $name(x: Real) -> Real {
            #[cfg(not(feature = "f32"))]
            return libm::$d(x);
            #[cfg(feature = "f32")]
            return libm::$f(x);
        }
    )*};
}

unary!(
    sqrt => sqrt / sqrtf,
    sin => sin / sinf,
    cos => cos / cosf,
    tan => tan / tanf,
    atan => atan / atanf,
    fabs => fabs / fabsf,
    cbrt => cbrt / cbrtf,
    floor => floor / floorf,
);

/// `atan2(y, x)`.
#[inline]
pub(crate) fn atan2(y: Real, x: Real) -> Real {
    #[cfg(not(feature = "f32"))]
    return libm::atan2(y, x);
    #[cfg(feature = "f32")]
    return libm::atan2f(y, x);
}

/// `x^y`.
#[inline]
pub(crate) fn pow(x: Real, y: Real) -> Real {
    #[cfg(not(feature = "f32"))]
    return libm::pow(x, y);
    #[cfg(feature = "f32")]
    return libm::powf(x, y);
}

/// A numerical tolerance of a given size in each precision: `f64_tol` in the f64 build,
/// `f32_tol` in the f32 one (where the f64 value would be below rounding).
#[cfg(not(feature = "f32"))]
#[cfg_attr(not(feature = "baselines"), allow(dead_code))]
pub(crate) const fn tol(f64_tol: f64, _f32_tol: f32) -> Real {
    f64_tol
}
/// A numerical tolerance of a given size in each precision: `f64_tol` in the f64 build,
/// `f32_tol` in the f32 one (where the f64 value would be below rounding).
#[cfg(feature = "f32")]
#[cfg_attr(not(feature = "baselines"), allow(dead_code))]
pub(crate) const fn tol(_f64_tol: f64, f32_tol: f32) -> Real {
    f32_tol
}
