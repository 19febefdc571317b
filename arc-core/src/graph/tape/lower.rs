//! Lowering to a [`Tape`]: constants, the run schedule, registers.
//!
//! 1. Constants are deduplicated by bit pattern into the registers after the
//!    inputs (in order of first use).
//! 2. **Fusion.** A sum or difference one of whose operands is a product
//!    read by nothing else becomes one operation `a·b ± c` or `c ± a·b`
//!    (the product rounded, then the sum: the program's two IEEE operations,
//!    not a fused multiply-add), so the product needs no register of its own
//!    and no dispatch.
//! 3. **Schedule.** A list schedule over the dependency graph: among the
//!    operations whose operands are ready, keep taking ones of the current
//!    code; when none is ready, switch to the code with the most ready
//!    operations. A sine is followed by the cosine of the same operand when
//!    that is ready too (and the other way round), for one `sincos`. Ready operations of one code are taken last-in first-out,
//!    which keeps the schedule close to depth-first and the number of live
//!    values low.
//! 4. **Registers** in schedule order: an operand whose last reader this is
//!    frees its register before the result takes one (the most recently
//!    freed first); outputs are never freed.

use alloc::collections::{BTreeMap, VecDeque};
use alloc::string::String;
use alloc::vec;
use alloc::vec::Vec;

use super::{pairs, Code, Ops, Tape, CODES, SMALL};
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

/// An operation after fusion: its code and up to three operands (`[a, b]`
/// of a two-operand code, `[a, b, c]` of a fused one).
#[derive(Clone, Copy, Debug)]
struct Op {
    code: Code,
    src: [Option<Src>; 3],
}

impl Op {
    /// The distinct temporaries among the operands.
    fn temps(&self) -> impl Iterator<Item = usize> + '_ {
        let t = |s: Option<Src>| match s {
            Some(Src::Temp(t)) => Some(t),
            _ => None,
        };
        let [a, b, c] = self.src.map(t);
        let b = if b == a { None } else { b };
        let c = if c == a || c == b { None } else { c };
        [a, b, c].into_iter().flatten()
    }
}

/// Step 2 of the module docs: each sum or difference one of whose operands
/// is a product read by nothing else (no other operation, no output) takes
/// the product in, as `a·b ± c` or `c ± a·b`; the product's own operation
/// goes. Temporaries are renumbered to the kept operations.
fn fuse(
    count: usize,
    instr: &impl Fn(usize) -> (Code, Src, Option<Src>),
    outputs: &mut [Src],
) -> Vec<Op> {
    let mut readers = vec![0u32; count];
    let mut read = |s: Src| {
        if let Src::Temp(t) = s {
            readers[t] += 1;
        }
    };
    for k in 0..count {
        let (_, a, b) = instr(k);
        read(a);
        b.map(&mut read);
    }
    outputs.iter().for_each(|&o| read(o));
    // A product a single sum reads: its operands.
    let product = |s: Src| match s {
        Src::Temp(t) if readers[t] == 1 => match instr(t) {
            (Code::Mul, a, Some(b)) => Some((t, a, b)),
            _ => None,
        },
        _ => None,
    };
    let mut absorbed = vec![false; count];
    let mut ops: Vec<Op> = Vec::with_capacity(count);
    for k in 0..count {
        let (code, a, b) = instr(k);
        let fused = match (code, b) {
            (Code::Add | Code::Sub, Some(b)) => match (product(a), product(b)) {
                (Some((t, x, y)), _) => {
                    let code = if code == Code::Add {
                        Code::MulAdd
                    } else {
                        Code::MulSub
                    };
                    Some((
                        t,
                        Op {
                            code,
                            src: [Some(x), Some(y), Some(b)],
                        },
                    ))
                }
                (None, Some((t, x, y))) => {
                    let code = if code == Code::Add {
                        Code::AddMul
                    } else {
                        Code::SubMul
                    };
                    Some((
                        t,
                        Op {
                            code,
                            src: [Some(x), Some(y), Some(a)],
                        },
                    ))
                }
                (None, None) => None,
            },
            _ => None,
        };
        ops.push(match fused {
            Some((t, op)) => {
                absorbed[t] = true;
                op
            }
            None => Op {
                code,
                src: [Some(a), b, None],
            },
        });
    }
    // Renumber: the kept operations, in order.
    let mut kept = vec![u32::MAX; count];
    let mut next = 0usize;
    for k in 0..count {
        if !absorbed[k] {
            kept[k] = index(next);
            next += 1;
        }
    }
    let renumber = |s: Src| match s {
        Src::Temp(t) => Src::Temp(kept[t] as usize),
        s => s,
    };
    outputs.iter_mut().for_each(|o| *o = renumber(*o));
    ops.into_iter()
        .zip(absorbed)
        .filter(|(_, gone)| !gone)
        .map(|(op, _)| Op {
            code: op.code,
            src: op.src.map(|s| s.map(renumber)),
        })
        .collect()
}

/// The run schedule of `ops` (module docs): the order, as operation indices.
fn schedule(ops: &[Op]) -> Vec<u32> {
    let count = ops.len();
    // Successors in compressed rows, and the number of distinct temporary
    // operands still to be computed.
    let mut pending = vec![0u8; count];
    let mut succ_len = vec![0u32; count + 1];
    for (k, op) in ops.iter().enumerate() {
        for t in op.temps() {
            pending[k] += 1;
            succ_len[t + 1] += 1;
        }
    }
    for k in 0..count {
        succ_len[k + 1] += succ_len[k];
    }
    let mut fill = succ_len.clone();
    let mut succ = vec![0u32; succ_len[count] as usize];
    for (k, op) in ops.iter().enumerate() {
        for t in op.temps() {
            succ[fill[t] as usize] = index(k);
            fill[t] += 1;
        }
    }
    drop(fill);
    let mut ready: [VecDeque<u32>; CODES] = Default::default();
    for k in 0..count {
        if pending[k] == 0 {
            ready[ops[k].code as usize].push_back(index(k));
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
                ready[ops[s as usize].code as usize].push_back(s);
            }
            waiting.clear();
            current = (0..CODES)
                .max_by_key(|&c| ready[c].len())
                .expect("seventeen codes");
            debug_assert!(!ready[current].is_empty(), "an acyclic program");
        }
        let Some(k) = ready[current].pop_front() else {
            break;
        };
        // A sine and a cosine of one operand go next to each other, so that
        // the word cutter makes them one `sincos` (module `pairs`).
        let partner = match ops[k as usize].code {
            Code::Sin => Some(Code::Cos),
            Code::Cos => Some(Code::Sin),
            _ => None,
        }
        .and_then(|other| {
            let same = |j: &u32| same_src(ops[*j as usize].src[0], ops[k as usize].src[0]);
            // A bounded look (the pair is usually at the front), so that a
            // law with many unpaired functions schedules in linear time.
            let at = ready[other as usize].iter().take(16).position(same)?;
            ready[other as usize].remove(at)
        });
        for k in core::iter::once(k).chain(partner) {
            order.push(k);
            for &s in &succ[succ_len[k as usize] as usize..succ_len[k as usize + 1] as usize] {
                pending[s as usize] -= 1;
                if pending[s as usize] == 0 {
                    waiting.push(s);
                }
            }
        }
    }
    order
}

/// Whether two operands are the same value (constants by bit pattern).
fn same_src(a: Option<Src>, b: Option<Src>) -> bool {
    match (a, b) {
        (Some(Src::Input(x)), Some(Src::Input(y))) => x == y,
        (Some(Src::Temp(x)), Some(Src::Temp(y))) => x == y,
        (Some(Src::Const(x)), Some(Src::Const(y))) => x.to_bits() == y.to_bits(),
        _ => false,
    }
}

/// Lower `count` instructions (`instr(k)`: the operation and its operands,
/// temporaries only of earlier instructions) over `inputs` input slots with
/// `outputs` (module docs), the constants and temporaries in the registers
/// from `base` (at least `inputs`) on.
pub(crate) fn lower(
    inputs: usize,
    base: usize,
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
            index(base + constants.len() - 1)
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
    let mut outputs = outputs.to_vec();
    let fused = fuse(count, &instr, &mut outputs);
    let count = fused.len();
    let order = schedule(&fused);
    // Each temporary's last reader, as a position in `order`.
    let mut last_use = vec![0usize; count];
    for (pos, &k) in order.iter().enumerate() {
        for t in fused[k as usize].temps() {
            last_use[t] = pos;
        }
    }
    for &o in &outputs {
        if let Src::Temp(t) = o {
            last_use[t] = usize::MAX;
        }
    }
    let mut registers = base + constants.len();
    let mut free: Vec<u32> = Vec::new();
    let mut temp_reg = vec![0u32; count];
    let place = |o: Src, temp_reg: &[u32]| match o {
        Src::Input(i) => index(i),
        Src::Const(v) => const_reg[&v.to_bits()],
        Src::Temp(t) => temp_reg[t],
    };
    let mut ops: Vec<[u32; 4]> = Vec::with_capacity(count);
    let mut runs: Vec<(Code, u32)> = Vec::new();
    for (pos, &k) in order.iter().enumerate() {
        let op = fused[k as usize];
        let [a, b, c] = op.src.map(|s| s.map(|s| place(s, &temp_reg)));
        let ra = a.expect("every operation has a first operand");
        let rb = b.unwrap_or(ra);
        let rc = c.unwrap_or(ra);
        for t in op.temps() {
            if last_use[t] == pos {
                free.push(temp_reg[t]);
            }
        }
        let dst = free.pop().unwrap_or_else(|| {
            registers += 1;
            index(registers - 1)
        });
        temp_reg[k as usize] = dst;
        ops.push([ra, rb, rc, dst]);
        match runs.last_mut() {
            Some((c, len)) if *c == op.code => *len += 1,
            _ => runs.push((op.code, 1)),
        }
    }
    let outputs = outputs.iter().map(|&o| place(o, &temp_reg)).collect();
    let (ops, words) = if registers <= SMALL {
        // Every index is below 256.
        let small: Vec<[u8; 4]> = ops.iter().map(|o| o.map(|r| r as u8)).collect();
        let codes = runs
            .iter()
            .flat_map(|&(code, len)| core::iter::repeat_n(code, len as usize));
        let words = pairs::words(codes.zip(small.iter().copied()));
        (Ops::Small(small), words)
    } else {
        (Ops::Wide(ops), Vec::new())
    };
    Tape {
        inputs,
        base,
        constants,
        registers,
        ops,
        runs,
        outputs,
        words,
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
        self.lower_above(inputs, inputs, outputs, finite_constants)
    }

    /// [`Graph::lower`] with the constants and temporaries in the registers
    /// from `base` on (see [`Tape::above`]).
    ///
    /// # Panics
    /// If `base` is below `inputs`.
    pub fn lower_above(
        &self,
        inputs: usize,
        base: usize,
        outputs: &[Sym<'_>],
        finite_constants: bool,
    ) -> Result<Tape, String> {
        assert!(base >= inputs, "a base below the inputs");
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
                base,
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

#[cfg(test)]
mod tests {
    use alloc::vec;
    use alloc::vec::Vec;

    use crate::graph::{Graph, Sym};
    use crate::Scalar;

    /// The schedule puts the sine right after the cosine of the same operand
    /// although the cosine's two readers become ready in between (without
    /// the pairing, the two sums would be taken first: the code with the
    /// most ready operations), so the two make one `sincos` word; the
    /// results are the operations' on `f64`, bit for bit.
    #[test]
    fn a_sine_and_cosine_of_one_operand_are_scheduled_together() {
        let g = Graph::new();
        let (x, y) = (g.input(0), g.input(1));
        let a = x * y;
        let (s, c) = (a.sin(), a.cos());
        let out = [s, c + x, c + y];
        let tape = g.lower(2, &out, true).expect("lowered");
        let sincos = tape.words.iter().filter(|w| w.is_sincos()).count();
        assert_eq!(sincos, 1, "the sine and the cosine are one word");
        for (xv, yv) in [(0.3, 1.7), (-2.0, 4.5), (10.0, 31.4)] {
            let mut regs = tape.registers();
            let mut got = [0.0; 3];
            tape.eval(&[xv, yv], &mut regs, &mut got);
            let av: f64 = xv * yv;
            let want = [libm::sin(av), libm::cos(av) + xv, libm::cos(av) + yv];
            for (g, w) in got.iter().zip(want) {
                assert_eq!(g.to_bits(), w.to_bits());
            }
        }
    }

    /// The depth counts operations along the longest dependency chain,
    /// derived by hand for each program: k products in a chain are k deep,
    /// k products of inputs alone 1; a product absorbed into its sum is one
    /// operation (`x·y + z`: 1), and `((x·y + z)·w − x) / y` is `MulAdd`,
    /// `MulSub` (the second product absorbed too), `Div`: 3.
    #[test]
    fn the_depth_is_the_longest_chain_of_operations() {
        let g = Graph::new();
        let xs: Vec<Sym> = (0..8).map(|k| g.input(k)).collect();
        let mut acc = xs[0];
        for x in &xs[1..] {
            acc *= *x;
        }
        let chain = g.lower(8, &[acc], true).expect("chain");
        assert_eq!((chain.len(), chain.depth()), (7, 7));
        let flat: Vec<Sym> = (1..8).map(|k| xs[0] * xs[k]).collect();
        let flat = g.lower(8, &flat, true).expect("flat");
        assert_eq!((flat.len(), flat.depth()), (7, 1));
        let (x, y, z, w) = (xs[0], xs[1], xs[2], xs[3]);
        let fused = g.lower(8, &[x * y + z], true).expect("fused");
        assert_eq!((fused.len(), fused.depth()), (1, 1));
        let three = g
            .lower(8, &[((x * y + z) * w - x) / y], true)
            .expect("three");
        assert_eq!((three.len(), three.depth()), (3, 3));
        let empty = g.lower(8, &[x], true).expect("empty");
        assert_eq!(empty.depth(), 0);
    }

    /// Two tapes over the same inputs in one register file: one placed
    /// above the other (both constants loaded once), or both from the
    /// inputs on (the constants reloaded at each switch, as a law whose
    /// step tape shares the full one's registers does). Evaluated in turns,
    /// each gives what it gives on a file of its own, bit for bit.
    #[test]
    fn two_tapes_share_one_register_file() {
        let g = Graph::new();
        let (x, y) = (g.input(0), g.input(1));
        let c = Sym::Const;
        let a = (x * c(3.5) + y).sin() * (y - c(0.25));
        let b = (x * y + c(7.0)) / (y * y + c(1.5));
        let first = g.lower(2, &[a, b, a * b], true).expect("first");
        let above = g
            .lower_above(2, first.registers_used(), &[b - a, a * c(0.5)], true)
            .expect("above");
        let shared = g.lower(2, &[b - a, a * c(0.5)], true).expect("shared");
        assert!(above.registers_used() > first.registers_used());
        let alone = |tape: &super::Tape, inp: [f64; 2]| {
            let mut regs = tape.registers();
            let mut out = vec![0.0; tape.output_count()];
            tape.eval(&inp, &mut regs, &mut out);
            out.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        };
        let mut file = vec![0.0; 256];
        first.load_constants(&mut file);
        above.load_constants(&mut file);
        let mut reloaded = vec![0.0; 256];
        for (k, inp) in [[0.3, 1.7], [-2.0, 4.5], [10.0, -0.5], [0.0, 1.0]]
            .into_iter()
            .enumerate()
        {
            let run = |tape: &super::Tape, regs: &mut [f64]| {
                let mut out = vec![0.0; tape.output_count()];
                tape.eval(&inp, regs, &mut out);
                out.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
            };
            // Stacked: no reload, either order.
            let (p, q) = if k % 2 == 0 {
                (run(&first, &mut file), run(&above, &mut file))
            } else {
                let q = run(&above, &mut file);
                (run(&first, &mut file), q)
            };
            assert_eq!(p, alone(&first, inp), "first, stacked, sample {k}");
            assert_eq!(q, alone(&above, inp), "above, stacked, sample {k}");
            // Shared: each tape's constants loaded before it runs.
            first.load_constants(&mut reloaded);
            let p = run(&first, &mut reloaded);
            shared.load_constants(&mut reloaded);
            let q = run(&shared, &mut reloaded);
            assert_eq!(p, alone(&first, inp), "first, shared, sample {k}");
            assert_eq!(q, alone(&shared, inp), "shared, sample {k}");
        }
    }
}
