//! Batch least squares of a tall system with faer's Householder QR.
//!
//! For `[Ω | b]` (`N × (p+1)`), the columns of `Ω` are first scaled to unit
//! norm (`Ω̃ = Ω S⁻¹`, `S = diag ‖Ω_j‖`), which makes the diagonal of `R` a
//! direct measure of how much of column `j` is independent of the columns
//! before it. One QR of the augmented matrix gives everything:
//!
//! ```text
//! [Ω̃ | b] = Q [R  r; 0  ρ],   θ̃ = R⁻¹ r,   ‖Ω̃ θ̃ − b‖ = |ρ|,
//! σ² = ρ² / (N − p),   Cov θ = σ² S⁻¹ R⁻¹ R⁻ᵀ S⁻¹,   θ = S⁻¹ θ̃.
//! ```
//!
//! The covariance assumes white residuals; filtered measurement noise is
//! coloured, so read it as a lower bound on the real spread.

use faer::Mat;

/// The solution of one least-squares problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// The estimate (one per column of Ω).
    pub x: Vec<f64>,
    /// Its covariance (p × p, row-major).
    pub cov: Vec<f64>,
    /// The residual RMS `|ρ|/√N`.
    pub residual_rms: f64,
    /// `|R_jj|` of the scaled problem (1 = orthogonal to the other columns, 0 = dependent).
    pub independence: Vec<f64>,
}

/// Why the problem has no unique solution.
#[derive(Clone, Debug, PartialEq)]
pub enum LstsqError {
    /// Column `column` is (numerically) a combination of the columns before it,
    /// or zero: the data do not excite that parameter.
    RankDeficient {
        /// The column.
        column: usize,
        /// Its `|R_jj|` after scaling.
        independence: f64,
    },
    /// Fewer rows than unknowns.
    TooFewRows,
    /// A non-finite number in the data or the result.
    NonFinite,
}

/// Below this `|R_jj|` (on unit columns) a parameter counts as unexcited.
pub const MIN_INDEPENDENCE: f64 = 1e-7;

/// Solve `min ‖Ω x − b‖` for `matrix = [Ω | b]` (consumed: scaled in place).
pub fn solve(mut matrix: Mat<f64>) -> Result<Solution, LstsqError> {
    let (rows, cols) = (matrix.nrows(), matrix.ncols());
    let p = cols - 1;
    if rows <= p {
        return Err(LstsqError::TooFewRows);
    }
    let mut scale = vec![0.0; p];
    for (j, s) in scale.iter_mut().enumerate() {
        let norm = matrix.col(j).norm_l2();
        if !norm.is_finite() {
            return Err(LstsqError::NonFinite);
        }
        if norm == 0.0 {
            return Err(LstsqError::RankDeficient {
                column: j,
                independence: 0.0,
            });
        }
        *s = norm;
        for v in matrix.col_mut(j).iter_mut() {
            *v /= norm;
        }
    }
    let qr = matrix.qr();
    let r = qr.thin_R();
    let independence: Vec<f64> = (0..p).map(|j| r[(j, j)].abs()).collect();
    if let Some((column, &ind)) = independence
        .iter()
        .enumerate()
        .find(|(_, v)| v.is_nan() || **v < MIN_INDEPENDENCE)
    {
        return Err(LstsqError::RankDeficient {
            column,
            independence: ind,
        });
    }
    // Back substitution R θ̃ = r and the inverse R⁻¹ (upper triangular), column by column.
    let mut xt = vec![0.0; p];
    for i in (0..p).rev() {
        let mut acc = r[(i, p)];
        for j in i + 1..p {
            acc -= r[(i, j)] * xt[j];
        }
        xt[i] = acc / r[(i, i)];
    }
    let mut rinv = vec![0.0; p * p];
    for c in 0..p {
        for i in (0..=c).rev() {
            let mut acc = if i == c { 1.0 } else { 0.0 };
            for j in i + 1..=c {
                acc -= r[(i, j)] * rinv[j * p + c];
            }
            rinv[i * p + c] = acc / r[(i, i)];
        }
    }
    let rho = r[(p, p)].abs();
    let sigma2 = rho * rho / (rows - p) as f64;
    let mut cov = vec![0.0; p * p];
    for i in 0..p {
        for k in 0..p {
            let s: f64 = (0..p).map(|j| rinv[i * p + j] * rinv[k * p + j]).sum();
            cov[i * p + k] = sigma2 * s / (scale[i] * scale[k]);
        }
    }
    let x: Vec<f64> = xt.iter().zip(&scale).map(|(v, s)| v / s).collect();
    if x.iter().chain(&cov).any(|v| !v.is_finite()) {
        return Err(LstsqError::NonFinite);
    }
    Ok(Solution {
        x,
        cov,
        residual_rms: rho / (rows as f64).sqrt(),
        independence,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A line fit y = 2 + 3 s at s = 0..9 with residuals ±0.1 alternating: the
    /// normal equations give the estimate and (XᵀX)⁻¹σ² by hand.
    #[test]
    fn line_fit_matches_normal_equations() {
        let n = 10;
        let m = Mat::<f64>::from_fn(n, 3, |i, j| {
            let s = i as f64;
            match j {
                0 => 1.0,
                1 => s,
                _ => 2.0 + 3.0 * s + if i % 2 == 0 { 0.1 } else { -0.1 },
            }
        });
        let sol = solve(m).unwrap();
        // Hand: Σ1 = 10, Σs = 45, Σs² = 285; residual e_i = ±0.1 alternating, Σe = 0,
        // Σ s e = 0.1·(0−1+2−3+…−9) = −0.5 ⇒ δ = (XᵀX)⁻¹[0, −0.5];
        // det = 10·285 − 45² = 825, δ_1 = 10·(−0.5)/825, δ_0 = −45·(−0.5)/825.
        let d1 = -5.0 / 825.0;
        let d0 = 22.5 / 825.0;
        assert!((sol.x[0] - (2.0 + d0)).abs() < 1e-12, "{:?}", sol.x);
        assert!((sol.x[1] - (3.0 + d1)).abs() < 1e-12, "{:?}", sol.x);
        // σ² = (Σe² − eᵀXδ)/(n − 2) = (0.1 − (−0.5)·d1)/8; cov_11 = σ²·10/825.
        let sigma2 = (0.1 + 0.5 * d1) / 8.0;
        assert!(
            (sol.cov[3] - sigma2 * 10.0 / 825.0).abs() < 1e-14,
            "{:?}",
            sol.cov
        );
        assert!((sol.cov[0] - sigma2 * 285.0 / 825.0).abs() < 1e-14);
    }

    #[test]
    fn dependent_column_is_named() {
        let m = Mat::<f64>::from_fn(20, 4, |i, j| match j {
            0 => 1.0,
            1 => i as f64,
            2 => 2.0 - 0.5 * i as f64, // = 2·col0 − 0.5·col1
            _ => (i as f64).sin(),
        });
        assert!(matches!(
            solve(m),
            Err(LstsqError::RankDeficient { column: 2, .. })
        ));
        let z = Mat::<f64>::from_fn(5, 2, |i, j| if j == 0 { 0.0 } else { i as f64 });
        assert!(matches!(
            solve(z),
            Err(LstsqError::RankDeficient { column: 0, .. })
        ));
        assert_eq!(solve(Mat::<f64>::zeros(2, 3)), Err(LstsqError::TooFewRows));
    }
}
