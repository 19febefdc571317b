//! Matrix exponential of a small dense matrix (runtime size ≤ [`MAX_AUG`]),
//! by scaling and squaring with a Taylor series: `e^M = (e^(M/2^s))^(2^s)`, with
//! `s` chosen so that `‖M/2^s‖₁ ≤ 1/2`, where 24 Taylor terms are exact to
//! rounding; the squarings then amplify rounding by about `‖M‖`, so callers
//! balance `M` first ([`super::Zoh::new`]). It runs once per sample time, never
//! in the control step.

use crate::limits::MAX_N;

/// Capacity of the augmented matrices used for the exact ZOH (`n + 2`).
pub const MAX_AUG: usize = MAX_N + 2;

/// A dense square matrix with a runtime size `dim ≤ MAX_AUG`.
pub type Mat = [[f64; MAX_AUG]; MAX_AUG];

fn matmul(a: &Mat, b: &Mat, dim: usize) -> Mat {
    let mut c = [[0.0; MAX_AUG]; MAX_AUG];
    for i in 0..dim {
        for k in 0..dim {
            let aik = a[i][k];
            if aik != 0.0 {
                for j in 0..dim {
                    c[i][j] += aik * b[k][j];
                }
            }
        }
    }
    c
}

fn norm1(a: &Mat, dim: usize) -> f64 {
    (0..dim)
        .map(|j| (0..dim).map(|i| a[i][j].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// `e^(M h)` for the leading `dim × dim` block of `m`.
pub fn expm(m: &Mat, h: f64, dim: usize) -> Mat {
    let mut a = [[0.0; MAX_AUG]; MAX_AUG];
    for i in 0..dim {
        for j in 0..dim {
            a[i][j] = m[i][j] * h;
        }
    }
    let norm = norm1(&a, dim);
    let mut squarings = 0u32;
    let mut scale = 1.0;
    while norm * scale > 0.5 && squarings < 1000 {
        scale *= 0.5;
        squarings += 1;
    }
    for row in a.iter_mut().take(dim) {
        for v in row.iter_mut().take(dim) {
            *v *= scale;
        }
    }
    // Taylor: Σ_{j=0}^{24} A^j / j!
    let mut result = [[0.0; MAX_AUG]; MAX_AUG];
    let mut term = [[0.0; MAX_AUG]; MAX_AUG];
    for i in 0..dim {
        result[i][i] = 1.0;
        term[i][i] = 1.0;
    }
    for j in 1..=24 {
        term = matmul(&term, &a, dim);
        let inv = 1.0 / j as f64;
        for r in 0..dim {
            for c in 0..dim {
                term[r][c] *= inv;
                result[r][c] += term[r][c];
            }
        }
    }
    for _ in 0..squarings {
        result = matmul(&result, &result, dim);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_generator() {
        // e^{[[0, −w], [w, 0]] h} = [[cos wh, −sin wh], [sin wh, cos wh]] (closed form).
        let mut m = [[0.0; MAX_AUG]; MAX_AUG];
        m[0][1] = -3.0;
        m[1][0] = 3.0;
        let e = expm(&m, 0.7, 2);
        let (c, s) = ((2.1f64).cos(), (2.1f64).sin());
        assert!((e[0][0] - c).abs() < 1e-14 && (e[0][1] + s).abs() < 1e-14);
        assert!((e[1][0] - s).abs() < 1e-14 && (e[1][1] - c).abs() < 1e-14);
    }

    #[test]
    fn double_eigenvalue_closed_form() {
        // docs/design/motor-closed-form.md: A0 = [[−400, 1], [−4e4, 0]] has the double eigenvalue −200, so
        // e^(A0 t) = e^(−200 t)(I + (A0 + 200 I) t).
        let mut m = [[0.0; MAX_AUG]; MAX_AUG];
        m[0][0] = -400.0;
        m[0][1] = 1.0;
        m[1][0] = -4e4;
        let t = 4e-4;
        let e = expm(&m, t, 2);
        let f = (-200.0 * t).exp();
        let want = [
            [f * (1.0 - 200.0 * t), f * t],
            [f * (-4e4 * t), f * (1.0 + 200.0 * t)],
        ];
        for i in 0..2 {
            for j in 0..2 {
                let scale = want[i][j].abs().max(1e-300);
                assert!((e[i][j] - want[i][j]).abs() / scale < 1e-13, "{i}{j}");
            }
        }
    }
}
