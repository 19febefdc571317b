//! The interpreters: one dispatch per run, then a branch-free loop over the
//! run's operand triples (see the [module docs](super)).

use super::{Code, Ops, Tape, SMALL};
use crate::graph::program::{binary_on, unary_on};
use crate::Scalar;

/// One run of `code` over `ops`, registers indexed by `$ix` in `$regs`.
macro_rules! run_of {
    ($code:expr, $ops:expr, $regs:expr, $ix:expr) => {{
        let regs = $regs;
        match $code {
            Code::Add => {
                for &[a, b, d] in $ops {
                    regs[$ix(d)] = regs[$ix(a)] + regs[$ix(b)];
                }
            }
            Code::Sub => {
                for &[a, b, d] in $ops {
                    regs[$ix(d)] = regs[$ix(a)] - regs[$ix(b)];
                }
            }
            Code::Mul => {
                for &[a, b, d] in $ops {
                    regs[$ix(d)] = regs[$ix(a)] * regs[$ix(b)];
                }
            }
            Code::Div => {
                for &[a, b, d] in $ops {
                    regs[$ix(d)] = regs[$ix(a)] / regs[$ix(b)];
                }
            }
            Code::Neg => {
                for &[a, _, d] in $ops {
                    regs[$ix(d)] = -regs[$ix(a)];
                }
            }
            code => {
                for &[a, _, d] in $ops {
                    regs[$ix(d)] = function(code, regs[$ix(a)]);
                }
            }
        }
    }};
}

/// A tape of byte-sized registers on its fixed 256-entry file: every index
/// is in bounds by its type.
pub(super) fn small(runs: &[(Code, u32)], ops: &[[u8; 3]], regs: &mut [f64; SMALL]) {
    let mut start = 0usize;
    for &(code, end) in runs {
        let run = &ops[start..end as usize];
        start = end as usize;
        run_of!(code, run, &mut *regs, |r: u8| r as usize);
    }
}

/// A tape of `u32` registers.
pub(super) fn wide(runs: &[(Code, u32)], ops: &[[u32; 3]], regs: &mut [f64]) {
    let mut start = 0usize;
    for &(code, end) in runs {
        let run = &ops[start..end as usize];
        start = end as usize;
        run_of!(code, run, &mut *regs, |r: u32| r as usize);
    }
}

/// Any scalar (not the fast path: a match per operation).
pub(super) fn generic<S: Scalar>(tape: &Tape, regs: &mut [S]) {
    let mut start = 0usize;
    for &(code, end) in &tape.runs {
        let (start_k, end_k) = (start, end as usize);
        start = end_k;
        for k in start_k..end_k {
            let [a, b, d] = match &tape.ops {
                Ops::Small(o) => o[k].map(usize::from),
                Ops::Wide(o) => o[k].map(|r| r as usize),
            };
            regs[d] = match code.instr() {
                Ok(op) => binary_on(op, regs[a], regs[b]),
                Err(op) => unary_on(op, regs[a]),
            };
        }
    }
}

/// The elementary functions, out of the arithmetic's way.
#[inline(never)]
fn function(code: Code, a: f64) -> f64 {
    match code.instr() {
        Err(op) => unary_on(op, a),
        Ok(op) => binary_on(op, a, a),
    }
}
