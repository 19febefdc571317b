//! The smooth window `w(t)`: 0 before `t = 0`, 1 after `t = T`, and a
//! polynomial "smoothstep" in between.
//!
//! The smoothstep of order `N` is the polynomial of degree `n = 2N + 1` with
//! `S_N(0) = 0`, `S_N(1) = 1` and `S_N^(k)(0) = S_N^(k)(1) = 0` for
//! `k = 1..=N`; then `w(t) = S_N(t/T)` on `[0, T]` is `C^N` on the real line
//! (`w^(N+1)` jumps at both ends). In the Bernstein basis
//! `B_(k,n)(x) = C(n,k) x^k (1−x)^(n−k)` it is a step of the coefficients,
//!
//! ```text
//! S_N(x)  = Σ_(k=N+1..n) C(n,k) x^k (1−x)^(n−k)        (the regularised incomplete beta I_x(N+1, N+1))
//! S_N'(x) = n C(2N,N) x^N (1−x)^N
//! ```
//!
//! and the derivatives follow from the Bernstein difference rule
//! `S^(j)(x) = n!/(n−j)! Σ_k Δ^j b_k B_(k,n−j)(x)`: with `b_k = [k ≥ N+1]`,
//! `Δb_k = [k = N]`, so `Δ^j b_k = (−1)^(j−1−(N−k)) C(j−1, N−k)` for
//! `0 ≤ N − k ≤ j − 1` and 0 otherwise. Evaluating in this basis (all
//! `B_(k,m)(x) ∈ [0, 1]`) avoids the cancellation of the monomial form, whose
//! coefficients reach `10^12` at `N = 16`. Derivatives of order `> n` are 0;
//! in time, `w^(j)(t) = S_N^(j)(t/T) / T^j`.
//!
//! The peaks used to size [`super::SmoothMove`] are closed forms:
//! `max S_N' = S_N'(1/2) = n C(2N,N) / 4^N`, and `S_N'' = n C(2N,N) N u^(N−1) (1 − 2x)`
//! with `u = x(1−x)` peaks (in absolute value) at `u* = (N−1)/(4N−2)`, i.e.
//! `x* = (1 − 1/√(2N−1))/2`, where `|S_N''| = n C(2N,N) N u*^(N−1) / √(2N−1)`
//! (`N ≥ 1`; at `N = 1` the peak 6 is at the ends).
//!
//! Orders are limited to [`MAX_WINDOW_ORDER`] so the work arrays and the
//! binomial table have fixed sizes; constructors reject larger orders, and a
//! window built by struct literal with a larger order is evaluated as order
//! [`MAX_WINDOW_ORDER`].

use super::{order_in, positive, ReferenceError};

/// Largest window (and smooth-move) order `N` (continuity `C^N`, polynomial
/// degree `2N + 1 = 33`).
pub const MAX_WINDOW_ORDER: usize = 16;

/// Largest polynomial degree `n = 2N + 1`.
const MAX_DEGREE: usize = 2 * MAX_WINDOW_ORDER + 1;

/// Number of derivatives (`0..=n`) a window of the largest order can have
/// non-zero; sizes the callers' work arrays.
pub(super) const MAX_NONZERO: usize = MAX_DEGREE + 1;

/// Pascal's triangle `C(n, k)` for `n, k ≤ MAX_DEGREE` (exact in `u64`:
/// `C(33, 16) ≈ 1.2·10⁹`).
const BINOM: [[u64; MAX_NONZERO]; MAX_NONZERO] = pascal();

const fn pascal() -> [[u64; MAX_NONZERO]; MAX_NONZERO] {
    let mut c = [[0u64; MAX_NONZERO]; MAX_NONZERO];
    let mut n = 0;
    while n < MAX_NONZERO {
        c[n][0] = 1;
        let mut k = 1;
        while k <= n {
            c[n][k] = c[n - 1][k - 1] + c[n - 1][k];
            k += 1;
        }
        n += 1;
    }
    c
}

/// `C(n, k)` as `f64` (`n ≤ MAX_DEGREE`).
fn binom(n: usize, k: usize) -> f64 {
    BINOM[n][k] as f64
}

/// A `C^N` window: `w(t) = 0` for `t ≤ 0`, `1` for `t ≥ T`, `S_N(t/T)` in
/// between (see the module docs).
///
/// Build it with [`SmoothWindow::new`], which checks the fields; a literal
/// with `duration ≤ 0` gives a unit step at `t = 0` (0 at `t ≤ 0`), and one
/// with `order > MAX_WINDOW_ORDER` behaves as order [`MAX_WINDOW_ORDER`].
///
/// # Examples
///
/// ```
/// use arc_sim::reference::SmoothWindow;
///
/// let w = SmoothWindow::new(0.5, 2).unwrap(); // quintic, C²
/// let mut d = [0.0; 4];
/// w.derivatives(0.25, &mut d);
/// assert!((d[0] - 0.5).abs() < 1e-15); // symmetric about T/2
/// assert!((d[1] - 3.75).abs() < 1e-12); // S_2'(1/2)/T = (15/8)/0.5
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothWindow {
    /// Rise time `T`, s (> 0).
    pub duration: f64,
    /// Order `N`: `w` is `C^N`, a polynomial of degree `2N + 1` on `[0, T]`
    /// (`0..=MAX_WINDOW_ORDER`).
    pub order: usize,
}

impl SmoothWindow {
    /// A window rising over `duration` s with continuity order `order`.
    ///
    /// # Errors
    ///
    /// [`ReferenceError::OutOfRange`] unless `duration` is finite and `> 0`;
    /// [`ReferenceError::Order`] if `order > MAX_WINDOW_ORDER`.
    pub fn new(duration: f64, order: usize) -> Result<Self, ReferenceError> {
        Ok(Self {
            duration: positive("duration", duration)?,
            order: order_in("order", order, 0, MAX_WINDOW_ORDER)?,
        })
    }

    /// The order actually evaluated: `order` capped at [`MAX_WINDOW_ORDER`].
    pub fn effective_order(&self) -> usize {
        self.order.min(MAX_WINDOW_ORDER)
    }

    /// Write `w(t), ẇ(t), …` into `out` (any length): `out[j]` is the j-th
    /// derivative, in 1/s^j (`t` in s). Outside `(0, T)` every derivative is 0;
    /// inside, orders above `2N + 1` are 0.
    pub fn derivatives(&self, t: f64, out: &mut [f64]) {
        if out.is_empty() {
            return;
        }
        if t <= 0.0 {
            out.fill(0.0);
            return;
        }
        if t >= self.duration {
            out.fill(0.0);
            out[0] = 1.0;
            return;
        }
        let inv = 1.0 / self.duration;
        smoothstep(self.effective_order(), t * inv, out);
        let mut scale = 1.0;
        for v in out.iter_mut().skip(1) {
            scale *= inv;
            *v *= scale;
        }
    }
}

/// The polynomial `S_N(x)` and its derivatives `out[j] = S_N^(j)(x)` (any
/// length; orders above `2N + 1` are 0), for `x ∈ [0, 1]` (the formula is the
/// polynomial everywhere, but only `[0, 1]` is meant). `order ≤ MAX_WINDOW_ORDER`.
pub(super) fn smoothstep(order: usize, x: f64, out: &mut [f64]) {
    let big_n = order.min(MAX_WINDOW_ORDER);
    let n = 2 * big_n + 1;
    let y = 1.0 - x;
    // xp[k] = x^k, yp[k] = (1 − x)^k, k = 0..=n.
    let mut xp = [1.0; MAX_NONZERO];
    let mut yp = [1.0; MAX_NONZERO];
    for k in 1..=n {
        xp[k] = xp[k - 1] * x;
        yp[k] = yp[k - 1] * y;
    }
    for (j, v) in out.iter_mut().enumerate() {
        *v = if j == 0 {
            (big_n + 1..=n)
                .map(|k| binom(n, k) * xp[k] * yp[n - k])
                .sum()
        } else if j <= n {
            let m = n - j;
            // n!/(n−j)! = n (n−1) … (m+1)
            let falling: f64 = (m + 1..=n).map(|i| i as f64).product();
            let lo = (big_n + 1).saturating_sub(j);
            let hi = big_n.min(m);
            let sum: f64 = (lo..=hi)
                .map(|k| {
                    let r = big_n - k; // 0 ≤ r ≤ j − 1
                    let sign = if (j - 1 - r) % 2 == 0 { 1.0 } else { -1.0 };
                    sign * binom(j - 1, r) * binom(m, k) * xp[k] * yp[m - k]
                })
                .sum();
            falling * sum
        } else {
            0.0
        };
    }
}

/// `max_x S_N'(x) = (2N+1) C(2N,N) / 4^N` (at `x = 1/2`), `order ≤ MAX_WINDOW_ORDER`.
pub(super) fn peak_slope(order: usize) -> f64 {
    let big_n = order.min(MAX_WINDOW_ORDER);
    let n = 2 * big_n + 1;
    n as f64 * binom(2 * big_n, big_n) / super::powu(4.0, big_n)
}

/// `max_x |S_N''(x)| = (2N+1) C(2N,N) N u*^(N−1) / √(2N−1)`, `u* = (N−1)/(4N−2)`
/// (`0` for `N = 0`, where `S_0(x) = x`), `order ≤ MAX_WINDOW_ORDER`.
pub(super) fn peak_curvature(order: usize) -> f64 {
    let big_n = order.min(MAX_WINDOW_ORDER);
    if big_n == 0 {
        return 0.0;
    }
    let n = 2 * big_n + 1;
    let nf = big_n as f64;
    let u = (nf - 1.0) / (4.0 * nf - 2.0);
    n as f64 * binom(2 * big_n, big_n) * nf * super::powu(u, big_n - 1) / libm::sqrt(2.0 * nf - 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Monomial coefficients of `S_N`: `c_(N+1+k) = (−1)^k C(N+k,k) C(2N+1,N−k)`
    /// (the classical closed form of the generalised smoothstep), exact integers.
    fn monomial(order: usize) -> [i64; MAX_NONZERO] {
        let mut c = [0i64; MAX_NONZERO];
        for k in 0..=order {
            let v = (BINOM[order + k][k] * BINOM[2 * order + 1][order - k]) as i64;
            c[order + 1 + k] = if k % 2 == 0 { v } else { -v };
        }
        c
    }

    /// The j-th derivative of the monomial form at `x` (Horner on the
    /// differentiated coefficients).
    fn monomial_derivative(order: usize, j: usize, x: f64) -> f64 {
        let c = monomial(order);
        let n = 2 * order + 1;
        if j > n {
            return 0.0;
        }
        let mut acc = 0.0;
        for p in (j..=n).rev() {
            let falling: f64 = (p - j + 1..=p).map(|i| i as f64).product();
            acc = acc * x + c[p] as f64 * falling;
        }
        acc
    }

    #[test]
    fn matches_the_monomial_closed_form() {
        // Expected: the monomial closed form above, exact integer coefficients,
        // for orders where its cancellation is still mild (N ≤ 8). The form
        // itself gives the textbook 3x²−2x³, 10x³−15x⁴+6x⁵, 35x⁴−84x⁵+70x⁶−20x⁷.
        assert_eq!(monomial(1)[..4], [0, 0, 3, -2]);
        assert_eq!(monomial(2)[..6], [0, 0, 0, 10, -15, 6]);
        assert_eq!(monomial(3)[4..8], [35, -84, 70, -20]);
        let mut d = [0.0; MAX_NONZERO + 2];
        for order in 0..=8 {
            // Peak of each derivative over [0, 1], as a scale for the tolerance.
            let mut scale = [1.0f64; MAX_NONZERO + 2];
            for (j, s) in scale.iter_mut().enumerate() {
                for i in 0..=40 {
                    *s = s.max(monomial_derivative(order, j, f64::from(i) / 40.0).abs());
                }
            }
            for x in (0..=20).map(|i| f64::from(i) / 20.0) {
                smoothstep(order, x, &mut d);
                for j in 0..d.len() {
                    let want = monomial_derivative(order, j, x);
                    let msg = format!("N={order} j={j} x={x}: {} vs {want}", d[j]);
                    assert!((d[j] - want).abs() <= 1e-9 * scale[j], "{msg}");
                }
            }
        }
    }

    #[test]
    fn ends_are_exact_and_c_n() {
        // Expected, by definition of S_N: S(0) = 0, S(1) = 1, derivatives 1..=N
        // vanish at both ends and the (N+1)-th does not (w is exactly C^N).
        let mut d = [0.0; MAX_NONZERO];
        for order in 0..=MAX_WINDOW_ORDER {
            for &x in &[0.0, 1.0] {
                smoothstep(order, x, &mut d);
                assert_eq!(d[0], x, "N={order}");
                for j in 1..=order {
                    assert_eq!(d[j], 0.0, "N={order} j={j} x={x}");
                }
                assert!(d[order + 1].abs() > 0.5, "N={order} x={x}");
            }
        }
    }

    #[test]
    fn window_is_exactly_0_and_1_outside() {
        // Expected by definition: w = 0 (t ≤ 0), 1 (t ≥ T), derivatives 0.
        let w = SmoothWindow::new(0.5, 5).unwrap();
        let mut d = [7.0; 20];
        for &t in &[-3.0, -1e-300, 0.0] {
            w.derivatives(t, &mut d);
            assert!(d.iter().all(|&v| v == 0.0));
        }
        for &t in &[0.5, 0.5 + 1e-12, 9.0] {
            w.derivatives(t, &mut d);
            assert!(d[0] == 1.0 && d[1..].iter().all(|&v| v == 0.0));
        }
        // Continuity at the ends: inside, derivative j ≤ N vanishes like
        // ε^(N+1−j) (Taylor at the end), so halving ε divides it by 2^(N+1−j).
        let mut e = [0.0; 20];
        for &(t, sgn) in &[(0.0, 1.0), (0.5, -1.0)] {
            let eps = 1e-4;
            w.derivatives(t + sgn * eps, &mut d);
            w.derivatives(t + sgn * 0.5 * eps, &mut e);
            for j in 1..=5 {
                let want = (1u32 << (6 - j)) as f64;
                assert!(
                    (d[j] / e[j] - want).abs() < 1e-2 * want,
                    "j={j} t={t}: {}",
                    d[j] / e[j]
                );
            }
        }
    }

    #[test]
    fn peaks_match_a_fine_scan() {
        // Expected: the closed forms vs a scan of 4001 points refined by
        // ternary search in the bracket around the best point.
        let at = |order: usize, j: usize, x: f64| {
            let mut d = [0.0; 3];
            smoothstep(order, x, &mut d);
            d[j].abs()
        };
        for order in 1..=MAX_WINDOW_ORDER {
            for (j, want) in [(1, peak_slope(order)), (2, peak_curvature(order))] {
                let f = |x: f64| at(order, j, x);
                let grid = (0..=4000).map(|i| f64::from(i) / 4000.0);
                let c = grid.max_by(|&a, &b| f(a).total_cmp(&f(b))).unwrap();
                let (mut lo, mut hi) = ((c - 2.5e-4).max(0.0), (c + 2.5e-4).min(1.0));
                for _ in 0..100 {
                    let (m1, m2) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
                    (lo, hi) = if f(m1) < f(m2) { (m1, hi) } else { (lo, m2) };
                }
                let got = f(0.5 * (lo + hi)).max(f(c));
                let msg = format!("N={order} j={j}: scan {got} vs {want}");
                assert!((got - want).abs() <= 1e-12 * want, "{msg}");
            }
        }
        assert_eq!((peak_slope(0), peak_curvature(0)), (1.0, 0.0));
        assert!((peak_curvature(2) - 10.0 / 3f64.sqrt()).abs() < 1e-14);
    }

    #[test]
    fn constructor_rejects_bad_fields() {
        assert!(SmoothWindow::new(0.0, 2).is_err());
        assert!(SmoothWindow::new(f64::INFINITY, 2).is_err());
        let e = ReferenceError::Order {
            parameter: "order",
            value: 17,
            min: 0,
            max: 16,
        };
        assert_eq!(SmoothWindow::new(1.0, 17), Err(e));
        let literal = SmoothWindow {
            duration: 1.0,
            order: 40,
        };
        let (mut a, mut b) = ([0.0; 8], [0.0; 8]);
        literal.derivatives(0.3, &mut a);
        SmoothWindow::new(1.0, 16).unwrap().derivatives(0.3, &mut b);
        assert_eq!(a, b);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(crate::test_cases(48)))]

        /// Expected: central finite differences of the derivative one order
        /// below, at random interior times, relative to that derivative's peak.
        #[test]
        fn derivatives_are_finite_differences(order in 0usize..=MAX_WINDOW_ORDER,
                                              duration in 0.01f64..10.0, s in 0.001f64..0.999) {
            let w = SmoothWindow::new(duration, order).unwrap();
            let n = 2 * order + 1;
            let mut d = [0.0; MAX_NONZERO + 1];
            // Peak of each derivative over [0, T], as a scale for the tolerance.
            let mut scale = [0.0f64; MAX_NONZERO + 1];
            for i in 1..1000 {
                w.derivatives(duration * i as f64 / 1000.0, &mut d);
                for j in 0..d.len() {
                    scale[j] = scale[j].max(d[j].abs());
                }
            }
            let t = s * duration;
            let h = 1e-5 * duration;
            let (mut lo, mut hi) = ([0.0; MAX_NONZERO + 1], [0.0; MAX_NONZERO + 1]);
            w.derivatives(t, &mut d);
            w.derivatives(t - h, &mut lo);
            w.derivatives(t + h, &mut hi);
            for j in 0..=n {
                let fd = (hi[j] - lo[j]) / (2.0 * h);
                prop_assert!((fd - d[j + 1]).abs() <= 1e-5 * scale[j + 1],
                    "N={} j={}: fd {} vs {} (scale {})", order, j + 1, fd, d[j + 1], scale[j + 1]);
            }
            prop_assert_eq!(d[n + 1], 0.0);
            // Symmetry S(x) + S(1 − x) = 1 and monotonicity S' ≥ 0.
            let mut m = [0.0; 2];
            w.derivatives(duration - t, &mut m);
            prop_assert!((d[0] + m[0] - 1.0).abs() < 1e-13);
            prop_assert!(d[1] >= 0.0);
        }
    }
}
