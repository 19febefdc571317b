//! The parameter vector θ and the discontinuous projection.
//!
//! Layout (docs/design/conventions.md): `θ = [−a_(n−1), …, −a_0, b_m, …, b_0, c_1, …, c_p]`,
//! `dim θ = n + m + 1 + p`, with `b_m` at 0-based index `n`.
//!
//! A parameter with `θ_min,j = θ_max,j` is *known*: it is fixed, never adapted,
//! and left out of every norm and sum over parameters. Every other parameter is
//! *uncertain*; it is *adapted* when `Γ_j > 0`.
//!
//! Projection (paper eq. 16), per component: `Proj(Γτ)_j = 0` if `θ̂_j ≥ θ_max,j`
//! and `(Γτ)_j > 0`, or `θ̂_j ≤ θ_min,j` and `(Γτ)_j < 0`, or `j` is known;
//! otherwise `(Γτ)_j`. It guarantees P1 (`θ̂` stays in its box, with the clamp of
//! the sampled update) and P2 (`θ̃ᵀ(Γ⁻¹ Proj(Γτ) − τ) ≤ 0` for every τ).

/// How a parameter is treated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamKind {
    /// `θ_min = θ_max`: fixed at that value.
    Known,
    /// Uncertain with `Γ = 0`: stays at `θ_init`; the robust terms cover its range.
    Uncertain,
    /// Uncertain with `Γ > 0`: adapted.
    Adapted,
}

/// The name of θ entry `j` in the paper's notation (`-a1`, `b0`, `c2`, …).
pub fn param_name(n: usize, m: usize, j: usize) -> ParamName {
    if j < n {
        ParamName::A(n - 1 - j)
    } else if j <= n + m {
        ParamName::B(m - (j - n))
    } else {
        ParamName::C(j - n - m)
    }
}

/// A parameter's name: `−a_i`, `b_i` or `c_i` (1-based for c).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamName {
    /// `−a_i`.
    A(usize),
    /// `b_i`.
    B(usize),
    /// `c_i`, 1-based, in basis order.
    C(usize),
}

impl core::fmt::Display for ParamName {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ParamName::A(i) => write!(f, "-a{i}"),
            ParamName::B(i) => write!(f, "b{i}"),
            ParamName::C(i) => write!(f, "c{i}"),
        }
    }
}

/// `Proj(Γτ)` for one component (docs/design/conventions.md).
#[inline]
pub fn project(theta_hat: f64, min: f64, max: f64, known: bool, gamma_tau: f64) -> f64 {
    // Non-short-circuit `&` and `|`: every comparison is made, so the
    // compiler selects instead of branching on the state.
    let blocked =
        known | ((theta_hat >= max) & (gamma_tau > 0.0)) | ((theta_hat <= min) & (gamma_tau < 0.0));
    if blocked {
        0.0
    } else {
        gamma_tau
    }
}

/// `clamp(rate, −max, max)`: the adaptation rate limit `|θ̂'_j| ≤ θ̇_M,j`
/// the bounded robust terms rely on, applied after [`project`] (a NaN stays
/// NaN, so the caller still sees it). For `max ≥ 0`, as a validated design's
/// limits are.
#[inline]
pub fn limit_rate(rate: f64, max: f64) -> f64 {
    clamp(rate, -max, max)
}

/// `θ̂ ← clamp(θ̂ + h·rate, θ_min, θ_max)`: the sampled update that keeps P1.
/// For `min ≤ max`, as a validated design's bounds are.
#[inline]
pub fn advance_clamped(theta_hat: f64, rate: f64, h: f64, min: f64, max: f64) -> f64 {
    clamp(theta_hat + h * rate, min, max)
}

/// `hi` above `hi`, else `lo` below `lo`, else `x` (a NaN stays NaN), for
/// `lo ≤ hi`; with inverted bounds it gives `lo` where the `else if` chain
/// would give `hi`. Two selects rather than that chain, so that the
/// compiler emits no branch on the state (a `minsd` and a `maxsd`): a
/// branch taken one way in one sample and the other in the next also costs
/// the tape interpreter's dispatches their prediction. (A form that keeps
/// the chain's value for inverted bounds too, the second select on `x`,
/// measured 5 % slower on the motor's seeded step.)
#[inline]
pub(crate) fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    let below = if x > hi { hi } else { x };
    if below < lo {
        lo
    } else {
        below
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn names_follow_the_layout() {
        // n = 3, m = 1, p = 2: θ = [−a2, −a1, −a0, b1, b0, c1, c2].
        let names: [ParamName; 7] = core::array::from_fn(|j| param_name(3, 1, j));
        assert_eq!(
            names,
            [
                ParamName::A(2),
                ParamName::A(1),
                ParamName::A(0),
                ParamName::B(1),
                ParamName::B(0),
                ParamName::C(1),
                ParamName::C(2)
            ]
        );
    }

    /// A τ of any sign and magnitude 10^(−300..300) whose Γτ stays finite.
    fn any_tau() -> impl Strategy<Value = f64> {
        (any::<bool>(), -300.0f64..300.0)
            .prop_map(|(neg, e)| if neg { -1.0 } else { 1.0 } * 10f64.powf(e))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(crate::test_cases(256)))]

        /// P1 of the sampled update: from any θ̂ in the box, with any τ, any
        /// Γ ≥ 0 (overflowing Γτ included) and any step h > 0, the next θ̂ is
        /// in the box; a known parameter does not move.
        #[test]
        fn p1_any_tau(min in -1e6f64..1e6, width in 0.0f64..1e6, a in 0.0f64..=1.0,
                      tau in any_tau(), log_gamma in -6.0f64..300.0, zero_gamma in any::<bool>(),
                      h in 1e-9f64..10.0) {
            let max = min + width;
            let known = width == 0.0;
            let theta_hat = (min + a * width).clamp(min, max);
            let gamma = if zero_gamma { 0.0 } else { 10f64.powf(log_gamma) };
            let rate = project(theta_hat, min, max, known, gamma * tau);
            let next = advance_clamped(theta_hat, rate, h, min, max);
            prop_assert!(next >= min && next <= max, "{next} outside [{min}, {max}]");
            if known {
                prop_assert_eq!(next, theta_hat);
            }
        }

        /// P2 for τ of any magnitude: θ̃ (Γ⁻¹ Proj(Γτ) − τ) ≤ 0, with the
        /// projection's decision predicted here from the inputs alone (never
        /// read back from `project`): on a bound with Γτ pointing out of the
        /// box, Proj must return exactly 0, and then the bracket is −θ̃τ, which
        /// is < 0 whenever θ ≠ θ̂; everywhere else Proj must return Γτ itself
        /// (the bracket is 0). Without the projection (Proj(Γτ) = Γτ) the
        /// outward cases — about a third of the draws — fail.
        #[test]
        fn p2_any_tau(min in -10.0f64..0.0, width in 0.01f64..10.0, a in 0.0f64..=1.0,
                      b in 0.0f64..=1.0, edge in 0u8..3, tau in any_tau(), log_gamma in -6.0f64..6.0) {
            let gamma = 10f64.powf(log_gamma);
            let max = min + width;
            let theta = min + a * width;
            let theta_hat = match edge { 0 => min, 1 => max, _ => min + b * width };
            let gt = gamma * tau;
            let outward = (theta_hat >= max && gt > 0.0) || (theta_hat <= min && gt < 0.0);
            let p = project(theta_hat, min, max, false, gt);
            if outward {
                prop_assert_eq!(p, 0.0, "θ̂ = {} on a bound of [{}, {}], Γτ = {} outward", theta_hat, min, max, gt);
                let bracket = (theta_hat - theta) * (p / gamma - tau);
                prop_assert!(bracket <= 0.0, "P2: {bracket}");
                if theta != theta_hat {
                    prop_assert!(bracket < 0.0, "P2 is strict where Proj acts: {bracket}");
                }
            } else {
                prop_assert_eq!(p, gt);
            }
        }

        /// What the projection is for: from θ̂ *on* a bound, `Proj(Γτ)` never
        /// points out of the box, so `θ̂ + h·Proj(Γτ)` does not pass that bound
        /// for any h ≥ 0 and any τ — the continuous-time invariance behind P1,
        /// without the clamp of the sampled update (the clamp alone would keep
        /// the box too; this is the projection's own share).
        #[test]
        fn p1_on_a_bound_without_the_clamp(min in -1e3f64..1e3, width in 1e-3f64..1e3,
                                           upper in any::<bool>(), tau in any_tau(),
                                           log_gamma in -6.0f64..6.0, h in 0.0f64..1e3) {
            let max = min + width;
            let theta_hat = if upper { max } else { min };
            let rate = project(theta_hat, min, max, false, 10f64.powf(log_gamma) * tau);
            let next = theta_hat + h * rate;
            if upper {
                prop_assert!(next <= max, "{next} above max {max} (rate {rate})");
            } else {
                prop_assert!(next >= min, "{next} below min {min} (rate {rate})");
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(crate::test_cases(256)))]

        /// P2: θ̃ (Γ⁻¹ Proj(Γτ) − τ) ≤ 0 for θ in the box, θ̂ in the box, any τ,
        /// Γ > 0; and strictly negative (by at least |θ̃ τ|/2, far above
        /// rounding) where θ̂ sits on a bound with Γτ outward and θ is away from
        /// θ̂ — which an identity "projection" fails.
        #[test]
        fn p2_holds(min in -10.0f64..0.0, width in 0.01f64..10.0, a in 0.0f64..=1.0,
                    b in 0.0f64..=1.0, edge in 0u8..3, tau in -1e3f64..1e3, gamma in 1e-3f64..1e3) {
            let max = min + width;
            let theta = min + a * width;
            let theta_hat = match edge { 0 => min, 1 => max, _ => min + b * width };
            let p = project(theta_hat, min, max, false, gamma * tau);
            let lhs = (theta_hat - theta) * (p / gamma - tau);
            prop_assert!(lhs <= 1e-12 * (1.0 + tau.abs() * width), "lhs = {lhs}");
            let outward = (edge == 1 && tau > 0.0) || (edge == 0 && tau < 0.0);
            let gap = (theta_hat - theta).abs() * tau.abs();
            if outward && gap > 1e-9 {
                prop_assert!(lhs <= -0.5 * gap, "Proj did not act: lhs = {lhs}, |θ̃τ| = {gap}");
            }
        }
    }

    /// The case table of eq. (16), one row per branch, including the
    /// boundaries of the comparisons (θ̂ exactly on a bound, Γτ = ±0) and a θ̂
    /// past its bound (which the clamp prevents, but `project` must still
    /// refuse to push further out).
    #[test]
    fn projection_case_table() {
        let (lo, hi) = (-1.0, 2.0);
        #[rustfmt::skip]
        let rows: [(f64, bool, f64, f64); 14] = [
            // θ̂,  known,  Γτ,   Proj(Γτ)
            (hi,   false,  3.0,  0.0),   // on max, outward
            (hi,   false, -3.0, -3.0),   // on max, inward
            (lo,   false, -3.0,  0.0),   // on min, outward
            (lo,   false,  3.0,  3.0),   // on min, inward
            (0.5,  false,  3.0,  3.0),   // interior
            (0.5,  false, -3.0, -3.0),
            (hi,   false,  0.0,  0.0),   // Γτ = 0 on a bound
            (lo,   false, -0.0, -0.0),
            (2.5,  false,  1e-300, 0.0), // past max, outward
            (2.5,  false, -1.0, -1.0),   // past max, inward
            (-1.5, false, -1e-300, 0.0), // past min, outward
            (0.5,  true,   3.0,  0.0),   // known: never moves
            (hi,   true,  -3.0,  0.0),
            (lo,   true,   3.0,  0.0),
        ];
        for (th, known, gt, want) in rows {
            let got = project(th, lo, hi, known, gt);
            assert!(
                got == want && got.is_sign_negative() == want.is_sign_negative(),
                "Proj(θ̂ = {th}, known = {known}, Γτ = {gt}) = {got}, want {want}"
            );
        }
    }

    /// The clamp of the sampled update, by cases: a step that would cross a
    /// bound stops on it, a step inside is `θ̂ + h·rate` exactly.
    #[test]
    fn clamp_case_table() {
        let (lo, hi) = (-1.0, 2.0);
        assert_eq!(advance_clamped(1.5, 10.0, 0.1, lo, hi), hi);
        assert_eq!(advance_clamped(-0.5, -10.0, 0.1, lo, hi), lo);
        assert_eq!(advance_clamped(1.5, 4.0, 0.1, lo, hi), 1.5 + 0.1 * 4.0);
        assert_eq!(advance_clamped(-0.5, -4.0, 0.1, lo, hi), -0.5 - 0.1 * 4.0);
        assert_eq!(advance_clamped(hi, -1.0, 0.5, lo, hi), hi - 0.5);
        assert_eq!(advance_clamped(0.0, f64::INFINITY, 1.0, lo, hi), hi);
        assert_eq!(advance_clamped(0.0, f64::NEG_INFINITY, 1.0, lo, hi), lo);
    }

    /// The clamp written case by case, the way the conventions state it:
    /// above the upper bound the bound, else below the lower the lower,
    /// else the value. `limit_rate` and `advance_clamped` are written as two
    /// selects instead (no branch on the state); they must give these
    /// values to the bit, on both sides of each bound, on the bounds, at
    /// ±0, ±∞ and NaN, for every limit and bounds a design admits (`max ≥
    /// 0`, `min ≤ max`).
    fn clamp_by_cases(x: f64, lo: f64, hi: f64) -> f64 {
        if x > hi {
            hi
        } else if x < lo {
            lo
        } else {
            x
        }
    }

    #[test]
    fn the_selects_are_the_clamp_by_cases_to_the_bit() {
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            2.0,
            -2.0,
            1.0 + f64::EPSILON,
            -1.0 - f64::EPSILON,
            0.5,
            1e-300,
            -1e-300,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for &x in &special {
            for &max in &[0.0, 1.0, 2.0, f64::INFINITY, f64::NAN] {
                let (got, want) = (limit_rate(x, max), clamp_by_cases(x, -max, max));
                assert_eq!(got.to_bits(), want.to_bits(), "limit_rate({x}, {max})");
            }
            for &(lo, hi) in &[(-1.0, 1.0), (0.0, 0.0), (-0.0, 2.0), (1.0, 2.0)] {
                let got = advance_clamped(x, 0.0, 1.0, lo, hi);
                let want = clamp_by_cases(x + 0.0, lo, hi);
                assert_eq!(got.to_bits(), want.to_bits(), "clamp({x}, {lo}, {hi})");
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(crate::test_cases(256)))]
        #[test]
        fn the_selects_are_the_clamp_by_cases(
            x in -4.0f64..4.0,
            rate in -50.0f64..50.0,
            h in 0.0f64..0.1,
            lo in -3.0f64..0.0,
            width in 0.0f64..3.0,
        ) {
            let hi = lo + width;
            let next = x + h * rate;
            prop_assert_eq!(
                advance_clamped(x, rate, h, lo, hi).to_bits(),
                clamp_by_cases(next, lo, hi).to_bits()
            );
            prop_assert_eq!(limit_rate(next, width).to_bits(), clamp_by_cases(next, -width, width).to_bits());
        }
    }
}
