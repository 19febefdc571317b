//! Theorem 1's gain condition: `c_φk,r² ≥ (ρ/4) Σ_(j=2..ρ) 1/c_θj,r²` for every
//! step `k` and every adapted parameter `r` (ERRATA.md item 3). It makes the
//! terms `−(∂α_(j−1)/∂θ̂) θ̂'` of the Lyapunov derivative dominated by the
//! `‖C_φ Γ φ‖²` and `‖(∂α/∂θ̂) C_θ‖²` parts of the gains `k_is`. Known and
//! non-adapted (Γ = 0) parameters have `θ̂' = 0` and need no condition.

use crate::Design;

/// One row of the condition table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConditionRow {
    /// Step `k` (1-based).
    pub step: usize,
    /// Parameter index `r` (0-based).
    pub param: usize,
    /// `c_φk,r²`.
    pub lhs: f64,
    /// `(ρ/4) Σ_(j=2..ρ) 1/c_θj,r²`.
    pub rhs: f64,
}

impl ConditionRow {
    /// Whether the condition holds.
    pub fn holds(&self) -> bool {
        self.lhs >= self.rhs
    }
}

/// All rows (adapted parameters × steps), parameter-major: for each adapted `r`,
/// steps `k = 1..ρ`.
pub fn theorem1_condition(design: &Design) -> impl Iterator<Item = ConditionRow> + '_ {
    let rho = design.rho();
    design
        .uncertain()
        .iter()
        .copied()
        .filter(|&r| design.gamma()[r] > 0.0)
        .flat_map(move |r| {
            let rhs = rho as f64 / 4.0
                * (2..=rho)
                    .map(|j| {
                        1.0 / {
                            let c = design.step(j).c_theta[r];
                            c * c
                        }
                    })
                    .sum::<f64>();
            (1..=rho).map(move |k| ConditionRow {
                step: k,
                param: r,
                lhs: design.step(k).c_phi[r] * design.step(k).c_phi[r],
                rhs,
            })
        })
}
