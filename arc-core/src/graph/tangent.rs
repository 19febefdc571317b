//! Forward-mode tangents on the graph: first-order dual numbers of a width
//! `W` chosen at run time, pushed through recorded nodes on [`Sym`] itself.
//!
//! A node `v` of the graph is a function of the input slots. Its *tangent*
//! is the `W`-vector of directional derivatives `(D_1 v, …, D_W v)` along
//! `W` derivations `D_k` fixed by the seeds: [`Tangents::seed`] gives each
//! input node its tangent (any symbols: the calculable vector field's
//! components are nodes themselves), every other input and every constant
//! has tangent zero. The tangent of an operation follows from its operands'
//! by the chain rule — the rules of [`crate::Dual`], node for node:
//!
//! ```text
//! D(a ± b) = Da ± Db        D(a·b) = Da·b + a·Db       D(a/b) = (Da − v·Db)·(1/b)
//! D(−a) = −Da               D sin a = Da·cos a         D cos a = Da·(−sin a)
//! D tan a = Da·(v·v + 1)    D exp a = Da·v             D ln a = Da·(1/a)
//! D √a = Da·((1/v)·0.5)     D tanh a = Da·(1 − v·v)    D atan a = Da·(1/(a·a + 1))
//! ```
//!
//! (`v` the node itself). The components are symbols of the *same* graph,
//! so they are hash-consed with everything recorded before — a zero
//! component folds away (`0·x → 0`, `x + 0 → x`), a derivative that the
//! recursion already formed elsewhere is that node — and they can be
//! differentiated in turn: the tangent of a tangent is a second derivative.
//! Each node's tangent is computed once and kept ([`Tangents::tangent`]
//! computes the missing ones of a node's cone, operands first), so stage
//! `i + 1` of the backstepping recursion, differentiating `α_i`, reuses
//! every tangent stage `i` formed for `α_(i−1)`.
//!
//! **Commuting derivations.** Some derivations are partial derivatives in
//! the input coordinates ([`Tangents::new`]'s `commuting` prefix: seeded
//! with a constant unit tangent on one input and zero elsewhere), and those
//! commute: `D_k D_r b = D_r D_k b`. A node `t` made as component `r` of
//! `b`'s tangent remembers that origin; its component `k < r` (both
//! commuting) is then taken as component `r` of `D_k b`'s tangent instead
//! of being derived again from `t`'s own expression. Every mixed partial
//! derivative is so formed once, in one order (`∂²/∂θ_r∂θ_k` once, not
//! twice; at order `d`, once instead of `d!` times), which is what keeps
//! the deep recursions small. Should `D_k b`'s cone need `t`'s own
//! tangent (a cycle through hash-consing), the component is derived from
//! `t` as usual.
//!
//! Storage: per node a `u32` block index and a `u64` origin; per computed,
//! not identically zero tangent a block of `W` `u32` entries (a node id,
//! or a mark for zero). No allocation per node.

use alloc::vec;
use alloc::vec::Vec;

use super::{Binary, Graph, Id, Node, Sym, Unary};
use crate::limits::MAX_THETA;
use crate::Scalar;

/// `at[v]`: tangent not computed yet.
const NOT_YET: u32 = u32::MAX;
/// `at[v]`: being computed (its components are in the making).
const IN_PROGRESS: u32 = u32::MAX - 1;
/// `at[v]`: every component is zero (no block).
const ALL_ZERO: u32 = u32::MAX - 2;
/// A zero component in a block.
const ZERO: u32 = u32::MAX;
/// `origin[v]`: none recorded.
const NO_ORIGIN: u64 = u64::MAX;
/// The widest tangent a stage needs: `∂/∂y`, one `∂/∂θ̂_r` per parameter and
/// the vector field.
pub const MAX_WIDTH: usize = MAX_THETA + 2;

/// The tangents of a graph's nodes along `W` seeded derivations (see the
/// module docs).
#[derive(Debug)]
pub struct Tangents<'g> {
    graph: &'g Graph,
    width: usize,
    /// Derivations `0 .. commuting` commute with each other.
    commuting: usize,
    /// Per node: [`NOT_YET`], [`IN_PROGRESS`], [`ALL_ZERO`] or its block index.
    at: Vec<u32>,
    /// Per node: `base << 8 | k` when the node is component `k` (< `commuting`)
    /// of `base`'s tangent, else [`NO_ORIGIN`].
    origin: Vec<u64>,
    /// Per node: the pass that last queued it (see [`Tangents::ensure`]).
    mark: Vec<u32>,
    pass: u32,
    /// Blocks of `width` entries: node ids or [`ZERO`].
    store: Vec<u32>,
}

/// The operands of `node`.
#[inline]
fn operands(node: Node) -> [Option<Id>; 2] {
    match node {
        Node::Unary(_, a) => [Some(a), None],
        Node::Binary(_, a, b) => [Some(a), Some(b)],
        Node::Input(_) | Node::Const(_) => [None, None],
    }
}

impl<'g> Tangents<'g> {
    /// No tangent computed yet, `width` derivations (1 ..= [`MAX_WIDTH`]),
    /// of which the first `commuting` are partial derivatives in the input
    /// coordinates (see the module docs: seed them with constant unit
    /// tangents only).
    ///
    /// # Panics
    /// If `width` is 0 or above [`MAX_WIDTH`], or `commuting > width`.
    pub fn new(graph: &'g Graph, width: usize, commuting: usize) -> Self {
        assert!((1..=MAX_WIDTH).contains(&width) && commuting <= width);
        Self {
            graph,
            width,
            commuting,
            at: Vec::new(),
            origin: Vec::new(),
            mark: Vec::new(),
            pass: 0,
            store: Vec::new(),
        }
    }

    /// The number of derivations `W`.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Bytes held by the tangent table.
    pub fn bytes(&self) -> usize {
        (self.at.capacity() + self.mark.capacity() + self.store.capacity()) * 4
            + self.origin.capacity() * 8
    }

    fn grow(&mut self) {
        let len = self.graph.len();
        if self.at.len() < len {
            self.at.resize(len, NOT_YET);
            self.origin.resize(len, NO_ORIGIN);
            self.mark.resize(len, 0);
        }
    }

    /// Set the tangent of `input` (a node of the graph, normally an input
    /// slot) to `tangent` (`W` symbols). A constant `input` is ignored.
    ///
    /// # Panics
    /// If `tangent` has not `W` entries.
    pub fn seed(&mut self, input: Sym<'g>, tangent: &[Sym<'g>]) {
        assert_eq!(tangent.len(), self.width, "a tangent has W components");
        let Sym::Node(_, id) = input else { return };
        self.grow();
        self.store(id, tangent);
    }

    /// Component `k` of node `id`'s (computed) tangent.
    #[inline]
    fn component(&self, id: Id, k: usize) -> Sym<'g> {
        let block = self.at[id.0 as usize];
        if block == ALL_ZERO {
            return Sym::Const(0.0);
        }
        match self.store[block as usize * self.width + k] {
            ZERO => Sym::Const(0.0),
            c => self.graph.sym(Id(c)),
        }
    }

    /// Store `tangent` as the tangent of `id`, and record `id` as the origin
    /// of its commuting components.
    // The guard spells out `c == 0.0` (true for ±0) instead of a float pattern.
    #[allow(clippy::redundant_guards)]
    fn store(&mut self, id: Id, tangent: &[Sym<'g>]) {
        let zero = |s: &Sym<'g>| matches!(s, Sym::Const(c) if *c == 0.0);
        if tangent.iter().all(zero) {
            self.at[id.0 as usize] = ALL_ZERO;
            return;
        }
        self.grow();
        let block = self.store.len() / self.width;
        for (k, s) in tangent.iter().enumerate() {
            let entry = match *s {
                Sym::Const(c) if c == 0.0 => ZERO,
                Sym::Const(c) => self.graph.constant(c).0,
                Sym::Node(_, v) => {
                    let o = &mut self.origin[v.0 as usize];
                    if k < self.commuting && *o == NO_ORIGIN {
                        *o = (u64::from(id.0) << 8) | k as u64;
                    }
                    v.0
                }
            };
            self.store.push(entry);
        }
        // Block indices stay below the node count: they fit.
        self.at[id.0 as usize] = block as u32;
    }

    /// The tangent of `s` (`W` symbols written to `out`), computing first
    /// every missing tangent of its cone (see the module docs).
    ///
    /// # Panics
    /// If `out` has not `W` entries.
    pub fn tangent(&mut self, s: Sym<'g>, out: &mut [Sym<'g>]) {
        assert_eq!(out.len(), self.width, "a tangent has W components");
        let Sym::Node(_, id) = s else {
            out.fill(Sym::Const(0.0));
            return;
        };
        let done = self.ensure(id);
        debug_assert!(done, "no tangent is in progress outside `compute`");
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.component(id, k);
        }
    }

    /// Compute the missing tangents of `id`'s cone, operands first. Returns
    /// `false`, computing nothing, if the cone holds a node whose tangent is
    /// in progress (then `id`'s tangent would depend on itself).
    fn ensure(&mut self, id: Id) -> bool {
        self.grow();
        match self.at[id.0 as usize] {
            NOT_YET => {}
            IN_PROGRESS => return false,
            _ => return true,
        }
        self.pass += 1;
        let pass = self.pass;
        let mut order = Vec::new();
        let mut stack = vec![id];
        self.mark[id.0 as usize] = pass;
        let (at, mark) = (&self.at, &mut self.mark);
        let cycle = self.graph.with_nodes(|nodes| {
            while let Some(v) = stack.pop() {
                order.push(v);
                for w in operands(nodes[v.0 as usize]).into_iter().flatten() {
                    let i = w.0 as usize;
                    match at[i] {
                        IN_PROGRESS => return true,
                        NOT_YET if mark[i] != pass => {
                            mark[i] = pass;
                            stack.push(w);
                        }
                        _ => {}
                    }
                }
            }
            false
        });
        if cycle {
            return false;
        }
        // Ids are topological: ascending order computes operands first. A
        // nested computation (a commuting component) may have done some.
        order.sort_unstable();
        for v in order {
            if self.at[v.0 as usize] == NOT_YET {
                self.compute(v);
            }
        }
        true
    }

    /// The tangent of `v`, whose operands' tangents are known.
    fn compute(&mut self, v: Id) {
        let g = self.graph;
        let zero = |t: &Self, a: Id| t.at[a.0 as usize] == ALL_ZERO;
        let node = g.node(v);
        if let Node::Input(_) | Node::Const(_) = node {
            self.at[v.0 as usize] = ALL_ZERO;
            return;
        }
        if operands(node).into_iter().flatten().all(|a| zero(self, a)) {
            self.at[v.0 as usize] = ALL_ZERO;
            return;
        }
        self.at[v.0 as usize] = IN_PROGRESS;
        let mut out = [Sym::Const(0.0); MAX_WIDTH];
        // Commuting components from the origin (module docs).
        let mut done = [false; MAX_WIDTH];
        let origin = self.origin[v.0 as usize];
        if origin != NO_ORIGIN {
            let (base, r) = (Id((origin >> 8) as u32), (origin & 0xFF) as usize);
            for k in 0..r {
                match self.component(base, k) {
                    Sym::Const(_) => {
                        out[k] = Sym::Const(0.0);
                        done[k] = true;
                    }
                    Sym::Node(_, c) => {
                        if self.ensure(c) {
                            out[k] = self.component(c, r);
                            done[k] = true;
                        }
                    }
                }
            }
        }
        let val = Sym::Node(g, v);
        match node {
            Node::Unary(op, a) => {
                let x = g.sym(a);
                let factor = match op {
                    Unary::Neg => None,
                    Unary::Sin => Some(x.cos()),
                    Unary::Cos => Some(-x.sin()),
                    Unary::Tan => Some((val * val).add_f64(1.0)),
                    Unary::Exp => Some(val),
                    Unary::Ln => Some(Sym::one() / x),
                    Unary::Sqrt => Some((Sym::one() / val).scale(0.5)),
                    Unary::Tanh => Some(Sym::one() - val * val),
                    Unary::Atan => Some(Sym::one() / (x * x).add_f64(1.0)),
                };
                for k in (0..self.width).filter(|&k| !done[k]) {
                    let da = self.component(a, k);
                    out[k] = match factor {
                        None => -da,
                        Some(f) => da * f,
                    };
                }
            }
            Node::Binary(op, a, b) => {
                let (x, y) = (g.sym(a), g.sym(b));
                // D(a/b) = (Da − v·Db)·(1/b), as `Dual`'s division (with the
                // node's own quotient for v).
                let inv = (op == Binary::Div).then(|| Sym::one() / y);
                for k in (0..self.width).filter(|&k| !done[k]) {
                    let (da, db) = (self.component(a, k), self.component(b, k));
                    out[k] = match op {
                        Binary::Add => da + db,
                        Binary::Sub => da - db,
                        Binary::Mul => da * y + x * db,
                        Binary::Div => (da - val * db) * inv.unwrap_or(Sym::Const(0.0)),
                    };
                }
            }
            Node::Input(_) | Node::Const(_) => {}
        }
        self.store(v, &out[..self.width]);
    }
}
