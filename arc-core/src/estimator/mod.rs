//! An indirect least-squares estimate of θ beside the direct adaptation.
//!
//! **Why.** The direct adaptation `θ̂' = Proj(Γτ)`, `τ = Σ φ_i z_i`, is
//! driven by the tracking errors `z_i`. The better the loop tracks, the less
//! it learns: on the linear motor with a 1 µm encoder, `z_1` sits at the
//! quantum and `b̂_0` stays where it started (25 against a true 50) whatever
//! Γ the loop tolerates. The K-filters hold the information anyway: their
//! *output* parametrisation
//!
//! ```text
//! y = ξ_n,1 + θᵀω⁽¹⁾ + ε_1                     (crate::stage::output_regressor)
//! ```
//!
//! is a static linear regression on signals the controller already has
//! (`ε_1` decays with the observer poles for a plant of the class). This
//! module estimates θ from it by recursive least squares and *pulls* the
//! controller's θ̂ toward that estimate — the structure of Yao's
//! direct/indirect ARC, where the estimator serves parameter convergence and
//! the direct law keeps serving tracking.
//!
//! **One sample** (`h = T_s`; `x` the stage input *before* the filters
//! advance, `y_k` the sample's output; sums over the uncertain parameters;
//! `θ_M,r = θ_max,r − θ_min,r`):
//!
//! ```text
//! ȳ    = (y_k + y_(k−1))/2   (y_k at the first sample; y_k under OutputHold::Ramp)
//! w    = ω⁽¹⁾(x),   e = ȳ − ξ_n,1(x) − θ_lsᵀw          prediction error
//! den  = λ + wᵀPw,  λ = 1 − h/T_f                      forgetting
//! θ_ls,r ← clamp(θ_ls,r + sat_(h·rate_r)((Pw)_r e/den), θ_min,r, θ_max,r)
//! P    ← (P − (Pw)(Pw)ᵀ/den)/λ,  then  P_rs ← s_r s_s P_rs  with
//!        s_r = √(L_r/P_rr) where P_rr > L_r = max(p_max θ_M,r², λ·P_rr),  else 1
//! θ̂_r  ← clamp(θ̂_r + h σ_r (θ_ls,r − θ̂_r), θ_min,r, θ_max,r)   after the direct update
//! ```
//!
//! with `P(0) = p0·diag(θ_M,r²)` and `θ_ls(0) = θ_init`.
//!
//! - **ȳ, the half-sample output.** The filters are advanced with `y_k`
//!   held over `[t_k, t_k+1]` (`crate::filter`), so at `t_k` they have seen a
//!   staircase of `y` whose average lag is `T_s/2`. Comparing the regression
//!   with `y_k` itself leaves the error `≈ (T_s/2) ẏ`, which the fit
//!   attributes to the velocity parameter: `−â_(n−1)` comes out too large by
//!   `k_n T_s/2` at low frequency (5.1 of 12.5 on the motor, with
//!   `k_2 = 25600` and `T_s = 4e-4`). ȳ is the output half a sample earlier,
//!   to second order in `T_s` (`tests/it/estimator.rs` measures both).
//!   With [`crate::OutputHold::Ramp`] η sees `y` along the straight line
//!   between samples instead, with no such lag, and the fit compares `y_k`
//!   itself.
//! - **The covariance cap.** With forgetting, `P` grows in every direction
//!   the regressor does not excite — at a constant velocity `b_0` and the
//!   friction are indistinguishable — and the estimate then wanders there.
//!   The forgetting may not push a diagonal entry above `p_max θ_M,r²`; an
//!   entry already above it (the first seconds, from `p0`) is not enlarged.
//! - **The rate limit** bounds how fast the estimate, and with it the pull,
//!   can move.
//!
//! **What Theorem 1 then says.** θ̂ stays in its box (every update is
//! clamped), so every robust term keeps its meaning. The pull is an extra
//! term of `θ̂'` the canonical design was not sized for: in step `i` it
//! enters `ż_i` as `−Σ_r (∂α_(i−1)/∂θ̂_r) σ_r (θ_ls,r − θ̂_r)`, bounded by
//! `Σ_r |∂α_(i−1)/∂θ̂_r| σ_r θ_M,r`. The `C_θ` part of `k_is`,
//! `Σ_r (∂α_(i−1)/∂θ̂_r C_θi,r)² z_i²`, is what attenuates `θ̂'` terms, and
//! Theorem 1's gain condition `c_φ,r² ≥ (ρ/4) Σ_j 1/c_θj,r²` already spends
//! all of it on the `Γτ` term. With slack — the condition met with a factor
//! `1 + s` — a fraction `κ = s/(1 + s)` of it can take the pull (Young's
//! inequality) at a residual `Σ_i Σ_r (σ_r θ_M,r)²/(4κ C_θi,r²)` added to
//! the final bound: `(1 + s)/s` times the naive `Σ (σθ_M)²/(4C_θ²)`, about
//! 100 times with the flagship's 1 % slack. Without slack the proof does not
//! cover the pull. The bound `arc check` prints (eq. 57) includes neither,
//! and asymptotic tracking (guarantee B) is not claimed with an estimator.
//! The bounded robust terms, which assume `|θ̂'| ≤ θ̇_M`, are refused with an
//! estimator ([`crate::DesignError::EstimatorWithBounded`]).
//!
//! The estimator is run by the runtime controller
//! ([`crate::Controller::with_estimator`]); the generated Rust and C and the
//! `from_spec!` / `plant!` controllers run the direct law only.

mod least_squares;

pub use least_squares::Estimator;

/// The estimator's settings, as borrowed slices (see the module docs).
#[derive(Clone, Copy, Debug)]
pub struct EstimatorSpec<'a> {
    /// `T_f > 0` (s): the forgetting time, `λ = 1 − T_s/T_f`; `f64::INFINITY`
    /// for none. Must exceed `T_s`.
    pub forgetting_time: f64,
    /// `p0 > 0`: `P(0) = p0·diag(θ_M,r²)`, in 1/(unit of ω⁽¹⁾)². The product
    /// `p0 θ_M,r² |ω⁽¹⁾_r|²` sets how hard the first samples move the fit:
    /// ≫ 1 converges within a few samples but trusts the first, badly
    /// tracked ones, and the pull hands their wild fits to θ̂; ~1–10 is the
    /// safer start (see the spec guide).
    pub p0: f64,
    /// `p_max > 0`: the forgetting keeps `P_rr ≤ p_max θ_M,r²` (windup guard).
    pub p_max: f64,
    /// `rate_r ≥ 0` (units of θ_r per second, dim θ entries): the largest
    /// change of `θ_ls,r` per second. A parameter with `rate_r = 0` is not
    /// estimated: `θ_ls,r` stays at `θ_init,r` and `P` has no row for it (so
    /// a basis function meant for the direct adaptation alone does not
    /// disturb the regression's other estimates).
    pub rate: &'a [f64],
    /// `σ_r ≥ 0` (1/s, dim θ entries, `T_s σ_r ≤ 1`): how fast θ̂_r is
    /// pulled toward `θ_ls,r`; 0 leaves θ̂_r to the direct adaptation alone.
    /// Ignored on known parameters and on parameters with `rate_r = 0` (not
    /// estimated, so there is nothing to pull toward).
    pub pull: &'a [f64],
}
