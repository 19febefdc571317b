//! The robust part of a step's virtual control: the one place where the
//! canonical and the bounded robust terms differ.
//!
//! Every step `i` subtracts from its adaptive part `α_ia` a nonlinear
//! feedback `k_is z_i` and two robust terms: `α_is2` attenuates the parametric
//! error `θ̃ᵀφ_i`, `α_is3` the lumped disturbance `Δ̄_i` (`Δ̄_1` at step 1,
//! `−(∂α_(i−1)/∂y) Δ̄_1` after). The paper asks of them
//!
//! ```text
//! (i)   z_i (α_is2 − θ̃ᵀφ_i) ≤ ε_i1,   z_i α_is2 ≤ 0,
//! (ii)  z_i (α_is3 + Δ̄_i)   ≤ ε_i2 δ̄²  (canonical) or ≤ ε_i2 (bounded, |Δ̄_1| ≤ δ̄ known),
//!       z_i α_is3 ≤ 0,
//! ```
//!
//! (step 1: `b_m α_1s2`, `b_m α_1s3` in place of `α_1s2`, `α_1s3`).
//!
//! **Canonical** (the paper's Remarks): `α_is2 = −h_i z_i/(4ε_i1)` with
//! `h_i = ‖θ_M‖²‖φ_i‖²`, `α_is3 = −(∂α_(i−1)/∂y)² z_i/(4ε_i2)` (`−z_1/(4ε_12)`
//! at step 1), both divided by `b_min` at step 1. Linear in `z_i` with gains
//! quadratic in the previous stage's derivatives.
//!
//! **Bounded**: with `w` the square of a bound of the term to attenuate —
//! `w = h_i` for `α_is2`, `w = (∂α_(i−1)/∂y)² δ̄²` (`δ̄²` at step 1) for
//! `α_is3` —
//!
//! ```text
//! α_s(w, z; ε) = − w z / √((ε/κ)² + w z²),      κ = φ_g^(−5/2) = 0.300283…
//! ```
//!
//! (`φ_g` the golden ratio). With `x = √w z` it is `−√w · x/√((ε/κ)² + x²)`:
//! smooth in `w` and `z` (no root of `w` is taken, so it stays smooth where
//! `φ_i = 0`), `|α_s| < √w`, `z α_s ≤ 0`, and for `|θ̃ᵀφ| ≤ √w`
//! `z (α_s − θ̃ᵀφ) ≤ |x| − x²/√((ε/κ)² + x²) ≤ κ (ε/κ) = ε`. Its slope at
//! `z = 0` is `κ w/ε` (canonical: `w/(4ε)`), and `|α_s| → √w` for
//! `|z| ≫ ε/(κ√w)`: the term no longer multiplies `z_i` by a gain that grows
//! with the previous stage's derivatives. The design document
//! (`docs/design/robust-terms.md`) has the derivation and what Theorem 1
//! guarantees with it.

use crate::{Design, Scalar, StepTuning, Tuning};

/// Which admissible robust terms the stages use: part of a design's
/// structure (it changes the law's shape, not only its numbers).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RobustForm {
    /// The paper's Remarks: `α_is2 = −h_i z_i/(4ε_i1)`,
    /// `α_is3 = −(∂α_(i−1)/∂y)² z_i/(4ε_i2)`; Theorem 1's bound carries
    /// `ε̄_ρ2 ‖δ̄_1‖²` for an unknown bound `δ̄_1` of `|Δ̄_1|`. The default.
    #[default]
    Canonical,
    /// Magnitude-bounded terms `−w z/√((ε/κ)² + w z²)` (module docs), with a
    /// known bound `δ̄ ≥ |Δ̄_1|` (the gain `delta_bar`): Theorem 1's bound
    /// carries `ε̄_ρ2` alone while `|Δ̄_1| ≤ δ̄`.
    Bounded,
}

impl RobustForm {
    /// The spec's spelling: `"canonical"` or `"bounded"`.
    pub fn name(self) -> &'static str {
        match self {
            RobustForm::Canonical => "canonical",
            RobustForm::Bounded => "bounded",
        }
    }

    /// The form spelled `name` (as [`RobustForm::name`] writes it).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "canonical" => Some(RobustForm::Canonical),
            "bounded" => Some(RobustForm::Bounded),
            _ => None,
        }
    }
}

/// `κ = φ_g^(−5/2)`, `φ_g = (1 + √5)/2`: the largest value of
/// `|x| − x²/√(1 + x²)` over `x ∈ ℝ` (at `x = φ_g^(−1/2)`).
pub const BOUNDED_KAPPA: f64 = 0.300_283_106_000_777_6;

/// `w z / √(e² + w z²)` (`e² > 0`): the magnitude-bounded robust function,
/// written with the squared bound `w` so that no root of `w` is taken.
#[inline]
fn bounded<S: Scalar>(w: S, z: S, e_sq: S::Real) -> S {
    let wz = w * z;
    wz / (wz * z + S::from_real(e_sq)).sqrt()
}

/// What a step's robust feedback needs of the previous stage (steps `i ≥ 2`).
#[derive(Clone, Copy, Debug)]
pub(super) struct Previous<'a, S> {
    /// `∂α_(i−1)/∂y`.
    pub d_y: S,
    /// `∂α_(i−1)/∂θ̂_r` (zero on known parameters).
    pub d_theta: &'a [S],
}

/// The nonlinear gain `k_is` and the robust part `ρ_i = k_is z_i − α_is2 −
/// α_is3 (− α_is4)` of step `i`'s virtual control, `α_i = α_ia − ρ_i` (at
/// step 1 `α_1 = α_1a − ρ_1/b_min`), from the step's regressor `φ_i`, its error
/// `z_i` and, for `i ≥ 2`, the previous stage's derivatives:
///
/// - canonical: `k_is = g_i + Σ_r (∂α_(i−1)/∂θ̂_r c_θi,r)² + Σ_r (c_φi,r Γ_r φ_i,r)²`,
///   `ρ_i = (k_is + h_i/(4ε_i1) + (∂α_(i−1)/∂y)²/(4ε_i2)) z_i`
///   (`1/(4ε_12)` at step 1);
/// - bounded: `k_is = g_i`, `ρ_i = g_i z_i + α_s(h_i, z_i; ε_i1) +
///   α_s((∂α_(i−1)/∂y)² δ̄², z_i; ε_i2) + α_s(w_θ, z_i; ε_i1)` with
///   `w_θ = q Σ_r (∂α_(i−1)/∂θ̂_r θ̇_M,r)²` (`q` uncertain parameters; absent
///   at step 1, where `∂α_0/∂θ̂ = 0`, and `δ̄²` in place of the first factor).
///
/// `h_i = ‖θ_M‖²‖φ_i‖²`; sums over uncertain parameters only.
#[inline]
pub(super) fn robust_feedback<S: Scalar>(
    design: &Design,
    tuning: &Tuning<S::Real>,
    step: &StepTuning<S::Real>,
    phi: &[S],
    z: S,
    prev: Option<Previous<'_, S>>,
) -> (S, S) {
    let mut k_s = S::from_real(step.g);
    let mut norm = S::zero();
    match design.robust() {
        RobustForm::Canonical => {
            if let Some(p) = prev {
                for &r in design.uncertain() {
                    k_s += p.d_theta[r].scale_real(step.c_theta[r]).square();
                }
            }
            for &r in design.uncertain() {
                k_s += phi[r].scale_real(step.c_phi_gamma[r]).square();
                norm += phi[r].square();
            }
            let h = norm.scale_real(tuning.theta_m_sq);
            let disturbance = match prev {
                Some(p) => p.d_y.square().scale_real(step.inv_4eps2),
                None => S::from_real(step.inv_4eps2),
            };
            (k_s, (k_s + h.scale_real(step.inv_4eps1) + disturbance) * z)
        }
        RobustForm::Bounded => {
            for &r in design.uncertain() {
                norm += phi[r].square();
            }
            let h = norm.scale_real(tuning.theta_m_sq);
            let mut part = k_s * z + bounded(h, z, step.bounded_e1_sq);
            match prev {
                Some(p) => {
                    let w_dist = p.d_y.square().scale_real(tuning.delta_bar_sq);
                    part += bounded(w_dist, z, step.bounded_e2_sq);
                    let mut w_theta = S::zero();
                    for &r in design.uncertain() {
                        w_theta += p.d_theta[r].square().scale_real(tuning.rate_sq_q[r]);
                    }
                    part += bounded(w_theta, z, step.bounded_e1_sq);
                }
                None => part += bounded(S::from_real(tuning.delta_bar_sq), z, step.bounded_e2_sq),
            }
            (k_s, part)
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use proptest::prelude::*;

    /// `|x| − x²/√(1 + x²)`: the slack of the bounded term at `e = 1`.
    fn slack(x: f64) -> f64 {
        x.abs() - x * x / (1.0 + x * x).sqrt()
    }

    #[test]
    fn kappa_is_the_largest_slack_and_the_golden_power() {
        // Closed form: κ = φ_g^(−5/2), φ_g = (1 + √5)/2, reached at x = φ_g^(−1/2).
        let golden = (1.0 + 5f64.sqrt()) / 2.0;
        assert!((BOUNDED_KAPPA - golden.powf(-2.5)).abs() < 1e-16);
        assert!((slack(golden.powf(-0.5)) - BOUNDED_KAPPA).abs() < 1e-16);
        // Independent: a fine scan of the slack over x ∈ [0, 20] finds the
        // same maximum (the slack is even; it decays like 1/(2x) for large x).
        let scan = (0..2_000_000)
            .map(|i| slack(i as f64 * 1e-5))
            .fold(0.0f64, f64::max);
        assert!(
            scan <= BOUNDED_KAPPA + 1e-15 && scan > BOUNDED_KAPPA - 1e-10,
            "{scan}"
        );
        assert!(slack(1e3) < 1e-3 && slack(-0.786) > 0.3);
    }

    #[test]
    fn bounded_is_smooth_at_w_zero() {
        // w = 0 (φ_i = 0, δ̄ = 0, nothing adapted) gives exactly 0 and a
        // finite derivative in w: no root of w is taken.
        use crate::Dual;
        assert_eq!(bounded(0.0, 3.0, 4.0), 0.0);
        let mut w = Dual::<f64, 1>::constant(0.0);
        w.eps[0] = 1.0;
        let d = bounded(w, Dual::constant(0.5), 4.0);
        assert!(d.re == 0.0 && (d.eps[0] - 0.25).abs() < 1e-15, "{d:?}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(crate::test_cases(2000)))]

        /// The paper's two conditions for the bounded function, with the
        /// attenuated quantity `v` anywhere in its bound `|v| ≤ √w`:
        /// `z α_s ≤ 0`, `z (α_s − v) ≤ ε`, and `|α_s| ≤ √w`.
        #[test]
        fn bounded_meets_both_conditions(
            lw in -12.0f64..12.0, lz in -12.0f64..12.0, le in -8.0f64..8.0,
            zneg in any::<bool>(), frac in -1.0f64..=1.0,
        ) {
            let w = 10f64.powf(lw);
            let z = if zneg { -1.0 } else { 1.0 } * 10f64.powf(lz);
            let eps = 10f64.powf(le);
            let e = eps / BOUNDED_KAPPA;
            let a = -bounded(w, z, e * e);
            let v = frac * w.sqrt();
            prop_assert!(z * a <= 0.0);
            prop_assert!(a.abs() <= w.sqrt() * (1.0 + 1e-15));
            // The worst v (= −√w sign z) with rounding slack relative to the terms.
            let worst = z * (a + w.sqrt() * z.signum());
            let scale = (z * a).abs().max(eps);
            prop_assert!(worst <= eps + 1e-12 * scale, "worst {worst:e} > ε {eps:e}");
            prop_assert!(z * (a - v) <= eps + 1e-12 * scale);
        }
    }
}
