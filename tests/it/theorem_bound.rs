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
//! the run checks `κ T_s ≤ 0.1` at every sample (`MAX_KAPPA_TS`): a case
//! outside that premise is run again at `T_s/4` ([`run_within_premise`]) and
//! fails as a premise failure if it leaves it there too, never as a
//! "violation of Theorem 1". The check allows `V_ρ(t_k) ≤ (1 + 0.05)·bound(t_k)
//! + 10⁻¹²`: 5 % relative slack for the sampling and an absolute floor for
//! rounding near `V = 0`. The random runs stay far below the bound (V/bound ≤
//! 0.03), so they would not catch a λ_ρ off by 2; the near-tight cases with
//! V/bound ≈ 1 long after the start, one per ρ = 2, 3, 4, and the positive
//! controls (a bound with twice the decay rate is violated, one with half of
//! it is visibly loose) are in `theorem_tight.rs`.
//!
//! # Flakiness (fixed)
//!
//! The property draws a fresh seed every run, and a few ρ = 2 cases in a
//! hundred drove the loop gain past `0.1/T_s`: the test then failed on the
//! sampling premise, about once in 8 full runs. Found by running it many times
//! in release mode (2 × 180 cases, then 71 at `ARC_PROPTEST_SCALE=25`):
//!
//! - `(n, m, l, p) = (4, 2, 2, 0)`, seed 3246909716880343978, amplitude
//!   0.3396, ω 2.997: κT_s = 0.10049 at t = 0.227 s; `(2, 0, 0, 0)`, seed
//!   3846835801737675266, amplitude 0.4690, ω 2.372: κT_s = 0.10019 at
//!   t = 0.124 s. Borderline: at `T_s/4` they stay inside (κT_s ≤ 0.074) and
//!   meet the bound.
//! - `(2, 0, 0, 2)`, seed 11272402352536077376, amplitude 0.3084, ω 2.642:
//!   κT_s = 0.1003 at t = 0.095 s, and at `T_s/4` 0.1001 at t = 0.115 s. Here
//!   κ itself grows with the reference as it fades in: k_2s ∋ (c_φ2,b Γ_b
//!   φ_2,b)² with φ_2,b ∝ λ_2, the filtered control, and u ∝ k_2s z_2, so k_2s
//!   went from 2.5 to 5900 s⁻¹ while y rose to 5 cm (z stayed below 0.6 mm
//!   and V far below the bound); at the full 0.31 amplitude it is ~10⁵ s⁻¹,
//!   beyond any affordable T_s.
//!
//! The cause is the generator: its ranges (Γ ≤ 2, C_φ up to 0.9, amplitudes up
//! to 0.5) admit such cases, and the premise is a property of the sampled
//! check, not of the plant or of Theorem 1. So [`run_within_premise`] checks a
//! case that leaves the premise again at `T_s/4`, and a case that leaves it
//! there too is *rejected* (proptest draws another; more than one rejection
//! per four cases fails the test) instead of failing it; each rejection is
//! logged with its reason. A case that violates the bound, P1 or `z_1 = y −
//! y_r` inside the premise still fails. (A 150-case debug-build run at
//! `ARC_PROPTEST_SCALE=25`: 4 cases left the premise at `T_s = 10⁻⁴`, 3 met the
//! bound at `T_s/4`, 1 was rejected; worst V/bound 0.039.) The generator stays random (a fixed
//! seed would only hide the cases); each case prints its seed, and
//! `theorem_tight::past_premise_failures_meet_the_bound_at_a_finer_sample_time`
//! replays the three above.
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

use arc::core::law::Law;
use arc::core::stage::StageInput;
use arc::core::{
    Basis, Complex, Controller, Design, DesignSpec, LawOutput, ObserverSpec, Scalar, StepSpec,
};
use arc::sim::reference::{FadedSine, Reference};
use arc::sim::{ClassPlant, Plant};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

use crate::common::{with_big_stack, Rng};

fn cases() -> u32 {
    crate::common::proptest_cases(6)
}

/// The first `p ≤ 3` of `q = [sin y, cos 2t, tanh y]`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pick(pub usize);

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
pub(crate) struct Case {
    pub design: Design,
    pub theta: Vec<f64>,
    pub p: usize,
}

/// The largest loop gain × sample time a run accepts (module docs, "The
/// sampling margin").
pub(crate) const MAX_KAPPA_TS: f64 = 0.1;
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

pub(crate) fn random_case(n: usize, m: usize, l: usize, p: usize, seed: u64) -> Case {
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
pub(crate) fn reference(a: f64, w: f64, rho: usize) -> FadedSine {
    FadedSine::new(a, w / std::f64::consts::TAU, 0.25, rho).expect("reference")
}

/// The largest loop gain `κ_i` at `x`: the total coefficient of `z_i` in the
/// `ż_i` the law produces — `b_max/b_min · (k_1s + h_1/(4ε_11) + 1/(4ε_12))`
/// for step 1 and `k_is + h_i/(4ε_i1) + (∂α_(i−1)/∂y)²/(4ε_i2)` for `i ≥ 2`
/// (docs/design/sampled-loop.md). A sampled loop follows the continuous one only while
/// `κ T_s ≪ 1`.
fn loop_gain(d: &Design, jets: &Law, x: &StageInput<f64>, law: &LawOutput) -> f64 {
    let mut worst = 0.0f64;
    for i in 1..=d.rho() {
        let st = d.step(i);
        let phi = &law.phi[i - 1];
        let h = d.theta_m_sq() * d.uncertain().iter().map(|&r| phi[r] * phi[r]).sum::<f64>();
        let kappa = if i == 1 {
            d.theta_max()[d.n()] / d.b_min()
                * (law.k_s[0] + h / (4.0 * st.eps1) + 1.0 / (4.0 * st.eps2))
        } else {
            let dy = jets.jet(i - 1, x).d_y;
            law.k_s[i - 1] + h / (4.0 * st.eps1) + dy * dy / (4.0 * st.eps2)
        };
        worst = worst.max(kappa);
    }
    worst
}

/// How one run is set up: the reference, the sample time, the plant time
/// and the bound it is held to — Theorem 1's (57) with `λ_ρ` multiplied by
/// `lambda_scale` (1 for the theorem itself; other values are the positive
/// controls of `theorem_tight.rs`).
pub(crate) struct RunSpec<'a> {
    pub reference: &'a dyn Reference,
    pub ts: f64,
    pub duration: f64,
    pub lambda_scale: f64,
}

/// What a run saw.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Stats {
    /// The largest `V/bound` over the run.
    pub worst: f64,
    /// The largest `V/bound` after `t = 3/λ_ρ` (the theorem's λ_ρ), where
    /// the transient term of the bound has decayed by e³: a bound too loose
    /// by a factor 2 in λ_ρ is at most e^(−1.5) ≈ 0.22 of a tight one there.
    pub worst_late: f64,
    /// The same for the bound with λ_ρ halved (a positive control).
    pub worst_late_halved: f64,
    /// The largest loop gain × sample time.
    pub worst_kts: f64,
    /// The sample time used.
    pub ts: f64,
}

/// Why a run stopped.
#[derive(Debug)]
pub(crate) enum RunError {
    /// κT_s passed [`MAX_KAPPA_TS`]: the sampled loop left the premise under
    /// which it stands for the continuous one (a finer `T_s` may restore it).
    Premise(String),
    /// The check failed: the bound, P1, `z_1 = y − y_r`, a refused sample.
    Fail(String),
}

/// Run one case against the bound of `spec`; returns what it saw.
pub(crate) fn run(case: &Case, spec: &RunSpec<'_>) -> Result<Stats, RunError> {
    let fail = |m: String| Err(RunError::Fail(m));
    let d = &case.design;
    let rho = d.rho();
    let ts = spec.ts;
    let lambda_true = 2.0 * (1..=rho).map(|i| d.step(i).g).fold(f64::INFINITY, f64::min);
    let lambda = spec.lambda_scale * lambda_true;
    let eps_bar: f64 = (1..=rho).map(|i| d.step(i).eps1).sum::<f64>();
    let mut ctl = Controller::new(*d, Pick(case.p), ts, None).expect("controller");
    let mut plant = ClassPlant::new(d, &case.theta, Pick(case.p));
    let mut yr = vec![0.0; rho + 1];
    let steps = (spec.duration / ts).round() as usize;
    let (mut v0, mut worst, mut worst_late, mut worst_kts) = (0.0, 0.0f64, 0.0f64, 0.0f64);
    let mut worst_late_halved = 0.0f64;
    let bound_at = |lambda: f64, v0: f64, t: f64| {
        let e = (-lambda * t).exp();
        e * v0 + eps_bar / lambda * (1.0 - e)
    };
    for k in 0..steps {
        let t = k as f64 * ts;
        let y = plant.output(t);
        spec.reference.eval(t, &mut yr);
        let x = ctl.stage_input(t, y, &yr).expect("stage input");
        let s = match ctl.step(t, y, &yr) {
            Ok(s) => s,
            Err(e) => return fail(format!("sample {k}: {e}")),
        };
        if (s.law.z[0] - (y - yr[0])).abs() > 1e-12 * (1.0 + y.abs()) {
            return fail(format!(
                "t = {t}: z_1 = {} but y − y_r = {}",
                s.law.z[0],
                y - yr[0]
            ));
        }
        let v = 0.5 * s.law.z[..rho].iter().map(|z| z * z).sum::<f64>();
        if !(v.is_finite() && s.u.is_finite()) {
            return fail(format!("t = {t}: V = {v}, u = {}", s.u));
        }
        let kts = ts * loop_gain(d, ctl.compiled_law(), &x, &s.law);
        worst_kts = worst_kts.max(kts);
        if kts > MAX_KAPPA_TS {
            return Err(RunError::Premise(format!(
                "t = {t}: loop gain κT_s = {kts:e} above {MAX_KAPPA_TS} at T_s = {ts:e}: the sampled loop no longer follows the continuous one (the sampling premise, not Theorem 1, fails)"
            )));
        }
        if k == 0 {
            v0 = v;
        }
        let bound = bound_at(lambda, v0, t);
        if v > 1.05 * bound + 1e-12 {
            return fail(format!(
                "t = {t}: V = {v:e} above the bound {bound:e} (V(0) = {v0:e}, λρ = {lambda}, ε̄ρ1 = {eps_bar}, κT_s = {kts:e}, worst so far {worst_kts:e})"
            ));
        }
        if bound > 0.0 {
            worst = worst.max(v / bound);
            if t >= 3.0 / lambda_true {
                worst_late = worst_late.max(v / bound);
                worst_late_halved = worst_late_halved.max(v / bound_at(0.5 * lambda, v0, t));
            }
        }
        for (j, th) in ctl.theta_hat().iter().enumerate() {
            if *th < d.theta_min()[j] || *th > d.theta_max()[j] {
                return fail(format!("t = {t}: θ̂[{j}] = {th} outside its bounds"));
            }
        }
        plant.advance(t, ts, s.u, 2);
    }
    Ok(Stats {
        worst,
        worst_late,
        worst_late_halved,
        worst_kts,
        ts,
    })
}

/// [`run`] at `spec.ts`, and once more at `spec.ts / 4` if the first run left
/// the sampling premise: the premise is a property of the discretisation, so a
/// case whose loop gain grows past `0.1/T_s` is checked at a finer `T_s`
/// instead of being reported as a failure (module docs, "Flakiness").
pub(crate) fn run_within_premise(case: &Case, spec: &RunSpec<'_>) -> Result<Stats, RunError> {
    match run(case, spec) {
        Err(RunError::Premise(first)) => {
            let finer = RunSpec {
                ts: spec.ts / 4.0,
                ..*spec
            };
            run(case, &finer).map_err(|e| match e {
                RunError::Premise(m) => RunError::Premise(format!("{first}; and at T_s/4: {m}")),
                other => other,
            })
        }
        other => other,
    }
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
        let config = Config {
            // The runner is not tied to a source file, so proptest could not
            // persist failures anyway; each case's line below reproduces it.
            failure_persistence: None,
            // Cases outside the sampling premise are rejected (module docs,
            // "Flakiness"); more than one per four accepted fails the test.
            max_global_rejects: cases.div_ceil(4),
            ..Config::with_cases(cases)
        };
        let mut runner = TestRunner::new(config);
        let deep = *rho.end() > 2;
        let amp = if deep { AMP_DEEP } else { 0.05f64..0.5 };
        let strategy = (structure(rho), any::<u64>(), amp, 0.5f64..3.0);
        let worst = std::cell::Cell::new(0.0f64);
        let rejected = std::cell::Cell::new(0usize);
        runner
            .run(&strategy, |((n, m, l, p), seed, amp, w)| {
                let case = random_case(n, m, l, p, seed);
                let r = case.design.rho();
                let reference = reference(amp, w, r);
                let spec = RunSpec {
                    reference: &reference,
                    ts: if deep { TS_DEEP } else { 1e-4 },
                    // Deep recursions are slow: 1 s of plant time at ρ = 2, less beyond.
                    duration: match r {
                        2 => 1.0,
                        3 => 0.5,
                        4 => 0.3,
                        _ => 0.1,
                    },
                    lambda_scale: 1.0,
                };
                eprintln!("case (n, m, l, p) = ({n}, {m}, {l}, {p}), seed {seed}, amplitude {amp}, ω {w}:");
                let st = match run_within_premise(&case, &spec) {
                    Ok(st) => st,
                    Err(RunError::Premise(m)) => {
                        eprintln!("  rejected, outside the sampling premise: {m}");
                        rejected.set(rejected.get() + 1);
                        return Err(TestCaseError::reject(m));
                    }
                    Err(RunError::Fail(m)) => return Err(TestCaseError::fail(m)),
                };
                eprintln!(
                    "  max V/bound = {:.4}, max κT_s = {:.2e} at T_s = {:e}",
                    st.worst, st.worst_kts, st.ts
                );
                worst.set(worst.get().max(st.worst));
                Ok(())
            })
            .unwrap_or_else(|e| panic!("{e}"));
        eprintln!(
            "worst V/bound over all cases: {:.4}; {} cases rejected (outside the premise)",
            worst.get(),
            rejected.get()
        );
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
