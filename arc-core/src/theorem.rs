//! Theorem 1's gain condition: `c_φk,r² ≥ (ρ/4) Σ_(j=2..ρ) 1/c_θj,r²` for every
//! step `k` and every adapted parameter `r` (docs/design/paper-notes.md). It makes the
//! terms `−(∂α_(j−1)/∂θ̂) θ̂'` of the Lyapunov derivative dominated by the
//! `‖C_φ Γ φ‖²` and `‖(∂α/∂θ̂) C_θ‖²` parts of the gains `k_is`. Known and
//! non-adapted (Γ = 0) parameters have `θ̂' = 0` and need no condition.

use crate::{Design, DesignError, RobustForm};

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
/// steps `k = 1..ρ`. None for the bounded robust terms
/// ([`crate::RobustForm::Bounded`]): they bound the estimate's motion by the
/// rate limit `θ̇_M` instead of dominating it with C_φ, C_θ, so there is no
/// condition to meet.
pub fn theorem1_condition(design: &Design) -> impl Iterator<Item = ConditionRow> + '_ {
    let rho = design.rho();
    let canonical = design.robust() == RobustForm::Canonical;
    design
        .uncertain()
        .iter()
        .copied()
        .filter(move |&r| canonical && design.gamma()[r] > 0.0)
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

impl Design {
    /// The strict builder option: this design if Theorem 1's gain condition
    /// holds for every adapted parameter and step, else
    /// [`DesignError::Theorem1`] for the first row that fails (parameter-major,
    /// as [`theorem1_condition`]). [`Design::new`] accepts designs that fail the
    /// condition (front ends warn); chain this to make it an error:
    /// `Design::new(&spec)?.require_theorem1()?`.
    pub fn require_theorem1(self) -> Result<Self, DesignError> {
        match theorem1_condition(&self).find(|r| !r.holds()) {
            None => Ok(self),
            Some(r) => Err(DesignError::Theorem1 {
                step: r.step,
                index: r.param,
                lhs: r.lhs,
                rhs: r.rhs,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{Complex, Design, DesignError, DesignSpec, ObserverSpec, StepSpec};

    /// ρ = 2, one adapted parameter (b0), c_θ2 = 2: the condition is
    /// c_φk² ≥ (2/4)·(1/2²) = 0.125 (by hand), so c_φ = 0.3 (0.09) fails at
    /// step 1 and c_φ = 0.4 (0.16) holds.
    fn design(c_phi: f64) -> Design {
        let cp = [0.0, 0.0, c_phi];
        let ct = [1.0, 1.0, 2.0];
        let steps = [
            StepSpec {
                g: 1.0,
                eps1: 1.0,
                eps2: 1.0,
                c_phi: &cp,
                c_theta: &[],
            },
            StepSpec {
                g: 1.0,
                eps1: 1.0,
                eps2: 1.0,
                c_phi: &cp,
                c_theta: &ct,
            },
        ];
        Design::new(&DesignSpec {
            n: 2,
            m: 0,
            d: &[1.0],
            p: 0,
            observer: ObserverSpec::Poles(&[Complex::real(-1.0), Complex::real(-2.0)]),
            theta_min: &[-1.0, -1.0, 1.0],
            theta_max: &[-1.0, -1.0, 2.0],
            theta_init: &[-1.0, -1.0, 1.5],
            gamma: &[0.0, 0.0, 1.0],
            steps: &steps,
        })
        .expect("valid")
    }

    #[test]
    fn strict_option_rejects_a_failing_condition_and_keeps_a_passing_one() {
        match design(0.3).require_theorem1() {
            Err(DesignError::Theorem1 {
                step,
                index,
                lhs,
                rhs,
            }) => {
                assert_eq!((step, index), (1, 2));
                assert!((lhs - 0.09).abs() < 1e-15 && (rhs - 0.125).abs() < 1e-15);
            }
            other => panic!("{other:?}"),
        }
        assert!(design(0.4).require_theorem1().is_ok());
    }
}
