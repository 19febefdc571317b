//! Step 1: the virtual control α_1 for `v_m,2` (paper eqs. 22–33).

use super::{Level, Regressor, StageInput, StageOut};
use crate::{Basis, Design, Scalar};

/// Stage 1 of the recursion (no derivatives needed).
#[derive(Clone, Copy, Debug)]
pub struct First;

impl Level for First {
    const INDEX: usize = 1;

    fn eval<S: Scalar, B: Basis>(design: &Design, _basis: &B, x: &StageInput<S>) -> StageOut<S> {
        let reg = Regressor::new(design, x);
        let n = design.n;
        let dim = design.dim_theta();
        let step = &design.steps[0];
        let z1 = x.y - x.yr[0];
        // θ̂ᵀω̄: ω̄ is ω with entry n (the virtual control v_m,2) removed.
        let mut model = reg.xi_n2 - x.yr[1];
        for j in (0..dim).filter(|&j| j != n) {
            model += x.theta[j] * reg.omega[j];
        }
        let alpha_a = -model / x.theta[n];
        let mut phi = reg.omega;
        phi[n] = alpha_a;
        let (k_s, h) = robust_sums(design, &step.c_phi, &phi, S::from_f64(step.g));
        let gain = k_s + h.scale(1.0 / (4.0 * step.eps1)) + S::from_f64(1.0 / (4.0 * step.eps2));
        let alpha = alpha_a - (gain * z1).scale(1.0 / design.b_min());
        StageOut {
            alpha,
            z: z1,
            k_s,
            phi,
        }
    }
}

/// `(base + Σ_r (c_φ,r Γ_r φ_r)², ‖θ_M‖² Σ_r φ_r²)` over the uncertain parameters.
#[inline]
pub(super) fn robust_sums<S: Scalar>(design: &Design, c_phi: &[f64], phi: &[S], base: S) -> (S, S) {
    let mut k_s = base;
    let mut norm = S::zero();
    for &r in design.uncertain() {
        let w = c_phi[r] * design.gamma[r];
        if w != 0.0 {
            k_s += phi[r].scale(w).square();
        }
        norm += phi[r].square();
    }
    (k_s, norm.scale(design.theta_m_sq))
}
