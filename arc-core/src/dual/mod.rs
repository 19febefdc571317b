//! Forward-mode dual numbers `Dual<T, K>`: a value and `K` directional
//! derivatives, nestable (`Dual<Dual<f64, K>, K>`).
//!
//! A dual number `a = a₀ + Σ_k a_k ε_k` with `ε_j ε_k = 0` carries the value
//! `a₀` and the derivatives `a_k` of that value along `K` seeded directions.
//! Every operation applies the chain rule once: for an elementary function `f`,
//! `f(a) = f(a₀) + f'(a₀) Σ_k a_k ε_k`, where `f(a₀)` and `f'(a₀)` are computed
//! on the inner scalar `T` (num-dual's pattern). Because `T` may itself be a dual,
//! nesting gives derivatives of derivatives, which the stage recursion uses:
//! stage `i` evaluates stage `i − 1` on `Dual<S, K>`.
//!
//! Why not `num-dual`: it requires `std` and `num_traits::Float` (whose methods
//! we cannot all honour on a symbolic scalar), while this type implements only
//! our crate's [`Scalar`] and works in `no_std`.

mod elementary;
mod ops;

use crate::Scalar;

/// A value `re` with `K` directional derivatives `eps`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<T, const K: usize> {
    /// The value (real part).
    pub re: T,
    /// The derivatives along the `K` seeded directions.
    pub eps: [T; K],
}

impl<T: Scalar, const K: usize> Dual<T, K> {
    /// A constant: value `re`, all derivatives zero.
    #[inline]
    pub fn constant(re: T) -> Self {
        Self {
            re,
            eps: [T::zero(); K],
        }
    }

    /// A variable seeded along direction `k`: derivative one there, zero elsewhere.
    ///
    /// # Panics
    /// If `k >= K` (a programmer error).
    #[inline]
    pub fn variable(re: T, k: usize) -> Self {
        let mut d = Self::constant(re);
        d.eps[k] = T::one();
        d
    }

    /// The chain rule for a function with value `f` and derivative `df` at `re`.
    #[inline]
    pub(crate) fn chain(&self, f: T, df: T) -> Self {
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e *= df;
        }
        Self { re: f, eps }
    }
}

#[cfg(test)]
mod tests;
