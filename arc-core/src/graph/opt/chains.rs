//! Shared pairs in sums and products: every maximal chain of additions (or of
//! multiplications) whose intermediate results have no other use is read as
//! one list of terms (of factors), and the pair of terms that occurs in the
//! most chains is computed once and substituted, greedily, while a pair
//! occurs in two chains or more — the classic greedy extraction of common
//! subexpressions from multi-operand sums and products. `Σ w φ²` of step 1 and
//! `Σ φ²` of step 2 then share their common part, and `(x·b⁻¹)·b⁻¹` and
//! `(y·b⁻¹)·b⁻¹` share `b⁻² = b⁻¹·b⁻¹`.
//!
//! Sums keep their terms' signs: a pair `x + y` serves `… + x + y` and
//! `… − x − y`, a pair `x − y` serves `… + x − y` and `… − x + y`. Chains of
//! more than [`MAX_CHAIN`] terms take no part (their pairs would cost
//! quadratic time); they are printed as they are.
//!
//! **Rounding.** Reassociated sums and products: a few ulps of the terms'
//! magnitudes, as the traced program's own order has.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap, HashSet};

use super::build::{mapped, Builder};
use crate::graph::{Binary, Instr, Operand, Program};

/// Longest chain whose pairs are counted.
const MAX_CHAIN: usize = 64;

/// A term: an operand of the program, or a pair extracted here (`Virtual(k)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Term {
    Input(usize),
    Const(u64),
    Temp(usize),
    Virtual(usize),
}

fn term(o: Operand) -> Term {
    match o {
        Operand::Input(k) => Term::Input(k),
        Operand::Const(v) => Term::Const(v.to_bits()),
        Operand::Temp(k) => Term::Temp(k),
    }
}

/// Which chains an instruction belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Kind {
    Sum,
    Product,
}

fn kind(ins: &Instr) -> Option<Kind> {
    match ins {
        Instr::Binary(Binary::Add | Binary::Sub, ..) => Some(Kind::Sum),
        Instr::Binary(Binary::Mul, ..) => Some(Kind::Product),
        _ => None,
    }
}

/// A pair: `a + b` / `a · b` (`a ≤ b`), or `a − b`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Pair {
    Plus(Term, Term),
    Minus(Term, Term),
    Times(Term, Term),
}

/// One chain: its root instruction and its signed terms (`true`: added).
struct Chain {
    kind: Kind,
    terms: Vec<(bool, Term)>,
}

/// The pairs of `terms` (each once) with what replaces it: the sign of the
/// new term given the signs of the pair's two.
fn pairs(kind: Kind, terms: &[(bool, Term)]) -> HashSet<Pair> {
    let mut out = HashSet::new();
    if terms.len() > MAX_CHAIN {
        return out;
    }
    for i in 0..terms.len() {
        for j in i + 1..terms.len() {
            out.insert(pair_of(kind, terms[i], terms[j]));
        }
    }
    out
}

fn pair_of(kind: Kind, (sa, a): (bool, Term), (sb, b): (bool, Term)) -> Pair {
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    match kind {
        Kind::Product => Pair::Times(lo, hi),
        Kind::Sum if sa == sb => Pair::Plus(lo, hi),
        // a − b with a the added one.
        Kind::Sum if sa => Pair::Minus(a, b),
        Kind::Sum => Pair::Minus(b, a),
    }
}

/// Replace one occurrence of `p` in `terms` by `v`; whether it occurred.
fn substitute(kind: Kind, terms: &mut Vec<(bool, Term)>, p: Pair, v: Term) -> bool {
    for i in 0..terms.len() {
        for j in i + 1..terms.len() {
            if pair_of(kind, terms[i], terms[j]) != p {
                continue;
            }
            // The new term's sign: + for a product and for a difference
            // `a − b`; a sum pair keeps its terms' common sign
            // (`pair_of` names the added term first in a difference).
            let sign = match p {
                Pair::Plus(..) => terms[i].0,
                Pair::Times(..) | Pair::Minus(..) => true,
            };
            terms.remove(j);
            terms[i] = (sign, v);
            return true;
        }
    }
    false
}

/// Rewrite `program` with shared pairs (see the module docs).
pub(crate) fn share_pairs(program: &Program) -> Program {
    let n = program.instrs.len();
    let mut uses = vec![0usize; n];
    let mut user = vec![usize::MAX; n];
    for (k, ins) in program.instrs.iter().enumerate() {
        let ops = match *ins {
            Instr::Unary(_, a) => [Some(a), None],
            Instr::Binary(_, a, b) => [Some(a), Some(b)],
        };
        for o in ops.into_iter().flatten() {
            if let Operand::Temp(t) = o {
                uses[t] += 1;
                user[t] = k;
            }
        }
    }
    for o in &program.outputs {
        if let Operand::Temp(t) = *o {
            uses[t] += 1;
            user[t] = usize::MAX;
        }
    }
    // Absorbed: used once, by an instruction of the same kind.
    let absorbed: Vec<bool> = (0..n)
        .map(|k| {
            let kk = kind(&program.instrs[k]);
            kk.is_some()
                && uses[k] == 1
                && user[k] != usize::MAX
                && kind(&program.instrs[user[k]]) == kk
        })
        .collect();
    let mut chains: Vec<Chain> = Vec::new();
    let mut chain_of = vec![usize::MAX; n];
    for k in 0..n {
        let Some(kd) = kind(&program.instrs[k]) else {
            continue;
        };
        if absorbed[k] {
            continue;
        }
        let mut terms = Vec::new();
        flatten(program, &absorbed, k, true, &mut terms);
        chain_of[k] = chains.len();
        chains.push(Chain { kind: kd, terms });
    }

    // Greedy extraction.
    let mut count: HashMap<Pair, usize> = HashMap::new();
    let mut holders: HashMap<Pair, Vec<usize>> = HashMap::new();
    for (c, ch) in chains.iter().enumerate() {
        for p in pairs(ch.kind, &ch.terms) {
            *count.entry(p).or_default() += 1;
            holders.entry(p).or_default().push(c);
        }
    }
    let mut heap: BinaryHeap<(usize, Reverse<Pair>)> = count
        .iter()
        .filter(|(_, &c)| c >= 2)
        .map(|(&p, &c)| (c, Reverse(p)))
        .collect();
    let mut virtuals: Vec<Pair> = Vec::new();
    while let Some((c, Reverse(p))) = heap.pop() {
        if count.get(&p).copied().unwrap_or(0) != c || c < 2 {
            continue;
        }
        let v = Term::Virtual(virtuals.len());
        virtuals.push(p);
        let kd = if matches!(p, Pair::Times(..)) {
            Kind::Product
        } else {
            Kind::Sum
        };
        let list = holders.remove(&p).unwrap_or_default();
        for ch in list {
            let before = pairs(kd, &chains[ch].terms);
            if !before.contains(&p) {
                continue;
            }
            substitute(kd, &mut chains[ch].terms, p, v);
            let after = pairs(kd, &chains[ch].terms);
            for q in before.difference(&after) {
                if let Some(c) = count.get_mut(q) {
                    *c -= 1;
                    if *c >= 2 {
                        heap.push((*c, Reverse(*q)));
                    }
                }
            }
            for q in after.difference(&before) {
                let c = count.entry(*q).or_default();
                *c += 1;
                holders.entry(*q).or_default().push(ch);
                if *c >= 2 {
                    heap.push((*c, Reverse(*q)));
                }
            }
        }
        count.remove(&p);
    }

    // Emission, in program order.
    let mut b = Builder::new(usize::MAX);
    let mut map: Vec<Operand> = vec![Operand::Const(0.0); n];
    let mut made: Vec<Option<Operand>> = vec![None; virtuals.len()];
    for (k, ins) in program.instrs.iter().enumerate() {
        if absorbed[k] {
            continue;
        }
        map[k] = if chain_of[k] != usize::MAX {
            let ch = &chains[chain_of[k]];
            let mut acc: Option<(bool, Operand)> = None;
            for &(sign, t) in &ch.terms {
                let o = emit_term(&mut b, t, &virtuals, &mut made, &map);
                acc = Some(match (acc, ch.kind) {
                    (None, _) => (sign, o),
                    (Some((_, a)), Kind::Product) => (true, b.binary(Binary::Mul, a, o)),
                    (Some((true, a)), Kind::Sum) if sign => (true, b.binary(Binary::Add, a, o)),
                    (Some((true, a)), Kind::Sum) => (true, b.binary(Binary::Sub, a, o)),
                    (Some((false, a)), Kind::Sum) if sign => (true, b.binary(Binary::Sub, o, a)),
                    (Some((false, a)), Kind::Sum) => (false, b.binary(Binary::Add, a, o)),
                });
            }
            match acc {
                Some((true, o)) => o,
                Some((false, o)) => b.unary(crate::graph::Unary::Neg, o),
                None => Operand::Const(0.0),
            }
        } else {
            b.copy(*ins, &map)
        };
    }
    let outputs: Vec<Operand> = program.outputs.iter().map(|&o| mapped(o, &map)).collect();
    b.finish(program.inputs, &outputs)
}

/// The terms of the chain rooted at `k` (added when `sign`).
fn flatten(
    program: &Program,
    absorbed: &[bool],
    k: usize,
    sign: bool,
    out: &mut Vec<(bool, Term)>,
) {
    let Instr::Binary(op, a, b) = program.instrs[k] else {
        unreachable!("chains hold binary instructions")
    };
    let sb = if op == Binary::Sub { !sign } else { sign };
    for (o, s) in [(a, sign), (b, sb)] {
        match o {
            Operand::Temp(t) if absorbed[t] => flatten(program, absorbed, t, s, out),
            o => out.push((s, term(o))),
        }
    }
}

/// A term as an operand of the new program (a pair built on first use).
fn emit_term(
    b: &mut Builder,
    t: Term,
    virtuals: &[Pair],
    made: &mut Vec<Option<Operand>>,
    map: &[Operand],
) -> Operand {
    match t {
        Term::Input(k) => Operand::Input(k),
        Term::Const(bits) => Operand::Const(f64::from_bits(bits)),
        Term::Temp(k) => map[k],
        Term::Virtual(v) => {
            if let Some(o) = made[v] {
                return o;
            }
            let (op, x, y) = match virtuals[v] {
                Pair::Plus(x, y) => (Binary::Add, x, y),
                Pair::Minus(x, y) => (Binary::Sub, x, y),
                Pair::Times(x, y) => (Binary::Mul, x, y),
            };
            let x = emit_term(b, x, virtuals, made, map);
            let y = emit_term(b, y, virtuals, made, map);
            let o = b.binary(op, x, y);
            made[v] = Some(o);
            o
        }
    }
}
