//! The spec file's TOML schema (docs/guide/spec.md), deserialised with spans so that
//! every later error can point at its line and column.

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SpecFile {
    pub plant: Spanned<PlantTable>,
    #[serde(default)]
    pub constants: BTreeMap<Spanned<String>, Spanned<f64>>,
    pub observer: Spanned<ObserverTable>,
    pub adaptation: Spanned<AdaptationTable>,
    pub step: Spanned<Vec<Spanned<StepTable>>>,
    #[serde(default)]
    pub controller: Option<Spanned<ControllerTable>>,
    #[serde(default)]
    pub simulation: Option<Spanned<SimulationTable>>,
    #[serde(default)]
    pub estimator: Option<Spanned<EstimatorTable>>,
}

/// `[estimator]` (optional): the indirect least-squares estimate beside the
/// direct adaptation (`arc_core::estimator`), run by the runtime controller.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct EstimatorTable {
    /// T_f (s), or omitted for no forgetting.
    pub forgetting_time: Option<Spanned<f64>>,
    pub p0: Spanned<f64>,
    pub p_max: Spanned<f64>,
    /// dim θ entries, units of θ per second.
    pub rate: Spanned<Vec<f64>>,
    /// dim θ entries, 1/s.
    pub pull: Spanned<Vec<f64>>,
}

/// `[simulation]` (optional): the true plant for `arc sim`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SimulationTable {
    /// The true θ (dim θ entries, same layout).
    pub theta_true: Option<Spanned<Vec<f64>>>,
}

/// `[plant]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PlantTable {
    pub n: Spanned<usize>,
    pub m: Spanned<usize>,
    pub d: Spanned<Vec<f64>>,
    #[serde(default)]
    pub basis: Option<Spanned<Vec<Spanned<String>>>>,
    /// The unit of the output `y` (free text, e.g. `"m"`, `"rad"`).
    #[serde(default)]
    pub output_unit: Option<Spanned<String>>,
}

/// One observer pole: a real number or `[re, im]`.
#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(untagged)]
pub(crate) enum PoleEntry {
    Real(f64),
    Complex([f64; 2]),
}

/// `[observer]`: exactly one of `poles` and `k`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ObserverTable {
    pub poles: Option<Spanned<Vec<PoleEntry>>>,
    pub k: Option<Spanned<Vec<f64>>>,
}

/// `[adaptation]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct AdaptationTable {
    pub theta_min: Spanned<Vec<f64>>,
    pub theta_max: Spanned<Vec<f64>>,
    pub theta_init: Spanned<Vec<f64>>,
    pub gamma: Spanned<Vec<f64>>,
    /// The adaptation rate limit θ̇_M (bounded robust terms only).
    #[serde(default)]
    pub rate_max: Option<Spanned<Vec<f64>>>,
}

/// One `[[step]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct StepTable {
    pub g: Spanned<f64>,
    pub eps1: Spanned<f64>,
    pub eps2: Spanned<f64>,
    /// Required by the canonical robust terms, refused by the bounded ones.
    #[serde(default)]
    pub c_phi: Option<Spanned<Vec<f64>>>,
    #[serde(default)]
    pub c_theta: Option<Spanned<Vec<f64>>>,
}

/// `[controller]` (optional): sampled-loop settings.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ControllerTable {
    /// Sample time T_s in seconds.
    pub sample_time: Option<Spanned<f64>>,
    /// Actuator limit |u| ≤ u_max.
    pub u_max: Option<Spanned<f64>>,
    /// `"canonical"` (default) or `"bounded"` robust terms.
    pub robust: Option<Spanned<String>>,
    /// δ̄, the bound of |Δ̄_1| (required by the bounded terms).
    pub delta_bar: Option<Spanned<f64>>,
    /// The reference governor's bandwidth (rad/s): saturation recovery.
    pub governor: Option<Spanned<f64>>,
    /// `k` of the spec's input unit `u' = k u` (informational).
    pub input_scale: Option<Spanned<f64>>,
    /// How the filters see `y` between samples: `"step"` (default) or `"ramp"`.
    pub output_hold: Option<Spanned<String>>,
}
