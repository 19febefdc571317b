//! The interpreters: one dispatch per run, then a branch-free loop over the
//! run's operand quadruples (see the [module docs](super)).

use super::{Code, Ops, Tape};
use crate::Scalar;

/// One run of `code` over `ops`, registers indexed by `$ix` in `$regs`.
macro_rules! run_of {
    ($code:expr, $ops:expr, $regs:expr, $ix:expr, $functions:ident) => {{
        let regs = $regs;
        match $code {
            Code::Add => {
                for &[a, b, _, d] in $ops {
                    regs[$ix(d)] = regs[$ix(a)] + regs[$ix(b)];
                }
            }
            Code::Sub => {
                for &[a, b, _, d] in $ops {
                    regs[$ix(d)] = regs[$ix(a)] - regs[$ix(b)];
                }
            }
            Code::Mul => {
                for &[a, b, _, d] in $ops {
                    regs[$ix(d)] = regs[$ix(a)] * regs[$ix(b)];
                }
            }
            Code::MulAdd => {
                for &[a, b, c, d] in $ops {
                    regs[$ix(d)] = regs[$ix(a)] * regs[$ix(b)] + regs[$ix(c)];
                }
            }
            Code::AddMul => {
                for &[a, b, c, d] in $ops {
                    regs[$ix(d)] = regs[$ix(c)] + regs[$ix(a)] * regs[$ix(b)];
                }
            }
            Code::MulSub => {
                for &[a, b, c, d] in $ops {
                    regs[$ix(d)] = regs[$ix(a)] * regs[$ix(b)] - regs[$ix(c)];
                }
            }
            Code::SubMul => {
                for &[a, b, c, d] in $ops {
                    regs[$ix(d)] = regs[$ix(c)] - regs[$ix(a)] * regs[$ix(b)];
                }
            }
            Code::Div => {
                for &[a, b, _, d] in $ops {
                    regs[$ix(d)] = regs[$ix(a)] / regs[$ix(b)];
                }
            }
            Code::Neg => {
                for &[a, _, _, d] in $ops {
                    regs[$ix(d)] = -regs[$ix(a)];
                }
            }
            code => $functions(code, $ops, regs),
        }
    }};
}

/// A tape of `u32` registers.
pub(super) fn wide(runs: &[(Code, u32)], ops: &[[u32; 4]], regs: &mut [f64]) {
    let mut rest = ops;
    for &(code, len) in runs {
        let (run, tail) = rest.split_at(len as usize);
        rest = tail;
        run_of!(code, run, &mut *regs, |r: u32| r as usize, functions_wide);
    }
}

/// Any scalar (not the fast path: a match per operation).
pub(super) fn generic<S: Scalar>(tape: &Tape, regs: &mut [S]) {
    let mut start = 0usize;
    for &(code, len) in &tape.runs {
        let (start_k, end_k) = (start, start + len as usize);
        start = end_k;
        for k in start_k..end_k {
            let [a, b, c, d] = match &tape.ops {
                Ops::Small(o) => o[k].map(usize::from),
                Ops::Wide(o) => o[k].map(|r| r as usize),
            };
            regs[d] = code.apply(regs[a], regs[b], regs[c]);
        }
    }
}

/// A run of elementary functions on a `u32`-register tape, out of the
/// arithmetic's way (the dispatch loop keeps its registers).
#[inline(never)]
fn functions_wide(code: Code, ops: &[[u32; 4]], regs: &mut [f64]) {
    for &[a, _, _, d] in ops {
        let a = regs[a as usize];
        regs[d as usize] = code.apply(a, a, a);
    }
}
