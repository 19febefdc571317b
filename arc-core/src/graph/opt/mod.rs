//! Rewrites of the traced law before it is printed: passes over the scheduled
//! [`Program`], each rebuilding it hash-consed, constants folded, dead
//! instructions dropped.
//!
//! | pass | what | file |
//! |---|---|---|
//! | [`Passes::factor`] | sums of products, factored: constant factors (`−x`, `c·x`, `x + x`, `x/c`) become coefficients, common factors come out of sums (`ℓ·(1 − c·z·a)` for every lane of a derivative), like terms combine, squares of products expand | `algebra.rs` |
//! | [`Passes::harmonics`] | `sin`/`cos` of integer multiples of one angle from one `sincos` and Chebyshev's recurrence | `harmonics.rs` |
//! | [`Passes::reciprocals`] | one `1/d` for repeated divisions by the same `d` | `reciprocal.rs` |
//! | [`Passes::hoist`] | with a run-time tuning: what the law computes from the tuning alone, split into a program run once per tuning (exact) | `hoist.rs` |
//! | [`Passes::pairs`] | the pair of terms (factors) common to the most sums (products) computed once, greedily | `chains.rs` |
//!
//! [`optimise`] runs them in that order, and `factor` once more after
//! `harmonics` and `reciprocals` (the recurrence's `2 cos x` and the
//! reciprocals' products are new factors). With a run-time tuning, the
//! factoring puts the tuning's factors first in every product, so that
//! hoisting takes them out of the law.
//!
//! **Rounding.** Every pass but `hoist` changes the rounding: it reassociates sums and
//! products, distributes products over sums, multiplies by `1/c` and `1/d`
//! instead of dividing, and replaces `sin`/`cos` of a multiple by a
//! recurrence. Each rewritten operation carries a few ulps of error relative
//! to the magnitudes of its terms — the order of the traced program's own
//! rounding — so the optimised law agrees with the traced one to about
//! 10⁻¹⁴ relative on the test states; the agreement tests hold the generated
//! C and Rust to the runtime within 10⁻¹², the bound they hold the traced law
//! to (`tests/it/generated*.rs`; this module's tests check the program
//! itself). The runtime [`crate::law::Law`] is rewritten by the same passes
//! (all but `hoist`) before it is lowered to its tape, up to
//! [`crate::law::OPTIMISE_MAX`] instructions.
//!
//! The passes live here, next to the graph they rewrite, so that the runtime
//! law and the emitters (which re-export this module as
//! `arc_codegen::emit::opt`) share them; they need `std`'s hash maps.
//! Coefficients are kept within `[2⁻⁵⁰⁰, 2⁵⁰⁰]`, so no rewrite overflows or
//! underflows where the traced program does not. [`Passes::NONE`] prints the
//! traced program as it is.

mod algebra;
mod build;
mod chains;
mod harmonics;
mod hoist;
mod reciprocal;
#[cfg(test)]
mod tests;

use crate::graph::Program;

/// Which rewrites [`optimise`] applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Passes {
    /// Rewrite through factored sums of products.
    pub factor: bool,
    /// Share one `sincos` among the harmonics of an angle.
    pub harmonics: bool,
    /// One reciprocal for repeated divisions.
    pub reciprocals: bool,
    /// Shared pairs in sums and products.
    pub pairs: bool,
    /// With a run-time tuning: what the law computes from the tuning alone
    /// computed once per tuning, out of the law.
    pub hoist: bool,
}

impl Passes {
    /// Every pass (the emitters' default).
    pub const ALL: Passes = Passes {
        factor: true,
        harmonics: true,
        reciprocals: true,
        pairs: true,
        hoist: true,
    };
    /// None: the traced program as it is.
    pub const NONE: Passes = Passes {
        factor: false,
        harmonics: false,
        reciprocals: false,
        pairs: false,
        hoist: false,
    };
}

impl Default for Passes {
    fn default() -> Self {
        Self::ALL
    }
}

/// The law as the emitters print it.
#[derive(Clone, Debug, PartialEq)]
pub struct Optimised {
    /// The law. Its inputs are the state, then — when the traced law reads
    /// its tuning at run time — the derived values of [`Optimised::derive`].
    pub law: Program,
    /// With the tuning read at run time: the tuning's flat gains → the
    /// derived values the law reads (what the law computes from the tuning
    /// alone, hoisted out of it when [`Passes::hoist`] is on; the gains
    /// themselves otherwise).
    pub derive: Option<Program>,
}

/// `program` rewritten by `passes`: factor, harmonics, reciprocals, factor
/// once more (the recurrence's `2 cos x` and the reciprocals' products are new
/// factors), hoist (with `first_tuning`, the input slot where a run-time
/// tuning starts), pairs.
pub fn optimise(program: &Program, passes: Passes, first_tuning: Option<usize>) -> Optimised {
    let tuning = first_tuning.unwrap_or(usize::MAX);
    let mut p = program.clone();
    if passes.factor {
        p = algebra::factor(&p, tuning);
    }
    if passes.harmonics {
        p = harmonics::share_harmonics(&p);
    }
    if passes.reciprocals {
        p = reciprocal::share_reciprocals(&p);
    }
    if passes.factor && (passes.harmonics || passes.reciprocals) {
        p = algebra::factor(&p, tuning);
    }
    let derive = first_tuning.map(|first| {
        if passes.hoist {
            let (derive, law) = hoist::hoist(&p, first);
            p = law;
            derive
        } else {
            let n = p.inputs - first;
            Program {
                inputs: n,
                instrs: Vec::new(),
                outputs: (0..n).map(crate::graph::Operand::Input).collect(),
            }
        }
    });
    if passes.pairs {
        p = chains::share_pairs(&p);
    }
    Optimised { law: p, derive }
}
