//! `arc eval`: the JSON state format and the JSON output (DESIGN.md §3).
//!
//! Input: one JSON object, or JSON Lines (one object per line):
//! `{"t", "y", "eta": [n], "lambda": [n], "psi": [[n] × p], "theta_hat": [dim θ],
//! "yr": [y_r, ẏ_r, …, y_r^(ρ)]}`. Output, one line per input:
//! `{"u", "z": [ρ], "alpha": [ρ], "phi": [[dim θ] × ρ], "k_s": [ρ], "tau": [dim θ],
//! "theta_hat_dot": [dim θ]}`, numbers in shortest round-trip form (full f64
//! precision).

use serde::{Deserialize, Serialize};

use arc_core::law::{evaluate, LawOutput};
use arc_core::stage::StageInput;
use arc_core::StateError;

use crate::spec::Spec;

/// One state as read from JSON.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StateJson {
    /// Time (s).
    pub t: f64,
    /// Measured output.
    pub y: f64,
    /// η (n).
    pub eta: Vec<f64>,
    /// λ (n).
    pub lambda: Vec<f64>,
    /// ψ_1..ψ_p, each n.
    #[serde(default)]
    pub psi: Vec<Vec<f64>>,
    /// θ̂ (dim θ).
    pub theta_hat: Vec<f64>,
    /// `[y_r, …, y_r^(ρ)]`.
    pub yr: Vec<f64>,
}

/// The law's outputs as written to JSON.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
pub struct OutputJson {
    /// Control u.
    pub u: f64,
    /// z_1..z_ρ.
    pub z: Vec<f64>,
    /// α_1..α_ρ.
    pub alpha: Vec<f64>,
    /// φ_1..φ_ρ.
    pub phi: Vec<Vec<f64>>,
    /// k_1s..k_ρs.
    pub k_s: Vec<f64>,
    /// τ.
    pub tau: Vec<f64>,
    /// Proj(Γτ).
    pub theta_hat_dot: Vec<f64>,
}

/// Why a state could not be evaluated.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// The state is not valid JSON of the expected shape.
    #[error("state {index} (line {line}, column {column}): {message}")]
    Json {
        /// 1-based position in the input.
        index: usize,
        /// Line in the input.
        line: usize,
        /// Column in the input.
        column: usize,
        /// serde_json's message.
        message: String,
    },
    /// The state does not fit the spec, or the law failed.
    #[error("state {index}: {source}")]
    State {
        /// 1-based position in the input.
        index: usize,
        /// What is wrong.
        source: StateError,
    },
    /// θ̂ of a known parameter differs from its fixed value.
    #[error("state {index}: theta_hat[{param}] = {value}, but θ[{param}] is known (θ_min = θ_max = {known}); give the known value")]
    KnownMismatch {
        /// 1-based position in the input.
        index: usize,
        /// Parameter index.
        param: usize,
        /// Given value.
        value: f64,
        /// The known value.
        known: f64,
    },
}

fn length(field: &'static str, v: &[f64], expected: usize) -> Result<(), StateError> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(StateError::Length {
            field,
            expected,
            found: v.len(),
        })
    }
}

/// Convert a JSON state to a stage input, checking every dimension.
pub fn stage_input(spec: &Spec, s: &StateJson) -> Result<StageInput<f64>, StateError> {
    let d = &spec.design;
    let (n, p) = (d.n(), d.p());
    length("eta", &s.eta, n)?;
    length("lambda", &s.lambda, n)?;
    if s.psi.len() != p {
        return Err(StateError::Length {
            field: "psi",
            expected: p,
            found: s.psi.len(),
        });
    }
    for row in &s.psi {
        length("psi[j]", row, n)?;
    }
    length("theta_hat", &s.theta_hat, d.dim_theta())?;
    length("yr", &s.yr, d.rho() + 1)?;
    let mut x = StageInput::zeros();
    x.t = s.t;
    x.y = s.y;
    x.eta[..n].copy_from_slice(&s.eta);
    x.lambda[..n].copy_from_slice(&s.lambda);
    for (j, row) in s.psi.iter().enumerate() {
        x.psi[j * n..(j + 1) * n].copy_from_slice(row);
    }
    x.theta[..d.dim_theta()].copy_from_slice(&s.theta_hat);
    x.yr[..=d.rho()].copy_from_slice(&s.yr);
    Ok(x)
}

/// The JSON form of a law output.
pub fn output_json(spec: &Spec, out: &LawOutput) -> OutputJson {
    let (rho, dim) = (spec.design.rho(), spec.design.dim_theta());
    OutputJson {
        u: out.u,
        z: out.z[..rho].to_vec(),
        alpha: out.alpha[..rho].to_vec(),
        phi: out.phi[..rho].iter().map(|p| p[..dim].to_vec()).collect(),
        k_s: out.k_s[..rho].to_vec(),
        tau: out.tau[..dim].to_vec(),
        theta_hat_dot: out.theta_hat_dot[..dim].to_vec(),
    }
}

/// Evaluate one parsed state (1-based `index` for messages).
pub fn eval_state(spec: &Spec, s: &StateJson, index: usize) -> Result<OutputJson, EvalError> {
    let d = &spec.design;
    let x = stage_input(spec, s).map_err(|source| EvalError::State { index, source })?;
    for j in 0..d.dim_theta() {
        if d.kind(j) == arc_core::theta::ParamKind::Known && s.theta_hat[j] != d.theta_min()[j] {
            return Err(EvalError::KnownMismatch {
                index,
                param: j,
                value: s.theta_hat[j],
                known: d.theta_min()[j],
            });
        }
    }
    let out = evaluate(d, &spec.basis, &x).map_err(|source| EvalError::State { index, source })?;
    Ok(output_json(spec, &out))
}

/// Evaluate every state in `input` (one JSON object or JSON Lines), in order.
/// Stops at the first bad state, returning the outputs so far and the error.
pub fn eval_all(spec: &Spec, input: &str) -> (Vec<OutputJson>, Option<EvalError>) {
    let mut outputs = Vec::new();
    let mut stream = serde_json::Deserializer::from_str(input).into_iter::<StateJson>();
    let mut index = 0;
    loop {
        index += 1;
        match stream.next() {
            None => return (outputs, None),
            Some(Err(e)) => {
                let err = EvalError::Json {
                    index,
                    line: e.line(),
                    column: e.column(),
                    message: e.to_string(),
                };
                return (outputs, Some(err));
            }
            Some(Ok(state)) => match eval_state(spec, &state, index) {
                Ok(o) => outputs.push(o),
                Err(e) => return (outputs, Some(e)),
            },
        }
    }
}
