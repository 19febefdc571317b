//! Shared helpers of the integration tests: a seeded PRNG, relative
//! comparison, and small plants of the class that no issue lists.

use arc::core::stage::StageInput;
use arc::core::{Basis, Complex, Design, DesignSpec, ObserverSpec, Scalar, StepSpec};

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
    let d: Vec<f64> = (0..=l).map(|i| 1.0 + 0.5 * i as f64).collect();
    let poles: Vec<Complex> = (0..n).map(|i| Complex::real(-2.0 - i as f64)).collect();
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

/// A random admissible stage input near the tracking manifold (filter values
/// scaled down by A0's growth so that the stages stay well-conditioned).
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
