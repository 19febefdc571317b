//! The backstepping stage recursion α_1 … α_ρ, written once over [`Scalar`].
//!
//! Notation (docs/design/conventions.md; the paper's eqs. 22–55). The *stage input* `x` is
//! everything a virtual control may depend on: `t`, `y`, the filter states η, λ,
//! ψ, the estimate θ̂ and the reference derivatives `y_r, ẏ_r, …, y_r^(ρ)`.
//!
//! **Step 1** (`z_1 = y − y_r`):
//! `α_1a = −(ξ_n,2 + θ̂ᵀω̄ − ẏ_r)/b̂_m`, `φ_1 = ω̄ + e*_b α_1a`,
//! `k_1s = g_1 + Σ_r (c_φ1,r Γ_r φ_1,r)²`, `h_1 = ‖θ_M‖²‖φ_1‖²`,
//! `α_1 = α_1a − (k_1s + h_1/(4ε_11) + 1/(4ε_12)) z_1 / b_min`.
//!
//! **Step i ≥ 2** (`z_i = v_m,i − α_(i−1)`): `α̇_(i−1)c` is the derivative of
//! `α_(i−1)` along the *calculable* dynamics with θ̂ frozen (`ẏ → ξ_n,2 + θ̂ᵀω`,
//! the filter equations without the `u` term of λ — `α_(i−1)` never depends on
//! `λ_n` —, `y_r^(k)' = y_r^(k+1)`, `t' = 1`), and
//! `α_ia = −b̂_m z_1 + k_2 v_m,1 + α̇_1c` (`i = 2`) or `−z_(i−1) + k_i v_m,1 + α̇_(i−1)c`,
//! `φ_i = [e*_b z_1]_(i=2) − (∂α_(i−1)/∂y) ω`,
//! `k_is = g_i + Σ_r (∂α_(i−1)/∂θ̂_r c_θi,r)² + Σ_r (c_φi,r Γ_r φ_i,r)²`,
//! `α_i = α_ia − (k_is + h_i/(4ε_i1) + (∂α_(i−1)/∂y)²/(4ε_i2)) z_i`.
//! Sums and norms run over uncertain parameters only.
//!
//! **How the derivatives are obtained.** Stage `i` on a scalar `S` lifts `x` to
//! dual numbers `Dual<S, K>` seeded along `K = 2 + #uncertain` directions —
//! `∂/∂y`, one `∂/∂θ̂_r` per uncertain `r`, and the calculable vector field `f(x)`
//! itself — and evaluates stage `i − 1` on them. The derivative parts of the
//! result are `∂α_(i−1)/∂y`, `∂α_(i−1)/∂θ̂` and `α̇_(i−1)c = ∇α_(i−1)·f(x)`. Stage
//! `ρ` therefore nests `ρ − 1` dual levels; the cost grows like `(2K + 1)^(ρ−1)`,
//! which bounds the runtime controller (see [`crate::DesignError::TooDeep`]). The nesting depth is a
//! type ([`Next`] over [`First`]), chosen at run time from the design.

pub(crate) mod dispatch;
mod first;
mod input;
mod next;
mod regressor;
pub mod robust;

pub use dispatch::{eval_stage, eval_stage_with, stage_jet, Jet};
pub use input::StageInput;
pub use regressor::{output_regressor, Regressor};
pub use robust::RobustForm;

use crate::limits::MAX_THETA;
use crate::{Basis, Design, Scalar, Tuning};

/// What stage `i` produces.
#[derive(Clone, Copy, Debug)]
pub struct StageOut<S> {
    /// The virtual control `α_i`.
    pub alpha: S,
    /// The error `z_i` (`z_1 = y − y_r`, `z_i = v_m,i − α_(i−1)`).
    pub z: S,
    /// The nonlinear gain `k_is`.
    pub k_s: S,
    /// The regressor `φ_i` (dim θ entries).
    pub phi: [S; MAX_THETA],
}

/// One level of the recursion: stage [`Level::INDEX`] evaluated on any scalar.
pub trait Level {
    /// The (1-based) stage this level computes.
    const INDEX: usize;
    /// Evaluate stage `INDEX` at `x`.
    fn eval<S: Scalar, B: Basis>(
        design: &Design,
        tuning: &Tuning<S::Real>,
        basis: &B,
        x: &StageInput<S>,
    ) -> StageOut<S>;
}

pub use first::First;
pub use next::Next;
