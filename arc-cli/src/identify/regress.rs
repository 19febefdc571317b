//! The regression `y_k − ξ_n,1(k) − Σ_known θ_j ω⁽¹⁾_j(k) = Σ_uncertain θ_r ω⁽¹⁾_r(k) + ε_1(k)`
//! built by running the recorded `(t, u, y)` through the controller's own
//! K-filters: the exact ZOH of [`arc_core::filter::Zoh`] (the same code the
//! sampled controller advances) and the first-component parametrisation
//! [`arc_core::stage::output_regressor`].
//!
//! Inputs over `[t_k, t_(k+1)]`: `u_k` held (the plant saw it through the
//! ZOH, so λ is exact); for `y` and `q(y, t)` the [`Hold`] chosen. The
//! controller can only hold `y_k` (it does not know `y_(k+1)` yet), which lags
//! every `y`-filter by half a sample; on the motor at 2.5 kHz that biases `a1`
//! by more than half. Offline, `y` is interpolated linearly between samples
//! and the filters are advanced in `M` sub-steps of `T_s/M` (the same exact
//! ZOH, for the sub-step), each with the value at the sub-step's midpoint:
//! the residual error against the exact first-order hold is `O((|A0| T_s/M)²)`
//! relative — about 1.5 % on `a1` at `M = 1`, 0.1 % at `M = 4` on the motor.

use arc_core::filter::Zoh;
use arc_core::limits::{MAX_P, MAX_THETA};
use arc_core::stage::{output_regressor, StageInput};
use arc_core::{Basis, Design};
use faer::Mat;

use super::data::Data;

/// How `y` (and the basis `q(y, t)`) is held between samples for the η and ψ filters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hold {
    /// `y_k` held, exactly as the controller does.
    Zoh,
    /// `y` interpolated linearly, `substeps` sub-steps per sample, each holding
    /// the value (and `q`) at its midpoint; offline only.
    Linear {
        /// Sub-steps per sample (≥ 1; 1 = the midpoint `(y_k + y_(k+1))/2`).
        substeps: usize,
    },
}

impl Hold {
    /// Sub-steps per sample.
    pub fn substeps(self) -> usize {
        match self {
            Hold::Zoh => 1,
            Hold::Linear { substeps } => substeps.max(1),
        }
    }
}

/// The regression, column-major in a faer matrix: one column per uncertain
/// parameter (in θ order), then the left-hand side.
pub struct Regression {
    /// `[Ω | b]`, rows = samples used.
    pub matrix: Mat<f64>,
    /// The θ index of each regressor column.
    pub columns: Vec<usize>,
}

/// Run the filters over `data` and collect the rows from index `first` on;
/// `zoh` is the discretisation for one sub-step, `T_s / hold.substeps()`.
pub fn build<B: Basis>(
    design: &Design,
    basis: &B,
    zoh: &Zoh,
    data: &Data,
    first: usize,
    hold: Hold,
) -> Regression {
    let (n, p, dim) = (design.n(), design.p(), design.dim_theta());
    let columns: Vec<usize> = design.uncertain().to_vec();
    let known: Vec<usize> = (0..dim).filter(|j| !columns.contains(j)).collect();
    let theta_known = design.theta_min();
    let rows = data.len().saturating_sub(first);
    let mut matrix = Mat::<f64>::zeros(rows, columns.len() + 1);
    let mut x = StageInput::<f64>::zeros();
    let mut omega1 = [0.0; MAX_THETA];
    let mut q = [0.0; MAX_P];
    let last = data.len().saturating_sub(1);
    for k in 0..data.len() {
        let (t, y) = (data.t[k], data.y[k]);
        if k >= first {
            x.t = t;
            x.y = y;
            let xi_n1 = output_regressor(design, &x, &mut omega1);
            let row = k - first;
            let mut lhs = y - xi_n1;
            for &j in &known {
                lhs -= theta_known[j] * omega1[j];
            }
            for (c, &j) in columns.iter().enumerate() {
                matrix[(row, c)] = omega1[j];
            }
            matrix[(row, columns.len())] = lhs;
        }
        if k == last {
            break;
        }
        let m = hold.substeps();
        let (dy, dt) = (data.y[k + 1] - y, data.t[k + 1] - t);
        for s in 0..m {
            let (yh, th) = match hold {
                Hold::Zoh => (y, t),
                Hold::Linear { .. } => {
                    let f = (s as f64 + 0.5) / m as f64;
                    (y + f * dy, t + f * dt)
                }
            };
            // `identify` refuses a basis that reads the reference.
            basis.eval(yh, th, &[0.0; 3], &mut q[..p]);
            zoh.advance_en(&mut x.eta[..n], yh);
            zoh.advance_en(&mut x.lambda[..n], data.u[k]);
            for (j, qj) in q[..p].iter().enumerate() {
                zoh.advance_d(&mut x.psi[j * n..(j + 1) * n], *qj);
            }
        }
    }
    Regression { matrix, columns }
}
