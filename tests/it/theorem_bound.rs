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
//! and `V_ρ(0) = 0` — except at ρ ≥ 3 with the time-varying basis `cos 2t`
//! (p ≥ 2), where `ψ'(0) = d·q(0, 0) ≠ 0` enters `α̇_(ρ−2)c` and `z_ρ(0) ≠ 0`;
//! the bound then starts at that `V_ρ(0)`.
//!
//! # The sampling margin
//!
//! Theorem 1 is a continuous-time statement; the controller is sampled (u held
//! over `T_s`, η driven by the held `y`), which perturbs `ε` by `O(T_s)` and the
//! Lyapunov derivative by `O(κ T_s)`, κ the loop gain: the total coefficient
//! of `z_i` in `ż_i` ([`loop_gain`]: `b_max/b_min·(k_1s + h_1/(4ε_11) +
//! 1/(4ε_12))`, `k_is + h_i/(4ε_i1) + (∂α_(i−1)/∂y)²/(4ε_i2)`). Once `κ T_s`
//! nears 1 the sampled loop is a different (and, past 2, unstable) system, so
//! the run **asserts** `κ T_s ≤ 0.1` at every sample (`MAX_KAPPA_TS`): a case
//! outside that premise fails as such, never as a "violation of Theorem 1".
//! The check allows `V_ρ(t_k) ≤ (1 + 0.05)·bound(t_k) + 10⁻¹²`: 5 % relative
//! slack for the sampling and an absolute floor for rounding near `V = 0`. The
//! comparison is live: [`the_check_fails_without_the_robust_floor`] drops the
//! `ε̄_ρ1/λ_ρ` term of the bound and the same kind of runs violate it. That
//! only shows the check runs (with `V(0) = 0` the reduced bound is 0); the
//! random runs stay well below the bound, so this property would not catch,
//! say, a λ_ρ off by 2 — the near-tight check of (57) is
//! `assist::bound_57_holds_in_simulation_with_known_delta_bar` (V within 2×
//! of the bound, δ̄ derived by hand).
//!
//! **κ compounds with ρ.** At ρ = 2 (`T_s = 10⁻⁴ s`, `g_i ≤ 4 s⁻¹`, `ε_ij ≥
//! 0.5`, observer poles in [−12, −3] rad/s, `Γ ≤ 2`) κT_s stays near 10⁻³. At
//! ρ = 3 with the same ranges it is 0.1–2 at `T_s = 10⁻⁴`: `∂α_2/∂y` is
//! already ≈ −500 at rest (the observer's `k_i` up to 12³ enter through
//! `ξ_i = A0^i η`, and `κ_2 ∂α_1/∂y`), so `(∂α_2/∂y)²/(4ε_32)` alone is ≈ 6·10⁴
//! s⁻¹, and `h_3`, `k_3s` (both ∝ `(∂α_2/∂y)²‖ω‖²`) grow to 10⁵–10⁶ along the
//! run. That — not the law, not the theorem — was the "≈ 2× over the bound"
//! this test used to report at ρ = 3: e.g. `(n, m, l, p) = (3, 0, 0, 0)`,
//! seed 4065612160244125416, `T_s = 10⁻⁴`: `z_3` is multiplied by ≈ −5 per
//! sample from the first samples (`1 − κ_3 T_s`, κ_3 ≈ 6·10⁴) and `V` is 10×
//! the bound at `t = 1 ms`; at `T_s = 10⁻⁶` the same case runs until κ_3
//! reaches ≈ 2/T_s (t ≈ 65 ms) and then diverges — hence "finer sampling does
//! not help". Evaluated on the exact continuous flow (central differences of
//! the law's `z_i` along the plant + filter + `Proj(Γτ)` vector field), the
//! same run satisfies the Lemma's `ż_i` (51) for every `i` (including the
//! `−∂α_(i−1)/∂θ̂·θ̂'` term) and `V̇ ≤ −Σ g_i z_i² + ε̄_ρ1` with a margin of
//! ≈ ε̄_ρ1 throughout. So the ρ = 3 property samples at `T_s = 2·10⁻⁵ s` with
//! observer poles in [−4, −1] rad/s, `ε_i2 ∈ [20, 40]` (ε_i2 weighs only
//! `δ̄_1 = 0` here, so it is free for the bound) and amplitudes 0.01–0.05,
//! which keeps κT_s of order 10⁻². (Largest κT_s seen over 120 ρ = 2 and 60
//! ρ = 3 release-mode cases: ≈ 0.05, with V/bound far below 1 apart from
//! `t = 0` when `V_ρ(0) > 0`.)
//!
//! Case count: 6 at the default scale for ρ = 2 (each 1 s of plant time at 10
//! kHz) and 3 for ρ = 3 (each 0.5 s at 50 kHz), times `ARC_PROPTEST_SCALE`.
//! ρ = 4, 5 is the ignored [`lyapunov_bound_at_relative_degree_4_and_5`]: the
//! compounding makes κT_s ≫ 1 there even with these ranges (a ρ = 4 case:
//! κT_s ≈ 3 at `t = 0`; a ρ = 5 case on wider ranges: ≈ 10²⁸), so a sampled
//! run cannot check Theorem 1 there; it fails on the premise, which says
//! nothing about the theorem.

use arc::core::sim::reference::{FadedSine, Reference};
use arc::core::sim::{ClassPlant, Plant};
use arc::core::stage::{stage_jet, StageInput};
use arc::core::{
    Basis, Complex, Controller, Design, DesignSpec, LawOutput, ObserverSpec, Scalar, StepSpec,
};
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
    fn eval<S: Scalar>(&self, y: S, t: S, _yr: &[S; 3], out: &mut [S]) {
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

/// The largest loop gain × sample time a run accepts (module docs, "The
/// sampling margin").
const MAX_KAPPA_TS: f64 = 0.1;
/// Sample time at ρ ≥ 3 (10⁻⁴ s at ρ = 2).
const TS_DEEP: f64 = 2e-5;
/// Reference amplitudes at ρ ≥ 3 (0.05–0.5 at ρ = 2).
const AMP_DEEP: std::ops::Range<f64> = 0.01..0.05;
/// Observer pole magnitudes at ρ ≥ 3, rad/s ([3, 12] at ρ = 2).
const POLES_DEEP: (f64, f64) = (1.0, 4.0);
/// `ε_i2` at ρ ≥ 3 ([0.5, 2] at ρ = 2).
const EPS2_DEEP: (f64, f64) = (20.0, 40.0);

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
        .map(|_| {
            let (lo, hi) = if rho == 2 { (3.0, 12.0) } else { POLES_DEEP };
            Complex::real(-rng.range(lo, hi))
        })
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
    // ε_i2 weighs only δ̄_1, which is 0 here, so it is free for the bound; at
    // ρ ≥ 3 it is taken large because (∂α_(i−1)/∂y)²/(4ε_i2) compounds through
    // the recursion and would make the loop gain too large for T_s (see
    // "The sampling margin").
    let eps2 = if rho == 2 { (0.5, 2.0) } else { EPS2_DEEP };
    let gains: Vec<[f64; 3]> = (0..rho)
        .map(|_| {
            [
                rng.range(1.0, 4.0),
                rng.range(0.5, 2.0),
                rng.range(eps2.0, eps2.1),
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

/// The largest loop gain `κ_i` at `x`: the total coefficient of `z_i` in the
/// `ż_i` the law produces — `b_max/b_min · (k_1s + h_1/(4ε_11) + 1/(4ε_12))`
/// for step 1 and `k_is + h_i/(4ε_i1) + (∂α_(i−1)/∂y)²/(4ε_i2)` for `i ≥ 2`
/// (DESIGN.md §4). A sampled loop follows the continuous one only while
/// `κ T_s ≪ 1`.
fn loop_gain(d: &Design, basis: &Pick, x: &StageInput<f64>, law: &LawOutput) -> f64 {
    let mut worst = 0.0f64;
    for i in 1..=d.rho() {
        let st = d.step(i);
        let phi = &law.phi[i - 1];
        let h = d.theta_m_sq() * d.uncertain().iter().map(|&r| phi[r] * phi[r]).sum::<f64>();
        let kappa = if i == 1 {
            d.theta_max()[d.n()] / d.b_min()
                * (law.k_s[0] + h / (4.0 * st.eps1) + 1.0 / (4.0 * st.eps2))
        } else {
            let dy = stage_jet(d, basis, i - 1, x).d_y;
            law.k_s[i - 1] + h / (4.0 * st.eps1) + dy * dy / (4.0 * st.eps2)
        };
        worst = worst.max(kappa);
    }
    worst
}

/// Run one case against the bound with its `ε̄_ρ1` scaled by `eps_scale`
/// (1 for Theorem 1's bound); returns the worst `V/bound` ratio seen.
fn run(case: &Case, amp: f64, w: f64, eps_scale: f64) -> Result<(f64, f64), TestCaseError> {
    let d = &case.design;
    let rho = d.rho();
    let ts = if rho == 2 { 1e-4 } else { TS_DEEP };
    let lambda = 2.0 * (1..=rho).map(|i| d.step(i).g).fold(f64::INFINITY, f64::min);
    let eps_bar: f64 = eps_scale * (1..=rho).map(|i| d.step(i).eps1).sum::<f64>();
    let mut ctl = Controller::new(*d, Pick(case.p), ts, None).expect("controller");
    let mut plant = ClassPlant::new(d, &case.theta, Pick(case.p));
    let mut yr = vec![0.0; rho + 1];
    let reference = reference(amp, w, rho);
    // Deep recursions are slow: 1 s of plant time at ρ = 2, less beyond.
    let duration = match rho {
        2 => 1.0,
        3 => 0.5,
        4 => 0.3,
        _ => 0.1,
    };
    let steps = (duration / ts) as usize;
    let mut v0 = 0.0;
    let mut worst = 0.0f64;
    let mut worst_kts = 0.0f64;
    for k in 0..steps {
        let t = k as f64 * ts;
        let y = plant.output(t);
        reference.eval(t, &mut yr);
        let x = ctl.stage_input(t, y, &yr).expect("stage input");
        let s = ctl
            .step(t, y, &yr)
            .map_err(|e| TestCaseError::fail(format!("sample {k}: {e}")))?;
        prop_assert!(
            (s.law.z[0] - (y - yr[0])).abs() <= 1e-12 * (1.0 + y.abs()),
            "z_1 = y − y_r"
        );
        let v = 0.5 * s.law.z[..rho].iter().map(|z| z * z).sum::<f64>();
        prop_assert!(v.is_finite() && s.u.is_finite());
        let kts = ts * loop_gain(d, &Pick(case.p), &x, &s.law);
        worst_kts = worst_kts.max(kts);
        prop_assert!(
            kts <= MAX_KAPPA_TS,
            "t = {t}: loop gain κT_s = {kts:e} above {MAX_KAPPA_TS}: the sampled loop no longer follows the continuous one (the sampling premise, not Theorem 1, fails)"
        );
        if k == 0 {
            v0 = v;
        }
        let e = (-lambda * t).exp();
        let bound = e * v0 + eps_bar / lambda * (1.0 - e);
        prop_assert!(
            v <= 1.05 * bound + 1e-12,
            "t = {t}: V = {v:e} above the bound {bound:e} (V(0) = {v0:e}, λρ = {lambda}, ε̄ρ1 = {eps_bar}, κT_s = {kts:e}, worst so far {worst_kts:e})"
        );
        if bound > 0.0 {
            worst = worst.max(v / bound);
        }
        for (j, th) in ctl.theta_hat().iter().enumerate() {
            prop_assert!(*th >= d.theta_min()[j] && *th <= d.theta_max()[j]);
        }
        plant.advance(t, ts, s.u, 2);
    }
    Ok((worst, worst_kts))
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
        let amp = if *rho.end() == 2 {
            0.05f64..0.5
        } else {
            AMP_DEEP
        };
        let strategy = (structure(rho), any::<u64>(), amp, 0.5f64..3.0);
        let worst = std::cell::Cell::new(0.0f64);
        runner
            .run(&strategy, |((n, m, l, p), seed, amp, w)| {
                let case = random_case(n, m, l, p, seed);
                let (r, kts) = run(&case, amp, w, 1.0)?;
                eprintln!("n = {n}, m = {m}, l = {l}, p = {p}: max V/bound = {r:.4}, max κT_s = {kts:.2e}");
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

/// ρ = 4, 5: outside what a sampled run can check at any affordable `T_s`
/// (module docs, "κ compounds with ρ"): the run fails on the sampling premise
/// `κT_s ≤ 0.1`, not on the bound. Kept to measure κT_s:
/// `cargo test --release --test it theorem_bound -- --ignored --nocapture`.
#[test]
#[ignore = "κT_s ≫ 1 at ρ ≥ 4: the sampled loop cannot test Theorem 1 there"]
fn lyapunov_bound_at_relative_degree_4_and_5() {
    property(4..=5, cases());
}

/// ρ = 3: every n ≤ 5 with m = n − 3, l ≥ m, p ≤ 3, on the tighter ranges of
/// the module docs.
#[test]
fn lyapunov_bound_at_relative_degree_3() {
    property(3..=3, cases().div_ceil(2));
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
