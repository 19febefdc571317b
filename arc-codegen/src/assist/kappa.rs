//! The sampled-loop check: the total coefficient κ_i of `z_i` in `α_i`, term by
//! term, along a nominal closed-loop run.
//!
//! From the canonical stages (DESIGN.md §1):
//!
//! ```text
//! step 1:  α_1 = α_1a − κ_1 z_1,  κ_1 = (k_1s + h_1/(4ε_11) + 1/(4ε_12)) / b_min,
//!          k_1s = g_1 + ‖C_φ1 Γ φ_1‖²
//! step i:  α_i = α_ia − κ_i z_i,  κ_i = k_is + h_i/(4ε_i1) + (∂α_(i−1)/∂y)²/(4ε_i2),
//!          k_is = g_i + ‖(∂α_(i−1)/∂θ̂) C_θi‖² + ‖C_φi Γ φ_i‖²,   h_i = ‖θ_M‖² ‖φ_i‖²
//! ```
//!
//! (norms over the uncertain parameters). With `v_m,2 ≈ α_1`, `ż_1` contains
//! `b_m α_1 ∋ −b_m κ_1 z_1`: the rate of the `z_1` loop is `b_m κ_1 ≥ b_min κ_1`,
//! which is why step 1 is judged by `b_min κ_1 T_s` (the bracket times `T_s`)
//! and step `i ≥ 2` by `κ_i T_s` (`ż_i ∋ −κ_i z_i` directly). A forward-Euler
//! view of the hold: a rate `r` sampled at `T_s` is lost once `r T_s` is well
//! above 1 (ERRATA.md rule of thumb: keep both ≲ 1).
//!
//! **No second controller.** The terms are recomputed on `f64` from what the
//! law already exposes: `φ_i` (the law's output), `∂α_(i−1)/∂y` and
//! `∂α_(i−1)/∂θ̂` ([`arc_core::stage::stage_jet`], the recursion's own
//! derivatives) and the gains. `g_i + ‖C_θ‖² + ‖C_φΓφ‖²` is compared with
//! the law's `k_is` ([`Terms::k_s_mismatch`]) so a drift between this
//! decomposition and the recursion shows.
//!
//! **The nominal run.** The spec's controller against the plant of the class
//! with θ_true (`[simulation] theta_true`, else θ_init), the chosen reference,
//! the spec's `u_max`, no encoder quantisation (unless asked); κ at every
//! sample.

use arc_core::sim::{simulate, ClassPlant, ControlSample, SampledController, SimConfig};
use arc_core::stage::{stage_jet, StageInput};
use arc_core::{Basis, Controller, Design, LawOutput, StateError};

use crate::sim_cmd::{build_reference, ReferenceChoice};
use crate::spec::{BasisExprs, Spec};

/// Names of the terms of κ_i.
pub const TERM_NAMES: [&str; 5] = [
    "g_i",
    "‖C_φΓφ‖²",
    "h_i/4ε_i1",
    "(∂α/∂y)²/4ε_i2",
    "‖(∂α/∂θ̂)C_θ‖²",
];

/// The terms of κ_i at one sample, in the order of [`TERM_NAMES`] (for step 1
/// the fourth is the constant `1/(4ε_12)` and the fifth is 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Terms {
    /// The five terms (1/s; step 1 before the division by b_min).
    pub parts: [f64; 5],
    /// The checked quantity: `b_min κ_1 T_s` (step 1) or `κ_i T_s`.
    pub kts: f64,
    /// `|g + ‖C_φΓφ‖² + ‖C_θ‖² − k_is| / max(1, k_is)` against the law's `k_is`.
    pub k_s_mismatch: f64,
}

impl Terms {
    /// The index of the largest term.
    pub fn dominant(&self) -> usize {
        (0..5)
            .max_by(|&a, &b| self.parts[a].total_cmp(&self.parts[b]))
            .unwrap_or(0)
    }
}

/// The terms of every κ_i (i = 1..ρ) at stage input `x` where the law gave `law`.
pub fn terms_at<B: Basis>(
    design: &Design,
    basis: &B,
    x: &StageInput<f64>,
    law: &LawOutput,
    sample_time: f64,
) -> Vec<Terms> {
    let tuning = design.tuning();
    let unc = design.uncertain();
    (1..=design.rho())
        .map(|i| {
            let step = design.step(i);
            let st = &tuning.steps[i - 1];
            let phi = &law.phi[i - 1];
            let cphi: f64 = unc
                .iter()
                .map(|&r| (st.c_phi_gamma[r] * phi[r]).powi(2))
                .sum();
            let h = tuning.theta_m_sq * unc.iter().map(|&r| phi[r] * phi[r]).sum::<f64>();
            let (dy, ctheta) = if i == 1 {
                (1.0 / (4.0 * step.eps2), 0.0)
            } else {
                let jet = stage_jet(design, basis, i - 1, x);
                let ct: f64 = unc
                    .iter()
                    .map(|&r| (jet.d_theta[r] * step.c_theta[r]).powi(2))
                    .sum();
                (jet.d_y * jet.d_y / (4.0 * step.eps2), ct)
            };
            let parts = [step.g, cphi, h / (4.0 * step.eps1), dy, ctheta];
            let k_s = law.k_s[i - 1];
            let k_s_mismatch = (step.g + cphi + ctheta - k_s).abs() / k_s.abs().max(1.0);
            Terms {
                parts,
                kts: parts.iter().sum::<f64>() * sample_time,
                k_s_mismatch,
            }
        })
        .collect()
}

/// The most samples of a nominal run (each keeps its κ terms).
pub const MAX_NOMINAL_SAMPLES: usize = 1_000_000;

/// What the nominal run needs.
#[derive(Clone, Debug, PartialEq)]
pub struct NominalRun {
    /// The reference.
    pub reference: ReferenceChoice,
    /// Duration (s).
    pub duration: f64,
    /// Sample time (s).
    pub sample_time: f64,
    /// Sensor quantum (0 = exact).
    pub quantum: f64,
    /// RK4 sub-steps per sample.
    pub substeps: usize,
}

/// Per step: the statistics of `κ_i T_s` over the run.
#[derive(Clone, Debug, PartialEq)]
pub struct StepStats {
    /// Step (1-based).
    pub step: usize,
    /// The maximum of the checked quantity.
    pub max: f64,
    /// Its 99th percentile.
    pub p99: f64,
    /// Its median.
    pub median: f64,
    /// Time of the maximum (s).
    pub t_max: f64,
    /// The terms at the maximum.
    pub at_max: Terms,
    /// The largest `k_is` mismatch seen.
    pub k_s_mismatch: f64,
}

impl StepStats {
    /// Whether the step passes (`max ≤ 1`).
    pub fn passes(&self) -> bool {
        self.max <= 1.0
    }
}

/// The result of the nominal run.
#[derive(Clone, Debug, PartialEq)]
pub struct KappaReport {
    /// Per step.
    pub steps: Vec<StepStats>,
    /// The fraction of samples at the actuator limit.
    pub saturated_fraction: f64,
    /// max |z_1| over the run (true output).
    pub max_abs_e: f64,
    /// The θ used as truth, and where it came from.
    pub theta_true: (Vec<f64>, &'static str),
    /// Samples.
    pub samples: usize,
}

impl KappaReport {
    /// Whether every step passes.
    pub fn passes(&self) -> bool {
        self.steps.iter().all(StepStats::passes)
    }
}

/// The controller, recording the κ terms of every sample.
struct Recording<'a> {
    ctl: Controller<BasisExprs>,
    basis: &'a BasisExprs,
    out: Vec<(f64, Vec<Terms>)>,
    saturated: usize,
}

impl SampledController for Recording<'_> {
    fn sample(&mut self, t: f64, y: f64, yr: &[f64]) -> Result<ControlSample, StateError> {
        let x = self.ctl.stage_input(t, y, yr)?;
        let s = self.ctl.step(t, y, yr)?;
        let ts = self.ctl.zoh().sample_time();
        let terms = terms_at(self.ctl.design(), self.basis, &x, &s.law, ts);
        self.out.push((t, terms));
        self.saturated += usize::from(s.saturated);
        Ok(ControlSample {
            u: s.u,
            saturated: s.saturated,
        })
    }
    fn theta_hat(&self) -> &[f64] {
        self.ctl.theta_hat()
    }
}

/// Run `design` (with `spec`'s basis, `u_max` and θ_true) on `run` and collect κ.
pub fn nominal(spec: &Spec, design: &Design, run: &NominalRun) -> Result<KappaReport, String> {
    let (theta, from) = match &spec.theta_true {
        Some(t) => (t.clone(), "[simulation] theta_true"),
        None => (
            design.theta_init().to_vec(),
            "theta_init (no [simulation] theta_true)",
        ),
    };
    let rho = design.rho();
    let cfg = SimConfig {
        duration: run.duration,
        sample_time: run.sample_time,
        substeps: run.substeps,
        quantum: run.quantum,
        rho,
        record_every: 1,
    };
    // The κ terms of every sample are kept (for the percentiles): bounded.
    let planned = cfg.samples().map_err(|e| format!("nominal run: {e}"))?;
    if planned > MAX_NOMINAL_SAMPLES {
        return Err(format!(
            "nominal run: {planned} samples (--duration {} s at T_s = {} s), at most {MAX_NOMINAL_SAMPLES}: shorten --duration",
            run.duration, run.sample_time
        ));
    }
    let ctl = Controller::new(*design, spec.basis.clone(), run.sample_time, spec.u_max)
        .map_err(|e| e.to_string())?;
    let mut rec = Recording {
        ctl,
        basis: &spec.basis,
        out: Vec::new(),
        saturated: 0,
    };
    let reference = build_reference(&run.reference, rho)?;
    let mut plant = ClassPlant::new(design, &theta, spec.basis.clone())
        .with_reference(build_reference(&run.reference, rho)?);
    let trace = simulate(&mut rec, &mut plant, reference.as_ref(), &cfg)
        .map_err(|e| format!("nominal run: {e}"))?;
    if rec.out.is_empty() {
        return Err("nominal run: no samples (duration shorter than one sample)".into());
    }
    let samples = rec.out.len();
    let steps = (0..rho)
        .map(|i| {
            let mut v: Vec<f64> = rec.out.iter().map(|(_, t)| t[i].kts).collect();
            let (kmax, (t_max, at)) = rec
                .out
                .iter()
                .map(|(t, terms)| (terms[i].kts, (*t, terms[i])))
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .expect("at least one sample");
            let mism = rec
                .out
                .iter()
                .map(|(_, t)| t[i].k_s_mismatch)
                .fold(0.0, f64::max);
            v.sort_by(f64::total_cmp);
            let pct = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
            StepStats {
                step: i + 1,
                max: kmax,
                p99: pct(0.99),
                median: pct(0.5),
                t_max,
                at_max: at,
                k_s_mismatch: mism,
            }
        })
        .collect();
    Ok(KappaReport {
        steps,
        saturated_fraction: rec.saturated as f64 / samples as f64,
        max_abs_e: trace.e.iter().fold(0.0, |a, e| a.max(e.abs())),
        theta_true: (theta, from),
        samples,
    })
}
