//! Evaluation of an [`Expr`] over any [`Scalar`].
//!
//! [`Expr::eval`] computes the value for given `y`, `t` and reference
//! `[y_r, ẏ_r, ÿ_r]` over any scalar: `f64` for values, dual numbers for
//! derivatives. Sub-trees that depend on no variable are folded to an `f64` first (their derivative parts
//! are zero), and the operator of a constant and a scalar uses the cheap
//! [`Scalar::scale`] and [`Scalar::add_f64`]: `c*a` is `a.scale(c)`, `a + c`
//! is `a.add_f64(c)`, `a - c` is `a.add_f64(-c)`, `c - a` is
//! `(-a).add_f64(c)`, and `a/c` is `a.scale(1/c)` when `c` is a power of two
//! (so the result is bit-for-bit `a/c`), `a / S::from_f64(c)` otherwise.
//!
//! A power `a^b` whose exponent `b` is constant (independent of `y` and `t`)
//! with an integer value `k`, `|k| <= 64`, is `a.powi(k)` (see
//! [`small_integer_exponent`]) and is defined for every `a` (`1/0` aside).
//! Every other power is `exp(b * ln(a))`, which **needs `a > 0`**: for
//! `a <= 0` it gives NaN (or `0` or infinity when `a = 0`).

use arc_core::Scalar;

use super::tree::{BinOp, Expr};

/// A value during evaluation: a plain constant or a scalar that depends on a variable.
#[derive(Clone, Copy)]
enum Val<S> {
    C(f64),
    V(S),
}

impl Expr {
    /// The value at output `y`, time `t` and reference `yr = [y_r, ẏ_r, ÿ_r]`
    /// (what `yr`, `yr1`, `yr2` stand for); see [Evaluation](super#evaluation)
    /// for the rules (in particular, `a^b` with a non-integer or non-constant
    /// `b` needs `a > 0`).
    pub fn eval<S: Scalar>(&self, y: S, t: S, yr: &[S; 3]) -> S {
        match self.eval_val(&(y, t, yr)) {
            Val::C(c) => S::from_f64(c),
            Val::V(s) => s,
        }
    }

    /// The value, if the expression depends on no variable (`y`, `t`, `yr`…).
    pub fn constant_value(&self) -> Option<f64> {
        match self.eval_val(&(0.0, 0.0, &[0.0; 3])) {
            Val::C(c) => Some(c),
            Val::V(_) => None,
        }
    }

    fn eval_val<S: Scalar>(&self, v: &(S, S, &[S; 3])) -> Val<S> {
        match self {
            Expr::Num(c) | Expr::Const { value: c, .. } => Val::C(*c),
            Expr::Pi => Val::C(core::f64::consts::PI),
            Expr::Y => Val::V(v.0),
            Expr::T => Val::V(v.1),
            // The parser makes k ≤ 2 only; a hand-built higher order has no value.
            Expr::Yr(k) => {
                v.2.get(usize::from(*k))
                    .map_or(Val::C(f64::NAN), |r| Val::V(*r))
            }
            Expr::Neg(e) => match e.eval_val(v) {
                Val::C(c) => Val::C(-c),
                Val::V(s) => Val::V(-s),
            },
            Expr::Call { func, arg } => match arg.eval_val(v) {
                // Through the trait, so that a constant is computed exactly as
                // the value part of a scalar argument would be.
                Val::C(c) => Val::C(func.apply::<f64>(c)),
                Val::V(s) => Val::V(func.apply(s)),
            },
            Expr::Binary { op, lhs, rhs } => binary(*op, lhs.eval_val(v), rhs.eval_val(v)),
        }
    }
}

/// The exponent `k` with which a constant power `a^b` is evaluated as
/// `a.powi(k)`: `Some(b as i32)` when `b` is an integer with `|b| <= 64`,
/// `None` otherwise (then `a^b` is `exp(b * ln(a))`).
pub fn small_integer_exponent(b: f64) -> Option<i32> {
    // `fract` of an infinity or NaN is NaN, so those fall through.
    (b.fract() == 0.0 && b.abs() <= 64.0).then_some(b as i32)
}

fn binary<S: Scalar>(op: BinOp, a: Val<S>, b: Val<S>) -> Val<S> {
    use BinOp::*;
    match (a, b) {
        (Val::C(a), Val::C(b)) => Val::C(match op {
            Add => a + b,
            Sub => a - b,
            Mul => a * b,
            Div => a / b,
            Pow => pow_const::<f64>(a, b),
        }),
        (Val::V(a), Val::C(c)) => Val::V(match op {
            Add => a.add_f64(c),
            Sub => a.add_f64(-c),
            Mul => a.scale(c),
            Div if is_power_of_two(c) => a.scale(1.0 / c),
            Div => a / S::from_f64(c),
            Pow => pow_const(a, c),
        }),
        (Val::C(c), Val::V(b)) => Val::V(match op {
            Add => b.add_f64(c),
            Sub => (-b).add_f64(c),
            Mul => b.scale(c),
            Div => S::from_f64(c) / b,
            Pow => b.scale(<f64 as Scalar>::ln(c)).exp(),
        }),
        (Val::V(a), Val::V(b)) => Val::V(match op {
            Add => a + b,
            Sub => a - b,
            Mul => a * b,
            Div => a / b,
            Pow => (b * a.ln()).exp(),
        }),
    }
}

fn pow_const<S: Scalar>(a: S, b: f64) -> S {
    match small_integer_exponent(b) {
        Some(k) => a.powi(k),
        None => a.ln().scale(b).exp(),
    }
}

/// Whether `c = ±2^k` with `1/c` also normal, so that `a * (1/c) == a / c` exactly.
fn is_power_of_two(c: f64) -> bool {
    const MANTISSA: u64 = (1 << 52) - 1;
    c.is_normal() && c.to_bits() & MANTISSA == 0 && (1.0 / c).is_normal()
}

#[cfg(test)]
mod tests {
    use super::super::parse;
    use super::*;
    use std::collections::BTreeMap;

    fn consts() -> BTreeMap<String, f64> {
        [("P".to_string(), 1.5), ("w".to_string(), 2.0)].into()
    }

    fn ev(src: &str, y: f64, t: f64) -> f64 {
        parse(src, &consts()).unwrap().eval(y, t, &[0.0; 3])
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn eval_against_hand_computed_values() {
        // Each expected value is the formula computed directly with `f64`
        // methods, written out in the `by hand` column.
        let cases: [(&str, f64, f64, f64); 12] = [
            ("2*sin(y)", 0.3, 0.0, 2.0 * 0.3f64.sin()),
            ("P*y^2 - w*t", 2.0, 0.5, 1.5 * 4.0 - 2.0 * 0.5),
            ("-y^2", 3.0, 0.0, -9.0),
            ("(-y)^2", 3.0, 0.0, 9.0),
            ("2^3^2", 0.0, 0.0, 512.0),
            ("(2^3)^2", 0.0, 0.0, 64.0),
            ("y^-1 + 1/2", 4.0, 0.0, 0.25 + 0.5),
            ("y^0.5", 4.0, 0.0, 2.0),
            ("exp(ln(y)) + sqrt(t)", 1.7, 9.0, 1.7 + 3.0),
            (
                "tanh(y) + atan(t) - tan(y*t)",
                0.4,
                0.2,
                0.4f64.tanh() + 0.2f64.atan() - 0.08f64.tan(),
            ),
            ("cos(pi*t)/(1 + y^2)", 1.0, 1.0 / 3.0, 0.5 / 2.0),
            ("t^y", 0.5, 9.0, 3.0),
        ];
        for (src, y, t, by_hand) in cases {
            let got = ev(src, y, t);
            assert!(
                close(got, by_hand),
                "{src} at y={y}, t={t}: {got} != {by_hand}"
            );
        }
    }

    #[test]
    fn integer_powers_work_for_negative_bases() {
        // By hand: (-2)^3 = -8, (-2)^-2 = 1/4; y^(1+2) folds to the constant 3.
        assert_eq!(ev("y^3", -2.0, 0.0), -8.0);
        assert_eq!(ev("y^-2", -2.0, 0.0), 0.25);
        assert_eq!(ev("y^(1+2)", -2.0, 0.0), -8.0);
        assert_eq!(ev("y^0", 0.0, 0.0), 1.0);
        // Past |k| = 64 or for a non-integer, exp(b ln a) needs a > 0.
        assert!(ev("y^65", -1.0, 0.0).is_nan());
        assert!(ev("y^2.5", -1.0, 0.0).is_nan());
        assert!(close(ev("y^65", 2.0, 0.0), 2f64.powi(65)));
        // A variable exponent also goes through exp and ln: 2^3 = 8.
        assert!(close(ev("y^t", 2.0, 3.0), 8.0));
    }

    #[test]
    fn small_integer_exponents() {
        assert_eq!(small_integer_exponent(2.0), Some(2));
        assert_eq!(small_integer_exponent(-64.0), Some(-64));
        assert_eq!(small_integer_exponent(-0.0), Some(0));
        assert_eq!(small_integer_exponent(65.0), None);
        assert_eq!(small_integer_exponent(0.5), None);
        assert_eq!(small_integer_exponent(f64::INFINITY), None);
        assert_eq!(small_integer_exponent(f64::NAN), None);
    }

    #[test]
    fn constant_operands_give_the_same_bits_as_plain_arithmetic() {
        let y = 0.1f64;
        assert_eq!(ev("y/2", y, 0.0), y / 2.0);
        assert_eq!(ev("y/3", y, 0.0), y / 3.0);
        assert_eq!(ev("3 - y", y, 0.0), 3.0 - y);
        assert_eq!(ev("y - 3", y, 0.0), y - 3.0);
        assert_eq!(ev("y/0.25", y, 0.0), y / 0.25);
        assert_eq!(ev("y/0", 1.0, 0.0), f64::INFINITY);
        assert!(is_power_of_two(-0.5) && is_power_of_two(1024.0));
        assert!(!is_power_of_two(3.0) && !is_power_of_two(0.0) && !is_power_of_two(f64::MAX));
    }

    #[test]
    fn constant_value_folds_what_depends_on_neither_y_nor_t() {
        let c = consts();
        assert_eq!(parse("sin(w*t) + P", &c).unwrap().constant_value(), None);
        let k = parse("2*pi + P^2", &c).unwrap();
        // By hand: 2π + 1.5² = 6.283185307179586 + 2.25.
        assert!(close(
            k.constant_value().unwrap(),
            2.0 * core::f64::consts::PI + 2.25
        ));
        assert_eq!(k.eval(7.0, 7.0, &[7.0; 3]), k.constant_value().unwrap());
        assert_eq!(parse("yr1 + 1", &c).unwrap().constant_value(), None);
    }

    #[test]
    fn the_reference_names_read_their_entries() {
        // By hand: yr = 0.5, yr1 = -2, yr2 = 8 give tanh(-2/2) + 0.5·8 − 1.
        let e = parse("tanh(yr1/w) + yr*yr2 - 1", &consts()).unwrap();
        let got = e.eval(9.0, 9.0, &[0.5, -2.0, 8.0]);
        assert!(close(got, (-1.0f64).tanh() + 4.0 - 1.0), "{got}");
    }
}
