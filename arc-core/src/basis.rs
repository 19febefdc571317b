//! Disturbance basis functions `q(y, t) = [q_1, …, q_p]`, the known shapes of
//! the modelled disturbance `Δ_n = qᵀc` (c adapted as part of θ).
//!
//! # Reference-dependent basis functions
//!
//! `q` may depend on `t` through the reference: `y_r(t)` and its derivatives
//! are known functions of time, so `q_j(y, t) = f(y, y_r(t), ẏ_r(t), ÿ_r(t))`
//! stays inside the paper's class. A smooth Coulomb friction in the desired
//! velocity, `tanh(ẏ_r/v_s)`, and a constant load, `1`, are the typical ones.
//! [`Basis::eval`] therefore receives `yr = [y_r, ẏ_r, ÿ_r]` (m, m/s, m/s²)
//! next to `y` and `t`.
//!
//! **Where q enters, and which reference derivatives the controller then
//! needs.** `q` enters the law only through the ψ filters,
//! `ψ_j' = A0 ψ_j + d q_j(y, t)`; ω holds the second components of ψ, never
//! `q` itself. So
//!
//! - `α_1` (built from ξ, v, ψ, θ̂, `y_r`, `ẏ_r`) does not contain `q`;
//! - `α_2` contains `q` undifferentiated: `α̇_1c` is the derivative of `α_1`
//!   along the calculable dynamics, and the tangent of ψ_j there is
//!   `A0 ψ_j + d q_j` (see `stage::next`, `differentiate`, which evaluates the
//!   basis at the stage input to build that tangent);
//! - each further stage `α_i`, `i ≥ 3`, differentiates `α_(i−1)` once more
//!   along the same dynamics, where a `y_r^(k)` carries the tangent
//!   `y_r^(k+1)`: `α_i` contains `q` differentiated `i − 2` times.
//!
//! If a basis term uses `y_r^(j)`, `α_ρ` therefore needs `y_r^(j+ρ−2)`. The
//! controller is given `y_r … y_r^(ρ)` (and `α_(i−1)` may use `y_r^(i−1)` at
//! most, whose tangent `y_r^(i)` is then known), so `j + ρ − 2 ≤ ρ`: **j ≤ 2
//! for every ρ**. That is why `eval` sees exactly `y_r`, `ẏ_r` and `ÿ_r`
//! ([`BASIS_REFERENCE_LEN`] entries), and why the spec language and `plant!`
//! refuse `yr3` and beyond. The same `q(y_k, t_k, y_r(t_k)…)` is held over a
//! sample to advance the ψ filters (the sampled loop).

use crate::Scalar;

/// How many reference entries a basis function sees: `[y_r, ẏ_r, ÿ_r]` (see
/// the [module docs](crate::basis) for why no higher derivative is available).
pub const BASIS_REFERENCE_LEN: usize = 3;

/// The basis `q(y, t)`, evaluable on any [`Scalar`] so that the stage recursion
/// can differentiate it (dual numbers) or trace it (symbolic scalar).
///
/// `y` is the measured output (plant units, e.g. m), `t` the time in seconds,
/// `yr = [y_r(t), ẏ_r(t), ÿ_r(t)]` the reference and its first two
/// derivatives at `t` (units of `y` per sᵏ). A basis that does not depend on
/// the reference ignores `yr`.
///
/// # Examples
///
/// ```
/// use arc_core::{Basis, Scalar};
///
/// /// Coulomb friction in the desired velocity and a constant load.
/// struct FrictionAndLoad;
///
/// impl Basis for FrictionAndLoad {
///     fn len(&self) -> usize {
///         2
///     }
///     fn eval<S: Scalar>(&self, _y: S, _t: S, yr: &[S; 3], out: &mut [S]) {
///         out[0] = yr[1].scale(100.0).tanh(); // tanh(ẏ_r / 0.01 m/s)
///         out[1] = S::one();
///     }
/// }
///
/// let mut q = [0.0; 2];
/// FrictionAndLoad.eval(0.0, 0.0, &[0.0, 0.5, 0.0], &mut q);
/// assert_eq!(q, [50.0f64.tanh(), 1.0]);
/// ```
pub trait Basis {
    /// Number of functions `p`.
    fn len(&self) -> usize;
    /// Whether there are no functions (`p = 0`).
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Write `q_j(y, t)` into `out[j]`, `j = 0..p` (`out.len() == p`), with
    /// `yr = [y_r, ẏ_r, ÿ_r]` at `t`.
    fn eval<S: Scalar>(&self, y: S, t: S, yr: &[S; BASIS_REFERENCE_LEN], out: &mut [S]);
}

/// The first [`BASIS_REFERENCE_LEN`] entries of `yr` (`[y_r, ẏ_r, …]`, at
/// least that long), as the array [`Basis::eval`] takes.
///
/// # Panics
/// If `yr` is shorter (a programmer error: the controller always holds
/// `ρ + 1 ≥ 3` entries).
pub fn basis_reference<S: Copy>(yr: &[S]) -> [S; BASIS_REFERENCE_LEN] {
    [yr[0], yr[1], yr[2]]
}

/// The empty basis (`p = 0`): no modelled disturbance.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoBasis;

impl Basis for NoBasis {
    fn len(&self) -> usize {
        0
    }
    fn eval<S: Scalar>(&self, _y: S, _t: S, _yr: &[S; BASIS_REFERENCE_LEN], _out: &mut [S]) {}
}

impl<B: Basis + ?Sized> Basis for &B {
    fn len(&self) -> usize {
        (**self).len()
    }
    fn eval<S: Scalar>(&self, y: S, t: S, yr: &[S; BASIS_REFERENCE_LEN], out: &mut [S]) {
        (**self).eval(y, t, yr, out)
    }
}
