//! Printing: `Display for Expr` writes source text that parses back to the
//! same tree.
//!
//! - Numbers are written with Rust's shortest round-trip formatting (`{:?}`,
//!   which switches to an exponent for very large and very small magnitudes:
//!   `1e-7`, `6.02e23`), minus a trailing `.0`: `2`, `0.5`, `1e300`. They
//!   re-parse to the same `f64` bit for bit.
//! - `+` and `-` are written with spaces around them, `*`, `/` and `^` without.
//! - Parentheses appear only where the precedence and associativity of the
//!   grammar need them (`a - (b + c)`, `(a^b)^c`, `a/(b*c)`, `(-y)^2`), with
//!   one addition for readability: a unary minus, or a negative literal, that
//!   is the right operand of a binary operator or the operand of another minus
//!   is parenthesized: `y + (-t)`, `y^(-1)`, `-(-y)`.
//! - A negative literal `Num(-2.0)` prints as `-2`, which the parser folds back
//!   into the literal; a minus applied to a literal, `Neg(Num(2.0))`, prints as
//!   `-(2)` so that it stays a [`Expr::Neg`] node.

use core::fmt;

use super::tree::{BinOp, Expr};

/// Binding strength of the top of a tree, from loosest to tightest.
const SUM: u8 = 1;
const PRODUCT: u8 = 2;
const UNARY: u8 = 3;
const POWER: u8 = 4;
const ATOM: u8 = 5;

fn precedence(e: &Expr) -> u8 {
    match e {
        Expr::Binary { op, .. } => match op {
            BinOp::Add | BinOp::Sub => SUM,
            BinOp::Mul | BinOp::Div => PRODUCT,
            BinOp::Pow => POWER,
        },
        Expr::Neg(_) => UNARY,
        Expr::Num(v) if v.is_sign_negative() => UNARY,
        _ => ATOM,
    }
}

fn operand(e: &Expr, parenthesize: bool, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    if parenthesize {
        write!(f, "({e})")
    } else {
        write!(f, "{e}")
    }
}

impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Expr::Num(v) => {
                let text = format!("{v:?}");
                f.write_str(text.strip_suffix(".0").unwrap_or(&text))
            }
            Expr::Y => f.write_str("y"),
            Expr::T => f.write_str("t"),
            Expr::Yr(0) => f.write_str("yr"),
            Expr::Yr(k) => write!(f, "yr{k}"),
            Expr::Pi => f.write_str("pi"),
            Expr::Const { name, .. } => f.write_str(name),
            Expr::Neg(e) => {
                f.write_str("-")?;
                operand(e, matches!(**e, Expr::Num(_)) || precedence(e) < POWER, f)
            }
            Expr::Call { func, arg } => write!(f, "{}({arg})", func.name()),
            Expr::Binary { op, lhs, rhs } => {
                let (left_min, right_min, spaced) = match op {
                    BinOp::Add | BinOp::Sub => (SUM, PRODUCT, true),
                    BinOp::Mul | BinOp::Div => (PRODUCT, UNARY, false),
                    BinOp::Pow => (ATOM, POWER, false),
                };
                operand(lhs, precedence(lhs) < left_min, f)?;
                if spaced {
                    write!(f, " {} ", op.symbol())?;
                } else {
                    f.write_str(op.symbol())?;
                }
                let right = precedence(rhs);
                operand(rhs, right < right_min || right == UNARY, f)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::tree::Func;
    use super::super::{parse, Expr};
    use super::*;
    use proptest::prelude::*;
    use std::collections::BTreeMap;

    fn consts() -> BTreeMap<String, f64> {
        [("P", 1.5), ("w", 2.0), ("k_1", -3.0)]
            .into_iter()
            .map(|(n, v)| (n.to_string(), v))
            .collect()
    }

    #[test]
    fn prints_with_minimal_parentheses() {
        // (source, printed form)
        let cases = [
            ("1 - (2 - 3)", "1 - (2 - 3)"),
            ("(1 - 2) - 3", "1 - 2 - 3"),
            ("1 + (2 + 3)", "1 + (2 + 3)"),
            ("2*y^2/2", "2*y^2/2"),
            ("a_/(b_*c_)", "a_/(b_*c_)"),
            ("(y + t)*(y - t)", "(y + t)*(y - t)"),
            ("2^3^2", "2^3^2"),
            ("(2^3)^2", "(2^3)^2"),
            ("-y^2", "-y^2"),
            ("(-y)^2", "(-y)^2"),
            ("-(y*t)", "-(y*t)"),
            ("-y*t", "-y*t"),
            ("y + -t", "y + (-t)"),
            ("y^-1", "y^(-1)"),
            ("--y", "-(-y)"),
            ("-2*y", "-2*y"),
            ("-(2)*y", "-(2)*y"),
            ("-2^2", "-2^2"),
            ("(-2)^2", "(-2)^2"),
            ("+y", "y"),
            ("sin(w*t)^2 + P*cos(-pi)", "sin(w*t)^2 + P*cos(-pi)"),
            ("tanh(yr1/w) - (yr)*yr2", "tanh(yr1/w) - yr*yr2"),
            (
                "0.1 + 1e-7 + 6.02E23 + 1e300 + .5",
                "0.1 + 1e-7 + 6.02e23 + 1e300 + 0.5",
            ),
        ];
        let mut c = consts();
        c.extend(["a_", "b_", "c_"].map(|n| (n.to_string(), 1.0)));
        for (src, printed) in cases {
            let e = parse(src, &c).unwrap_or_else(|e| panic!("{src}: {e}"));
            assert_eq!(e.to_string(), printed, "{src}");
            assert_eq!(parse(printed, &c).unwrap(), e, "{printed}");
        }
    }

    #[test]
    fn hand_built_trees_round_trip() {
        let c = consts();
        let trees = [
            Expr::Num(-2.0),
            Expr::negate(Expr::Num(2.0)),
            Expr::negate(Expr::Num(-2.0)),
            Expr::binary(BinOp::Sub, Expr::Y, Expr::Num(-0.5)),
            Expr::binary(BinOp::Pow, Expr::Num(-2.0), Expr::negate(Expr::Num(0.5))),
            Expr::binary(BinOp::Mul, Expr::Num(-1e-300), Expr::Num(f64::MAX)),
            Expr::binary(BinOp::Div, Expr::Num(5e-324), Expr::Num(-0.0)),
        ];
        for tree in trees {
            let printed = tree.to_string();
            assert_eq!(parse(&printed, &c).unwrap(), tree, "{printed}");
        }
    }

    fn arb_expr() -> impl Strategy<Value = Expr> {
        let leaf = prop_oneof![
            any::<f64>()
                .prop_filter("finite", |v| v.is_finite())
                .prop_map(Expr::Num),
            (0u32..1000).prop_map(|n| Expr::Num(f64::from(n) / 8.0)),
            Just(Expr::Y),
            Just(Expr::T),
            (0u8..=2).prop_map(Expr::Yr),
            Just(Expr::Pi),
            prop::sample::select(vec!["P", "w", "k_1"]).prop_map(|n| Expr::Const {
                name: n.to_string(),
                value: consts()[n],
            }),
        ];
        leaf.prop_recursive(6, 64, 2, |inner| {
            let ops = [BinOp::Add, BinOp::Sub, BinOp::Mul, BinOp::Div, BinOp::Pow];
            prop_oneof![
                inner.clone().prop_map(Expr::negate),
                (prop::sample::select(Func::ALL.to_vec()), inner.clone())
                    .prop_map(|(f, a)| Expr::call(f, a)),
                (prop::sample::select(ops.to_vec()), inner.clone(), inner)
                    .prop_map(|(op, l, r)| Expr::binary(op, l, r)),
            ]
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(crate::test_cases(256)))]

        #[test]
        fn printing_then_parsing_gives_the_same_tree(tree in arb_expr()) {
            let printed = tree.to_string();
            let back = parse(&printed, &consts());
            prop_assert_eq!(back.as_ref(), Ok(&tree), "printed as {}", printed);
        }
    }
}
