//! K-filters: the algebraic identities ξ_i = A0^i η, ξ_n = −A0^n η, v_i = A0^i λ
//! against the paper's filters (7) integrated directly, and the exact ZOH
//! against a fine RK4 integration with the input held.
//!
//! The references share nothing with the library's filter code: A0 (first
//! column −k, ones on the super-diagonal), the observer gains k (the
//! coefficients of ∏(s − p_i)) and the padded D(s) vector `d = [0_(n−l−1);
//! d_l … d_0]` are all written out here from their definitions.

use arc::core::filter::Zoh;
use arc::core::stage::{Regressor, StageInput};
use arc::core::Design;

use crate::common::{
    a0_times, observer_gains, padded_d, rel_close, small_d, small_design, small_poles,
};

/// RK4 of x' = A0 x + b w(t) over [0, T] with `steps` steps.
fn rk4(
    k: &[f64],
    b: &[f64],
    w: impl Fn(f64) -> f64,
    x0: &[f64],
    t_end: f64,
    steps: usize,
) -> Vec<f64> {
    let n = x0.len();
    let f = |t: f64, x: &[f64]| {
        let mut o = a0_times(k, x);
        for i in 0..n {
            o[i] += b[i] * w(t);
        }
        o
    };
    let dt = t_end / steps as f64;
    let mut x = x0.to_vec();
    for s in 0..steps {
        let t = s as f64 * dt;
        let add = |a: &[f64], c: f64, d: &[f64]| {
            a.iter().zip(d).map(|(p, q)| p + c * q).collect::<Vec<_>>()
        };
        let k1 = f(t, &x);
        let k2 = f(t + dt / 2.0, &add(&x, dt / 2.0, &k1));
        let k3 = f(t + dt / 2.0, &add(&x, dt / 2.0, &k2));
        let k4 = f(t + dt, &add(&x, dt, &k3));
        for i in 0..n {
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    x
}

fn unit(n: usize, i: usize) -> Vec<f64> {
    let mut e = vec![0.0; n];
    e[i] = 1.0;
    e
}

#[test]
fn algebraic_filters_equal_integrated_filters() {
    // n = 4, m = 1: the paper's ξ_i' = A0 ξ_i + e_(n−i) y, ξ_n' = A0 ξ_n + k y,
    // v_i' = A0 v_i + e_(n−i) u, all from rest, against η and λ and the
    // library's second components in ω.
    let d: Design = small_design(4, 1, 2, false);
    let (n, m) = (d.n(), d.m());
    let k = observer_gains(&d, &small_poles(n));
    let y = |t: f64| (3.0 * t).sin() + 0.5 * t;
    let u = |t: f64| (1.7 * t).cos();
    let t_end = 1.3;
    let steps = 20_000;
    let zero = vec![0.0; n];
    let eta = rk4(&k, &unit(n, n - 1), y, &zero, t_end, steps);
    let lambda = rk4(&k, &unit(n, n - 1), u, &zero, t_end, steps);
    let mut x = StageInput::zeros();
    x.y = y(t_end);
    x.eta[..n].copy_from_slice(&eta);
    x.lambda[..n].copy_from_slice(&lambda);
    let reg = Regressor::new(&d, &x);
    for i in 0..n {
        let xi = rk4(&k, &unit(n, n - 1 - i), y, &zero, t_end, steps);
        let want = if i == n - 1 { xi[1] + x.y } else { xi[1] };
        assert!(
            rel_close(reg.omega[n - 1 - i], want, 1e-10, 1e-12),
            "ξ_{i},2"
        );
    }
    let xi_n = rk4(&k, &k, y, &zero, t_end, steps);
    assert!(
        rel_close(reg.xi_n2, xi_n[1], 1e-10, 1e-12),
        "ξ_n,2: {} vs {}",
        reg.xi_n2,
        xi_n[1]
    );
    for i in 0..=m {
        let v = rk4(&k, &unit(n, n - 1 - i), u, &zero, t_end, steps);
        assert!(
            rel_close(reg.omega[n + m - i], v[1], 1e-10, 1e-12),
            "v_{i},2"
        );
        if i == m {
            for c in 0..n {
                assert!(rel_close(reg.v_m[c], v[c], 1e-10, 1e-12), "v_m[{c}]");
            }
        }
    }
}

#[test]
fn exact_zoh_equals_fine_rk4() {
    for (n, m, l) in [(2, 0, 0), (3, 0, 1), (4, 1, 2), (6, 4, 4)] {
        let d = small_design(n, m, l, false);
        let k = observer_gains(&d, &small_poles(n));
        let h = 0.05;
        let zoh = Zoh::new(&d, h).expect("positive h");
        let x0: Vec<f64> = (0..n).map(|i| 0.3 - 0.1 * i as f64).collect();
        // η/λ channel: input e_n w, w held at 0.7.
        let mut x = x0.clone();
        zoh.advance_en(&mut x, 0.7);
        let want = rk4(&k, &unit(n, n - 1), |_| 0.7, &x0, h, 2000);
        // ψ channel: input d q, q held at −1.1.
        let mut p = x0.clone();
        zoh.advance_d(&mut p, -1.1);
        let want_p = rk4(&k, &padded_d(n, &small_d(l)), |_| -1.1, &x0, h, 2000);
        for i in 0..n {
            assert!(
                rel_close(x[i], want[i], 1e-12, 1e-12),
                "n={n} η[{i}]: {} vs {}",
                x[i],
                want[i]
            );
            assert!(rel_close(p[i], want_p[i], 1e-12, 1e-12), "n={n} ψ[{i}]");
        }
    }
}

#[test]
fn motor_zoh_matches_the_closed_form_of_motor_rho2() {
    // docs/design/motor-closed-form.md: e^(A0 t) = e^(−200 t)(I + (A0 + 200 I) t), Γ_d = A0⁻¹(Φ − I) e2
    // at T_s = 4e-4 — computed here from that closed form, not from the library.
    let spec = crate::motor_law::motor_spec();
    let zoh = Zoh::new(&spec.design, 4e-4).expect("positive h");
    let t: f64 = 4e-4;
    let f = (-200.0 * t).exp();
    let phi = [
        [f * (1.0 - 200.0 * t), f * t],
        [-4e4 * t * f, f * (1.0 + 200.0 * t)],
    ];
    // A0⁻¹ = [[0, −1/k2], [1, −k1/k2]]; (Φ − I) e2 = [φ01, φ11 − 1].
    let (a, b) = (phi[0][1], phi[1][1] - 1.0);
    let gamma = [-b / 4e4, a - 400.0 / 4e4 * b];
    for i in 0..2 {
        for j in 0..2 {
            assert!(rel_close(zoh.phi_row(i)[j], phi[i][j], 1e-13, 1e-300));
        }
        assert!(
            rel_close(zoh.gamma_en()[i], gamma[i], 1e-11, 1e-300),
            "{} vs {}",
            zoh.gamma_en()[i],
            gamma[i]
        );
    }
    // And the printed values of docs/design/motor-closed-form.md (9 digits).
    assert!(rel_close(zoh.phi_row(0)[0], 0.849267039, 1e-9, 0.0));
    assert!(rel_close(zoh.gamma_en()[1], 3.99589998e-4, 1e-8, 0.0));
}

#[test]
fn zoh_of_a_sixth_order_fast_observer_keeps_its_digits() {
    // n = 6, six poles at −200 (k_6 = 200⁶ = 6.4e13), T_s = 4e-4: ‖A0 h‖ ~ 1e10, where
    // unbalanced scaling and squaring loses ~6 digits. Independent closed form:
    // A0 + 200 I is nilpotent, so e^(A0 h) = e^(−200h) Σ_(j<6) (A0 + 200 I)^j h^j / j!,
    // evaluated here in the balanced basis D = diag(200^i) where all terms are O(1).
    use arc::core::{Complex, DesignSpec, ObserverSpec, StepSpec};
    let n = 6;
    let poles = vec![Complex::real(-200.0); n];
    let ones = vec![1.0; n + 1];
    let (min, max): (Vec<f64>, Vec<f64>) = (0..=n)
        .map(|j| if j == n { (0.5, 2.0) } else { (0.0, 0.0) })
        .unzip();
    let steps: Vec<StepSpec<'_>> = (1..=n)
        .map(|i| StepSpec {
            g: 1.0,
            eps1: 1.0,
            eps2: 1.0,
            c_phi: &ones,
            c_theta: if i == 1 { &[] } else { &ones },
        })
        .collect();
    let d = arc::core::Design::new(&DesignSpec {
        n,
        m: 0,
        d: &[1.0],
        p: 0,
        observer: ObserverSpec::Poles(&poles),
        theta_min: &min,
        theta_max: &max,
        theta_init: &max,
        gamma: &ones,
        steps: &steps,
    })
    .expect("design");
    let h = 4e-4;
    let zoh = Zoh::new(&d, h).expect("positive h");
    let k = observer_gains(&d, &[-200.0; 6]);
    let w: f64 = 200.0;
    // Balanced N' = D⁻¹(A0 + 200 I)D: N'_i0 = −k_i w^(−i) (+200 on (0,0)), N'_(i,i+1) = w.
    let mut nb = vec![vec![0.0; n]; n];
    for i in 0..n {
        nb[i][0] = -k[i] * w.powi(-(i as i32));
        if i + 1 < n {
            nb[i][i + 1] = w;
        }
        nb[i][i] += 200.0;
    }
    let mut term = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| if i == j { 1.0 } else { 0.0 })
                .collect::<Vec<f64>>()
        })
        .collect::<Vec<_>>();
    let mut sum = term.clone();
    for j in 1..n {
        let next: Vec<Vec<f64>> = (0..n)
            .map(|r| {
                (0..n)
                    .map(|c| (0..n).map(|q| term[r][q] * nb[q][c]).sum::<f64>() * h / j as f64)
                    .collect()
            })
            .collect();
        term = next;
        for r in 0..n {
            for c in 0..n {
                sum[r][c] += term[r][c];
            }
        }
    }
    let f = (-200.0 * h).exp();
    for r in 0..n {
        for c in 0..n {
            // Compare in the balanced basis: Φ'_rc = Φ_rc w^(c−r).
            let got = zoh.phi_row(r)[c] * w.powi(c as i32 - r as i32);
            let want = f * sum[r][c];
            assert!((got - want).abs() < 1e-12, "Φ'[{r}][{c}]: {got} vs {want}");
        }
    }
}
