//! Hand-derived, closed-form ARC law for the flagship linear motor
//! (n = 2, m = 0, l = 0, p = 4, ρ = 2; `docs/design/motor-closed-form.md`, docs/design/conventions.md).
//!
//! This is the independent baseline the library's generic (dual-number)
//! recursion is tested and benchmarked against: plain `f64`, every partial
//! derivative of α1 written out by hand, no allocation, no generic scalar.
//!
//! θ = [θ0, θ1, θ2, θ3..θ6] = [−a1, −a0, b0, c1..c4]; θ1 = −a0 is known
//! (θ_min,1 = θ_max,1 = 0) and is skipped in every norm and every Σ_r, whatever
//! `gamma[1]`, `c_phi[i][1]` or `c_theta2[1]` hold. U = {0, 2, 3, 4, 5, 6} is
//! the set of uncertain indices; b̂ = θ̂2 (b_m at index n = 2).
//!
//! # Derivation (the chain of formulas the code evaluates)
//!
//! Filters: η' = A0 η + e2 y, λ' = A0 λ + e2 u, ψj' = A0 ψj + e2 qj(y),
//! A0 = [[−k1, 1], [−k2, 0]], q = [cos x, sin x, cos 3x, sin 3x], x = 2πy/P.
//!
//! ```text
//! w0    = y − k2 η1                 (= ξ_1,2 + y, and also = η̇2)
//! ξ22   = k2 (η2 − k1 η1)           (= k2 η̇1)
//! ω     = [w0, η2, λ2, ψ1,2, ψ2,2, ψ3,2, ψ4,2]    ω̄ = ω with λ2 → 0
//! N1    = ξ22 + θ̂ᵀω̄ − ẏr,   α1a = −N1/b̂,   φ1 = ω̄ + e_b α1a = [w0, η2, α1a, ψ·,2]
//! w1_r  = cφ1_r Γ_r,   M = ‖θ_M‖² (over U),   ν_r = w1_r² + M/(4ε11)
//! k1s   = g1 + Σ_U w1_r² φ1,r²
//! κ1    = (k1s + M‖φ1‖²/(4ε11) + 1/(4ε12))/b_min = (g1 + 1/(4ε12) + Σ_U ν_r φ1,r²)/b_min
//! z1    = y − yr,   α1 = α1a − κ1 z1
//! ```
//!
//! Partials. For any argument x,
//! ∂α1/∂x = ∂α1a/∂x − z1 Σ_U μ_r φ1,r ∂φ1,r/∂x − κ1 ∂z1/∂x with μ_r = 2ν_r/b_min.
//! Only φ1,0 = w0, φ1,2 = α1a and φ1,(2+j) = ψj,2 vary (φ1,1 = η2 sits at the
//! known index); collecting the ∂α1a/∂x terms gives the factor
//! s = 1 − z1 μ2 α1a, and with σ = s/b̂:
//!
//! ```text
//! ∂α1/∂y     = −σ θ̂0 − z1 μ0 w0 − κ1
//! ∂α1/∂η1    =  k2 (σ (k1 + θ̂0) + z1 μ0 w0)
//! ∂α1/∂η2    = −σ (k2 + θ̂1)
//! ∂α1/∂ψj,2  = −σ θ̂(2+j) − z1 μ(2+j) ψj,2      (j = 1..4)
//! ∂α1/∂ψj,1  = 0   (only the second components of ψ appear)
//! ∂α1/∂yr    =  κ1,   ∂α1/∂ẏr = σ,   ∂α1/∂ÿr = 0
//! ∂α1/∂θ̂_r   = −σ φ1,r   for every r (r = 2 too: ∂α1a/∂b̂ = −α1a/b̂ = −φ1,2/b̂,
//!               and κ1 depends on θ̂ only through α1a)
//! ∂α1/∂λ     =  0,   ∂α1/∂t = 0   (m = 0; λ2 is zeroed in ω̄; q does not depend on t)
//! ```
//!
//! Calculable dynamics (θ̂ frozen, u absent): ẏ̂ = ξ22 + θ̂ᵀω = N1 + ẏr + b̂ λ2,
//! η̇1 = η2 − k1 η1, η̇2 = w0, ψ̇j,2 = qj(y) − k2 ψj,1, so
//!
//! ```text
//! α̇1c = ∂α1/∂y ẏ̂ + ∂α1/∂η1 η̇1 + ∂α1/∂η2 w0 + Σ_j ∂α1/∂ψj,2 ψ̇j,2 + κ1 ẏr + σ ÿr
//! ```
//!
//! Step 2 (final). With a_y = ∂α1/∂y and ω_r = φ1,r for every r ≠ 2:
//!
//! ```text
//! z2   = λ2 − α1
//! φ2   = e_b z1 − a_y ω:   φ2,r = −a_y φ1,r (r ≠ 2),   φ2,2 = z1 − a_y λ2
//! k2s  = g2 + σ² Σ_U cθ2_r² φ1,r² + a_y² Σ_{U∖2} w2_r² φ1,r² + w2_2² φ2,2²,   w2_r = cφ2_r Γ_r
//! κ2   = k2s + M (a_y² Σ_{U∖2} φ1,r² + φ2,2²)/(4ε21) + a_y²/(4ε22)
//! u    = α2 = −b̂ z1 + k2 λ1 + α̇1c − κ2 z2            (v_0,3 does not exist)
//! τ    = φ1 z1 + φ2 z2,   θ̂' = Proj(Γτ)
//! ```
//!
//! Everything that depends only on the gains is folded once into
//! [`MotorConstants`]; [`motor_law`] builds them on every call, benches should
//! build them once and call [`motor_law_with`].

/// Uncertain parameter indices (θ1 = −a0 is known).
const UNC: [usize; 6] = [0, 2, 3, 4, 5, 6];
/// Uncertain indices other than b̂'s (where ω_r = φ1,r).
const UNC_NOT_B: [usize; 5] = [0, 3, 4, 5, 6];
/// The known index (−a0 = 0).
const KNOWN: usize = 1;

/// Gains and bounds of the motor law (θ index 1 = −a0 is known and fixed at 0: it is skipped in every sum/norm).
#[derive(Clone, Debug)]
pub struct MotorGains {
    /// Observer gains k1, k2 (det(sI − A0) = s² + k1 s + k2).
    pub k: [f64; 2],
    /// Magnetic pitch P of the cogging basis (m).
    pub p_pitch: f64,
    /// Lower parameter bounds.
    pub theta_min: [f64; 7],
    /// Upper parameter bounds.
    pub theta_max: [f64; 7],
    /// Adaptation rates Γ (diagonal).
    pub gamma: [f64; 7],
    /// g1, g2.
    pub g: [f64; 2],
    /// ε11, ε21.
    pub eps1: [f64; 2],
    /// ε12, ε22.
    pub eps2: [f64; 2],
    /// Diagonals of C_φ1, C_φ2.
    pub c_phi: [[f64; 7]; 2],
    /// Diagonal of C_θ2.
    pub c_theta2: [f64; 7],
}

impl MotorGains {
    /// The "practical" gain set of `docs/design/paper-notes.md` (satisfies Theorem 1, runs at 2.5 kHz).
    pub fn practical() -> Self {
        let adapted = |v: f64| [v, 0.0, v, v, v, v, v];
        Self {
            k: [400.0, 4e4],
            p_pitch: 0.06,
            theta_min: [-30.0, 0.0, 10.0, -10.0, -10.0, -10.0, -10.0],
            theta_max: [-1.5, 0.0, 80.0, 10.0, 10.0, 10.0, 10.0],
            gamma: adapted(1e6),
            g: [200.0, 210.0],
            eps1: [5e-3, 1.0],
            eps2: [5e-3, 1.0],
            c_phi: [adapted(1e-5), adapted(1e-5)],
            c_theta2: adapted(7.072e4),
        }
    }
}

/// The controller's state at one instant (same fields as `arc eval`'s JSON).
#[derive(Clone, Copy, Debug)]
pub struct MotorState {
    /// Time (the motor's basis does not depend on it).
    pub t: f64,
    /// Measured position.
    pub y: f64,
    /// η filter.
    pub eta: [f64; 2],
    /// λ filter.
    pub lambda: [f64; 2],
    /// ψ filters, one per basis function.
    pub psi: [[f64; 2]; 4],
    /// Parameter estimate θ̂.
    pub theta_hat: [f64; 7],
    /// [y_r, ẏ_r, ÿ_r].
    pub yr: [f64; 3],
}

/// Output of the law at one instant (same fields as `arc eval`'s JSON).
#[derive(Clone, Copy, Debug)]
pub struct MotorLaw {
    /// Control input u = α2.
    pub u: f64,
    /// [z1, z2].
    pub z: [f64; 2],
    /// [α1, α2].
    pub alpha: [f64; 2],
    /// [φ1, φ2] (every index filled; index 1 is simply never used).
    pub phi: [[f64; 7]; 2],
    /// [k1s, k2s].
    pub k_s: [f64; 2],
    /// τ = φ1 z1 + φ2 z2.
    pub tau: [f64; 7],
    /// Proj(Γτ).
    pub theta_hat_dot: [f64; 7],
}

/// Everything in the law that depends only on the gains.
#[derive(Clone, Debug)]
pub struct MotorConstants {
    k1: f64,
    k2: f64,
    /// 2π/P.
    two_pi_over_p: f64,
    g1: f64,
    g2: f64,
    /// (g1 + 1/(4ε12))/b_min.
    kappa1_0: f64,
    /// M/(4ε21).
    m_4e21: f64,
    /// 1/(4ε22).
    inv_4e22: f64,
    /// (cφ1_r Γ_r)², 0 at the known index.
    w1sq: [f64; 7],
    /// (cφ2_r Γ_r)², 0 at the known index.
    w2sq: [f64; 7],
    /// cθ2_r², 0 at the known index.
    cth2sq: [f64; 7],
    /// ν_r/b_min = (w1_r² + M/(4ε11))/b_min, 0 at the known index (κ1 = κ1_0 + Σ nu_b φ1²).
    nu_b: [f64; 7],
    gamma: [f64; 7],
    theta_min: [f64; 7],
    theta_max: [f64; 7],
}

impl MotorConstants {
    /// Folds the gains.
    pub fn new(g: &MotorGains) -> Self {
        let m: f64 = UNC
            .iter()
            .map(|&r| (g.theta_max[r] - g.theta_min[r]).powi(2))
            .sum();
        let inv_bmin = 1.0 / g.theta_min[2];
        let inv_4e12 = 0.25 / g.eps2[0];
        let m_4e11 = 0.25 * m / g.eps1[0];
        let mut c = Self {
            k1: g.k[0],
            k2: g.k[1],
            two_pi_over_p: core::f64::consts::TAU / g.p_pitch,
            g1: g.g[0],
            g2: g.g[1],
            kappa1_0: (g.g[0] + inv_4e12) * inv_bmin,
            m_4e21: 0.25 * m / g.eps1[1],
            inv_4e22: 0.25 / g.eps2[1],
            w1sq: [0.0; 7],
            w2sq: [0.0; 7],
            cth2sq: [0.0; 7],
            nu_b: [0.0; 7],
            gamma: g.gamma,
            theta_min: g.theta_min,
            theta_max: g.theta_max,
        };
        c.gamma[KNOWN] = 0.0; // so that Proj(Γτ) is 0 there
        for r in UNC {
            c.w1sq[r] = (g.c_phi[0][r] * g.gamma[r]).powi(2);
            c.w2sq[r] = (g.c_phi[1][r] * g.gamma[r]).powi(2);
            c.cth2sq[r] = g.c_theta2[r] * g.c_theta2[r];
            c.nu_b[r] = (c.w1sq[r] + m_4e11) * inv_bmin;
        }
        c
    }
}

/// Step 1 of the law with all partial derivatives of α1 and α̇1c.
#[derive(Clone, Copy, Debug)]
pub struct Alpha1 {
    /// z1 = y − y_r.
    pub z1: f64,
    /// α1.
    pub alpha1: f64,
    /// φ1 = ω̄ + e_b α1a (φ1,2 = α1a).
    pub phi1: [f64; 7],
    /// k1s = g1 + Σ_U (cφ1_r Γ_r φ1,r)².
    pub k1s: f64,
    /// κ1, the total coefficient of z1 in α1 (α1 = α1a − κ1 z1).
    pub kappa1: f64,
    /// ∂α1/∂y.
    pub d_y: f64,
    /// [∂α1/∂η1, ∂α1/∂η2].
    pub d_eta: [f64; 2],
    /// ∂α1/∂ψ_j,2 (∂α1/∂ψ_j,1 = 0).
    pub d_psi2: [f64; 4],
    /// [∂α1/∂y_r, ∂α1/∂ẏ_r] (∂α1/∂ÿ_r = 0).
    pub d_yr: [f64; 2],
    /// ∂α1/∂θ̂ (every index).
    pub d_theta: [f64; 7],
    /// α̇1c, the derivative of α1 along the calculable dynamics.
    pub alpha1_dot_c: f64,
}

/// α1, its partials and α̇1c in closed form (see the module docs).
#[inline]
pub fn alpha1(c: &MotorConstants, s: &MotorState) -> Alpha1 {
    let (k1, k2) = (c.k1, c.k2);
    let y = s.y;
    let [eta1, eta2] = s.eta;
    let th = &s.theta_hat;
    let [yr, yr_d, yr_dd] = s.yr;
    let psi2 = [s.psi[0][1], s.psi[1][1], s.psi[2][1], s.psi[3][1]];

    let w0 = y - k2 * eta1; // ω0 = φ1,0 = η̇2
    let eta1_dot = eta2 - k1 * eta1; // ξ22 = k2 η̇1
    let n1 = k2 * eta1_dot
        + th[0] * w0
        + th[1] * eta2
        + th[3] * psi2[0]
        + th[4] * psi2[1]
        + th[5] * psi2[2]
        + th[6] * psi2[3]
        - yr_d;
    let inv_b = 1.0 / th[2];
    let a1a = -n1 * inv_b;
    let phi1 = [w0, eta2, a1a, psi2[0], psi2[1], psi2[2], psi2[3]];

    // Σ_U w1² φ1² and Σ_U ν/b_min φ1² in one pass over the squares.
    let mut sum_w = 0.0;
    let mut sum_nu = 0.0;
    for r in UNC {
        let sq = phi1[r] * phi1[r];
        sum_w += c.w1sq[r] * sq;
        sum_nu += c.nu_b[r] * sq;
    }
    let k1s = c.g1 + sum_w;
    let kappa1 = c.kappa1_0 + sum_nu;
    let z1 = y - yr;
    let alpha1 = a1a - kappa1 * z1;

    // Partials (μ_r = 2 ν_r/b_min).
    let z1x2 = 2.0 * z1;
    let sigma = (1.0 - z1x2 * c.nu_b[2] * a1a) * inv_b;
    let zm0 = z1x2 * c.nu_b[0] * w0;
    let d_y = -sigma * th[0] - zm0 - kappa1;
    let d_eta = [k2 * (sigma * (k1 + th[0]) + zm0), -sigma * (k2 + th[1])];
    let mut d_psi2 = [0.0; 4];
    for j in 0..4 {
        d_psi2[j] = -(sigma * th[3 + j] + z1x2 * c.nu_b[3 + j] * psi2[j]);
    }
    let mut d_theta = [0.0; 7];
    for r in 0..7 {
        d_theta[r] = -sigma * phi1[r];
    }

    // Calculable velocities and α̇1c.
    let (sn, cs) = (c.two_pi_over_p * y).sin_cos();
    let q = [
        cs,
        sn,
        cs * (4.0 * cs * cs - 3.0), // cos 3x
        sn * (3.0 - 4.0 * sn * sn), // sin 3x
    ];
    let y_hat_dot = n1 + yr_d + th[2] * s.lambda[1];
    let mut alpha1_dot_c =
        d_y * y_hat_dot + d_eta[0] * eta1_dot + d_eta[1] * w0 + kappa1 * yr_d + sigma * yr_dd;
    for j in 0..4 {
        alpha1_dot_c += d_psi2[j] * (q[j] - k2 * s.psi[j][0]);
    }

    Alpha1 {
        z1,
        alpha1,
        phi1,
        k1s,
        kappa1,
        d_y,
        d_eta,
        d_psi2,
        d_yr: [kappa1, sigma],
        d_theta,
        alpha1_dot_c,
    }
}

/// The motor law with the gains folded beforehand (the benchmark baseline).
#[inline]
pub fn motor_law_with(c: &MotorConstants, s: &MotorState) -> MotorLaw {
    let a = alpha1(c, s);
    let th = &s.theta_hat;
    let [lam1, lam2] = s.lambda;
    let (z1, phi1, a_y) = (a.z1, a.phi1, a.d_y);
    let z2 = lam2 - a.alpha1;

    // φ2,r = −a_y φ1,r for r ≠ 2, φ2,2 = z1 − a_y λ2.
    let mut phi2 = [0.0; 7];
    for r in 0..7 {
        phi2[r] = -a_y * phi1[r];
    }
    let phi2_b = z1 - a_y * lam2;
    phi2[2] = phi2_b;

    // Sums over U: Σ cθ2² φ1² (all of U), Σ w2² φ1² and Σ φ1² (U∖2).
    let mut s_th = 0.0;
    let mut s_w2 = 0.0;
    let mut s_n = 0.0;
    for r in UNC_NOT_B {
        let sq = phi1[r] * phi1[r];
        s_th += c.cth2sq[r] * sq;
        s_w2 += c.w2sq[r] * sq;
        s_n += sq;
    }
    s_th += c.cth2sq[2] * phi1[2] * phi1[2];
    let ay2 = a_y * a_y;
    let pb2 = phi2_b * phi2_b;
    let sigma = a.d_yr[1];
    let k2s = c.g2 + sigma * sigma * s_th + ay2 * s_w2 + c.w2sq[2] * pb2;
    let kappa2 = k2s + c.m_4e21 * (ay2 * s_n + pb2) + ay2 * c.inv_4e22;
    let alpha2 = -th[2] * z1 + c.k2 * lam1 + a.alpha1_dot_c - kappa2 * z2;

    let mut tau = [0.0; 7];
    let mut theta_hat_dot = [0.0; 7];
    for r in 0..7 {
        tau[r] = phi1[r] * z1 + phi2[r] * z2;
        let v = c.gamma[r] * tau[r];
        let blocked = (th[r] >= c.theta_max[r] && v > 0.0) || (th[r] <= c.theta_min[r] && v < 0.0);
        theta_hat_dot[r] = if blocked { 0.0 } else { v };
    }

    MotorLaw {
        u: alpha2,
        z: [z1, z2],
        alpha: [a.alpha1, alpha2],
        phi: [phi1, phi2],
        k_s: [a.k1s, k2s],
        tau,
        theta_hat_dot,
    }
}

/// The motor law at one instant (folds the gains on every call).
pub fn motor_law(gains: &MotorGains, s: &MotorState) -> MotorLaw {
    motor_law_with(&MotorConstants::new(gains), s)
}

/// A seeded pseudo-random state of realistic magnitudes for the practical
/// gains (k = [400, 4e4]): y ∈ [−0.1, 0.1], filters near what a motion of
/// velocity ≲ 0.5 m/s and input ≲ 5 V would leave in them (η ~ y/k2,
/// ψ ~ 1/k2 …), θ̂ inside the practical bounds (θ̂1 = 0), and
/// y_r = [0.05 sin φ, 0.3 cos φ, −2 sin φ].
pub fn random_motor_state(seed: u64) -> MotorState {
    let (k1, k2) = (400.0, 4e4);
    let mut rng = XorShift::new(seed);
    let mut uni = |lo: f64, hi: f64| lo + (hi - lo) * rng.unit();
    let ph = uni(0.0, core::f64::consts::TAU);
    let yr = [0.05 * ph.sin(), 0.3 * ph.cos(), -2.0 * ph.sin()];
    let y = (yr[0] + uni(-0.05, 0.05)).clamp(-0.1, 0.1);
    // η ≈ [y, ẏ + k1 y]/k2 for a slowly varying y, plus an estimation mismatch.
    let v = uni(-0.5, 0.5);
    let e = uni(-1e-3, 1e-3);
    let eta = [(y + e) / k2, (v + k1 * y) / k2];
    let (uu, du) = (uni(-5.0, 5.0), uni(-500.0, 500.0));
    let lambda = [uu / k2, (du + k1 * uu) / k2];
    let mut psi = [[0.0; 2]; 4];
    for p in &mut psi {
        let (a, b) = (uni(-1.0, 1.0), uni(-60.0, 60.0));
        *p = [a / k2, (b + k1 * a) / k2];
    }
    let g = MotorGains::practical();
    let mut theta_hat = [0.0; 7];
    for r in UNC {
        theta_hat[r] = uni(g.theta_min[r], g.theta_max[r]);
    }
    MotorState {
        t: uni(0.0, 10.0),
        y,
        eta,
        lambda,
        psi,
        theta_hat,
        yr,
    }
}

/// xorshift64* seeded through splitmix64 (so that every seed, 0 included, works).
struct XorShift(u64);

impl XorShift {
    fn new(seed: u64) -> Self {
        let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        Self((z ^ (z >> 31)) | 1)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}
