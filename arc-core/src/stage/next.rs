//! Steps 2..ρ: stage `i` from the derivatives of stage `i − 1`.

use super::robust::{robust_feedback, Previous};
use super::{Regressor, StageInput, StageOut};
use crate::limits::MAX_THETA;
use crate::{Design, Scalar, Tuning};

/// Stage `i ≥ 2` of the recursion, given the derivatives of `α_(i−1)`.
#[derive(Clone, Copy, Debug)]
pub struct Next;

/// The derivatives of `α_(i−1)` that stage `i` needs (at the same stage
/// input `x`, on the same scalar).
#[derive(Clone, Copy, Debug)]
pub struct Derivatives<S> {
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

impl Next {
    /// `α_i`, `z_i`, `k_is` and `φ_i` (`2 ≤ i ≤ ρ`) at `x` with `tuning`,
    /// from `der`, the derivatives of `α_(i−1)` at `x` (the formulas of the
    /// [module docs](super)), on any scalar.
    pub fn eval<S: Scalar>(
        design: &Design,
        tuning: &Tuning<S::Real>,
        i: usize,
        x: &StageInput<S>,
        der: &Derivatives<S>,
    ) -> StageOut<S> {
        let n = design.n;
        let reg = Regressor::new(design, x);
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
