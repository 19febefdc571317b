//! The gain assistant of `arc check --sample-time Ts`: what Theorem 1
//! guarantees ([`bounds`]), whether the gains can work in a sampled loop
//! ([`kappa`]), and a scaled gain set that can ([`mod@suggest`]).
//!
//! Units: the spec carries none. Outputs are printed in the spec's output unit
//! with SI prefixes on it, taking that unit to be the metre (as for the motor:
//! y in m, t in s, so `|z_1|` prints as e.g. `3.2 µm` and time constants in ms).

pub mod bounds;
pub mod kappa;
pub mod suggest;

use std::fmt::Write;

use arc_core::Design;

use bounds::{si, Theorem1Bounds};
use kappa::{nominal, KappaReport, NominalRun, TERM_NAMES};
use suggest::{suggest, toml_fragment};

use crate::spec::Spec;

/// Options of the assistant.
#[derive(Clone, Debug, PartialEq)]
pub struct AssistOptions {
    /// The nominal run (reference, duration, sample time, quantum).
    pub run: NominalRun,
    /// δ̄, the bound of the lumped uncertainty `|Δ̄_1|` of (57) (units of ẏ).
    pub delta_bar: f64,
    /// Whether to search for a suggestion when the check fails.
    pub suggest: bool,
}

/// The assistant's findings.
pub struct AssistReport {
    /// The text.
    pub text: String,
    /// The check of the spec's gains.
    pub check: KappaReport,
    /// Whether a suggestion was made and passes its own check.
    pub suggestion_passes: Option<bool>,
    /// The suggested TOML fragment, if any.
    pub fragment: Option<String>,
}

fn bounds_text(s: &mut String, d: &Design, delta_bar: f64) {
    let b = Theorem1Bounds::of(d, delta_bar);
    let _ = writeln!(s, "  λρ = 2 min g_i = {} 1/s", b.lambda);
    let _ = writeln!(
        s,
        "  ε̄ρ1 = Σ ε_i1 = {}, ε̄ρ2 = Σ ε_i2 = {}",
        b.eps1_sum, b.eps2_sum
    );
    let _ = writeln!(
        s,
        "  δ̄ (bound of |Δ̄_1|, units of ẏ) = {delta_bar}: V_∞ = (ε̄ρ1 + ε̄ρ2 δ̄²)/λρ = {:.4e}",
        b.v_inf
    );
    let _ = writeln!(
        s,
        "  steady state |z_1| ≤ √(2 V_∞) = {}; transient: V_ρ with τ = 1/λρ = {}, |z_1| envelope with 2/λρ = {}",
        si(b.z1_inf, "m"),
        si(b.tau_v, "s"),
        si(b.tau_z, "s")
    );
}

fn kappa_text(s: &mut String, k: &KappaReport, ts: f64) {
    let _ = writeln!(
        s,
        "  nominal run: {} samples at T_s = {}, θ_true from {}; saturated {:.1}% of samples, max |z_1| = {}",
        k.samples,
        si(ts, "s"),
        k.theta_true.1,
        100.0 * k.saturated_fraction,
        si(k.max_abs_e, "m")
    );
    for st in &k.steps {
        let what = if st.step == 1 {
            "b_min·κ_1·T_s"
        } else {
            "κ_i·T_s"
        };
        let dom = st.at_max.dominant();
        let name = if st.step == 1 && dom == 3 {
            "1/4ε_12"
        } else {
            TERM_NAMES[dom]
        };
        let _ = writeln!(
            s,
            "  step {}: {what}: max {:.3e} (t = {:.4} s), 99% {:.3e}, median {:.3e}  {}",
            st.step,
            st.max,
            st.t_max,
            st.p99,
            st.median,
            if st.passes() { "pass" } else { "WARN" }
        );
        let parts: Vec<String> = (0..5)
            .filter(|&j| !(st.step == 1 && j == 4))
            .map(|j| {
                let n = if st.step == 1 && j == 3 {
                    "1/4ε_12"
                } else {
                    TERM_NAMES[j]
                };
                format!("{n} = {:.3e}", st.at_max.parts[j])
            })
            .collect();
        let _ = writeln!(
            s,
            "    at the max: {} — dominated by {name}",
            parts.join(", ")
        );
    }
}

/// `Err` unless every figure of Theorem 1's bounds is finite (a δ̄ of 1e308
/// squares to infinity: printing `|z_1| ≤ inf` would say nothing).
fn finite_figures(d: &Design, delta_bar: f64) -> Result<(), String> {
    if !(delta_bar.is_finite() && delta_bar >= 0.0) {
        return Err(format!(
            "--delta-bar {delta_bar}: must be a finite number ≥ 0"
        ));
    }
    let b = Theorem1Bounds::of(d, delta_bar);
    let figures = [
        ("λρ = 2 min g_i", b.lambda),
        ("ε̄ρ1 = Σ ε_i1", b.eps1_sum),
        ("ε̄ρ2 = Σ ε_i2", b.eps2_sum),
        ("V_∞ = (ε̄ρ1 + ε̄ρ2 δ̄²)/λρ", b.v_inf),
        ("√(2 V_∞)", b.z1_inf),
        ("1/λρ", b.tau_v),
    ];
    match figures.iter().find(|(_, v)| !v.is_finite()) {
        Some((what, v)) => Err(format!(
            "Theorem 1's bound (57) with δ̄ = {delta_bar:e} (--delta-bar): {what} = {v} is not finite; \
             give a δ̄ that bounds |Δ̄_1| realistically"
        )),
        None => Ok(()),
    }
}

/// `Err` unless every κ figure of the nominal run is finite.
fn finite_kappa(k: &KappaReport) -> Result<(), String> {
    for st in &k.steps {
        let values = [st.max, st.p99, st.median]
            .into_iter()
            .chain(st.at_max.parts.iter().copied());
        if let Some(v) = values.into_iter().find(|v| !v.is_finite()) {
            return Err(format!(
                "sampled-loop check: step {}: κ_i·T_s or one of its terms is {v} along the nominal run: the gains overflow f64 there",
                st.step
            ));
        }
    }
    Ok(())
}

/// Run the assistant on `spec`.
pub fn report(spec: &Spec, o: &AssistOptions) -> Result<AssistReport, String> {
    let d = &spec.design;
    finite_figures(d, o.delta_bar)?;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Theorem 1 (A) guarantees (eq. 57; output unit taken as m):"
    );
    bounds_text(&mut s, d, o.delta_bar);
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "Sampled-loop check (κ_i = total coefficient of z_i in α_i; warn above 1):"
    );
    let check = nominal(spec, d, &o.run)?;
    finite_kappa(&check)?;
    kappa_text(&mut s, &check, o.run.sample_time);
    let mut suggestion_passes = None;
    let mut fragment = None;
    if check.passes() {
        let _ = writeln!(s, "Sampled-loop check: pass");
    } else {
        for st in check.steps.iter().filter(|st| !st.passes()) {
            let _ = writeln!(
                s,
                "warning: step {}: κ·T_s reaches {:.3e} > 1 at t = {:.4} s: the gains cannot work at T_s = {}",
                st.step,
                st.max,
                st.t_max,
                si(o.run.sample_time, "s")
            );
        }
        if o.suggest {
            let sug = suggest(spec, &check, &o.run)?;
            let _ = writeln!(s);
            let _ = writeln!(
                s,
                "Suggested gains (scaling rule: see `arc_codegen::assist::suggest`):"
            );
            for line in &sug.log {
                let _ = writeln!(s, "  {line}");
            }
            let holds = arc_core::theorem::theorem1_condition(&sug.design).all(|r| r.holds());
            let _ = writeln!(
                s,
                "  Theorem 1 condition for the suggestion: {}",
                if holds { "holds" } else { "FAILS" }
            );
            bounds_text(&mut s, &sug.design, o.delta_bar);
            kappa_text(&mut s, &sug.check, o.run.sample_time);
            let _ = writeln!(
                s,
                "  suggestion {} its own sampled-loop check",
                if sug.passes {
                    "passes"
                } else {
                    "does NOT pass (more rounds needed)"
                }
            );
            let frag = toml_fragment(&sug.design, &sug.steps);
            let _ = writeln!(s, "\n{frag}");
            suggestion_passes = Some(sug.passes && holds);
            fragment = Some(frag);
        }
    }
    Ok(AssistReport {
        text: s,
        check,
        suggestion_passes,
        fragment,
    })
}
