//! Rust emitter: a self-contained `no_std` module.
//!
//! The module needs only `core` and the `libm` crate (for the elementary
//! functions, the same implementations the runtime uses). It holds
//!
//! - consts `N`, `P`, `DIM_THETA`, `RHO`, `IN_LEN`, `OUT_LEN`, `SAMPLE_TIME`;
//! - `fn eval(inp: &[f64; IN_LEN], out: &mut [f64; OUT_LEN])`: the algebraic
//!   law at one instant (layouts of [`crate::trace::Layout`]);
//! - `struct Controller` (filters, θ̂; `Controller::new()` starts at zero and
//!   θ_init) with `fn step(&mut self, t, y, yr: &[f64; RHO + 1]) ->
//!   Result<f64, StepError>`: one sample, the state untouched on error.
//!
//! [`items_in`] gives the items (for the derive, which wraps them in a module
//! and calls the functions through `::arc::core::__private::libm`, the
//! `libm` arc-core re-exports, so that its users need no `libm` of their own);
//! [`emit`] a formatted file for `arc gen --lang rust` (which calls `::libm`).

use super::literal::number;
use super::statements::{self, Spelling};
use super::Model;
use crate::graph::trace::GainLayout;
use arc_core::RobustForm;

/// The path of the `libm` crate `arc gen --lang rust`'s module calls (a
/// dependency of the user's crate).
pub const STANDALONE_LIBM: &str = "::libm";

/// Rust: one `libm::sincos` for a `sin`/`cos` pair (one argument reduction,
/// the same kernels as `sin` and `cos`). `prefix` is the `libm` path and `::`.
fn spelling<'a>(
    input: &'a dyn Fn(usize) -> String,
    output: &'a dyn Fn(usize) -> String,
    prefix: &'a str,
) -> Spelling<'a> {
    Spelling {
        input,
        output,
        function_prefix: prefix,
        sincos: Some(|f, s, c, a| format!("({s}, {c}) = {f}sincos({a});")),
    }
}

/// `let mut r0: f64; …` for `regs` registers (assigned before every read).
fn registers(regs: usize) -> String {
    (0..regs).map(|r| format!("let mut r{r}: f64;\n")).collect()
}

/// The law's statements for the body of `eval_q` / `eval_with_q`, and the
/// functions of its parts when it has several (see [`super::plan`]): each
/// `#[inline(never)]`, sharing the work array `w`.
fn law(model: &Model, sp: &Spelling<'_>, runtime: bool) -> (String, String) {
    let program = &model.law;
    let plan = model.plan(true);
    if plan.parts.len() == 1 {
        let text = statements::part(program, &plan, 0, sp, "");
        return (
            format!("{}{}", registers(plan.parts[0].regs), text.text),
            String::new(),
        );
    }
    let (gains_param, gains_arg) = if runtime {
        ("derived: &[f64; DERIVED_LEN], ", "derived, ")
    } else {
        ("", "")
    };
    let count = plan.parts.len();
    let mut body = "let mut w = [0.0f64; WORK_LEN];\n".to_string();
    let mut parts = format!(
        "/// Length of the work array the parts of the law share.\nconst WORK_LEN: usize = {};\n",
        plan.work_len.max(1)
    );
    for (k, part) in plan.parts.iter().enumerate() {
        let text = statements::part(program, &plan, k, sp, "");
        parts += &format!(
            "/// Part {} of {count} of the law (instructions {} to {}).\n\
             #[inline(never)]\n\
             fn law_part_{k}(inp: &[f64; IN_LEN], {gains_param}w: &mut [f64; WORK_LEN], out: &mut [f64; OUT_LEN], q: &mut [f64; P]) {{\n{}{}}}\n",
            k + 1,
            part.instrs.start,
            part.instrs.end,
            registers(part.regs),
            text.text,
        );
        body += &format!("law_part_{k}(inp, {gains_arg}&mut w, out, q);\n");
    }
    (body, parts)
}

/// With a run-time tuning: `DERIVED_LEN`, the spec's derived values and
/// `derive`, the part of the law that depends on the tuning alone (run when
/// the tuning is set, not at every sample).
fn derive_items(model: &Model, prefix: &str) -> String {
    let Some(derive) = &model.derive else {
        return String::new();
    };
    let plan = super::plan::plan(derive, usize::MAX, true);
    let input = |k: usize| format!("gains[{k}]");
    let output = |j: usize| format!("d[{j}]");
    let text = statements::part(derive, &plan, 0, &spelling(&input, &output, prefix), "");
    format!(
        "\n/// Number of values [`derive`] computes from the flat gains.\n\
         const DERIVED_LEN: usize = {len};\n\
         /// `derive(&SPEC_GAINS)`.\n\
         const SPEC_DERIVED: [f64; DERIVED_LEN] = {spec};\n\n\
         /// What the law computes from the tuning alone (products of gains, the\n\
         /// robust terms' constants …), computed once per tuning.\n\
         fn derive(gains: &[f64; GAINS_LEN]) -> [f64; DERIVED_LEN] {{\n\
         let mut d = [0.0f64; DERIVED_LEN];\n{regs}{body}d\n}}\n",
        len = derive.outputs.len(),
        spec = list(&model.spec_derived().unwrap_or_default()),
        regs = registers(plan.parts[0].regs),
        body = text.text,
    )
}

fn list(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|&v| number(v)).collect();
    format!("[{}]", items.join(", "))
}

/// The module's items as source text (no inner attributes: it can be wrapped
/// in `mod NAME { … }` or included), calling the elementary functions of the
/// crate at [`STANDALONE_LIBM`] (`::libm`).
pub fn items(model: &Model) -> String {
    items_in(model, STANDALONE_LIBM)
}

/// [`items`] with the elementary functions called through `libm`, the path of
/// the `libm` crate (`::libm`, `::arc::core::__private::libm`).
pub fn items_in(model: &Model, libm: &str) -> String {
    let prefix = format!("{libm}::");
    let l = model.traced.layout;
    let (n, p, dim, rho) = (l.n, l.p, l.dim, l.rho);
    let phi: Vec<String> = model.phi.iter().map(|r| list(r)).collect();
    let known: Vec<&str> = model
        .known
        .iter()
        .map(|&k| if k { "true" } else { "false" })
        .collect();
    let sat = match model.u_max {
        Some(m) => format!(
            "let (u, saturated) = if u_law > {m} {{ ({m}, true) }} else if u_law < -{m} {{ (-{m}, true) }} else {{ (u_law, false) }};",
            m = number(m)
        ),
        None => "let (u, saturated) = (u_law, false);".to_string(),
    };
    let gov = GovernorPieces::new(model);
    let runtime = model.traced.gains.is_some();
    let in_len = l.in_len();
    let q_out = l.q_out();
    let law_input = |k: usize| {
        if k < in_len {
            format!("inp[{k}]")
        } else {
            format!("derived[{}]", k - in_len)
        }
    };
    let law_output = |j: usize| {
        if j < q_out {
            format!("out[{j}]")
        } else {
            format!("q[{}]", j - q_out)
        }
    };
    let (mut law, parts) = law(model, &spelling(&law_input, &law_output, &prefix), runtime);
    if p == 0 {
        law.push_str("let _ = q;\n");
    }
    let t = Tunable::new(model, runtime, &prefix);
    let ramp = Ramp::new(model);
    format!(
        r#"
/// Order n (deg A).
pub const N: usize = {n};
/// Number of basis functions p.
pub const P: usize = {p};
/// dim θ.
pub const DIM_THETA: usize = {dim};
/// Relative degree ρ.
pub const RHO: usize = {rho};
/// Length of `eval`'s input: `[t, y, η (N), λ (N), ψ (P rows of N), θ̂ (DIM_THETA), y_r … y_r^(ρ)]`.
pub const IN_LEN: usize = {inl};
/// Length of `eval`'s output: `[u, z (RHO), α (RHO), τ (DIM_THETA), θ̂' (DIM_THETA)]`.
pub const OUT_LEN: usize = {outl};
/// The sample time the filter matrices were computed for (s).
pub const SAMPLE_TIME: f64 = {ts};
const PHI: [[f64; N]; N] = [{phi}];
const GAMMA_EN: [f64; N] = {gen};
const GAMMA_D: [f64; N] = {gd};{ramp_items}
const THETA_MIN: [f64; DIM_THETA] = {tmin};
const THETA_MAX: [f64; DIM_THETA] = {tmax};
const THETA_INIT: [f64; DIM_THETA] = {tinit};
const GAMMA: [f64; DIM_THETA] = {gamma};
const KNOWN: [bool; DIM_THETA] = [{known}];
{rate_items}
{eval}
{parts}
{tuning_items}
/// `Proj(Γτ)` for one component (`arc_core::theta::project`).
fn project(th: f64, lo: f64, hi: f64, known: bool, r: f64) -> f64 {{
    if known || (th >= hi && r > 0.0) || (th <= lo && r < 0.0) {{ 0.0 }} else {{ r }}
}}

/// `x ← Φ x + g w`, summed as `arc_core::filter::Zoh::advance`.
fn advance(x: &mut [f64; N], w: f64, g: &[f64; N]) {{
    let mut next = [0.0; N];
    for i in 0..N {{
        let mut acc = g[i] * w;
        for j in 0..N {{
            acc += PHI[i][j] * x[j];
        }}
        next[i] = acc;
    }}
    *x = next;
}}

/// Why a sample was refused (the state is untouched).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepError {{
    /// `t`, `y` or `y_r` is not finite.
    NonFiniteInput,
    /// `t` is not after the last accepted sample's time.
    TimeNotIncreasing,
    /// `u` or `θ̂'` evaluated to a non-finite value.
    NonFiniteLaw,
    /// `q(y, t)` is not finite.
    NonFiniteBasis,
}}

/// The controller's state: filters and estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller {{
    /// η.
    pub eta: [f64; N],
    /// λ.
    pub lambda: [f64; N],
    /// ψ_1 … ψ_p.
    pub psi: [[f64; N]; P],
    /// θ̂.
    pub theta_hat: [f64; DIM_THETA],
    /// Time of the last accepted sample (−∞ before the first); `step` refuses
    /// a `t` that is not greater.
    pub t_last: f64,{ramp_fields}{ctl_fields}{gov_fields}
}}

impl Default for Controller {{
    fn default() -> Self {{
        Self::new()
    }}
}}

impl Controller {{
    /// Filters at zero, θ̂ at θ_init.
    pub const fn new() -> Self {{
        Self {{ eta: [0.0; N], lambda: [0.0; N], psi: [[0.0; N]; P], theta_hat: THETA_INIT, t_last: f64::NEG_INFINITY{ramp_init}{ctl_init}{gov_init} }}
    }}
{ctl_methods}

    /// `eval`'s input at `(t, y, yr)` from the current state.
    pub fn input(&self, t: f64, y: f64, yr: &[f64; RHO + 1]) -> [f64; IN_LEN] {{
        let mut inp = [0.0; IN_LEN];
        inp[0] = t;
        inp[1] = y;{ramp_dy}
        for i in 0..N {{
            inp[{eta} + i] = self.eta[i]{ramp_input};
            inp[{lam} + i] = self.lambda[i];
        }}
        for j in 0..P {{
            for i in 0..N {{
                inp[{psi} + j * N + i] = self.psi[j][i];
            }}
        }}
        for j in 0..DIM_THETA {{
            inp[{th} + j] = self.theta_hat[j];
        }}
        for k in 0..=RHO {{
            inp[{yr} + k] = yr[k];
        }}
        inp
    }}

    /// One sample: `yr` holds y_r and its first ρ derivatives at `t`. Returns the
    /// control to hold until the next sample (after the actuator limit).
    ///
    /// A refused sample (non-finite input, `t` not after the last accepted
    /// sample, non-finite law or basis) changes nothing: hold the last applied
    /// control or apply a safe value, as for `arc_core::Controller::step`.
    pub fn step(&mut self, t: f64, y: f64, yr: &[f64; RHO + 1]) -> Result<f64, StepError> {{
        if !t.is_finite() || !y.is_finite() || yr.iter().any(|v| !v.is_finite()) {{
            return Err(StepError::NonFiniteInput);
        }}
        if t <= self.t_last {{
            return Err(StepError::TimeNotIncreasing);
        }}
        let mut out = [0.0; OUT_LEN];
        let mut q = [0.0; P];{gov_pre}
        {eval_call}
        let u_law = out[0];
        if !u_law.is_finite() || out[{td}..].iter().any(|v| !v.is_finite()) {{
            return Err(StepError::NonFiniteLaw);
        }}
        {sat}
        if q.iter().any(|v| !v.is_finite()) {{
            return Err(StepError::NonFiniteBasis);
        }}
        {gov_hold}for j in 0..DIM_THETA {{
            let next = self.theta_hat[j] + SAMPLE_TIME * out[{td} + j];
            let (lo, hi) = ({lo_j}, {hi_j});
            self.theta_hat[j] = if next > hi {{ hi }} else if next < lo {{ lo }} else {{ next }};
        }}
        {ramp_commit}advance(&mut self.eta, y, &GAMMA_EN);
        advance(&mut self.lambda, u, &GAMMA_EN);
        for j in 0..P {{
            advance(&mut self.psi[j], q[j], &GAMMA_D);
        }}
        self.t_last = t;{gov_post}
        let _ = saturated;
        Ok(u)
    }}
}}
{gov_items}"#,
        inl = l.in_len(),
        outl = l.out_len(),
        ts = number(model.sample_time),
        phi = phi.join(", "),
        gen = list(&model.gamma_en),
        gd = list(&model.gamma_d),
        tmin = list(&model.theta_min),
        tmax = list(&model.theta_max),
        tinit = list(&model.theta_init),
        gamma = list(&model.gamma),
        known = known.join(", "),
        rate_items = t.rate_items,
        eval = t.eval(&law, l.theta_dot(), l.theta(), l.tau()),
        parts = parts,
        tuning_items = t.items,
        ramp_items = ramp.items,
        ramp_fields = ramp.fields,
        ramp_init = ramp.init,
        ramp_dy = ramp.dy,
        ramp_input = ramp.input,
        ramp_commit = ramp.commit,
        ctl_fields = t.ctl_fields,
        ctl_init = t.ctl_init,
        ctl_methods = t.ctl_methods,
        eval_call = t.eval_call,
        lo_j = t.lo_j,
        hi_j = t.hi_j,
        gov_fields = gov.fields,
        gov_init = gov.init,
        gov_pre = gov.pre,
        gov_hold = gov.hold,
        gov_post = gov.post,
        gov_items = gov.items,
        td = l.theta_dot(),
        th = l.theta(),
        eta = l.eta(),
        lam = l.lambda(),
        psi = l.psi(),
        yr = l.yr(),
    )
}

/// The pieces of the ramp hold of `y` (`output_hold = "ramp"`): `Γ_r`, the
/// state's `y_last` (−∞ before the first sample, whose ramp term is zero),
/// η's ramp term `Γ_r (y − y_last)` added to the law's input and committed
/// before η's advance, as `arc_core::Controller` (`Zoh::add_ramp`); all
/// empty under the step hold.
struct Ramp {
    items: String,
    fields: &'static str,
    init: &'static str,
    dy: &'static str,
    input: &'static str,
    commit: &'static str,
}

impl Ramp {
    fn new(model: &Model) -> Self {
        if !model.ramp_hold() {
            return Self {
                items: String::new(),
                fields: "",
                init: "",
                dy: "",
                input: "",
                commit: "",
            };
        }
        Self {
            items: format!(
                "\n/// `Γ_r`: η's ramp term, fed `y_k − y_(k−1)` (`output_hold = \"ramp\"`).\nconst GAMMA_RAMP: [f64; N] = {};",
                list(&model.gamma_ramp)
            ),
            fields: "\n    /// `y` of the last accepted sample (−∞ before the first; set it to −∞ to\n    /// restart without one): the law reads η plus `Γ_r (y − y_last)`, η's\n    /// filter of `y` along the line between them.\n    pub y_last: f64,",
            init: ", y_last: f64::NEG_INFINITY",
            dy: "\n        let dy = if self.y_last.is_finite() { y - self.y_last } else { 0.0 };",
            input: " + GAMMA_RAMP[i] * dy",
            commit: "let dy = if self.y_last.is_finite() { y - self.y_last } else { 0.0 };\n        for i in 0..N {\n            self.eta[i] += GAMMA_RAMP[i] * dy;\n        }\n        self.y_last = y;\n        ",
        }
    }
}

/// The emitted module did not parse (an internal error: the emitter printed
/// invalid Rust); the parser's message.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("generated Rust does not parse: {0}")]
pub struct UnparsableRust(pub String);

/// A formatted module file `NAME.rs` (for `mod NAME;`), with its docs and the
/// lint allowances generated straight-line code needs.
pub fn emit(model: &Model) -> Result<String, UnparsableRust> {
    let l = model.traced.layout;
    let src = format!(
        "//! `{name}`: output-feedback adaptive robust controller generated by arc.\n\
         //! {origin}\n//!\n\
         //! n = {n}, p = {p}, dim θ = {dim}, ρ = {rho}; {live} operations in `eval`.\n\
         //! `no_std`; depends on `core` and the `libm` crate only.\n\
         #![allow(clippy::all, clippy::pedantic, unused_parens, unused_mut, unused_variables, non_snake_case, dead_code)]\n{items}",
        name = model.name,
        origin = super::comment_text(&model.origin, false),
        n = l.n,
        p = l.p,
        dim = l.dim,
        rho = l.rho,
        live = model.law.len(),
        items = items(model),
    );
    let file = syn::parse_file(&src).map_err(|e| UnparsableRust(e.to_string()))?;
    Ok(prettyplease::unparse(&file))
}

/// The pieces of the module that differ between baked and runtime tuning.
struct Tunable {
    runtime: bool,
    /// The bounded robust terms' rate limit (empty for the canonical terms).
    rate_items: String,
    /// `projected` with the rate limit applied (itself for the canonical terms).
    rate: fn(&str) -> String,
    items: String,
    ctl_fields: &'static str,
    ctl_init: &'static str,
    ctl_methods: String,
    eval_call: &'static str,
    lo_j: &'static str,
    hi_j: &'static str,
}

impl Tunable {
    fn new(model: &Model, runtime: bool, prefix: &str) -> Self {
        let bounded = model.robust == RobustForm::Bounded;
        let rate_items = if bounded {
            let table = if runtime {
                String::new()
            } else {
                format!(
                    "const RATE_MAX: [f64; DIM_THETA] = {};\n",
                    list(&model.rate_max)
                )
            };
            format!(
                "{table}\n/// The adaptation rate limit of the bounded robust terms (`arc_core::theta::limit_rate`).\n\
                 fn limit_rate(r: f64, max: f64) -> f64 {{\n    if r > max {{ max }} else if r < -max {{ -max }} else {{ r }}\n}}\n"
            )
        } else {
            String::new()
        };
        let rate: fn(&str) -> String = match (bounded, runtime) {
            (false, _) => |p| p.to_string(),
            (true, false) => |p| format!("limit_rate({p}, RATE_MAX[j])"),
            (true, true) => |p| format!("limit_rate({p}, gains[RATE_MAX_AT + j])"),
        };
        if !runtime {
            return Self {
                runtime,
                rate_items,
                rate,
                items: String::new(),
                ctl_fields: "",
                ctl_init: "",
                ctl_methods: String::new(),
                eval_call: "eval_q(&self.input(t, y, yr), &mut out, &mut q);",
                lo_j: "THETA_MIN[j]",
                hi_j: "THETA_MAX[j]",
            };
        }
        let l = model.traced.layout;
        let (rho, dim) = (l.rho, l.dim);
        let gl = model.traced.gains.unwrap_or(GainLayout { rho, dim });
        let rows = |f: &dyn Fn(usize, usize) -> usize| {
            (1..=rho)
                .map(|i| {
                    let row: Vec<f64> = (0..dim).map(|j| model.gains[f(i, j)]).collect();
                    list(&row)
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        let per_step = |f: &dyn Fn(usize) -> usize| {
            list(&(1..=rho).map(|i| model.gains[f(i)]).collect::<Vec<_>>())
        };
        let per_param = |f: &dyn Fn(usize) -> usize| {
            list(&(0..dim).map(|j| model.gains[f(j)]).collect::<Vec<_>>())
        };
        let f = FormPieces::new(model, &gl, &rows, &per_param);
        let items = format!(
            r#"
/// Number of gain slots of [`Tuning::flat`]: `[g (ρ), ε1 (ρ), ε2 (ρ), C_φ (ρ × dim θ),
/// C_θ (ρ × dim θ), Γ, θ_min, θ_max, δ̄, θ̇_M]` (C_φ, C_θ read by the canonical
/// robust terms, δ̄, θ̇_M by the bounded ones; {form} here).
pub const GAINS_LEN: usize = {glen};
{form_consts}
const GAMMA_AT: usize = {gamma_at};
const THETA_MIN_AT: usize = {tmin_at};
const THETA_MAX_AT: usize = {tmax_at};
/// The spec's tuning, flattened.
const SPEC_GAINS: [f64; GAINS_LEN] = {spec_gains};

/// The tuning: gains, rates and bounds, read at run time (changing them needs
/// no recompilation). Which parameters are known (θ_min = θ_max) is part of
/// the generated structure and may not change; Theorem 1's condition is not
/// checked here (`arc check` reports it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tuning {{
    /// `g_i` of each step (> 0).
    pub g: [f64; RHO],
    /// `ε_i1` of each step (> 0).
    pub eps1: [f64; RHO],
    /// `ε_i2` of each step (> 0).
    pub eps2: [f64; RHO],
{form_fields}    /// Diagonal of Γ (≥ 0).
    pub gamma: [f64; DIM_THETA],
    /// θ_min (θ_min,n = b_min > 0).
    pub theta_min: [f64; DIM_THETA],
    /// θ_max.
    pub theta_max: [f64; DIM_THETA],
    /// θ̂(0), within the bounds.
    pub theta_init: [f64; DIM_THETA],
}}

/// Which rule a [`Tuning`] breaks: the field and the index (step `i` is 0-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TuningError {{
    /// An entry is not finite.
    NotFinite {{ /** The field. */ field: &'static str, /** The entry (step or parameter). */ index: usize }},
    /// An entry must be > 0.
    NotPositive {{ /** The field. */ field: &'static str, /** The entry (step or parameter). */ index: usize }},
    /// An entry must be ≥ 0.
    Negative {{ /** The field. */ field: &'static str, /** The parameter. */ index: usize }},
    /// θ_min > θ_max.
    Bounds {{ /** The parameter. */ index: usize }},
    /// The parameter was generated as known (θ_min = θ_max) or uncertain and the tuning changes that.
    Structure {{ /** The parameter. */ index: usize }},
    /// θ_init (or the controller's current θ̂) is outside the bounds.
    OutOfBounds {{ /** `theta_init` or `theta_hat`. */ field: &'static str, /** The parameter. */ index: usize }},
    /// 1/(4ε) or ‖θ_M‖² overflows.
    Overflow {{ /** The field. */ field: &'static str, /** The step (0 for θ_max). */ index: usize }},
}}

impl core::fmt::Display for TuningError {{
    /// The rule in the spec file's words: a step's field as `step[k].g` with
    /// `k` counted from 1 (the spec's `[[step]]` order), a parameter's as
    /// `gamma[j]` with `j` its 0-based θ index.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {{
        let per_step = |field: &str| matches!(field, "g" | "eps1" | "eps2");
        let at = |f: &mut core::fmt::Formatter<'_>, field: &str, index: usize| {{
            if per_step(field) {{
                write!(f, "step[{{}}].{{field}}", index + 1)
            }} else if matches!(field, "c_phi" | "c_theta") {{
                write!(f, "{{field}} of parameter {{index}} (some step)")
            }} else {{
                write!(f, "{{field}}[{{index}}]")
            }}
        }};
        match *self {{
            TuningError::NotFinite {{ field, index }} => {{ at(f, field, index)?; f.write_str(" is not finite") }}
            TuningError::NotPositive {{ field, index }} => {{ at(f, field, index)?; f.write_str(" must be > 0") }}
            TuningError::Negative {{ field, index }} => {{ at(f, field, index)?; f.write_str(" must be ≥ 0") }}
            TuningError::Bounds {{ index }} => write!(f, "theta_min[{{index}}] > theta_max[{{index}}]"),
            TuningError::Structure {{ index }} => write!(f, "parameter {{index}}: a tuning cannot change whether it is known (theta_min = theta_max) or uncertain; that is fixed when the code is generated"),
            TuningError::OutOfBounds {{ field, index }} => write!(f, "{{field}}[{{index}}] is outside [theta_min[{{index}}], theta_max[{{index}}]]"),
            TuningError::Overflow {{ field: "theta_max", .. }} => f.write_str("theta_max: the squared width of the bounds ‖θ_M‖² overflows f64"),
            TuningError::Overflow {{ field, index }} => {{ at(f, field, index)?; f.write_str(": 1/(4ε) overflows f64") }}
        }}
    }}
}}

impl core::error::Error for TuningError {{}}

impl Tuning {{
    /// The spec's tuning.
    pub const SPEC: Tuning = Tuning {{
        g: {g}, eps1: {eps1}, eps2: {eps2},
        {form_spec}
        gamma: {gamma}, theta_min: {tmin}, theta_max: {tmax}, theta_init: {tinit},
    }};

    /// Check every rule the spec reader checks on these fields.
    pub fn check(&self) -> Result<(), TuningError> {{
        let lists: [(&'static str, &[f64]); 5] = [("g", &self.g), ("eps1", &self.eps1), ("eps2", &self.eps2), ("gamma", &self.gamma), ("theta_init", &self.theta_init)];
        for (field, list) in lists {{
            if let Some(index) = list.iter().position(|v| !v.is_finite()) {{
                return Err(TuningError::NotFinite {{ field, index }});
            }}
        }}
{form_finite}        for (field, list) in [("theta_min", &self.theta_min), ("theta_max", &self.theta_max)] {{
            if let Some(index) = list.iter().position(|v| !v.is_finite()) {{
                return Err(TuningError::NotFinite {{ field, index }});
            }}
        }}
        for i in 0..RHO {{
            for (field, v) in [("g", self.g[i]), ("eps1", self.eps1[i]), ("eps2", self.eps2[i])] {{
                if !(v > 0.0) {{
                    return Err(TuningError::NotPositive {{ field, index: i }});
                }}
            }}
            for (field, v) in [("eps1", self.eps1[i]), ("eps2", self.eps2[i])] {{
                if !(1.0 / (4.0 * v)).is_finite() {{
                    return Err(TuningError::Overflow {{ field, index: i }});
                }}
            }}
        }}
        let mut width_sq = 0.0;
        for j in 0..DIM_THETA {{
            let (lo, hi) = (self.theta_min[j], self.theta_max[j]);
            if lo > hi {{
                return Err(TuningError::Bounds {{ index: j }});
            }}
            if (lo == hi) != KNOWN[j] {{
                return Err(TuningError::Structure {{ index: j }});
            }}
            if self.theta_init[j] < lo || self.theta_init[j] > hi {{
                return Err(TuningError::OutOfBounds {{ field: "theta_init", index: j }});
            }}
            if self.gamma[j] < 0.0 {{
                return Err(TuningError::Negative {{ field: "gamma", index: j }});
            }}
{form_param_checks}            if !KNOWN[j] {{
                width_sq += (hi - lo) * (hi - lo);
            }}
        }}
        if !(self.theta_min[N] > 0.0) {{
            return Err(TuningError::NotPositive {{ field: "theta_min", index: N }});
        }}
        if !width_sq.is_finite() {{
            return Err(TuningError::Overflow {{ field: "theta_max", index: 0 }});
        }}
        Ok(())
    }}

    /// The flat gains `eval_with` reads.
    pub fn flat(&self) -> [f64; GAINS_LEN] {{
        let mut f = [0.0; GAINS_LEN];
        for i in 0..RHO {{
            f[i] = self.g[i];
            f[RHO + i] = self.eps1[i];
            f[2 * RHO + i] = self.eps2[i];
{form_flat_step}        }}
        for j in 0..DIM_THETA {{
            // Known parameters have no adaptation, whatever Γ says (as arc_core::Design).
            f[GAMMA_AT + j] = if KNOWN[j] {{ 0.0 }} else {{ self.gamma[j] }};
            f[THETA_MIN_AT + j] = self.theta_min[j];
            f[THETA_MAX_AT + j] = self.theta_max[j];
        }}
{form_flat_param}        f
    }}
}}
"#,
            glen = gl.len(),
            form = model.robust.name(),
            form_consts = f.consts,
            form_fields = f.fields,
            form_spec = f.spec,
            form_finite = f.finite,
            form_param_checks = f.param_checks,
            form_flat_step = f.flat_step,
            form_flat_param = f.flat_param,
            gamma_at = gl.gamma(0),
            tmin_at = gl.theta_min(0),
            tmax_at = gl.theta_max(0),
            spec_gains = list(&model.gains),
            g = per_step(&|i| gl.g(i)),
            eps1 = per_step(&|i| gl.eps1(i)),
            eps2 = per_step(&|i| gl.eps2(i)),
            gamma = per_param(&|j| gl.gamma(j)),
            tmin = per_param(&|j| gl.theta_min(j)),
            tmax = per_param(&|j| gl.theta_max(j)),
            tinit = list(&model.theta_init),
        );
        let items = items + &derive_items(model, prefix);
        let ctl_methods = r#"
    /// Filters at zero, θ̂ at `tuning.theta_init`, after checking `tuning`.
    pub fn with_tuning(tuning: &Tuning) -> Result<Self, TuningError> {
        tuning.check()?;
        let gains = tuning.flat();
        Ok(Self { theta_hat: tuning.theta_init, gains, derived: derive(&gains), ..Self::new() })
    }

    /// Change the tuning between samples (filters and θ̂ kept). Refused, with
    /// the controller untouched, if `tuning` breaks a rule or the current θ̂
    /// is outside its bounds.
    pub fn set_tuning(&mut self, tuning: &Tuning) -> Result<(), TuningError> {
        tuning.check()?;
        for j in 0..DIM_THETA {
            if self.theta_hat[j] < tuning.theta_min[j] || self.theta_hat[j] > tuning.theta_max[j] {
                return Err(TuningError::OutOfBounds { field: "theta_hat", index: j });
            }
        }
        self.gains = tuning.flat();
        self.derived = derive(&self.gains);
        Ok(())
    }

    /// The flat gains in use (see [`Tuning::flat`]).
    pub fn gains(&self) -> &[f64; GAINS_LEN] {
        &self.gains
    }
"#
        .to_string();
        Self {
            runtime,
            rate_items,
            rate,
            items,
            ctl_fields: "
    gains: [f64; GAINS_LEN],
    derived: [f64; DERIVED_LEN],",
            ctl_init: ", gains: SPEC_GAINS, derived: SPEC_DERIVED",
            ctl_methods,
            eval_call: "eval_derived_q(&self.gains, &self.derived, &self.input(t, y, yr), &mut out, &mut q);",
            lo_j: "self.gains[THETA_MIN_AT + j]",
            hi_j: "self.gains[THETA_MAX_AT + j]",
        }
    }

    /// `eval` (and `eval_with` for runtime gains), each through a private
    /// `_q` variant that also returns `q(y, t)` (the step's ψ input).
    fn eval(&self, law: &str, td: usize, th: usize, tau: usize) -> String {
        if !self.runtime {
            let rate = (self.rate)(&format!(
                "project(inp[{th} + j], THETA_MIN[j], THETA_MAX[j], KNOWN[j], GAMMA[j] * out[{tau} + j])"
            ));
            return format!(
                r#"
/// The algebraic law at one instant (no state is advanced).
pub fn eval(inp: &[f64; IN_LEN], out: &mut [f64; OUT_LEN]) {{
    eval_q(inp, out, &mut [0.0; P])
}}

/// [`eval`], also writing `q(y, t)` (computed by the law anyway) into `q`.
fn eval_q(inp: &[f64; IN_LEN], out: &mut [f64; OUT_LEN], q: &mut [f64; P]) {{
    {law}
    for j in 0..DIM_THETA {{
        out[{td} + j] = {rate};
    }}
}}
"#
            );
        }
        let rate = (self.rate)(&format!(
            "project(inp[{th} + j], gains[THETA_MIN_AT + j], gains[THETA_MAX_AT + j], KNOWN[j], gains[GAMMA_AT + j] * out[{tau} + j])"
        ));
        format!(
            r#"
/// The algebraic law at one instant with the spec's tuning (no state is advanced).
pub fn eval(inp: &[f64; IN_LEN], out: &mut [f64; OUT_LEN]) {{
    eval_derived_q(&SPEC_GAINS, &SPEC_DERIVED, inp, out, &mut [0.0; P])
}}

/// The algebraic law at one instant with the flat `gains` of [`Tuning::flat`].
pub fn eval_with(gains: &[f64; GAINS_LEN], inp: &[f64; IN_LEN], out: &mut [f64; OUT_LEN]) {{
    eval_derived_q(gains, &derive(gains), inp, out, &mut [0.0; P])
}}

/// The law with the flat `gains` and the values `derive(gains)`, also
/// writing `q(y, t)` (computed by the law anyway) into `q`.
fn eval_derived_q(gains: &[f64; GAINS_LEN], derived: &[f64; DERIVED_LEN], inp: &[f64; IN_LEN], out: &mut [f64; OUT_LEN], q: &mut [f64; P]) {{
    {law}
    for j in 0..DIM_THETA {{
        out[{td} + j] = {rate};
    }}
}}
"#
        )
    }
}

/// The parts of the runtime `Tuning` that depend on the robust terms: C_φ and
/// C_θ for the canonical terms, δ̄ and θ̇_M for the bounded ones.
struct FormPieces {
    consts: String,
    fields: &'static str,
    spec: String,
    finite: &'static str,
    param_checks: &'static str,
    flat_step: &'static str,
    flat_param: &'static str,
}

/// Prints a table row by row from the flat index of (step, parameter).
type RowsText<'a> = &'a dyn Fn(&dyn Fn(usize, usize) -> usize) -> String;
/// Prints a per-parameter list from the flat index of each parameter.
type ParamsText<'a> = &'a dyn Fn(&dyn Fn(usize) -> usize) -> String;

impl FormPieces {
    fn new(model: &Model, gl: &GainLayout, rows: RowsText<'_>, per_param: ParamsText<'_>) -> Self {
        match model.robust {
            RobustForm::Canonical => Self {
                consts: format!(
                    "const C_PHI_AT: usize = {};\nconst C_THETA_AT: usize = {};",
                    gl.c_phi(1, 0),
                    gl.c_theta(1, 0)
                ),
                fields: "    /// `C_φi` diagonal of each step (≥ 0).
    pub c_phi: [[f64; DIM_THETA]; RHO],
    /// `C_θi` diagonal of each step (> 0 on uncertain parameters from step 2; step 1's is unused).
    pub c_theta: [[f64; DIM_THETA]; RHO],
",
                spec: format!(
                    "c_phi: [{}], c_theta: [{}],",
                    rows(&|i, j| gl.c_phi(i, j)),
                    rows(&|i, j| gl.c_theta(i, j))
                ),
                finite: r#"        for (field, rows) in [("c_phi", &self.c_phi), ("c_theta", &self.c_theta)] {
            for row in rows.iter() {
                if let Some(index) = row.iter().position(|v| !v.is_finite()) {
                    return Err(TuningError::NotFinite { field, index });
                }
            }
        }
"#,
                param_checks: r#"            for i in 0..RHO {
                if self.c_phi[i][j] < 0.0 {
                    return Err(TuningError::Negative { field: "c_phi", index: j });
                }
                if i > 0 && !KNOWN[j] && !(self.c_theta[i][j] > 0.0) {
                    return Err(TuningError::NotPositive { field: "c_theta", index: j });
                }
            }
"#,
                flat_step: "            for j in 0..DIM_THETA {
                f[C_PHI_AT + i * DIM_THETA + j] = self.c_phi[i][j];
                f[C_THETA_AT + i * DIM_THETA + j] = self.c_theta[i][j];
            }
",
                flat_param: "",
            },
            RobustForm::Bounded => Self {
                consts: format!(
                    "const DELTA_BAR_AT: usize = {};\nconst RATE_MAX_AT: usize = {};\n\
                     /// κ of the bounded robust terms (`arc_core::stage::robust::BOUNDED_KAPPA`).\n\
                     const BOUNDED_KAPPA: f64 = {};\n\
                     /// Uncertain parameters (θ_min < θ_max).\n\
                     const UNCERTAIN: f64 = {};",
                    gl.delta_bar(),
                    gl.rate_max(0),
                    number(arc_core::stage::robust::BOUNDED_KAPPA),
                    number(model.known.iter().filter(|k| !**k).count() as f64),
                ),
                fields: "    /// `δ̄ ≥ 0`: the bound of the lumped disturbance |Δ̄_1| the bounded robust terms attenuate.
    pub delta_bar: f64,
    /// `θ̇_M`: the adaptation rate limit |θ̂'_j| ≤ rate_max[j] (≥ 0; > 0 where Γ > 0).
    pub rate_max: [f64; DIM_THETA],
",
                spec: format!(
                    "delta_bar: {}, rate_max: {},",
                    number(model.gains[gl.delta_bar()]),
                    per_param(&|j| gl.rate_max(j))
                ),
                finite: r#"        if !self.delta_bar.is_finite() {
            return Err(TuningError::NotFinite { field: "delta_bar", index: 0 });
        }
        if !(self.delta_bar >= 0.0) {
            return Err(TuningError::Negative { field: "delta_bar", index: 0 });
        }
        if !(self.delta_bar * self.delta_bar).is_finite() {
            return Err(TuningError::Overflow { field: "delta_bar", index: 0 });
        }
        if let Some(index) = self.rate_max.iter().position(|v| !v.is_finite()) {
            return Err(TuningError::NotFinite { field: "rate_max", index });
        }
        for i in 0..RHO {
            for (field, v) in [("eps1", self.eps1[i]), ("eps2", self.eps2[i])] {
                let e = v / BOUNDED_KAPPA;
                if !(e * e).is_finite() {
                    return Err(TuningError::Overflow { field, index: i });
                }
            }
        }
"#,
                param_checks: r#"            if self.rate_max[j] < 0.0 {
                return Err(TuningError::Negative { field: "rate_max", index: j });
            }
            if !KNOWN[j] && self.gamma[j] > 0.0 && !(self.rate_max[j] > 0.0) {
                return Err(TuningError::NotPositive { field: "rate_max", index: j });
            }
            if !(UNCERTAIN * self.rate_max[j] * self.rate_max[j]).is_finite() {
                return Err(TuningError::Overflow { field: "rate_max", index: j });
            }
"#,
                flat_step: "",
                flat_param: "        f[DELTA_BAR_AT] = self.delta_bar;
        for j in 0..DIM_THETA {
            // Known parameters never move (as arc_core::Design).
            f[RATE_MAX_AT + j] = if KNOWN[j] { 0.0 } else { self.rate_max[j] };
        }
",
            },
        }
    }
}

/// The reference governor's parts of the generated controller (empty without
/// one): its state, the governed reference before the law, the θ̂ hold on
/// saturated samples and its advance — `arc_core::governor::GovernedController`.
struct GovernorPieces {
    fields: &'static str,
    init: &'static str,
    pre: &'static str,
    hold: &'static str,
    post: &'static str,
    items: String,
}

impl GovernorPieces {
    fn new(model: &Model) -> Self {
        let Some(g) = &model.governor else {
            return Self {
                fields: "",
                init: "",
                pre: "",
                hold: "",
                post: "",
                items: String::new(),
            };
        };
        let rows: Vec<String> = (0..=model.traced.layout.rho)
            .map(|i| list(g.phi_row(i)))
            .collect();
        Self {
            fields: "
    /// The reference governor's deviation `(e, …, e^(ρ))` (the law sees `y_r + e`).
    pub gov: [f64; RHO + 1],
    /// Whether the first sample has started the governor.
    pub gov_started: bool,",
            init: ", gov: [0.0; RHO + 1], gov_started: false",
            pre: "
        // The governed reference (started at the plant, at rest, on the first sample).
        let y_r0 = yr[0];
        let mut gov = self.gov;
        if !self.gov_started {
            gov[0] = y - yr[0];
            for k in 1..=RHO {
                gov[k] = -yr[k];
            }
        }
        let mut yg = [0.0; RHO + 1];
        for k in 0..=RHO {
            yg[k] = yr[k] + gov[k];
        }
        let yr = &yg;",
            hold: "// θ̂ is held on a saturated sample (restored after the update).
        let theta_hat_before = self.theta_hat;
        ",
            post: "
        if saturated {
            self.theta_hat = theta_hat_before;
        }
        // The governor: x ← Φ_g x + Γ_g σ (y − y_r), σ = 1 on a saturated sample.
        let w = if saturated { y - y_r0 } else { 0.0 };
        let mut next = [0.0; RHO + 1];
        for i in 0..=RHO {
            let mut acc = GOV_GAMMA[i] * w;
            for j in 0..=RHO {
                acc += GOV_PHI[i][j] * gov[j];
            }
            next[i] = acc;
        }
        self.gov = next;
        self.gov_started = true;",
            items: format!(
                "
/// The reference governor's bandwidth (rad/s).
pub const GOVERNOR_BANDWIDTH: f64 = {};
const GOV_PHI: [[f64; RHO + 1]; RHO + 1] = [{}];
const GOV_GAMMA: [f64; RHO + 1] = {};
",
                number(g.bandwidth()),
                rows.join(", "),
                list(g.gamma())
            ),
        }
    }
}
