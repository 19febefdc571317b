//! The hash-consing table of a [`super::Graph`]: open addressing with linear
//! probing. A slot is one `u64`: the node's 32-bit hash above its id + 1
//! (0 marks an empty slot, so a fresh table is zeroed memory). Probing
//! compares the stored hashes first and reads the node list only on a hash
//! match.
//!
//! The table grows by doubling past 3/4 load, re-placing the slots by their
//! stored hashes. The hash is a multiply-xorshift of the node's fields (no
//! `std`, no random state: the graph is deterministic, and its keys are our
//! own nodes, not adversarial input).
//!
//! (Placing an operation by its newest operand's id instead, for cache
//! locality, was tried and dropped: some nodes are the newest operand of
//! thousands of others, and the linear probes around them grew
//! quadratically.)

use alloc::vec;
use alloc::vec::Vec;

use super::node::{Id, Node};

/// Open-addressing set of node ids.
#[derive(Clone, Debug)]
pub(crate) struct Table {
    slots: Vec<u64>,
    len: usize,
}

impl Default for Table {
    fn default() -> Self {
        Self {
            slots: vec![0; 1 << 12],
            len: 0,
        }
    }
}

/// A 32-bit hash of `node` (fields mixed by odd multipliers, then folded).
#[inline]
fn hash(node: &Node) -> u32 {
    const M: u64 = 0x9E37_79B9_7F4A_7C15;
    let (tag, a, b): (u64, u64, u64) = match *node {
        Node::Input(k) => (1, u64::from(k), 0),
        Node::Const(bits) => (2, bits, 0),
        Node::Unary(op, x) => (3 + op as u64, u64::from(x.0), 0),
        Node::Binary(op, x, y) => (32 + op as u64, u64::from(x.0), u64::from(y.0)),
    };
    let mut h = (tag ^ a.rotate_left(17)).wrapping_mul(M) ^ b;
    h = h.wrapping_mul(M);
    (h >> 32) as u32
}

/// Where a missing node goes (see [`Table::find`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Vacancy {
    slot: usize,
    hash: u32,
}

impl Table {
    /// The id of `node` among `nodes`, or the vacancy to [`Table::insert`] it at.
    #[inline]
    pub(crate) fn find(&self, nodes: &[Node], node: &Node) -> Result<Id, Vacancy> {
        let h = hash(node);
        let mask = self.slots.len() - 1;
        let mut i = h as usize & mask;
        loop {
            let s = self.slots[i];
            if s == 0 {
                return Err(Vacancy { slot: i, hash: h });
            }
            if (s >> 32) as u32 == h {
                let id = (s as u32) - 1;
                if nodes[id as usize] == *node {
                    return Ok(Id(id));
                }
            }
            i = (i + 1) & mask;
        }
    }

    /// Record `id` (ids stay below `u32::MAX`) at `at`, which [`Table::find`]
    /// returned for it.
    #[inline]
    pub(crate) fn insert(&mut self, at: Vacancy, id: Id) {
        self.slots[at.slot] = (u64::from(at.hash) << 32) | u64::from(id.0 + 1);
        self.len += 1;
        if 4 * self.len > 3 * self.slots.len() {
            self.grow();
        }
    }

    fn grow(&mut self) {
        let mut slots = vec![0u64; 2 * self.slots.len()];
        let mask = slots.len() - 1;
        for &s in self.slots.iter().filter(|&&s| s != 0) {
            let mut i = (s >> 32) as usize & mask;
            while slots[i] != 0 {
                i = (i + 1) & mask;
            }
            slots[i] = s;
        }
        self.slots = slots;
    }

    /// Bytes held by the slots.
    pub(crate) fn bytes(&self) -> usize {
        self.slots.len() * core::mem::size_of::<u64>()
    }
}
