//! [`Sym`]: the symbolic scalar. A value is either a plain constant (not yet
//! in any graph) or a node of a [`Graph`]; operations on constants fold,
//! everything else is interned with the simplifications of the module docs.

use core::fmt;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use super::{Binary, Graph, Id, Node, Unary};
use crate::{powi_by_squaring, Scalar};

/// A symbolic scalar recording into a [`Graph`].
#[derive(Clone, Copy)]
pub enum Sym<'g> {
    /// A constant.
    Const(f64),
    /// A node of the graph.
    Node(&'g Graph, Id),
}

impl fmt::Debug for Sym<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Sym::Const(v) => write!(f, "Const({v:e})"),
            Sym::Node(_, id) => write!(f, "Node({})", id.0),
        }
    }
}

impl<'g> Sym<'g> {
    /// The constant value, if this is a constant.
    pub fn as_const(self) -> Option<f64> {
        match self {
            Sym::Const(v) => Some(v),
            Sym::Node(..) => None,
        }
    }

    fn id_in(self, g: &'g Graph) -> Id {
        match self {
            Sym::Const(v) => g.constant(v),
            Sym::Node(_, id) => id,
        }
    }

    fn unary(self, op: Unary) -> Self {
        match self {
            Sym::Const(v) => Sym::Const(op.apply(v)),
            Sym::Node(g, id) => {
                g.count_request();
                if op == Unary::Neg {
                    if let Node::Unary(Unary::Neg, inner) = g.node(id) {
                        return Sym::Node(g, inner);
                    }
                }
                Sym::Node(g, g.intern(Node::Unary(op, id)))
            }
        }
    }

    // The guards spell out `c == 0.0` (true for ±0) instead of float patterns.
    #[allow(clippy::redundant_guards)]
    fn binary(op: Binary, a: Self, b: Self) -> Self {
        let g = match (a, b) {
            (Sym::Const(x), Sym::Const(y)) => return Sym::Const(op.apply(x, y)),
            (Sym::Node(g, _), _) | (_, Sym::Node(g, _)) => g,
        };
        g.count_request();
        // Exact simplifications (see the module docs).
        match (op, a.as_const(), b.as_const()) {
            (Binary::Add, _, Some(c)) | (Binary::Sub, _, Some(c)) if c == 0.0 => return a,
            (Binary::Add, Some(c), _) if c == 0.0 => return b,
            (Binary::Sub, Some(c), _) if c == 0.0 => return -b,
            (Binary::Mul, _, Some(c)) | (Binary::Div, _, Some(c)) if c == 1.0 => return a,
            (Binary::Mul, Some(c), _) if c == 1.0 => return b,
            (Binary::Mul, _, Some(c)) if c == -1.0 => return -a,
            (Binary::Mul, Some(c), _) if c == -1.0 => return -b,
            (Binary::Mul, _, Some(c)) | (Binary::Mul, Some(c), _) if c == 0.0 => {
                return Sym::Const(0.0)
            }
            _ => {}
        }
        let (mut x, mut y) = (a.id_in(g), b.id_in(g));
        if op.commutes() && y < x {
            core::mem::swap(&mut x, &mut y);
        }
        Sym::Node(g, g.intern(Node::Binary(op, x, y)))
    }
}

macro_rules! binary_ops {
    ($($tr:ident $f:ident $atr:ident $af:ident $op:ident;)*) => {$(
        impl<'g> $tr for Sym<'g> {
            type Output = Self;
            fn $f(self, rhs: Self) -> Self {
                Sym::binary(Binary::$op, self, rhs)
            }
        }
        impl<'g> $atr for Sym<'g> {
            fn $af(&mut self, rhs: Self) {
                *self = Sym::binary(Binary::$op, *self, rhs);
            }
        }
    )*};
}

binary_ops! {
    Add add AddAssign add_assign Add;
    Sub sub SubAssign sub_assign Sub;
    Mul mul MulAssign mul_assign Mul;
}

// Div has no DivAssign in the trait's requirements.
impl<'g> Div for Sym<'g> {
    type Output = Self;
    fn div(self, rhs: Self) -> Self {
        Sym::binary(Binary::Div, self, rhs)
    }
}

impl<'g> Neg for Sym<'g> {
    type Output = Self;
    fn neg(self) -> Self {
        self.unary(Unary::Neg)
    }
}

impl<'g> Scalar for Sym<'g> {
    type Real = Sym<'g>;
    fn from_real(r: Self) -> Self {
        r
    }
    fn scale_real(self, r: Self) -> Self {
        self * r
    }
    fn from_f64(v: f64) -> Self {
        Sym::Const(v)
    }
    fn scale(self, c: f64) -> Self {
        self * Sym::Const(c)
    }
    fn add_f64(self, c: f64) -> Self {
        self + Sym::Const(c)
    }
    fn sin(self) -> Self {
        self.unary(Unary::Sin)
    }
    fn cos(self) -> Self {
        self.unary(Unary::Cos)
    }
    fn tan(self) -> Self {
        self.unary(Unary::Tan)
    }
    fn exp(self) -> Self {
        self.unary(Unary::Exp)
    }
    fn ln(self) -> Self {
        self.unary(Unary::Ln)
    }
    fn sqrt(self) -> Self {
        self.unary(Unary::Sqrt)
    }
    fn tanh(self) -> Self {
        self.unary(Unary::Tanh)
    }
    fn atan(self) -> Self {
        self.unary(Unary::Atan)
    }
    fn powi(self, k: i32) -> Self {
        // The same sequence of products as the runtime's f64 powi.
        powi_by_squaring(self, k)
    }
}
