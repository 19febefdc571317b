//! Sums of products, factored: the program is rewritten through a normal form
//! in which a value is a sum of monomials `c · f₁ f₂ … f_d` (a constant
//! coefficient times *atoms*: inputs, and values computed as a whole — a
//! quotient, a function, a sum needed in several places), then printed back
//! factored.
//!
//! The derivative lanes of the recursion are where this pays. Forward-mode
//! duals compute each lane of `α₁` separately, through the same chain rule:
//! lane `r` of `α₁ = α₁ₐ − κ₁ z₁` is `ℓ_r − (1/b_min)·z₁·(2ν·α₁ₐ·ℓ_r)`, five
//! instructions a lane in the traced program, with constant factors (`−x`,
//! `x + x`, gains) an instruction each. Here the two monomials share `ℓ_r`,
//! which factors out — `ℓ_r·(1 − c·z₁·α₁ₐ)` — and the bracket is the same
//! in every lane, so hash-consing computes it once: one product a lane, the
//! hand-derived closed form's `∂α₁/∂θ̂_r = −σ φ₁,r`.
//!
//! **The form.** A value used once is kept pending — its monomials flow into
//! its user (products of monomials multiply out; sums concatenate; a constant
//! factor, a negation or a division by a constant only changes coefficients).
//! A value used more than once, a function argument, a factor that is a sum,
//! and an output are *materialised* at that point: like terms combined;
//! then, while some atom divides two or more monomials, the one dividing most
//! is factored out (`a·x + a·y + z = a·(x + y) + z`, recursively, Horner
//! fashion); the rest summed grouped by coefficient (`s·(x + y) + t·z` is
//! `s·(x + y + (t/s)·z)`: one product per distinct coefficient); a monomial's
//! atoms multiplied in creation order, so common prefixes are shared. The
//! coefficient stays outside — a materialised value is `s · r` — until a
//! function, an output or a sum with other coefficients needs it.
//!
//! **Rounding.** The rewrites reassociate sums and products, distribute
//! products over sums and fold constant factors (`x/c` becomes `x·(1/c)`):
//! each rewritten operation carries a few ulps of error relative to the
//! magnitudes of its terms, the same order as the traced program's own
//! rounding. A coefficient outside `[2⁻⁵⁰⁰, 2⁵⁰⁰]` is never formed (the
//! operation is then written as traced), so no rewrite overflows or
//! underflows where the traced program does not. Like terms that cancel
//! exactly (`s·x − s·x`) give `0`, as the tracer's `x·0 = 0` does, whatever
//! `x` is.

use std::collections::HashMap;

use super::build::Builder;
use crate::graph::{Binary, Instr, Operand, Program, Unary};

/// Most atoms a pending monomial holds; a longer product is materialised.
const MAX_DEGREE: usize = 12;

/// `c · Π f` (the atoms sorted by [`rank`], repeats allowed; none: the constant `c`).
#[derive(Clone, Debug, PartialEq)]
struct Mono {
    c: f64,
    f: Vec<Operand>,
}

/// A sum of monomials (empty: 0).
type Poly = Vec<Mono>;

/// Coefficients this pass forms: far from overflow and underflow whatever they multiply.
fn usable(s: f64) -> bool {
    const LO: f64 = 3.054936363499605e-151; // 2^-500
    const HI: f64 = 3.273390607896142e150; // 2^500
    s.is_finite() && (LO..=HI).contains(&s.abs())
}

/// A total order of atoms: what depends on the tuning only first (so that a
/// monomial's tuning factors form a prefix of its product, which
/// hoisting then takes out of the law), then the other inputs, then the
/// temporaries in creation order.
type Rank = (u8, u8, usize);

fn rank(b: &Builder, o: &Operand) -> Rank {
    match *o {
        Operand::Input(k) if b.tuning_only(*o) => (0, 0, k),
        Operand::Temp(k) if b.tuning_only(*o) => (0, 1, k),
        Operand::Input(k) => (1, 0, k),
        Operand::Temp(k) => (2, 0, k),
        Operand::Const(_) => (3, 0, 0),
    }
}

fn constant(c: f64) -> Poly {
    if c == 0.0 {
        Vec::new()
    } else {
        vec![Mono { c, f: Vec::new() }]
    }
}

fn atom(s: f64, r: Operand) -> Poly {
    match r {
        Operand::Const(v) => constant(s * v),
        r => vec![Mono { c: s, f: vec![r] }],
    }
}

fn as_constant(p: &Poly) -> Option<f64> {
    match p.as_slice() {
        [] => Some(0.0),
        [m] if m.f.is_empty() => Some(m.c),
        _ => None,
    }
}

/// The rewriting state: the new program and how often each old value is used.
struct Rewriter {
    b: Builder,
    uses: Vec<usize>,
    /// Values read twice by the one instruction that uses them (`x·x`, `x + x`).
    twice: Vec<bool>,
}

/// Rewrite `program` through the factored normal form (see the module docs).
pub(crate) fn factor(program: &Program, first_tuning: usize) -> Program {
    let n = program.instrs.len();
    let mut uses = vec![0usize; n];
    let mut count = |o: Operand| {
        if let Operand::Temp(t) = o {
            uses[t] += 1;
        }
    };
    for ins in &program.instrs {
        match *ins {
            Instr::Unary(_, a) => count(a),
            Instr::Binary(_, a, b) => {
                count(a);
                count(b);
            }
        }
    }
    for &o in &program.outputs {
        count(o);
    }
    let mut rw = Rewriter {
        b: Builder::new(first_tuning),
        twice: vec![false; n],
        uses,
    };
    // `x·x` and `x + x` whose operand has no other use read it as a single
    // use: its monomials square (or double) instead of freezing it.
    for ins in &program.instrs {
        if let Instr::Binary(Binary::Mul | Binary::Add, Operand::Temp(a), Operand::Temp(b)) = *ins {
            if a == b && rw.uses[a] == 2 {
                rw.uses[a] = 1;
                rw.twice[a] = true;
            }
        }
    }
    let mut vals: Vec<Poly> = Vec::with_capacity(n);
    for (k, ins) in program.instrs.iter().enumerate() {
        let v = rw.instr(*ins, &mut vals);
        // A value used more than once is computed once, here.
        let v = if rw.uses[k] > 1 { rw.freeze(v) } else { v };
        vals.push(v);
    }
    let outputs: Vec<Operand> = program
        .outputs
        .iter()
        .map(|&o| {
            let p = rw.take(o, &mut vals);
            rw.full(p)
        })
        .collect();
    rw.b.finish(program.inputs, &outputs)
}

impl Rewriter {
    /// Operand `o` as a polynomial (a pending value is moved out: its one use is here).
    fn take(&mut self, o: Operand, vals: &mut [Poly]) -> Poly {
        match o {
            Operand::Const(c) => constant(c),
            Operand::Input(_) => atom(1.0, o),
            Operand::Temp(t) if self.uses[t] > 1 || self.twice[t] => vals[t].clone(),
            Operand::Temp(t) => std::mem::take(&mut vals[t]),
        }
    }

    /// Instruction `ins` on the polynomials of its operands.
    fn instr(&mut self, ins: Instr, vals: &mut [Poly]) -> Poly {
        match ins {
            Instr::Unary(Unary::Neg, a) => {
                let mut p = self.take(a, vals);
                for m in &mut p {
                    m.c = -m.c;
                }
                p
            }
            Instr::Unary(op, a) => {
                let p = self.take(a, vals);
                let a = self.full(p);
                atom(1.0, self.b.unary(op, a))
            }
            Instr::Binary(op, x, y) => {
                let (px, py) = (self.take(x, vals), self.take(y, vals));
                self.binary(op, px, py)
            }
        }
    }

    fn binary(&mut self, op: Binary, mut x: Poly, mut y: Poly) -> Poly {
        match op {
            Binary::Add => {
                x.append(&mut y);
                x
            }
            Binary::Sub => {
                for m in &mut y {
                    m.c = -m.c;
                }
                x.append(&mut y);
                x
            }
            Binary::Mul => self.product(x, y),
            Binary::Div => self.quotient(x, y),
        }
    }

    /// `x · y`: monomials multiply; a sum factor is materialised first.
    fn product(&mut self, x: Poly, y: Poly) -> Poly {
        match (as_constant(&x), as_constant(&y)) {
            (Some(a), Some(b)) => return constant(a * b),
            // The tracer's `x · 0 = 0`.
            (Some(c), _) | (_, Some(c)) if c == 0.0 => return Vec::new(),
            (Some(c), None) => return self.scaled(y, c),
            (None, Some(c)) => return self.scaled(x, c),
            (None, None) => {}
        }
        let mx = self.monomial(x);
        let my = self.monomial(y);
        let c = mx.c * my.c;
        if !usable(c) || mx.f.len() + my.f.len() > MAX_DEGREE {
            let a = self.full(vec![mx]);
            let b = self.full(vec![my]);
            return atom(1.0, self.b.binary(Binary::Mul, a, b));
        }
        let mut f = mx.f;
        f.extend(my.f);
        f.sort_by_key(|o| rank(&self.b, o));
        vec![Mono { c, f }]
    }

    /// `p · c` for a constant `c ≠ 0`.
    fn scaled(&mut self, mut p: Poly, c: f64) -> Poly {
        if p.iter().all(|m| usable(m.c * c)) {
            for m in &mut p {
                m.c *= c;
            }
            p
        } else {
            let a = self.full(p);
            atom(1.0, self.b.binary(Binary::Mul, a, Operand::Const(c)))
        }
    }

    /// `x / y`: by a constant, a coefficient; otherwise one quotient atom with
    /// the coefficients pulled out (`(s·r)/(t·q) = (s/t)·(r/q)`).
    fn quotient(&mut self, x: Poly, y: Poly) -> Poly {
        if let Some(d) = as_constant(&y) {
            return match as_constant(&x) {
                Some(a) => constant(a / d),
                None if d != 0.0 && usable(1.0 / d) => self.scaled(x, 1.0 / d),
                None => {
                    let a = self.full(x);
                    atom(1.0, self.b.binary(Binary::Div, a, Operand::Const(d)))
                }
            };
        }
        let (t, q) = self.materialise(y);
        let (s, r) = match as_constant(&x) {
            Some(a) => (a, Operand::Const(1.0)),
            None => self.materialise(x),
        };
        let c = s / t;
        if usable(c) {
            atom(c, self.b.binary(Binary::Div, r, q))
        } else {
            let a = self.scale_out(s, r);
            let b = self.scale_out(t, q);
            atom(1.0, self.b.binary(Binary::Div, a, b))
        }
    }

    /// `p` as one monomial: the atoms dividing every term stay factors, the
    /// rest is materialised into one atom (`a·x + a·y = a·(x + y)`).
    fn monomial(&mut self, p: Poly) -> Mono {
        let mut p = combine(p);
        if p.len() <= 1 {
            return p.pop().unwrap_or(Mono {
                c: 0.0,
                f: Vec::new(),
            });
        }
        let mut common = p[0].f.clone();
        for m in &p[1..] {
            common = intersect(&self.b, &common, &m.f);
        }
        for m in &mut p {
            m.f = difference(&self.b, &m.f, &common);
        }
        let (s, r) = self.materialise(p);
        match r {
            Operand::Const(v) => Mono {
                c: s * v,
                f: common,
            },
            r => {
                common.push(r);
                common.sort_by_key(|o| rank(&self.b, o));
                Mono { c: s, f: common }
            }
        }
    }

    /// `p` computed once: a sum is materialised with its common factors kept
    /// outside ([`Rewriter::monomial`]); a monomial stays one (every use
    /// multiplies the same atoms in the same order, so hash-consing computes
    /// the product once, and a use can see its factors).
    fn freeze(&mut self, p: Poly) -> Poly {
        if p.len() <= 1 {
            return p;
        }
        let m = self.monomial(p);
        if m.c == 0.0 {
            Vec::new()
        } else {
            vec![m]
        }
    }

    /// `p` as an operand holding its whole value.
    fn full(&mut self, p: Poly) -> Operand {
        let (s, r) = self.materialise(p);
        self.scale_out(s, r)
    }

    /// `s · r` as an operand: `r`, `−r` or `s * r`.
    fn scale_out(&mut self, s: f64, r: Operand) -> Operand {
        match r {
            Operand::Const(v) => Operand::Const(s * v),
            _ if s == 1.0 => r,
            _ if s == -1.0 => self.b.unary(Unary::Neg, r),
            _ => self.b.binary(Binary::Mul, Operand::Const(s), r),
        }
    }

    /// `p` computed as `s · r` (`r` an operand, possibly a constant with `s = 1`).
    fn materialise(&mut self, p: Poly) -> (f64, Operand) {
        let mut p = combine(p);
        match p.len() {
            0 => return (1.0, Operand::Const(0.0)),
            1 => {
                let m = p.pop().expect("one monomial");
                if m.f.is_empty() {
                    return (1.0, Operand::Const(m.c));
                }
                let r = self.multiply(&m.f);
                return (m.c, r);
            }
            _ => {}
        }
        // The atom dividing the most monomials (two at least) factors out.
        let mut counts: HashMap<Rank, (usize, Operand)> = HashMap::new();
        for m in &p {
            let mut seen: Vec<Rank> = Vec::new();
            for a in &m.f {
                let k = rank(&self.b, a);
                if !seen.contains(&k) {
                    seen.push(k);
                    counts.entry(k).or_insert((0, *a)).0 += 1;
                }
            }
        }
        let best = counts
            .into_iter()
            .filter(|(_, (c, _))| *c >= 2)
            .max_by(|(ka, (ca, _)), (kb, (cb, _))| ca.cmp(cb).then(kb.cmp(ka)));
        if let Some((key, (_, a))) = best {
            let (with, mut rest): (Poly, Poly) = p
                .into_iter()
                .partition(|m| m.f.iter().any(|x| rank(&self.b, x) == key));
            let inner: Poly = with
                .into_iter()
                .map(|mut m| {
                    let i =
                        m.f.iter()
                            .position(|x| rank(&self.b, x) == key)
                            .expect("has it");
                    m.f.remove(i);
                    m
                })
                .collect();
            let (s, r) = self.materialise(inner);
            let mut f = match r {
                Operand::Const(v) => {
                    rest.extend(atom(s * v, a));
                    return self.materialise(rest);
                }
                r => vec![a, r],
            };
            f.sort_by_key(|o| rank(&self.b, o));
            rest.push(Mono { c: s, f });
            return self.materialise(rest);
        }
        self.linear(p)
    }

    /// Atoms multiplied left to right (hash-consed: common prefixes are shared).
    fn multiply(&mut self, f: &[Operand]) -> Operand {
        let mut acc = f[0];
        for &a in &f[1..] {
            acc = self.b.binary(Binary::Mul, acc, a);
        }
        acc
    }

    /// A sum of monomials with no common atom: `s* · Σ …`, grouped by
    /// coefficient magnitude, the largest group's outside.
    fn linear(&mut self, p: Poly) -> (f64, Operand) {
        // Groups by |c|, in order of first appearance, and the constant.
        let mut groups: Vec<(f64, Vec<(bool, Operand)>)> = Vec::new();
        let mut konst = 0.0;
        for m in p {
            if m.f.is_empty() {
                konst += m.c;
                continue;
            }
            let r = self.multiply(&m.f);
            let mag = m.c.abs();
            match groups.iter_mut().find(|g| g.0 == mag) {
                Some(g) => g.1.push((m.c > 0.0, r)),
                None => groups.push((mag, vec![(m.c > 0.0, r)])),
            }
        }
        if groups.is_empty() {
            return (1.0, Operand::Const(konst));
        }
        let star = (0..groups.len())
            .max_by(|&i, &j| groups[i].1.len().cmp(&groups[j].1.len()).then(j.cmp(&i)))
            .expect("a group");
        // s* outside, unless a ratio to it is out of range (then every group
        // carries its own coefficient).
        let mut s_star = groups[star].0;
        if groups.iter().any(|g| !usable(g.0 / s_star)) {
            s_star = 1.0;
        }
        let mut acc: Option<(bool, Operand)> = None;
        let order_of_groups: Vec<usize> = std::iter::once(star)
            .chain((0..groups.len()).filter(|&g| g != star))
            .collect();
        for g in order_of_groups {
            let (mag, mut terms) = std::mem::take(&mut groups[g]);
            // In creation order: equal sets of terms give equal sums, and a
            // subset created first is a shared prefix.
            terms.sort_by_key(|(_, r)| rank(&self.b, r));
            let mut sub: Option<(bool, Operand)> = None;
            for (pos, r) in terms {
                signed_add(&mut self.b, &mut sub, pos, r);
            }
            let (pos, r) = sub.expect("a group has terms");
            let r = self.scale_out(mag / s_star, r);
            signed_add(&mut self.b, &mut acc, pos, r);
        }
        let (pos, r) = acc.expect("terms");
        let s = if pos { s_star } else { -s_star };
        if konst == 0.0 {
            return (s, r);
        }
        let k = konst / s;
        if usable(k) {
            (s, self.b.binary(Binary::Add, r, Operand::Const(k)))
        } else {
            let full = self.scale_out(s, r);
            (1.0, self.b.binary(Binary::Add, full, Operand::Const(konst)))
        }
    }
}

/// `acc ± r` with `acc = ±a` kept as a sign and an operand.
fn signed_add(b: &mut Builder, acc: &mut Option<(bool, Operand)>, pos: bool, r: Operand) {
    *acc = Some(match *acc {
        None => (pos, r),
        Some((true, a)) if pos => (true, b.binary(Binary::Add, a, r)),
        Some((true, a)) => (true, b.binary(Binary::Sub, a, r)),
        Some((false, a)) if pos => (true, b.binary(Binary::Sub, r, a)),
        Some((false, a)) => (false, b.binary(Binary::Add, a, r)),
    });
}

/// The atoms of sorted `a` that are also in sorted `b` (with multiplicity).
fn intersect(bld: &Builder, a: &[Operand], b: &[Operand]) -> Vec<Operand> {
    let (mut i, mut j, mut out) = (0, 0, Vec::new());
    while i < a.len() && j < b.len() {
        match rank(bld, &a[i]).cmp(&rank(bld, &b[j])) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                out.push(a[i]);
                i += 1;
                j += 1;
            }
        }
    }
    out
}

/// Sorted `a` without one occurrence of each atom of sorted `b` (a sub-multiset).
fn difference(bld: &Builder, a: &[Operand], b: &[Operand]) -> Vec<Operand> {
    let (mut j, mut out) = (0, Vec::new());
    for x in a {
        if j < b.len() && rank(bld, x) == rank(bld, &b[j]) {
            j += 1;
        } else {
            out.push(*x);
        }
    }
    out
}

/// Like terms (the same atoms) combined; terms that cancel dropped.
fn combine(p: Poly) -> Poly {
    if p.len() < 2 {
        return p;
    }
    let mut out: Poly = Vec::with_capacity(p.len());
    for m in p {
        match out.iter_mut().find(|o| o.f == m.f) {
            Some(o) => o.c += m.c,
            None => out.push(m),
        }
    }
    out.retain(|m| m.c != 0.0);
    out
}
