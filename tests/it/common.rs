//! Shared helpers of the integration tests: a seeded PRNG, relative
//! comparison, and small plants of the class that no issue lists.

use arc::core::stage::StageInput;
use arc::core::{Basis, Complex, Design, DesignSpec, ObserverSpec, Scalar, StepSpec};

/// Report that the running test skips its checks (`why`), or fail it when
/// `ARC_NO_SKIP` is set (CI sets it: a CI run must not pass by skipping).
///
/// libtest has no "skipped" outcome for a test that decides at run time, and it
/// captures `eprintln!`; so the line goes straight to the process's standard
/// error, where it shows up next to the test's `ok` whether or not output is
/// captured.
pub fn skip(why: &str) {
    use std::io::Write;
    let test = std::thread::current()
        .name()
        .unwrap_or("<unnamed test>")
        .to_string();
    assert!(
        std::env::var_os("ARC_NO_SKIP").is_none(),
        "{test}: {why}; ARC_NO_SKIP is set, so skipping is a failure"
    );
    let _ = writeln!(std::io::stderr(), "SKIPPED {test}: {why}");
}

/// xorshift64*: reproducible pseudo-random numbers without a dependency.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next_f64()
    }
}

/// A property test's case count: `base`, times `ARC_PROPTEST_SCALE` when that
/// variable holds a positive integer (CI runs the base; run more locally).
pub fn proptest_cases(base: u32) -> u32 {
    std::env::var("ARC_PROPTEST_SCALE")
        .ok()
        .and_then(|s| s.parse::<u32>().ok())
        .map_or(base, |k| base.saturating_mul(k.max(1)))
}

/// |a − b| ≤ tol·max(|a|, |b|, floor).
pub fn rel_close(a: f64, b: f64, tol: f64, floor: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(floor)
}

/// A time-dependent basis: q = [sin(y)·cos(2t), atan(y) + 0.5 t].
#[derive(Clone, Copy, Debug)]
pub struct TimeBasis;

impl Basis for TimeBasis {
    fn len(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, y: S, t: S, _yr: &[S; 3], out: &mut [S]) {
        out[0] = y.sin() * t.scale(2.0).cos();
        out[1] = y.atan() + t.scale(0.5);
    }
}

/// D(s) of [`small_design`], highest power first: `1 + 0.5 i` for i = 0..=l.
pub fn small_d(l: usize) -> Vec<f64> {
    (0..=l).map(|i| 1.0 + 0.5 * i as f64).collect()
}

/// The observer poles of [`small_design`] and [`deep_design`]: −2, −3, …, −(n + 1).
pub fn small_poles(n: usize) -> Vec<f64> {
    (0..n).map(|i| -2.0 - i as f64).collect()
}

/// A plant of order `n` with numerator degree `m` and D(s) of degree `l`,
/// p = 2 (TimeBasis), one known parameter (−a_0 when `known_a0`), moderate gains.
pub fn small_design(n: usize, m: usize, l: usize, known_a0: bool) -> Design {
    let dim = n + m + 1 + 2;
    let mut min = vec![0.0; dim];
    let mut max = vec![0.0; dim];
    let mut init = vec![0.0; dim];
    for j in 0..dim {
        let (lo, hi) = if j == n { (0.5, 2.0) } else { (-0.6, 0.6) };
        min[j] = lo;
        max[j] = hi;
        init[j] = 0.5 * (lo + hi);
    }
    if known_a0 {
        min[n - 1] = -0.3;
        max[n - 1] = -0.3;
        init[n - 1] = -0.3;
    }
    let gamma: Vec<f64> = (0..dim).map(|j| 0.5 + 0.1 * j as f64).collect();
    let d = small_d(l);
    let poles: Vec<Complex> = small_poles(n).into_iter().map(Complex::real).collect();
    let rho = n - m;
    let c_phi = vec![0.2; dim];
    let c_theta = vec![2.0; dim];
    let steps: Vec<StepSpec<'_>> = (1..=rho)
        .map(|i| StepSpec {
            g: 1.0 + i as f64,
            eps1: 2.0,
            eps2: 2.0,
            c_phi: &c_phi,
            c_theta: if i == 1 { &[] } else { &c_theta },
        })
        .collect();
    Design::new(&DesignSpec {
        n,
        m,
        d: &d,
        p: 2,
        observer: ObserverSpec::Poles(&poles),
        theta_min: &min,
        theta_max: &max,
        theta_init: &init,
        gamma: &gamma,
        steps: &steps,
    })
    .expect("valid test design")
}

/// Like [`small_design`] with m = 0, l = 0, but only the parameters in
/// `uncertain` are uncertain (the rest known at the middle of their range):
/// for the deep recursions (ρ = 5, 6), whose dual budget allows few.
pub fn deep_design(n: usize, uncertain: &[usize]) -> Design {
    let dim = n + 1 + 2;
    let range = |j: usize| if j == n { (0.5, 2.0) } else { (-0.6, 0.6) };
    let (mut min, mut max): (Vec<f64>, Vec<f64>) = (0..dim).map(range).unzip();
    let gamma: Vec<f64> = (0..dim).map(|j| 0.5 + 0.1 * j as f64).collect();
    for j in 0..dim {
        if !uncertain.contains(&j) {
            let mid = 0.5 * (min[j] + max[j]);
            (min[j], max[j]) = (mid, mid);
        }
    }
    let init: Vec<f64> = (0..dim).map(|j| 0.5 * (min[j] + max[j])).collect();
    let poles: Vec<Complex> = (0..n).map(|i| Complex::real(-2.0 - i as f64)).collect();
    let (c_phi, c_theta) = (vec![0.2; dim], vec![2.0; dim]);
    let steps: Vec<StepSpec<'_>> = (1..=n)
        .map(|i| StepSpec {
            g: 1.0 + i as f64,
            eps1: 2.0,
            eps2: 2.0,
            c_phi: &c_phi,
            c_theta: if i == 1 { &[] } else { &c_theta },
        })
        .collect();
    Design::new(&DesignSpec {
        n,
        m: 0,
        d: &[1.0],
        p: 2,
        observer: ObserverSpec::Poles(&poles),
        theta_min: &min,
        theta_max: &max,
        theta_init: &init,
        gamma: &gamma,
        steps: &steps,
    })
    .expect("valid deep design")
}

/// Run `f` on a thread with a 64 MiB stack (the deep recursions need more than
/// a test thread's 2 MiB in debug builds).
pub fn with_big_stack(f: impl FnOnce() + Send + 'static) {
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(f)
        .expect("spawn")
        .join()
        .expect("test thread");
}

/// A random admissible stage input: filter values scaled down by A0's growth
/// (`A0^(−n) w`, w = O(0.1)) so that the stages stay well-conditioned, θ̂ in
/// [0.1, 0.9] of its box, y and the y_r^(k) independent in [−0.2, 0.2]. Not
/// near the tracking manifold (the z_i are not small): for comparisons of two
/// evaluations of the same law, not of its size (the SymPy golden states of
/// `tests/reference` are drawn near the manifold).
pub fn random_input(design: &Design, rng: &mut Rng) -> StageInput<f64> {
    let (n, p, dim, rho) = (design.n(), design.p(), design.dim_theta(), design.rho());
    let mut x = StageInput::zeros();
    x.t = rng.range(0.0, 2.0);
    x.y = rng.range(-0.2, 0.2);
    // Filter states A0^(−n) w with w = O(0.1): the ξ_i = A0^i η stay O(0.1).
    let k = design.k();
    let draw = |rng: &mut Rng| {
        let mut v: Vec<f64> = (0..n).map(|_| rng.range(-0.1, 0.1)).collect();
        for _ in 0..n {
            v = a0_solve(k, &v);
        }
        v
    };
    x.eta[..n].copy_from_slice(&draw(rng));
    x.lambda[..n].copy_from_slice(&draw(rng));
    for j in 0..p {
        x.psi[j * n..(j + 1) * n].copy_from_slice(&draw(rng));
    }
    for j in 0..dim {
        let (lo, hi) = (design.theta_min()[j], design.theta_max()[j]);
        x.theta[j] = lo + (hi - lo) * rng.range(0.1, 0.9);
    }
    for k in 0..=rho {
        x.yr[k] = rng.range(-0.2, 0.2);
    }
    x
}

/// `x` with about 60 % of its uncertain θ̂ components moved exactly onto a
/// bound (θ_min or θ_max, at random): the states at which Proj(Γτ) decides.
/// Γτ then points out of the box for some of them and into it for others.
pub fn on_bounds(design: &Design, x: &StageInput<f64>, rng: &mut Rng) -> StageInput<f64> {
    let mut x = *x;
    for &j in design.uncertain() {
        let r = rng.next_f64();
        if r < 0.3 {
            x.theta[j] = design.theta_min()[j];
        } else if r < 0.6 {
            x.theta[j] = design.theta_max()[j];
        }
    }
    x
}

/// `count` states of [`random_input`] (θ̂ inside its box) followed by the same
/// states [`on_bounds`]: what the generated-code comparisons evaluate.
pub fn eval_states(design: &Design, rng: &mut Rng, count: usize) -> Vec<StageInput<f64>> {
    let inside: Vec<_> = (0..count).map(|_| random_input(design, rng)).collect();
    let bounded: Vec<_> = inside.iter().map(|x| on_bounds(design, x, rng)).collect();
    inside.into_iter().chain(bounded).collect()
}

/// How often [`check_projection`] saw each case.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ProjectionCounts {
    /// Components on a bound with Γτ pointing out of the box (zeroed).
    pub outward: usize,
    /// Components on a bound with Γτ ≠ 0 pointing into the box (passed).
    pub inward: usize,
    /// Uncertain components strictly inside the box (passed).
    pub inside: usize,
}

impl std::ops::AddAssign for ProjectionCounts {
    fn add_assign(&mut self, o: Self) {
        self.outward += o.outward;
        self.inward += o.inward;
        self.inside += o.inside;
    }
}

/// Check one evaluation's `θ̂' = Proj(Γτ)` against eq. (16) written out here —
/// `0` for a known parameter and for θ̂_j on a bound with `Γ_j τ_j` pointing
/// outward, `Γ_j τ_j` otherwise — from the `τ` the same evaluation reports
/// (`theta`, `tau`, `theta_dot`: dim θ entries each). Returns the cases seen.
pub fn check_projection(
    design: &Design,
    theta: &[f64],
    tau: &[f64],
    theta_dot: &[f64],
    what: &str,
) -> ProjectionCounts {
    let mut seen = ProjectionCounts::default();
    for j in 0..design.dim_theta() {
        let (lo, hi) = (design.theta_min()[j], design.theta_max()[j]);
        let gt = design.gamma()[j] * tau[j];
        let (on_hi, on_lo) = (theta[j] >= hi, theta[j] <= lo);
        let want = if lo == hi {
            0.0
        } else if (on_hi && gt > 0.0) || (on_lo && gt < 0.0) {
            seen.outward += 1;
            0.0
        } else {
            if !(on_hi || on_lo) {
                seen.inside += 1;
            } else if gt != 0.0 {
                seen.inward += 1;
            }
            gt
        };
        assert!(
            theta_dot[j] == want,
            "{what}: θ̂'[{j}] = {} but Proj(Γτ) = {want} (θ̂ = {} in [{lo}, {hi}], Γτ = {gt})",
            theta_dot[j],
            theta[j]
        );
    }
    seen
}

/// Solve `A0 x = b` (A0: first column −k, ones on the super-diagonal):
/// the last row gives `x_1 = −b_n/k_n`, then `x_(j+1) = b_j + k_j x_1`.
pub fn a0_solve(k: &[f64], b: &[f64]) -> Vec<f64> {
    let n = b.len();
    let mut x = vec![0.0; n];
    x[0] = -b[n - 1] / k[n - 1];
    for j in 0..n - 1 {
        x[j + 1] = b[j] + k[j] * x[0];
    }
    x
}

/// `A0 x` from the definition of A0 (first column −k, ones on the
/// super-diagonal): `(A0 x)_j = −k_j x_1 + x_(j+1)`, `x_(n+1) = 0`. Written
/// here so that filter and derivative references do not reuse the library's.
pub fn a0_times(k: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|j| -k[j] * x[0] + if j + 1 < n { x[j + 1] } else { 0.0 })
        .collect()
}

/// The padded D(s) vector `d = [0_(n−l−1); d_l … d_0]` from D(s)'s
/// coefficients (highest power first), as the K-filter ψ' = A0 ψ + d q uses it.
pub fn padded_d(n: usize, d: &[f64]) -> Vec<f64> {
    let mut v = vec![0.0; n - d.len()];
    v.extend_from_slice(d);
    v
}

/// The observer gains of `det(sI − A0) = ∏(s − p_i) = s^n + k_1 s^(n−1) + … + k_n`,
/// multiplied out here; checked against the design's `k`.
pub fn observer_gains(design: &Design, poles: &[f64]) -> Vec<f64> {
    let mut c = vec![1.0];
    for &p in poles {
        let mut next = vec![0.0; c.len() + 1];
        for (i, &a) in c.iter().enumerate() {
            next[i] += a;
            next[i + 1] -= a * p;
        }
        c = next;
    }
    let k = c[1..].to_vec();
    for (a, b) in k.iter().zip(design.k()) {
        assert!(
            rel_close(*a, *b, 1e-14, 1e-300),
            "k: {a} vs the design's {b}"
        );
    }
    k
}
