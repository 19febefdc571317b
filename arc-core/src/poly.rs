//! Polynomials of the observer: `det(sI − A0) = s^n + k_1 s^(n−1) + … + k_n`.
//!
//! Coefficients are stored highest power first without the leading one:
//! `k = [k_1, …, k_n]`.

use crate::limits::MAX_N;

/// A complex number, for observer poles (`re` real part, `im` imaginary part, rad/s).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Complex {
    /// A real number.
    pub const fn real(re: f64) -> Self {
        Self { re, im: 0.0 }
    }
}

/// Coefficients `k_1..k_n` of `Π (s − p_i)` for poles given as real numbers or
/// complex-conjugate pairs. `roots.len()` must be ≤ [`MAX_N`]; conjugate pairing
/// is checked by the caller ([`crate::Design::new`]).
pub(crate) fn monic_from_roots(roots: &[Complex]) -> [f64; MAX_N] {
    // Multiply out in complex arithmetic; coefficient c[j] multiplies s^(deg − j).
    let mut re = [0.0; MAX_N + 1];
    let mut im = [0.0; MAX_N + 1];
    re[0] = 1.0;
    for (deg, r) in roots.iter().enumerate() {
        // (c_0 s^deg + … + c_deg)(s − r): new c_j = c_j − r c_(j−1)
        for j in (1..=deg + 1).rev() {
            let (pr, pi) = (re[j - 1], im[j - 1]);
            re[j] -= r.re * pr - r.im * pi;
            im[j] -= r.re * pi + r.im * pr;
        }
    }
    let mut k = [0.0; MAX_N];
    k[..roots.len()].copy_from_slice(&re[1..=roots.len()]);
    k
}

/// Whether `s^n + k_1 s^(n−1) + … + k_n` is Hurwitz (all roots in the open left
/// half plane), by the Routh array: strictly positive first column.
pub(crate) fn is_hurwitz(k: &[f64]) -> bool {
    let n = k.len();
    if n == 0 || k.iter().any(|c| !c.is_finite() || *c <= 0.0) {
        return false;
    }
    // Coefficients a_0 = 1, a_j = k_j.
    let mut a = [0.0; MAX_N + 1];
    a[0] = 1.0;
    a[1..=n].copy_from_slice(k);
    // Two Routh rows at a time.
    let w = n / 2 + 1;
    let mut r0 = [0.0; MAX_N / 2 + 2];
    let mut r1 = [0.0; MAX_N / 2 + 2];
    for j in 0..w {
        r0[j] = if 2 * j <= n { a[2 * j] } else { 0.0 };
        r1[j] = if 2 * j < n { a[2 * j + 1] } else { 0.0 };
    }
    // Iteration i checks the first entry of Routh row i + 1 (rows 1..n); a zero
    // row or entry means a root on or beyond the imaginary axis.
    for _ in 0..n {
        if r1[0] <= 0.0 || !r1[0].is_finite() {
            return false;
        }
        let mut next = [0.0; MAX_N / 2 + 2];
        for j in 0..w {
            next[j] = r0[j + 1] - r0[0] / r1[0] * r1[j + 1];
        }
        r0 = r1;
        r1 = next;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn double_pole_gives_paper_observer() {
        // (s + 200)^2 = s^2 + 400 s + 40000 (paper §5: k1 = 400, k2 = 4e4).
        let k = monic_from_roots(&[Complex::real(-200.0), Complex::real(-200.0)]);
        assert_eq!(&k[..2], &[400.0, 40000.0]);
    }

    #[test]
    fn conjugate_pair_is_real() {
        // (s + 1 − 2i)(s + 1 + 2i)(s + 3) = (s² + 2s + 5)(s + 3) = s³ + 5s² + 11s + 15.
        let k = monic_from_roots(&[
            Complex { re: -1.0, im: 2.0 },
            Complex { re: -1.0, im: -2.0 },
            Complex::real(-3.0),
        ]);
        assert_eq!(&k[..3], &[5.0, 11.0, 15.0]);
    }

    #[test]
    fn routh_cases() {
        assert!(is_hurwitz(&[400.0, 40000.0]));
        assert!(is_hurwitz(&[5.0, 11.0, 15.0]));
        // s³ + s² + s + 2: Routh column 1, 1, −1, 2 → unstable.
        assert!(!is_hurwitz(&[1.0, 1.0, 2.0]));
        // s³ + s² + s + 1 = (s+1)(s²+1): marginal, not Hurwitz.
        assert!(!is_hurwitz(&[1.0, 1.0, 1.0]));
        // (s+2)(s+3)(s+4)(s+5) = s⁴ + 14s³ + 71s² + 154s + 120.
        assert!(is_hurwitz(&[14.0, 71.0, 154.0, 120.0]));
        // s⁴ + s³ + s² + s + 1 has roots on the right half plane.
        assert!(!is_hurwitz(&[1.0, 1.0, 1.0, 1.0]));
        assert!(!is_hurwitz(&[1.0, -1.0]));
        // Six poles at −1..−6 via monic_from_roots.
        let roots: [Complex; 6] = core::array::from_fn(|i| Complex::real(-(i as f64) - 1.0));
        assert!(is_hurwitz(&monic_from_roots(&roots)[..6]));
    }
}
