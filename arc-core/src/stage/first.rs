//! Step 1: the virtual control α_1 for `v_m,2` (paper eqs. 22–33).

use super::{Level, Regressor, StageInput, StageOut};
use crate::{Basis, Design, Scalar, Tuning};

/// Stage 1 of the recursion (no derivatives needed).
#[derive(Clone, Copy, Debug)]
pub struct First;

impl Level for First {
    const INDEX: usize = 1;

    fn eval<S: Scalar, B: Basis>(
        design: &Design,
        tuning: &Tuning<S::Real>,
        _basis: &B,
        x: &StageInput<S>,
    ) -> StageOut<S> {
        let reg = Regressor::new(design, x);
        let n = design.n;
        let dim = design.dim_theta();
        let step = &tuning.steps[0];
        let z1 = x.y - x.yr[0];
        // θ̂ᵀω̄: ω̄ is ω with entry n (the virtual control v_m,2) removed.
        let mut model = reg.xi_n2 - x.yr[1];
        for j in (0..dim).filter(|&j| j != n) {
            model += x.theta[j] * reg.omega[j];
        }
        let alpha_a = -model / x.theta[n];
        let mut phi = reg.omega;
        phi[n] = alpha_a;
        let (k_s, h) = robust_sums(
            design,
            tuning,
            &step.c_phi_gamma,
            &phi,
            S::from_real(step.g),
        );
        let gain = k_s + h.scale_real(step.inv_4eps1) + S::from_real(step.inv_4eps2);
        let alpha = alpha_a - (gain * z1).scale_real(tuning.inv_b_min);
        StageOut {
            alpha,
            z: z1,
            k_s,
            phi,
        }
    }
}

/// `(base + Σ_r (w_r φ_r)², ‖θ_M‖² Σ_r φ_r²)` over the uncertain parameters,
/// `w_r = C_φ,r Γ_r` (a zero `w_r`, as on a parameter with Γ_r = 0, adds an
/// exact `+0`).
#[inline]
pub(super) fn robust_sums<S: Scalar>(
    design: &Design,
    tuning: &Tuning<S::Real>,
    c_phi_gamma: &[S::Real],
    phi: &[S],
    base: S,
) -> (S, S) {
    let mut k_s = base;
    let mut norm = S::zero();
    for &r in design.uncertain() {
        k_s += phi[r].scale_real(c_phi_gamma[r]).square();
        norm += phi[r].square();
    }
    (k_s, norm.scale_real(tuning.theta_m_sq))
}
