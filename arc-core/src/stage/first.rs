//! Step 1: the virtual control α_1 for `v_m,2` (paper eqs. 22–33).

use super::robust::robust_feedback;
use super::{Regressor, StageInput, StageOut};
use crate::{Design, Scalar, Tuning};

/// Stage 1 of the recursion (no derivatives needed).
#[derive(Clone, Copy, Debug)]
pub struct First;

impl First {
    /// `α_1`, `z_1`, `k_1s` and `φ_1` at `x` with `tuning` (the formulas of
    /// the [module docs](super)), on any scalar.
    pub fn eval<S: Scalar>(
        design: &Design,
        tuning: &Tuning<S::Real>,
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
        let (k_s, robust) = robust_feedback(design, tuning, step, &phi, z1, None);
        let alpha = alpha_a - robust.scale_real(tuning.inv_b_min);
        StageOut {
            alpha,
            z: z1,
            k_s,
            phi,
        }
    }
}
