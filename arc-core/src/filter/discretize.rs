//! Exact zero-order-hold discretisation of the K-filters.
//!
//! For `x' = A0 x + b w` with `w` held over `[t, t + h]`:
//! `x(t + h) = Φ x(t) + Γ_b w`, with `Φ = e^(A0 h)` and `Γ_b = ∫_0^h e^(A0 s) ds b`.
//! Both come from one exponential of the augmented matrix
//! `M = [[A0, e_n, d], [0, 0, 0], [0, 0, 0]]`: `e^(M h) = [[Φ, Γ_en, Γ_d], [0, I]]`,
//! computed in balanced coordinates (see [`Zoh::new`]).
//! η and λ use `Γ_en`, the ψ_j use `Γ_d`. Computed once per sample time.
//!
//! **The ramp hold of `y`** ([`OutputHold::Ramp`](super::OutputHold)): with
//! `y` over `[t_(k−1), t_k]` on the straight line from `y_(k−1)` to `y_k`,
//! `y(t_(k−1) + s) = y_(k−1) + (y_k − y_(k−1)) s/h`, the exact η advance is
//! the held one plus `Γ_r (y_k − y_(k−1))`, `Γ_r = ∫_0^h e^(A0 (h−s)) e_n
//! (s/h) ds`. It is the last column (the `w₂` input's) of the exponential of
//! the chain `M_r = [[A0, e_n, 0], [0, 0, 1/h], [0, 0, 0]]` (an input `w₁`
//! with `w₁' = w₂/h`, `w₂ = 1`: `w₁(s) = s/h`), taken in the same balanced
//! coordinates. (The closed form `A0⁻¹(Γ_en − h e_n)/h` cancels badly at
//! small `h`: the tests use it as a check only.)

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
    gamma_ramp: [f64; MAX_N],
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
        // The ramp chain: A0 and e_n as in `m`, then w₁' = w₂/h into e_n.
        let mut ramp = m;
        for row in ramp.iter_mut().take(n) {
            row[n + 1] = 0.0;
        }
        ramp[n][n + 1] = 1.0 / h;
        let e_ramp = expm(&ramp, h, n + 2);
        let mut zoh = Zoh {
            n,
            h,
            phi: [[0.0; MAX_N]; MAX_N],
            gamma_en: [0.0; MAX_N],
            gamma_d: [0.0; MAX_N],
            gamma_ramp: [0.0; MAX_N],
        };
        for i in 0..n {
            for j in 0..n {
                zoh.phi[i][j] = e[i][j] * pow(i as i32 - j as i32);
            }
            zoh.gamma_en[i] = e[i][n] * pow(i as i32);
            zoh.gamma_d[i] = e[i][n + 1] * pow(i as i32);
            zoh.gamma_ramp[i] = e_ramp[i][n + 1] * pow(i as i32);
        }
        // e^(A0 h) of a Hurwitz A0 is bounded, but in f64 the scaling and
        // squaring breaks down when ω·h is astronomically large (a sample time
        // of 1e300 s, or poles of 1e100 rad/s): refuse rather than hand NaN on.
        let finite = (0..n).all(|i| {
            zoh.phi[i][..n].iter().all(|v| v.is_finite())
                && zoh.gamma_en[i].is_finite()
                && zoh.gamma_d[i].is_finite()
                && zoh.gamma_ramp[i].is_finite()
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

    /// `Γ_r = ∫_0^h e^(A0 (h−s)) e_n (s/h) ds`: the η advance's ramp term,
    /// fed `y_k − y_(k−1)` ([`Zoh::add_ramp`]).
    pub fn gamma_ramp(&self) -> &[f64] {
        &self.gamma_ramp[..self.n]
    }

    /// `η ← η + Γ_r dy` with `dy = y_k − y_(k−1)`: after
    /// [`Zoh::advance_en`] with `y_(k−1)`, the exact advance of η for `y` on
    /// the straight line from `y_(k−1)` to `y_k` ([`super::OutputHold::Ramp`]).
    ///
    /// # Panics
    /// If `eta` has fewer than `n` entries.
    #[inline]
    pub fn add_ramp(&self, eta: &mut [f64], dy: f64) {
        for (x, g) in eta[..self.n].iter_mut().zip(&self.gamma_ramp) {
            *x += g * dy;
        }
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

    /// `η' = A0 η + e_n y(t)` integrated by classical RK4 with `steps`
    /// sub-steps over `[0, h]` (A0 from `k`: first column `−k`, ones above
    /// the diagonal) — the independent reference of the ramp tests.
    fn rk4(k: &[f64; 2], eta: [f64; 2], y: impl Fn(f64) -> f64, h: f64, steps: usize) -> [f64; 2] {
        let f = |t: f64, x: [f64; 2]| [-k[0] * x[0] + x[1], -k[1] * x[0] + y(t)];
        let dt = h / steps as f64;
        let mut x = eta;
        for i in 0..steps {
            let t = i as f64 * dt;
            let add = |x: [f64; 2], d: [f64; 2], s: f64| [x[0] + s * d[0], x[1] + s * d[1]];
            let k1 = f(t, x);
            let k2 = f(t + dt / 2.0, add(x, k1, dt / 2.0));
            let k3 = f(t + dt / 2.0, add(x, k2, dt / 2.0));
            let k4 = f(t + dt, add(x, k3, dt));
            for j in 0..2 {
                x[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
        }
        x
    }

    #[test]
    fn the_ramp_term_makes_the_eta_advance_exact_for_a_ramp() {
        // The motor's observer (double pole at −160: k = [320, 25600]) at
        // 2.5 kHz; y on the straight line from y(0) = a to y(h) = a + b h.
        let d = design(&[Complex::real(-160.0); 2]);
        let h = 4e-4;
        let zoh = Zoh::new(&d, h).unwrap();
        let k = [320.0, 25600.0];
        let (a, b) = (0.03, 0.25); // y = a + b t (m, m/s)
        let eta0 = [1.5e-4, -2.0e-3];
        let exact = rk4(&k, eta0, |t| a + b * t, h, 4000);
        let mut held = eta0;
        zoh.advance_en(&mut held, a);
        let mut ramp = held;
        zoh.add_ramp(&mut ramp, b * h); // y_k − y_(k−1)
        for j in 0..2 {
            let (err_ramp, err_held) = ((ramp[j] - exact[j]).abs(), (held[j] - exact[j]).abs());
            assert!(
                err_ramp <= 1e-12 * exact[j].abs(),
                "{j}: {} vs {}",
                ramp[j],
                exact[j]
            );
            // The held y alone misses the ramp by far more (the test can fail).
            assert!(
                err_held > 1e3 * err_ramp.max(1e-15 * exact[j].abs()),
                "{j}: {err_held:e} vs {err_ramp:e}"
            );
        }
    }

    /// A design of order `n` (m = 0, p = 0, ρ = n steps) with the observer
    /// poles `poles`: only its `A0` matters here.
    fn design_n(n: usize, poles: &[Complex]) -> Design {
        let ones = [1.0; 5];
        let steps: alloc::vec::Vec<StepSpec<'_>> = (0..n)
            .map(|i| StepSpec {
                g: 1.0,
                eps1: 1.0,
                eps2: 1.0,
                c_phi: &ones[..n + 1],
                c_theta: if i == 0 { &[] } else { &ones[..n + 1] },
            })
            .collect();
        let (mut lo, mut hi, mut init) = ([-1.0; 5], [1.0; 5], [0.0; 5]);
        (lo[n], hi[n], init[n]) = (0.5, 2.0, 1.0);
        Design::new(&DesignSpec {
            n,
            m: 0,
            d: &[1.0],
            p: 0,
            observer: ObserverSpec::Poles(poles),
            theta_min: &lo[..n + 1],
            theta_max: &hi[..n + 1],
            theta_init: &init[..n + 1],
            gamma: &ones[..n + 1],
            steps: &steps,
        })
        .expect("valid design")
    }

    #[test]
    fn the_ramp_vector_is_its_closed_form_at_orders_3_and_4() {
        // Γ_r = (1/h) ∫_0^h e^(A0 σ) (h − σ) dσ e_n = A0⁻¹ (Γ_en − h e_n)/h
        // (integrate σ e^(A0 σ) by parts, and ∫_0^h e^(A0 σ) dσ e_n = Γ_en);
        // A0 x = r solved by the companion form's back substitution:
        // −k_n x_1 = r_n, then x_(j+1) = r_j + k_j x_1.
        for (n, pole, h) in [(3, -120.0, 4e-4), (4, -300.0, 1e-4), (4, -50.0, 2e-3)] {
            let d = design_n(n, &[Complex::real(pole); 4][..n]);
            let zoh = Zoh::new(&d, h).unwrap();
            let k = d.k();
            let mut r: alloc::vec::Vec<f64> = zoh.gamma_en().iter().map(|g| g / h).collect();
            r[n - 1] -= 1.0;
            // The closed form cancels (Γ_en,n/h is 1 − O(h)): each entry is
            // judged against the size of the terms it is the difference of.
            let (mut want, mut size) = (alloc::vec![0.0; n], alloc::vec![0.0; n]);
            want[0] = -r[n - 1] / k[n - 1];
            size[0] = (1.0 + r[n - 1].abs()) / k[n - 1].abs();
            for j in 0..n - 1 {
                want[j + 1] = r[j] + k[j] * want[0];
                size[j + 1] = r[j].abs() + (k[j] * size[0]).abs();
            }
            for (i, &got) in zoh.gamma_ramp().iter().enumerate() {
                assert!(
                    (got - want[i]).abs() <= 1e-12 * size[i],
                    "n = {n}, h = {h}: Γ_r[{i}] = {got:e}, closed form {:e} (± {:e})",
                    want[i],
                    1e-12 * size[i]
                );
            }
        }
    }
}
