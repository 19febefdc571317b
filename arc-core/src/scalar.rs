//! The scalar trait every part of the control law is written against.
//!
//! The stage recursion (see [`crate::stage`]) is written once over [`Scalar`].
//! Running it on `f64` gives the control; running it on [`crate::Dual`] numbers
//! gives the partial derivatives and the calculable time derivative that the next
//! backstepping stage needs; running it on a symbolic node (in `arc-codegen`)
//! records the whole law as an expression graph.
//!
//! The trait holds exactly what the maths needs: the field operations, the
//! elementary functions of the basis-expression language and an infallible
//! constant constructor. There is no comparison: the law is branch-free, so
//! that every scalar, including a symbolic one, follows the same path.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real scalar: field operations, constants and the elementary functions.
///
/// Implemented for `f64` and for every [`crate::Dual`] over a `Scalar`, so dual
/// numbers nest (`Dual<Dual<f64, K>, K>`).
pub trait Scalar:
    Copy
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// The real numbers this scalar is built on: `f64` for `f64` and duals
    /// over it, the symbol itself for a symbolic scalar. Gains and bounds
    /// enter the law as `Real` values (see [`crate::Tuning`]), so a symbolic
    /// trace can keep them as inputs instead of baking them in.
    type Real: Scalar<Real = Self::Real>;
    /// The real `r` as a constant of this scalar (derivative parts zero).
    fn from_real(r: Self::Real) -> Self;
    /// `self · r` for a real `r`; on duals, every part times `r`.
    fn scale_real(self, r: Self::Real) -> Self;
    /// The constant `v` (infallible; derivative parts are zero).
    fn from_f64(v: f64) -> Self;
    /// `self · c` for a plain number `c`; cheaper than a full product on duals.
    fn scale(self, c: f64) -> Self;
    /// `self + c` for a plain number `c`.
    fn add_f64(self, c: f64) -> Self;
    /// Sine (radians).
    fn sin(self) -> Self;
    /// Cosine (radians).
    fn cos(self) -> Self;
    /// Tangent (radians).
    fn tan(self) -> Self;
    /// Natural exponential.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Hyperbolic tangent.
    fn tanh(self) -> Self;
    /// Arc tangent (radians).
    fn atan(self) -> Self;
    /// Integer power `self^k` (`k` may be negative).
    fn powi(self, k: i32) -> Self;

    /// The constant zero.
    #[inline]
    fn zero() -> Self {
        Self::from_f64(0.0)
    }
    /// The constant one.
    #[inline]
    fn one() -> Self {
        Self::from_f64(1.0)
    }
    /// `self²`.
    #[inline]
    fn square(self) -> Self {
        self * self
    }
}

impl Scalar for f64 {
    type Real = f64;
    #[inline]
    fn from_real(r: f64) -> Self {
        r
    }
    #[inline]
    fn scale_real(self, r: f64) -> Self {
        self * r
    }
    #[inline]
    fn from_f64(v: f64) -> Self {
        v
    }
    #[inline]
    fn scale(self, c: f64) -> Self {
        self * c
    }
    #[inline]
    fn add_f64(self, c: f64) -> Self {
        self + c
    }
    #[inline]
    fn sin(self) -> Self {
        libm::sin(self)
    }
    #[inline]
    fn cos(self) -> Self {
        libm::cos(self)
    }
    #[inline]
    fn tan(self) -> Self {
        libm::tan(self)
    }
    #[inline]
    fn exp(self) -> Self {
        libm::exp(self)
    }
    #[inline]
    fn ln(self) -> Self {
        libm::log(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        libm::sqrt(self)
    }
    #[inline]
    fn tanh(self) -> Self {
        libm::tanh(self)
    }
    #[inline]
    fn atan(self) -> Self {
        libm::atan(self)
    }
    #[inline]
    fn powi(self, k: i32) -> Self {
        powi_by_squaring(self, k)
    }
}

/// `x^k` by repeated squaring, written over [`Scalar`] so that every scalar
/// computes integer powers with the same sequence of products.
#[inline]
pub fn powi_by_squaring<S: Scalar>(x: S, k: i32) -> S {
    let mut base = x;
    let mut e = k.unsigned_abs();
    let mut acc = S::one();
    while e > 0 {
        if e & 1 == 1 {
            acc *= base;
        }
        e >>= 1;
        if e > 0 {
            base = base * base;
        }
    }
    if k < 0 {
        S::one() / acc
    } else {
        acc
    }
}
