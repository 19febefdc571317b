//! The fast path of a tape of byte-sized registers: its operations a few
//! at a time, one dispatch per *word*.
//!
//! The scheduled operations are cut, in their order, into words of one
//! fixed size ([`Word`]): a kind byte, then the `[a, b, c, d]` register
//! bytes of each of the word's operations (room for eight; the handler of
//! a kind reads as many as its kind has). A word is
//!
//! - a *run*: 3 to 8 consecutive operations of one arithmetic code (`+ −
//!   × ÷`, the fused `a·b ± c`, negation), kind `SPAN + 6 · code + (len −
//!   3)`;
//! - a *pair*: two consecutive arithmetic operations, kind `9 · code₁ +
//!   code₂`;
//! - a *single* arithmetic operation (kind `81 + code`) or an elementary
//!   function (kind `81 + code`, code ≥ 9);
//! - a *sincos*: a sine and a cosine of one register, next to each other
//!   (the schedule puts them so), as one `libm::sincos` (its values, without
//!   its branches on the argument: module `sincos`).
//!
//! The cut is greedy: a stretch of at least three operations of one code
//! becomes a run (the scheduler groups the ready operations by code, so
//! such stretches are common: the motor's 113 operations make 37 words,
//! where pairs alone made 58), other arithmetic operations pair with the
//! next one. The interpreter is one `match` on the kind with an arm per
//! kind, each straight-line code with its codes and its length fixed at
//! compile time, which the compiler makes a jump table: one indirect jump
//! per word, no test of an operation code, no loop counter, and (an
//! elementary function being a call anyway) the functions share one arm
//! out of line. Every register index is a byte into the fixed 256-entry
//! file and every operand byte sits at a fixed offset in its fixed-size
//! word, so nothing is bounds-checked: the loop over the words is a plain
//! slice iteration (a shorter word leaves its tail unused, which costs a
//! little cache, not instructions).
//!
//! Dispatching per word rather than per run of one code with a counted
//! loop (the other interpreters, [`super::run`]) is what makes the law's
//! tape cheap: a counted run costs about twenty instructions of
//! bookkeeping on top of its operations; a word about five. The
//! evaluation is bound by its dispatches, not by the latency of its
//! chains: on the motor's tape (a warm loop) runs took about 2030
//! instructions and 95 ns per evaluation, pairs through a table of
//! function pointers about 1300 and 95 ns, pairs through the `match` about
//! 1500 and 83 ns; one word per operation (with the previous result kept
//! in a register, along a schedule that follows the dependency chains)
//! was slower at 163 ns. Fewer dispatches also leave the indirect-branch
//! predictor fewer targets to learn: a sample whose elementary functions
//! take other branches (another quadrant of `sin`) disturbs the history
//! it predicts the next words from.
//!
//! **Bits.** Each handler performs its operations in order, each as the
//! program's own IEEE operation ([`Code::apply`]'s), so the words compute
//! what the operations compute, bit for bit.

use alloc::vec::Vec;

use super::{Code, SMALL};

/// Operation codes that pair (`Add` … `Neg`: the discriminants below 9).
const ARITHMETIC: u8 = 9;

/// First single-operation kind (`81 + code`).
const SINGLE: u8 = ARITHMETIC * ARITHMETIC;

/// First run kind (after the singles and the functions).
const SPAN: u8 = SINGLE + 17;

/// The kind of a `sincos` word: a sine and a cosine of one operand (after
/// the run kinds), `[a, a, a, d_sin]` then `[a, a, a, d_cos]`.
const SINCOS: u8 = SPAN + ARITHMETIC * RUN_LENGTHS;

/// The shortest and the longest run.
const RUN_MIN: usize = 3;
const RUN_MAX: usize = 8;

/// Run lengths per code.
const RUN_LENGTHS: u8 = (RUN_MAX - RUN_MIN + 1) as u8;

/// Whether `code` pairs (an arithmetic code).
fn pairs(code: Code) -> bool {
    (code as u8) < ARITHMETIC
}

/// One word: its kind and the register bytes of up to [`RUN_MAX`]
/// operations (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Word {
    kind: u8,
    regs: [u8; 4 * RUN_MAX],
}

impl Word {
    /// Whether this is a `sincos` word.
    #[cfg(test)]
    pub(super) fn is_sincos(&self) -> bool {
        self.kind == SINCOS
    }

    /// A word of kind `kind` on the operations `ops` (at most [`RUN_MAX`]).
    fn of<'a>(kind: u8, ops: impl IntoIterator<Item = &'a [u8; 4]>) -> Self {
        let mut regs = [0u8; 4 * RUN_MAX];
        for (slot, r) in regs.chunks_exact_mut(4).zip(ops) {
            slot.copy_from_slice(r);
        }
        Self { kind, regs }
    }
}

/// Cut `ops` (`[a, b, c, dst]` register bytes, with their codes, in schedule
/// order) into words (module docs).
pub(super) fn words(ops: impl IntoIterator<Item = (Code, [u8; 4])>) -> Vec<Word> {
    let ops: Vec<(Code, [u8; 4])> = ops.into_iter().collect();
    let mut out: Vec<Word> = Vec::new();
    let mut i = 0;
    while i < ops.len() {
        let (code, regs) = ops[i];
        if let Some(word) = sincos(&ops[i..]) {
            out.push(word);
            i += 2;
            continue;
        }
        if !pairs(code) {
            out.push(Word::of(SINGLE + code as u8, [&regs]));
            i += 1;
            continue;
        }
        let stretch = ops[i..]
            .iter()
            .take(RUN_MAX)
            .take_while(|(c, _)| *c == code)
            .count();
        if stretch >= RUN_MIN {
            let kind = SPAN + code as u8 * RUN_LENGTHS + (stretch - RUN_MIN) as u8;
            out.push(Word::of(kind, ops[i..i + stretch].iter().map(|(_, r)| r)));
            i += stretch;
        } else if let Some(&(second, r2)) = ops.get(i + 1).filter(|(c, _)| pairs(*c)) {
            out.push(Word::of(
                code as u8 * ARITHMETIC + second as u8,
                [&regs, &r2],
            ));
            i += 2;
        } else {
            out.push(Word::of(SINGLE + code as u8, [&regs]));
            i += 1;
        }
    }
    out
}

/// A `sincos` word when `ops` starts with a sine and a cosine (either
/// order) of one register, the first not overwriting it.
fn sincos(ops: &[(Code, [u8; 4])]) -> Option<Word> {
    let [(c1, r1), (c2, r2), ..] = *ops else {
        return None;
    };
    let (sin, cos) = match (c1, c2) {
        (Code::Sin, Code::Cos) => (r1, r2),
        (Code::Cos, Code::Sin) => (r2, r1),
        _ => return None,
    };
    (r1[0] == r2[0] && r1[3] != r1[0]).then(|| Word::of(SINCOS, [&sin, &cos]))
}

/// Run the words on the register file.
#[inline]
pub(super) fn run(words: &[Word], regs: &mut [f64; SMALL]) {
    macro_rules! dispatch {
        ([$(($a:literal $b:literal $k:literal))*] [$(($c:literal $s:literal))*]
         [$(($rc:literal $rl:literal $rk:literal))*]) => {
            for word in words {
                let w = &word.regs;
                match word.kind {
                    $( $k => pair::<$a, $b>(regs, w), )*
                    $( $s => span::<$c, 1>(regs, w), )*
                    $( $rk => span::<$rc, $rl>(regs, w), )*
                    SINCOS => sin_cos(regs, w),
                    k => function(k, regs, w),
                }
            }
        };
    }
    dispatch!([(0 0 0) (0 1 1) (0 2 2) (0 3 3) (0 4 4) (0 5 5) (0 6 6) (0 7 7) (0 8 8) (1 0 9) (1 1 10) (1 2 11) (1 3 12) (1 4 13) (1 5 14) (1 6 15) (1 7 16) (1 8 17) (2 0 18) (2 1 19) (2 2 20) (2 3 21) (2 4 22) (2 5 23) (2 6 24) (2 7 25) (2 8 26) (3 0 27) (3 1 28) (3 2 29) (3 3 30) (3 4 31) (3 5 32) (3 6 33) (3 7 34) (3 8 35) (4 0 36) (4 1 37) (4 2 38) (4 3 39) (4 4 40) (4 5 41) (4 6 42) (4 7 43) (4 8 44) (5 0 45) (5 1 46) (5 2 47) (5 3 48) (5 4 49) (5 5 50) (5 6 51) (5 7 52) (5 8 53) (6 0 54) (6 1 55) (6 2 56) (6 3 57) (6 4 58) (6 5 59) (6 6 60) (6 7 61) (6 8 62) (7 0 63) (7 1 64) (7 2 65) (7 3 66) (7 4 67) (7 5 68) (7 6 69) (7 7 70) (7 8 71) (8 0 72) (8 1 73) (8 2 74) (8 3 75) (8 4 76) (8 5 77) (8 6 78) (8 7 79) (8 8 80)] [(0 81) (1 82) (2 83) (3 84) (4 85) (5 86) (6 87) (7 88) (8 89)]
    [(0 3 98) (0 4 99) (0 5 100) (0 6 101) (0 7 102) (0 8 103) (1 3 104) (1 4 105) (1 5 106) (1 6 107) (1 7 108) (1 8 109) (2 3 110) (2 4 111) (2 5 112) (2 6 113) (2 7 114) (2 8 115) (3 3 116) (3 4 117) (3 5 118) (3 6 119) (3 7 120) (3 8 121) (4 3 122) (4 4 123) (4 5 124) (4 6 125) (4 7 126) (4 8 127) (5 3 128) (5 4 129) (5 5 130) (5 6 131) (5 7 132) (5 8 133) (6 3 134) (6 4 135) (6 5 136) (6 6 137) (6 7 138) (6 8 139) (7 3 140) (7 4 141) (7 5 142) (7 6 143) (7 7 144) (7 8 145) (8 3 146) (8 4 147) (8 5 148) (8 6 149) (8 7 150) (8 8 151)]);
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

/// The register bytes of a word.
type Operands = [u8; 4 * RUN_MAX];

/// Two arithmetic operations, codes `A` then `B`.
#[inline(always)]
fn pair<const A: u8, const B: u8>(regs: &mut [f64; SMALL], w: &Operands) {
    op::<A>(regs, w[0], w[1], w[2], w[3]);
    op::<B>(regs, w[4], w[5], w[6], w[7]);
}

/// `N` operations of code `C` (a single one for `N = 1`).
#[inline(always)]
fn span<const C: u8, const N: usize>(regs: &mut [f64; SMALL], w: &Operands) {
    for k in 0..N {
        op::<C>(regs, w[4 * k], w[4 * k + 1], w[4 * k + 2], w[4 * k + 3]);
    }
}

/// A `sincos` word: `libm::sincos`'s values (computed by selections rather
/// than branches on the argument, module `sincos`), whose sine and cosine
/// are `libm::sin`'s and `libm::cos`'s bit for bit (the same reduction and
/// kernels; where their small-argument cut-offs differ, `sin` returns `x`
/// and `sincos`'s kernel rounds to `x`; the
/// `a_sine_and_cosine_of_one_operand_are_one_sincos` test checks both
/// ranges), out of line.
#[inline(never)]
fn sin_cos(regs: &mut [f64; SMALL], w: &Operands) {
    let (s, c) = super::sincos::sincos(regs[usize::from(w[0])]);
    regs[usize::from(w[3])] = s;
    regs[usize::from(w[7])] = c;
}

/// A word of one elementary function (kind `81 + code`, code ≥ 9), out
/// of the arithmetic's way.
#[inline(never)]
fn function(kind: u8, regs: &mut [f64; SMALL], w: &Operands) {
    let code = usize::from(kind)
        .checked_sub(usize::from(SINGLE))
        .and_then(|c| CODES.get(c))
        .filter(|c| !pairs(**c))
        .unwrap_or_else(|| unreachable!("no tape word has kind {kind}"));
    let a = regs[usize::from(w[0])];
    regs[usize::from(w[3])] = code.apply(a, a, a);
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

    /// A sine and a cosine of one register (either order) make one word
    /// whose results are `libm::sin`'s and `libm::cos`'s bit for bit, at
    /// arguments in every quadrant and past the reduction's thresholds; a
    /// sine whose result overwrites its operand, or of another register,
    /// stays a word of its own.
    #[test]
    fn a_sine_and_cosine_of_one_operand_are_one_sincos() {
        let both = words([(Code::Sin, [0, 0, 0, 1]), (Code::Cos, [0, 0, 0, 2])]);
        let swapped = words([(Code::Cos, [0, 0, 0, 2]), (Code::Sin, [0, 0, 0, 1])]);
        assert_eq!(both.len(), 1);
        assert_eq!(both, swapped, "the word does not depend on the order");
        let apart = words([(Code::Sin, [0, 0, 0, 1]), (Code::Cos, [3, 3, 3, 2])]);
        let clobbered = words([(Code::Sin, [0, 0, 0, 0]), (Code::Cos, [0, 0, 0, 2])]);
        assert_eq!((apart.len(), clobbered.len()), (2, 2));
        // ±1.2e-8: between sincos's cut-off 2⁻²⁷√2 and sin's 2⁻²⁶.
        let args = [
            0.3, -0.7, 1.0, 2.5, -3.9, 5.5, 1e-9, 1.2e-8, -1.2e-8, 123.456, -1e6, 3.0e9, 1e300,
        ];
        for x in args {
            let mut regs = [0.0; SMALL];
            regs[0] = x;
            run(&both, &mut regs);
            assert_eq!(regs[1].to_bits(), libm::sin(x).to_bits(), "sin({x})");
            assert_eq!(regs[2].to_bits(), libm::cos(x).to_bits(), "cos({x})");
            let mut regs = [0.0; SMALL];
            regs[0] = x;
            run(&clobbered, &mut regs);
            assert_eq!(regs[2].to_bits(), libm::cos(libm::sin(x)).to_bits());
        }
    }

    /// Stretches of every arithmetic code and of every length from 1 to 11
    /// (runs of each length, a longest run followed by a shorter one,
    /// pairs, singles), with a function between some of them: the words
    /// compute what the operations compute one by one, bit for bit.
    #[test]
    fn runs_compute_their_operations_in_order() {
        let mut ops = Vec::new();
        let mut dst = 8u8;
        for code in &CODES[..9] {
            for len in 1..=11 {
                for _ in 0..len {
                    // Read the last results, so that the order matters.
                    let (a, b, c) = (dst - 1, dst - 3, dst - 5);
                    ops.push((*code, [a, b, c, dst]));
                    dst = if dst == 250 { 8 } else { dst + 1 };
                }
                if len % 4 == 0 {
                    ops.push((Code::Sin, [dst - 1, dst - 1, dst - 1, dst]));
                    dst = if dst == 250 { 8 } else { dst + 1 };
                }
            }
        }
        let stream = words(ops.iter().copied());
        assert!(stream.len() < ops.len() / 2, "runs take several operations");
        let init: Vec<f64> = (0..SMALL).map(|k| 0.37 + 0.011 * k as f64).collect();
        let mut regs: [f64; SMALL] = init.clone().try_into().expect("256");
        let mut want: [f64; SMALL] = init.try_into().expect("256");
        run(&stream, &mut regs);
        for (code, [a, b, c, d]) in ops {
            let (a, b, c) = (
                want[usize::from(a)],
                want[usize::from(b)],
                want[usize::from(c)],
            );
            want[usize::from(d)] = code.apply(a, b, c);
        }
        for (k, (r, w)) in regs.iter().zip(&want).enumerate() {
            assert_eq!(r.to_bits(), w.to_bits(), "register {k}");
        }
    }
}
