//! The expression tree: [`Expr`], its operators [`BinOp`] and functions [`Func`].
//!
//! A parsed expression is an [`Expr`]. Parentheses and unary plus leave no
//! node; unary minus is [`Expr::Neg`], except that a minus written directly
//! before a number literal (and not before a power of it) folds into a
//! negative [`Expr::Num`]: `-2*y` holds `Num(-2.0)`, `y^-1` holds `Num(-1.0)`,
//! but `-2^2` is `Neg(2^2)`. Printing (see the `print` module) writes a tree
//! back as source text that parses to the same tree; evaluation is in the
//! `eval` module. The user-facing description is in the [`expr`](super) docs.

use arc_core::Scalar;

/// A binary operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BinOp {
    /// `a + b`
    Add,
    /// `a - b`
    Sub,
    /// `a * b`
    Mul,
    /// `a / b`
    Div,
    /// `a ^ b`; see [Evaluation](super#evaluation) for how it is computed.
    Pow,
}

impl BinOp {
    /// The operator as written in the source: `+`, `-`, `*`, `/` or `^`.
    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Pow => "^",
        }
    }
}

/// A function of the language; each takes exactly one argument.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Func {
    /// `sin` (radians)
    Sin,
    /// `cos` (radians)
    Cos,
    /// `tan` (radians)
    Tan,
    /// `exp`
    Exp,
    /// `ln`, the natural logarithm
    Ln,
    /// `sqrt`
    Sqrt,
    /// `tanh`
    Tanh,
    /// `atan` (radians)
    Atan,
}

impl Func {
    /// Every function, in the order the error messages list them.
    pub const ALL: [Func; 8] = [
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Exp,
        Func::Ln,
        Func::Sqrt,
        Func::Tanh,
        Func::Atan,
    ];

    /// The function's name in the source, such as `"sin"`.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Sqrt => "sqrt",
            Func::Tanh => "tanh",
            Func::Atan => "atan",
        }
    }

    /// The function called `name` (case-sensitive), if any.
    pub fn from_name(name: &str) -> Option<Func> {
        Func::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Applies the function through the [`Scalar`] method of the same name.
    pub fn apply<S: Scalar>(self, x: S) -> S {
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Sqrt => x.sqrt(),
            Func::Tanh => x.tanh(),
            Func::Atan => x.atan(),
        }
    }
}

/// A basis expression in `y`, `t` and the reference `yr`, `yr1`, `yr2`.
///
/// Trees made by the parser hold only finite numbers and names that parse
/// back; a tree built by hand prints as source that parses back to it only if
/// it holds finite numbers and constant names that are identifiers (see
/// [`is_valid_constant_name`](super::is_valid_constant_name)) known to the
/// parser with the same value.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    /// A number literal (finite; negative when the source wrote `-` directly
    /// before the literal, as in `-2` or `y^-1`).
    Num(f64),
    /// The output `y`.
    Y,
    /// The time `t`.
    T,
    /// The reference's derivative `y_r^(k)`, `k` = 0, 1 or 2 (written `yr`,
    /// `yr1`, `yr2`): the largest order a basis function may use (see
    /// [`MAX_REFERENCE_ORDER`](super::MAX_REFERENCE_ORDER)). The parser makes
    /// no higher order; a hand-built one evaluates to NaN and does not print
    /// as source that parses.
    Yr(u8),
    /// The built-in constant `pi` (π).
    Pi,
    /// A caller-supplied constant, resolved when parsing; the name is kept for
    /// printing.
    Const {
        /// The constant's name as written.
        name: String,
        /// Its value at parse time.
        value: f64,
    },
    /// Unary minus, `-e`.
    Neg(Box<Expr>),
    /// A binary operation, `lhs op rhs`.
    Binary {
        /// The operator.
        op: BinOp,
        /// The left operand (the base of a power).
        lhs: Box<Expr>,
        /// The right operand (the exponent of a power).
        rhs: Box<Expr>,
    },
    /// A function call, `func(arg)`.
    Call {
        /// The function.
        func: Func,
        /// Its argument.
        arg: Box<Expr>,
    },
}

impl Expr {
    /// `lhs op rhs`.
    pub fn binary(op: BinOp, lhs: Expr, rhs: Expr) -> Expr {
        Expr::Binary {
            op,
            lhs: Box::new(lhs),
            rhs: Box::new(rhs),
        }
    }

    /// `-e` (always a [`Expr::Neg`] node, even for a number).
    pub fn negate(e: Expr) -> Expr {
        Expr::Neg(Box::new(e))
    }

    /// `func(arg)`.
    pub fn call(func: Func, arg: Expr) -> Expr {
        Expr::Call {
            func,
            arg: Box::new(arg),
        }
    }

    /// Whether `y` occurs in the expression.
    pub fn depends_on_y(&self) -> bool {
        self.mentions(&Expr::Y)
    }

    /// Whether `t` occurs in the expression.
    pub fn depends_on_t(&self) -> bool {
        self.mentions(&Expr::T)
    }

    /// The highest derivative of the reference the expression uses (`Some(0)`
    /// for `yr`, `Some(2)` if `yr2` occurs), `None` if it uses none.
    pub fn reference_order(&self) -> Option<u8> {
        match self {
            Expr::Yr(k) => Some(*k),
            Expr::Num(_) | Expr::Y | Expr::T | Expr::Pi | Expr::Const { .. } => None,
            Expr::Neg(e) | Expr::Call { arg: e, .. } => e.reference_order(),
            Expr::Binary { lhs, rhs, .. } => lhs.reference_order().max(rhs.reference_order()),
        }
    }

    fn mentions(&self, var: &Expr) -> bool {
        match self {
            Expr::Y | Expr::T | Expr::Yr(_) => self == var,
            Expr::Num(_) | Expr::Pi | Expr::Const { .. } => false,
            Expr::Neg(e) | Expr::Call { arg: e, .. } => e.mentions(var),
            Expr::Binary { lhs, rhs, .. } => lhs.mentions(var) || rhs.mentions(var),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::parse;
    use super::*;
    use std::collections::BTreeMap;

    fn consts() -> BTreeMap<String, f64> {
        [("P".to_string(), 1.5), ("w".to_string(), 2.0)].into()
    }

    #[test]
    fn dependence() {
        let e = parse("sin(w*t) + P", &consts()).unwrap();
        assert!(e.depends_on_t() && !e.depends_on_y());
        let k = parse("2*pi + P^2", &consts()).unwrap();
        assert!(!k.depends_on_t() && !k.depends_on_y());
        let y = parse("-(y)", &consts()).unwrap();
        assert!(y.depends_on_y() && !y.depends_on_t());
        assert_eq!(y.reference_order(), None);
        let r = parse("tanh(yr1/w) + yr*yr2 - yr", &consts()).unwrap();
        assert!(!r.depends_on_y() && !r.depends_on_t());
        assert_eq!(r.reference_order(), Some(2));
        assert_eq!(
            parse("sin(yr)", &consts()).unwrap().reference_order(),
            Some(0)
        );
    }

    #[test]
    fn functions_by_name() {
        for f in Func::ALL {
            assert_eq!(Func::from_name(f.name()), Some(f));
        }
        assert_eq!(Func::from_name("Sin"), None);
        assert_eq!(Func::from_name("log"), None);
    }

    #[test]
    fn constructors_build_the_parsed_tree() {
        let built = Expr::binary(
            BinOp::Sub,
            Expr::call(Func::Sin, Expr::Y),
            Expr::negate(Expr::binary(BinOp::Pow, Expr::T, Expr::Num(2.0))),
        );
        assert_eq!(parse("sin(y) - -t^2", &consts()).unwrap(), built);
        assert_eq!(BinOp::Pow.symbol(), "^");
    }
}
