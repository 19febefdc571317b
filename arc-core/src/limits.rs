//! Fixed capacities of the runtime controller.
//!
//! `arc-core` never allocates: the plant's dimensions are read at run time from a
//! spec, so every buffer has a fixed capacity and a runtime length. The limits
//! below bound the plant class the runtime controller accepts; a spec beyond them
//! is rejected with [`crate::DesignError::Capacity`].

/// Largest plant order `n`.
pub const MAX_N: usize = 6;
/// Largest number of disturbance basis functions `p`.
pub const MAX_P: usize = 8;
/// Largest `dim θ = n + m + 1 + p` (with `m ≤ n − 2`).
pub const MAX_THETA: usize = MAX_N + (MAX_N - 2) + 1 + MAX_P;
/// Largest relative degree `ρ = n − m`.
pub const MAX_RHO: usize = MAX_N;
/// Largest number of ψ-filter entries `p · n` (the ψ_j are stored row by row).
pub const MAX_PSI: usize = 24;
