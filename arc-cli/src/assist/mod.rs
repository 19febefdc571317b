//! The gain assistant of `arc check --sample-time Ts`: what Theorem 1
//! guarantees ([`bounds`]), whether the sampled loop is stable
//! ([`verdict`]: the linearised one-sample map of [`linear`] along the
//! envelope of [`envelope`] and the runs of [`run`]), which loop-gain terms
//! dominate ([`kappa`]), and gains synthesised to pass ([`synth`], written
//! back into the spec by [`spec_out`]).
//!
//! Units: the spec carries none. Output errors are printed in the spec's
//! output unit, times in s with SI prefixes.

pub mod bounds;
pub mod condition;
pub mod envelope;
pub mod gains;
pub mod kappa;
pub mod linear;
pub mod run;
pub mod spec_out;
pub mod synth;
pub mod tape;
pub mod text;
pub mod verdict;

use std::fmt::Write;

use arc_core::theorem::theorem1_condition;
use linear::LoopModel;
use synth::{synthesise, Synthesis};
use verdict::{check, envelope_states, nominal_theta, CheckPlan, EnvelopeStates, Verdict};

use arc_codegen::spec::{ParseOptions, Spec};

/// Options of the assistant.
#[derive(Clone, Debug, PartialEq)]
pub struct AssistOptions {
    /// What the check covers.
    pub plan: CheckPlan,
    /// δ̄, the bound of the lumped uncertainty `|Δ̄_1|` of (57) (units of ẏ).
    pub delta_bar: f64,
}

/// The check of a spec's gains.
pub struct AssistReport {
    /// The text.
    pub text: String,
    /// The verdict.
    pub verdict: Verdict,
}

/// The synthesis and the spec it produced.
pub struct SuggestReport {
    /// The text (the search, the bounds, the check of the result).
    pub text: String,
    /// The synthesis.
    pub synthesis: Synthesis,
    /// The whole spec with the synthesised gains: when they do not pass, the
    /// closest set, with a warning comment at its top.
    pub toml: Option<String>,
    /// The factor `k` of the written spec's input unit (`u' = k u`): 1 when
    /// the spec keeps the user's unit (see [`Assistant::suggest`]).
    pub input_scale: f64,
}

/// `√(b_m b̂_m)·T_s` above which the `z_1`–`z_2` oscillation is too fast for
/// the sample time to damp in the user's input unit (the servo of the tests,
/// at 0.45, still gets gains; the ρ = 5 flexible joint at 5.5 does not).
pub const COUPLING_FAST: f64 = 0.3;
/// `√(b_m b̂_m)·T_s` above which the synthesis does not even try the user's
/// unit.
pub const COUPLING_HOPELESS: f64 = 1.0;

/// The power of ten `k` that brings `√(b_m b̂_m)·T_s = c` to 0.1 or below:
/// with `u' = k u` both `b_m` and `b̂_m` are divided by `k`, and so is
/// `√(b_m b̂_m)`.
pub fn input_scale(c: f64) -> f64 {
    10f64.powf((c / 0.1).log10().ceil().max(0.0))
}

/// The most samples of one nominal run (the check's runs record a share of
/// them, and each costs a law evaluation and the RK4 sub-steps).
pub const MAX_NOMINAL_SAMPLES: usize = 1_000_000;

/// `Err` unless the envelope's runs fit the simulator's limits and
/// [`MAX_NOMINAL_SAMPLES`].
fn bounded_runs(plan: &CheckPlan, rho: usize) -> Result<(), String> {
    let r = &plan.run;
    let duration = plan.envelope.duration;
    let cfg = arc_sim::SimConfig {
        duration,
        sample_time: r.sample_time,
        substeps: r.substeps,
        quantum: r.quantum,
        rho,
        record_every: 1,
    };
    let planned = cfg.samples().map_err(|e| format!("nominal run: {e}"))?;
    if planned > MAX_NOMINAL_SAMPLES {
        return Err(format!(
            "nominal run: {planned} samples (--duration {duration} s at T_s = {} s), at most {MAX_NOMINAL_SAMPLES}: shorten --duration",
            r.sample_time
        ));
    }
    Ok(())
}

/// `Err` unless every figure of Theorem 1's bounds is finite (a δ̄ of 1e308
/// squares to infinity: printing `|z_1| ≤ inf` would say nothing).
fn finite_figures(d: &arc_core::Design, delta_bar: f64) -> Result<(), String> {
    if !(delta_bar.is_finite() && delta_bar >= 0.0) {
        return Err(format!(
            "--delta-bar {delta_bar}: must be a finite number ≥ 0"
        ));
    }
    let b = bounds::Theorem1Bounds::of(d, delta_bar);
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

/// Why the assistant could not check or synthesise; the messages are `arc
/// check`'s `error:` lines.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum AssistError {
    /// The options are refused (δ̄, the envelope's runs against the
    /// simulator's limits); the message names the flag.
    #[error("{0}")]
    Options(String),
    /// The loop model (the traced law, its linearisation) could not be built.
    #[error("{0}")]
    Model(String),
    /// The envelope, a check run or the synthesis failed.
    #[error("{0}")]
    Run(String),
    /// No gains can track the envelope within the actuator limit (see
    /// [`infeasible`]): the reason, with the input the references need.
    #[error("{0}")]
    Infeasible(String),
    /// The spec could not be rewritten with the synthesised gains.
    #[error("{0}")]
    Rewrite(String),
}

/// One spec under examination: the traced law and the envelope, computed once
/// for the check and the synthesis.
pub struct Assistant<'a> {
    spec: &'a Spec,
    options: AssistOptions,
    model: LoopModel,
    env: EnvelopeStates,
}

/// A share as text: plain for ordinary fractions, exponent form for the
/// linear profile's 10⁻³⁰.
fn share(v: f64) -> String {
    if v >= 1e-3 {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// What the last profile of [`synth::PROFILES`] means, said wherever its gains are chosen.
const LINEAR_NOTE: &str = "Profile 4 is the law's linear part: every ε is about 10³⁰ times its envelope size and Γ about 10⁻³⁰, so the robust and adaptation terms are negligible. θ̂ stays at θ_init, and the bound (57) printed below is vacuous. No profile whose robust and adaptation terms act survived the closed-loop runs: at ρ ≥ 4 those terms grow with the square of the transient's signals and compound step by step. The loop tracks through its g_i alone, which is robust to the parameter errors only as far as the check's margin shows.";

impl<'a> Assistant<'a> {
    /// Trace `spec`'s law and compute its envelope.
    pub fn new(spec: &'a Spec, options: &AssistOptions) -> Result<Self, AssistError> {
        let ts = options.plan.run.sample_time;
        finite_figures(&spec.design, options.delta_bar).map_err(AssistError::Options)?;
        bounded_runs(&options.plan, spec.design.rho()).map_err(AssistError::Options)?;
        let model = LoopModel::new(&spec.design, &spec.basis, ts, spec.u_max)
            .map_err(|e| AssistError::Model(e.to_string()))?
            .with_output_hold(spec.output_hold);
        Ok(Self {
            env: envelope_states(spec, &options.plan, &model)
                .map_err(|e| AssistError::Run(e.to_string()))?,
            model,
            spec,
            options: options.clone(),
        })
    }

    fn heading(&self, s: &mut String) {
        let (_, from) = nominal_theta(self.spec);
        let _ = writeln!(
            s,
            "Sampled-loop check at T_s = {}: the one-sample map linearised (plant of the class with θ from {from}, exact ZOH filters, the law, θ̂ held); stable when every eigenvalue |μ| < 1:",
            bounds::si(self.options.plan.run.sample_time, "s")
        );
    }

    /// Check the spec's own gains.
    pub fn check(&self) -> Result<AssistReport, AssistError> {
        let d = &self.spec.design;
        let mut s = String::new();
        let _ = writeln!(s, "Theorem 1 (A) guarantees (eq. 57):");
        text::bounds(&mut s, d, self.options.delta_bar, self.spec.output_unit());
        let _ = writeln!(s);
        self.heading(&mut s);
        let verdict = check(self.spec, &self.model, &self.options.plan, &self.env)
            .map_err(|e| AssistError::Run(e.to_string()))?;
        text::verdict(&mut s, &verdict, self.spec.u_max);
        Ok(AssistReport { text: s, verdict })
    }

    /// `√(|b_m b̂_m|)` at the nominal θ and θ_init (rad/s): the frequency of
    /// the `z_1`–`z_2` coupling (`ż_1 ∋ b_m z_2`, `ż_2 ∋ −b̂_m z_1`).
    fn coupling(&self) -> f64 {
        let (theta, _) = nominal_theta(self.spec);
        let n = self.spec.design.n();
        (theta[n] * self.spec.design.theta_init()[n]).abs().sqrt()
    }

    /// Synthesise gains; `src` is the spec's text, rewritten with them.
    ///
    /// **The input unit.** The `z_1`–`z_2` coupling oscillates near
    /// `√(b_m b̂_m)` rad/s, a number that is `b_m` in the user's input unit and
    /// that no gain moves. When `√(b_m b̂_m)·T_s` exceeds [`COUPLING_HOPELESS`],
    /// or exceeds [`COUPLING_FAST`] and the synthesis in the user's unit
    /// fails, the synthesis runs on the same plant with its input in a unit
    /// `k` = [`input_scale`] times smaller (`u' = k u`: every `b` entry ÷ k,
    /// `u_max` × k; [`spec_out::rescale_input`]) and writes *that* spec, with
    /// the unit change at its top and in the report: the controller's output
    /// is then `u' = k u`, to be divided by `k` before it reaches the actuator.
    pub fn suggest(&self, src: &str) -> Result<SuggestReport, AssistError> {
        let ts = self.options.plan.run.sample_time;
        let c = self.coupling() * ts;
        if c.is_finite() && c > COUPLING_FAST {
            if c <= COUPLING_HOPELESS {
                let r = self.suggest_as_written(src)?;
                if r.synthesis.passes {
                    return Ok(r);
                }
            }
            return self.suggest_rescaled(src, c);
        }
        self.suggest_as_written(src)
    }

    /// [`Assistant::suggest`] on the spec with its input `k` times smaller.
    fn suggest_rescaled(&self, src: &str, c: f64) -> Result<SuggestReport, AssistError> {
        let k = input_scale(c);
        let d = &self.spec.design;
        let scaled = spec_out::rescale_input(src, d.n(), d.m(), k).map_err(AssistError::Rewrite)?;
        // The gains are replaced: like `arc check --suggest`, accept first
        // guesses whose law overflows in the new unit.
        let options = ParseOptions {
            allow_overflowing_gains: true,
            ..ParseOptions::default()
        };
        let spec = Spec::parse_with(&scaled, options).map_err(|e| {
            AssistError::Rewrite(format!(
                "the spec with its input in a unit {k:e} times smaller: {e}"
            ))
        })?;
        let mut r = Assistant::new(&spec, &self.options)?.suggest_as_written(&scaled)?;
        let note = format!(
            "Input unit: √(b_m b̂_m)·T_s = {c:.3} — the z_1–z_2 coupling, which no gain moves, is too fast for T_s in your input's unit. The synthesis uses the same plant with u in a unit {k:e} times smaller (u' = {k:e}·u: every b entry of theta_min, theta_max, theta_init, rate_max, theta_true and estimator.rate ÷ {k:e}, u_max × {k:e}; √(b_m b̂_m)·T_s = {:.3}), and the written spec is in that unit. Divide the controller's output by {k:e} before it reaches the actuator.\n",
            c / k
        );
        r.text = format!("{note}{}", r.text);
        r.toml = r.toml.map(|t| {
            format!(
                "# INPUT UNIT: u in this spec is {k:e} times your input (u' = {k:e}·u; every b entry ÷ {k:e}, u_max × {k:e}):\n# divide the controller's output by {k:e} before it reaches the actuator ([controller] input_scale records k).\n{t}"
            )
        });
        r.input_scale = k;
        Ok(r)
    }

    /// The synthesis in the spec's own input unit.
    fn suggest_as_written(&self, src: &str) -> Result<SuggestReport, AssistError> {
        let plan = &self.options.plan;
        let ts = plan.run.sample_time;
        if let Some(why) = infeasible(self.spec, plan).map_err(AssistError::Run)? {
            return Err(AssistError::Infeasible(why));
        }
        let syn = synthesise(self.spec, plan, &self.env, &self.model)
            .map_err(|e| AssistError::Run(e.to_string()))?;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Gain synthesis: every gain from the loop bandwidth ω and a share profile; ω down the grid 2^(−k/2)/T_s, the first that passes the check's screen (initial state, perfect tracking) refined, then verified with the closed-loop runs; the next profile if none verifies:"
        );
        for c in &syn.log {
            let _ = writeln!(
                s,
                "  shares {}: ω = {:.4e} 1/s (ω·T_s = {:.4}): {} — radius {}{}",
                c.profile + 1,
                c.omega,
                c.omega * ts,
                c.outcome,
                text::radius(c.radius),
                if c.radius_margin.is_nan() {
                    String::new()
                } else {
                    format!(", with margin {}", text::radius(c.radius_margin))
                }
            );
        }
        let holds = theorem1_condition(&syn.design).all(|r| r.holds());
        let sh = &synth::PROFILES[syn.profile];
        let _ = writeln!(
            s,
            "{}: ω = {:.4e} 1/s, shares {} (g {}, h/4ε1 {}, (∂α/∂y)²/4ε2 {}, adaptation {}); Theorem 1's condition {}",
            if syn.passes { "Chosen" } else { "Closest (does not pass)" },
            syn.omega,
            syn.profile + 1,
            share(sh.g),
            share(sh.h),
            share(sh.e),
            share(sh.c),
            if holds { "holds" } else { "FAILS" }
        );
        let linear = syn.profile + 1 == synth::PROFILES.len();
        if linear {
            let _ = writeln!(s, "{LINEAR_NOTE}");
        }
        let _ = writeln!(s, "Theorem 1 (A) guarantees for the synthesised gains — the price of the bandwidth (eq. 57):");
        text::bounds(
            &mut s,
            &syn.design,
            self.options.delta_bar,
            self.spec.output_unit(),
        );
        self.heading(&mut s);
        text::verdict(&mut s, &syn.verdict, self.spec.u_max);
        let toml = if syn.passes {
            let header = format!(
                "# Gains synthesised by `arc check --sample-time {ts:e} {} --suggest` (loop bandwidth ω = {:.4e} 1/s):\n# [adaptation] gamma, every [[step]]'s gains and [controller] sample_time were rewritten; the rest is as written.\n{}",
                envelope_flags(plan),
                syn.omega,
                if linear {
                    format!("# NOTE: {}\n", LINEAR_NOTE.replace(". ", ".\n# "))
                } else {
                    String::new()
                }
            );
            Some(
                spec_out::rewrite(src, &header, &syn.gamma, &syn.steps, ts)
                    .map_err(|e| AssistError::Rewrite(e.to_string()))?,
            )
        } else {
            let coupling = {
                let (theta, _) = nominal_theta(self.spec);
                let n = self.spec.design.n();
                (theta[n] * self.spec.design.theta_init()[n]).abs().sqrt()
            };
            let _ = writeln!(
                s,
                "No gain set of the recipe passes at T_s = {}; the closest one is written with a warning at its top. {}",
                bounds::si(ts, "s"),
                why_nothing_passes(&syn.log, coupling, ts)
            );
            let header = format!(
                "# WARNING: these gains do NOT pass `arc check --sample-time {ts:e} {}` (largest spectral radius {}):\n# the closest the synthesis found (loop bandwidth ω = {:.4e} 1/s), a starting point only.\n# [adaptation] gamma, every [[step]]'s gains and [controller] sample_time were rewritten; the rest is as written.\n",
                envelope_flags(plan),
                text::radius(syn.verdict.worst_radius()),
                syn.omega
            );
            match spec_out::rewrite(src, &header, &syn.gamma, &syn.steps, ts) {
                Ok(t) => Some(t),
                Err(e) => {
                    let _ = writeln!(s, "The closest set is not written either: {e}");
                    None
                }
            }
        };
        Ok(SuggestReport {
            text: s,
            synthesis: syn,
            toml,
            input_scale: 1.0,
        })
    }
}

/// The `arc check` flags that state `plan`'s envelope, so that a written
/// spec says what it was synthesised for (and the check can be rerun).
fn envelope_flags(plan: &CheckPlan) -> String {
    use crate::sim_cmd::ReferenceChoice;
    let e = &plan.envelope;
    let mut f = match e.reference {
        ReferenceChoice::Sine {
            amplitude,
            frequency,
            fade,
        } => format!("--amplitude {amplitude:e} --frequency {frequency:e} --fade {fade:e}"),
        ReferenceChoice::PointToPoint {
            distance,
            v_max,
            a_max,
            jerk,
            dwell,
        } => format!(
            "--reference p2p --distance {distance:e} --v-max {v_max:e} --a-max {a_max:e} --jerk {jerk:e} --dwell {dwell:e}"
        ),
    };
    match e.step {
        Some(st) => f += &format!(" --step {:e} --step-time {:e}", st.size, st.rise),
        None => f += " --step 0",
    }
    f += &format!(" --duration {:e}", e.duration);
    f
}

/// What the search's log says about why no candidate passed: the `z_1`–`z_2`
/// coupling beyond the sample rate (then the input unit that would bring it
/// within), candidates that pass the screen and then diverge in their runs
/// (the signal-dependent terms compounding), or nothing passing a screen.
fn why_nothing_passes(log: &[synth::Screened], coupling: f64, ts: f64) -> String {
    if coupling * ts > 0.3 {
        let k = (coupling * ts / 0.1).ceil();
        return format!(
            "The loop's fastest coupling is the z_1–z_2 oscillation near √(b_m b̂_m) = {coupling:.4e} rad/s (√(b_m b̂_m)·T_s = {:.2}): damping it needs rates of that order, which T_s cannot carry. Its frequency is the number b_m in your input's unit: express u in a unit {k} times smaller (u' = {k}·u: divide every b entry of theta_min, theta_max, theta_init and theta_true by {k}, multiply u_max by {k}, and divide the controller's output by {k} before applying it), or sample faster.",
            coupling * ts
        );
    }
    let screened = log.iter().filter(|c| c.outcome == "screen: pass").count();
    let verified = log
        .iter()
        .filter(|c| c.outcome.starts_with("verify"))
        .count();
    let diverged = log
        .iter()
        .filter(|c| c.outcome.starts_with("verify") && c.outcome.contains("diverged"))
        .count();
    if verified > 0 && diverged == verified {
        format!(
            "{screened} candidates passed the screen (rest and perfect tracking), and every one of the {verified} verified diverged in its closed-loop runs: the signals of a real start (filters at rest, θ̂ ≠ θ, the reference fading in) are larger than the envelope's, and the robust and adaptation terms, which grow with their square, compound step by step (typical at ρ ≥ 4; the κ_i lines of the closest set show which step grows). Try a slower reference or a smaller --step, slower observer poles, or robust = \"bounded\"; see the tuning guide's Limits."
        )
    } else if screened == 0 {
        "No candidate passed even the screen at rest and along perfect tracking: the scans of the closest set name the unstable mode; a mode alternating sample to sample means a rate beyond the sample rate (sample faster), an oscillation near √(b_m b̂_m) the z_1–z_2 coupling.".to_string()
    } else {
        "The candidates that passed the screen failed their closed-loop runs; the closest set's scans say where.".to_string()
    }
}

/// Why no gain set can track the envelope within the actuator limit, if so:
/// the input that keeps the plant with its nominal θ exactly on some
/// reference ([`envelope::ideal_input_max`], the plant's inverse) exceeds
/// `u_max`. That input does not depend on the gains, so no synthesis can
/// change it; saying so up front spares a scan that could only fail for a
/// reason it would not name. Only for the structures whose inverse is a
/// closed form (`m = 0`, `D(s) = d_0`); `None` otherwise.
pub fn infeasible(spec: &Spec, plan: &CheckPlan) -> Result<Option<String>, String> {
    let over = beyond_the_limit(spec, plan)?;
    if over.is_empty() {
        return Ok(None);
    }
    let limit = spec.u_max.unwrap_or(f64::INFINITY);
    let runs: Vec<String> = over
        .iter()
        .map(|(name, u)| format!("{name} needs |u| up to {u:.4e}"))
        .collect();
    Ok(Some(format!(
        "the reference envelope cannot be tracked within u_max = {limit:e}: the plant with its nominal θ, held exactly on the reference, needs more ({}) — no gains change the input a reference needs. Lower the reference (--amplitude, --frequency; --step H for a smaller step or --step-time S for a slower one, --step 0 for none) or raise [controller] u_max",
        runs.join("; ")
    )))
}

/// The envelope's runs (by name) whose ideal input
/// ([`envelope::ideal_input_max`]) exceeds `u_max`, with that input; empty
/// without a limit or without a closed-form inverse ([`infeasible`]).
pub fn beyond_the_limit(spec: &Spec, plan: &CheckPlan) -> Result<Vec<(String, f64)>, String> {
    let Some(limit) = spec.u_max else {
        return Ok(Vec::new());
    };
    let (theta, _) = nominal_theta(spec);
    let ts = plan.run.sample_time;
    let mut over = Vec::new();
    for run in plan.envelope.runs(spec.design.rho())? {
        if let Some(u) = envelope::ideal_input_max(spec, &run, ts, &theta) {
            if u > limit {
                over.push((run.name, u));
            }
        }
    }
    Ok(over)
}

/// Check `spec`'s gains (a one-shot [`Assistant`]).
pub fn report(spec: &Spec, o: &AssistOptions) -> Result<AssistReport, AssistError> {
    Assistant::new(spec, o)?.check()
}
