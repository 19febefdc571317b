//! The plant's first standing assumption: the numerator
//! `B(s) = b_m s^m + … + b_1 s + b_0` is Hurwitz (every zero of the plant in
//! the open left half plane, "minimum phase"). The backstepping design
//! inverts the plant's zero dynamics: with a zero in the right half plane the
//! filters' states driving `u` grow without bound while `y` may still track,
//! and Theorem 1 does not apply.
//!
//! θ holds `b_m, …, b_0` at indices `n ..= n + m` (highest power first), each
//! in its bounds `[θ_min, θ_max]` — an *interval polynomial*. By Kharitonov's
//! theorem (the leading coefficient's interval excludes zero, as `b_min > 0`
//! ensures), every polynomial of such a family is Hurwitz if and only if four
//! vertex polynomials are. With the coefficients in ascending powers
//! `a_0 + a_1 s + a_2 s² + …` and `l_i`, `u_i` the bounds of `a_i`, the four
//! take the bound pattern, repeating with period four from `a_0`:
//!
//! | polynomial | a_0 | a_1 | a_2 | a_3 |
//! |---|---|---|---|---|
//! | K1 | l | l | u | u |
//! | K2 | u | u | l | l |
//! | K3 | l | u | u | l |
//! | K4 | u | l | l | u |
//!
//! `m = 0` has no zeros: `B(s) = b_0 > 0` holds trivially.

use crate::limits::MAX_N;
use crate::poly::is_hurwitz;
use crate::Design;

/// Whether `b[0] s^m + b[1] s^(m−1) + … + b[m]` (highest power first,
/// `b[0] > 0`) is Hurwitz, by the Routh array of the monic polynomial
/// `B(s)/b_m`. A constant (`m = 0`) is Hurwitz when positive; a
/// non-finite or non-positive leading coefficient is not.
pub fn is_minimum_phase(b: &[f64]) -> bool {
    let Some((&lead, rest)) = b.split_first() else {
        return false;
    };
    if !(lead.is_finite() && lead > 0.0) || rest.len() > MAX_N {
        return false;
    }
    if rest.is_empty() {
        return true;
    }
    let mut k = [0.0; MAX_N];
    for (kj, bj) in k.iter_mut().zip(rest) {
        *kj = bj / lead;
    }
    is_hurwitz(&k[..rest.len()])
}

/// Kharitonov's test of the interval polynomial with coefficients
/// `lo[j] ≤ b_j ≤ hi[j]` (highest power first, `lo[0] > 0`): `None` when
/// every polynomial of the family is Hurwitz, else the first of the four
/// Kharitonov polynomials (K1 … K4 of the [module docs](self)) that is not,
/// highest power first in the first `lo.len()` entries — a polynomial inside
/// the bounds with a zero on or right of the imaginary axis.
pub fn kharitonov_counterexample(lo: &[f64], hi: &[f64]) -> Option<[f64; MAX_N + 1]> {
    let len = lo.len().min(hi.len()).min(MAX_N + 1);
    // Patterns over ascending powers i mod 4: true takes the upper bound.
    const PATTERNS: [[bool; 4]; 4] = [
        [false, false, true, true],
        [true, true, false, false],
        [false, true, true, false],
        [true, false, false, true],
    ];
    PATTERNS.iter().find_map(|pattern| {
        let mut b = [0.0; MAX_N + 1];
        for (j, bj) in b[..len].iter_mut().enumerate() {
            // Highest power first: entry j is the coefficient of s^(len−1−j).
            let power = len - 1 - j;
            *bj = if pattern[power % 4] { hi[j] } else { lo[j] };
        }
        (!is_minimum_phase(&b[..len])).then_some(b)
    })
}

/// What a design's bounds and estimates say about the plant's zeros.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MinimumPhase {
    /// `m + 1`: how many entries of the coefficient arrays are meaningful.
    pub len: usize,
    /// Whether `B(s)` at θ_init is Hurwitz.
    pub at_init: bool,
    /// `None` when `B(s)` is Hurwitz for every θ within the bounds
    /// (Kharitonov), else a coefficient vector `b_m … b_0` inside the bounds
    /// whose `B(s)` is not.
    pub counterexample: Option<[f64; MAX_N + 1]>,
}

impl MinimumPhase {
    /// Whether every plant within the bounds is minimum phase.
    pub fn holds_over_bounds(&self) -> bool {
        self.counterexample.is_none()
    }
}

impl Design {
    /// `b_m … b_0` of `theta` (a full θ vector; its entries `n ..= n + m`).
    ///
    /// # Panics
    /// If `theta` is shorter than `n + m + 1`.
    pub fn b_coefficients<'a>(&self, theta: &'a [f64]) -> &'a [f64] {
        &theta[self.n()..=self.n() + self.m()]
    }

    /// Whether the plant with parameters `theta` (a full θ vector) is
    /// minimum phase: its `B(s)` Hurwitz ([`is_minimum_phase`]). `false` for
    /// a θ shorter than `n + m + 1`.
    pub fn is_minimum_phase_at(&self, theta: &[f64]) -> bool {
        theta.len() > self.n() + self.m() && is_minimum_phase(self.b_coefficients(theta))
    }

    /// The minimum-phase assumption over this design's bounds (Kharitonov)
    /// and at θ_init.
    pub fn minimum_phase(&self) -> MinimumPhase {
        MinimumPhase {
            len: self.m() + 1,
            at_init: self.is_minimum_phase_at(self.theta_init()),
            counterexample: kharitonov_counterexample(
                self.b_coefficients(self.theta_min()),
                self.b_coefficients(self.theta_max()),
            ),
        }
    }
}

#[cfg(all(test, feature = "alloc"))]
mod tests {
    use super::*;
    use alloc::vec::Vec;

    /// Routh–Hurwitz conditions written out by hand for degrees ≤ 4, highest
    /// power first with a positive leading coefficient: degree 1 and 2 need
    /// every coefficient positive; degree 3 (`a3 s³ + a2 s² + a1 s + a0`) also
    /// `a2 a1 > a3 a0`; degree 4 (`a4 s⁴ + … + a0`) also `a3 a2 > a4 a1` and
    /// `a3 a2 a1 > a4 a1² + a3² a0`.
    fn hurwitz_by_hand(b: &[f64]) -> bool {
        if b.iter().any(|&c| c <= 0.0) {
            return b.len() == 1 && b[0] > 0.0;
        }
        match *b {
            [_] | [_, _] | [_, _, _] => true,
            [a3, a2, a1, a0] => a2 * a1 > a3 * a0,
            [a4, a3, a2, a1, a0] => a3 * a2 > a4 * a1 && a3 * a2 * a1 > a4 * a1 * a1 + a3 * a3 * a0,
            _ => unreachable!("degrees up to 4 only"),
        }
    }

    /// A small deterministic generator (xorshift), in [0, 1).
    fn uniform(state: &mut u64) -> f64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn routh_test_matches_the_hand_conditions() {
        // (s + 1)(s + 2)(s + 3) = s³ + 6 s² + 11 s + 6: 6·11 > 6.
        assert!(is_minimum_phase(&[1.0, 6.0, 11.0, 6.0]));
        // (s − 1)(s + 2) = s² + s − 2.
        assert!(!is_minimum_phase(&[1.0, 1.0, -2.0]));
        // s³ + s² + 4 s + 30 = (s + 3)(s² − 2 s + 10): zeros 1 ± 3i.
        assert!(!is_minimum_phase(&[1.0, 1.0, 4.0, 30.0]));
        // The paper's motor has m = 0: B = b_0 > 0, no zeros.
        assert!(is_minimum_phase(&[2.5]));
        assert!(!is_minimum_phase(&[-2.5]));
        assert!(!is_minimum_phase(&[]));
        // 100 s − 10000: a zero at s = +100.
        assert!(!is_minimum_phase(&[100.0, -10000.0]));
        let mut state = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..4000 {
            let degree = 1 + (uniform(&mut state) * 4.0) as usize;
            let b: Vec<f64> = (0..=degree)
                .map(|j| {
                    let x = 0.1 + 9.9 * uniform(&mut state);
                    // Mostly positive; now and then a negative coefficient.
                    if j > 0 && uniform(&mut state) < 0.05 {
                        -x
                    } else {
                        x
                    }
                })
                .collect();
            assert_eq!(is_minimum_phase(&b), hurwitz_by_hand(&b), "{b:?}");
        }
    }

    /// Kharitonov's verdict against sampling the box: when it says every
    /// polynomial is Hurwitz, so does the hand test on every corner and
    /// random interior point; when it says not, its counterexample lies in
    /// the box and fails the hand test.
    #[test]
    fn kharitonov_agrees_with_sampling_the_box() {
        let mut state = 0x2545_f491_4f6c_dd1d;
        let (mut robust, mut fragile) = (0, 0);
        for _ in 0..600 {
            let degree = 1 + (uniform(&mut state) * 4.0) as usize;
            let centre: Vec<f64> = (0..=degree)
                .map(|_| 0.5 + 9.5 * uniform(&mut state))
                .collect();
            let lo: Vec<f64> = centre
                .iter()
                .map(|c| c * (1.0 - 0.6 * uniform(&mut state)))
                .collect();
            let hi: Vec<f64> = centre
                .iter()
                .map(|c| c * (1.0 + 0.6 * uniform(&mut state)))
                .collect();
            match kharitonov_counterexample(&lo, &hi) {
                None => {
                    robust += 1;
                    for corner in 0..1usize << (degree + 1) {
                        let b: Vec<f64> = (0..=degree)
                            .map(|j| if corner >> j & 1 == 1 { hi[j] } else { lo[j] })
                            .collect();
                        assert!(hurwitz_by_hand(&b), "corner {b:?} of {lo:?}..{hi:?}");
                    }
                    for _ in 0..50 {
                        let b: Vec<f64> = (0..=degree)
                            .map(|j| lo[j] + (hi[j] - lo[j]) * uniform(&mut state))
                            .collect();
                        assert!(hurwitz_by_hand(&b), "{b:?} in {lo:?}..{hi:?}");
                    }
                }
                Some(b) => {
                    fragile += 1;
                    let b = &b[..=degree];
                    for j in 0..=degree {
                        assert!(lo[j] <= b[j] && b[j] <= hi[j], "{b:?} outside the box");
                    }
                    assert!(!hurwitz_by_hand(b), "{b:?} is Hurwitz");
                }
            }
        }
        // Both verdicts occur, so neither branch is vacuous.
        assert!(
            robust > 50 && fragile > 50,
            "{robust} robust, {fragile} fragile"
        );
    }
}
