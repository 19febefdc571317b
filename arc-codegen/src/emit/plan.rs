//! Where every temporary of a [`Program`] lives in the printed code, and how
//! the law is cut into parts that a compiler digests in bounded time.
//!
//! **Parts.** The instructions, in schedule order, are cut into consecutive
//! parts of at most `max_part` instructions; each part becomes a function of
//! its own (never inlined), so gcc and rustc never optimise one function of
//! ten thousand statements (their passes are superlinear in function size).
//! A law of at most `max_part` instructions is one part: no call, no work
//! array.
//!
//! **Places, by liveness.** A temporary whose uses all lie in the part that
//! computes it lives in a *register*, a local variable of that part; a
//! register is reused by the next definition once the last use of its value
//! is behind (CasADi's work-vector allocation, per part). A temporary used in
//! a later part (or by an output of a multi-part law) lives in a slot of the
//! *work array* the parts share; a slot is reused by values defined after the
//! last part that reads it. The outputs are written at the end of the last
//! part, after every read of the inputs, as a single function would.
//!
//! **`sin a` / `cos a` pairs.** With `pair_sincos`, the second of a pair on
//! the same operand is computed at the first's position (the Rust emitter
//! prints one `libm::sincos`; the C emitter prints the two calls side by side,
//! which gcc fuses into one `sincos`).

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::ops::Range;

use crate::graph::{Instr, Operand, Program, Unary};

/// Where a temporary lives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Place {
    /// Register `k` of the part that computes it (`r{k}`).
    Reg(usize),
    /// Slot `k` of the shared work array (`w[{k}]`).
    Work(usize),
}

impl Place {
    /// The spelling, the same in C and Rust.
    pub(crate) fn name(self) -> String {
        match self {
            Place::Reg(k) => format!("r{k}"),
            Place::Work(k) => format!("w[{k}]"),
        }
    }
}

/// One part: a function of its own when the law has several.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Part {
    /// Its instructions (schedule order; a pair's second is printed with the first).
    pub instrs: Range<usize>,
    /// Registers it declares (`r0 … r{regs − 1}`).
    pub regs: usize,
}

/// The printing plan of a program.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Plan {
    /// The parts, in order (at least one).
    pub parts: Vec<Part>,
    /// Where each temporary lives.
    pub place: Vec<Place>,
    /// Length of the work array (0 for a single part).
    pub work_len: usize,
    /// On the first of a `sin`/`cos` pair: the second's index.
    pub partner: Vec<Option<usize>>,
    /// On the second of a pair: printed with the first, skipped at its own place.
    pub skip: Vec<bool>,
}

/// Plan `program` in parts of at most `max_part` instructions (≥ 1).
pub(crate) fn plan(program: &Program, max_part: usize, pair_sincos: bool) -> Plan {
    let n = program.instrs.len();
    let max_part = max_part.max(1);
    let (partner, skip) = if pair_sincos {
        sincos_pairs(program)
    } else {
        (vec![None; n], vec![false; n])
    };
    // The position each value is computed at (a pair's second: the first's).
    let mut def: Vec<usize> = (0..n).collect();
    for (k, p) in partner.iter().enumerate() {
        if let Some(j) = *p {
            def[j] = k;
        }
    }
    let nparts = n.div_ceil(max_part).max(1);
    let part_of = |pos: usize| (pos / max_part).min(nparts - 1);
    // Last use: a position, or `n` (the end of the last part) for an output.
    let mut last: Vec<usize> = def.clone();
    for (i, ins) in program.instrs.iter().enumerate() {
        for t in temps(ins) {
            last[t] = last[t].max(def[i]);
        }
    }
    for o in &program.outputs {
        if let Operand::Temp(t) = *o {
            last[t] = n;
        }
    }
    let in_work = |t: usize| part_of(def[t]) != part_of(last[t]);

    let mut place = vec![Place::Reg(0); n];
    let mut parts = Vec::with_capacity(nparts);
    // Work slots: free list, and the slots to release before each part.
    let mut free_work: Vec<usize> = Vec::new();
    let mut work_len = 0;
    let mut release: Vec<Vec<usize>> = vec![Vec::new(); nparts + 1];
    for p in 0..nparts {
        for &slot in &release[p] {
            free_work.push(slot);
        }
        // Smallest free slot first (keeps the array dense).
        free_work.sort_unstable_by(|a, b| b.cmp(a));
        let range = p * max_part..((p + 1) * max_part).min(n);
        let mut free_regs: BinaryHeap<Reverse<usize>> = BinaryHeap::new();
        let mut regs = 0;
        for i in range.clone() {
            if skip[i] {
                continue;
            }
            // Operands whose last use is here free their registers first, so
            // the result may take one of them (`r2 = r2 * r5`).
            for t in temps(&program.instrs[i]) {
                if last[t] == i && !in_work(t) {
                    if let Place::Reg(r) = place[t] {
                        free_regs.push(Reverse(r));
                    }
                }
            }
            for t in std::iter::once(i).chain(partner[i]) {
                place[t] = if in_work(t) {
                    let slot = free_work.pop().unwrap_or_else(|| {
                        work_len += 1;
                        work_len - 1
                    });
                    release[part_of(last[t]) + 1].push(slot);
                    Place::Work(slot)
                } else {
                    Place::Reg(free_regs.pop().map_or_else(
                        || {
                            regs += 1;
                            regs - 1
                        },
                        |Reverse(r)| r,
                    ))
                };
            }
            // A value nothing reads (the scheduler leaves none) dies at once.
            for t in std::iter::once(i).chain(partner[i]) {
                if last[t] == i && !in_work(t) {
                    if let Place::Reg(r) = place[t] {
                        free_regs.push(Reverse(r));
                    }
                }
            }
        }
        parts.push(Part {
            instrs: range,
            regs,
        });
    }
    Plan {
        parts,
        place,
        work_len,
        partner,
        skip,
    }
}

/// The temporaries an instruction reads (an operand repeated counts once).
fn temps(ins: &Instr) -> impl Iterator<Item = usize> {
    let (a, b) = match *ins {
        Instr::Unary(_, a) => (a, None),
        Instr::Binary(_, a, b) => (a, Some(b)),
    };
    let t = |o: Operand| match o {
        Operand::Temp(k) => Some(k),
        _ => None,
    };
    let ta = t(a);
    let tb = b.and_then(t).filter(|&k| Some(k) != ta);
    ta.into_iter().chain(tb)
}

/// For each instruction, the partner of a `sin a` / `cos a` pair on the same
/// operand: `Some(j)` on the first of the two (which then computes both) and
/// `None` elsewhere; the second is marked in `skip`.
fn sincos_pairs(program: &Program) -> (Vec<Option<usize>>, Vec<bool>) {
    let n = program.instrs.len();
    let (mut partner, mut skip) = (vec![None; n], vec![false; n]);
    // Operands are compared by their bits (constants are folded, so `a` is an
    // input or a temporary in practice).
    let key = |o: Operand| match o {
        Operand::Input(k) => (0u8, k as u64),
        Operand::Const(v) => (1, v.to_bits()),
        Operand::Temp(k) => (2, k as u64),
    };
    let mut first: HashMap<((u8, u64), bool), usize> = HashMap::new();
    for (k, ins) in program.instrs.iter().enumerate() {
        let Instr::Unary(op @ (Unary::Sin | Unary::Cos), a) = *ins else {
            continue;
        };
        let is_sin = op == Unary::Sin;
        match first.remove(&(key(a), !is_sin)) {
            Some(j) => {
                partner[j] = Some(k);
                skip[k] = true;
            }
            None => {
                first.entry((key(a), is_sin)).or_insert(k);
            }
        }
    }
    (partner, skip)
}
