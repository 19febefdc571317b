//! The tuning: the gains and bounds the law reads, on any real type.
//!
//! The design's *structure* — orders, D(s), observer, which parameters are
//! known (θ_min = θ_max) and which uncertain — fixes the shape of the stage
//! recursion. Its *tuning* — the step gains g_i, ε_i1, ε_i2, C_φi, C_θi, the
//! rates Γ and the bounds θ_min, θ_max — only enters as numbers. [`Gains`]
//! holds the tuning as the spec writes it; [`Tuning`] the quantities the
//! recursion multiplies by, derived from it by [`Tuning::from_gains`]:
//!
//! ```text
//! 1/b_min = 1/θ_min[n]                      (stage 1's α_1 = α_1a − k_1 z_1 / b_min)
//! ‖θ_M‖²  = Σ_uncertain (θ_max,r − θ_min,r)²   (h_i = ‖θ_M‖² ‖φ_i‖²)
//! 1/(4ε_i1), 1/(4ε_i2)                       (canonical robust terms)
//! (ε_i1/κ)², (ε_i2/κ)², δ̄², q θ̇_M,r²       (bounded robust terms, κ = 0.300283…)
//! w_i,r   = C_φi,r Γ_r                        (k_is ∋ (w_i,r φ_i,r)²)
//! C_θi,r
//! ```
//!
//! Both are generic over the real type `R` of a [`Scalar`] (its
//! [`Scalar::Real`]): `f64` at run time — [`crate::Design`] keeps a
//! `Tuning<f64>` computed once — and a graph input in the symbolic trace, so
//! generated code can take its gains at run time: a tuning change does not
//! regenerate or recompile anything.

use crate::limits::{MAX_RHO, MAX_THETA};
use crate::stage::robust::BOUNDED_KAPPA;
use crate::{Design, Scalar};

/// The tuning as written in a spec, on real type `R` (fixed capacity; `ρ`
/// steps and `dim θ` entries used). Entries of known parameters are ignored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains<R> {
    /// `g_i` of each step.
    pub g: [R; MAX_RHO],
    /// `ε_i1` of each step.
    pub eps1: [R; MAX_RHO],
    /// `ε_i2` of each step.
    pub eps2: [R; MAX_RHO],
    /// `C_φi` diagonal of each step.
    pub c_phi: [[R; MAX_THETA]; MAX_RHO],
    /// `C_θi` diagonal of each step (unused for step 1).
    pub c_theta: [[R; MAX_THETA]; MAX_RHO],
    /// Diagonal of Γ.
    pub gamma: [R; MAX_THETA],
    /// Lower bounds θ_min.
    pub theta_min: [R; MAX_THETA],
    /// Upper bounds θ_max.
    pub theta_max: [R; MAX_THETA],
    /// `δ̄`, the known bound of the lumped disturbance `|Δ̄_1|` (units of ẏ)
    /// that the bounded robust terms attenuate ([`crate::RobustForm::Bounded`];
    /// unused by the canonical terms).
    pub delta_bar: R,
    /// `θ̇_M`, the adaptation rate limit `|θ̂'_r| ≤ θ̇_M,r` of the bounded
    /// robust terms (unused by the canonical terms).
    pub rate_max: [R; MAX_THETA],
}

impl<R: Copy> Gains<R> {
    /// Every entry `v`.
    pub fn filled(v: R) -> Self {
        Self {
            g: [v; MAX_RHO],
            eps1: [v; MAX_RHO],
            eps2: [v; MAX_RHO],
            c_phi: [[v; MAX_THETA]; MAX_RHO],
            c_theta: [[v; MAX_THETA]; MAX_RHO],
            gamma: [v; MAX_THETA],
            theta_min: [v; MAX_THETA],
            theta_max: [v; MAX_THETA],
            delta_bar: v,
            rate_max: [v; MAX_THETA],
        }
    }

    /// Each entry mapped by `f`.
    pub fn map<T: Copy>(&self, f: impl Fn(R) -> T) -> Gains<T> {
        let row = |r: &[R; MAX_THETA]| r.map(&f);
        Gains {
            g: self.g.map(&f),
            eps1: self.eps1.map(&f),
            eps2: self.eps2.map(&f),
            c_phi: self.c_phi.each_ref().map(row),
            c_theta: self.c_theta.each_ref().map(row),
            gamma: self.gamma.map(&f),
            theta_min: self.theta_min.map(&f),
            theta_max: self.theta_max.map(&f),
            delta_bar: f(self.delta_bar),
            rate_max: self.rate_max.map(&f),
        }
    }
}

/// What stage `i` multiplies by (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepTuning<R> {
    /// `g_i`.
    pub g: R,
    /// `1/(4ε_i1)`.
    pub inv_4eps1: R,
    /// `1/(4ε_i2)`.
    pub inv_4eps2: R,
    /// `w_i,r = C_φi,r Γ_r` on uncertain parameters (zero elsewhere, unused).
    pub c_phi_gamma: [R; MAX_THETA],
    /// `C_θi,r` on uncertain parameters (zero elsewhere and for step 1, unused).
    pub c_theta: [R; MAX_THETA],
    /// `(ε_i1/κ)²`, κ = [`crate::stage::robust::BOUNDED_KAPPA`]: the bounded
    /// parametric term's `e²`.
    pub bounded_e1_sq: R,
    /// `(ε_i2/κ)²`: the bounded disturbance term's `e²`.
    pub bounded_e2_sq: R,
}

/// The numbers the stage recursion reads (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tuning<R> {
    /// `1/b_min = 1/θ_min[n]`.
    pub inv_b_min: R,
    /// `‖θ_M‖² = Σ_uncertain (θ_max − θ_min)²`.
    pub theta_m_sq: R,
    /// `δ̄²` (bounded robust terms).
    pub delta_bar_sq: R,
    /// `q θ̇_M,r²` on uncertain parameters, `q` their number (bounded robust
    /// terms: `w_θ = Σ_r (∂α_(i−1)/∂θ̂_r)² q θ̇_M,r²`).
    pub rate_sq_q: [R; MAX_THETA],
    /// Per step, `i = 1..ρ`.
    pub steps: [StepTuning<R>; MAX_RHO],
}

impl<R: Scalar> Tuning<R> {
    /// All zeros (a placeholder, not a valid tuning).
    pub fn zeros() -> Self {
        let zero = R::zero();
        let step = StepTuning {
            g: zero,
            inv_4eps1: zero,
            inv_4eps2: zero,
            c_phi_gamma: [zero; MAX_THETA],
            c_theta: [zero; MAX_THETA],
            bounded_e1_sq: zero,
            bounded_e2_sq: zero,
        };
        Tuning {
            inv_b_min: zero,
            theta_m_sq: zero,
            delta_bar_sq: zero,
            rate_sq_q: [zero; MAX_THETA],
            steps: [step; MAX_RHO],
        }
    }

    /// The derived quantities of `gains` for `design`'s structure, each by
    /// the formula of the module docs in that order of operations (so the
    /// runtime's `f64` tuning and a symbolic trace agree to the bit).
    pub fn from_gains(design: &Design, gains: &Gains<R>) -> Self {
        let mut t = Self::zeros();
        t.inv_b_min = R::one() / gains.theta_min[design.n()];
        for &r in design.uncertain() {
            let width = gains.theta_max[r] - gains.theta_min[r];
            t.theta_m_sq += width * width;
        }
        t.delta_bar_sq = gains.delta_bar * gains.delta_bar;
        let q = R::from_f64(design.uncertain().len() as f64);
        for &r in design.uncertain() {
            t.rate_sq_q[r] = q * (gains.rate_max[r] * gains.rate_max[r]);
        }
        let inv_kappa = R::from_f64(1.0 / BOUNDED_KAPPA);
        for i in 0..design.rho() {
            let s = &mut t.steps[i];
            s.g = gains.g[i];
            s.inv_4eps1 = R::one() / (R::from_f64(4.0) * gains.eps1[i]);
            s.inv_4eps2 = R::one() / (R::from_f64(4.0) * gains.eps2[i]);
            let (e1, e2) = (gains.eps1[i] * inv_kappa, gains.eps2[i] * inv_kappa);
            s.bounded_e1_sq = e1 * e1;
            s.bounded_e2_sq = e2 * e2;
            for &r in design.uncertain() {
                s.c_phi_gamma[r] = gains.c_phi[i][r] * gains.gamma[r];
                if i > 0 {
                    s.c_theta[r] = gains.c_theta[i][r];
                }
            }
        }
        t
    }
}
