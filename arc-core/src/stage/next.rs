//! Steps 2..ρ: stage `i` from stage `i − 1` evaluated on dual numbers.

use core::marker::PhantomData;

use super::robust::{robust_feedback, Previous};
use super::{Level, Regressor, StageInput, StageOut};
use crate::filter::a0_mul;
use crate::limits::{MAX_N, MAX_P, MAX_RHO, MAX_THETA};
use crate::{basis_reference, Basis, Design, Dual, Scalar, Tuning};

/// Stage `P::INDEX + 1`, differentiating stage `P` with `K` dual directions
/// (`K ≥ 2 + #uncertain`; unused directions stay zero).
#[derive(Clone, Copy, Debug)]
pub struct Next<P, const K: usize>(PhantomData<P>);

/// The derivatives of `α_(i−1)` that stage `i` needs.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Derivatives<S> {
    /// `α_(i−1)`.
    pub alpha: S,
    /// `z_(i−1)`.
    pub z_prev: S,
    /// `∂α_(i−1)/∂y`.
    pub d_y: S,
    /// `∂α_(i−1)/∂θ̂_r` (zero on known parameters).
    pub d_theta: [S; MAX_THETA],
    /// `α̇_(i−1)c`.
    pub dot_c: S,
}

/// Lift `x` to `Dual<S, K>`, seeded along `∂/∂y` (slot 0), `∂/∂θ̂_r` for the
/// uncertain `r` (slots `1..=q`) and the calculable vector field `f(x)` (slot
/// `q + 1`), then evaluate `P` there and read the derivatives off.
pub(crate) fn differentiate<P: Level, S: Scalar, B: Basis, const K: usize>(
    design: &Design,
    tuning: &Tuning<S::Real>,
    basis: &B,
    x: &StageInput<S>,
    reg: &Regressor<S>,
) -> Derivatives<S> {
    let n = design.n;
    let p = design.p;
    let q = design.n_uncertain;
    let fslot = q + 1;
    debug_assert!(
        K > fslot,
        "K = {K} dual directions cannot hold {} seeds",
        q + 2
    );
    let k = &design.k[..n];
    let c = Dual::<S, K>::constant;
    let mut xd = StageInput::<Dual<S, K>>::zeros();

    // The vector field f(x) of the calculable dynamics, written into slot `fslot`.
    let mut tan = [S::zero(); MAX_N];
    xd.t = c(x.t);
    xd.t.eps[fslot] = S::one();
    xd.y = c(x.y);
    xd.y.eps[0] = S::one();
    xd.y.eps[fslot] = reg.y_dot_hat(design, &x.theta);
    // η' = A0 η + e_n y
    a0_mul(k, &x.eta[..n], &mut tan[..n]);
    tan[n - 1] += x.y;
    for i in 0..n {
        xd.eta[i] = c(x.eta[i]);
        xd.eta[i].eps[fslot] = tan[i];
    }
    // λ' = A0 λ (the u term only reaches λ_n, on which α_(i−1) does not depend)
    a0_mul(k, &x.lambda[..n], &mut tan[..n]);
    for i in 0..n {
        xd.lambda[i] = c(x.lambda[i]);
        xd.lambda[i].eps[fslot] = tan[i];
    }
    // ψ_j' = A0 ψ_j + d q_j(y, t) (q may read y_r, ẏ_r, ÿ_r: see `crate::basis`)
    let mut qv = [S::zero(); MAX_P];
    basis.eval(x.y, x.t, &basis_reference(&x.yr), &mut qv[..p]);
    for j in 0..p {
        let psi = &x.psi[j * n..(j + 1) * n];
        a0_mul(k, psi, &mut tan[..n]);
        for i in 0..n {
            let mut e = c(psi[i]);
            e.eps[fslot] = tan[i] + qv[j].scale(design.d[i]);
            xd.psi[j * n + i] = e;
        }
    }
    // θ̂' = 0 along the calculable dynamics; seeds for ∂/∂θ̂_r.
    for j in 0..design.dim_theta() {
        xd.theta[j] = c(x.theta[j]);
    }
    for (slot, &r) in design.uncertain().iter().enumerate() {
        xd.theta[r].eps[1 + slot] = S::one();
    }
    // y_r^(k)' = y_r^(k+1); α_(i−1) depends on y_r..y_r^(i−1) only, so the
    // last derivative's tangent is never used and is left at zero.
    let rho = design.rho();
    for kk in 0..=rho.min(MAX_RHO) {
        xd.yr[kk] = c(x.yr[kk]);
        if kk < rho {
            xd.yr[kk].eps[fslot] = x.yr[kk + 1];
        }
    }

    let prev = P::eval::<Dual<S, K>, B>(design, tuning, basis, &xd);
    let mut d_theta = [S::zero(); MAX_THETA];
    for (slot, &r) in design.uncertain().iter().enumerate() {
        d_theta[r] = prev.alpha.eps[1 + slot];
    }
    Derivatives {
        alpha: prev.alpha.re,
        z_prev: prev.z.re,
        d_y: prev.alpha.eps[0],
        d_theta,
        dot_c: prev.alpha.eps[fslot],
    }
}

impl<P: Level, const K: usize> Level for Next<P, K> {
    const INDEX: usize = P::INDEX + 1;

    fn eval<S: Scalar, B: Basis>(
        design: &Design,
        tuning: &Tuning<S::Real>,
        basis: &B,
        x: &StageInput<S>,
    ) -> StageOut<S> {
        let i = Self::INDEX;
        let n = design.n;
        let reg = Regressor::new(design, x);
        let der = differentiate::<P, S, B, K>(design, tuning, basis, x, &reg);
        let step = &tuning.steps[i - 1];
        // z_i = v_m,i − α_(i−1)
        let z = reg.v_m[i - 1] - der.alpha;
        let feedback = reg.v_m[0].scale(design.k[i - 1]) + der.dot_c;
        let alpha_a = if i == 2 {
            // −b̂_m z_1 + k_2 v_m,1 + α̇_1c  (z_(i−1) = z_1 here)
            feedback - x.theta[n] * der.z_prev
        } else {
            feedback - der.z_prev
        };
        // φ_i = [e*_b z_1]_(i = 2) − (∂α_(i−1)/∂y) ω
        let mut phi = [S::zero(); MAX_THETA];
        for j in 0..design.dim_theta() {
            phi[j] = -(der.d_y * reg.omega[j]);
        }
        if i == 2 {
            phi[n] += der.z_prev;
        }
        let prev = Previous {
            d_y: der.d_y,
            d_theta: &der.d_theta,
        };
        let (k_s, robust) = robust_feedback(design, tuning, step, &phi, z, Some(prev));
        let alpha = alpha_a - robust;
        StageOut { alpha, z, k_s, phi }
    }
}
