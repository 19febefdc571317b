//! Lowering to a [`Tape`]: constants, the run schedule, registers.
//!
//! 1. Constants are deduplicated by bit pattern into the registers after the
//!    inputs (in order of first use).
//! 2. **Schedule.** A list schedule over the dependency graph: among the
//!    operations whose operands are ready, keep taking ones of the current
//!    code; when none is ready, switch to the code with the most ready
//!    operations. Ready operations of one code are taken last-in first-out,
//!    which keeps the schedule close to depth-first and the number of live
//!    values low.
//! 3. **Registers** in schedule order: an operand whose last reader this is
//!    frees its register before the result takes one (the most recently
//!    freed first); outputs are never freed.

use alloc::collections::{BTreeMap, VecDeque};
use alloc::string::String;
use alloc::vec;
use alloc::vec::Vec;

use super::{Code, Ops, Tape, CODES, SMALL};
use crate::graph::program::{check_leaf, check_output, mark_live};
use crate::graph::{Graph, Id, Node, Sym};

/// An operand as the lowering reads it.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Src {
    Input(usize),
    Const(f64),
    /// The result of instruction `k`.
    Temp(usize),
}

/// `k` as a `u32` index.
fn index(k: usize) -> u32 {
    u32::try_from(k).expect("fewer than 2³² operations and registers")
}

/// The run schedule of `count` operations (module docs): the order, as
/// instruction indices.
fn schedule(count: usize, instr: &impl Fn(usize) -> (Code, Src, Option<Src>)) -> Vec<u32> {
    // Successors in compressed rows, and the number of distinct temporary
    // operands still to be computed.
    let mut pending = vec![0u8; count];
    let mut succ_len = vec![0u32; count + 1];
    let temps = |k: usize| {
        let (_, a, b) = instr(k);
        let t = |s: Src| match s {
            Src::Temp(t) => Some(t),
            _ => None,
        };
        let (ta, tb) = (t(a), b.and_then(t));
        (ta, if tb == ta { None } else { tb })
    };
    for k in 0..count {
        let (ta, tb) = temps(k);
        for t in [ta, tb].into_iter().flatten() {
            pending[k] += 1;
            succ_len[t + 1] += 1;
        }
    }
    for k in 0..count {
        succ_len[k + 1] += succ_len[k];
    }
    let mut fill = succ_len.clone();
    let mut succ = vec![0u32; succ_len[count] as usize];
    for k in 0..count {
        let (ta, tb) = temps(k);
        for t in [ta, tb].into_iter().flatten() {
            succ[fill[t] as usize] = index(k);
            fill[t] += 1;
        }
    }
    drop(fill);
    let mut ready: [VecDeque<u32>; CODES] = Default::default();
    for k in 0..count {
        if pending[k] == 0 {
            ready[instr(k).0 as usize].push_back(index(k));
        }
    }
    let mut order = Vec::with_capacity(count);
    // Operations made ready by the current run wait for it to end, so that
    // no operation of a run reads another's result (module docs).
    let mut waiting: Vec<u32> = Vec::new();
    let mut current = 0usize;
    while order.len() < count {
        if ready[current].is_empty() {
            for &s in &waiting {
                ready[instr(s as usize).0 as usize].push_back(s);
            }
            waiting.clear();
            current = (0..CODES)
                .max_by_key(|&c| ready[c].len())
                .expect("thirteen codes");
            debug_assert!(!ready[current].is_empty(), "an acyclic program");
        }
        let Some(k) = ready[current].pop_front() else {
            break;
        };
        order.push(k);
        for &s in &succ[succ_len[k as usize] as usize..succ_len[k as usize + 1] as usize] {
            pending[s as usize] -= 1;
            if pending[s as usize] == 0 {
                waiting.push(s);
            }
        }
    }
    order
}

/// Lower `count` instructions (`instr(k)`: the operation and its operands,
/// temporaries only of earlier instructions) over `inputs` input slots with
/// `outputs` (module docs).
pub(crate) fn lower(
    inputs: usize,
    count: usize,
    instr: impl Fn(usize) -> (Code, Src, Option<Src>),
    outputs: &[Src],
) -> Tape {
    // Constants, in order of first use.
    let mut constants = Vec::new();
    let mut const_reg: BTreeMap<u64, u32> = BTreeMap::new();
    let mut constant = |v: f64, constants: &mut Vec<f64>| {
        const_reg.entry(v.to_bits()).or_insert_with(|| {
            constants.push(v);
            index(inputs + constants.len() - 1)
        });
    };
    for k in 0..count {
        let (_, a, b) = instr(k);
        for s in [Some(a), b].into_iter().flatten() {
            if let Src::Const(v) = s {
                constant(v, &mut constants);
            }
        }
    }
    for &o in outputs {
        if let Src::Const(v) = o {
            constant(v, &mut constants);
        }
    }
    let order = schedule(count, &instr);
    // Each temporary's last reader, as a position in `order`.
    let mut last_use = vec![0usize; count];
    for (pos, &k) in order.iter().enumerate() {
        let (_, a, b) = instr(k as usize);
        for s in [Some(a), b].into_iter().flatten() {
            if let Src::Temp(t) = s {
                last_use[t] = pos;
            }
        }
    }
    for &o in outputs {
        if let Src::Temp(t) = o {
            last_use[t] = usize::MAX;
        }
    }
    let mut registers = inputs + constants.len();
    let mut free: Vec<u32> = Vec::new();
    let mut temp_reg = vec![0u32; count];
    let place = |o: Src, temp_reg: &[u32]| match o {
        Src::Input(i) => index(i),
        Src::Const(v) => const_reg[&v.to_bits()],
        Src::Temp(t) => temp_reg[t],
    };
    let mut ops: Vec<[u32; 3]> = Vec::with_capacity(count);
    let mut runs: Vec<(Code, u32)> = Vec::new();
    for (pos, &k) in order.iter().enumerate() {
        let (code, a, b) = instr(k as usize);
        let ra = place(a, &temp_reg);
        let rb = b.map_or(ra, |b| place(b, &temp_reg));
        if let Src::Temp(t) = a {
            if last_use[t] == pos {
                free.push(temp_reg[t]);
            }
        }
        if let Some(Src::Temp(u)) = b {
            if last_use[u] == pos && !matches!(a, Src::Temp(t) if t == u) {
                free.push(temp_reg[u]);
            }
        }
        let dst = free.pop().unwrap_or_else(|| {
            registers += 1;
            index(registers - 1)
        });
        temp_reg[k as usize] = dst;
        ops.push([ra, rb, dst]);
        match runs.last_mut() {
            Some((c, end)) if *c == code => *end += 1,
            _ => runs.push((code, index(ops.len()))),
        }
    }
    let outputs = outputs.iter().map(|&o| place(o, &temp_reg)).collect();
    let ops = if registers <= SMALL {
        // Every index is below 256.
        Ops::Small(ops.iter().map(|o| o.map(|r| r as u8)).collect())
    } else {
        Ops::Wide(ops)
    };
    Tape {
        inputs,
        constants,
        registers,
        ops,
        runs,
        outputs,
    }
}

impl Graph {
    /// Lower `outputs` (symbols of this graph, or constants) over `inputs`
    /// input slots straight to a tape: what [`Tape::new`] of
    /// [`Graph::schedule`]'s program gives, without the program in between.
    /// With `finite_constants`, errors as [`Graph::schedule`] does.
    pub fn lower(
        &self,
        inputs: usize,
        outputs: &[Sym<'_>],
        finite_constants: bool,
    ) -> Result<Tape, String> {
        self.with_nodes(|nodes| {
            let live = mark_live(nodes, outputs);
            // The live operations, in creation order, and each one's index.
            let mut temp = vec![u32::MAX; nodes.len()];
            let mut order: Vec<u32> = Vec::new();
            for (i, node) in nodes.iter().enumerate().filter(|(i, _)| live[*i]) {
                check_leaf(node, inputs, finite_constants)?;
                if matches!(node, Node::Unary(..) | Node::Binary(..)) {
                    temp[i] = index(order.len());
                    order.push(index(i));
                }
            }
            let src = |id: Id| match nodes[id.0 as usize] {
                Node::Input(k) => Src::Input(k as usize),
                Node::Const(bits) => Src::Const(f64::from_bits(bits)),
                _ => Src::Temp(temp[id.0 as usize] as usize),
            };
            let mut outs = Vec::with_capacity(outputs.len());
            for (j, s) in outputs.iter().enumerate() {
                check_output(j, s, finite_constants)?;
                outs.push(match *s {
                    Sym::Const(v) => Src::Const(v),
                    Sym::Node(_, id) => src(id),
                });
            }
            Ok(lower(
                inputs,
                order.len(),
                |k| match nodes[order[k] as usize] {
                    Node::Unary(op, a) => (Code::of_unary(op), src(a), None),
                    Node::Binary(op, a, b) => (Code::of_binary(op), src(a), Some(src(b))),
                    Node::Input(_) | Node::Const(_) => unreachable!("only operations are ordered"),
                },
                &outs,
            ))
        })
    }
}
