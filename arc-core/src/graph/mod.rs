//! The symbolic scalar, the expression graph it records, forward-mode
//! tangents on that graph, and the programs and tapes lowered from it
//! (feature `alloc`).
//!
//! Running the stage algebra of [`crate::stage`] on [`Sym`] — the very same
//! generic code that runs on `f64` and on dual numbers — records the law as a
//! DAG:
//!
//! - **hash-consed**: every node is interned, so a subexpression computed twice
//!   is one node; commutative operands are put in index order first;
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
//!   outputs for finiteness. The zero products are what keep derivatives
//!   sparse: a tangent component that is zero costs nothing;
//! - **differentiated in place** by [`Tangents`]: forward-mode dual numbers of
//!   a width chosen at run time, pushed through the recorded nodes on [`Sym`]
//!   itself, each node's tangent computed once (see [`tangent`]);
//! - **scheduled** by [`Graph::schedule`]: the nodes the outputs need, in
//!   creation order (which is topological), dead nodes dropped, as a
//!   [`Program`]; lowered by [`Tape::new`] to register code for the runtime.
//!
//! The graph is append-only behind a `RefCell`; [`Sym`] values borrow it, so
//! a trace lives as long as its graph (see [`trace`]).

mod basis_program;
mod intern;
mod layout;
mod node;
#[cfg(feature = "std")]
pub mod opt;
mod program;
mod sym;
pub mod tangent;
pub mod tape;
pub mod trace;

use core::cell::{Cell, RefCell};

use alloc::vec::Vec;

pub use basis_program::{eval_program, ProgramBasis};
pub use node::{Binary, Id, Node, Unary};
pub use program::{Instr, Operand, Program};
pub use sym::Sym;
pub use tangent::Tangents;
pub use tape::Tape;

/// An append-only, hash-consed expression graph.
#[derive(Debug)]
pub struct Graph {
    nodes: RefCell<Vec<Node>>,
    index: RefCell<intern::Table>,
    /// Operations requested (before sharing and folding): interned or not.
    requested: Cell<usize>,
    /// The most nodes this graph may hold (see [`Graph::with_limit`]).
    limit: usize,
    /// Whether an intern was refused because of `limit`.
    overflowed: Cell<bool>,
}

impl Default for Graph {
    fn default() -> Self {
        Self::with_limit(u32::MAX as usize - 1)
    }
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty graph that holds at most `limit` nodes. Past the limit no
    /// node is created: every new operation returns node 0 (so a runaway
    /// trace finishes quickly, with a meaningless result) and
    /// [`Graph::overflowed`] turns true — the caller must check it.
    pub fn with_limit(limit: usize) -> Self {
        Self {
            nodes: RefCell::new(Vec::new()),
            index: RefCell::new(intern::Table::default()),
            requested: Cell::new(0),
            limit: limit.clamp(1, u32::MAX as usize - 1),
            overflowed: Cell::new(false),
        }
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

    /// Whether the node limit of [`Graph::with_limit`] was reached (the
    /// graph's content is then meaningless).
    pub fn overflowed(&self) -> bool {
        self.overflowed.get()
    }

    /// Bytes held by the nodes and the hash-consing table.
    pub fn bytes(&self) -> usize {
        self.nodes.borrow().capacity() * core::mem::size_of::<Node>() + self.index.borrow().bytes()
    }

    /// The node `id`.
    ///
    /// # Panics
    /// If `id` is not a node of this graph.
    pub fn node(&self, id: Id) -> Node {
        self.nodes.borrow()[id.0 as usize]
    }

    /// The symbol of node `id`: [`Sym::Const`] for a constant node (so that
    /// folding applies to it), [`Sym::Node`] otherwise.
    pub fn sym(&self, id: Id) -> Sym<'_> {
        match self.node(id) {
            Node::Const(bits) => Sym::Const(f64::from_bits(bits)),
            _ => Sym::Node(self, id),
        }
    }

    pub(crate) fn count_request(&self) {
        self.requested.set(self.requested.get() + 1);
    }

    pub(crate) fn intern(&self, node: Node) -> Id {
        let mut nodes = self.nodes.borrow_mut();
        let mut index = self.index.borrow_mut();
        match index.find(&nodes, &node) {
            Ok(id) => id,
            Err(vacancy) => {
                if nodes.len() >= self.limit {
                    self.overflowed.set(true);
                    return Id(0);
                }
                // `limit` < u32::MAX − 1, so the id (and id + 1) fit.
                let id = Id(nodes.len() as u32);
                nodes.push(node);
                index.insert(vacancy, id);
                id
            }
        }
    }

    pub(crate) fn constant(&self, v: f64) -> Id {
        self.intern(Node::Const(v.to_bits()))
    }

    /// Run `f` on the node list (read-only, borrowed once).
    pub(crate) fn with_nodes<R>(&self, f: impl FnOnce(&[Node]) -> R) -> R {
        f(&self.nodes.borrow())
    }
}
