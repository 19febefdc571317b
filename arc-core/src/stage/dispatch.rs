//! From run-time (stage index, number of directions) to the monomorphised
//! recursion.
//!
//! The nesting depth is a type, so every (depth, K) pair the runtime controller
//! accepts is instantiated here. A dense dual number nested `d` deep with `K`
//! directions holds `(K + 1)^d` scalars, and a product costs `(2K + 1)^d`
//! multiplications, so the accepted pairs are bounded by a stack budget of about
//! a thousand scalars per nested number:
//!
//! | ρ | directions K (= 2 + #uncertain, rounded up) |
//! |---|---|
//! | 2, 3 | 3, 4, 5, 6, 8, 10, 12, 17 |
//! | 4 | 3, 4, 5, 6, 8 |
//! | 5 | 3, 4 |
//! | 6 | 3 |
//!
//! Stack needed to evaluate the law (measured by bisecting a thread's stack
//! size; debug builds need up to 1.6× more):
//!
//! | design | release |
//! |---|---|
//! | motor, ρ = 2, 6 uncertain | 31 KiB |
//! | ρ = 3, 14 uncertain | 0.6 MiB |
//! | ρ = 4, 6 uncertain | 1.5 MiB |
//! | ρ = 5, 2 uncertain | 1.4 MiB |
//! | ρ = 6, 1 uncertain | 1.9 MiB |
//!
//! so deep designs need a control thread with a few MiB of stack (spawned std
//! threads default to 2 MiB).
//!
//! Deeper or wider designs are rejected by [`crate::Design::new`] with
//! [`crate::DesignError::TooDeep`].

use super::next::differentiate;
use super::{First, Level, Next, Regressor, StageInput, StageOut};
use crate::limits::MAX_THETA;
use crate::{Basis, Design, Scalar, Tuning};

/// The number of dual directions a design's recursion is instantiated with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) enum DirectionCount {
    /// 3 directions.
    K3,
    /// 4 directions.
    #[default]
    K4,
    /// 5 directions.
    K5,
    /// 6 directions.
    K6,
    /// 8 directions.
    K8,
    /// 10 directions.
    K10,
    /// 12 directions.
    K12,
    /// 17 directions (the most any design within the capacities needs:
    /// dim θ ≤ 15, reached at ρ = 2 with n = 6, m = 4, p = 4).
    K17,
}

const TABLE: [(DirectionCount, usize, usize); 8] = [
    // (K, its value, the largest ρ it is instantiated for)
    (DirectionCount::K3, 3, 6),
    (DirectionCount::K4, 4, 5),
    (DirectionCount::K5, 5, 4),
    (DirectionCount::K6, 6, 4),
    (DirectionCount::K8, 8, 4),
    (DirectionCount::K10, 10, 3),
    (DirectionCount::K12, 12, 3),
    (DirectionCount::K17, 17, 3),
];

impl DirectionCount {
    /// The smallest instantiated K with room for `2 + uncertain` seeds at this ρ.
    pub(crate) fn for_design(rho: usize, uncertain: usize) -> Option<Self> {
        TABLE
            .iter()
            .find(|(_, k, max_rho)| *k >= uncertain + 2 && rho <= *max_rho)
            .map(|(d, _, _)| *d)
    }
}

/// The most uncertain parameters the runtime controller handles at this ρ.
pub(crate) fn max_uncertain_for(rho: usize) -> usize {
    TABLE
        .iter()
        .filter(|(_, _, max_rho)| rho <= *max_rho)
        .map(|(_, k, _)| k - 2)
        .max()
        .unwrap_or(0)
}

/// α_i and its derivatives at a point: what stage `i + 1` uses.
#[derive(Clone, Copy, Debug)]
pub struct Jet {
    /// `α_i`.
    pub alpha: f64,
    /// `∂α_i/∂y`.
    pub d_y: f64,
    /// `∂α_i/∂θ̂_r` (zero on known parameters).
    pub d_theta: [f64; MAX_THETA],
    /// `α̇_ic`: the derivative along the calculable dynamics, θ̂ frozen.
    pub dot_c: f64,
}

/// One depth of the recursion in a frame of its own: without this, the
/// dispatch function would inline every depth and reserve (and probe, page by
/// page) the stack of the deepest one on every call.
#[inline(never)]
fn run<L: Level, S: Scalar, B: Basis>(
    d: &Design,
    t: &Tuning<S::Real>,
    b: &B,
    x: &StageInput<S>,
) -> StageOut<S> {
    L::eval(d, t, b, x)
}

#[inline(never)]
fn run_jet<L: Level, B: Basis, const K: usize>(
    d: &Design,
    b: &B,
    x: &StageInput<f64>,
    reg: &Regressor<f64>,
) -> super::next::Derivatives<f64> {
    differentiate::<L, f64, B, K>(d, d.tuning(), b, x, reg)
}

macro_rules! per_k {
    ($eval:ident, $jet:ident, $k:literal,
     eval: [$($depth:literal => $ty:ty),*], jet: [$($jdepth:literal => $jty:ty),*]) => {
        fn $eval<S: Scalar, B: Basis>(
            d: &Design, t: &Tuning<S::Real>, b: &B, i: usize, x: &StageInput<S>,
        ) -> StageOut<S> {
            match i {
                1 => First::eval(d, t, b, x),
                $($depth => run::<$ty, S, B>(d, t, b, x),)*
                _ => unreachable!("stage {i} is not instantiated for K = {}", $k),
            }
        }
        // α_i's derivatives are what stage i + 1 computes with `differentiate::<L_i>`.
        fn $jet<B: Basis>(d: &Design, b: &B, i: usize, x: &StageInput<f64>) -> Jet {
            let reg = Regressor::new(d, x);
            let der = match i {
                $($jdepth => run_jet::<$jty, B, $k>(d, b, x, &reg),)*
                _ => unreachable!("jet of stage {i} is not instantiated for K = {}", $k),
            };
            Jet { alpha: der.alpha, d_y: der.d_y, d_theta: der.d_theta, dot_c: der.dot_c }
        }
    };
}

type L2<const K: usize> = Next<First, K>;
type L3<const K: usize> = Next<L2<K>, K>;
type L4<const K: usize> = Next<L3<K>, K>;
type L5<const K: usize> = Next<L4<K>, K>;
type L6<const K: usize> = Next<L5<K>, K>;

per_k!(eval3, jet3, 3,
    eval: [2 => L2<3>, 3 => L3<3>, 4 => L4<3>, 5 => L5<3>, 6 => L6<3>],
    jet: [1 => First, 2 => L2<3>, 3 => L3<3>, 4 => L4<3>, 5 => L5<3>]);
per_k!(eval4, jet4, 4,
    eval: [2 => L2<4>, 3 => L3<4>, 4 => L4<4>, 5 => L5<4>],
    jet: [1 => First, 2 => L2<4>, 3 => L3<4>, 4 => L4<4>]);
per_k!(eval5, jet5, 5,
    eval: [2 => L2<5>, 3 => L3<5>, 4 => L4<5>],
    jet: [1 => First, 2 => L2<5>, 3 => L3<5>]);
per_k!(eval6, jet6, 6,
    eval: [2 => L2<6>, 3 => L3<6>, 4 => L4<6>],
    jet: [1 => First, 2 => L2<6>, 3 => L3<6>]);
per_k!(eval10, jet10, 10, eval: [2 => L2<10>, 3 => L3<10>], jet: [1 => First, 2 => L2<10>]);
per_k!(eval8, jet8, 8,
    eval: [2 => L2<8>, 3 => L3<8>, 4 => L4<8>],
    jet: [1 => First, 2 => L2<8>, 3 => L3<8>]);
per_k!(eval12, jet12, 12, eval: [2 => L2<12>, 3 => L3<12>], jet: [1 => First, 2 => L2<12>]);
per_k!(eval17, jet17, 17, eval: [2 => L2<17>, 3 => L3<17>], jet: [1 => First, 2 => L2<17>]);

/// Evaluate stage `i` (1 ≤ i ≤ ρ) of `design` at `x` with the design's own
/// tuning, on any scalar over `f64`.
///
/// # Panics
/// If `i` is 0 or above ρ (a programmer error).
pub fn eval_stage<S: Scalar<Real = f64>, B: Basis>(
    design: &Design,
    basis: &B,
    i: usize,
    x: &StageInput<S>,
) -> StageOut<S> {
    eval_stage_with(design, design.tuning(), basis, i, x)
}

/// Evaluate stage `i` (1 ≤ i ≤ ρ) of `design`'s structure with `tuning` at
/// `x`, on any scalar (a symbolic trace passes a symbolic tuning).
///
/// # Panics
/// If `i` is 0 or above ρ (a programmer error).
pub fn eval_stage_with<S: Scalar, B: Basis>(
    design: &Design,
    tuning: &Tuning<S::Real>,
    basis: &B,
    i: usize,
    x: &StageInput<S>,
) -> StageOut<S> {
    assert!(i >= 1 && i <= design.rho(), "stage {i} outside 1..=ρ");
    let t = tuning;
    match design.directions {
        DirectionCount::K3 => eval3(design, t, basis, i, x),
        DirectionCount::K4 => eval4(design, t, basis, i, x),
        DirectionCount::K5 => eval5(design, t, basis, i, x),
        DirectionCount::K6 => eval6(design, t, basis, i, x),
        DirectionCount::K8 => eval8(design, t, basis, i, x),
        DirectionCount::K10 => eval10(design, t, basis, i, x),
        DirectionCount::K12 => eval12(design, t, basis, i, x),
        DirectionCount::K17 => eval17(design, t, basis, i, x),
    }
}

/// `α_i` with `∂α_i/∂y`, `∂α_i/∂θ̂` and `α̇_ic` at `x`, for `1 ≤ i < ρ` (the
/// virtual controls whose derivatives the law uses).
///
/// # Panics
/// If `i` is 0 or not below ρ.
pub fn stage_jet<B: Basis>(design: &Design, basis: &B, i: usize, x: &StageInput<f64>) -> Jet {
    assert!(i >= 1 && i < design.rho(), "jet of stage {i} outside 1..ρ");
    match design.directions {
        DirectionCount::K3 => jet3(design, basis, i, x),
        DirectionCount::K4 => jet4(design, basis, i, x),
        DirectionCount::K5 => jet5(design, basis, i, x),
        DirectionCount::K6 => jet6(design, basis, i, x),
        DirectionCount::K8 => jet8(design, basis, i, x),
        DirectionCount::K10 => jet10(design, basis, i, x),
        DirectionCount::K12 => jet12(design, basis, i, x),
        DirectionCount::K17 => jet17(design, basis, i, x),
    }
}
