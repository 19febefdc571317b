//! The fast path of a tape of byte-sized registers: its operations two at a
//! time, one dispatch per pair.
//!
//! The scheduled operations are cut, in their order, into *words*: two
//! consecutive arithmetic operations (`+ − × ÷`, the fused `a·b ± c`,
//! negation) become one word, an elementary function (or an arithmetic one
//! whose neighbour is a function) a word of its own. A word is nine bytes,
//! `[kind, a₁, b₁, c₁, d₁, a₂, b₂, c₂, d₂]`; `kind` is `9 · code₁ + code₂`
//! for a pair and `81 + code` for a single operation. The interpreter is one
//! `match` on the kind with an arm per pair of codes, each straight-line
//! code with both codes fixed at compile time, which the compiler makes a
//! jump table: one indirect jump per two operations, no test of an
//! operation code, and (an elementary function being a call anyway) the
//! functions share one arm out of line. Every register index is a byte
//! into the fixed 256-entry file, so nothing is bounds-checked.
//!
//! Dispatching per word rather than per run of one code (the other
//! interpreters, [`super::run`]) is what makes the law's tape cheap: its
//! runs are short (113 operations in 45 runs for the motor), and a run costs
//! about twenty instructions of bookkeeping on top of its operations; a
//! word costs five. Measured on the motor's tape (113 operations, a warm
//! loop): runs about 2030 instructions and 95 ns per evaluation, pairs
//! through a table of function pointers about 1300 and 95 ns, pairs
//! through the `match` about 1500 and 83 ns; one word per operation (with the previous result kept in a
//! register, along a schedule that follows the dependency chains) was
//! slower at 163 ns: the evaluation is bound by its dispatches, not by the
//! latency of its chains.
//!
//! **Bits.** Each handler performs its operations in order, each as the
//! program's own IEEE operation ([`Code::apply`]'s), so the words compute
//! what the operations compute, bit for bit.

use alloc::vec::Vec;

use super::{Code, SMALL};

/// A word: `[kind, a₁, b₁, c₁, d₁, a₂, b₂, c₂, d₂]` (module docs).
pub(super) type Word = [u8; 9];

/// Operation codes that pair (`Add` … `Neg`: the discriminants below 9).
const ARITHMETIC: u8 = 9;

/// First single-operation kind (`81 + code`).
const SINGLE: u8 = ARITHMETIC * ARITHMETIC;

/// Whether `code` pairs (an arithmetic code).
fn pairs(code: Code) -> bool {
    (code as u8) < ARITHMETIC
}

/// Cut `ops` (`[a, b, c, dst]` register bytes, with their codes, in schedule
/// order) into words (module docs).
pub(super) fn words(ops: impl IntoIterator<Item = (Code, [u8; 4])>) -> Vec<Word> {
    let mut out: Vec<Word> = Vec::new();
    // An arithmetic operation waiting for a partner.
    let mut pending: Option<(Code, [u8; 4])> = None;
    let single = |code: Code, [a, b, c, d]: [u8; 4]| [SINGLE + code as u8, a, b, c, d, 0, 0, 0, 0];
    for (code, regs) in ops {
        match pending.take() {
            Some((first, [a1, b1, c1, d1])) if pairs(code) => {
                let [a2, b2, c2, d2] = regs;
                let kind = first as u8 * ARITHMETIC + code as u8;
                out.push([kind, a1, b1, c1, d1, a2, b2, c2, d2]);
            }
            left => {
                if let Some((first, r)) = left {
                    out.push(single(first, r));
                }
                if pairs(code) {
                    pending = Some((code, regs));
                } else {
                    out.push(single(code, regs));
                }
            }
        }
    }
    if let Some((code, r)) = pending {
        out.push(single(code, r));
    }
    out
}

/// Run `words` on the register file.
#[inline]
pub(super) fn run(words: &[Word], regs: &mut [f64; SMALL]) {
    macro_rules! dispatch {
        ([$(($a:literal $b:literal $k:literal))*] [$(($c:literal $s:literal))*]) => {
            for w in words {
                match w[0] {
                    $( $k => pair::<$a, $b>(regs, w), )*
                    $( $s => single::<$c>(regs, w), )*
                    k => function(k, regs, w),
                }
            }
        };
    }
    dispatch!([(0 0 0) (0 1 1) (0 2 2) (0 3 3) (0 4 4) (0 5 5) (0 6 6) (0 7 7) (0 8 8) (1 0 9) (1 1 10) (1 2 11) (1 3 12) (1 4 13) (1 5 14) (1 6 15) (1 7 16) (1 8 17) (2 0 18) (2 1 19) (2 2 20) (2 3 21) (2 4 22) (2 5 23) (2 6 24) (2 7 25) (2 8 26) (3 0 27) (3 1 28) (3 2 29) (3 3 30) (3 4 31) (3 5 32) (3 6 33) (3 7 34) (3 8 35) (4 0 36) (4 1 37) (4 2 38) (4 3 39) (4 4 40) (4 5 41) (4 6 42) (4 7 43) (4 8 44) (5 0 45) (5 1 46) (5 2 47) (5 3 48) (5 4 49) (5 5 50) (5 6 51) (5 7 52) (5 8 53) (6 0 54) (6 1 55) (6 2 56) (6 3 57) (6 4 58) (6 5 59) (6 6 60) (6 7 61) (6 8 62) (7 0 63) (7 1 64) (7 2 65) (7 3 66) (7 4 67) (7 5 68) (7 6 69) (7 7 70) (7 8 71) (8 0 72) (8 1 73) (8 2 74) (8 3 75) (8 4 76) (8 5 77) (8 6 78) (8 7 79) (8 8 80)] [(0 81) (1 82) (2 83) (3 84) (4 85) (5 86) (6 87) (7 88) (8 89)]);
}

/// The arithmetic operation of code `C` on registers `a, b, c → d`.
#[inline(always)]
fn op<const C: u8>(regs: &mut [f64; SMALL], a: u8, b: u8, c: u8, d: u8) {
    let (a, b, c) = (
        regs[usize::from(a)],
        regs[usize::from(b)],
        regs[usize::from(c)],
    );
    // The discriminants of `Code` (asserted by the `codes_are_numbered` test).
    regs[usize::from(d)] = match C {
        0 => a + b,
        1 => a - b,
        2 => a * b,
        3 => a / b,
        4 => a * b + c,
        5 => c + a * b,
        6 => a * b - c,
        7 => c - a * b,
        8 => -a,
        _ => unreachable!("code {C} does not pair"),
    };
}

/// The codes by discriminant.
const CODES: [Code; 17] = [
    Code::Add,
    Code::Sub,
    Code::Mul,
    Code::Div,
    Code::MulAdd,
    Code::AddMul,
    Code::MulSub,
    Code::SubMul,
    Code::Neg,
    Code::Sin,
    Code::Cos,
    Code::Tan,
    Code::Exp,
    Code::Ln,
    Code::Sqrt,
    Code::Tanh,
    Code::Atan,
];

/// Two arithmetic operations, codes `A` then `B`.
#[inline(always)]
fn pair<const A: u8, const B: u8>(regs: &mut [f64; SMALL], w: &Word) {
    op::<A>(regs, w[1], w[2], w[3], w[4]);
    op::<B>(regs, w[5], w[6], w[7], w[8]);
}

/// One operation of code `C`.
#[inline(always)]
fn single<const C: u8>(regs: &mut [f64; SMALL], w: &Word) {
    op::<C>(regs, w[1], w[2], w[3], w[4]);
}

/// A word of one elementary function (kind `81 + code`, code ≥ 9), out
/// of the arithmetic's way.
#[inline(never)]
fn function(kind: u8, regs: &mut [f64; SMALL], w: &Word) {
    let code = usize::from(kind)
        .checked_sub(usize::from(SINGLE))
        .and_then(|c| CODES.get(c))
        .unwrap_or_else(|| unreachable!("no tape word has kind {kind}"));
    let a = regs[usize::from(w[1])];
    regs[usize::from(w[4])] = code.apply(a, a, a);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_numbered() {
        for (k, &code) in CODES.iter().enumerate() {
            assert_eq!(code as usize, k, "{code:?}");
            assert_eq!(pairs(code), k < 9, "{code:?}");
        }
    }

    #[test]
    fn each_handler_computes_its_codes() {
        let ops = [
            (Code::Mul, [0, 1, 0, 3]),
            (Code::Sin, [3, 3, 3, 4]),
            (Code::SubMul, [0, 1, 2, 5]),
            (Code::Div, [5, 1, 5, 6]),
            (Code::Neg, [6, 6, 6, 7]),
        ];
        let w = words(ops);
        assert_eq!(w.len(), 4, "Mul | Sin | SubMul+Div | Neg");
        let mut regs = [0.0; SMALL];
        regs[..3].copy_from_slice(&[1.5, -2.25, 0.75]);
        run(&w, &mut regs);
        let (a, b, c) = (1.5f64, -2.25f64, 0.75f64);
        let m = a * b;
        let s = libm::sin(m);
        let sm = c - a * b;
        let dv = sm / b;
        let want = [m, s, sm, dv, -dv];
        for (k, &v) in want.iter().enumerate() {
            assert_eq!(regs[3 + k].to_bits(), v.to_bits(), "register {}", 3 + k);
        }
    }
}
