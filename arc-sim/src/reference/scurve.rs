//! Jerk-limited point-to-point moves (the 7-segment "S-curve"), back and forth.
//!
//! One move of length `D = |d|` with limits `v_max`, `a_max`, `j` is
//!
//! ```text
//! jerk:  +j | 0 | −j | 0 (cruise) | −j | 0 | +j
//! time:  t_j  t_a  t_j     t_v      t_j  t_a  t_j        T_m = 4 t_j + 2 t_a + t_v
//! ```
//!
//! The acceleration phase reaches the peak velocity `v` in
//! `T_a(v) = 2 t_j + t_a` and covers `v T_a(v) / 2` (it is point-symmetric
//! about its midpoint), so the two ramps cover `D(v) = v T_a(v)`, with
//!
//! ```text
//! T_a(v) = v/a + a/j,   t_j = a/j, t_a = v/a − a/j     if v ≥ a²/j (a_max is reached)
//! T_a(v) = 2 √(v/j),    t_j = √(v/j), t_a = 0          otherwise (peak acceleration √(v j))
//! ```
//!
//! (`a = a_max`). `D(v)` is continuous and increasing. If `D ≥ D(v_max)` the
//! move cruises for `t_v = D/v_max − T_a(v_max)`. A shorter move has no cruise
//! and a lower peak velocity `v < v_max`, the root of `D(v) = D` in closed form:
//!
//! ```text
//! D ≥ 2 a³/j² (and v_max ≥ a²/j):  v = (a/2) (√((a/j)² + 4D/a) − a/j)   (a_max still reached)
//! otherwise:                       t_j = ∛(D / (2j)), v = j t_j², peak a = j t_j < a_max, T_m = 4 t_j
//! ```
//!
//! (`2a³/j² = D(a²/j)` is the length at which the constant-acceleration
//! segment vanishes; the first root has no cancellation there since
//! `4D/a ≥ 8 (a/j)²`.) The second half of the move is evaluated as the mirror
//! image of the first, `p(T_m − τ) = D − p(τ)`, so the move ends exactly at
//! `D` with zero velocity and acceleration whatever the rounding in the
//! segment times. Position, velocity and acceleration are continuous (`C²`);
//! the jerk is piecewise constant (right-continuous at the switching
//! instants), and higher derivatives are 0.

use super::{finite, non_negative, nonzero, positive, Cycle, Reference, ReferenceError};

/// Parameters of an [`SCurve`]: moves from `start` to `start + distance` and
/// back, each within the velocity, acceleration and jerk limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SCurveSpec {
    /// Start (and return) position, m (finite).
    pub start: f64,
    /// Signed move length `d`, m (finite, ≠ 0; negative moves in −y first).
    pub distance: f64,
    /// Velocity limit, m/s (finite, > 0); lowered for moves too short to reach it.
    pub v_max: f64,
    /// Acceleration limit, m/s² (finite, > 0); lowered for very short moves.
    pub a_max: f64,
    /// Jerk during the ramps, m/s³ (finite, > 0).
    pub jerk: f64,
    /// Rest at each end, s (finite, ≥ 0).
    pub dwell: f64,
}

impl SCurveSpec {
    /// The paper's fast point-to-point experiment (3): 0.4 m at ±1 m/s,
    /// ±12 m/s², 600 m/s³, 0.5 s dwell, from 0 m.
    pub const PAPER_FAST: Self = Self::paper(1.0, 12.0, 600.0);
    /// The paper's slow point-to-point experiment (4): 0.4 m at ±0.1 m/s,
    /// ±2 m/s², 100 m/s³, 0.5 s dwell, from 0 m.
    pub const PAPER_SLOW: Self = Self::paper(0.1, 2.0, 100.0);

    /// 0.4 m from 0 m with 0.5 s dwell, at the given limits.
    const fn paper(v_max: f64, a_max: f64, jerk: f64) -> Self {
        Self {
            start: 0.0,
            distance: 0.4,
            v_max,
            a_max,
            jerk,
            dwell: 0.5,
        }
    }
}

impl Default for SCurveSpec {
    /// [`SCurveSpec::PAPER_FAST`].
    fn default() -> Self {
        Self::PAPER_FAST
    }
}

/// A periodic jerk-limited back-and-forth reference (see the module docs):
/// move out, dwell, move back, dwell, forever (on the whole real line).
///
/// # Examples
///
/// ```
/// use arc_sim::reference::{Reference, SCurve, SCurveSpec};
///
/// // 5 mm is too short for 1 m/s (and for 12 m/s² at 600 m/s³): pure jerk ramps.
/// let r = SCurve::new(SCurveSpec { distance: 0.005, ..SCurveSpec::PAPER_FAST }).unwrap();
/// let tj = (0.005f64 / (2.0 * 600.0)).cbrt();
/// assert!((r.move_time() - 4.0 * tj).abs() < 1e-15);
/// assert!(r.peak_velocity() < 1.0 && r.peak_acceleration() < 12.0);
/// let mut y = [0.0; 4];
/// r.eval(r.move_time(), &mut y);
/// assert_eq!(y, [0.005, 0.0, 0.0, 0.0]);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SCurve {
    spec: SCurveSpec,
    cycle: Cycle,
    /// Jerk-segment and constant-acceleration durations, s.
    tj: f64,
    ta: f64,
    /// Peak acceleration `j t_j` (m/s²) and velocity (m/s) of the plan.
    a_peak: f64,
    v_peak: f64,
    /// Velocity and position at the end of segments 1, 2, 3 (m/s, m).
    knots: [(f64, f64); 3],
}

impl SCurve {
    /// Plan the moves of `spec`, lowering the peak velocity (and acceleration)
    /// when `|distance|` is too short to reach them.
    ///
    /// # Errors
    ///
    /// [`ReferenceError::OutOfRange`] naming the first field that is not
    /// finite, or `≤ 0` (`v_max`, `a_max`, `jerk`), `= 0` (`distance`),
    /// `< 0` (`dwell`).
    pub fn new(spec: SCurveSpec) -> Result<Self, ReferenceError> {
        finite("start", spec.start)?;
        nonzero("distance", spec.distance)?;
        positive("v_max", spec.v_max)?;
        positive("a_max", spec.a_max)?;
        positive("jerk", spec.jerk)?;
        non_negative("dwell", spec.dwell)?;
        Ok(Self::plan(spec))
    }

    /// [`SCurveSpec::PAPER_FAST`]: 0.4 m, 1 m/s, 12 m/s², 600 m/s³, dwell 0.5 s
    /// (`T_m = 0.4/1 + 1/12 + 12/600 ≈ 0.5033` s).
    pub fn paper_fast() -> Self {
        Self::plan(SCurveSpec::PAPER_FAST)
    }

    /// [`SCurveSpec::PAPER_SLOW`]: 0.4 m, 0.1 m/s, 2 m/s², 100 m/s³, dwell 0.5 s
    /// (`T_m = 0.4/0.1 + 0.1/2 + 2/100 = 4.07` s).
    pub fn paper_slow() -> Self {
        Self::plan(SCurveSpec::PAPER_SLOW)
    }

    /// The plan for a validated spec (closed forms of the module docs).
    fn plan(spec: SCurveSpec) -> Self {
        let (d, v, a, j) = (spec.distance.abs(), spec.v_max, spec.a_max, spec.jerk);
        let reaches_a = v * j >= a * a;
        let (tj_full, ta_full) = if reaches_a {
            (a / j, v / a - a / j)
        } else {
            (libm::sqrt(v / j), 0.0)
        };
        let (tj, ta, tv) = if d >= v * (2.0 * tj_full + ta_full) {
            (tj_full, ta_full, d / v - (2.0 * tj_full + ta_full))
        } else if reaches_a && d >= 2.0 * a * a * a / (j * j) {
            let r = a / j;
            let v_short = 0.5 * a * (libm::sqrt(r * r + 4.0 * d / a) - r);
            (r, (v_short / a - r).max(0.0), 0.0)
        } else {
            (libm::cbrt(d / (2.0 * j)), 0.0, 0.0)
        };
        let a_peak = j * tj;
        // Segment 1: jerk +j for t_j.
        let v1 = 0.5 * j * tj * tj;
        let p1 = j * tj * tj * tj / 6.0;
        // Segment 2: constant acceleration for t_a.
        let v2 = v1 + a_peak * ta;
        let p2 = p1 + v1 * ta + 0.5 * a_peak * ta * ta;
        // Segment 3: jerk −j for t_j, down to zero acceleration.
        let v3 = v2 + a_peak * tj - 0.5 * j * tj * tj;
        let p3 = p2 + v2 * tj + 0.5 * a_peak * tj * tj - j * tj * tj * tj / 6.0;
        let move_time = 4.0 * tj + 2.0 * ta + tv;
        Self {
            spec,
            cycle: Cycle::new(spec.start, spec.distance, move_time, spec.dwell),
            tj,
            ta,
            a_peak,
            v_peak: v3,
            knots: [(v1, p1), (v2, p2), (v3, p3)],
        }
    }

    /// The spec the reference was built from.
    pub fn spec(&self) -> &SCurveSpec {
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

    /// Peak |velocity| of a move, m/s (`v_max`, or less for short moves).
    pub fn peak_velocity(&self) -> f64 {
        self.v_peak
    }

    /// Peak |acceleration| of a move, m/s² (`a_max`, or less when the
    /// velocity or distance limit is reached first).
    pub fn peak_acceleration(&self) -> f64 {
        self.a_peak
    }

    /// The 8 instants (s, from the start of a move; `0` and `T_m` included)
    /// where the jerk switches; some coincide when `t_a` or `t_v` is 0.
    pub fn switching_times(&self) -> [f64; 8] {
        let (tj, ta) = (self.tj, self.ta);
        let half = 2.0 * tj + ta;
        let tm = self.move_time();
        [0.0, tj, tj + ta, half, tm - half, tm - tj - ta, tm - tj, tm]
    }

    /// `[p, v, a, jerk]` of the first half of a move (`0 ≤ τ ≤ T_m/2`), for `|d|`.
    fn first_half(&self, tau: f64) -> [f64; 4] {
        let (j, tj, ta, ap) = (self.spec.jerk, self.tj, self.ta, self.a_peak);
        let [(v1, p1), (v2, p2), (v3, p3)] = self.knots;
        if tau < tj {
            [j * tau * tau * tau / 6.0, 0.5 * j * tau * tau, j * tau, j]
        } else if tau < tj + ta {
            let u = tau - tj;
            [p1 + v1 * u + 0.5 * ap * u * u, v1 + ap * u, ap, 0.0]
        } else if tau < 2.0 * tj + ta {
            let u = tau - tj - ta;
            let p = p2 + v2 * u + 0.5 * ap * u * u - j * u * u * u / 6.0;
            [p, v2 + ap * u - 0.5 * j * u * u, ap - j * u, -j]
        } else {
            [p3 + v3 * (tau - 2.0 * tj - ta), v3, 0.0, 0.0]
        }
    }

    /// The move's signed displacement and derivatives at `τ ∈ [0, T_m]`.
    fn shape(&self, tau: f64, out: &mut [f64]) {
        let tm = self.move_time();
        let d = if tau <= 0.5 * tm {
            self.first_half(tau)
        } else {
            // Mirror image: p(T_m − τ) = D − p(τ); v even, a odd, jerk even.
            let [p, v, a, jk] = self.first_half(tm - tau);
            [self.spec.distance.abs() - p, v, -a, jk]
        };
        let sign = libm::copysign(1.0, self.spec.distance);
        for (k, o) in out.iter_mut().enumerate() {
            *o = if k < 4 { sign * d[k] } else { 0.0 };
        }
    }
}

impl Reference for SCurve {
    fn eval(&self, t: f64, out: &mut [f64]) {
        self.cycle.eval(t, out, |tau, o| self.shape(tau, o));
    }

    /// 2: position, velocity and acceleration are continuous; the jerk is
    /// piecewise constant.
    fn smoothness(&self) -> usize {
        2
    }
}

#[cfg(test)]
mod tests {
    use super::super::conformance;
    use super::*;
    use proptest::prelude::*;

    /// Every switching instant of the first two periods (s).
    fn all_switches(r: &SCurve) -> impl Iterator<Item = f64> + '_ {
        let (back, p) = (r.move_time() + r.spec.dwell, r.period());
        let one = r
            .switching_times()
            .into_iter()
            .flat_map(move |s| [s, back + s]);
        one.flat_map(move |s| [s, s + p])
    }

    #[test]
    fn move_times_match_an_independent_solution() {
        // Expected: T_m from bisection on D(v) = v T_a(v) in 30-digit mpmath
        // (independent of the closed-form roots), v_max if it is reached.
        // [d, v_max, a_max, jerk, T_m, peak velocity]
        #[rustfmt::skip]
        let cases = [
            [0.4, 1.0, 12.0, 600.0, 0.5033333333333334, 1.0],                     // paper fast: cruise
            [0.4, 0.1, 2.0, 100.0, 4.07, 0.1],                                    // paper slow: cruise
            [0.05, 1.0, 12.0, 600.0, 0.15063945294843617, 0.663836717690617],     // a_max, no cruise
            [0.005, 1.0, 12.0, 600.0, 0.06436595897370866, 0.15536162529769296], // pure jerk
            [0.4, 0.1, 12.0, 600.0, 4.025819888974716, 0.1],                      // a_max never reached
            [-0.001, 0.1, 12.0, 600.0, 0.03764144115524114, 0.053132928459130556], // same, short
            [0.0096, 1.0, 12.0, 600.0, 0.08, 0.24],                               // D = 2a³/j²: t_a = 0
        ];
        for [distance, v_max, a_max, jerk, tm, v] in cases {
            let mut s = SCurveSpec::PAPER_FAST;
            (s.start, s.distance, s.v_max, s.a_max, s.jerk) = (0.2, distance, v_max, a_max, jerk);
            let r = SCurve::new(s).unwrap();
            let (got_tm, got_v) = (r.move_time(), r.peak_velocity());
            assert!((got_tm - tm).abs() < 1e-14 * tm, "{s:?}: {got_tm} vs {tm}");
            assert!((got_v - v).abs() < 1e-14, "{s:?}: {got_v} vs {v}");
        }
        let fast = SCurve::new(SCurveSpec::default()).unwrap();
        assert_eq!(SCurve::paper_fast(), fast);
        assert!((SCurve::paper_slow().period() - 2.0 * (4.07 + 0.5)).abs() < 1e-14);
    }

    #[test]
    fn constructor_names_the_bad_field() {
        let bad = |s: SCurveSpec| match SCurve::new(s) {
            Err(ReferenceError::OutOfRange { parameter, .. }) => parameter,
            other => panic!("{other:?}"),
        };
        type Spoil = fn(&mut SCurveSpec);
        let cases: [(&str, Spoil); 6] = [
            ("start", |s| s.start = f64::NAN),
            ("distance", |s| s.distance = 0.0),
            ("v_max", |s| s.v_max = 0.0),
            ("a_max", |s| s.a_max = -1.0),
            ("jerk", |s| s.jerk = f64::INFINITY),
            ("dwell", |s| s.dwell = -0.1),
        ];
        for (name, spoil) in cases {
            let mut s = SCurveSpec::PAPER_FAST;
            spoil(&mut s);
            assert_eq!(bad(s), name);
        }
        assert_eq!(SCurve::paper_fast().smoothness(), 2);
    }

    prop_compose! {
        fn any_spec()(start in -1.0f64..1.0, len in 1e-3f64..1.0, neg in proptest::bool::ANY,
                      v_max in 0.01f64..2.0, a_max in 0.1f64..50.0, jerk in 1.0f64..2000.0,
                      dwell in 0.0f64..1.0) -> SCurveSpec {
            SCurveSpec { start, distance: if neg { -len } else { len }, v_max, a_max, jerk, dwell }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(crate::test_cases(64)))]

        /// Expected: central finite differences (pos → vel → acc → jerk) at
        /// random times more than 4h from any switching instant.
        #[test]
        fn derivatives_are_finite_differences(s in any_spec(), u in 0.0f64..1.0) {
            let r = SCurve::new(s).unwrap();
            let (t, h) = (u * 2.0 * r.period(), 1e-6);
            prop_assume!(all_switches(&r).all(|w| (w - t).abs() > 4.0 * h));
            let scale = [0.0, s.v_max, s.a_max, s.jerk];
            let size = s.start.abs() + s.distance.abs() + s.v_max + s.a_max;
            conformance::finite_differences(&r, (t, h, 3), |k| 1e-7 * (scale[k] + size))?;
            let mut y = [1.0; 6];
            r.eval(t, &mut y);
            prop_assert_eq!(&y[4..], &[0.0, 0.0]);
        }

        /// Expected: the limits of the spec over a fine scan of two periods
        /// (plus every switching instant); the back-and-forth contract;
        /// continuity of position, velocity and acceleration across every
        /// switching instant (left/right values 1e-9 s apart); v_max reached
        /// when D ≥ D(v_max); and ∫v dt = d over one move by Simpson's rule per
        /// segment (exact for the piecewise quadratic velocity, so independent
        /// of the position formula).
        #[test]
        fn limits_continuity_and_exact_ends(s in any_spec()) {
            let r = SCurve::new(s).unwrap();
            let (ends, times) = ((s.start, s.distance), (r.move_time(), s.dwell));
            let peaks = conformance::back_and_forth(&r, ends, times, all_switches(&r))?;
            prop_assert!(peaks[0] <= s.v_max * (1.0 + 1e-12), "v = {}", peaks[0]);
            prop_assert!(peaks[1] <= s.a_max * (1.0 + 1e-12), "a = {}", peaks[1]);
            prop_assert!(peaks[2] <= s.jerk, "jerk = {}", peaks[2]);
            let d = 1e-9;
            let tol = [0.0, 4.0 * d * s.v_max, 4.0 * d * s.a_max, 4.0 * d * s.jerk];
            let size = 1e-14 * (1.0 + s.start.abs());
            conformance::continuous(&r, all_switches(&r), (d, 2), |k| tol[k + 1] + size)?;
            let sw = r.switching_times();
            let v = |t: f64| { let mut o = [0.0; 2]; r.eval(t, &mut o); o[1] };
            let mut integral = 0.0;
            for k in 0..7 {
                // Samples 1e-12 of the segment inside its ends, on its own piece.
                let (t0, t1) = (sw[k], sw[k + 1]);
                let (a, b) = (t0 + 1e-12 * (t1 - t0), t1 - 1e-12 * (t1 - t0));
                integral += (t1 - t0) / 6.0 * (v(a) + 4.0 * v(0.5 * (t0 + t1)) + v(b));
            }
            prop_assert!((integral - s.distance).abs() <= 1e-9 * s.distance.abs(), "∫v {}", integral);
            // D(v_max) = v_max T_a(v_max), T_a = 2 t_j + t_a (module docs).
            let tj = (s.a_max / s.jerk).min((s.v_max / s.jerk).sqrt());
            let ta = (s.v_max / s.a_max - s.a_max / s.jerk).max(0.0);
            let reaches = s.distance.abs() >= s.v_max * (2.0 * tj + ta);
            prop_assert!(!reaches || (r.peak_velocity() - s.v_max).abs() <= 1e-12 * s.v_max);
        }
    }
}
