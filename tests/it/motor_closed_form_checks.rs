//! Checks of the hand derivation against numbers only: central differences
//! of α1, RK4 integration of the calculable dynamics, and a literal
//! re-implementation of docs/design/conventions.md with numerically differentiated α1.

use crate::motor_closed_form::*;

/// Number of scalar coordinates of a `MotorState`.
const NX: usize = 24;
const SEEDS: core::ops::Range<u64> = 0..40;

/// Flattening: 0 t, 1 y, 2–3 η, 4–5 λ, 6–13 ψ (ψ_j,c at 6 + 2j + c), 14–20 θ̂, 21–23 y_r.
fn flat(s: &MotorState) -> [f64; NX] {
    let mut x = [0.0; NX];
    x[0] = s.t;
    x[1] = s.y;
    x[2..4].copy_from_slice(&s.eta);
    x[4..6].copy_from_slice(&s.lambda);
    for j in 0..4 {
        x[6 + 2 * j..8 + 2 * j].copy_from_slice(&s.psi[j]);
    }
    x[14..21].copy_from_slice(&s.theta_hat);
    x[21..24].copy_from_slice(&s.yr);
    x
}

fn unflat(x: &[f64; NX]) -> MotorState {
    let mut psi = [[0.0; 2]; 4];
    for j in 0..4 {
        psi[j] = [x[6 + 2 * j], x[7 + 2 * j]];
    }
    let mut theta_hat = [0.0; 7];
    theta_hat.copy_from_slice(&x[14..21]);
    MotorState {
        t: x[0],
        y: x[1],
        eta: [x[2], x[3]],
        lambda: [x[4], x[5]],
        psi,
        theta_hat,
        yr: [x[21], x[22], x[23]],
    }
}

/// The analytic gradient of α1 in the flat coordinates.
fn grad(a: &Alpha1) -> [f64; NX] {
    let mut gr = [0.0; NX];
    gr[1] = a.d_y;
    gr[2..4].copy_from_slice(&a.d_eta);
    for j in 0..4 {
        gr[7 + 2 * j] = a.d_psi2[j];
    }
    gr[14..21].copy_from_slice(&a.d_theta);
    gr[21..23].copy_from_slice(&a.d_yr);
    gr
}

/// Typical magnitude of each coordinate (k = [400, 4e4]); the FD step is a fraction of it.
fn scale(i: usize) -> f64 {
    match i {
        0 => 1.0,
        1 => 0.1,
        2 => 2.5e-6,
        3 => 1e-3,
        4 => 1e-4,
        5 => 0.05,
        6 | 8 | 10 | 12 => 2.5e-5,
        7 | 9 | 11 | 13 => 1e-2,
        14..=20 => 10.0,
        21 => 0.05,
        22 => 0.3,
        _ => 2.0,
    }
}

fn a1(c: &MotorConstants, x: &[f64; NX]) -> f64 {
    alpha1(c, &unflat(x)).alpha1
}

/// Central difference with one Richardson step (exact for cubics, which α1
/// is in every coordinate but θ̂2), and a bound on its rounding error.
fn fd(f: &dyn Fn(&[f64; NX]) -> f64, x: &[f64; NX], i: usize, h: f64) -> (f64, f64) {
    let at = |d: f64| {
        let mut xp = *x;
        xp[i] += d;
        f(&xp)
    };
    let d1 = (at(h) - at(-h)) / (2.0 * h);
    let d2 = (at(0.5 * h) - at(-0.5 * h)) / h;
    let round = 64.0 * f64::EPSILON * f(x).abs().max(1.0) / h;
    ((4.0 * d2 - d1) / 3.0, round)
}

/// Gain sets the checks run on: the practical set, the paper's printed set
/// (distinct Γ and C_φ per parameter, garbage at the known index that must
/// be ignored) and ARC2 (Γ = 0 on the cogging amplitudes).
fn gain_sets() -> [MotorGains; 3] {
    let practical = MotorGains::practical();
    let mut printed = practical.clone();
    printed.eps1 = [5e-3, 0.1];
    printed.c_phi = [[5e-5, 5e-6, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4]; 2];
    printed.gamma = [2.5e6, 7.0, 1e6, 1e8, 1e8, 1e8, 1e8];
    printed.c_theta2 = [1e5; 7];
    let mut arc2 = practical.clone();
    arc2.gamma[3..].fill(0.0);
    [practical, printed, arc2]
}

#[test]
fn partials_of_alpha1_match_central_differences() {
    for g in gain_sets() {
        let c = MotorConstants::new(&g);
        let f = |x: &[f64; NX]| a1(&c, x);
        for seed in SEEDS {
            let mut s = random_motor_state(seed);
            if seed % 2 == 1 {
                // Not a state the controller meets (θ̂1 is fixed at 0), but the
                // closed form must hold for any θ̂1: it multiplies η2 in N1.
                s.theta_hat[1] = 0.3;
            }
            let x = flat(&s);
            let an = grad(&alpha1(&c, &s));
            for (i, &an) in an.iter().enumerate() {
                let (num, round) = fd(&f, &x, i, 1e-2 * scale(i));
                assert!(
                    (num - an).abs() <= 1e-6 * an.abs() + round,
                    "seed {seed}, coordinate {i}: analytic {an:e}, numeric {num:e}"
                );
            }
        }
    }
}

#[test]
fn alpha1_ignores_lambda_t_psi1_and_yr_ddot_exactly() {
    let c = MotorConstants::new(&MotorGains::practical());
    for seed in SEEDS {
        let x = flat(&random_motor_state(seed));
        let base = a1(&c, &x);
        for i in [0, 4, 5, 6, 8, 10, 12, 23] {
            let mut xp = x;
            xp[i] += 0.37 * scale(i) + 1.0;
            assert_eq!(a1(&c, &xp), base, "seed {seed}, coordinate {i}");
        }
    }
}

/// The calculable dynamics as a flat vector field (θ̂ frozen, λ' without u
/// unless `with_u`, ÿ_r held: y_r is a parabola in t).
fn calc_field(g: &MotorGains, x: &[f64; NX], with_u: bool) -> [f64; NX] {
    let s = unflat(x);
    let [k1, k2] = g.k;
    let th = &s.theta_hat;
    let omega = [
        s.y - k2 * s.eta[0],
        s.eta[1],
        s.lambda[1],
        s.psi[0][1],
        s.psi[1][1],
        s.psi[2][1],
        s.psi[3][1],
    ];
    let xi22 = k2 * (s.eta[1] - k1 * s.eta[0]);
    let arg = core::f64::consts::TAU * s.y / g.p_pitch;
    let q = [arg.cos(), arg.sin(), (3.0 * arg).cos(), (3.0 * arg).sin()];
    let a0 = |v: [f64; 2], input: f64| [-k1 * v[0] + v[1], -k2 * v[0] + input];
    let u = if with_u { motor_law(g, &s).u } else { 0.0 };
    let mut d = [0.0; NX];
    d[0] = 1.0;
    d[1] = xi22 + th.iter().zip(&omega).map(|(a, b)| a * b).sum::<f64>();
    d[2..4].copy_from_slice(&a0(s.eta, s.y));
    d[4..6].copy_from_slice(&a0(s.lambda, u));
    for j in 0..4 {
        d[6 + 2 * j..8 + 2 * j].copy_from_slice(&a0(s.psi[j], q[j]));
    }
    d[21] = s.yr[1];
    d[22] = s.yr[2];
    d
}

fn rk4(g: &MotorGains, x: &[f64; NX], h: f64, steps: usize, with_u: bool) -> [f64; NX] {
    let f = |x: &[f64; NX]| calc_field(g, x, with_u);
    let add = |x: &[f64; NX], k: &[f64; NX], a: f64| {
        let mut o = *x;
        for i in 0..NX {
            o[i] += a * k[i];
        }
        o
    };
    let mut x = *x;
    for _ in 0..steps {
        let k1 = f(&x);
        let k2 = f(&add(&x, &k1, 0.5 * h));
        let k3 = f(&add(&x, &k2, 0.5 * h));
        let k4 = f(&add(&x, &k3, h));
        for i in 0..NX {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    x
}

/// d/dt of `val` along the RK4 trajectory through x: central difference
/// over ±H (10 RK4 sub-steps each) with one Richardson step.
fn time_derivative(
    g: &MotorGains,
    x: &[f64; NX],
    with_u: bool,
    val: &dyn Fn(&[f64; NX]) -> f64,
    big_h: f64,
) -> f64 {
    let cd = |h: f64| {
        let fw = val(&rk4(g, x, h / 10.0, 10, with_u));
        let bw = val(&rk4(g, x, -h / 10.0, 10, with_u));
        (fw - bw) / (2.0 * h)
    };
    (4.0 * cd(0.5 * big_h) - cd(big_h)) / 3.0
}

#[test]
fn alpha1_dot_c_matches_the_time_derivative_along_rk4() {
    for g in gain_sets() {
        let c = MotorConstants::new(&g);
        for seed in SEEDS {
            let s = random_motor_state(seed);
            let x = flat(&s);
            let an = alpha1(&c, &s).alpha1_dot_c;
            let num = time_derivative(&g, &x, false, &|x| a1(&c, x), 1e-5);
            assert!(
                (num - an).abs() <= 1e-6 * an.abs(),
                "seed {seed}: analytic {an:e}, along RK4 {num:e}"
            );
        }
    }
}

#[test]
fn integral_of_alpha1_dot_c_along_rk4_is_the_change_of_alpha1() {
    // α1(x(T)) − α1(x(0)) = ∫ α̇1c dt along the calculable flow: Simpson on
    // RK4 half-steps over T = 2 ms (less than half the observer's 5 ms).
    let g = MotorGains::practical();
    let c = MotorConstants::new(&g);
    let (h, n) = (1e-6, 2000);
    for seed in 0..8 {
        let mut x = flat(&random_motor_state(seed));
        let start = a1(&c, &x);
        let mut integral = 0.0;
        let mut abs_integral = 0.0;
        for _ in 0..n {
            let mid = rk4(&g, &x, 0.5 * h, 1, false);
            let end = rk4(&g, &mid, 0.5 * h, 1, false);
            let d = |x: &[f64; NX]| alpha1(&c, &unflat(x)).alpha1_dot_c;
            let (d0, d1, d2) = (d(&x), d(&mid), d(&end));
            integral += h / 6.0 * (d0 + 4.0 * d1 + d2);
            abs_integral += h * d1.abs();
            x = end;
        }
        let change = a1(&c, &x) - start;
        assert!(
            (change - integral).abs() <= 1e-9 * abs_integral.max(start.abs()),
            "seed {seed}: Δα1 {change:e}, ∫α̇1c {integral:e}"
        );
    }
}

#[test]
fn closed_loop_error_dynamics_are_the_designed_ones() {
    // If the plant is exactly the estimated model (ẏ = ξ22 + θ̂ᵀω, θ̂ frozen)
    // and λ is driven by u, the law makes ż1 = b̂(z2 − κ1 z1) and
    // ż2 = −b̂ z1 − κ2 z2, with κ2 = the total coefficient of z2 in α2.
    for g in gain_sets() {
        let c = MotorConstants::new(&g);
        for seed in SEEDS {
            let s = random_motor_state(seed);
            let x = flat(&s);
            let law = motor_law(&g, &s);
            let a = alpha1(&c, &s);
            let b = s.theta_hat[2];
            let [z1, z2] = law.z;
            // κ2 recovered from α2 = −b̂ z1 + k2 λ1 + α̇1c − κ2 z2.
            let kappa2 = (-b * z1 + g.k[1] * s.lambda[0] + a.alpha1_dot_c - law.alpha[1]) / z2;
            let z1_dot = calc_field(&g, &x, true)[1] - s.yr[1];
            let want1 = b * (z2 - a.kappa1 * z1);
            assert!((z1_dot - want1).abs() <= 1e-9 * (b * z2).abs().max(want1.abs()));
            let z2_of = |x: &[f64; NX]| {
                let s = unflat(x);
                s.lambda[1] - alpha1(&c, &s).alpha1
            };
            // With u in the loop the field is stiff at these states (modes far
            // faster than κ2): step well inside 1/κ2.
            let rate = kappa2.abs() + b * a.kappa1 + 1e3;
            let z2_dot = time_derivative(&g, &x, true, &z2_of, 1e-4 / rate);
            let want2 = -b * z1 - kappa2 * z2;
            let size = (b * z1).abs() + (kappa2 * z2).abs();
            assert!(
                (z2_dot - want2).abs() <= 1e-6 * size,
                "seed {seed}: ż2 {z2_dot:e}, designed {want2:e}"
            );
        }
    }
}

/// Step 1 written literally from docs/design/conventions.md with generic loops (A0
/// applied as a matrix, the known set read from θ_min = θ_max): (α1, φ1, k1s).
fn step1_literal(g: &MotorGains, s: &MotorState) -> (f64, [f64; 7], f64) {
    let [k1, k2] = g.k;
    let unc = |r: usize| g.theta_min[r] < g.theta_max[r];
    let a0 = |v: [f64; 2]| [-k1 * v[0] + v[1], -k2 * v[0]];
    let xi1 = a0(s.eta);
    let xi2 = a0(xi1).map(|v| -v); // ξ_n = −A0^n η
    let mut omega_bar = [xi1[1] + s.y, s.eta[1], 0.0, 0.0, 0.0, 0.0, 0.0];
    for j in 0..4 {
        omega_bar[3 + j] = s.psi[j][1];
    }
    let dot: f64 = (0..7).map(|r| s.theta_hat[r] * omega_bar[r]).sum();
    let a1a = -(xi2[1] + dot - s.yr[1]) / s.theta_hat[2];
    let mut phi1 = omega_bar;
    phi1[2] += a1a;
    let mut k1s = g.g[0];
    let (mut tm2, mut n2) = (0.0, 0.0);
    for r in (0..7).filter(|&r| unc(r)) {
        k1s += (g.c_phi[0][r] * g.gamma[r] * phi1[r]).powi(2);
        tm2 += (g.theta_max[r] - g.theta_min[r]).powi(2);
        n2 += phi1[r] * phi1[r];
    }
    let h1 = tm2 * n2;
    let alpha1 = a1a
        - (k1s + h1 / (4.0 * g.eps1[0]) + 1.0 / (4.0 * g.eps2[0])) * (s.y - s.yr[0])
            / g.theta_min[2];
    (alpha1, phi1, k1s)
}

/// The whole law literally from docs/design/conventions.md, with ∂α1/∂y, ∂α1/∂θ̂ from
/// central differences of `step1_literal` and α̇1c from RK4.
fn law_literal(g: &MotorGains, s: &MotorState) -> MotorLaw {
    let unc = |r: usize| g.theta_min[r] < g.theta_max[r];
    let x = flat(s);
    let f = |x: &[f64; NX]| step1_literal(g, &unflat(x)).0;
    let d = |i: usize| fd(&f, &x, i, 1e-2 * scale(i)).0;
    let a_y = d(1);
    let d_th: [f64; 7] = core::array::from_fn(|r| d(14 + r));
    let a1dot = time_derivative(g, &x, false, &f, 1e-5);
    let th = &s.theta_hat;
    let k2 = g.k[1];
    let omega = [
        -k2 * s.eta[0] + s.y,
        s.eta[1],
        s.lambda[1],
        s.psi[0][1],
        s.psi[1][1],
        s.psi[2][1],
        s.psi[3][1],
    ];
    let z1 = s.y - s.yr[0];
    let (alpha1, phi1, k1s) = step1_literal(g, s);
    let z2 = s.lambda[1] - alpha1;
    let mut phi2 = [0.0; 7];
    for r in 0..7 {
        phi2[r] = if r == 2 { z1 } else { 0.0 } - a_y * omega[r];
    }
    let mut k2s = g.g[1];
    let (mut tm2, mut n2) = (0.0, 0.0);
    for r in (0..7).filter(|&r| unc(r)) {
        k2s += (d_th[r] * g.c_theta2[r]).powi(2) + (g.c_phi[1][r] * g.gamma[r] * phi2[r]).powi(2);
        tm2 += (g.theta_max[r] - g.theta_min[r]).powi(2);
        n2 += phi2[r] * phi2[r];
    }
    let kappa2 = k2s + tm2 * n2 / (4.0 * g.eps1[1]) + a_y * a_y / (4.0 * g.eps2[1]);
    let alpha2 = -th[2] * z1 + k2 * s.lambda[0] + a1dot - kappa2 * z2;
    let mut tau = [0.0; 7];
    let mut thd = [0.0; 7];
    for r in 0..7 {
        tau[r] = phi1[r] * z1 + phi2[r] * z2;
        let v = g.gamma[r] * tau[r];
        thd[r] = if !unc(r)
            || (th[r] >= g.theta_max[r] && v > 0.0)
            || (th[r] <= g.theta_min[r] && v < 0.0)
        {
            0.0
        } else {
            v
        };
    }
    MotorLaw {
        u: alpha2,
        z: [z1, z2],
        alpha: [alpha1, alpha2],
        phi: [phi1, phi2],
        k_s: [k1s, k2s],
        tau,
        theta_hat_dot: thd,
    }
}

/// `|a − b| ≤ rel · size`, element-wise, with a message.
fn close(what: &str, a: &[f64], b: &[f64], rel: f64, size: f64) {
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= rel * size,
            "{what}[{i}]: closed form {x:e}, literal {y:e} (size {size:e})"
        );
    }
}

#[test]
fn law_matches_the_literal_design_formulas_with_numerical_derivatives() {
    for g in gain_sets() {
        for seed in SEEDS {
            let mut s = random_motor_state(seed);
            // Off the controller's manifold on purpose: θ̂1 away from its known
            // value must still give θ̂'1 = 0 (projection alone would not).
            if seed % 4 == 1 {
                s.theta_hat[1] = 0.3;
            }
            // Every fourth state: put some estimates on their bounds.
            if seed % 4 == 3 {
                s.theta_hat[0] = g.theta_max[0];
                s.theta_hat[3] = g.theta_min[3];
                s.theta_hat[6] = g.theta_max[6];
            }
            let cf = motor_law(&g, &s);
            let li = law_literal(&g, &s);
            let mag = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            // u = −b̂ z1 + k2 λ1 + α̇1c − κ2 z2: the size of its terms.
            let law_size = (s.theta_hat[2] * cf.z[0]).abs()
                + (g.k[1] * s.lambda[0]).abs()
                + 2.0 * alpha1(&MotorConstants::new(&g), &s).alpha1_dot_c.abs()
                + cf.u.abs();
            close("u", &[cf.u], &[li.u], 1e-6, law_size);
            close(
                "alpha",
                &cf.alpha,
                &li.alpha,
                1e-6,
                law_size.max(mag(&li.alpha)),
            );
            close("z", &cf.z, &li.z, 1e-12, mag(&li.z).max(1e-3));
            for i in 0..2 {
                close("phi", &cf.phi[i], &li.phi[i], 1e-6, mag(&li.phi[i]));
                close("k_s", &[cf.k_s[i]], &[li.k_s[i]], 1e-6, li.k_s[i]);
            }
            close("tau", &cf.tau, &li.tau, 1e-6, mag(&li.tau));
            close(
                "theta_hat_dot",
                &cf.theta_hat_dot,
                &li.theta_hat_dot,
                1e-6,
                mag(&li.theta_hat_dot),
            );
            for r in 0..7 {
                // Projection decisions must agree exactly (not just within tolerance).
                assert_eq!(
                    cf.theta_hat_dot[r] == 0.0,
                    li.theta_hat_dot[r] == 0.0,
                    "seed {seed}: projection differs at {r}"
                );
            }
        }
    }
}
