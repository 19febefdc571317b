//! Harmonics of one angle from one `sincos`: when a program takes sines and
//! cosines of several integer multiples `k·x` of the same angle (a cogging
//! basis `cos(2πy/P)`, `sin(6πy/P)` …), it computes `cos x` and `sin x` once
//! and every multiple by Chebyshev's recurrence
//!
//! ```text
//! cos kx = 2 cos x · cos (k−1)x − cos (k−2)x,
//! sin kx = 2 cos x · sin (k−1)x − sin (k−2)x      (cos 0 = 1, sin 0 = 0),
//! ```
//!
//! two operations per multiple instead of one call of `sin`/`cos` each (a
//! `sincos` is 100–140 instructions in glibc and the `libm` crate).
//!
//! An argument is read as `s · r` (the form the factoring pass leaves: `r`,
//! `−r` or `s * r`); arguments with the same `r` whose scales are integer
//! multiples `k = s/s₀` (within 10⁻¹² relative, `k ≤ 16`) of the smallest
//! `|s₀|` share the fundamental `x = s₀·r`; `sin(−x) = −sin x`, `cos(−x) = cos x`.
//!
//! **Rounding.** `k·(s₀r)` differs from the traced `s_k·r` by rounding (a few
//! ulps of the argument), and the recurrence adds a few ulps per step: the
//! results differ from the library's `sin`/`cos` of the traced argument by
//! about `(|x| + k²)·2⁻⁵²` absolutely — far inside 10⁻¹² for the angles of a
//! basis (|x| up to 10⁴).

use std::collections::HashMap;

use super::build::{mapped, Builder};
use crate::graph::{Binary, Instr, Operand, Program, Unary};

/// The highest multiple the recurrence builds.
const MAX_MULTIPLE: usize = 16;

/// `(s, r)` with the argument `a = s · r` as the factoring pass writes it.
fn split(program: &Program, a: Operand) -> (f64, Operand) {
    if let Operand::Temp(t) = a {
        match program.instrs[t] {
            Instr::Unary(Unary::Neg, r) => return (-1.0, r),
            Instr::Binary(Binary::Mul, Operand::Const(s), r)
            | Instr::Binary(Binary::Mul, r, Operand::Const(s))
                if !matches!(r, Operand::Const(_)) =>
            {
                return (s, r)
            }
            _ => {}
        }
    }
    (1.0, a)
}

/// One group: the angles `s · r` of one `r`.
struct Group {
    /// The fundamental's scale `s₀ > 0`.
    s0: f64,
    /// The base `r`.
    r: Operand,
    /// The highest multiple used.
    max_k: usize,
}

/// Where each trigonometric instruction of a rewritten group goes: (group,
/// multiple k, sign, is_sin).
type Member = (usize, usize, f64, bool);

/// Rewrite the harmonics of `program` (see the module docs).
pub(crate) fn share_harmonics(program: &Program) -> Program {
    let (members, groups) = find(program);
    if groups.is_empty() {
        return program.clone();
    }
    let mut b = Builder::new(usize::MAX);
    let mut map: Vec<Operand> = Vec::with_capacity(program.instrs.len());
    // Per group: [cos kx, sin kx] for k = 0..=max_k, once built.
    let mut built: Vec<Option<Vec<[Operand; 2]>>> = groups.iter().map(|_| None).collect();
    for (k, ins) in program.instrs.iter().enumerate() {
        let o = match (members[k], *ins) {
            (Some((g, mult, sign, is_sin)), _) => {
                let table = built[g].get_or_insert_with(|| {
                    let grp = &groups[g];
                    let r = mapped(grp.r, &map);
                    multiples(&mut b, grp.s0, r, grp.max_k)
                });
                let v = table[mult][usize::from(is_sin)];
                if sign < 0.0 {
                    b.unary(Unary::Neg, v)
                } else {
                    v
                }
            }
            (None, ins) => b.copy(ins, &map),
        };
        map.push(o);
    }
    let outputs: Vec<Operand> = program.outputs.iter().map(|&o| mapped(o, &map)).collect();
    b.finish(program.inputs, &outputs)
}

/// `[cos kx, sin kx]` for `k = 0..=max_k`, `x = s0 · r`.
fn multiples(b: &mut Builder, s0: f64, r: Operand, max_k: usize) -> Vec<[Operand; 2]> {
    let x = if s0 == 1.0 {
        r
    } else {
        b.binary(Binary::Mul, Operand::Const(s0), r)
    };
    let c = b.unary(Unary::Cos, x);
    let s = b.unary(Unary::Sin, x);
    let mut t = vec![[Operand::Const(1.0), Operand::Const(0.0)], [c, s]];
    if max_k >= 2 {
        let two_c = b.binary(Binary::Add, c, c);
        for k in 2..=max_k {
            let next = [0, 1].map(|i| {
                let p = b.binary(Binary::Mul, two_c, t[k - 1][i]);
                b.binary(Binary::Sub, p, t[k - 2][i])
            });
            t.push(next);
        }
    }
    t
}

/// A trigonometric instruction: (index, |s|, sign of s, is_sin, its operand).
type Trig = (usize, f64, f64, bool, Operand);

/// For each instruction its place in a group worth rewriting, if any, and the groups.
fn find(program: &Program) -> (Vec<Option<Member>>, Vec<Group>) {
    let n = program.instrs.len();
    // Trigonometric instructions by base: (index, |s|, sign of s, is_sin).
    let mut by_base: HashMap<(u8, usize), Vec<Trig>> = HashMap::new();
    for (k, ins) in program.instrs.iter().enumerate() {
        let Instr::Unary(op @ (Unary::Sin | Unary::Cos), a) = *ins else {
            continue;
        };
        let (s, r) = split(program, a);
        let base = match r {
            Operand::Input(i) => (0u8, i),
            Operand::Temp(t) => (1, t),
            Operand::Const(_) => continue,
        };
        by_base
            .entry(base)
            .or_default()
            .push((k, s.abs(), s.signum(), op == Unary::Sin, r));
    }
    let mut members = vec![None; n];
    let mut groups = Vec::new();
    let mut bases: Vec<_> = by_base.into_iter().collect();
    bases.sort_by_key(|(b, _)| *b);
    for (_, list) in bases {
        let s0 = list.iter().map(|e| e.1).fold(f64::INFINITY, f64::min);
        let mults: Option<Vec<usize>> = list
            .iter()
            .map(|e| {
                let k = e.1 / s0;
                let kr = k.round();
                ((k - kr).abs() <= 1e-12 * kr && kr as usize <= MAX_MULTIPLE).then_some(kr as usize)
            })
            .collect();
        let Some(mults) = mults else { continue };
        // Worth it only with two distinct angles (one pair is one sincos anyway).
        if !mults.iter().any(|&k| k != mults[0]) {
            continue;
        }
        for (e, &k) in list.iter().zip(&mults) {
            let sign = if e.3 { e.2 } else { 1.0 };
            members[e.0] = Some((groups.len(), k, sign, e.3));
        }
        groups.push(Group {
            s0,
            r: list[0].4,
            max_k: mults.iter().copied().max().unwrap_or(1),
        });
    }
    (members, groups)
}
