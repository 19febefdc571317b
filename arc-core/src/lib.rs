//! # arc-core
//!
//! The `no_std`, allocation-free core of ARC: an output-feedback adaptive
//! robust controller (Xu & Yao, ASME JDSMC 2006) for the plant class
//!
//! ```text
//! y = B(s)/A(s) u + D(s)/A(s) Δ(y, t) + d_y,   deg A = n, deg B = m, deg D = l,
//! ```
//!
//! with `n ≥ 2`, `0 ≤ m ≤ l ≤ n − 2` (relative degree `ρ = n − m ≥ 2`),
//! `Δ = q(y, t)ᵀc + Δ̃`. The pieces, in the paper's vocabulary:
//!
//! - [`Scalar`] and [`Dual`]: one scalar trait, implemented by `f64`, by
//!   nestable forward-mode dual numbers and (feature `alloc`) by the symbolic
//!   [`graph::Sym`];
//! - [`Basis`]: the disturbance basis `q(y, t)`, which may read the reference
//!   `y_r, ẏ_r, ÿ_r` ([`basis`] says why no higher derivative);
//! - [`Design`]: plant structure, observer, θ layout ([`theta`]) and gains,
//!   validated once ([`DesignError`] says which rule failed);
//! - [`filter`]: the K-filters η, λ, ψ and their exact ZOH discretisation;
//! - [`stage`]: the backstepping recursion α_1 … α_ρ, its algebra written once
//!   over [`Scalar`]; stage i takes the derivatives of α_(i−1) from
//!   forward-mode tangents on the recorded graph (feature `alloc`);
//! - [`graph`] (feature `alloc`): the hash-consed expression graph, its
//!   tangents, the scheduled [`graph::Program`] and the runtime [`graph::Tape`];
//! - [`law`]: the algebraic law at one instant (u, z, α, φ, τ, Proj(Γτ)); with
//!   `alloc`, [`law::Law`] traces it once and evaluates its tape;
//! - [`Controller`] (feature `alloc`): the sampled loop (saturation,
//!   projection, filter advance) on the law's tape;
//! - [`governor`]: saturation recovery (a reference governor around the loop);
//! - [`theorem`]: Theorem 1's gain condition;
//! - [`minimum_phase`]: the plant's zeros in the left half plane, at θ_init
//!   and over the bounds (Kharitonov's theorem);
//!
//! Conventions (θ layout, filters, stages) are those of docs/design/conventions.md.
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]

#[cfg(feature = "alloc")]
extern crate alloc;

pub mod basis;
#[cfg(feature = "alloc")]
mod controller;
mod design;
pub mod dual;
mod error;
pub mod estimator;
pub mod filter;
#[cfg(feature = "alloc")]
pub mod governor;
#[cfg(feature = "alloc")]
pub mod graph;
pub mod law;
pub mod limits;
pub mod minimum_phase;
mod poly;
mod scalar;
pub mod stage;
pub mod theorem;
pub mod theta;
mod tuning;

pub use basis::{basis_reference, Basis, NoBasis, BASIS_REFERENCE_LEN};
#[cfg(feature = "alloc")]
pub use controller::{Applied, Controller, Sample};
pub use design::{Design, DesignSpec, ObserverSpec, RobustSpec, StepGains, StepSpec};
pub use dual::Dual;
pub use error::{DesignError, Field, StateError};
pub use filter::OutputHold;
pub use law::LawOutput;
pub use poly::Complex;
pub use scalar::{powi_by_squaring, Scalar};
pub use stage::RobustForm;
pub use tuning::{Gains, StepTuning, Tuning};

/// What the expansions of `arc-derive`'s macros call (not a public API): the
/// `libm` crate, so that a crate depending on `arc` needs no `libm` of its own.
#[doc(hidden)]
pub mod __private {
    pub use libm;
}

/// Number of proptest cases: `base`, or `base × ARC_PROPTEST_SCALE` when that
/// environment variable holds a positive integer (run more locally; CI uses the base).
#[cfg(test)]
pub(crate) fn test_cases(base: u32) -> u32 {
    extern crate std;
    std::env::var("ARC_PROPTEST_SCALE")
        .ok()
        .and_then(|s| s.parse::<u32>().ok())
        .map_or(base, |k| base.saturating_mul(k.max(1)))
}
