//! The float64 conditioning of `u`: how many digits of the control survive a
//! one-ulp change of every input.
//!
//! A controller whose `u` changes in its third digit when `y`, η, λ, ψ, θ̂ or
//! `y_r` move by one unit in the last place computes noise: the law is then
//! numerically ill-posed at that state (deep canonical designs, where
//! `(∂α_(i−1)/∂y)²` compounds, reach this). The measure is empirical: the law
//! (the traced program, on `f64`, bit-for-bit the runtime's arithmetic) at
//! [`TRIALS`] copies of the state whose every nonzero input is moved one ulp up
//! or down (deterministic pseudo-random signs); the spread is `max |u' − u|`,
//! and the digits kept are `−log10(spread / U)` with `U` the largest `|u|`
//! over the states examined together (16 when nothing moved): relative to the
//! size of the control, so that a state where `u` happens to pass through 0 is
//! not counted as ill-conditioned. Below [`WARN_DIGITS`] the check warns.

use super::linear::LoopModel;
use arc_core::stage::StageInput;

/// Perturbed copies evaluated per state.
pub const TRIALS: usize = 8;
/// Fewer digits than this draws a warning.
pub const WARN_DIGITS: f64 = 6.0;

/// `x` moved by one ulp towards `+∞` (`up`) or `−∞`; zeros stay zero.
fn ulp_step(x: f64, up: bool) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let bits = x.to_bits();
    // Away from zero is +1 on the magnitude's bits.
    let away = (x > 0.0) == up;
    f64::from_bits(if away { bits + 1 } else { bits - 1 })
}

/// A small deterministic generator of signs (xorshift64).
struct Signs(u64);

impl Signs {
    fn next(&mut self) -> bool {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x & 1 == 1
    }
}

/// The spread `max |u' − u|` of `u` at `x` under one-ulp input changes (see
/// the module docs; infinite if a perturbed `u` is not finite); `None` when
/// the law is not finite there.
pub fn spread_at(model: &LoopModel, x: &StageInput<f64>) -> Option<f64> {
    let base = model.inputs(x);
    let u0 = model.u_at(&base).ok()?;
    if !u0.is_finite() {
        return None;
    }
    // Everything before the gains is an input the controller reads or holds.
    let gains_from = base.len() - model.gain_count();
    let mut signs = Signs(0x9E37_79B9_7F4A_7C15);
    let mut spread: f64 = 0.0;
    let mut v = base.clone();
    for _ in 0..TRIALS {
        for (slot, b) in v.iter_mut().zip(&base).take(gains_from) {
            *slot = ulp_step(*b, signs.next());
        }
        let u = model.u_at(&v).ok()?;
        if !u.is_finite() {
            return Some(f64::INFINITY);
        }
        spread = spread.max((u - u0).abs());
    }
    Some(spread)
}

/// The digits kept by a control of size `u_scale` with spread `spread`.
pub fn digits(spread: f64, u_scale: f64) -> f64 {
    if spread == 0.0 {
        16.0
    } else if u_scale == 0.0 || !spread.is_finite() {
        0.0
    } else {
        (-(spread / u_scale).log10()).clamp(0.0, 16.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ulp_steps_move_one_unit_in_the_last_place() {
        assert_eq!(ulp_step(1.0, true), 1.0 + f64::EPSILON);
        assert_eq!(ulp_step(1.0, false), 1.0 - f64::EPSILON / 2.0);
        assert_eq!(ulp_step(-1.0, false), -1.0 - f64::EPSILON);
        assert_eq!(ulp_step(-1.0, true), -1.0 + f64::EPSILON / 2.0);
        assert_eq!(ulp_step(0.0, true), 0.0);
    }
}
