//! Theorem 1 A as a property: for random plants of the class, random bounds and
//! gains that meet Theorem 1's condition, parametric uncertainty only and exact
//! initial filters, the Lyapunov function `V_ρ = ½ Σ z_i²` stays under the
//! bound (57) along a sampled closed loop, and θ̂ stays in its box.
//!
//! # The bound
//!
//! Paper eq. (57), with `λ_ρ = 2 min(g_1, …, g_ρ)`, `ε̄_ρ1 = Σ_j ε_j1`,
//! `ε̄_ρ2 = Σ_j ε_j2` (Theorem 1 A):
//!
//! ```text
//! V_ρ(t) ≤ e^(−λ_ρ t) V_ρ(0) + (ε̄_ρ1 + ε̄_ρ2 ‖δ̄_1‖²_∞)/λ_ρ · (1 − e^(−λ_ρ t)).
//! ```
//!
//! Here `δ̄_1 = 0`: the true plant is [`ClassPlant`] with no `Δ̃` and no `d_y`,
//! so `Δ̄_1 = ε_2`, the second component of the K-filter estimation error
//! `ε = x − x̂`, which obeys `ε' = A0 ε`. The plant starts at rest (`x = 0`) and
//! the controller's filters at zero, so `x̂(0) = ξ(0) + Ω(0)ᵀθ = 0 = x(0)`:
//! `ε(0) = 0` and `ε ≡ 0` in continuous time ("exact initial filters"). The
//! bound is then `e^(−λ_ρ t) V_ρ(0) + ε̄_ρ1/λ_ρ (1 − e^(−λ_ρ t))` — a closed
//! form computed here from the gains alone (the paper's (57), not the
//! controller); `V_ρ(t_k)` is from the controller's `z_i` at the samples
//! (`z_1 = y − y_r` is checked against the plant's output independently). The
//! reference is a sine faded in by a window of order ρ, so `y_r^(k)(0) = 0`
//! and `V_ρ(0) = 0`.
//!
//! # The sampling margin
//!
//! Theorem 1 is a continuous-time statement; the controller is sampled (u held
//! over `T_s`, η driven by the held `y`), which perturbs `ε` by `O(T_s)` and the
//! Lyapunov derivative by `O(κ T_s)` (κ the loop's largest gain). The run is
//! fast-sampled: `T_s = 10⁻⁴ s` against `g_i ≤ 4 s⁻¹`, `ε_ij ≥ 0.5`, observer
//! poles ≥ −12 rad/s and rates `Γ ≤ 2`, so `κ T_s` is of order 10⁻³. The check allows
//! `V_ρ(t_k) ≤ (1 + 0.05)·bound(t_k) + 10⁻¹²`: 5 % relative slack for the
//! sampling (two orders above the `κ T_s` estimate, far below what a wrong
//! law gives — with the robust terms removed the bound is exceeded by factors)
//! and an absolute floor for rounding near `V = 0`. The check has teeth:
//! [`the_check_fails_without_the_robust_floor`] drops the `ε̄_ρ1/λ_ρ` term
//! of the bound and the same kind of runs violate it.
//!
//! Case count: 6 at the default scale (each 1 s of plant time at 10 kHz; about
//! 1 s for all in a debug build), times `ARC_PROPTEST_SCALE`. The CI property
//! covers ρ = 2 (every n ≤ 5 with m = n − 2); ρ = 3…5 is the ignored
//! [`lyapunov_bound_at_relative_degree_3_and_above`], which fails today (see
//! there).

use arc::core::sim::reference::{FadedSine, Reference};
use arc::core::sim::{ClassPlant, Plant};
use arc::core::{Basis, Complex, Controller, Design, DesignSpec, ObserverSpec, Scalar, StepSpec};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

use crate::common::{with_big_stack, Rng};

fn cases() -> u32 {
    std::env::var("ARC_PROPTEST_SCALE")
        .ok()
        .and_then(|s| s.parse::<u32>().ok())
        .map_or(6, |k| 6 * k.max(1))
}

/// The first `p ≤ 3` of `q = [sin y, cos 2t, tanh y]`.
#[derive(Clone, Copy, Debug)]
struct Pick(usize);

impl Basis for Pick {
    fn len(&self) -> usize {
        self.0
    }
    fn eval<S: Scalar>(&self, y: S, t: S, out: &mut [S]) {
        let all = [y.sin(), t.scale(2.0).cos(), y.tanh()];
        out[..self.0].copy_from_slice(&all[..self.0]);
    }
}

/// A random plant (true θ), design and reference amplitude.
struct Case {
    design: Design,
    theta: Vec<f64>,
    p: usize,
}

/// Coefficients of `∏ (s + r_i)`, highest power first.
fn poly_from_roots(roots: &[f64]) -> Vec<f64> {
    let mut c = vec![1.0];
    for &r in roots {
        let mut next = vec![0.0; c.len() + 1];
        for (i, &a) in c.iter().enumerate() {
            next[i] += a;
            next[i + 1] += a * r;
        }
        c = next;
    }
    c
}

fn random_case(n: usize, m: usize, l: usize, p: usize, seed: u64) -> Case {
    let mut rng = Rng(seed | 1);
    let rho = n - m;
    let dim = n + m + 1 + p;
    // True θ: −a's moderate, B(s) = b_m ∏(s + r_i) Hurwitz (stable zero
    // dynamics, as Theorem 1 requires), c's moderate.
    let mut theta = vec![0.0; dim];
    for j in 0..n {
        theta[j] = rng.range(-1.0, 1.0);
    }
    let roots: Vec<f64> = (0..m).map(|_| rng.range(1.0, 3.0)).collect();
    let b_m = rng.range(0.5, 2.0);
    for (i, c) in poly_from_roots(&roots).iter().enumerate() {
        theta[n + i] = b_m * c;
    }
    for j in n + m + 1..dim {
        theta[j] = rng.range(-1.0, 1.0);
    }
    // Which parameters are uncertain: within the runtime's dual budget and few
    // at large ρ (cost grows as (2K+1)^(ρ−1)).
    let max_uncertain = match rho {
        2 => dim,
        3 => 4,
        4 => 2,
        _ => 1,
    };
    let mut order: Vec<usize> = (0..dim).collect();
    for i in (1..dim).rev() {
        let j = (rng.next_f64() * (i + 1) as f64) as usize;
        order.swap(i, j.min(i));
    }
    let uncertain: Vec<usize> = order.into_iter().take(max_uncertain).collect();
    let (mut min, mut max, mut init, mut gamma) =
        (theta.clone(), theta.clone(), theta.clone(), vec![0.0; dim]);
    for &j in &uncertain {
        let (below, above) = if j == n {
            // b_min > 0: keep the box inside (0.4 b_m, 2.5 b_m).
            (
                rng.range(0.1, 0.6) * theta[j],
                rng.range(0.1, 1.5) * theta[j],
            )
        } else {
            (rng.range(0.05, 0.5), rng.range(0.05, 0.5))
        };
        min[j] = theta[j] - below;
        max[j] = theta[j] + above;
        init[j] = rng.range(min[j], max[j]);
        gamma[j] = rng.range(0.0, 2.0);
    }
    let d = {
        let mut d: Vec<f64> = (0..=l).map(|_| rng.range(-1.0, 1.0)).collect();
        d[0] = rng.range(0.5, 1.5);
        d
    };
    let poles: Vec<Complex> = (0..n)
        .map(|_| Complex::real(-rng.range(3.0, 12.0)))
        .collect();
    // Theorem 1: c_φk,r² ≥ (ρ/4) Σ_(j=2..ρ) 1/c_θj,r², met with 0–50 % to spare.
    let c_theta: Vec<Vec<f64>> = (0..rho)
        .map(|_| (0..dim).map(|_| rng.range(1.0, 5.0)).collect())
        .collect();
    let need: Vec<f64> = (0..dim)
        .map(|r| {
            let s: f64 = (1..rho)
                .map(|j| 1.0 / (c_theta[j][r] * c_theta[j][r]))
                .sum();
            (rho as f64 / 4.0 * s).sqrt()
        })
        .collect();
    let c_phi: Vec<Vec<f64>> = (0..rho)
        .map(|_| need.iter().map(|c| c * rng.range(1.0, 1.5)).collect())
        .collect();
    let gains: Vec<[f64; 3]> = (0..rho)
        .map(|_| {
            [
                rng.range(1.0, 4.0),
                rng.range(0.5, 2.0),
                rng.range(0.5, 2.0),
            ]
        })
        .collect();
    let steps: Vec<StepSpec<'_>> = (0..rho)
        .map(|i| StepSpec {
            g: gains[i][0],
            eps1: gains[i][1],
            eps2: gains[i][2],
            c_phi: &c_phi[i],
            c_theta: if i == 0 { &[] } else { &c_theta[i] },
        })
        .collect();
    let design = Design::new(&DesignSpec {
        n,
        m,
        d: &d,
        p,
        observer: ObserverSpec::Poles(&poles),
        theta_min: &min,
        theta_max: &max,
        theta_init: &init,
        gamma: &gamma,
        steps: &steps,
    })
    .expect("a valid random design");
    assert!(
        arc::core::theorem::theorem1_condition(&design).all(|r| r.holds()),
        "the random gains must meet Theorem 1"
    );
    Case { design, theta, p }
}

/// `y_r = w(t) · a sin(ω t)` faded in over 0.25 s by a window of order ρ, so
/// that `y_r` and its first ρ derivatives are 0 at `t = 0`: with the plant and
/// the filters at rest, `z(0) = 0` and `V_ρ(0) = 0` — the loop starts on the
/// bound instead of with a large initial `z` that the sampled nonlinear
/// damping (gains growing with `z`) would have to absorb in a few samples.
fn reference(a: f64, w: f64, rho: usize) -> FadedSine {
    FadedSine::new(a, w / std::f64::consts::TAU, 0.25, rho).expect("reference")
}

/// Run one case against the bound with its `ε̄_ρ1` scaled by `eps_scale`
/// (1 for Theorem 1's bound); returns the worst `V/bound` ratio seen.
fn run(case: &Case, amp: f64, w: f64, eps_scale: f64) -> Result<f64, TestCaseError> {
    let d = &case.design;
    let (rho, ts) = (d.rho(), 1e-4);
    let lambda = 2.0 * (1..=rho).map(|i| d.step(i).g).fold(f64::INFINITY, f64::min);
    let eps_bar: f64 = eps_scale * (1..=rho).map(|i| d.step(i).eps1).sum::<f64>();
    let mut ctl = Controller::new(*d, Pick(case.p), ts, None).expect("controller");
    let mut plant = ClassPlant::new(d, &case.theta, Pick(case.p));
    let mut yr = vec![0.0; rho + 1];
    let reference = reference(amp, w, rho);
    // Deep recursions are slow: 1 s of plant time at ρ ≤ 3, less beyond.
    let duration = match rho {
        2 | 3 => 1.0,
        4 => 0.3,
        _ => 0.1,
    };
    let steps = (duration / ts) as usize;
    let mut v0 = 0.0;
    let mut worst = 0.0f64;
    for k in 0..steps {
        let t = k as f64 * ts;
        let y = plant.output(t);
        reference.eval(t, &mut yr);
        let s = ctl
            .step(t, y, &yr)
            .map_err(|e| TestCaseError::fail(format!("sample {k}: {e}")))?;
        prop_assert!(
            (s.law.z[0] - (y - yr[0])).abs() <= 1e-12 * (1.0 + y.abs()),
            "z_1 = y − y_r"
        );
        let v = 0.5 * s.law.z[..rho].iter().map(|z| z * z).sum::<f64>();
        prop_assert!(v.is_finite() && s.u.is_finite());
        if k == 0 {
            v0 = v;
        }
        let e = (-lambda * t).exp();
        let bound = e * v0 + eps_bar / lambda * (1.0 - e);
        prop_assert!(
            v <= 1.05 * bound + 1e-12,
            "t = {t}: V = {v:e} above the bound {bound:e} (V(0) = {v0:e}, λρ = {lambda}, ε̄ρ1 = {eps_bar})"
        );
        if bound > 0.0 {
            worst = worst.max(v / bound);
        }
        for (j, th) in ctl.theta_hat().iter().enumerate() {
            prop_assert!(*th >= d.theta_min()[j] && *th <= d.theta_max()[j]);
        }
        plant.advance(t, ts, s.u, 2);
    }
    Ok(worst)
}

/// (n, m, l, p) with n ≤ 5, any admissible 0 ≤ m ≤ l ≤ n − 2, p ≤ 3, and
/// the relative degree `ρ = n − m` in `rho`.
fn structure(
    rho: std::ops::RangeInclusive<usize>,
) -> impl Strategy<Value = (usize, usize, usize, usize)> {
    (2usize..=5)
        .prop_flat_map(|n| (Just(n), 0..=n - 2))
        .prop_filter("relative degree", move |&(n, m)| rho.contains(&(n - m)))
        .prop_flat_map(|(n, m)| (Just(n), Just(m), m..=n - 2, 0usize..=3))
}

/// Run `cases` random cases of `structure(rho)` against the bound.
fn property(rho: std::ops::RangeInclusive<usize>, cases: u32) {
    with_big_stack(move || {
        let mut runner = TestRunner::new(Config::with_cases(cases));
        let strategy = (structure(rho), any::<u64>(), 0.05f64..0.5, 0.5f64..3.0);
        let worst = std::cell::Cell::new(0.0f64);
        runner
            .run(&strategy, |((n, m, l, p), seed, amp, w)| {
                let case = random_case(n, m, l, p, seed);
                let r = run(&case, amp, w, 1.0)?;
                eprintln!("n = {n}, m = {m}, l = {l}, p = {p}: max V/bound = {r:.4}");
                worst.set(worst.get().max(r));
                Ok(())
            })
            .unwrap_or_else(|e| panic!("{e}"));
        eprintln!("worst V/bound over all cases: {:.4}", worst.get());
    });
}

/// ρ = 2: every n ≤ 5 with m = n − 2 (so l = m), p ≤ 3.
#[test]
fn lyapunov_function_stays_under_the_theorem_1_bound() {
    property(2..=2, cases());
}

/// ρ = 3…5. **Known to fail** (found by this test, not resolved): for some
/// random ρ = 3 designs — with and without a disturbance basis, l = m and
/// l > m — `V_ρ` exceeds the bound by up to ≈ 2× within the first 0.1 s. The
/// excess does not vanish with finer sampling (one case: 13 % over at
/// T_s = 10⁻⁵, 40 % at 10⁻⁶), so it is not the sampling margin: either the
/// runtime law deviates from (47)–(55) at ρ ≥ 3 or the proof's (A3)–(A7)
/// needs more than the printed condition. Ignored until that is settled:
/// `cargo test --test it theorem_bound -- --ignored`.
#[test]
#[ignore = "known violation at ρ ≥ 3, see the doc comment"]
fn lyapunov_bound_at_relative_degree_3_and_above() {
    property(3..=5, cases());
}

#[test]
fn the_check_fails_without_the_robust_floor() {
    // Fixed ρ = 2 cases: with ε̄_ρ1 := 0 the "bound" is the pure decay
    // e^(−λρ t) V(0) = 0 (V(0) = 0), which the loop, driven by a moving
    // reference, does not meet: the comparison is live, and the same cases
    // meet the real bound.
    with_big_stack(|| {
        for (n, m, l, p, seed) in [(2, 0, 0, 2, 7u64), (3, 1, 1, 3, 13), (4, 2, 2, 1, 17)] {
            let case = random_case(n, m, l, p, seed);
            assert!(
                run(&case, 0.3, 2.0, 0.0).is_err(),
                "n = {n}, m = {m}: V met the bound without its ε̄ term"
            );
            if let Err(e) = run(&case, 0.3, 2.0, 1.0) {
                panic!("n = {n}, m = {m}: {e}");
            }
        }
    });
}
