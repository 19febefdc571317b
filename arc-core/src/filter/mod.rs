//! Kreisselmeier filters (K-filters) and their exact sampled form.
//!
//! With `A0` the observer matrix (first column `−k`, ones on the
//! super-diagonal), the filters are
//!
//! ```text
//! η' = A0 η + e_n y,    λ' = A0 λ + e_n u,    ψ_j' = A0 ψ_j + d q_j(y, t)  (j = 1..p)
//! ```
//!
//! with `d = [0_(n−l−1); d_l, …, d_0]`. The paper's other filters are algebraic
//! in these: `ξ_i = A0^i η` (`i = 0..n−1`), `ξ_n = −A0^n η`, `v_i = A0^i λ`
//! (`i = 0..m`). Because `A0` is a companion-like matrix, `A0 x` costs `O(n)`:
//! `(A0 x)_j = −k_j x_1 + x_(j+1)` (1-based, `x_(n+1) = 0`).
//!
//! [`Zoh`] advances the filters exactly over one sample with their inputs held.

mod discretize;
pub mod expm;

pub use discretize::Zoh;

use crate::Scalar;

/// `out = A0 x` for `A0 = [−k | I_(n−1); 0]` (first column `−k`, ones on the
/// super-diagonal), with `n = x.len()`.
///
/// # Panics
/// If `k` or `out` is shorter than `x`.
#[inline]
pub fn a0_mul<S: Scalar>(k: &[f64], x: &[S], out: &mut [S]) {
    let n = x.len();
    for j in 0..n {
        let mut v = x[0].scale(-k[j]);
        if j + 1 < n {
            v += x[j + 1];
        }
        out[j] = v;
    }
}
