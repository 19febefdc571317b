//! The regressor ω and the filter combinations every stage needs.
//!
//! `ξ_i,2 = (A0^i η)_2`, `ξ_n,2 = −(A0^n η)_2`, `v_m = A0^m λ`, and
//! `ω = [ξ_(n−1),2, …, ξ_0,2, v_m,2, …, v_0,2, ψ_1,2, …, ψ_p,2] + e*_1 y`
//! (second components, 1-based). The estimated output velocity is
//! `ẏ̂ = ξ_n,2 + θ̂ᵀω`.

use super::StageInput;
use crate::filter::a0_mul;
use crate::limits::{MAX_N, MAX_THETA};
use crate::{Design, Scalar};

/// ω, ξ_n,2 and v_m at one stage input.
#[derive(Clone, Copy, Debug)]
pub struct Regressor<S> {
    /// `ξ_n,2`.
    pub xi_n2: S,
    /// `ω` (dim θ entries; entry n is `v_m,2`).
    pub omega: [S; MAX_THETA],
    /// `v_m = A0^m λ` (n entries).
    pub v_m: [S; MAX_N],
}

impl<S: Scalar> Regressor<S> {
    /// Compute ω, ξ_n,2 and v_m at `x`.
    pub fn new(design: &Design, x: &StageInput<S>) -> Self {
        let mut omega = [S::zero(); MAX_THETA];
        let (xi_n2, v_m) = filter_components(design, x, 1, &mut omega);
        omega[0] += x.y;
        Regressor { xi_n2, omega, v_m }
    }

    /// `ẏ̂ = ξ_n,2 + θ̂ᵀω`.
    pub fn y_dot_hat(&self, design: &Design, theta: &[S]) -> S {
        let mut acc = self.xi_n2;
        for j in 0..design.dim_theta() {
            acc += theta[j] * self.omega[j];
        }
        acc
    }
}

/// The first-component (output) form of the K-filter parametrisation:
///
/// ```text
/// y = ξ_n,1 + θᵀω⁽¹⁾ + ε_1,
/// ω⁽¹⁾ = [ξ_(n−1),1, …, ξ_0,1, v_m,1, …, v_0,1, ψ_1,1, …, ψ_p,1]
/// ```
///
/// (first components, 1-based; unlike ω no `y` is added: `x_1 = y` itself is
/// the state estimated by `x̂ = ξ_n + Σ θ_r (filter)_r`, and `ε_1` is the first
/// component of the observer error, which decays with the observer poles when
/// the plant is exactly in the class). It involves no derivative of `y`, so it
/// is the linear regression batch identification uses.
///
/// Writes `ω⁽¹⁾` (dim θ entries) into `omega1` and returns `ξ_n,1`.
///
/// # Panics
/// If `omega1` has fewer than dim θ entries.
pub fn output_regressor<S: Scalar>(design: &Design, x: &StageInput<S>, omega1: &mut [S]) -> S {
    filter_components(design, x, 0, omega1).0
}

/// Component `c` (0-based) of every filter combination in θ's order:
/// `out = [ξ_(n−1),c, …, ξ_0,c, v_m,c, …, v_0,c, ψ_1,c, …, ψ_p,c]` (dim θ
/// entries) with `ξ_i = A0^i η`, `v_i = A0^i λ`. Returns `(ξ_n,c, v_m)`,
/// `ξ_n = −A0^n η`.
#[inline]
fn filter_components<S: Scalar>(
    design: &Design,
    x: &StageInput<S>,
    c: usize,
    out: &mut [S],
) -> (S, [S; MAX_N]) {
    let (n, m) = (design.n, design.m);
    let k = &design.k[..n];
    let mut a = x.eta;
    let mut b = [S::zero(); MAX_N];
    for i in 0..n {
        out[n - 1 - i] = a[c];
        a0_mul(k, &a[..n], &mut b[..n]);
        a = b;
    }
    let xi_n = -a[c];
    let mut v = x.lambda;
    for i in 0..=m {
        out[n + m - i] = v[c];
        if i < m {
            a0_mul(k, &v[..n], &mut b[..n]);
            v = b;
        }
    }
    for j in 0..design.p {
        out[n + m + 1 + j] = x.psi[j * n + c];
    }
    (xi_n, v)
}
