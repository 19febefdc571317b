//! The loop-gain terms: the total coefficient κ_i of `z_i` in `α_i`, term by
//! term — the diagnostic that tells *which* gain drives a loop the
//! sampled-loop check ([`super::verdict`]) finds unstable.
//!
//! From the canonical stages:
//!
//! ```text
//! step 1:  α_1 = α_1a − κ_1 z_1,  κ_1 = (k_1s + h_1/(4ε_11) + 1/(4ε_12)) / b_min,
//!          k_1s = g_1 + ‖C_φ1 Γ φ_1‖²
//! step i:  α_i = α_ia − κ_i z_i,  κ_i = k_is + h_i/(4ε_i1) + (∂α_(i−1)/∂y)²/(4ε_i2),
//!          k_is = g_i + ‖(∂α_(i−1)/∂θ̂) C_θi‖² + ‖C_φi Γ φ_i‖²,   h_i = ‖θ_M‖² ‖φ_i‖²
//! ```
//!
//! (norms over the uncertain parameters). With `v_m,2 ≈ α_1`, `ż_1` contains
//! `b_m α_1 ∋ −b_m κ_1 z_1`: the rate of the `z_1` loop is `b_m κ_1 ≥ b_min κ_1`,
//! so step 1 is reported as `b_min κ_1 T_s` and step `i ≥ 2` as `κ_i T_s`.
//! These rates alone do not decide stability: they miss the couplings between
//! the `z_i` (`ż_1 ∋ b_m z_2`, `ż_2 ∋ −b̂_m z_1`: an oscillation near `b_m`
//! rad/s that a rate of `g_i` damps only lightly), which is why the verdict
//! comes from the whole one-sample map ([`super::linear`]).
//!
//! **No second controller.** The terms are recomputed on `f64` from what the
//! law already exposes: `φ_i` (the law's output), `∂α_(i−1)/∂y` and
//! `∂α_(i−1)/∂θ̂` ([`arc_core::stage::stage_jet`], the recursion's own
//! derivatives) and the gains. `g_i + ‖C_θ‖² + ‖C_φΓφ‖²` is compared with
//! the law's `k_is` ([`Terms::k_s_mismatch`]) so a drift between this
//! decomposition and the recursion shows.

use arc_core::stage::{stage_jet, StageInput};
use arc_core::{Basis, Design, LawOutput};

/// Names of the terms of κ_i.
pub const TERM_NAMES: [&str; 5] = [
    "g_i",
    "‖C_φΓφ‖²",
    "h_i/4ε_i1",
    "(∂α/∂y)²/4ε_i2",
    "‖(∂α/∂θ̂)C_θ‖²",
];

/// The terms of κ_i at one sample, in the order of [`TERM_NAMES`] (for step 1
/// the fourth is the constant `1/(4ε_12)` and the fifth is 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Terms {
    /// The five terms (1/s; step 1 before the division by b_min).
    pub parts: [f64; 5],
    /// The checked quantity: `b_min κ_1 T_s` (step 1) or `κ_i T_s`.
    pub kts: f64,
    /// `|g + ‖C_φΓφ‖² + ‖C_θ‖² − k_is| / max(1, k_is)` against the law's `k_is`.
    pub k_s_mismatch: f64,
}

impl Terms {
    /// The index of the largest term.
    pub fn dominant(&self) -> usize {
        (0..5)
            .max_by(|&a, &b| self.parts[a].total_cmp(&self.parts[b]))
            .unwrap_or(0)
    }
}

/// The terms of every κ_i (i = 1..ρ) at stage input `x` where the law gave `law`.
pub fn terms_at<B: Basis>(
    design: &Design,
    basis: &B,
    x: &StageInput<f64>,
    law: &LawOutput,
    sample_time: f64,
) -> Vec<Terms> {
    let tuning = design.tuning();
    let unc = design.uncertain();
    (1..=design.rho())
        .map(|i| {
            let step = design.step(i);
            let st = &tuning.steps[i - 1];
            let phi = &law.phi[i - 1];
            let cphi: f64 = unc
                .iter()
                .map(|&r| (st.c_phi_gamma[r] * phi[r]).powi(2))
                .sum();
            let h = tuning.theta_m_sq * unc.iter().map(|&r| phi[r] * phi[r]).sum::<f64>();
            let (dy, ctheta) = if i == 1 {
                (1.0 / (4.0 * step.eps2), 0.0)
            } else {
                let jet = stage_jet(design, basis, i - 1, x);
                let ct: f64 = unc
                    .iter()
                    .map(|&r| (jet.d_theta[r] * step.c_theta[r]).powi(2))
                    .sum();
                (jet.d_y * jet.d_y / (4.0 * step.eps2), ct)
            };
            let parts = [step.g, cphi, h / (4.0 * step.eps1), dy, ctheta];
            let k_s = law.k_s[i - 1];
            let k_s_mismatch = (step.g + cphi + ctheta - k_s).abs() / k_s.abs().max(1.0);
            Terms {
                parts,
                kts: parts.iter().sum::<f64>() * sample_time,
                k_s_mismatch,
            }
        })
        .collect()
}

/// Per step: the statistics of `κ_i T_s` over a run.
#[derive(Clone, Debug, PartialEq)]
pub struct StepStats {
    /// Step (1-based).
    pub step: usize,
    /// The maximum of the checked quantity.
    pub max: f64,
    /// Its 99th percentile.
    pub p99: f64,
    /// Its median.
    pub median: f64,
    /// Time of the maximum (s).
    pub t_max: f64,
    /// The terms at the maximum.
    pub at_max: Terms,
    /// The largest `k_is` mismatch seen.
    pub k_s_mismatch: f64,
}

/// The statistics of every step over the recorded `(t, terms)` of a run
/// (empty when nothing was recorded).
pub fn stats(rec: &[(f64, Vec<Terms>)], rho: usize) -> Vec<StepStats> {
    if rec.is_empty() {
        return Vec::new();
    }
    (0..rho)
        .map(|i| {
            let mut v: Vec<f64> = rec.iter().map(|(_, t)| t[i].kts).collect();
            let (kmax, (t_max, at)) = rec
                .iter()
                .map(|(t, terms)| (terms[i].kts, (*t, terms[i])))
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .expect("at least one sample");
            let mism = rec
                .iter()
                .map(|(_, t)| t[i].k_s_mismatch)
                .fold(0.0, f64::max);
            v.sort_by(f64::total_cmp);
            let pct = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
            StepStats {
                step: i + 1,
                max: kmax,
                p99: pct(0.99),
                median: pct(0.5),
                t_max,
                at_max: at,
                k_s_mismatch: mism,
            }
        })
        .collect()
}

/// What step `i`'s state-dependent terms are made of, at one state: `φ_i`,
/// and (for `i ≥ 2`) `∂α_(i−1)/∂y` and `∂α_(i−1)/∂θ̂`. They depend on the
/// gains of steps `1 … i−1` only, which is what lets the synthesis set the
/// gains step by step.
#[derive(Clone, Copy, Debug)]
pub struct Raw {
    /// `φ_i` (dim θ entries used).
    pub phi: [f64; arc_core::limits::MAX_THETA],
    /// `∂α_(i−1)/∂y` (0 for step 1).
    pub d_y: f64,
    /// `∂α_(i−1)/∂θ̂` (0 for step 1).
    pub d_theta: [f64; arc_core::limits::MAX_THETA],
}

/// [`Raw`] of step `i` at `x`.
pub fn raw_at<B: Basis>(design: &Design, basis: &B, i: usize, x: &StageInput<f64>) -> Raw {
    let out = arc_core::stage::eval_stage(design, basis, i, x);
    let (d_y, d_theta) = if i == 1 {
        (0.0, [0.0; arc_core::limits::MAX_THETA])
    } else {
        let jet = stage_jet(design, basis, i - 1, x);
        (jet.d_y, jet.d_theta)
    };
    Raw {
        phi: out.phi,
        d_y,
        d_theta,
    }
}
