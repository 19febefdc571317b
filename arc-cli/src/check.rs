//! `arc check`: a readable report of a validated spec — dimensions, the θ
//! table, the observer, the step gains and Theorem 1's gain condition.

use std::fmt::Write;

use arc_core::theorem::theorem1_condition;
use arc_core::theta::{param_name, ParamKind};
use arc_core::{Complex, RobustForm};

use arc_codegen::spec::{ObserverGiven, Spec};

/// The report and whether Theorem 1's condition holds everywhere.
pub struct CheckReport {
    /// The text.
    pub text: String,
    /// Whether every row of the Theorem 1 table passes.
    pub theorem1_holds: bool,
    /// Whether the plant is minimum phase at θ_init and at `theta_true`
    /// (when given): its `B(s)` Hurwitz, the paper's first assumption.
    /// Bounds that admit a non-minimum-phase plant without either of these
    /// being one are reported, not counted here.
    pub minimum_phase_holds: bool,
}

/// Roots of `s^n + k_1 s^(n−1) + … + k_n` (Durand–Kerner), for display.
pub fn observer_poles(k: &[f64]) -> Vec<Complex> {
    let n = k.len();
    let eval = |z: (f64, f64)| {
        let mut acc = (1.0, 0.0);
        for &c in k {
            acc = (acc.0 * z.0 - acc.1 * z.1 + c, acc.0 * z.1 + acc.1 * z.0);
        }
        acc
    };
    let scale = k
        .iter()
        .map(|c| c.abs().powf(1.0 / n as f64))
        .fold(1.0, f64::max);
    let mut roots: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let a = 0.4 + 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            (scale * a.cos(), scale * a.sin())
        })
        .collect();
    for _ in 0..500 {
        for i in 0..n {
            let zi = roots[i];
            let mut den = (1.0, 0.0);
            for (j, zj) in roots.iter().enumerate() {
                if j != i {
                    let d = (zi.0 - zj.0, zi.1 - zj.1);
                    den = (den.0 * d.0 - den.1 * d.1, den.0 * d.1 + den.1 * d.0);
                }
            }
            let num = eval(zi);
            let m = den.0 * den.0 + den.1 * den.1;
            if m == 0.0 {
                continue;
            }
            let q = (
                (num.0 * den.0 + num.1 * den.1) / m,
                (num.1 * den.0 - num.0 * den.1) / m,
            );
            roots[i] = (zi.0 - q.0, zi.1 - q.1);
        }
    }
    let mut out: Vec<Complex> = roots
        .into_iter()
        .map(|(re, im)| Complex {
            re,
            im: if im.abs() < 1e-9 * (1.0 + re.abs()) {
                0.0
            } else {
                im
            },
        })
        .collect();
    out.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    out
}

/// A number for the report: plain when it reads well, else in exponent form
/// (never 300 digits for a gain of 1e300).
pub(crate) fn fmt_num(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e6 || v.abs() < 1e-3) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// `v` to six significant digits (the last bits of a computed value are
/// noise to a reader), printed as [`fmt_num`].
pub(crate) fn fmt_sig(v: f64) -> String {
    fmt_num(round_sig(v))
}

/// `v` rounded to six significant digits: the nearest `f64` to its
/// six-digit decimal form (so that it prints as those digits).
fn round_sig(v: f64) -> f64 {
    if !v.is_finite() {
        return v;
    }
    format!("{v:.5e}").parse().unwrap_or(v)
}

fn fmt_pole(p: &Complex) -> String {
    if !p.re.is_finite() || !p.im.is_finite() {
        "(not computable in f64)".into()
    } else if p.im == 0.0 {
        fmt_num(p.re)
    } else {
        format!(
            "{} {}{}i",
            fmt_num(p.re),
            if p.im < 0.0 { "−" } else { "+" },
            fmt_num(p.im.abs())
        )
    }
}

/// Build the report.
pub fn report(spec: &Spec) -> CheckReport {
    let d = &spec.design;
    let (n, m, rho, dim) = (d.n(), d.m(), d.rho(), d.dim_theta());
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Plant: n = {n}, m = {m}, l = {}, relative degree ρ = {rho}",
        d.l()
    );
    let _ = writeln!(
        s,
        "  D(s) as the n-vector d = {:?} (the spec's coefficients d_l … d_0 after n − l − 1 leading zeros: where the disturbance enters the observer form)",
        d.d_vector()
    );
    let _ = writeln!(s, "  basis q(y, t), p = {}:", d.p());
    for (j, src) in spec.basis_src.iter().enumerate() {
        let _ = writeln!(s, "    q{} = {}", j + 1, src);
    }
    let _ = writeln!(
        s,
        "  dim θ = n + m + 1 + p = {dim}; b_m at index {n}, b_min = {}",
        fmt_num(d.b_min())
    );
    let _ = writeln!(s);
    let _ = writeln!(s, "Parameters θ:");
    let _ = writeln!(
        s,
        "  {:>3}  {:<6} {:<10} {:>12} {:>12} {:>12} {:>12}",
        "idx", "name", "kind", "min", "max", "init", "Γ"
    );
    for j in 0..dim {
        let kind = match d.kind(j) {
            ParamKind::Known => "known",
            ParamKind::Uncertain => "uncertain",
            ParamKind::Adapted => "adapted",
        };
        let _ = writeln!(
            s,
            "  {:>3}  {:<6} {:<10} {:>12} {:>12} {:>12} {:>12}",
            j,
            param_name(n, m, j).to_string(),
            kind,
            fmt_num(d.theta_min()[j]),
            fmt_num(d.theta_max()[j]),
            fmt_num(d.theta_init()[j]),
            fmt_num(d.gamma()[j])
        );
    }
    let _ = writeln!(
        s,
        "  ‖θ_M‖² = {} (uncertain parameters)",
        fmt_num(d.theta_m_sq())
    );
    let _ = writeln!(s);
    let minimum_phase_holds = minimum_phase_text(&mut s, spec);
    let _ = writeln!(s);
    let poles = match &spec.observer {
        ObserverGiven::Poles(p) => p.clone(),
        ObserverGiven::Gains(k) => observer_poles(k),
    };
    let _ = writeln!(s, "Observer: k = {:?}", d.k());
    let how = if matches!(spec.observer, ObserverGiven::Poles(_)) {
        "given"
    } else {
        "computed from k"
    };
    let list: Vec<String> = poles.iter().map(fmt_pole).collect();
    let _ = writeln!(s, "  poles ({how}): [{}]", list.join(", "));
    let _ = writeln!(s);
    let ts = spec.sample_time;
    let _ = writeln!(
        s,
        "Sampled loop: sample_time = {}, u_max = {}",
        ts.map_or("not set".into(), |t| format!(
            "{} s ({} kHz)",
            fmt_num(t),
            fmt_num(1e-3 / t)
        )),
        spec.u_max.map_or("none".into(), fmt_num)
    );
    let _ = writeln!(
        s,
        "  output hold: {}",
        match spec.output_hold {
            arc_core::OutputHold::Ramp => "ramp (the K-filters see y along the straight line between consecutive samples, not each sample held)",
            arc_core::OutputHold::Step => "step (the K-filters see each y_k held until the next sample; output_hold = \"ramp\" draws y straight between samples)",
        }
    );
    if let Some(k) = spec.input_scale {
        let _ = writeln!(
            s,
            "  input unit: u is {} times the actuator's (input_scale; every b entry and u_max in that unit): the actuator gets u/{}",
            fmt_num(k),
            fmt_num(k)
        );
    }
    if let Some(e) = &spec.estimator {
        // What the estimator acts on: uncertain parameters with a rate (the
        // others are not estimated) and a pull.
        let d = &spec.design;
        let acting: Vec<usize> = d
            .uncertain()
            .iter()
            .copied()
            .filter(|&r| e.rate[r] > 0.0 && e.pull[r] > 0.0)
            .collect();
        let pulled = acting.len();
        let sigma = acting.iter().fold(0.0_f64, |a, &r| a.max(e.pull[r]));
        let _ = writeln!(
            s,
            "  estimator: least squares beside the direct adaptation (forgetting time {}, p0 = {}, p_max = {}), pulling {pulled} parameters at σ ≤ {} 1/s; the sampled-loop scans hold θ̂ fixed, and the bound (57) does not include the pull (arc_core::estimator says what it adds)",
            if e.forgetting_time.is_finite() {
                format!("{} s", fmt_num(e.forgetting_time))
            } else {
                "none".to_string()
            },
            fmt_num(e.p0),
            fmt_num(e.p_max),
            fmt_num(sigma)
        );
    }
    if let Some(g) = spec.governor {
        let _ = writeln!(
            s,
            "  reference governor (saturation recovery): bandwidth {} rad/s{}",
            fmt_num(g),
            if spec.u_max.is_none() {
                "; without u_max only its start blend acts"
            } else {
                ""
            }
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "Steps:");
    for i in 1..=rho {
        let g = d.step(i);
        let _ = writeln!(
            s,
            "  step {i}: g = {}, eps1 = {}, eps2 = {}",
            fmt_num(g.g),
            fmt_num(g.eps1),
            fmt_num(g.eps2)
        );
    }
    let _ = writeln!(s);
    robust_text(&mut s, d);
    if d.robust() == RobustForm::Bounded {
        let _ = writeln!(
            s,
            "Theorem 1 condition on C_φ, C_θ: not needed (the bounded terms limit |θ̂'| to θ̇_M instead)"
        );
        return CheckReport {
            text: s,
            theorem1_holds: true,
            minimum_phase_holds,
        };
    }
    let _ = writeln!(
        s,
        "Theorem 1 condition c_φk,r² ≥ (ρ/4) Σ_(j=2..ρ) 1/c_θj,r² (adapted parameters r; c_φk,r² for the steps k = 1..{rho}):"
    );
    let mut all = true;
    let rows: Vec<_> = theorem1_condition(d).collect();
    let any = !rows.is_empty();
    // Parameter-major: one line per adapted parameter, its steps side by side
    // (the right-hand side depends on r only).
    for group in rows.chunk_by(|a, b| a.param == b.param) {
        let (r, rhs) = (group[0].param, group[0].rhs);
        let lhs: Vec<String> = group.iter().map(|w| fmt_sig(w.lhs)).collect();
        let failing: Vec<String> = group
            .iter()
            .filter(|w| !w.holds())
            .map(|w| w.step.to_string())
            .collect();
        all &= failing.is_empty();
        let verdict = if failing.is_empty() {
            "pass".to_string()
        } else {
            format!(
                "FAIL at step {}: needs c_φk,r ≥ {} there, or larger c_θj,r",
                failing.join(", "),
                fmt_sig(rhs.sqrt())
            )
        };
        let _ = writeln!(
            s,
            "  θ[{r}] {:<5}: [{}] ≥ {}  {verdict}",
            param_name(n, m, r).to_string(),
            lhs.join(", "),
            fmt_sig(rhs),
        );
    }
    if !any {
        let _ = writeln!(s, "  (no adapted parameter: nothing to check)");
    }
    let _ = writeln!(
        s,
        "Theorem 1 condition: {}",
        if all {
            "holds for every step and adapted parameter"
        } else {
            "FAILS (see the rows marked FAIL)"
        }
    );
    CheckReport {
        text: s,
        theorem1_holds: all,
        minimum_phase_holds,
    }
}

/// `B(s)` with coefficients `b` (highest power first), as text.
fn b_polynomial(b: &[f64]) -> String {
    let m = b.len().saturating_sub(1);
    let mut out = String::new();
    for (j, &c) in b.iter().enumerate() {
        let power = m - j;
        let sign = if c < 0.0 { '−' } else { '+' };
        if j == 0 {
            if c < 0.0 {
                out.push('−');
            }
        } else {
            let _ = write!(out, " {sign} ");
        }
        let _ = match power {
            0 => write!(out, "{}", fmt_num(c.abs())),
            1 => write!(out, "{} s", fmt_num(c.abs())),
            _ => write!(out, "{} s^{power}", fmt_num(c.abs())),
        };
    }
    out
}

/// The zeros of `B(s)` (highest power first, `b[0] ≠ 0`), as text.
fn b_zeros(b: &[f64]) -> String {
    let Some((&lead, rest)) = b.split_first() else {
        return String::new();
    };
    let monic: Vec<f64> = rest.iter().map(|c| c / lead).collect();
    let zeros: Vec<String> = observer_poles(&monic)
        .iter()
        .map(|z| {
            let im = if z.im.abs() <= 1e-9 * z.re.abs().max(1.0) {
                0.0
            } else {
                round_sig(z.im)
            };
            fmt_pole(&Complex {
                re: round_sig(z.re),
                im,
            })
        })
        .collect();
    zeros.join(", ")
}

/// The paper's first assumption (the plant minimum phase: `B(s)` Hurwitz)
/// at θ_init, at `theta_true` and over the bounds (Kharitonov's four
/// polynomials, [`arc_core::minimum_phase`]). Returns whether it holds at
/// θ_init and at `theta_true`.
fn minimum_phase_text(s: &mut String, spec: &Spec) -> bool {
    let d = &spec.design;
    let _ = write!(
        s,
        "Minimum phase (B(s) Hurwitz, the plant's zeros in the left half plane): "
    );
    if d.m() == 0 {
        let _ = writeln!(s, "holds (m = 0: B(s) = b_0 > 0 has no zeros)");
        return true;
    }
    let mp = d.minimum_phase();
    match mp.counterexample {
        None => {
            let _ = writeln!(
                s,
                "holds for every θ within the bounds (Kharitonov's four polynomials are Hurwitz)"
            );
        }
        Some(b) => {
            let b = &b[..mp.len];
            let _ = writeln!(
                s,
                "NOT for every θ within the bounds: B(s) = {} is inside them, with zeros {}",
                b_polynomial(b),
                b_zeros(b)
            );
        }
    }
    let mut holds = true;
    let mut at = |what: &str, theta: &[f64]| {
        let b = d.b_coefficients(theta);
        let ok = d.is_minimum_phase_at(theta);
        holds &= ok;
        let _ = writeln!(
            s,
            "  at {what}: B(s) = {}, zeros {}  {}",
            b_polynomial(b),
            b_zeros(b),
            if ok {
                "pass"
            } else {
                "FAIL: a zero in the closed right half plane; the design inverts the zero dynamics, so the filters and u grow without bound and Theorem 1 does not apply"
            }
        );
    };
    at("theta_init", d.theta_init());
    if let Some(theta) = &spec.theta_true {
        at("theta_true", theta);
    }
    holds
}

/// The robust terms: which form, and what the bounded one reads.
fn robust_text(s: &mut String, d: &arc_core::Design) {
    match d.robust() {
        RobustForm::Canonical => {
            let _ = writeln!(
                s,
                "Robust terms: canonical (h_i/(4ε_i1), (∂α_(i−1)/∂y)²/(4ε_i2); k_is with the C_φ, C_θ damping)"
            );
        }
        RobustForm::Bounded => {
            let rates: Vec<String> = d
                .uncertain()
                .iter()
                .map(|&j| format!("θ[{j}] {}", fmt_num(d.rate_max()[j])))
                .collect();
            let _ = writeln!(
                s,
                "Robust terms: bounded (−w z/√((ε/κ)² + w z²), κ = {:.6}; k_is = g_i), δ̄ = {} (units of ẏ)",
                arc_core::stage::robust::BOUNDED_KAPPA,
                fmt_num(d.delta_bar())
            );
            let _ = writeln!(s, "  adaptation rate limit θ̇_M: {}", rates.join(", "));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poles_of_known_polynomials() {
        // (s+2)(s+3)(s+4)(s+5) = s⁴ + 14s³ + 71s² + 154s + 120.
        let p = observer_poles(&[14.0, 71.0, 154.0, 120.0]);
        for (got, want) in p.iter().zip([-5.0, -4.0, -3.0, -2.0]) {
            assert!((got.re - want).abs() < 1e-9 && got.im == 0.0, "{got:?}");
        }
        // s² + 2s + 5: −1 ± 2i.
        let p = observer_poles(&[2.0, 5.0]);
        assert!((p[0].re + 1.0).abs() < 1e-9 && (p[0].im + 2.0).abs() < 1e-9);
        assert!((p[1].re + 1.0).abs() < 1e-9 && (p[1].im - 2.0).abs() < 1e-9);
    }
}
