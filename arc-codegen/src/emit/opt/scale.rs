//! Constant factors carried, not computed: every value of the program is
//! rewritten as `s · r`, a constant scale `s` times a computed value `r`, and
//! the scale is folded into whatever uses it.
//!
//! The recursion's derivative lanes are full of constant factors — `−x`,
//! `x + x` (the 2 of `d(x²) = 2x dx`), `c · x` for a gain `c`, chains such as
//! `0.1 · (50 · (7312.25 · x))`, a division by the pitch `P` — each one an
//! instruction in the traced program. Here
//!
//! - `−(s·r) = (−s)·r`, `c·(s·r) = (cs)·r`, `(s·r)/c = (s/c)·r`: no instruction;
//! - `(s₁·r₁)·(s₂·r₂) = (s₁s₂)·(r₁r₂)`, `(s₁·r₁)/(s₂·r₂) = (s₁/s₂)·(r₁/r₂)`;
//! - `s₁·r + s₂·r = (s₁ + s₂)·r` (like terms; `x + x = 2·x`), and otherwise
//!   `s₁·r₁ + s₂·r₂ = s₁·(r₁ + (s₂/s₁)·r₂)` (`s₁·(r₁ ± r₂)` when `s₂ = ±s₁`);
//! - `s·r + c = s·(r + c/s)`;
//! - a function argument and an output are materialised as `s·r` (one
//!   product, shared by every use; none when `s = 1`, a negation when `s = −1`).
//!
//! **Rounding.** The scales are products and quotients of the program's
//! constants, rounded once each, and the rewrites reassociate constant
//! factors: each rewritten operation carries a few ulps of error relative to
//! the magnitudes of its terms, the same order as the rounding of the traced
//! program itself. A scale outside `[2⁻⁵⁰⁰, 2⁵⁰⁰]` (or a zero sum of scales of
//! unlike terms' factors) is not formed: the operation is then written as
//! traced, on materialised operands, so no rewrite can overflow or underflow
//! where the traced program does not.

use super::build::Builder;
use crate::graph::{Binary, Instr, Operand, Program, Unary};

/// A value `s · r` (`r` not a constant), or a constant.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Val {
    /// A constant.
    C(f64),
    /// `s · r`.
    S(f64, Operand),
}

/// Scales this pass forms: far from overflow and underflow whatever they multiply.
fn usable(s: f64) -> bool {
    const LO: f64 = 3.054936363499605e-151; // 2^-500
    const HI: f64 = 3.273390607896142e150; // 2^500
    s.is_finite() && (LO..=HI).contains(&s.abs())
}

/// Rewrite `program` with its constant factors folded (see the module docs).
pub(crate) fn fold_scales(program: &Program) -> Program {
    let mut b = Builder::new();
    let mut vals: Vec<Val> = Vec::with_capacity(program.instrs.len());
    let val = |o: Operand, vals: &[Val]| match o {
        Operand::Const(c) => Val::C(c),
        Operand::Input(_) => Val::S(1.0, o),
        Operand::Temp(k) => vals[k],
    };
    for ins in &program.instrs {
        let v = match *ins {
            Instr::Unary(Unary::Neg, a) => match val(a, &vals) {
                Val::C(c) => Val::C(-c),
                Val::S(s, r) => Val::S(-s, r),
            },
            Instr::Unary(op, a) => {
                let a = materialise(&mut b, val(a, &vals));
                lift(b.unary(op, a))
            }
            Instr::Binary(op, x, y) => binary(&mut b, op, val(x, &vals), val(y, &vals)),
        };
        vals.push(v);
    }
    let outputs: Vec<Operand> = program
        .outputs
        .iter()
        .map(|&o| materialise(&mut b, val(o, &vals)))
        .collect();
    b.finish(program.inputs, &outputs)
}

/// An operand as a value.
fn lift(o: Operand) -> Val {
    match o {
        Operand::Const(c) => Val::C(c),
        o => Val::S(1.0, o),
    }
}

/// `s · r` as an operand: `r`, `−r` or `s * r`.
fn materialise(b: &mut Builder, v: Val) -> Operand {
    match v {
        Val::C(c) => Operand::Const(c),
        Val::S(s, r) if s == 1.0 => r,
        Val::S(s, r) if s == -1.0 => b.unary(Unary::Neg, r),
        Val::S(s, r) => b.binary(Binary::Mul, Operand::Const(s), r),
    }
}

/// `x op y` on values.
fn binary(b: &mut Builder, op: Binary, x: Val, y: Val) -> Val {
    use Val::{C, S};
    let traced = |b: &mut Builder, x: Val, y: Val| {
        let (x, y) = (materialise(b, x), materialise(b, y));
        lift(b.binary(op, x, y))
    };
    let scaled = |s: f64, r: Operand| if usable(s) { Some(S(s, r)) } else { None };
    let out = match (op, x, y) {
        (_, C(p), C(q)) => Some(C(op.apply(p, q))),
        (Binary::Mul, C(c), S(s, r)) | (Binary::Mul, S(s, r), C(c)) => {
            if c == 0.0 {
                // The tracer's `x · 0 = 0`.
                Some(C(0.0))
            } else {
                scaled(c * s, r)
            }
        }
        (Binary::Div, S(s, r), C(c)) => scaled(s / c, r),
        (Binary::Div, C(c), S(s, r)) => {
            let inv = b.binary(Binary::Div, Operand::Const(1.0), r);
            if c == 0.0 {
                None
            } else {
                scaled(c / s, inv)
            }
        }
        (Binary::Mul, S(s1, r1), S(s2, r2)) => {
            let r = b.binary(Binary::Mul, r1, r2);
            scaled(s1 * s2, r)
        }
        (Binary::Div, S(s1, r1), S(s2, r2)) => {
            let r = b.binary(Binary::Div, r1, r2);
            scaled(s1 / s2, r)
        }
        (Binary::Add | Binary::Sub, _, _) => {
            let y = if op == Binary::Sub { neg(y) } else { y };
            sum(b, x, y)
        }
    };
    out.unwrap_or_else(|| traced(b, x, y))
}

fn neg(v: Val) -> Val {
    match v {
        Val::C(c) => Val::C(-c),
        Val::S(s, r) => Val::S(-s, r),
    }
}

/// `x + y`, or `None` when a scale it would form is not usable.
fn sum(b: &mut Builder, x: Val, y: Val) -> Option<Val> {
    use Val::{C, S};
    match (x, y) {
        (C(p), C(q)) => Some(C(p + q)),
        (S(s, r), C(c)) | (C(c), S(s, r)) => {
            if c == 0.0 {
                return Some(S(s, r));
            }
            let k = c / s;
            usable(k).then(|| S(s, b.binary(Binary::Add, r, Operand::Const(k))))
        }
        (S(s1, r1), S(s2, r2)) if r1 == r2 => {
            let s = s1 + s2;
            if s == 0.0 {
                // s₁·r − s₁·r: exactly 0 for a finite r.
                Some(C(0.0))
            } else {
                usable(s).then_some(S(s, r1))
            }
        }
        (S(s1, r1), S(s2, r2)) => {
            if s1 == s2 {
                return Some(S(s1, b.binary(Binary::Add, r1, r2)));
            }
            if s1 == -s2 {
                return Some(S(s1, b.binary(Binary::Sub, r1, r2)));
            }
            // Factor out the scale whose partner's product already exists,
            // else the first operand's.
            let k12 = s2 / s1;
            let k21 = s1 / s2;
            let exists = |b: &Builder, k: f64, r: Operand| {
                b.find_binary(Binary::Mul, Operand::Const(k), r).is_some()
            };
            let (s, big, small, k) = if !exists(b, k12, r2) && exists(b, k21, r1) {
                (s2, r2, r1, k21)
            } else {
                (s1, r1, r2, k12)
            };
            if !usable(k) {
                return None;
            }
            let m = materialise(b, S(k, small));
            Some(S(s, b.binary(Binary::Add, big, m)))
        }
    }
}
