//! The calculable vector field `f(x)`: the time derivative of the stage
//! input along the dynamics the controller can compute, θ̂ frozen.
//!
//! ```text
//! t' = 1,   y' = ŷ̇ = ξ_n,2 + θ̂ᵀω,   η' = A0 η + e_n y,   λ' = A0 λ,
//! ψ_j' = A0 ψ_j + d q_j(y, t),   θ̂' = 0,   y_r^(k)' = y_r^(k+1) (k < ρ),   y_r^(ρ)' = 0.
//! ```
//!
//! `λ'` leaves out the `e_n u` term: `α_(i−1)` never depends on `λ_n` (only
//! on `v_m,j = (A0^m λ)_j` for `j ≤ i − 1 ≤ ρ − 1 = n − m − 1`, which reach
//! `λ` up to `λ_(n−1)`). `y_r^(ρ)'` is left at zero: `α_(i−1)` reads the
//! reference up to `y_r^(i−1)` only. `α̇_(i−1)c = ∇α_(i−1) · f(x)`.

use super::{Regressor, StageInput};
use crate::filter::a0_mul;
use crate::limits::{MAX_N, MAX_RHO};
use crate::{Design, Scalar};

/// `f(x)` at `x`, with `q = q(y, t)` (p entries) already evaluated there.
pub fn calculable_field<S: Scalar>(design: &Design, x: &StageInput<S>, q: &[S]) -> StageInput<S> {
    let n = design.n;
    let k = &design.k[..n];
    let reg = Regressor::new(design, x);
    let mut f = StageInput::zeros();
    f.t = S::one();
    f.y = reg.y_dot_hat(design, &x.theta);
    // η' = A0 η + e_n y
    a0_mul(k, &x.eta[..n], &mut f.eta[..n]);
    f.eta[n - 1] += x.y;
    // λ' = A0 λ (see the module docs for the missing u term)
    a0_mul(k, &x.lambda[..n], &mut f.lambda[..n]);
    // ψ_j' = A0 ψ_j + d q_j(y, t)
    let mut tan = [S::zero(); MAX_N];
    for j in 0..design.p {
        a0_mul(k, &x.psi[j * n..(j + 1) * n], &mut tan[..n]);
        for i in 0..n {
            f.psi[j * n + i] = tan[i] + q[j].scale(design.d[i]);
        }
    }
    // y_r^(k)' = y_r^(k+1)
    for kk in 0..design.rho().min(MAX_RHO) {
        f.yr[kk] = x.yr[kk + 1];
    }
    f
}
