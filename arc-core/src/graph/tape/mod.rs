//! [`Tape`]: a [`Program`] lowered to register code for the runtime.
//!
//! One flat register file holds, in order, the program's inputs, its
//! constants (preloaded once per register file, never overwritten) and the
//! temporaries (a tape built [`Tape::above`] another starts its constants
//! above the other's registers, so that two tapes over the same inputs share
//! one register file with both sets of constants loaded). Every operation
//! reads registers and writes one, so the interpreter never branches on
//! operand kinds. A product whose only reader
//! is a sum or difference is fused into it (`a·b + c`, `c − a·b`, …: three
//! operand registers, the product still rounded before the sum), which
//! takes about a third of the motor law's operations off the tape (157 →
//! 113). Temporaries share registers by liveness (a register is reused as soon as its value's last reader has
//! run, the most recently freed first), so the register file stays small and
//! hot.
//!
//! **Runs.** The operations are reordered (respecting every dependency) into
//! *runs* of one operation code — all the products that are ready, then all
//! the sums, … A tape of more than 256 registers is interpreted run by run:
//! one dispatch per run, then a loop over the run's operand quadruples with
//! no data-dependent branch.
//!
//! **Words.** A tape with at most 256 registers stores its operands as bytes
//! and indexes a fixed 256-entry register file, which needs no bounds
//! checks, and is interpreted a word at a time (module `pairs`): a run of
//! three to eight operations of one code, a pair of arithmetic operations or
//! a single one, each word one jump-table dispatch with its codes and its
//! length fixed in the handler, where a run of the other interpreters costs
//! about twenty instructions of bookkeeping (the motor's full tape: 113
//! operations in 45 runs, 37 words; its step tape, 91 operations in 34
//! words). A sine and a cosine of one operand are scheduled together and
//! make one `sincos` word (one argument reduction for both).
//!
//! **Bits.** Each operation is the program's own IEEE operation on the same
//! operands (a fused one, the program's two in their order), and reordering independent operations changes no result: a
//! tape computes bit for bit what [`Program::eval`] (and the code emitted
//! from the program) computes.
//!
//! Evaluation allocates nothing: the caller owns the register file
//! ([`Tape::registers`] makes one) and writes the inputs into its first
//! [`Tape::inputs`] slots.

mod lower;
mod pairs;
mod run;
mod sincos;

use alloc::vec;
use alloc::vec::Vec;

use super::program::{binary_on, unary_on};
use super::{Binary, Instr, Operand, Program, Unary};
use crate::Scalar;

pub(crate) use lower::{lower, Src};

/// One operation code.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u8)]
pub(crate) enum Code {
    Add,
    Sub,
    Mul,
    Div,
    /// `a·b + c`: a product whose only reader is a sum (see the module docs).
    MulAdd,
    /// `c + a·b`.
    AddMul,
    /// `a·b − c`.
    MulSub,
    /// `c − a·b`.
    SubMul,
    Neg,
    Sin,
    Cos,
    Tan,
    Exp,
    Ln,
    Sqrt,
    Tanh,
    Atan,
}

/// Number of operation codes.
const CODES: usize = 17;

impl Code {
    pub(crate) fn of_unary(op: Unary) -> Self {
        match op {
            Unary::Neg => Code::Neg,
            Unary::Sin => Code::Sin,
            Unary::Cos => Code::Cos,
            Unary::Tan => Code::Tan,
            Unary::Exp => Code::Exp,
            Unary::Ln => Code::Ln,
            Unary::Sqrt => Code::Sqrt,
            Unary::Tanh => Code::Tanh,
            Unary::Atan => Code::Atan,
        }
    }
    pub(crate) fn of_binary(op: Binary) -> Self {
        match op {
            Binary::Add => Code::Add,
            Binary::Sub => Code::Sub,
            Binary::Mul => Code::Mul,
            Binary::Div => Code::Div,
        }
    }
    /// The operation on operands `a, b, c` (`b` and `c` unused by a
    /// one-operand code, `c` by a two-operand one), as the program's own
    /// operations compute it: a fused code rounds the product, then the sum.
    #[inline]
    fn apply<S: Scalar>(self, a: S, b: S, c: S) -> S {
        let unary = |op| unary_on(op, a);
        match self {
            Code::Add => binary_on(Binary::Add, a, b),
            Code::Sub => binary_on(Binary::Sub, a, b),
            Code::Mul => binary_on(Binary::Mul, a, b),
            Code::Div => binary_on(Binary::Div, a, b),
            Code::MulAdd => binary_on(Binary::Add, binary_on(Binary::Mul, a, b), c),
            Code::AddMul => binary_on(Binary::Add, c, binary_on(Binary::Mul, a, b)),
            Code::MulSub => binary_on(Binary::Sub, binary_on(Binary::Mul, a, b), c),
            Code::SubMul => binary_on(Binary::Sub, c, binary_on(Binary::Mul, a, b)),
            Code::Neg => unary(Unary::Neg),
            Code::Sin => unary(Unary::Sin),
            Code::Cos => unary(Unary::Cos),
            Code::Tan => unary(Unary::Tan),
            Code::Exp => unary(Unary::Exp),
            Code::Ln => unary(Unary::Ln),
            Code::Sqrt => unary(Unary::Sqrt),
            Code::Tanh => unary(Unary::Tanh),
            Code::Atan => unary(Unary::Atan),
        }
    }
}

/// The operand quadruples `[a, b, c, dst]` (`b = a` for a one-operand
/// operation, `c = a` for a two-operand one), as bytes when every register
/// index fits one.
#[derive(Clone, Debug, PartialEq)]
enum Ops {
    Small(Vec<[u8; 4]>),
    Wide(Vec<[u32; 4]>),
}

/// Registers a [`Ops::Small`] tape's register file always has.
const SMALL: usize = 256;

/// A program as register code (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Tape {
    inputs: usize,
    /// The first register after the inputs this tape uses: its constants
    /// start there, its temporaries follow them ([`Tape::above`]).
    base: usize,
    /// Constants, preloaded at registers `base ..`.
    constants: Vec<f64>,
    /// Length of the register file the tape indexes (the register file is
    /// longer for a small tape).
    registers: usize,
    ops: Ops,
    /// The runs, in order: a code and the number of its operations (the
    /// next ones in `ops`).
    runs: Vec<(Code, u32)>,
    /// The register of each output.
    outputs: Vec<u32>,
    /// A [`Ops::Small`] tape's operations as the word stream of its fast
    /// path (the same operations in the same order, several per word:
    /// module `pairs`); empty for a [`Ops::Wide`] one.
    words: Vec<pairs::Word>,
}

impl Tape {
    /// Lower `program` (see the module docs).
    ///
    /// # Panics
    /// If the register file would need more than 2³² − 1 registers.
    pub fn new(program: &Program) -> Self {
        Self::above(program, program.inputs)
    }

    /// [`Tape::new`] with the constants and temporaries in the registers
    /// from `base` on (`base` at least the program's inputs; the registers
    /// between the inputs and `base` are left alone): a second tape over the
    /// same inputs, placed above a first one's registers, shares one
    /// register file with it and keeps its own constants loaded beside the
    /// first's.
    ///
    /// # Panics
    /// If `base` is below the program's inputs, or as [`Tape::new`].
    pub fn above(program: &Program, base: usize) -> Self {
        assert!(base >= program.inputs, "a base below the inputs");
        let src = |o: Operand| match o {
            Operand::Input(k) => Src::Input(k),
            Operand::Const(v) => Src::Const(v),
            Operand::Temp(t) => Src::Temp(t),
        };
        let outputs: Vec<Src> = program.outputs.iter().map(|&o| src(o)).collect();
        lower(
            program.inputs,
            base,
            program.instrs.len(),
            |k| match program.instrs[k] {
                Instr::Unary(op, a) => (Code::of_unary(op), src(a), None),
                Instr::Binary(op, a, b) => (Code::of_binary(op), src(a), Some(src(b))),
            },
            &outputs,
        )
    }

    /// Length of the input vector (registers `0 .. inputs`).
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// Number of operations (a fused product and sum counts once).
    pub fn len(&self) -> usize {
        match &self.ops {
            Ops::Small(o) => o.len(),
            Ops::Wide(o) => o.len(),
        }
    }

    /// Whether there is no operation.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of runs of one operation code (see the module docs).
    pub fn run_count(&self) -> usize {
        self.runs.len()
    }

    /// Dispatches per evaluation: the words of a tape of byte-sized
    /// registers (module `pairs`), else the runs.
    pub fn dispatch_count(&self) -> usize {
        match self.ops {
            Ops::Small(_) => self.words.len(),
            Ops::Wide(_) => self.runs.len(),
        }
    }

    /// The critical path in operations: the longest sequence of operations
    /// each of which reads the previous one's result (1 for operations on
    /// inputs and constants alone, 0 for an empty tape). An operation that
    /// waits for an earlier result reads it from the register file, so on a
    /// current CPU each step of this path costs a store forwarded to a load
    /// on top of the operation's own latency (`benches/tape.rs` measures it).
    pub fn depth(&self) -> usize {
        let mut depth = vec![0usize; self.registers];
        let mut deepest = 0;
        let mut step = |[a, b, c, d]: [usize; 4]| {
            // A one- or two-operand operation repeats `a` in `b` and `c`.
            let k = 1 + depth[a].max(depth[b]).max(depth[c]);
            depth[d] = k;
            deepest = deepest.max(k);
        };
        match &self.ops {
            Ops::Small(o) => o.iter().for_each(|r| step(r.map(usize::from))),
            Ops::Wide(o) => o.iter().for_each(|r| step(r.map(|x| x as usize))),
        }
        deepest
    }

    /// Registers in use: inputs, constants and temporaries (and, for a tape
    /// placed [`Tape::above`] another, the other's registers below its base).
    pub fn registers_used(&self) -> usize {
        self.registers
    }

    /// Length of the register file [`Tape::run`] needs (at least
    /// [`Tape::registers_used`]; 256 for a tape of byte-sized registers).
    pub fn register_count(&self) -> usize {
        match self.ops {
            Ops::Small(_) => SMALL,
            Ops::Wide(_) => self.registers,
        }
    }

    /// Number of outputs.
    pub fn output_count(&self) -> usize {
        self.outputs.len()
    }

    /// The registers of the outputs, in order (see [`Tape::output_register`]).
    #[inline]
    pub fn output_registers(&self) -> &[u32] {
        &self.outputs
    }

    /// The register holding output `j` after [`Tape::run`].
    ///
    /// # Panics
    /// If `j` is not below [`Tape::output_count`].
    #[inline]
    pub fn output_register(&self, j: usize) -> usize {
        self.outputs[j] as usize
    }

    /// Bytes of the tape itself: operations, runs, constants and output map
    /// (the register file is `8 ·` [`Tape::register_count`] more).
    pub fn bytes(&self) -> usize {
        let ops = match &self.ops {
            Ops::Small(o) => o.len() * 4,
            Ops::Wide(o) => o.len() * 16,
        };
        ops + self.runs.len() * core::mem::size_of::<(Code, u32)>()
            + self.words.len() * core::mem::size_of::<pairs::Word>()
            + self.constants.len() * core::mem::size_of::<f64>()
            + self.outputs.len() * core::mem::size_of::<u32>()
    }

    /// A register file for this tape: zeros with the constants loaded.
    pub fn registers(&self) -> Vec<f64> {
        let mut regs = vec![0.0; self.register_count()];
        self.load_constants(&mut regs);
        regs
    }

    /// Write the constants into their registers.
    ///
    /// # Panics
    /// If `regs` is shorter than [`Tape::register_count`].
    pub fn load_constants(&self, regs: &mut [f64]) {
        regs[self.base..self.base + self.constants.len()].copy_from_slice(&self.constants);
    }

    /// Run every operation on `regs` (inputs written into `regs[..inputs]`,
    /// constants loaded by [`Tape::registers`] or [`Tape::load_constants`]);
    /// the outputs are then at [`Tape::output_register`]. Allocates nothing.
    ///
    /// # Panics
    /// If `regs` is shorter than [`Tape::register_count`].
    #[inline]
    pub fn run(&self, regs: &mut [f64]) {
        match &self.ops {
            Ops::Small(_) => {
                let file: &mut [f64; SMALL] = (&mut regs[..SMALL])
                    .try_into()
                    .expect("a register file of 256 entries");
                pairs::run(&self.words, file);
            }
            Ops::Wide(ops) => run::wide(&self.runs, ops, &mut regs[..self.registers]),
        }
    }

    /// Evaluate on `f64`: write `input`, run, read every output into `out`.
    ///
    /// # Panics
    /// If `input` has not [`Tape::inputs`] entries, `regs` is shorter than
    /// [`Tape::register_count`] (constants loaded) or `out` than the outputs.
    pub fn eval(&self, input: &[f64], regs: &mut [f64], out: &mut [f64]) {
        regs[..self.inputs].copy_from_slice(input);
        self.run(regs);
        for (o, &r) in out.iter_mut().zip(&self.outputs) {
            *o = regs[r as usize];
        }
    }

    /// Evaluate on any scalar, with the caller's register file `regs`
    /// (at least [`Tape::register_count`] entries; the constants are loaded
    /// on every call as [`Scalar::from_f64`]). On `f64` the result is
    /// [`Tape::eval`]'s; on dual numbers, the outputs' derivatives along the
    /// inputs' seeds.
    ///
    /// # Panics
    /// As [`Tape::eval`].
    pub fn eval_on<S: Scalar>(&self, input: &[S], regs: &mut [S], out: &mut [S]) {
        regs[..self.inputs].copy_from_slice(input);
        for (r, &c) in regs[self.base..].iter_mut().zip(&self.constants) {
            *r = S::from_f64(c);
        }
        run::generic(self, regs);
        for (o, &r) in out.iter_mut().zip(&self.outputs) {
            *o = regs[r as usize];
        }
    }
}
