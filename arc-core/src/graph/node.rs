//! The nodes of the expression graph: inputs, constants and the operations of
//! [`crate::Scalar`].

/// A node's index in its [`super::Graph`] (creation order, hence topological:
/// a node's operands always have smaller indices).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(pub u32);

/// A one-operand operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Unary {
    /// `−x`.
    Neg,
    /// `sin x`.
    Sin,
    /// `cos x`.
    Cos,
    /// `tan x`.
    Tan,
    /// `eˣ`.
    Exp,
    /// `ln x`.
    Ln,
    /// `√x`.
    Sqrt,
    /// `tanh x`.
    Tanh,
    /// `atan x`.
    Atan,
}

impl Unary {
    /// The operation on `f64`, exactly as the runtime controller computes it
    /// (through [`crate::Scalar`], i.e. `libm`).
    pub fn apply(self, x: f64) -> f64 {
        use crate::Scalar;
        match self {
            Unary::Neg => -x,
            Unary::Sin => Scalar::sin(x),
            Unary::Cos => Scalar::cos(x),
            Unary::Tan => Scalar::tan(x),
            Unary::Exp => Scalar::exp(x),
            Unary::Ln => Scalar::ln(x),
            Unary::Sqrt => Scalar::sqrt(x),
            Unary::Tanh => Scalar::tanh(x),
            Unary::Atan => Scalar::atan(x),
        }
    }

    /// The C99 `<math.h>` / Rust `libm` function name (`None` for `Neg`).
    pub fn function(self) -> Option<&'static str> {
        Some(match self {
            Unary::Neg => return None,
            Unary::Sin => "sin",
            Unary::Cos => "cos",
            Unary::Tan => "tan",
            Unary::Exp => "exp",
            Unary::Ln => "log",
            Unary::Sqrt => "sqrt",
            Unary::Tanh => "tanh",
            Unary::Atan => "atan",
        })
    }
}

/// A two-operand operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Binary {
    /// `a + b`.
    Add,
    /// `a − b`.
    Sub,
    /// `a · b`.
    Mul,
    /// `a / b`.
    Div,
}

impl Binary {
    /// The operation on `f64`.
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Binary::Add => a + b,
            Binary::Sub => a - b,
            Binary::Mul => a * b,
            Binary::Div => a / b,
        }
    }

    /// The infix operator.
    pub fn symbol(self) -> char {
        match self {
            Binary::Add => '+',
            Binary::Sub => '-',
            Binary::Mul => '*',
            Binary::Div => '/',
        }
    }

    /// Whether `a op b = b op a` exactly in IEEE arithmetic.
    pub fn commutes(self) -> bool {
        matches!(self, Binary::Add | Binary::Mul)
    }
}

/// A node. Constants are keyed by their bit pattern, so `0.0` and `−0.0` are
/// different nodes and hash-consing never merges unequal values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// Input slot `k` of the flat input vector.
    Input(u32),
    /// A constant, as `f64::to_bits`.
    Const(u64),
    /// A one-operand operation.
    Unary(Unary, Id),
    /// A two-operand operation.
    Binary(Binary, Id, Id),
}
