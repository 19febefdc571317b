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
//! [`items`] gives the items (for the derive, which wraps them in a module);
//! [`emit`] a formatted file for `arc gen --lang rust`.

use super::literal::number;
use super::{print_program, Model, Syntax};
use crate::graph::Program;

/// Rust: temporaries in one array, not in one `let` each: every `let` opens a
/// lexical scope, and ten thousand nested scopes (ρ = 4 laws have that many
/// operations) overflow rustc's stack when it writes debug information.
const RUST: Syntax = Syntax {
    temp: |k| format!("t[{k}]"),
    assign: |k, rhs| format!("t[{k}] = {rhs};"),
    function_prefix: "::libm::",
    // One argument reduction for both (the same kernels as `sin` and `cos`).
    sincos: Some(|s, c, a| format!("(t[{s}], t[{c}]) = ::libm::sincos({a});")),
};

fn body(program: &Program, input: &str, output: &str) -> String {
    format!(
        "let mut t = [0.0f64; {}];\n{}",
        program.instrs.len(),
        print_program(&RUST, program, input, output, "")
    )
}

fn list(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|&v| number(v)).collect();
    format!("[{}]", items.join(", "))
}

/// The module's items as source text (no inner attributes: it can be wrapped
/// in `mod NAME { … }` or included).
pub fn items(model: &Model) -> String {
    let l = model.traced.layout;
    let (n, p, dim, rho) = (l.n, l.p, l.dim, l.rho);
    let phi: Vec<String> = model.phi.iter().map(|r| list(r)).collect();
    let known: Vec<&str> = model
        .known
        .iter()
        .map(|&k| if k { "true" } else { "false" })
        .collect();
    let basis = if p > 0 {
        format!(
            "fn basis(t: f64, y: f64, q: &mut [f64; P]) {{ let ty = [t, y]; {} }}",
            body(&model.traced.basis, "ty", "q")
        )
    } else {
        "fn basis(_t: f64, _y: f64, _q: &mut [f64; P]) {}".to_string()
    };
    let sat = match model.u_max {
        Some(m) => format!(
            "let u = if u_law > {m} {{ {m} }} else if u_law < -{m} {{ -{m} }} else {{ u_law }};",
            m = number(m)
        ),
        None => "let u = u_law;".to_string(),
    };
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
const GAMMA_D: [f64; N] = {gd};
const THETA_MIN: [f64; DIM_THETA] = {tmin};
const THETA_MAX: [f64; DIM_THETA] = {tmax};
const THETA_INIT: [f64; DIM_THETA] = {tinit};
const GAMMA: [f64; DIM_THETA] = {gamma};
const KNOWN: [bool; DIM_THETA] = [{known}];

/// The algebraic law at one instant (no state is advanced).
pub fn eval(inp: &[f64; IN_LEN], out: &mut [f64; OUT_LEN]) {{
    {law}
    for j in 0..DIM_THETA {{
        out[{td} + j] = project(inp[{th} + j], THETA_MIN[j], THETA_MAX[j], KNOWN[j], GAMMA[j] * out[{tau} + j]);
    }}
}}

/// `q(y, t)`.
{basis}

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
}}

impl Default for Controller {{
    fn default() -> Self {{
        Self::new()
    }}
}}

impl Controller {{
    /// Filters at zero, θ̂ at θ_init.
    pub const fn new() -> Self {{
        Self {{ eta: [0.0; N], lambda: [0.0; N], psi: [[0.0; N]; P], theta_hat: THETA_INIT }}
    }}

    /// `eval`'s input at `(t, y, yr)` from the current state.
    pub fn input(&self, t: f64, y: f64, yr: &[f64; RHO + 1]) -> [f64; IN_LEN] {{
        let mut inp = [0.0; IN_LEN];
        inp[0] = t;
        inp[1] = y;
        for i in 0..N {{
            inp[{eta} + i] = self.eta[i];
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
    pub fn step(&mut self, t: f64, y: f64, yr: &[f64; RHO + 1]) -> Result<f64, StepError> {{
        if !t.is_finite() || !y.is_finite() || yr.iter().any(|v| !v.is_finite()) {{
            return Err(StepError::NonFiniteInput);
        }}
        let mut out = [0.0; OUT_LEN];
        eval(&self.input(t, y, yr), &mut out);
        let u_law = out[0];
        if !u_law.is_finite() || out[{td}..].iter().any(|v| !v.is_finite()) {{
            return Err(StepError::NonFiniteLaw);
        }}
        {sat}
        let mut q = [0.0; P];
        basis(t, y, &mut q);
        if q.iter().any(|v| !v.is_finite()) {{
            return Err(StepError::NonFiniteBasis);
        }}
        for j in 0..DIM_THETA {{
            let next = self.theta_hat[j] + SAMPLE_TIME * out[{td} + j];
            self.theta_hat[j] = if next > THETA_MAX[j] {{ THETA_MAX[j] }} else if next < THETA_MIN[j] {{ THETA_MIN[j] }} else {{ next }};
        }}
        advance(&mut self.eta, y, &GAMMA_EN);
        advance(&mut self.lambda, u, &GAMMA_EN);
        for j in 0..P {{
            advance(&mut self.psi[j], q[j], &GAMMA_D);
        }}
        Ok(u)
    }}
}}
"#,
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
        law = body(&model.traced.law, "inp", "out"),
        td = l.theta_dot(),
        th = l.theta(),
        tau = l.tau(),
        eta = l.eta(),
        lam = l.lambda(),
        psi = l.psi(),
        yr = l.yr(),
    )
}

/// A formatted module file `NAME.rs` (for `mod NAME;`), with its docs and the
/// lint allowances generated straight-line code needs.
pub fn emit(model: &Model) -> Result<String, String> {
    let l = model.traced.layout;
    let src = format!(
        "//! `{name}`: output-feedback adaptive robust controller generated by arc.\n\
         //! {origin}\n//!\n\
         //! n = {n}, p = {p}, dim θ = {dim}, ρ = {rho}; {live} operations in `eval`.\n\
         //! `no_std`; depends on `core` and the `libm` crate only.\n\
         #![allow(clippy::all, clippy::pedantic, unused_parens, unused_mut, unused_variables, non_snake_case, dead_code)]\n{items}",
        name = model.name,
        origin = model.origin,
        n = l.n,
        p = l.p,
        dim = l.dim,
        rho = l.rho,
        live = model.traced.law.len(),
        items = items(model),
    );
    let file = syn::parse_file(&src).map_err(|e| format!("generated Rust does not parse: {e}"))?;
    Ok(prettyplease::unparse(&file))
}
