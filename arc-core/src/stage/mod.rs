//! The backstepping stage recursion α_1 … α_ρ, written once over [`Scalar`](crate::Scalar).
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
//! **How the derivatives are obtained.** Stage `i` needs `∂α_(i−1)/∂y`,
//! `∂α_(i−1)/∂θ̂_r` (uncertain `r`) and `α̇_(i−1)c = ∇α_(i−1)·f(x)`, `f` the
//! calculable vector field ([`calculable_field`]). The algebra of each stage
//! ([`First::eval`], [`Next::eval`]) is written once over [`Scalar`](crate::Scalar) and
//! takes those derivatives as an argument ([`Derivatives`]); where they come
//! from is a separate concern. With feature `alloc`, [`record`] records the
//! recursion on the symbolic scalar and obtains them by forward-mode dual
//! numbers of run-time width `2 + #uncertain` pushed through the recorded
//! nodes ([`crate::graph::Tangents`]), one level at a time: no nesting of
//! types, no depth limit but the plant's capacities ([`crate::limits`]). The
//! recorded law runs on `f64` (and any other scalar) as a lowered tape
//! ([`crate::law::Law`]). Any other provider that evaluates stage `i − 1` on
//! `Dual<S, 2 + #uncertain>` seeded by `f(x)` (the nesting the recursion
//! used before; the integration tests keep it as an independent check)
//! gives the same numbers to rounding.

mod field;
mod first;
mod input;
#[cfg(feature = "alloc")]
mod jet;
mod next;
#[cfg(feature = "alloc")]
mod record;
mod regressor;
pub mod robust;

pub use field::calculable_field;
pub use first::First;
pub use input::StageInput;
#[cfg(feature = "alloc")]
pub use jet::{eval_stage, stage_jet};
pub use next::{Derivatives, Next};
#[cfg(feature = "alloc")]
pub use record::{record, Recorded};
pub use regressor::{output_regressor, Regressor};
pub use robust::RobustForm;

use crate::limits::MAX_THETA;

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

/// `α_i` and its derivatives at a point: what stage `i + 1` uses.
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
