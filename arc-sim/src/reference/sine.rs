//! A sine faded in by a smooth window: `y_r(t) = w(t) · A sin(ω t)`, `ω = 2π f`.
//!
//! A bare sine starts with `ẏ_r(0) = A ω ≠ 0`, a jump the controller would
//! have to follow at `t = 0`; the window `w` ([`SmoothWindow`], order `N`)
//! makes `y_r` `C^N` on the whole line (it is 0 for `t ≤ 0`). By the Leibniz
//! rule, with `g(t) = A sin(ω t)` and `g^(m)(t) = A ω^m sin(ω t + m π/2)`,
//!
//! ```text
//! y_r^(k)(t) = Σ_(i=0..k) C(k,i) w^(i)(t) g^(k−i)(t),
//! ```
//!
//! where `w^(i) = 0` for `i > 2N + 1`, so at most `2N + 2` terms are summed.
//! For `t ≥ T` the window is exactly `[1, 0, 0, …]` and `y_r^(k)` is exactly
//! `g^(k)`. The paper's experiments 1–2 (docs/design/paper-notes.md) use `0.05 sin 2πt`.

use super::window::MAX_NONZERO;
use super::{finite, non_negative, order_in, positive, powu, Reference, ReferenceError};
use super::{SmoothWindow, MAX_WINDOW_ORDER};

/// `y_r(t) = w(t) · A sin(2π f t)`: a sine faded in over `fade.duration` s.
///
/// # Examples
///
/// ```
/// use arc_sim::reference::{FadedSine, Reference};
///
/// let r = FadedSine::new(0.05, 1.0, 0.5, 3).unwrap();
/// let mut y = [0.0; 4];
/// r.eval(0.0, &mut y);
/// assert_eq!(y, [0.0; 4]); // at rest before and at t = 0
/// r.eval(2.25, &mut y);
/// assert!((y[0] - 0.05).abs() < 1e-15); // 0.05 sin(4.5π)
/// assert_eq!(r.smoothness(), 3);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FadedSine {
    /// Amplitude `A`, m.
    pub amplitude: f64,
    /// Frequency `f`, Hz (1/s).
    pub frequency_hz: f64,
    /// The fade-in window `w`; its order is the reference's smoothness.
    pub fade: SmoothWindow,
}

impl FadedSine {
    /// `amplitude` (m) · `sin(2π frequency_hz t)` (Hz) faded in over
    /// `fade_time` s by a window of order `order` (`y_r` is `C^order`).
    ///
    /// # Errors
    ///
    /// [`ReferenceError::OutOfRange`] unless `amplitude` is finite,
    /// `frequency_hz` finite and `≥ 0`, `fade_time` finite and `> 0`;
    /// [`ReferenceError::Order`] if `order > MAX_WINDOW_ORDER`.
    pub fn new(
        amplitude: f64,
        frequency_hz: f64,
        fade_time: f64,
        order: usize,
    ) -> Result<Self, ReferenceError> {
        Ok(Self {
            amplitude: finite("amplitude", amplitude)?,
            frequency_hz: non_negative("frequency_hz", frequency_hz)?,
            fade: SmoothWindow {
                duration: positive("fade_time", fade_time)?,
                order: order_in("order", order, 0, MAX_WINDOW_ORDER)?,
            },
        })
    }

    /// The paper's sine (experiments 1–2): `0.05 sin 2πt` m faded in over
    /// 0.5 s by an order-3 window (`C³`, enough for relative degree up to 4;
    /// use [`FadedSine::new`] for other orders).
    pub fn paper() -> Self {
        Self {
            amplitude: 0.05,
            frequency_hz: 1.0,
            fade: SmoothWindow {
                duration: 0.5,
                order: 3,
            },
        }
    }

    /// Angular frequency `ω = 2π f`, rad/s.
    pub fn omega(&self) -> f64 {
        2.0 * core::f64::consts::PI * self.frequency_hz
    }

    /// `(sin ωt, cos ωt)` with one argument reduction, taken on the phase in
    /// turns: `f t − round(f t)` is exact (Sterbenz), so the angle is
    /// `2π r` with `|r| ≤ ½` and carries the rounding of `f t` only — the same
    /// relative error as `ω t`, without the slow reduction of large angles in
    /// long runs.
    fn sin_cos(&self, t: f64) -> (f64, f64) {
        let turns = self.frequency_hz * t;
        let r = turns - libm::round(turns);
        libm::sincos(2.0 * core::f64::consts::PI * r)
    }
}

impl Reference for FadedSine {
    fn eval(&self, t: f64, out: &mut [f64]) {
        if out.is_empty() {
            return;
        }
        let omega = self.omega();
        let (s, c) = self.sin_cos(t);
        // g^(m) = A ω^m sin(ωt + mπ/2)
        let g = |m: usize| {
            let phase = match m % 4 {
                0 => s,
                1 => c,
                2 => -s,
                _ => -c,
            };
            self.amplitude * powu(omega, m) * phase
        };
        if t > 0.0 && t >= self.fade.duration {
            // The window is exactly [1, 0, 0, …] there (and 0 for t ≤ 0 even
            // when a literal has duration ≤ 0): y_r^(k) = g^(k).
            for (k, v) in out.iter_mut().enumerate() {
                *v = g(k);
            }
            return;
        }
        let mut w = [0.0; MAX_NONZERO];
        let nw = out.len().min(MAX_NONZERO);
        self.fade.derivatives(t, &mut w[..nw]);
        for (k, v) in out.iter_mut().enumerate() {
            let mut sum = 0.0;
            let mut binom = 1.0; // C(k, i)
            for (i, &wi) in w[..nw.min(k + 1)].iter().enumerate() {
                sum += binom * wi * g(k - i);
                binom *= (k - i) as f64 / (i + 1) as f64;
            }
            *v = sum;
        }
    }

    /// The window's (effective) order `N`: `y_r` is `C^N`.
    fn smoothness(&self) -> usize {
        self.fade.effective_order()
    }
}

#[cfg(test)]
mod tests {
    use super::super::conformance;
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn paper_parameters() {
        let r = FadedSine::paper();
        assert_eq!(r, FadedSine::new(0.05, 1.0, 0.5, 3).unwrap());
        assert_eq!(r.smoothness(), 3);
    }

    #[test]
    fn equals_the_sine_after_the_fade_and_zero_before() {
        // Expected: the closed form A ω^k sin(ωt + kπ/2) from std's sin/cos.
        let r = FadedSine::new(0.05, 1.3, 0.5, 4).unwrap();
        let omega = 2.0 * std::f64::consts::PI * 1.3;
        let mut y = [0.0; 7];
        for i in 0..200 {
            let t = 0.5 + i as f64 * 0.0371;
            r.eval(t, &mut y);
            for k in 0..7 {
                let want = 0.05
                    * omega.powi(k as i32)
                    * (omega * t + k as f64 * std::f64::consts::FRAC_PI_2).sin();
                let tol = 1e-13 * 0.05 * omega.powi(k as i32);
                assert!(
                    (y[k] - want).abs() <= tol,
                    "t={t} k={k}: {} vs {want}",
                    y[k]
                );
            }
        }
        for &t in &[-1.0, -1e-9, 0.0] {
            r.eval(t, &mut y);
            assert!(y.iter().all(|&v| v == 0.0), "t={t}");
        }
    }

    #[test]
    fn stays_accurate_in_long_runs() {
        // Expected: std's sin/cos of ωt. At t ≈ 10⁴ s (a 10⁷-sample run at
        // 1 kHz) both sides carry the rounding of the product f t or ωt, about
        // ulp(ωt) ≈ 10⁻¹¹ rad, so that is the tolerance (times A ω^k).
        let r = FadedSine::new(0.05, 1.3, 0.5, 3).unwrap();
        let omega = 2.0 * std::f64::consts::PI * 1.3;
        let mut y = [0.0; 4];
        for i in 0..500 {
            let t = 1.0e4 + i as f64 * 0.01373;
            r.eval(t, &mut y);
            let ulp = f64::EPSILON * omega * t;
            for k in 0..4 {
                let want = 0.05
                    * omega.powi(k as i32)
                    * (omega * t + k as f64 * std::f64::consts::FRAC_PI_2).sin();
                let tol = 4.0 * ulp * 0.05 * omega.powi(k as i32);
                assert!(
                    (y[k] - want).abs() <= tol,
                    "t={t} k={k}: {} vs {want}",
                    y[k]
                );
            }
        }
    }

    #[test]
    fn continuous_up_to_the_order_at_both_ends_of_the_fade() {
        // Expected: left and right limits agree for derivatives 0..=N (jumps
        // bounded by δ × the next derivative's size), by the window's C^N.
        let order = 3;
        let r = FadedSine::new(0.05, 1.0, 0.5, order).unwrap();
        let (mut a, mut b) = ([0.0; 5], [0.0; 5]);
        let delta = 1e-9;
        // Size of derivative j: |A| (ω + (2N + 2)/T)^j (the Leibniz sum's growth).
        let rate = r.omega() + (2 * order + 2) as f64 / 0.5;
        for &t0 in &[0.0, 0.5] {
            r.eval(t0 - delta, &mut a);
            r.eval(t0 + delta, &mut b);
            for k in 0..=order {
                let tol = 4.0 * delta * 0.05 * powu(rate, k + 1);
                assert!(
                    (a[k] - b[k]).abs() < tol,
                    "t0={t0} k={k}: {} vs {}",
                    a[k],
                    b[k]
                );
            }
        }
    }

    #[test]
    fn constructor_rejects_bad_parameters() {
        assert!(matches!(
            FadedSine::new(f64::NAN, 1.0, 0.5, 2),
            Err(ReferenceError::OutOfRange {
                parameter: "amplitude",
                ..
            })
        ));
        assert!(matches!(
            FadedSine::new(0.1, -1.0, 0.5, 2),
            Err(ReferenceError::OutOfRange {
                parameter: "frequency_hz",
                ..
            })
        ));
        assert!(matches!(
            FadedSine::new(0.1, 1.0, 0.0, 2),
            Err(ReferenceError::OutOfRange {
                parameter: "fade_time",
                ..
            })
        ));
        assert!(matches!(
            FadedSine::new(0.1, 1.0, 0.5, 99),
            Err(ReferenceError::Order { .. })
        ));
        let mut y = [1.0; 0];
        FadedSine::paper().eval(0.3, &mut y); // empty out: nothing to do
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(crate::test_cases(64)))]

        /// Expected: central finite differences of the derivative one order
        /// below, at random times during and after the fade (away from its
        /// ends, where derivative N + 1 jumps).
        #[test]
        fn derivatives_are_finite_differences(amp in -1.0f64..1.0, f in 0.0f64..5.0,
                                              fade in 0.1f64..2.0, order in 0usize..=8,
                                              s in 0.0f64..1.0, after in proptest::bool::ANY) {
            let r = FadedSine::new(amp, f, fade, order).unwrap();
            let h = 1e-6;
            let t = if after { fade + 10.0 * h + 3.0 * s } else { 10.0 * h + s * (fade - 20.0 * h) };
            // Scale of derivative j: |A| (ω + c/T)^j with c = 2N + 2 covers
            // the Leibniz sum's growth.
            let rate = r.omega() + (2 * order + 2) as f64 / fade;
            let tol = |j| amp.abs() * powu(rate, j) * 1e-6 + 1e-12;
            conformance::finite_differences(&r, (t, h, order + 3), tol)?;
        }
    }
}
