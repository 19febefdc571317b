//! Reference trajectories `y_r(t)` for the closed-loop simulator.
//!
//! At every sample the controller needs `y_r` and its first `ρ` derivatives
//! (docs/design/sampled-loop.md, step 2), and the backstepping design assumes `y_r^(ρ)`
//! bounded and piecewise continuous: a reference for a plant of relative
//! degree `ρ` must be `C^(ρ−1)` ([`Reference::smoothness`] `≥ ρ − 1`). The
//! paper's four experiments (docs/design/paper-notes.md) use:
//!
//! | type | `y_r(t)` | continuous up to |
//! |---|---|---|
//! | [`FadedSine`] | `w(t) · A sin(2π f t)`, `w` a [`SmoothWindow`] of order `N` | `y_r^(N)` |
//! | [`SCurve`] | jerk-limited back-and-forth moves (7-segment profile) | `ÿ_r` (jerk piecewise constant) |
//! | [`SmoothMove`] | back-and-forth moves `start + d · S_N(τ)` | `y_r^(N)` |
//!
//! The two point-to-point references share one periodic pattern, of period
//! `P = 2 (T_m + T_d)` (move time `T_m`, dwell `T_d`): with the phase
//! `φ = t mod P ∈ [0, P)` and a move shape `m(τ)` going from `0` at `τ = 0` to
//! `d` at `τ = T_m` with zero velocity (and more) at both ends,
//!
//! ```text
//! y_r(t) = start + m(φ)                  φ ∈ [0, T_m)                outward move
//!        = start + d                     φ ∈ [T_m, T_m + T_d)        dwell at the far end
//!        = start + m(2 T_m + T_d − φ)    φ ∈ [T_m + T_d, 2 T_m + T_d) return: the outward move played backwards
//!        = start                         φ ∈ [2 T_m + T_d, P)        dwell at the start
//! ```
//!
//! so the far end is exactly `start + d` and the return lands exactly on
//! `start` (both in floating point), and the k-th derivative of the return is
//! `(−1)^k m^(k)(2 T_m + T_d − φ)`. The pattern is periodic on the whole real
//! line (for `t < 0` too).
//!
//! Everything here is `no_std` and allocation-free: `libm` supplies the
//! elementary functions, and work arrays have fixed sizes
//! ([`MAX_WINDOW_ORDER`] bounds the window and move orders).
//!
//! # Examples
//!
//! ```
//! use arc_sim::reference::{FadedSine, Reference, SCurve};
//!
//! let sine = FadedSine::paper(); // 0.05 sin 2πt faded in over 0.5 s
//! let mut y = [0.0; 3]; // y_r, ẏ_r, ÿ_r
//! sine.eval(1.25, &mut y);
//! assert!((y[0] - 0.05).abs() < 1e-15); // after the fade: 0.05 sin(2.5π)
//!
//! let move_ = SCurve::paper_fast(); // 0.4 m at ±1 m/s, ±12 m/s², 600 m/s³
//! move_.eval(move_.move_time(), &mut y);
//! assert_eq!(y, [0.4, 0.0, 0.0]); // the far end, at rest
//! assert!(move_.smoothness() >= 1); // enough for ρ = 2
//! ```

#[cfg(test)]
mod conformance;
mod scurve;
mod sine;
mod smooth_move;
mod window;

pub use scurve::{SCurve, SCurveSpec};
pub use sine::FadedSine;
pub use smooth_move::{SmoothMove, SmoothMoveSpec};
pub use window::{SmoothWindow, MAX_WINDOW_ORDER};

/// A reference y_r(t) with as many derivatives as asked.
pub trait Reference: Send + Sync {
    /// Write y_r(t), ẏ_r(t), …, y_r^(k)(t) into out[0..=k], k = out.len() − 1.
    ///
    /// `t` in s; `out[i]` in m/s^i. An empty `out` is left alone.
    fn eval(&self, t: f64, out: &mut [f64]);
    /// The highest derivative order that is continuous everywhere (usize::MAX if smooth);
    /// the next one may be piecewise continuous. The simulator requires ≥ ρ − 1.
    fn smoothness(&self) -> usize;
}

/// A shared reference is the reference it points to.
impl<R: Reference + ?Sized> Reference for std::sync::Arc<R> {
    fn eval(&self, t: f64, out: &mut [f64]) {
        (**self).eval(t, out)
    }
    fn smoothness(&self) -> usize {
        (**self).smoothness()
    }
}

/// Why a reference's parameters were rejected. Each variant names the
/// parameter (as spelled in the constructor or spec struct) and what is valid.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ReferenceError {
    /// A real-valued parameter is out of range (or not finite).
    #[error("reference parameter `{parameter}` = {value} is invalid: it must be {valid}")]
    OutOfRange {
        /// The parameter's name, e.g. `"v_max"`.
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// What would be valid, e.g. `"finite and > 0"`.
        valid: &'static str,
    },
    /// An order (number of continuous derivatives) is out of range.
    #[error("reference parameter `{parameter}` = {value} is invalid: it must be in {min}..={max}")]
    Order {
        /// The parameter's name, e.g. `"order"`.
        parameter: &'static str,
        /// The value given.
        value: usize,
        /// Smallest valid order.
        min: usize,
        /// Largest valid order.
        max: usize,
    },
}

/// `value` if it is finite and `> 0`.
fn positive(parameter: &'static str, value: f64) -> Result<f64, ReferenceError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ReferenceError::OutOfRange {
            parameter,
            value,
            valid: "finite and > 0",
        })
    }
}

/// `value` if it is finite and `≥ 0`.
fn non_negative(parameter: &'static str, value: f64) -> Result<f64, ReferenceError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ReferenceError::OutOfRange {
            parameter,
            value,
            valid: "finite and ≥ 0",
        })
    }
}

/// `value` if it is finite.
fn finite(parameter: &'static str, value: f64) -> Result<f64, ReferenceError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ReferenceError::OutOfRange {
            parameter,
            value,
            valid: "finite",
        })
    }
}

/// `value` if it is finite and `≠ 0`.
fn nonzero(parameter: &'static str, value: f64) -> Result<f64, ReferenceError> {
    if value.is_finite() && value != 0.0 {
        Ok(value)
    } else {
        Err(ReferenceError::OutOfRange {
            parameter,
            value,
            valid: "finite and ≠ 0",
        })
    }
}

/// `order` if it is in `min..=max`.
fn order_in(
    parameter: &'static str,
    value: usize,
    min: usize,
    max: usize,
) -> Result<usize, ReferenceError> {
    if (min..=max).contains(&value) {
        Ok(value)
    } else {
        Err(ReferenceError::Order {
            parameter,
            value,
            min,
            max,
        })
    }
}

/// `x^n` by repeated squaring (`powi` is not in `core`).
fn powu(mut x: f64, mut n: usize) -> f64 {
    let mut acc = 1.0;
    while n > 0 {
        if n & 1 == 1 {
            acc *= x;
        }
        x *= x;
        n >>= 1;
    }
    acc
}

/// The back-and-forth pattern shared by [`SCurve`] and [`SmoothMove`] (see the
/// module docs): outward move, dwell, the move played backwards, dwell.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Cycle {
    /// Start (and return) position, m.
    start: f64,
    /// Signed move distance `d`, m.
    distance: f64,
    /// Duration `T_m` of one move, s.
    move_time: f64,
    /// Dwell `T_d` at each end, s.
    dwell: f64,
}

impl Cycle {
    /// The pattern from `start` (m) to `start + distance` (m) in `move_time`
    /// (s), dwelling `dwell` (s) at each end.
    fn new(start: f64, distance: f64, move_time: f64, dwell: f64) -> Self {
        Self {
            start,
            distance,
            move_time,
            dwell,
        }
    }

    /// `P = 2 (T_m + T_d)`, s.
    fn period(&self) -> f64 {
        2.0 * (self.move_time + self.dwell)
    }

    /// Evaluate the pattern at `t` (s); `shape(τ, out)` writes the move's
    /// displacement `m(τ)` and its derivatives for `τ ∈ [0, T_m]`.
    fn eval(&self, t: f64, out: &mut [f64], shape: impl Fn(f64, &mut [f64])) {
        if out.is_empty() {
            return;
        }
        if t.is_nan() {
            out.fill(f64::NAN);
            return;
        }
        let period = self.period();
        // fmod is exact; NaN for infinite t, which falls into the last branch.
        let mut phase = libm::fmod(t, period);
        if phase < 0.0 {
            phase += period;
        }
        let tm = self.move_time;
        if phase < tm {
            shape(phase, out);
            out[0] += self.start;
        } else if phase < tm + self.dwell {
            out.fill(0.0);
            out[0] = self.start + self.distance;
        } else if phase < 2.0 * tm + self.dwell {
            let tau = phase - tm - self.dwell;
            shape((tm - tau).max(0.0), out);
            for v in out.iter_mut().skip(1).step_by(2) {
                *v = -*v;
            }
            out[0] += self.start;
        } else {
            out.fill(0.0);
            out[0] = self.start;
        }
    }
}

#[cfg(test)]
mod tests {
    //! Checks of the shared helpers; each reference tests itself in its file.
    use super::*;

    #[test]
    fn powu_matches_repeated_multiplication() {
        // Expected values: plain repeated multiplication.
        let mut want = 1.0;
        for n in 0..40 {
            let got = powu(1.1, n);
            assert!(
                (got - want).abs() <= 1e-14 * want,
                "n = {n}: {got} vs {want}"
            );
            want *= 1.1;
        }
    }

    #[test]
    fn errors_name_the_parameter_and_the_valid_range() {
        extern crate std;
        use std::string::ToString;
        let e = positive("v_max", -1.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "reference parameter `v_max` = -1 is invalid: it must be finite and > 0"
        );
        let e = order_in("order", 20, 0, 16).unwrap_err();
        assert_eq!(
            e.to_string(),
            "reference parameter `order` = 20 is invalid: it must be in 0..=16"
        );
        assert!(non_negative("dwell", f64::NAN).is_err());
        assert!(finite("start", f64::INFINITY).is_err());
        assert!(nonzero("distance", 0.0).is_err());
        assert_eq!(nonzero("distance", -0.4), Ok(-0.4));
    }

    #[test]
    fn cycle_is_exact_at_the_ends_and_periodic() {
        // A linear shape m(τ) = d τ / T_m: the pattern's values follow by hand.
        let c = Cycle::new(0.3, -0.7, 2.0, 0.5);
        let shape = |tau: f64, out: &mut [f64]| {
            out.fill(0.0);
            out[0] = -0.7 * tau / 2.0;
            if out.len() > 1 {
                out[1] = -0.35;
            }
        };
        let mut y = [0.0; 3];
        c.eval(2.0, &mut y, shape);
        assert_eq!(y, [0.3 - 0.7, 0.0, 0.0]);
        c.eval(4.5, &mut y, shape);
        assert_eq!(y, [0.3, 0.0, 0.0]);
        c.eval(3.5, &mut y, shape); // half-way back: the velocity changes sign
        assert!((y[0] - (0.3 - 0.35)).abs() < 1e-15 && (y[1] - 0.35).abs() < 1e-15);
        let mut z = [0.0; 3];
        c.eval(3.5 - 2.0 * c.period(), &mut z, shape);
        assert!((y[0] - z[0]).abs() < 1e-14 && y[1] == z[1]);
        c.eval(f64::NAN, &mut z, shape);
        assert!(z.iter().all(|v| v.is_nan()));
    }
}
