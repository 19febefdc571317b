//! The tape's `sincos`: [`libm::sincos`]'s values, bit for bit, computed
//! without branching on the argument for the arguments a control law meets.
//!
//! **Why.** The interpreter dispatches each word through one indirect jump
//! (module `pairs`), which the processor predicts from the history of the
//! branches before it. `libm::sincos` branches on its argument: on `|x|`
//! against π/4, on the range of the argument reduction (the multiples of
//! π/2 up to 9π/4 each have a case of their own), on its sign and on the
//! quadrant. A sample whose argument falls in another range than the last
//! one's takes other branches there, which changes the history the words
//! after it are predicted from, and the dispatches mispredict until the
//! history has forgotten it. Controllers stepped from varied states (the
//! motor bench's seeded rows, whose `y` and so whose `2πy/p` vary from
//! sample to sample) paid for it, where the generated code, which has no
//! indirect jumps, barely does.
//!
//! **How.** The same operations as `libm::sincos` (FreeBSD's `s_sin.c`,
//! `e_rem_pio2.c`, `k_sin.c` and `k_cos.c`), with the choices between them
//! made by selecting values instead of jumping:
//!
//! - the reduction `x = n·π/2 + (y₀ + y₁)` for `|x| ≤ 2²⁰·π/2`: `libm`'s
//!   cases for `|x| ≤ 9π/4` subtract `n·pio2_1` and `n·pio2_1t` with the `n`
//!   its thresholds on the high word give, its medium case the same with
//!   `n = rint(x·2/π)`; both are one formula here, `n` selected, and `n = 0`
//!   for `|x| ≤ π/4` (where `x − 0·pio2_1` is `x` and `y₁` is `0`);
//! - the kernels: `k_cos(y₀, y₁)` is one formula; `libm` calls `k_sin`
//!   with `iy = 0` for `|x| ≤ π/4` and `iy = 1` after a reduction, whose two
//!   last lines are both computed here from the same polynomial and one is
//!   selected (and `(x, 1)` below `2⁻²⁷·√2`, as `libm` returns);
//! - the quadrant `n mod 4`: a swap of the two values and two sign flips
//!   (`−s` is a flip of the sign bit, as `libm`'s negation is).
//!
//! Every selection is made on integers (bit patterns and masks), so that
//! the compiler has no floating-point select to turn back into a branch.
//! - the medium case's second reduction (when the first cancelled more
//!   than 16 bits): computed for every argument, its values selected.
//!
//! The arguments this does not cover go to `libm::sincos` itself, through
//! the one branch left, which a law's arguments rarely take: `|x| ≥
//! 2²⁰·π/2`, infinities and NaN; the four high words within `libm`'s small
//! cases that it sends to its medium case (those of π/2, π, 3π/2 and 2π);
//! and the medium arguments whose second reduction cancels more than
//! 49 bits, which `libm` reduces a third time.
//! The `libm_bits_everywhere` test compares with `libm::sincos` bit for bit
//! over every range and at every threshold.
//!
//! The constants and kernels are FreeBSD's (through `libm`), under its
//! notice: *Copyright (C) 1993 by Sun Microsystems, Inc. All rights
//! reserved. Developed at SunPro, a Sun Microsystems, Inc. business.
//! Permission to use, copy, modify, and distribute this software is freely
//! granted, provided that this notice is preserved.*

/// `0x1.8p52`: adding and subtracting it rounds to an integer (the medium
/// reduction's `rint`, in round-to-nearest).
const TO_INT: f64 = 1.5 / f64::EPSILON;
/// 2/π (each constant by its bit pattern, as FreeBSD gives them).
const INV_PIO2: f64 = f64::from_bits(0x3fe4_5f30_6dc9_c883);
/// The first 33 bits of π/2.
const PIO2_1: f64 = f64::from_bits(0x3ff9_21fb_5440_0000);
/// π/2 − [`PIO2_1`].
const PIO2_1T: f64 = f64::from_bits(0x3dd0_b461_1a62_6331);
/// The next 33 bits of π/2.
const PIO2_2: f64 = f64::from_bits(0x3dd0_b461_1a60_0000);
/// π/2 − ([`PIO2_1`] + [`PIO2_2`]).
const PIO2_2T: f64 = f64::from_bits(0x3ba3_198a_2e03_7073);

// The kernels' polynomial coefficients (k_sin.c, k_cos.c), by bit pattern.
const S1: f64 = f64::from_bits(0xbfc5_5555_5555_5549);
const S2: f64 = f64::from_bits(0x3f81_1111_1110_f8a6);
const S3: f64 = f64::from_bits(0xbf2a_01a0_19c1_61d5);
const S4: f64 = f64::from_bits(0x3ec7_1de3_57b1_fe7d);
const S5: f64 = f64::from_bits(0xbe5a_e5e6_8a2b_9ceb);
const S6: f64 = f64::from_bits(0x3de5_d93a_5acf_d57c);

const C1: f64 = f64::from_bits(0x3fa5_5555_5555_554c);
const C2: f64 = f64::from_bits(0xbf56_c16c_16c1_5177);
const C3: f64 = f64::from_bits(0x3efa_01a0_19cb_1590);
const C4: f64 = f64::from_bits(0xbe92_7e4f_809c_52ad);
const C5: f64 = f64::from_bits(0x3e21_ee9e_bdb4_b1c4);
const C6: f64 = f64::from_bits(0xbda8_fae9_be88_38d4);

/// `a` where `take` is all ones, `b` where it is zero (bit patterns).
#[inline(always)]
fn pick(take: u64, a: u64, b: u64) -> u64 {
    (a & take) | (b & !take)
}

/// All ones when `c`, else zero.
#[inline(always)]
fn mask(c: bool) -> u64 {
    u64::from(c).wrapping_neg()
}

/// `(sin x, cos x)`, the bits of `libm::sincos(x)` (module docs).
#[inline]
pub(super) fn sincos(x: f64) -> (f64, f64) {
    selected(x).unwrap_or_else(|| libm::sincos(x))
}

/// [`sincos`] by selections, `None` for the arguments left to `libm`.
#[inline(always)]
fn selected(x: f64) -> Option<(f64, f64)> {
    let ix = ((x.to_bits() >> 32) as u32) & 0x7fff_ffff;
    let negative = x.is_sign_negative();
    // libm's small reduction cases (π/4 < |x| ≤ 9π/4), less the high words
    // it sends to its medium case (π/2 and π by one test, 3π/2, 2π).
    let small = (ix > 0x3fe9_21fb) & (ix <= 0x401c_463b);
    let small_to_medium = ((ix <= 0x400f_6a7a) & ((ix & 0xf_ffff) == 0x9_21fb))
        | (ix == 0x4012_d97c)
        | (ix == 0x4019_21fb);
    let medium = (ix > 0x401c_463b) & (ix < 0x4139_21fb);
    let within = ix <= 0x3fe9_21fb;
    // n for the small cases, from libm's thresholds, with x's sign.
    let n_small =
        1 + u32::from(ix > 0x4002_d97c) + u32::from(ix > 0x400f_6a7a) + u32::from(ix > 0x4015_fdbc);
    let n_small = f64::from_bits(f64::from(n_small).to_bits() | (u64::from(negative) << 63));
    // n for the medium case: rint(x·2/π).
    let n_medium = (x * INV_PIO2 + TO_INT) - TO_INT;
    let f_n = f64::from_bits(pick(
        mask(small),
        n_small.to_bits(),
        pick(mask(medium), n_medium.to_bits(), 0),
    ));
    let r = x - f_n * PIO2_1;
    let w = f_n * PIO2_1T;
    let y0 = r - w;
    // libm's medium case reduces a second time when the first reduction
    // cancelled more than 16 bits (and a third past 49, left to libm).
    let exponent = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i32;
    let ex = (ix >> 20) as i32;
    let again = mask(medium & (ex - exponent(y0) > 16));
    let w2 = f_n * PIO2_2;
    let r2 = r - w2;
    let w2 = f_n * PIO2_2T - ((r - r2) - w2);
    let y0_2 = r2 - w2;
    let third = (again != 0) & (ex - exponent(y0_2) > 49);
    if !(within | small | medium) | (small & small_to_medium) | third {
        return None;
    }
    // Opaque to the optimiser, which would otherwise turn these three
    // selections back into a branch on the test above.
    let again = core::hint::black_box(again);
    let r = f64::from_bits(pick(again, r2.to_bits(), r.to_bits()));
    let w = f64::from_bits(pick(again, w2.to_bits(), w.to_bits()));
    let y0 = f64::from_bits(pick(again, y0_2.to_bits(), y0.to_bits()));
    let y1 = (r - y0) - w;
    // The kernels on (y₀, y₁): k_sin's two endings, k_cos.
    let z = y0 * y0;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * y0;
    let sin_direct = y0 + v * (S1 + z * r);
    let sin_reduced = y0 - ((z * (0.5 * y1 - v * r) - y1) - v * S1);
    let rc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let wc = 1.0 - hz;
    let cos = wc + (((1.0 - wc) - hz) + (z * rc - y0 * y1));
    // |x| ≤ π/4: k_sin with iy = 0, and (x, 1) below 2⁻²⁷·√2.
    let tiny = mask(ix < 0x3e46_a09e);
    let within = mask(within);
    let s = pick(
        within,
        pick(tiny, x.to_bits(), sin_direct.to_bits()),
        sin_reduced.to_bits(),
    );
    let c = pick(within & tiny, 1.0f64.to_bits(), cos.to_bits());
    // The quadrant n mod 4 (n = 0 within π/4): 0 → (s, c), 1 → (c, −s),
    // 2 → (−s, −c), 3 → (−c, s).
    let q = (f_n as i32 & 3) as u64;
    let swap = mask(q & 1 == 1);
    let (first, second) = (pick(swap, c, s), pick(swap, s, c));
    let sin_flip = ((q >> 1) & 1) << 63;
    let cos_flip = ((q ^ (q >> 1)) & 1) << 63;
    Some((
        f64::from_bits(first ^ sin_flip),
        f64::from_bits(second ^ cos_flip),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `sincos(x)` and `libm::sincos(x)` have the same bits.
    fn same(x: f64) {
        let (s, c) = sincos(x);
        let (ls, lc) = libm::sincos(x);
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (ls.to_bits(), lc.to_bits()),
            "sincos({x:e}) = ({s:e}, {c:e}), libm ({ls:e}, {lc:e})"
        );
    }

    /// A small deterministic generator (splitmix64), so that the test needs
    /// no dependency and every run checks the same arguments.
    fn splitmix(state: &mut u64) -> u64 {
        *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// The reference is `libm::sincos` itself (what the generated code
    /// calls and what this must reproduce): uniformly over each range of
    /// libm's cases, on both sides of every high-word threshold the cases
    /// are chosen by (every low word within a few ulps of each, and the
    /// high words next to them), near multiples of π/2 (where the medium
    /// reduction cancels), at ±0, subnormals, the tiny cut-off, large
    /// arguments, ±∞ and NaN.
    #[test]
    fn libm_bits_everywhere() {
        let thresholds: [u32; 10] = [
            0x3e46_a09e,
            0x3fe9_21fb,
            0x4002_d97c,
            0x400f_6a7a,
            0x4012_d97c,
            0x4015_fdbc,
            0x4019_21fb,
            0x401c_463b,
            0x4139_21fb,
            0x3ff9_21fb,
        ];
        for &hi in &thresholds {
            for dh in [-1i64, 0, 1] {
                let h = (i64::from(hi) + dh) as u64;
                for lo in [
                    0u64,
                    1,
                    2,
                    0x5444_2d18,
                    0x5444_2d19,
                    0xffff_fffe,
                    0xffff_ffff,
                ] {
                    let x = f64::from_bits((h << 32) | lo);
                    same(x);
                    same(-x);
                }
            }
        }
        let k_pi_2 = core::f64::consts::FRAC_PI_2;
        for k in -200i32..=200 {
            let mut x = f64::from(k) * k_pi_2;
            for _ in 0..8 {
                same(x);
                x = f64::from_bits(x.to_bits() + 1);
            }
            let mut x = f64::from(k) * k_pi_2;
            for _ in 0..8 {
                same(x);
                x = f64::from_bits(x.to_bits().wrapping_sub(1));
            }
        }
        // Strong cancellation within the small cases (near π/2 … 2π, where
        // libm does *not* reduce again, unlike its medium case): offsets of
        // ±2^j ulps from k·π/2, and one argument a review found a mutant
        // (a second reduction in the small cases) to get wrong.
        for k in 1..=4 {
            let centre = (f64::from(k) * k_pi_2).to_bits();
            for j in 0..40 {
                for x in [centre + (1 << j), centre - (1 << j)].map(f64::from_bits) {
                    same(x);
                    same(-x);
                }
            }
        }
        same(f64::from_bits(0x3ff9_21fa_df90_30f3));
        for x in [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            1e-9,
            1.2e-8,
            -1.2e-8,
            1e6,
            3.0e9,
            1e300,
            f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ] {
            same(x);
        }
        let mut state = 0x5eed;
        let ranges = [0.8, 2.4, 4.0, 5.5, 7.1, 30.0, 1e3, 1.6e6, 1e9];
        for &top in &ranges {
            let mut by_selection = 0;
            for _ in 0..20_000 {
                let u = (splitmix(&mut state) >> 11) as f64 / (1u64 << 53) as f64;
                let x = (2.0 * u - 1.0) * top;
                same(x);
                by_selection += usize::from(selected(x).is_some());
            }
            // Below 2²⁰·π/2 every argument but those a third reduction
            // needs (none in these draws) is computed by selection (what
            // the module is for); above it, none is.
            if top <= 1.6e6 {
                assert_eq!(by_selection, 20_000, "|x| < {top}");
            } else {
                assert!(by_selection < 100, "|x| < {top}: {by_selection} of 20000");
            }
        }
        // Arbitrary bit patterns (every exponent).
        for _ in 0..100_000 {
            same(f64::from_bits(splitmix(&mut state)));
        }
    }
}
