//! Exact zero-order-hold discretisation of the K-filters.
//!
//! For `x' = A0 x + b w` with `w` held over `[t, t + h]`:
//! `x(t + h) = Φ x(t) + Γ_b w`, with `Φ = e^(A0 h)` and `Γ_b = ∫_0^h e^(A0 s) ds b`.
//! Both come from one exponential of the augmented matrix
//! `M = [[A0, e_n, d], [0, 0, 0], [0, 0, 0]]`: `e^(M h) = [[Φ, Γ_en, Γ_d], [0, I]]`,
//! computed in balanced coordinates (see [`Zoh::new`]).
//! η and λ use `Γ_en`, the ψ_j use `Γ_d`. Computed once per sample time.

use super::expm::{expm, MAX_AUG};
use crate::limits::MAX_N;
use crate::{Design, DesignError};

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
    /// The ZOH of `design`'s filters for sample time `h` (s, positive and finite).
    pub fn new(design: &Design, h: f64) -> Result<Self, DesignError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(DesignError::SampleTime { value: h });
        }
        let n = design.n();
        let k = design.k();
        let d = design.d_vector();
        // Balance first: with D = diag(ω^i), ω = k_n^(1/n) (the observer's pole
        // scale), D⁻¹A0D has entries of order ω instead of ω^n, so the scaling and
        // squaring loses no digits to the companion form's non-normality.
        // (D⁻¹A0D)_ij = ω^(j−i) A0_ij; the inputs become D⁻¹b; Φ = D Φ' D⁻¹, Γ = D Γ'.
        let omega = libm::pow(k[n - 1], 1.0 / n as f64);
        let pow = |e: i32| libm::pow(omega, f64::from(e));
        let mut m = [[0.0; MAX_AUG]; MAX_AUG];
        for i in 0..n {
            m[i][0] = -k[i] * pow(-(i as i32));
            if i + 1 < n {
                m[i][i + 1] = omega;
            }
            m[i][n + 1] = d[i] * pow(-(i as i32));
        }
        m[n - 1][n] = pow(-(n as i32 - 1));
        let e = expm(&m, h, n + 2);
        let mut zoh = Zoh {
            n,
            h,
            phi: [[0.0; MAX_N]; MAX_N],
            gamma_en: [0.0; MAX_N],
            gamma_d: [0.0; MAX_N],
        };
        for i in 0..n {
            for j in 0..n {
                zoh.phi[i][j] = e[i][j] * pow(i as i32 - j as i32);
            }
            zoh.gamma_en[i] = e[i][n] * pow(i as i32);
            zoh.gamma_d[i] = e[i][n + 1] * pow(i as i32);
        }
        // e^(A0 h) of a Hurwitz A0 is bounded, but in f64 the scaling and
        // squaring breaks down when ω·h is astronomically large (a sample time
        // of 1e300 s, or poles of 1e100 rad/s): refuse rather than hand NaN on.
        let finite = (0..n).all(|i| {
            zoh.phi[i][..n].iter().all(|v| v.is_finite())
                && zoh.gamma_en[i].is_finite()
                && zoh.gamma_d[i].is_finite()
        });
        if !finite {
            return Err(DesignError::Discretisation {
                sample_time: h,
                omega,
            });
        }
        Ok(zoh)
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
    ///
    /// # Panics
    /// If `x` has fewer than `n` entries.
    pub fn advance_en(&self, x: &mut [f64], w: f64) {
        self.advance(x, w, &self.gamma_en);
    }

    /// Advance one ψ_j (input `q_j`) by one sample: `x ← Φ x + Γ_d q_j`.
    ///
    /// # Panics
    /// If `x` has fewer than `n` entries.
    pub fn advance_d(&self, x: &mut [f64], q: f64) {
        self.advance(x, q, &self.gamma_d);
    }

    /// Advance every filter of the sampled loop by one sample: `filters`
    /// holds `[η (n), λ (n), ψ_1 (n), …, ψ_p (n)]` (the order of the law's
    /// inputs), fed `y`, `u` and `q_1 … q_p`. The same operations in the same
    /// order as [`Zoh::advance_en`] and [`Zoh::advance_d`] (so the same bits),
    /// with `n` a constant of the code: each advance is a few unrolled
    /// products instead of two loops over a runtime `n`.
    ///
    /// # Panics
    /// If `filters` has fewer than `(2 + p)·n` entries or `q` fewer than `p`.
    #[inline]
    pub fn advance_filters(&self, filters: &mut [f64], y: f64, u: f64, q: &[f64]) {
        macro_rules! by_n {
            ($($n:literal)*) => {
                match self.n {
                    $($n => self.advance_filters_n::<$n>(filters, y, u, q),)*
                    _ => self.advance_filters_any(filters, y, u, q),
                }
            };
        }
        by_n!(1 2 3 4 5 6 7 8)
    }

    /// [`Zoh::advance_filters`] for `n = N`.
    #[inline]
    fn advance_filters_n<const N: usize>(&self, filters: &mut [f64], y: f64, u: f64, q: &[f64]) {
        let (eta, rest) = filters
            .split_first_chunk_mut::<N>()
            .expect("η has n entries");
        let (lambda, psi) = rest.split_first_chunk_mut::<N>().expect("λ has n entries");
        self.advance_fixed(eta, y, &self.gamma_en);
        self.advance_fixed(lambda, u, &self.gamma_en);
        for (row, &qj) in psi.chunks_exact_mut(N).zip(q) {
            let row: &mut [f64; N] = row.try_into().expect("a chunk of n");
            self.advance_fixed(row, qj, &self.gamma_d);
        }
    }

    /// [`Zoh::advance_filters`] for any `n` (the loops of [`Zoh::advance_en`]).
    fn advance_filters_any(&self, filters: &mut [f64], y: f64, u: f64, q: &[f64]) {
        let n = self.n;
        let (eta, rest) = filters.split_at_mut(n);
        let (lambda, psi) = rest.split_at_mut(n);
        self.advance_en(eta, y);
        self.advance_en(lambda, u);
        for (row, &qj) in psi.chunks_exact_mut(n).zip(q) {
            self.advance_d(row, qj);
        }
    }

    /// `x ← Φ x + g w` for `n = N` (the sums of [`Zoh::advance_en`], in
    /// its order).
    #[inline(always)]
    fn advance_fixed<const N: usize>(&self, x: &mut [f64; N], w: f64, g: &[f64; MAX_N]) {
        let mut next = [0.0; N];
        for i in 0..N {
            let mut acc = g[i] * w;
            for j in 0..N {
                acc += self.phi[i][j] * x[j];
            }
            next[i] = acc;
        }
        *x = next;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::poly::Complex;
    use crate::{DesignSpec, ObserverSpec, StepSpec};
    use alloc::string::ToString;

    fn design(poles: &[Complex]) -> Design {
        let steps = [
            StepSpec {
                g: 1.0,
                eps1: 1.0,
                eps2: 1.0,
                c_phi: &[1.0, 1.0, 1.0],
                c_theta: &[],
            },
            StepSpec {
                g: 1.0,
                eps1: 1.0,
                eps2: 1.0,
                c_phi: &[1.0, 1.0, 1.0],
                c_theta: &[1.0, 1.0, 1.0],
            },
        ];
        Design::new(&DesignSpec {
            n: 2,
            m: 0,
            d: &[1.0],
            p: 0,
            observer: ObserverSpec::Poles(poles),
            theta_min: &[-1.0, -1.0, 0.5],
            theta_max: &[1.0, 1.0, 2.0],
            theta_init: &[0.0, 0.0, 1.0],
            gamma: &[1.0, 1.0, 1.0],
            steps: &steps,
        })
        .expect("valid design")
    }

    #[test]
    fn an_astronomical_omega_times_sample_time_is_refused_not_nan() {
        // Double pole at −200: e^(A0 h) → 0 for long h, which f64 can still
        // compute at h = 1 s; at 1e308 s the scaling overflows.
        let d = design(&[Complex::real(-200.0); 2]);
        assert!(Zoh::new(&d, 1.0).is_ok());
        let e = Zoh::new(&d, 1e308).unwrap_err();
        assert!(
            matches!(e, DesignError::Discretisation { sample_time, .. } if sample_time == 1e308),
            "{e}"
        );
        assert!(
            e.to_string().contains("controller.sample_time = 1e308 s"),
            "{e}"
        );
        // Poles oscillating at 1e100 rad/s sampled at 4e-4 s.
        let fast = [
            Complex {
                re: -200.0,
                im: 1e100,
            },
            Complex {
                re: -200.0,
                im: -1e100,
            },
        ];
        let e = Zoh::new(&design(&fast), 4e-4).unwrap_err();
        assert!(e.to_string().contains("ω = k_n^(1/n) = 1e100 rad/s"), "{e}");
    }
}
