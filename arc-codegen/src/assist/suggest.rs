//! A suggested gain set that meets Theorem 1 and the sampled-loop check.
//!
//! Each round looks, for every step `i` that fails (`κ_i T_s > 1`), at the
//! term that dominates `κ_i T_s` at its maximum over the nominal run, with the
//! ratio `r = max κ_i T_s / target` (`target` = [`TARGET`], a factor-2 margin),
//! and changes one thing (every factor capped at [`MAX_FACTOR`] per round, so
//! the search cannot overshoot):
//!
//! | dominant term | change | why it keeps Theorem 1 |
//! |---|---|---|
//! | `‖C_φΓφ‖²` ≫ `‖(∂α/∂θ̂)C_θ‖²` (A > 4B) | every `C_φk ÷ s`, every `C_θj × s`, `s = (A/B)^(1/4)` (balances A and B) | `c_φ² ≥ (ρ/4)Σ 1/c_θ²` is invariant under `c_φ → c_φ/s`, `c_θ → s c_θ` |
//! | `‖(∂α/∂θ̂)C_θ‖²` ≫ `‖C_φΓφ‖²` | the same the other way | idem |
//! | the two balanced, or step 1's `‖C_φΓφ‖²` | `Γ ÷ √r` on every adapted parameter | Γ is free in Theorem 1; A ∝ Γ², so the balanced sum `2√(AB)` falls by √r … r |
//! | `h_i/4ε_i1` | `ε_i1 × r` | ε's are free in Theorem 1 (they enlarge (57)) |
//! | `(∂α/∂y)²/4ε_i2` (step 1: `1/4ε_12`) | `ε_i2 × r` | idem |
//! | `g_i` | `g_i → min(g_i, 0.5/T_s)` | any `g_i > 0` (slows the transient, `λρ`) |
//!
//! The product `C_φ·C_θ` is never changed, so a gain set that meets Theorem 1
//! keeps meeting it. After each round the nominal run is repeated, up to
//! [`MAX_ROUNDS`] rounds. The price (a larger bound (57), a slower transient,
//! slower adaptation) is printed next to the suggestion.

use std::fmt::Write;

use arc_core::theta::param_name;
use arc_core::{Design, ObserverSpec, StepSpec};

use super::kappa::{nominal, KappaReport, NominalRun};
use crate::spec::Spec;

/// Rounds of scale-and-recheck before giving up.
pub const MAX_ROUNDS: usize = 24;
/// The largest change of any gain in one round.
pub const MAX_FACTOR: f64 = 100.0;
/// The value of `κ_i T_s` the scaling aims at.
pub const TARGET: f64 = 0.5;

/// The owned gains of one step.
#[derive(Clone, Debug, PartialEq)]
pub struct OwnedStep {
    /// `g_i`.
    pub g: f64,
    /// `ε_i1`.
    pub eps1: f64,
    /// `ε_i2`.
    pub eps2: f64,
    /// `C_φi` (dim θ).
    pub c_phi: Vec<f64>,
    /// `C_θi` (dim θ; empty for step 1).
    pub c_theta: Vec<f64>,
}

/// The steps of a design as owned values.
pub fn steps_of(d: &Design) -> Vec<OwnedStep> {
    let dim = d.dim_theta();
    (1..=d.rho())
        .map(|i| {
            let s = d.step(i);
            OwnedStep {
                g: s.g,
                eps1: s.eps1,
                eps2: s.eps2,
                c_phi: s.c_phi[..dim].to_vec(),
                c_theta: if i == 1 {
                    Vec::new()
                } else {
                    s.c_theta[..dim].to_vec()
                },
            }
        })
        .collect()
}

/// `d` with its steps and Γ replaced (validated again by [`Design::new`]).
pub fn design_with_steps(d: &Design, steps: &[OwnedStep], gamma: &[f64]) -> Result<Design, String> {
    let (n, l) = (d.n(), d.l());
    let specs: Vec<StepSpec<'_>> = steps
        .iter()
        .map(|s| StepSpec {
            g: s.g,
            eps1: s.eps1,
            eps2: s.eps2,
            c_phi: &s.c_phi,
            c_theta: &s.c_theta,
        })
        .collect();
    Design::new(&arc_core::DesignSpec {
        n,
        m: d.m(),
        d: &d.d_vector()[n - l - 1..],
        p: d.p(),
        observer: ObserverSpec::Gains(d.k()),
        theta_min: d.theta_min(),
        theta_max: d.theta_max(),
        theta_init: d.theta_init(),
        gamma,
        steps: &specs,
    })
    .map_err(|e| format!("scaled design rejected: {e}"))
}

/// The outcome of the search.
#[derive(Clone, Debug)]
pub struct Suggestion {
    /// The suggested design.
    pub design: Design,
    /// Its steps.
    pub steps: Vec<OwnedStep>,
    /// Its Γ (dim θ).
    pub gamma: Vec<f64>,
    /// The nominal run of the suggestion.
    pub check: KappaReport,
    /// One line per change made.
    pub log: Vec<String>,
    /// Whether the suggestion passes the sampled-loop check.
    pub passes: bool,
}

fn capped(x: f64) -> f64 {
    x.clamp(1.0 / MAX_FACTOR, MAX_FACTOR)
}

/// Scale `spec`'s gains until the nominal run passes (see the module docs).
/// `first` is the check of the spec's own gains.
pub fn suggest(spec: &Spec, first: &KappaReport, run: &NominalRun) -> Result<Suggestion, String> {
    let mut steps = steps_of(&spec.design);
    let mut gamma = spec.design.gamma().to_vec();
    let mut report = first.clone();
    let mut design = spec.design;
    let mut log = Vec::new();
    let ts = run.sample_time;
    for round in 1..=MAX_ROUNDS {
        if report.passes() {
            break;
        }
        // One C_φ/C_θ rebalancing and one Γ factor per round (the strongest asked for).
        let mut c_scale: f64 = 1.0;
        let mut gamma_scale: f64 = 1.0;
        for st in report.steps.iter().filter(|s| !s.passes()) {
            let r = st.max / TARGET;
            let i = st.step - 1;
            let parts = st.at_max.parts;
            let (a, b) = (parts[1], parts[4]);
            match st.at_max.dominant() {
                0 => {
                    // g itself dominates: lower it by the excess (at most to
                    // g T_s = 0.5), so that every round changes something.
                    let g = (steps[i].g / capped(r)).min(0.5 / ts);
                    log.push(format!(
                        "round {round}: step {}: g {} → {g}",
                        st.step, steps[i].g
                    ));
                    steps[i].g = g;
                }
                1 | 4 if st.step > 1 && (a > 4.0 * b || b > 4.0 * a) => {
                    // C_φ ÷ s and C_θ × s: A → A/s², B → B s²; balanced at s⁴ = A/B.
                    let s = if b > 0.0 {
                        (a / b).powf(0.25)
                    } else {
                        r.sqrt()
                    };
                    let s = capped(s);
                    if (s - 1.0).abs() > (c_scale - 1.0).abs() {
                        c_scale = s;
                    }
                }
                1 | 4 => gamma_scale = gamma_scale.min(capped(1.0 / r.sqrt())),
                dominant => {
                    // 2: h_i/4ε_i1, 3: (∂α/∂y)²/4ε_i2 — relax that ε by the excess.
                    let (name, eps) = if dominant == 2 {
                        ("eps1", &mut steps[i].eps1)
                    } else {
                        ("eps2", &mut steps[i].eps2)
                    };
                    let f = capped(r);
                    log.push(format!(
                        "round {round}: step {}: {name} {} → {}",
                        st.step,
                        *eps,
                        *eps * f
                    ));
                    *eps *= f;
                }
            }
        }
        if c_scale != 1.0 {
            log.push(if c_scale > 1.0 {
                format!("round {round}: every C_φ ÷ {c_scale:.4}, every C_θ × {c_scale:.4}")
            } else {
                let f = 1.0 / c_scale;
                format!("round {round}: every C_φ × {f:.4}, every C_θ ÷ {f:.4}")
            });
            for s in &mut steps {
                s.c_phi.iter_mut().for_each(|c| *c /= c_scale);
                s.c_theta.iter_mut().for_each(|c| *c *= c_scale);
            }
        }
        if gamma_scale != 1.0 {
            log.push(format!("round {round}: Γ × {gamma_scale:.4}"));
            gamma.iter_mut().for_each(|g| *g *= gamma_scale);
        }
        design = design_with_steps(&spec.design, &steps, &gamma)?;
        report = nominal(spec, &design, run)?;
    }
    Ok(Suggestion {
        design,
        passes: report.passes(),
        steps,
        gamma,
        check: report,
        log,
    })
}

fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:e}")).collect();
    format!("[{}]", items.join(", "))
}

/// The suggestion as a TOML fragment: Γ (to replace in `[adaptation]`) and the
/// `[[step]]` tables to paste over the spec's, with the parameter names as a comment.
pub fn toml_fragment(d: &Design, steps: &[OwnedStep]) -> String {
    let mut s = String::new();
    let names: Vec<String> = (0..d.dim_theta())
        .map(|j| param_name(d.n(), d.m(), j).to_string())
        .collect();
    let _ = writeln!(
        s,
        "# order of gamma / c_phi / c_theta: {}",
        names.join(", ")
    );
    let _ = writeln!(s, "# [adaptation]: replace gamma with");
    let _ = writeln!(s, "gamma = {}", list(d.gamma()));
    for (i, st) in steps.iter().enumerate() {
        let _ = writeln!(
            s,
            "[[step]]                                  # step {}",
            i + 1
        );
        let _ = writeln!(s, "g = {:e}", st.g);
        let _ = writeln!(s, "eps1 = {:e}", st.eps1);
        let _ = writeln!(s, "eps2 = {:e}", st.eps2);
        let _ = writeln!(s, "c_phi = {}", list(&st.c_phi));
        if !st.c_theta.is_empty() {
            let _ = writeln!(s, "c_theta = {}", list(&st.c_theta));
        }
    }
    s
}
