//! Smoothstep point-to-point moves, back and forth: each move is
//! `start + d · S_N(τ / T_m)`, `τ ∈ [0, T_m]`, with `S_N` the smoothstep of
//! [`super::SmoothWindow`] (degree `2N + 1`).
//!
//! Since `S_N^(k)` vanishes at both ends for `k = 1..=N`, the moves join the
//! dwells `C^N` (`y_r^(N+1)` jumps): use them for plants of relative degree
//! `ρ > 3`, where the jerk-limited [`super::SCurve`] (`C²`) is not smooth
//! enough. Velocity and acceleration peak at
//!
//! ```text
//! max |ẏ_r| = |d| σ_1 / T_m,   σ_1 = max S_N'  = (2N+1) C(2N,N) / 4^N
//! max |ÿ_r| = |d| σ_2 / T_m²,  σ_2 = max |S_N''| = (2N+1) C(2N,N) N u*^(N−1) / √(2N−1),  u* = (N−1)/(4N−2)
//! ```
//!
//! (closed forms derived in [`super::SmoothWindow`]'s module; the tests check
//! them against a fine scan refined by ternary search), so the shortest
//! move within both limits is
//!
//! ```text
//! T_m = max(|d| σ_1 / v_max, √(|d| σ_2 / a_max)).
//! ```
//!
//! For `N = 2` (quintic) `σ_1 = 15/8`, `σ_2 = 10/√3`. Higher orders are
//! slower for the same limits (`σ_1` grows like `√N`).

use super::window::{peak_curvature, peak_slope, smoothstep};
use super::{finite, non_negative, nonzero, order_in, positive, Cycle, Reference, ReferenceError};
use super::{powu, MAX_WINDOW_ORDER};

/// Parameters of a [`SmoothMove`]: moves from `start` to `start + distance`
/// and back, each the shortest `C^order` smoothstep within the limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothMoveSpec {
    /// Start (and return) position, m (finite).
    pub start: f64,
    /// Signed move length `d`, m (finite, ≠ 0; negative moves in −y first).
    pub distance: f64,
    /// Velocity limit, m/s (finite, > 0).
    pub v_max: f64,
    /// Acceleration limit, m/s² (finite, > 0).
    pub a_max: f64,
    /// Order `N`: the reference is `C^N` (`1..=MAX_WINDOW_ORDER`; `N = 0`, a
    /// ramp, would have an unbounded acceleration).
    pub order: usize,
    /// Rest at each end, s (finite, ≥ 0).
    pub dwell: f64,
}

impl Default for SmoothMoveSpec {
    /// The paper's fast experiment's limits (0.4 m, 1 m/s, 12 m/s², dwell
    /// 0.5 s, from 0 m), order 3 (`C³`, for relative degree up to 4).
    fn default() -> Self {
        Self {
            start: 0.0,
            distance: 0.4,
            v_max: 1.0,
            a_max: 12.0,
            order: 3,
            dwell: 0.5,
        }
    }
}

/// A periodic `C^N` back-and-forth reference made of smoothstep moves (see the
/// module docs): move out, dwell, move back, dwell, forever.
///
/// # Examples
///
/// ```
/// use arc_sim::reference::{Reference, SmoothMove, SmoothMoveSpec};
///
/// let spec = SmoothMoveSpec { order: 2, ..SmoothMoveSpec::default() };
/// let r = SmoothMove::from_spec(spec).unwrap();
/// assert_eq!(r, SmoothMove::new(0.0, 0.4, 1.0, 12.0, 0.5, 2).unwrap());
/// assert!((r.move_time() - 0.4 * 15.0 / 8.0).abs() < 1e-15); // velocity-limited
/// assert_eq!(r.smoothness(), 2);
/// let mut y = [0.0; 3];
/// r.eval(0.5 * r.move_time(), &mut y);
/// assert!((y[0] - 0.2).abs() < 1e-15 && (y[1] - 1.0).abs() < 1e-14);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothMove {
    spec: SmoothMoveSpec,
    cycle: Cycle,
}

impl SmoothMove {
    /// Moves from `start` (m) to `start + distance` (m) and back within
    /// `v_max` (m/s) and `a_max` (m/s²), dwelling `dwell` s at each end, `C^order`:
    /// [`SmoothMove::from_spec`] with these fields.
    ///
    /// # Errors
    ///
    /// As [`SmoothMove::from_spec`].
    pub fn new(
        start: f64,
        distance: f64,
        v_max: f64,
        a_max: f64,
        dwell: f64,
        order: usize,
    ) -> Result<Self, ReferenceError> {
        Self::from_spec(SmoothMoveSpec {
            start,
            distance,
            v_max,
            a_max,
            order,
            dwell,
        })
    }

    /// Plan the moves of `spec`: the shortest `T_m` within `v_max` and `a_max`.
    ///
    /// # Errors
    ///
    /// [`ReferenceError::OutOfRange`] naming the first field that is not
    /// finite, or `≤ 0` (`v_max`, `a_max`), `= 0` (`distance`), `< 0`
    /// (`dwell`); [`ReferenceError::Order`] unless `1 ≤ order ≤ MAX_WINDOW_ORDER`.
    pub fn from_spec(spec: SmoothMoveSpec) -> Result<Self, ReferenceError> {
        finite("start", spec.start)?;
        nonzero("distance", spec.distance)?;
        positive("v_max", spec.v_max)?;
        positive("a_max", spec.a_max)?;
        order_in("order", spec.order, 1, MAX_WINDOW_ORDER)?;
        non_negative("dwell", spec.dwell)?;
        let d = spec.distance.abs();
        let by_velocity = d * peak_slope(spec.order) / spec.v_max;
        let by_acceleration = libm::sqrt(d * peak_curvature(spec.order) / spec.a_max);
        let move_time = by_velocity.max(by_acceleration);
        Ok(Self {
            spec,
            cycle: Cycle::new(spec.start, spec.distance, move_time, spec.dwell),
        })
    }

    /// The spec the reference was built from.
    pub fn spec(&self) -> &SmoothMoveSpec {
        &self.spec
    }

    /// Duration `T_m` of one move, s.
    pub fn move_time(&self) -> f64 {
        self.cycle.move_time
    }

    /// Period `2 (T_m + dwell)` of the back-and-forth pattern, s.
    pub fn period(&self) -> f64 {
        self.cycle.period()
    }

    /// Peak |velocity| of a move, `|d| σ_1 / T_m`, m/s (`≤ v_max`).
    pub fn peak_velocity(&self) -> f64 {
        self.spec.distance.abs() * peak_slope(self.spec.order) / self.move_time()
    }

    /// Peak |acceleration| of a move, `|d| σ_2 / T_m²`, m/s² (`≤ a_max`).
    pub fn peak_acceleration(&self) -> f64 {
        let tm = self.move_time();
        self.spec.distance.abs() * peak_curvature(self.spec.order) / (tm * tm)
    }

    /// The move's signed displacement `d S_N(τ/T_m)` and its derivatives
    /// `d S_N^(k)(τ/T_m) / T_m^k`, `τ ∈ [0, T_m]`.
    fn shape(&self, tau: f64, out: &mut [f64]) {
        let tm = self.move_time();
        smoothstep(self.spec.order, (tau / tm).min(1.0), out);
        for (k, v) in out.iter_mut().enumerate() {
            *v *= self.spec.distance / powu(tm, k);
        }
    }
}

impl Reference for SmoothMove {
    fn eval(&self, t: f64, out: &mut [f64]) {
        self.cycle.eval(t, out, |tau, o| self.shape(tau, o));
    }

    /// The order `N`: `y_r` is `C^N`.
    fn smoothness(&self) -> usize {
        self.spec.order
    }
}

#[cfg(test)]
mod tests {
    use super::super::conformance;
    use super::*;
    use proptest::prelude::*;

    /// The four instants per period where the pattern switches (s).
    fn switches(r: &SmoothMove) -> [f64; 5] {
        let (tm, dw) = (r.move_time(), r.spec.dwell);
        [0.0, tm, tm + dw, 2.0 * tm + dw, r.period()]
    }

    #[test]
    fn move_times_from_the_classical_peaks() {
        // Expected: T_m from the textbook peaks S_1' = 3/2, |S_1''| = 6,
        // S_2' = 15/8, |S_2''| = 10/√3.
        let base = SmoothMoveSpec::default();
        let cases = [
            (SmoothMoveSpec { order: 2, ..base }, 0.4 * 15.0 / 8.0),
            (
                SmoothMoveSpec {
                    order: 2,
                    v_max: 0.1,
                    a_max: 2.0,
                    ..base
                },
                7.5,
            ),
            (
                SmoothMoveSpec {
                    order: 1,
                    v_max: 10.0,
                    a_max: 1.0,
                    ..base
                },
                (0.4f64 * 6.0).sqrt(),
            ),
            (
                SmoothMoveSpec {
                    order: 2,
                    distance: -0.4,
                    v_max: 10.0,
                    a_max: 1.0,
                    ..base
                },
                (0.4 * 10.0 / 3f64.sqrt()).sqrt(),
            ),
        ];
        for (s, want) in cases {
            let r = SmoothMove::from_spec(s).unwrap();
            assert!(
                (r.move_time() - want).abs() < 1e-14 * want,
                "{s:?}: {} vs {want}",
                r.move_time()
            );
        }
    }

    #[test]
    fn constructor_names_the_bad_field() {
        let ok = SmoothMoveSpec::default();
        let bad = |s: SmoothMoveSpec| SmoothMove::from_spec(s).unwrap_err();
        assert!(matches!(
            bad(SmoothMoveSpec {
                distance: 0.0,
                ..ok
            }),
            ReferenceError::OutOfRange {
                parameter: "distance",
                ..
            }
        ));
        assert!(matches!(
            bad(SmoothMoveSpec {
                a_max: f64::NAN,
                ..ok
            }),
            ReferenceError::OutOfRange {
                parameter: "a_max",
                ..
            }
        ));
        assert!(matches!(
            bad(SmoothMoveSpec { dwell: -1.0, ..ok }),
            ReferenceError::OutOfRange {
                parameter: "dwell",
                ..
            }
        ));
        assert_eq!(
            bad(SmoothMoveSpec { order: 0, ..ok }),
            ReferenceError::Order {
                parameter: "order",
                value: 0,
                min: 1,
                max: MAX_WINDOW_ORDER
            }
        );
        assert!(SmoothMove::new(0.0, 0.4, 1.0, 12.0, 0.5, 17).is_err());
    }

    prop_compose! {
        fn any_spec()(start in -1.0f64..1.0, len in 1e-3f64..1.0, neg in proptest::bool::ANY,
                      v_max in 0.01f64..2.0, a_max in 0.1f64..50.0, order in 1usize..=8,
                      dwell in 0.0f64..1.0) -> SmoothMoveSpec {
            SmoothMoveSpec { start, distance: if neg { -len } else { len }, v_max, a_max, order, dwell }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(crate::test_cases(32)))]

        /// Expected: central finite differences of each derivative up to
        /// N + 2, at random times away from the switching instants; the
        /// tolerance scales with |d| (ratio/T_m)^k, ratio = 4N + 4 bounding the
        /// growth of S_N's derivatives.
        #[test]
        fn derivatives_are_finite_differences(s in any_spec(), u in 0.0f64..1.0) {
            let r = SmoothMove::from_spec(s).unwrap();
            let (t, h) = (u * 2.0 * r.period(), 1e-6 * r.move_time());
            let far = |w: f64| (w - t).abs() > 4.0 * h && (w + r.period() - t).abs() > 4.0 * h;
            prop_assume!(switches(&r).into_iter().all(far));
            let rate = (4 * s.order + 4) as f64 / r.move_time();
            let rounding = 1e-14 * (s.start.abs() + s.distance.abs()) / h;
            let tol = |k| 1e-6 * s.distance.abs() * powu(rate, k) + rounding;
            conformance::finite_differences(&r, (t, h, s.order + 2), tol)?;
        }

        /// Expected: the limits over a fine scan of two periods and of the
        /// first move, with one of them reached (the move is the shortest);
        /// the back-and-forth contract; continuity of derivatives 0..=N across
        /// the switching instants (left/right values 1e-9 T_m apart).
        #[test]
        fn limits_continuity_and_exact_ends(s in any_spec()) {
            let r = SmoothMove::from_spec(s).unwrap();
            let tm = r.move_time();
            let first_move = (0..=1000).map(|i| tm * f64::from(i) / 1000.0);
            let ends = (s.start, s.distance);
            let peaks = conformance::back_and_forth(&r, ends, (tm, s.dwell), first_move)?;
            let (vmax, amax) = (peaks[0], peaks[1]);
            prop_assert!(vmax <= s.v_max * (1.0 + 1e-12), "v = {}", vmax);
            prop_assert!(amax <= s.a_max * (1.0 + 1e-12), "a = {}", amax);
            prop_assert!(vmax >= s.v_max * 0.999 || amax >= s.a_max * 0.999, "{} {}", vmax, amax);
            prop_assert!(r.peak_velocity() <= s.v_max * (1.0 + 1e-12));
            prop_assert!(r.peak_acceleration() <= s.a_max * (1.0 + 1e-12));
            let (delta, rate) = (1e-9 * tm, (4 * s.order + 4) as f64 / tm);
            let rounding = 1e-14 * (1.0 + s.start.abs());
            let tol = |k| 4.0 * delta * s.distance.abs() * powu(rate, k + 1) + rounding;
            conformance::continuous(&r, switches(&r), (delta, s.order), tol)?;
        }
    }
}
