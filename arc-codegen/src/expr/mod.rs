//! The basis-expression language: formulas in the output `y`, the time `t` and
//! the reference `yr`, `yr1`, `yr2` such as `P*sin(w*t) - y^2/2` or
//! `tanh(yr1/v_s)`, parsed into an [`Expr`] tree that evaluates over any
//! [`Scalar`](arc_core::Scalar) and prints back to source.
//!
//! # Grammar
//!
//! ```text
//! expr     = term { ( "+" | "-" ) term }        (left-associative)
//! term     = unary { ( "*" | "/" ) unary }      (left-associative)
//! unary    = ( "-" | "+" ) unary | power
//! power    = primary [ "^" unary ]              (right-associative)
//! primary  = number | "y" | "t" | "yr" | "yr1" | "yr2" | "pi" | constant
//!          | function "(" expr ")" | "(" expr ")"
//! function = "sin" | "cos" | "tan" | "exp" | "ln" | "sqrt" | "tanh" | "atan"
//! number   = digits [ "." [ digits ] ] [ exponent ] | "." digits [ exponent ]
//! exponent = ( "e" | "E" ) [ "+" | "-" ] digits
//! name     = ( letter | "_" ) { letter | digit | "_" }    (ASCII, case-sensitive)
//! ```
//!
//! - **Precedence**, tightest first: `^`, then unary `-` and `+`, then `*` and
//!   `/`, then `+` and `-`. So `-y^2` is `-(y^2)`, `2^3^2` is `2^(3^2)`,
//!   `1 - 2 - 3` is `(1 - 2) - 3`, and an exponent may carry a sign: `y^-1`.
//! - **Numbers** are decimal: `1`, `2.5`, `.5`, `1.`, `1e-3`, `6.02E23`. They
//!   have no sign of their own (a leading `-` is unary minus), must be finite
//!   (`1e400` is an error, `1e-400` is `0`) and may not run into a name
//!   (`2pi` is an error: write `2*pi`).
//! - **Names**: `y` and `t` are the variables, `yr`, `yr1`, `yr2` the
//!   reference and its first two derivatives `y_r(t)`, `ẏ_r(t)`, `ÿ_r(t)` (see
//!   below), `pi` is π, the eight functions
//!   take exactly one argument in parentheses, and every other name is a
//!   constant supplied by the caller to [`parse`], resolved at parse time (the
//!   tree keeps its name for printing). These built-in names are reserved, see
//!   [`is_reserved_name`]; callers validate their constant names with
//!   [`is_valid_constant_name`].
//! - **Whitespace** (any Unicode white space, line breaks included) is ignored.
//!
//! # The reference
//!
//! A basis function may depend on time through the reference: `tanh(yr1/0.01)`
//! is a smooth Coulomb friction in the desired velocity, `1` a constant load.
//! Such a `q(y, t)` is still a known function of `y` and `t`, so the design
//! stays in the paper's class. `q` enters the law through the ψ filters, stage
//! `i ≥ 3` differentiates it `i − 2` times along the calculable dynamics (where
//! `y_r^(k)` has the tangent `y_r^(k+1)`), and the controller receives
//! `y_r … y_r^(ρ)`: a term in `y_r^(j)` needs `y_r^(j+ρ−2)`, so `j ≤ 2`
//! ([`MAX_REFERENCE_ORDER`]; the derivation is in [`arc_core::basis`]). `yr3`
//! and beyond are refused with [`ExprErrorKind::ReferenceOrder`]; every name
//! `yr` followed by digits is reserved.
//!
//! # Evaluation
//!
//! [`Expr::eval`] computes the value at given `y`, `t` and `[y_r, ẏ_r, ÿ_r]`
//! over any scalar: `f64` for values, dual numbers for derivatives. Sub-trees
//! that depend on no variable (see [`Expr::constant_value`]) are computed in `f64`,
//! constants enter as `S::from_f64`, and an operation between a constant `c`
//! and a scalar `a` uses the cheap [`scale`](arc_core::Scalar::scale) and
//! [`add_f64`](arc_core::Scalar::add_f64): `c*a` and `a*c` are `a.scale(c)`,
//! `a ± c` is `a.add_f64(±c)`, `c - a` is `(-a).add_f64(c)`, `a/c` is
//! `a.scale(1/c)` when `c` is a power of two (bit-for-bit `a/c`) and
//! `a / S::from_f64(c)` otherwise. With `S = f64` every result is exactly the
//! plain `f64` arithmetic.
//!
//! A power `a^b` with a constant exponent whose value is an integer `k` with
//! `|k| <= 64` is `a.powi(k)`, defined for every `a` (see
//! [`small_integer_exponent`]). Every other power is `exp(b * ln(a))`, which
//! **needs `a > 0`**: otherwise it is NaN (or 0 or infinity for `a = 0`).
//!
//! # Printing
//!
//! `Display for Expr` writes source that [`parse`] turns back into an equal
//! tree, given the same constants: minimal parentheses (plus parentheses
//! around a negated right operand, as in `y + (-t)` or `y^(-1)`), spaces around
//! `+` and `-` only, and numbers in Rust's shortest round-trip form without a
//! trailing `.0` (`2`, `0.1`, `1e-7`). Parentheses and unary plus leave no
//! trace in the tree, and a minus directly before a number folds into a
//! negative literal (`-2*y` holds `Num(-2.0)`, but `-2^2` is `-(2^2)`), so
//! `+(y)` prints as `y` and `-(2)` keeps its parentheses.
//!
//! # Errors
//!
//! [`parse`] never panics. It reports the first mistake as an [`ExprError`]
//! with its [kind](ExprErrorKind), byte span, 1-based line and column (in
//! characters) and a message saying what was expected; `Display` gives
//! `column C: message` and [`ExprError::render`] draws a caret under it:
//!
//! ```
//! use std::collections::BTreeMap;
//! use arc_codegen::expr::{parse, ExprErrorKind};
//!
//! let constants = BTreeMap::from([("P".to_string(), 2.0), ("w".to_string(), 3.0)]);
//! let src = "P*sin(z*t)";
//! let err = parse(src, &constants).unwrap_err();
//! assert_eq!(err.kind(), ExprErrorKind::UnknownName);
//! assert_eq!(
//!     err.to_string(),
//!     "column 7: unknown name `z`: expected y, t, yr, yr1, yr2, pi, a constant \
//!      (P, w) or a function (sin, cos, tan, exp, ln, sqrt, tanh, atan)"
//! );
//! assert_eq!(err.render(src), "P*sin(z*t)\n      ^");
//! ```
//!
//! The height of the tree is limited to [`MAX_DEPTH`] levels and the nesting
//! of the source (parentheses, signs, exponents, calls) to [`MAX_NESTING`], so
//! that neither parsing nor the recursive evaluation, printing and dropping of
//! a parsed tree can overflow the stack, and the printed form of every accepted
//! tree parses back.
//!
//! # Example
//!
//! ```
//! use std::collections::BTreeMap;
//! use arc_codegen::expr::parse;
//!
//! let constants = BTreeMap::from([("w".to_string(), 2.0)]);
//! let e = parse("sin(w*t) - y^2/2", &constants).unwrap();
//! assert_eq!(e.to_string(), "sin(w*t) - y^2/2");
//! assert!(e.depends_on_y() && e.depends_on_t());
//! // By hand: sin(2·0) - 3²/2 = -4.5 (no reference: yr, yr1, yr2 unused).
//! assert_eq!(e.eval(3.0_f64, 0.0, &[0.0; 3]), -4.5);
//!
//! // A friction in the desired velocity ẏ_r = yr1, at ẏ_r = 0.02 m/s.
//! let f = parse("tanh(yr1/0.01)", &constants).unwrap();
//! assert_eq!(f.reference_order(), Some(1));
//! assert_eq!(f.eval(0.0_f64, 0.0, &[0.0, 0.02, 0.0]), (0.02_f64 / 0.01).tanh());
//! ```

mod error;
mod eval;
mod lexer;
mod parser;
mod print;
mod tree;

pub use error::{ExprError, ExprErrorKind};
pub use eval::small_integer_exponent;
pub use parser::{parse, MAX_DEPTH, MAX_NESTING};

pub use tree::{BinOp, Expr, Func};

/// The highest derivative of the reference a basis function may use (`yr2`,
/// ÿ_r): see [The reference](self#the-reference).
pub const MAX_REFERENCE_ORDER: usize = 2;

/// What a name of the form `yr…` means.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ReferenceName<'a> {
    /// `yr`, `yr1`, `yr2`: `y_r^(k)`.
    Order(u8),
    /// `yr` and digits naming an order above [`MAX_REFERENCE_ORDER`] (the digits).
    TooHigh(&'a str),
    /// `yr` and digits that name no order the language spells so (`yr0`, `yr01`).
    Malformed,
}

/// `Some` for `yr` followed by nothing or only ASCII digits.
pub(crate) fn reference_name(name: &str) -> Option<ReferenceName<'_>> {
    let digits = name.strip_prefix("yr")?;
    if !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some(match digits {
        "" => ReferenceName::Order(0),
        "1" => ReferenceName::Order(1),
        "2" => ReferenceName::Order(2),
        _ if digits.starts_with('0') => ReferenceName::Malformed,
        _ => ReferenceName::TooHigh(digits),
    })
}

/// Whether `name` is built into the language: `y`, `t`, `pi`, a function
/// name, or `yr` followed by nothing or digits (`yr`, `yr1`, `yr2`, and the
/// refused `yr3` …). A caller-supplied constant must not be called so.
pub fn is_reserved_name(name: &str) -> bool {
    matches!(name, "y" | "t" | "pi")
        || Func::from_name(name).is_some()
        || reference_name(name).is_some()
}

/// Whether `name` can be a caller-supplied constant: spelled like a name
/// (ASCII letter or `_`, then letters, digits or `_`) and not reserved.
pub fn is_valid_constant_name(name: &str) -> bool {
    lexer::is_identifier(name) && !is_reserved_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::collections::BTreeMap;

    fn consts() -> BTreeMap<String, f64> {
        [("P", 1.5), ("w", 2.0), ("k_1", 3.0)]
            .into_iter()
            .map(|(n, v)| (n.to_string(), v))
            .collect()
    }

    fn p(src: &str) -> Expr {
        parse(src, &consts()).unwrap_or_else(|e| panic!("{src}: {e}"))
    }

    #[test]
    fn precedence_and_associativity() {
        // (source, the same with every implied parenthesis written out)
        let table = [
            ("-y^2", "-(y^2)"),
            ("2^3^2", "2^(3^2)"),
            ("2^-3^2", "2^(-(3^2))"),
            ("-2^2", "-(2^2)"),
            ("1 - 2 - 3", "(1 - 2) - 3"),
            ("1 / 2 / 3", "(1 / 2) / 3"),
            ("1 - 2 + 3", "(1 - 2) + 3"),
            ("1 + 2 * 3", "1 + (2 * 3)"),
            ("1 * 2 + 3", "(1 * 2) + 3"),
            ("y / t * 2", "(y / t) * 2"),
            ("-y * t", "(-y) * t"),
            ("-y + t", "(-y) + t"),
            ("y * -t", "y * (-t)"),
            ("2 * y ^ 3", "2 * (y ^ 3)"),
            ("y^t^2*3", "(y^(t^2))*3"),
            ("sin(y)^2", "(sin(y))^2"),
            ("--y", "-(-y)"),
            ("+-+y", "-y"),
            ("((y))", "y"),
        ];
        for (src, explicit) in table {
            assert_eq!(p(src), p(explicit), "{src} vs {explicit}");
        }
        // And the values agree: by hand, -(2^2) = -4, 2^(3^2) = 512, (1-2)-3 = -4.
        let at = |src: &str| p(src).eval(0.0_f64, 0.0, &[0.0; 3]);
        assert_eq!(
            (at("-2^2"), at("2^3^2"), at("1-2-3"), at("2^-1")),
            (-4.0, 512.0, -4.0, 0.5)
        );
    }

    #[test]
    fn literal_folding() {
        assert_eq!(p("-2"), Expr::Num(-2.0));
        assert_eq!(
            p("y^-1"),
            Expr::binary(BinOp::Pow, Expr::Y, Expr::Num(-1.0))
        );
        assert_eq!(p("-(2)"), Expr::negate(Expr::Num(2.0)));
        assert_eq!(
            p("-2^2"),
            Expr::negate(Expr::binary(BinOp::Pow, Expr::Num(2.0), Expr::Num(2.0)))
        );
        assert_eq!(
            p(" w "),
            Expr::Const {
                name: "w".into(),
                value: 2.0
            }
        );
    }

    #[test]
    fn each_error_kind_with_its_column() {
        use ExprErrorKind::*;
        let table: [(&str, ExprErrorKind, usize, &str); 26] = [
            ("", Empty, 1, "the expression is empty"),
            ("  \t", Empty, 4, "the expression is empty"),
            ("y # 2", UnexpectedChar, 3, "unexpected character `#`"),
            ("2*1e", MalformedNumber, 3, "number `1e` is malformed"),
            ("y*1e999", NumberOutOfRange, 3, "number `1e999` is out of range"),
            ("2*z + y", UnknownName, 3, "unknown name `z`: expected y, t, yr, yr1, yr2, pi, a constant (P, k_1, w) or a function (sin, cos, tan, exp, ln, sqrt, tanh, atan)"),
            ("tanh(yr3/P)", ReferenceOrder, 6, "`yr3` is the reference's derivative of order 3, which a basis function cannot use: the controller receives y_r … y_r^(ρ), and a basis term in y_r^(j) needs y_r^(j+ρ−2), so j ≤ 2 (yr, yr1, yr2)"),
            ("y + yr12", ReferenceOrder, 5, "order 12"),
            ("yr0*y", UnknownName, 1, "did you mean `yr`?"),
            ("yr_dot", UnknownName, 1, "expected y, t, yr, yr1, yr2, pi"),
            ("Sin(y)", UnknownName, 1, "did you mean `sin`?"),
            ("log(y)", UnknownName, 1, "did you mean `ln`?"),
            ("e^y", UnknownName, 1, "Euler's number is written `exp(1)`"),
            ("sin y", MissingCallParen, 1, "`sin` is a function: write its argument in parentheses"),
            ("1 + cos", MissingCallParen, 5, "`cos` is a function"),
            ("sin()", ArgumentCount, 5, "`sin` takes exactly one argument, but none was given"),
            ("2*atan(y, t)", ArgumentCount, 9, "`atan` takes exactly one argument, but more than one"),
            ("y *", UnexpectedEnd, 4, "unexpected end of input: expected an operand after `*`"),
            ("-", UnexpectedEnd, 2, "expected an operand after `-`"),
            ("2 * )", UnexpectedToken, 5, "unexpected `)`: expected an operand after `*`"),
            ("y**2", UnexpectedToken, 3, "(powers are written `^`)"),
            ("2 y", UnexpectedToken, 3, "unexpected `y`: expected an operator (+ - * / ^) or the end of the expression; a product needs an explicit `*`"),
            ("(1 2)", UnexpectedToken, 4, "or `)` to close the `(` at column 1"),
            ("y(2)", UnexpectedToken, 2, "`y` is not a function"),
            ("1 + (2*(y - t)", UnclosedParen, 15, "unbalanced parenthesis: `(` at column 5 is never closed"),
            ("(y))", UnmatchedParen, 4, "unbalanced parenthesis: `)` has no matching `(`"),
        ];
        for (src, kind, column, message) in table {
            let e = parse(src, &consts()).unwrap_err();
            assert_eq!((e.kind(), e.column()), (kind, column), "{src}: {e}");
            assert!(e.message().contains(message), "{src}: {e}");
            assert_eq!(e.to_string(), format!("column {column}: {}", e.message()));
        }
        let e = parse("sin(", &consts()).unwrap_err();
        assert_eq!((e.kind(), e.column()), (UnexpectedEnd, 5));
        let e = parse("sin(y", &consts()).unwrap_err();
        assert_eq!(
            e.message(),
            "unbalanced parenthesis: `(` at column 4 is never closed"
        );
        // A lexical error after a grammatical one is not reported first.
        assert_eq!(parse("* #", &consts()).unwrap_err().kind(), UnexpectedToken);
        let e = parse("1 +\n  (y", &consts()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 2, column 5: unbalanced parenthesis: `(` at line 2, column 3 is never closed"
        );
    }

    #[test]
    fn depth_is_limited_without_overflowing_the_stack() {
        let nested = |n: usize| format!("{}y{}", "(".repeat(n), ")".repeat(n));
        assert_eq!(p(&nested(MAX_NESTING - 1)), Expr::Y);
        let too_deep = [
            nested(MAX_NESTING + 1),
            nested(100_000),
            format!("{}y", "-".repeat(100_000)),
            format!("{}y", "sin(".repeat(100_000)),
            vec!["y"; 100_000].join("^"),
            vec!["1"; 100_000].join(" + "),
            vec!["t"; 100_000].join("*"),
        ];
        for src in &too_deep {
            let e = parse(src, &consts()).unwrap_err();
            assert_eq!(e.kind(), ExprErrorKind::TooDeep, "{}…", &src[..20]);
        }
        // Tall trees right at the limit still evaluate, print and drop.
        let sum = p(&vec!["1"; MAX_DEPTH].join(" + "));
        assert_eq!(sum.eval(0.0_f64, 0.0, &[0.0; 3]), MAX_DEPTH as f64);
        assert_eq!(p(&sum.to_string()), sum);
    }

    #[test]
    fn printed_form_of_a_tree_at_the_limits_parses_back() {
        // Found by `cargo fuzz run expr` (crash-eabfda58…): a chain of signs and
        // negative exponents within both limits, whose printed form puts every
        // unary operand in parentheses and so nests deeper than the source.
        // It used to be rejected as too deep when parsed back.
        let src = format!("y^y^--y^-y^-y^-y^{}66", "-".repeat(105));
        let tree = p(&src);
        assert_eq!(p(&tree.to_string()), tree);
        // The worst case: a tree MAX_DEPTH tall of nested negations, printed
        // as `-(-(-…))`, nesting 2·MAX_DEPTH − 1 deep.
        let negs = p(&format!("{}y", "-".repeat(MAX_DEPTH - 1)));
        let printed = negs.to_string();
        assert!(printed.starts_with("-(-("), "{printed}");
        assert_eq!(p(&printed), negs);
    }

    #[test]
    fn reserved_and_valid_names() {
        for name in [
            "y", "t", "pi", "sin", "cos", "tan", "exp", "ln", "sqrt", "tanh", "atan", "yr", "yr1",
            "yr2", "yr3", "yr0", "yr99",
        ] {
            assert!(
                is_reserved_name(name) && !is_valid_constant_name(name),
                "{name}"
            );
        }
        for name in ["P", "w", "k_1", "_x", "Pi", "Y", "e", "yr_1", "Yr", "yrs"] {
            assert!(
                !is_reserved_name(name) && is_valid_constant_name(name),
                "{name}"
            );
        }
        for name in ["", "1k", "a-b", "π", "k 1"] {
            assert!(!is_valid_constant_name(name), "{name}");
        }
    }

    fn check_error_is_well_formed(src: &str, e: &ExprError) {
        let span = e.span();
        assert!(span.start <= span.end && span.end <= src.len());
        assert!(src.is_char_boundary(span.start) && src.is_char_boundary(span.end));
        assert!(e.column() >= 1 && e.line() >= 1 && !e.message().is_empty());
        let _ = (e.to_string(), e.render(src));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(crate::test_cases(256)))]

        #[test]
        fn parse_never_panics_on_arbitrary_text(src in any::<String>()) {
            if let Err(e) = parse(&src, &consts()) {
                check_error_is_well_formed(&src, &e);
            }
        }

        #[test]
        fn parse_never_panics_on_expression_like_text(
            src in "[-+*/^() .,0-9eEytpiPwsncoqrlx_\u{00d7}\u{3c0}\n]{0,40}"
        ) {
            match parse(&src, &consts()) {
                Err(e) => check_error_is_well_formed(&src, &e),
                Ok(e) => prop_assert_eq!(parse(&e.to_string(), &consts()), Ok(e)),
            }
        }
    }
}
