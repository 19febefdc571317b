//! The stage input `x = (t, y, η, λ, ψ, θ̂, y_r…y_r^(ρ))` on any scalar.

use crate::limits::{MAX_N, MAX_PSI, MAX_RHO, MAX_THETA};
use crate::Scalar;

/// Everything a virtual control α_i depends on, on scalar `S`.
///
/// Fixed capacity; only the first `n` (η, λ), `p·n` (ψ, row by row: ψ_j is
/// `psi[j*n .. (j+1)*n]`), `dim θ` (θ̂) and `ρ + 1` (y_r) entries are used.
#[derive(Clone, Copy, Debug)]
pub struct StageInput<S> {
    /// Time `t` (s).
    pub t: S,
    /// Measured output `y`.
    pub y: S,
    /// Output filter state η.
    pub eta: [S; MAX_N],
    /// Input filter state λ.
    pub lambda: [S; MAX_N],
    /// Disturbance filter states ψ_1..ψ_p, row by row.
    pub psi: [S; MAX_PSI],
    /// Parameter estimate θ̂.
    pub theta: [S; MAX_THETA],
    /// `[y_r, ẏ_r, …, y_r^(ρ)]`.
    pub yr: [S; MAX_RHO + 1],
}

impl<S: Scalar> StageInput<S> {
    /// All zeros.
    pub fn zeros() -> Self {
        let z = S::zero();
        Self {
            t: z,
            y: z,
            eta: [z; MAX_N],
            lambda: [z; MAX_N],
            psi: [z; MAX_PSI],
            theta: [z; MAX_THETA],
            yr: [z; MAX_RHO + 1],
        }
    }
}
