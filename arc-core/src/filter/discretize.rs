//! Exact zero-order-hold discretisation of the K-filters.
//!
//! For `x' = A0 x + b w` with `w` held over `[t, t + h]`:
//! `x(t + h) = Φ x(t) + Γ_b w`, with `Φ = e^(A0 h)` and `Γ_b = ∫_0^h e^(A0 s) ds b`.
//! Both come from one exponential of the augmented matrix
//! `M = [[A0, e_n, d], [0, 0, 0], [0, 0, 0]]`: `e^(M h) = [[Φ, Γ_en, Γ_d], [0, I]]`.
//! η and λ use `Γ_en`, the ψ_j use `Γ_d`. Computed once per sample time.

use super::expm::{expm, MAX_AUG};
use crate::limits::MAX_N;
use crate::Design;

/// The exact ZOH matrices of the K-filters for one sample time.
#[derive(Clone, Copy, Debug)]
pub struct Zoh {
    n: usize,
    h: f64,
    phi: [[f64; MAX_N]; MAX_N],
    gamma_en: [f64; MAX_N],
    gamma_d: [f64; MAX_N],
}

impl Zoh {
    /// The ZOH of `design`'s filters for sample time `h` (s). `h` must be
    /// positive and finite (checked by [`crate::Controller::new`]).
    pub fn new(design: &Design, h: f64) -> Self {
        let n = design.n();
        let k = design.k();
        let d = design.d_vector();
        let mut m = [[0.0; MAX_AUG]; MAX_AUG];
        for i in 0..n {
            m[i][0] = -k[i];
            if i + 1 < n {
                m[i][i + 1] = 1.0;
            }
            m[i][n + 1] = d[i];
        }
        m[n - 1][n] = 1.0;
        let e = expm(&m, h, n + 2);
        let mut zoh = Zoh {
            n,
            h,
            phi: [[0.0; MAX_N]; MAX_N],
            gamma_en: [0.0; MAX_N],
            gamma_d: [0.0; MAX_N],
        };
        for i in 0..n {
            zoh.phi[i][..n].copy_from_slice(&e[i][..n]);
            zoh.gamma_en[i] = e[i][n];
            zoh.gamma_d[i] = e[i][n + 1];
        }
        zoh
    }

    /// The sample time `h` (s).
    pub fn sample_time(&self) -> f64 {
        self.h
    }

    /// `Φ = e^(A0 h)`, row `i`.
    pub fn phi_row(&self, i: usize) -> &[f64] {
        &self.phi[i][..self.n]
    }

    /// `Γ_en = ∫_0^h e^(A0 s) ds e_n`.
    pub fn gamma_en(&self) -> &[f64] {
        &self.gamma_en[..self.n]
    }

    /// `Γ_d = ∫_0^h e^(A0 s) ds d`.
    pub fn gamma_d(&self) -> &[f64] {
        &self.gamma_d[..self.n]
    }

    fn advance(&self, x: &mut [f64], input: f64, g: &[f64; MAX_N]) {
        let n = self.n;
        let mut next = [0.0; MAX_N];
        for i in 0..n {
            let mut acc = g[i] * input;
            for j in 0..n {
                acc += self.phi[i][j] * x[j];
            }
            next[i] = acc;
        }
        x[..n].copy_from_slice(&next[..n]);
    }

    /// Advance η (input `y`) or λ (input `u`) by one sample: `x ← Φ x + Γ_en w`.
    pub fn advance_en(&self, x: &mut [f64], w: f64) {
        self.advance(x, w, &self.gamma_en);
    }

    /// Advance one ψ_j (input `q_j`) by one sample: `x ← Φ x + Γ_d q_j`.
    pub fn advance_d(&self, x: &mut [f64], q: f64) {
        self.advance(x, q, &self.gamma_d);
    }
}
