//! `arc eval`: the JSON state format and the JSON output (docs/guide/spec.md).
//!
//! Input: one JSON object, or JSON Lines (one object per line):
//! `{"t", "y", "eta": [n], "lambda": [n], "psi": [[n] × p], "theta_hat": [dim θ],
//! "yr": [y_r, ẏ_r, …, y_r^(ρ)]}`. Output, one line per input:
//! `{"u", "z": [ρ], "alpha": [ρ], "phi": [[dim θ] × ρ], "k_s": [ρ], "tau": [dim θ],
//! "theta_hat_dot": [dim θ]}`, numbers in shortest round-trip form (full f64
//! precision).

use serde::{Deserialize, Serialize};

use arc_core::law::{Law, LawOutput};
use arc_core::stage::StageInput;
use arc_core::StateError;

use arc_codegen::spec::Spec;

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

/// The spec's law, traced and lowered once for many states (the error
/// names state `index`, the first that needed it).
fn spec_law(spec: &Spec, index: usize) -> Result<Law, EvalError> {
    Law::new(&spec.design, &spec.basis).map_err(|source| EvalError::State {
        index,
        source: StateError::Law { source },
    })
}

/// Evaluate one parsed state (1-based `index` for messages). Traces the law
/// first: for many states, [`eval_stream`] traces it once.
pub fn eval_state(spec: &Spec, s: &StateJson, index: usize) -> Result<OutputJson, EvalError> {
    eval_state_with(spec, &spec_law(spec, index)?, s, index)
}

/// [`eval_state`] with the spec's law already built.
fn eval_state_with(
    spec: &Spec,
    law: &Law,
    s: &StateJson,
    index: usize,
) -> Result<OutputJson, EvalError> {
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
    let out = law
        .evaluate(&x)
        .map_err(|source| EvalError::State { index, source })?;
    Ok(output_json(spec, &out))
}

/// Evaluate every state in `input` (one JSON object or JSON Lines), in order.
/// Stops at the first bad state, returning the outputs so far and the error.
/// For input that does not fit in memory use [`eval_stream`].
pub fn eval_all(spec: &Spec, input: &str) -> (Vec<OutputJson>, Option<EvalError>) {
    let mut outputs = Vec::new();
    let result = eval_stream(
        spec,
        input.as_bytes(),
        |o| {
            outputs.push(o.clone());
            Ok(())
        },
        || (),
    );
    let err = match result {
        Ok(_) | Err(StreamError::Empty) => None,
        Err(StreamError::State { source, .. }) => Some(source),
        Err(e) => Some(EvalError::Json {
            index: outputs.len() + 1,
            line: 0,
            column: 0,
            message: e.to_string(),
        }),
    };
    (outputs, err)
}

/// The longest state [`eval_stream`] reads, in bytes of JSON text (a state of
/// the largest design is a few kB).
pub const MAX_STATE_BYTES: usize = 1 << 20;

/// Why [`eval_stream`] stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StreamError {
    /// A state could not be read or evaluated.
    #[error("{}", state_message(*line, source))]
    State {
        /// The line the state starts on (1-based).
        line: usize,
        /// What is wrong.
        source: EvalError,
    },
    /// A state is longer than [`MAX_STATE_BYTES`].
    #[error(
        "state {index} (from line {line}) is longer than {max} bytes: not a state of this format"
    )]
    TooLong {
        /// 1-based position in the input.
        index: usize,
        /// The line it starts on.
        line: usize,
        /// [`MAX_STATE_BYTES`].
        max: usize,
    },
    /// Reading the input failed.
    #[error("cannot read the input: {0}")]
    Read(String),
    /// The output sink failed.
    #[error("{0}")]
    Sink(std::io::Error),
    /// The input holds no state.
    #[error("no state found (expected a JSON object or JSON Lines)")]
    Empty,
}

fn state_message(line: usize, e: &EvalError) -> String {
    match e {
        // serde_json's position is already in the message.
        EvalError::Json { .. } => e.to_string(),
        _ => format!("line {line}: {e}"),
    }
}

/// What the reader under the JSON parser has seen (shared with the loop).
#[derive(Default)]
struct Frame {
    /// Bytes of the current state so far.
    bytes: std::cell::Cell<usize>,
    /// Whether the current state hit [`MAX_STATE_BYTES`].
    over: std::cell::Cell<bool>,
    /// Newlines read so far.
    newlines: std::cell::Cell<usize>,
    /// The line of the current state's first non-blank byte (0: none yet).
    start_line: std::cell::Cell<usize>,
}

impl Frame {
    fn next_state(&self) {
        self.bytes.set(0);
        self.start_line.set(0);
    }
}

/// The reader under the JSON parser, with its own buffer: counts the bytes of
/// the current state (refusing more than [`MAX_STATE_BYTES`]) and the lines,
/// skips a UTF-8 byte-order mark, and calls `before_wait` whenever its buffer
/// is empty, before it blocks on the input.
struct Framed<'a, R, F> {
    inner: R,
    buf: Box<[u8]>,
    pos: usize,
    len: usize,
    at_start: bool,
    frame: &'a Frame,
    before_wait: F,
}

impl<R: std::io::Read, F: FnMut()> std::io::Read for Framed<'_, R, F> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let f = self.frame;
        if f.bytes.get() >= MAX_STATE_BYTES {
            f.over.set(true);
            return Err(std::io::Error::other("state too long"));
        }
        if self.pos == self.len {
            (self.before_wait)();
            self.len = loop {
                match self.inner.read(&mut self.buf) {
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                    r => break r?,
                }
            };
            self.pos = 0;
            if self.at_start && self.len > 0 {
                self.at_start = false;
                if self.buf[..self.len].starts_with(b"\xEF\xBB\xBF") {
                    self.pos = 3;
                }
            }
        }
        let avail = &self.buf[self.pos..self.len];
        let n = avail
            .len()
            .min(out.len())
            .min(MAX_STATE_BYTES - f.bytes.get());
        for &b in &avail[..n] {
            if f.start_line.get() == 0 && !b.is_ascii_whitespace() {
                f.start_line.set(f.newlines.get() + 1);
            }
            if b == b'\n' {
                f.newlines.set(f.newlines.get() + 1);
            }
        }
        out[..n].copy_from_slice(&avail[..n]);
        self.pos += n;
        f.bytes.set(f.bytes.get() + n);
        Ok(n)
    }
}

/// Evaluate the states read from `input` one at a time, handing each output
/// to `sink` as soon as it is computed: memory does not grow with the input.
/// `before_wait` is called whenever the next read may block on `input` (flush
/// the outputs there, so that a reader at the other end of a pipe sees each
/// answer before it sends the next state).
///
/// The input is one JSON object or JSON Lines (any whitespace between states;
/// a leading UTF-8 byte-order mark is skipped); a state is at most
/// [`MAX_STATE_BYTES`] long. **Policy for a bad state: stop there.** Every
/// output before it has gone to `sink` (so the k-th output line is always the
/// k-th state's), and the error says which state, on which line, and what is
/// wrong. Returns the number of states evaluated.
pub fn eval_stream<R: std::io::Read>(
    spec: &Spec,
    input: R,
    mut sink: impl FnMut(&OutputJson) -> std::io::Result<()>,
    before_wait: impl FnMut(),
) -> Result<usize, StreamError> {
    let frame = Frame::default();
    let reader = Framed {
        inner: input,
        buf: vec![0u8; 1 << 16].into_boxed_slice(),
        pos: 0,
        len: 0,
        at_start: true,
        frame: &frame,
        before_wait,
    };
    let mut stream = serde_json::Deserializer::from_reader(reader).into_iter::<StateJson>();
    let mut index = 0;
    let mut law = None;
    loop {
        frame.next_state();
        let item = stream.next();
        index += 1;
        let line = frame.start_line.get().max(1);
        match item {
            None if index == 1 => return Err(StreamError::Empty),
            None => return Ok(index - 1),
            Some(Err(_)) if frame.over.get() => {
                return Err(StreamError::TooLong {
                    index,
                    line,
                    max: MAX_STATE_BYTES,
                })
            }
            Some(Err(e)) if e.is_io() => return Err(StreamError::Read(e.to_string())),
            Some(Err(e)) => {
                let source = EvalError::Json {
                    index,
                    line: e.line(),
                    column: e.column(),
                    message: e.to_string(),
                };
                return Err(StreamError::State { line, source });
            }
            Some(Ok(state)) => {
                let built = match law.take() {
                    Some(l) => l,
                    None => spec_law(spec, index)
                        .map_err(|source| StreamError::State { line, source })?,
                };
                let out = eval_state_with(spec, law.insert(built), &state, index)
                    .map_err(|source| StreamError::State { line, source })?;
                sink(&out).map_err(StreamError::Sink)?;
            }
        }
    }
}
