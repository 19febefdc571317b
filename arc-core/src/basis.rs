//! Disturbance basis functions `q(y, t) = [q_1, …, q_p]`, the known shapes of
//! the modelled disturbance `Δ_n = qᵀc` (c adapted as part of θ).

use crate::Scalar;

/// The basis `q(y, t)`, evaluable on any [`Scalar`] so that the stage recursion
/// can differentiate it (dual numbers) or trace it (symbolic scalar).
///
/// `y` is the measured output (plant units, e.g. m), `t` the time in seconds.
pub trait Basis {
    /// Number of functions `p`.
    fn len(&self) -> usize;
    /// Whether there are no functions (`p = 0`).
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Write `q_j(y, t)` into `out[j]`, `j = 0..p` (`out.len() == p`).
    fn eval<S: Scalar>(&self, y: S, t: S, out: &mut [S]);
}

/// The empty basis (`p = 0`): no modelled disturbance.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoBasis;

impl Basis for NoBasis {
    fn len(&self) -> usize {
        0
    }
    fn eval<S: Scalar>(&self, _y: S, _t: S, _out: &mut [S]) {}
}

impl<B: Basis + ?Sized> Basis for &B {
    fn len(&self) -> usize {
        (**self).len()
    }
    fn eval<S: Scalar>(&self, y: S, t: S, out: &mut [S]) {
        (**self).eval(y, t, out)
    }
}
