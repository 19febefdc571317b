//! `arc identify SPEC DATA.csv`: θ̂(0) and bounds from a recorded run.
//!
//! The K-filter parametrisation in first components (docs/design/conventions.md filters,
//! [`arc_core::stage::output_regressor`]):
//!
//! ```text
//! y(t) = ξ_n,1(t) + θᵀ ω⁽¹⁾(t) + ε_1(t)
//! ```
//!
//! is linear in θ and takes no derivative of `y`; `ε_1` is the observer error,
//! which decays like the observer poles from the filters' zero start
//! (the first [`IdentifyOptions::skip`] seconds are dropped) and otherwise
//! carries the unmodelled part (friction, quantisation). Running the recorded
//! `(t, u, y)` through the controller's own filters ([`regress`]) and solving
//! the tall system by QR ([`lstsq`]) gives θ̂ with a covariance; known
//! parameters (θ_min = θ_max) are moved to the left-hand side.
//!
//! Suggested bounds, per uncertain parameter: `θ̂_j ± w_j` with
//! `w_j = max(k σ_j, margin·|θ̂_j|, margin·max_(r in j's group) |θ̂_r|)`
//! (groups: the `a`'s, the `b`'s, the `c`'s; the last term keeps a small member
//! of a group, such as a weak harmonic, from getting a uselessly narrow range),
//! and `θ_min` of `b_m` kept at ≥ θ̂_bm/2 > 0 (Theorem 1 needs `b_min > 0`).

pub mod data;
pub mod lstsq;
pub mod regress;

use std::fmt::{self, Write};

use arc_core::filter::Zoh;
use arc_core::theta::param_name;

use crate::check::fmt_num;
use arc_codegen::spec::Spec;
use data::{Data, DataError};
use lstsq::LstsqError;
pub use regress::Hold;

/// The most sub-steps per sample of [`Hold::Linear`].
pub const MAX_HOLD_SUBSTEPS: usize = 1000;

/// The most filter sub-steps one identification may take (rows × sub-steps).
pub const MAX_FILTER_STEPS: u64 = 1_000_000_000;

/// Options of [`identify`].
#[derive(Clone, Debug, PartialEq)]
pub struct IdentifyOptions {
    /// Seconds dropped at the start while `ε_1` decays; `None` = 10 time
    /// constants of the observer, `10 / k_n^(1/n)`.
    pub skip: Option<f64>,
    /// How `y` is held in the η and ψ filters.
    pub hold: Hold,
    /// `k` of the bounds (standard deviations).
    pub sigmas: f64,
    /// The relative margin of the bounds.
    pub margin: f64,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            skip: None,
            hold: Hold::Linear { substeps: 4 },
            sigmas: 5.0,
            margin: 0.25,
        }
    }
}

/// Why identification failed.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum IdentifyError {
    /// The data file.
    Data(DataError),
    /// The data's sample time does not give valid filters.
    SampleTime(String),
    /// A parameter is not excited by the data.
    Unexcited {
        /// Its name (`-a1`, `b0`, `c3`, …).
        param: String,
        /// Its θ index.
        index: usize,
        /// `|R_jj|` of the scaled problem.
        independence: f64,
    },
    /// The identified `b_m` is not positive.
    InputGainSign {
        /// The estimate.
        value: f64,
    },
    /// Non-finite numbers appeared.
    NonFinite,
    /// Bad options.
    Options(String),
}

impl fmt::Display for IdentifyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IdentifyError::Data(e) => write!(f, "{e}"),
            IdentifyError::SampleTime(e) => write!(f, "sample time of the data: {e}"),
            IdentifyError::Unexcited {
                param,
                index,
                independence,
            } => write!(
                f,
                "θ[{index}] {param} is not excited by the data (its regressor is a combination of \
                 the others, |R_jj| = {independence:.1e}): record a richer excitation \
                 (chirp or PRBS, a longer stroke for position-dependent terms) or make it known \
                 (theta_min = theta_max)"
            ),
            IdentifyError::InputGainSign { value } => write!(
                f,
                "identified b_m = {value:e} ≤ 0: check the sign of u, or the excitation"
            ),
            IdentifyError::NonFinite => write!(f, "non-finite numbers in the regression"),
            IdentifyError::Options(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for IdentifyError {}

impl From<DataError> for IdentifyError {
    fn from(e: DataError) -> Self {
        IdentifyError::Data(e)
    }
}

/// The result of [`identify`].
#[derive(Clone, Debug, PartialEq)]
pub struct Identification {
    /// θ̂ (dim θ; known parameters at their value).
    pub theta: Vec<f64>,
    /// Standard deviations (dim θ; 0 on known parameters).
    pub std: Vec<f64>,
    /// The uncertain parameters, in the order of [`Identification::cov`].
    pub uncertain: Vec<usize>,
    /// Covariance over the uncertain parameters (row-major).
    pub cov: Vec<f64>,
    /// Suggested `θ_min`.
    pub theta_min: Vec<f64>,
    /// Suggested `θ_max`.
    pub theta_max: Vec<f64>,
    /// Rows used.
    pub rows: usize,
    /// Sample time of the data (s).
    pub sample_time: f64,
    /// Seconds skipped.
    pub skipped: f64,
    /// RMS of the residual `y − ŷ` (output units).
    pub residual_rms: f64,
    /// `|R_jj|` per uncertain parameter (1 = independent of the others).
    pub independence: Vec<f64>,
}

/// Identify θ of `spec`'s plant from `data`.
pub fn identify(
    spec: &Spec,
    data: &Data,
    o: &IdentifyOptions,
) -> Result<Identification, IdentifyError> {
    if !(o.sigmas.is_finite() && o.sigmas >= 0.0 && o.margin.is_finite() && o.margin >= 0.0) {
        return Err(IdentifyError::Options(format!(
            "--sigmas {} and --margin {} must be finite and ≥ 0",
            o.sigmas, o.margin
        )));
    }
    if let Some((j, k)) = spec.basis.first_reference_use() {
        // The recording holds t, u, y only: a q that reads the reference
        // cannot be filtered from it.
        return Err(IdentifyError::Options(format!(
            "plant.basis[{j}] reads the reference ({}): the recorded data has no y_r column, \
             so identification cannot evaluate it; identify with a copy of the spec whose basis \
             depends on y and t only, then add the reference terms back",
            if k == 0 {
                "yr".to_string()
            } else {
                format!("yr{k}")
            }
        )));
    }
    let m = o.hold.substeps();
    if m > MAX_HOLD_SUBSTEPS {
        return Err(IdentifyError::Options(format!(
            "--hold linear:{m}: at most {MAX_HOLD_SUBSTEPS} sub-steps per sample"
        )));
    }
    if data.len() as u64 * m as u64 > MAX_FILTER_STEPS {
        return Err(IdentifyError::Options(format!(
            "--hold linear:{m} on {} rows is {} filter steps, more than {MAX_FILTER_STEPS}: use fewer sub-steps",
            data.len(),
            data.len() as u64 * m as u64
        )));
    }
    let d = &spec.design;
    let (n, dim) = (d.n(), d.dim_theta());
    let unc = d.uncertain().to_vec();
    let needed = 2 * unc.len() + 2;
    let ts = data.sample_time().ok_or(DataError::TooFewRows {
        rows: data.len(),
        needed,
    })?;
    let zoh = Zoh::new(d, ts / o.hold.substeps() as f64)
        .map_err(|e| IdentifyError::SampleTime(e.to_string()))?;
    let skip = match o.skip {
        Some(s) if s.is_finite() && s >= 0.0 => s,
        Some(s) => return Err(IdentifyError::Options(format!("--skip {s} must be ≥ 0"))),
        None => 10.0 / d.k()[n - 1].powf(1.0 / n as f64),
    };
    let first = ((skip / ts).ceil() as usize).min(data.len());
    let rows = data.len() - first;
    if rows < needed {
        return Err(DataError::TooFewRows { rows, needed }.into());
    }
    let reg = regress::build(d, &spec.basis, &zoh, data, first, o.hold);
    let sol = lstsq::solve(reg.matrix).map_err(|e| match e {
        LstsqError::RankDeficient {
            column,
            independence,
        } => {
            let index = reg.columns[column];
            IdentifyError::Unexcited {
                param: param_name(n, d.m(), index).to_string(),
                index,
                independence,
            }
        }
        LstsqError::TooFewRows => DataError::TooFewRows { rows, needed }.into(),
        LstsqError::NonFinite => IdentifyError::NonFinite,
    })?;
    let mut theta = d.theta_min().to_vec();
    let mut std = vec![0.0; dim];
    let p = unc.len();
    for (c, &j) in unc.iter().enumerate() {
        theta[j] = sol.x[c];
        std[j] = sol.cov[c * p + c].sqrt();
    }
    if theta[n] <= 0.0 {
        return Err(IdentifyError::InputGainSign { value: theta[n] });
    }
    let group = |j: usize| {
        if j < n {
            0
        } else if j <= n + d.m() {
            1
        } else {
            2
        }
    };
    let (mut theta_min, mut theta_max) = (theta.clone(), theta.clone());
    for &j in &unc {
        let scale = unc
            .iter()
            .filter(|&&r| group(r) == group(j))
            .map(|&r| theta[r].abs())
            .fold(0.0, f64::max);
        let w = (o.sigmas * std[j])
            .max(o.margin * theta[j].abs())
            .max(o.margin * scale);
        theta_min[j] = theta[j] - w;
        theta_max[j] = theta[j] + w;
        if !(theta_min[j].is_finite() && theta_max[j].is_finite()) {
            let which = if (o.sigmas * std[j]).is_finite() {
                format!("--margin {}", fmt_num(o.margin))
            } else {
                format!("--sigmas {}", fmt_num(o.sigmas))
            };
            return Err(IdentifyError::Options(format!(
                "{which} makes the suggested range of θ[{j}] {} = {:e} ± {w:e} not finite: choose a smaller one",
                param_name(n, d.m(), j),
                theta[j]
            )));
        }
    }
    theta_min[n] = theta_min[n].max(0.5 * theta[n]);
    Ok(Identification {
        theta,
        std,
        uncertain: unc,
        cov: sol.cov,
        theta_min,
        theta_max,
        rows,
        sample_time: ts,
        skipped: first as f64 * ts,
        residual_rms: sol.residual_rms,
        independence: sol.independence,
    })
}

fn list(v: &[f64]) -> String {
    // Shortest round-trip form: pasting the fragment reproduces θ̂ exactly.
    let items: Vec<String> = v.iter().map(|x| format!("{x:e}")).collect();
    format!("[{}]", items.join(", "))
}

/// The suggestion as a TOML fragment for the spec's `[adaptation]` table.
pub fn toml_fragment(spec: &Spec, id: &Identification) -> String {
    let d = &spec.design;
    let names: Vec<String> = (0..d.dim_theta())
        .map(|j| param_name(d.n(), d.m(), j).to_string())
        .collect();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# arc identify: θ̂ from {} rows at T_s = {:e} s",
        id.rows, id.sample_time
    );
    let _ = writeln!(s, "# order: {}", names.join(", "));
    let _ = writeln!(s, "[adaptation]");
    let _ = writeln!(s, "theta_min  = {}", list(&id.theta_min));
    let _ = writeln!(s, "theta_max  = {}", list(&id.theta_max));
    let _ = writeln!(s, "theta_init = {}", list(&id.theta));
    s
}

/// A table of the estimates, then the TOML fragment.
pub fn report_text(spec: &Spec, id: &Identification) -> String {
    let d = &spec.design;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Identification: {} rows at T_s = {:e} s (first {:.4} s skipped), residual RMS {:.3e}",
        id.rows, id.sample_time, id.skipped, id.residual_rms
    );
    let _ = writeln!(
        s,
        "  idx  name   kind          estimate          σ       |R_jj|   suggested range"
    );
    for j in 0..d.dim_theta() {
        let name = param_name(d.n(), d.m(), j).to_string();
        match id.uncertain.iter().position(|&r| r == j) {
            Some(c) => {
                let _ = writeln!(
                    s,
                    "  {j:>3}  {name:<5}  uncertain  {:>12.6e}  {:>9.2e}  {:>8.2e}   [{:.4e}, {:.4e}]",
                    id.theta[j], id.std[j], id.independence[c], id.theta_min[j], id.theta_max[j]
                );
            }
            None => {
                let _ = writeln!(s, "  {j:>3}  {name:<5}  known      {:>12.6e}", id.theta[j]);
            }
        }
    }
    let _ = writeln!(
        s,
        "  (σ from the residuals, assuming them white: a lower bound on the spread)\n"
    );
    s.push_str(&toml_fragment(spec, id));
    s
}
