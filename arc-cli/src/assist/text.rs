//! The assistant's report as text: Theorem 1's bounds, the sampled-loop
//! verdict scan by scan, and the κ_i diagnostics of the closed-loop runs.

use std::fmt::Write;

use arc_core::Design;

use super::bounds::{si, Theorem1Bounds};
use super::condition::WARN_DIGITS;
use super::kappa::{StepStats, TERM_NAMES};
use super::linear::Mode;
use super::verdict::{Level, Scan, Verdict, GAIN_MARGIN, SAMPLE_MARGIN};

/// A number in the output's unit (the spec carries none).
pub fn out_unit(v: f64) -> String {
    format!("{v:.4e}")
}

/// Theorem 1's bounds (57) of `d` for `|Δ̄_1| ≤ delta_bar`.
pub fn bounds(s: &mut String, d: &Design, delta_bar: f64, unit: &str) {
    let b = Theorem1Bounds::of(d, delta_bar);
    let _ = writeln!(s, "  λρ = 2 min g_i = {:.6e} 1/s", b.lambda);
    let _ = writeln!(
        s,
        "  ε̄ρ1 = Σ ε_i1 = {:.6e}, ε̄ρ2 = Σ ε_i2 = {:.6e}",
        b.eps1_sum, b.eps2_sum
    );
    let _ = writeln!(
        s,
        "  δ̄ (bound of |Δ̄_1|, units of ẏ) = {delta_bar}: V_∞ = (ε̄ρ1 + ε̄ρ2 δ̄²)/λρ = {:.4e}",
        b.v_inf
    );
    let _ = writeln!(
        s,
        "  guaranteed: steady state |z_1| ≤ √(2 V_∞) = {} ({unit}); transient: V_ρ with τ = 1/λρ = {}, |z_1| envelope with 2/λρ = {}",
        out_unit(b.z1_inf),
        si(b.tau_v, "s"),
        si(b.tau_z, "s")
    );
    let _ = writeln!(
        s,
        "  (a worst case over every plant in the bounds, paid for by the ε's: usually far above the error a run shows; it is the price of the robust terms, not a prediction)"
    );
}

/// `mode` in words: `|μ|`, the continuous-time rate and frequency.
pub fn mode(m: &Mode) -> String {
    let (re, im) = m.s;
    let nyquist = m.mu.1.abs() < 1e-12 && m.mu.0 < 0.0;
    let what = if nyquist {
        "alternating sample to sample (the Nyquist frequency)".to_string()
    } else if im == 0.0 {
        "real".to_string()
    } else {
        let zeta = m.zeta();
        format!(
            "oscillating at {:.4e} rad/s ({:.4e} Hz), damping ζ = {zeta:.3}",
            im,
            im / (2.0 * std::f64::consts::PI)
        )
    };
    let rate = if re > 0.0 {
        format!("grows at {:.4e} 1/s", re)
    } else {
        format!("decays at {:.4e} 1/s", -re)
    };
    format!("|μ| = {}, {what}, {rate}", radius(m.modulus))
}

/// A spectral radius for reading: six decimals near the unit circle (where
/// the digits decide pass or fail), four significant digits in exponent form
/// far from it (a diverging design's radius can have hundreds of digits).
pub fn radius(r: f64) -> String {
    if r.is_finite() && r < 1e3 {
        format!("{r:.6}")
    } else {
        format!("{r:.4e}")
    }
}

fn level(l: &Level) -> &'static str {
    match l {
        Level::Pass => "pass",
        Level::Marginal => "MARGINAL",
        Level::Fail => "FAIL",
    }
}

fn scan(s: &mut String, sc: &Scan) {
    let states = if sc.points == 1 { "state" } else { "states" };
    let _ = write!(s, "  {}: {} {states}", sc.what, sc.points);
    if sc.saturated > 0 {
        let _ = write!(
            s,
            " ({} with the law beyond the actuator limit)",
            sc.saturated
        );
    }
    let _ = writeln!(s, " — {}", level(&sc.level()));
    if let Some(f) = &sc.failure {
        let _ = writeln!(s, "    not computable {f}");
        return;
    }
    if let Some((t, w)) = &sc.worst {
        let _ = writeln!(
            s,
            "    spectral radius max {} at t = {t:.4} s: {}",
            radius(w.radius),
            mode(&w.dominant)
        );
        if let Some(weak) = &w.weakest {
            let _ = writeln!(s, "    least damped oscillation there: {}", mode(weak));
        }
        let _ = writeln!(
            s,
            "    margin (plant gain b × {GAIN_MARGIN} and ÷ {GAIN_MARGIN}, sampled at {SAMPLE_MARGIN} T_s): max radius {}",
            radius(sc.worst_margin)
        );
    }
    let alpha: Vec<String> = sc
        .max_abs_alpha
        .iter()
        .map(|a| format!("{a:.3e}"))
        .collect();
    let _ = write!(
        s,
        "    max |u| = {:.4e}, max |α_i| = [{}]",
        sc.max_abs_u,
        alpha.join(", ")
    );
    match sc.min_digits() {
        Some((d, t)) => {
            let _ = writeln!(
                s,
                ", u keeps ≥ {d:.1} digits under 1-ulp input changes (worst at t = {t:.4} s)"
            );
            if d < WARN_DIGITS {
                let _ = writeln!(
                    s,
                    "    warning: u keeps only {d:.1} digits in float64 at t = {t:.4} s: the law is numerically ill-conditioned there"
                );
            }
        }
        None => {
            let _ = writeln!(s);
        }
    }
}

fn kappa(s: &mut String, st: &StepStats) {
    let what = if st.step == 1 {
        "b_min·κ_1·T_s"
    } else {
        "κ_i·T_s"
    };
    let name = |j: usize| {
        if st.step == 1 && j == 3 {
            "1/4ε_12"
        } else {
            TERM_NAMES[j]
        }
    };
    let parts: Vec<String> = (0..5)
        .filter(|&j| !(st.step == 1 && j == 4))
        .map(|j| format!("{} = {:.3e}", name(j), st.at_max.parts[j]))
        .collect();
    let _ = writeln!(
        s,
        "    step {}: {what}: max {:.3e} (t = {:.4} s), median {:.3e}; at the max {} — largest {}",
        st.step,
        st.max,
        st.t_max,
        st.median,
        parts.join(", "),
        name(st.at_max.dominant())
    );
}

/// The verdict scan by scan.
pub fn verdict(s: &mut String, v: &Verdict, u_max: Option<f64>) {
    scan(s, &v.initial);
    // With a separate nominal-θ scan, the θ_init scan is the model's, not the plant's.
    let has_nominal = v
        .envelope
        .iter()
        .any(|(sc, _, _)| sc.what.contains("nominal"));
    for (sc, max_u, stopped) in &v.envelope {
        scan(s, sc);
        let limit = u_max.map_or("no limit".to_string(), |m| format!("limit {m}"));
        if stopped.is_some() {
            // The run diverged: its |u| is the diverging loop's, not what the
            // reference needs.
            let _ = writeln!(
                s,
                "    the perfect-tracking run did not finish, so it does not say what input this reference needs (max |u| = {max_u:.4e} before it stopped, {limit})"
            );
        } else {
            let _ = writeln!(
                s,
                "    the input that keeps the model on this reference: max |u| = {max_u:.4e} ({limit})"
            );
        }
        if stopped.is_none() && u_max.is_some_and(|m| *max_u > m) {
            let _ = writeln!(
                s,
                "    {}",
                if has_nominal && sc.what.contains("θ_init") {
                    "note: the model with θ̂ = θ_init needs more than the actuator limit here; what the plant needs is the scan with the nominal θ"
                } else {
                    "warning: this reference needs more than the actuator limit: no gain set can track it"
                }
            );
        }
        if let Some(e) = stopped {
            let _ = writeln!(s, "    (the perfect-tracking run stopped {e})");
        }
    }
    for (sc, cl) in &v.closed {
        scan(s, sc);
        let _ = writeln!(
            s,
            "    {} samples, saturated {:.1}%, max |u| = {:.4e}, max |z_1| = {}, after the transient (second half) {}",
            cl.samples,
            100.0 * cl.saturated_fraction,
            cl.max_abs_u,
            out_unit(cl.max_abs_e),
            out_unit(cl.late_abs_e)
        );
        if let Some(e) = &cl.stopped {
            let _ = writeln!(s, "    the run diverged: {e}");
        }
        if let Some(why) = cl.lost() {
            let _ = writeln!(s, "    FAIL — {why}");
        }
        for st in &cl.kappa {
            kappa(s, st);
        }
    }
    let (computed, stopped) = v.computed_radius();
    let mut radii = match computed {
        Some(r) => format!("largest spectral radius {}", radius(r)),
        None => "no spectral radius computed".to_string(),
    };
    if stopped > 0 {
        let scans = if stopped == 1 { "scan" } else { "scans" };
        let _ = write!(
            radii,
            "; {stopped} {scans} not computable to the end, above"
        );
    }
    let _ = writeln!(
        s,
        "Sampled-loop check: {} ({radii})",
        match v.level() {
            Level::Pass => "pass",
            Level::Marginal => "MARGINAL: stable at the nominal plant, without the gain margin",
            Level::Fail
                if v.closed.iter().any(|(_, c)| c.lost().is_some()) && v.worst_radius() < 1.0 =>
                "FAIL: a closed-loop run does not track or is locked at the actuator limit",
            Level::Fail => "FAIL: the sampled loop is unstable",
        },
    );
}
