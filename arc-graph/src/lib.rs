//! The symbolic scalar and the expression graph it records.
//!
//! Running the stage recursion of `arc-core` on [`Sym`] — the very same generic
//! code that runs on `f64` and on dual numbers — records the law as a DAG:
//!
//! - **hash-consed**: every node is interned, so a subexpression computed twice
//!   (stage `i` re-evaluates stage `i − 1` on duals; `evaluate` runs every
//!   stage) is one node; commutative operands are put in index order first;
//! - **constants folded** with the runtime's own `f64` operations (`libm` for
//!   the functions), so a folded constant is bit-for-bit what the runtime
//!   computes;
//! - **exact simplifications only**: `x + 0 → x`, `0 + x → x`, `x − 0 → x`,
//!   `0 − x → −x`, `x · 1 → x`, `x · (−1) → −x`, `x / 1 → x`, `−(−x) → x`, and
//!   `x · 0 → 0`. They keep the IEEE value for every finite `x`, with two
//!   documented exceptions: the sign of a zero result may differ (`−0 + 0` is
//!   `+0` in IEEE, `−0` here), and `x · 0` is `0` even for an infinite or NaN
//!   `x`. Neither changes a finite, nonzero output; the runtime rejects
//!   non-finite states before evaluating, and a generated `step` checks its
//!   outputs for finiteness. The zero products are what keep dual numbers
//!   sparse: a derivative lane that is zero costs nothing;
//! - **scheduled** by [`Graph::schedule`]: the nodes the outputs need, in
//!   creation order (which is topological), dead nodes dropped.
//!
//! The graph is append-only behind a `RefCell`; [`Sym`] values borrow it, so
//! a trace lives as long as its graph (see [`trace`]).
//!
//! **Why a crate of its own.** The recursion is instantiated for every
//! nesting depth and direction count of the runtime; on [`Sym`] those
//! instantiations are huge straight-line functions that take LLVM minutes to
//! optimise, while the tracer runs once per generation. This crate is
//! therefore built without optimisation in every profile (see the workspace
//! `Cargo.toml`), and the basis reaches it as a concrete [`ProgramBasis`], so
//! that every instantiation on symbols happens here and nowhere else.

mod basis_program;
mod node;
mod program;
mod sym;
pub mod trace;

use std::cell::{Cell, RefCell};
use std::collections::HashMap;

pub use basis_program::{eval_program, ProgramBasis};
pub use node::{Binary, Id, Node, Unary};
pub use program::{Instr, Operand, Program};
pub use sym::Sym;

/// An append-only, hash-consed expression graph.
#[derive(Debug, Default)]
pub struct Graph {
    nodes: RefCell<Vec<Node>>,
    index: RefCell<HashMap<Node, Id>>,
    /// Operations requested (before sharing and folding): interned or not.
    requested: Cell<usize>,
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// The symbol for input slot `k`.
    pub fn input(&self, k: usize) -> Sym<'_> {
        let k = u32::try_from(k).unwrap_or(u32::MAX);
        Sym::Node(self, self.intern(Node::Input(k)))
    }

    /// Interned nodes (after sharing and folding).
    pub fn len(&self) -> usize {
        self.nodes.borrow().len()
    }

    /// Whether the graph has no node.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Operations requested by the traced code, before hash-consing and
    /// folding removed any: the size a tree (no sharing) would have had, up
    /// to the folded constants.
    pub fn requested(&self) -> usize {
        self.requested.get()
    }

    /// The node `id`.
    pub fn node(&self, id: Id) -> Node {
        self.nodes.borrow()[id.0 as usize]
    }

    pub(crate) fn count_request(&self) {
        self.requested.set(self.requested.get() + 1);
    }

    pub(crate) fn intern(&self, node: Node) -> Id {
        if let Some(&id) = self.index.borrow().get(&node) {
            return id;
        }
        let mut nodes = self.nodes.borrow_mut();
        let id = Id(u32::try_from(nodes.len()).expect("fewer than 2³² nodes"));
        nodes.push(node);
        self.index.borrow_mut().insert(node, id);
        id
    }

    pub(crate) fn constant(&self, v: f64) -> Id {
        self.intern(Node::Const(v.to_bits()))
    }
}
