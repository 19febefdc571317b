//! Fixed capacities of the controller's state.
//!
//! The plant's dimensions are read at run time from a spec, so the stage
//! input, the gains and the law's outputs are fixed-capacity arrays with a
//! runtime length (no allocation in the control step). The limits below bound
//! the plant class every path accepts — [`crate::Design::new`] rejects a spec
//! beyond them with [`crate::DesignError::Capacity`], whose message lists
//! them ([`CAPACITIES`]):
//!
//! | quantity | limit |
//! |---|---|
//! | plant order `n` | 8 |
//! | relative degree `ρ = n − m` | 6 |
//! | basis functions `p` | 8 |
//! | `dim θ = n + m + 1 + p` | 16 |
//!
//! Within them every parameter may be uncertain: the derivatives the stages
//! need are obtained one level at a time on the law's graph, with no limit
//! from a nesting depth. The graph itself is bounded by [`MAX_GRAPH_NODES`]
//! (its size grows about geometrically with ρ, by a factor near
//! `3 + 0.6 · #uncertain` per step; see the README's scaling table).

/// Largest plant order `n`.
pub const MAX_N: usize = 8;
/// Largest number of disturbance basis functions `p`.
pub const MAX_P: usize = 8;
/// Largest `dim θ = n + m + 1 + p`.
pub const MAX_THETA: usize = 16;
/// Largest relative degree `ρ = n − m`.
pub const MAX_RHO: usize = 6;
/// Largest number of ψ-filter entries `p · n` (the ψ_j are stored row by row).
pub const MAX_PSI: usize = MAX_P * MAX_N;
/// The most nodes the law's graph may hold while it is recorded (beyond,
/// building the law fails with [`crate::DesignError::LawTooLarge`] instead
/// of exhausting memory: at the limit the trace holds about 1 GB).
pub const MAX_GRAPH_NODES: usize = 1 << 24;

/// The capacities in words, as the capacity error prints them.
pub const CAPACITIES: &str = "n ≤ 8, ρ = n − m ≤ 6, p ≤ 8, dim θ = n + m + 1 + p ≤ 16";

/// `f::<D>(args…)` with `D = dim`, one monomorphised copy per dim θ in
/// `1..=MAX_THETA`: the per-parameter loops of a sample (projection, the
/// clamped θ̂ update) then run with dim θ a constant of the code, unrolled
/// and vectorised without a remainder.
macro_rules! with_dim {
    ($dim:expr, $f:ident ( $($arg:expr),* $(,)? )) => {
        match $dim {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            8 => $f::<8>($($arg),*),
            9 => $f::<9>($($arg),*),
            10 => $f::<10>($($arg),*),
            11 => $f::<11>($($arg),*),
            12 => $f::<12>($($arg),*),
            13 => $f::<13>($($arg),*),
            14 => $f::<14>($($arg),*),
            15 => $f::<15>($($arg),*),
            16 => $f::<16>($($arg),*),
            dim => unreachable!("dim θ = {dim} is within 1..=MAX_THETA"),
        }
    };
}
pub(crate) use with_dim;
const _: () = assert!(MAX_THETA == 16, "with_dim! covers 1..=MAX_THETA");

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::format;

    #[test]
    fn the_words_say_the_constants() {
        let want = format!(
            "n ≤ {MAX_N}, ρ = n − m ≤ {MAX_RHO}, p ≤ {MAX_P}, dim θ = n + m + 1 + p ≤ {MAX_THETA}"
        );
        assert_eq!(CAPACITIES, want);
    }
}
