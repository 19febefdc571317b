//! C99 emitter: `NAME.h` and `NAME.c`.
//!
//! No allocation, no mutable globals (the tables are `static const`), `const`
//! inputs; compiles with `gcc -std=c99 -Wall -Wextra -Werror`; links with
//! `-lm`. The header declares
//!
//! - `void NAME_eval(const double *in, double *out)`: the algebraic law at one
//!   instant, `in`/`out` laid out as in [`crate::trace::Layout`]
//!   (`NAME_IN_LEN`, `NAME_OUT_LEN`; macros use the upper-cased name, e.g.
//!   `MOTOR_IN_LEN` for `motor`);
//! - `NAME_state`, `void NAME_init(NAME_state *s)` (filters zero, θ̂ = θ_init)
//!   and `int NAME_step(NAME_state *s, double t, double y, const double *yr,
//!   double *u)`: one sample of the loop; returns `NAME_OK` and writes the
//!   applied `u`, or a nonzero code with the state and `*u` untouched (a
//!   non-finite input, a `t` not after the last accepted sample's `t_last`, a
//!   non-finite law or basis), as `arc_core::Controller::step` refuses them.

use std::fmt::Write;

use super::literal::number;
use super::plan::Plan;
use super::statements::{self, PartText, Spelling};
use super::Model;
use crate::graph::Program;
use arc_core::RobustForm;

/// The two generated files.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CSource {
    /// `NAME.h`.
    pub header: String,
    /// `NAME.c`.
    pub source: String,
}

/// The suffixes of the header's macros, `NAME_H`, `NAME_N`, … (upper-cased name).
pub const MACRO_SUFFIXES: &[&str] = &[
    "H",
    "N",
    "P",
    "DIM_THETA",
    "RHO",
    "IN_LEN",
    "OUT_LEN",
    "SAMPLE_TIME",
    "OK",
    "NONFINITE_INPUT",
    "NONFINITE_LAW",
    "NONFINITE_BASIS",
    "TIME_NOT_INCREASING",
];

/// The suffixes of the public C symbols, `NAME_eval`, `NAME_state`, ….
pub const PUBLIC_SUFFIXES: &[&str] = &["eval", "init", "step", "state"];

/// The file-scope symbols of `NAME.c` that do not carry the name (all
/// `static`, plus the `ARC_NOINLINE` macro of a law in parts). None ends in
/// `_` and a [`PUBLIC_SUFFIXES`] entry, and the functions and tables are lower
/// case where the name's macros are upper case and end in a
/// [`MACRO_SUFFIXES`] entry, so no accepted `--name` can make a public symbol
/// or macro equal to one of them.
pub const INTERNAL_SYMBOLS: &[&str] = &[
    "arc_phi",
    "arc_gamma_en",
    "arc_gamma_d",
    "arc_gamma_ramp",
    "arc_theta_min",
    "arc_theta_max",
    "arc_theta_start",
    "arc_derived",
    "arc_project",
    "arc_limit_rate",
    "arc_gov_phi",
    "arc_gov_gamma",
    "arc_law",
    "arc_advance",
];

/// C: the two calls of a `sin`/`cos` pair side by side (C99 has no `sincos`;
/// gcc fuses them).
fn spelling<'a>(
    input: &'a dyn Fn(usize) -> String,
    output: &'a dyn Fn(usize) -> String,
) -> Spelling<'a> {
    Spelling {
        input,
        output,
        function_prefix: "",
        sincos: None,
    }
}

/// `double r0, r1, …;` for `regs` registers, twelve to a line.
fn registers(regs: usize, indent: &str) -> String {
    let names: Vec<String> = (0..regs).map(|r| format!("r{r}")).collect();
    names
        .chunks(12)
        .map(|c| format!("{indent}double {};\n", c.join(", ")))
        .collect()
}

/// `(void)x;` for each of `params` the statements do not touch.
fn unused(params: &[&str], text: &PartText, indent: &str) -> String {
    params
        .iter()
        .filter(|p| !text.arrays.contains(**p))
        .map(|p| format!("{indent}(void){p};\n"))
        .collect()
}

/// The law as C: `arc_law(in, out, q)` computing the program's outputs (u, z,
/// α, τ into `out`, q into `q`) and then θ̂' = Proj(Γτ); a law of several parts
/// (see [`super::plan`]) calls one `ARC_NOINLINE` function per part, which share
/// the work array `w`.
fn law(program: &Program, plan: &Plan, sp: &Spelling<'_>, projection: &str) -> String {
    let mut c =
        String::from("/* The law, and q(y, t) (computed by it anyway: the step's psi input). */\n");
    if plan.parts.len() == 1 {
        let text = statements::part(program, plan, 0, sp, "    ");
        let _ = write!(
            c,
            "static void arc_law(const double *in, double *out, double *q)\n{{\n{}{}{}{projection}}}\n\n",
            registers(plan.parts[0].regs, "    "),
            unused(&["q"], &text, "    "),
            text.text,
        );
        return c;
    }
    let count = plan.parts.len();
    c += "#if defined(__GNUC__)\n#define ARC_NOINLINE __attribute__((noinline))\n#else\n#define ARC_NOINLINE\n#endif\n\n";
    let mut calls = String::new();
    for (k, part) in plan.parts.iter().enumerate() {
        let text = statements::part(program, plan, k, sp, "    ");
        let _ = write!(
            c,
            "/* Part {} of {count} of the law (instructions {} to {}). */\n\
             static ARC_NOINLINE void arc_law_{k}(const double *in, double *restrict w, double *out, double *q)\n{{\n{}{}{}}}\n\n",
            k + 1,
            part.instrs.start,
            part.instrs.end,
            registers(part.regs, "    "),
            unused(&["in", "w", "out", "q"], &text, "    "),
            text.text,
        );
        let _ = writeln!(calls, "    arc_law_{k}(in, w, out, q);");
    }
    let _ = write!(
        c,
        "static void arc_law(const double *in, double *out, double *q)\n{{\n    double w[{}];\n{calls}{projection}}}\n\n",
        plan.work_len.max(1),
    );
    c
}

fn table(name: &str, values: &[f64]) -> String {
    let items: Vec<String> = if values.is_empty() {
        vec!["0.0".into()]
    } else {
        values.iter().map(|&v| number(v)).collect()
    };
    format!(
        "static const double {name}[{}] = {{{}}};\n",
        items.len(),
        items.join(", ")
    )
}

/// Emit `NAME.h` and `NAME.c` for `model`.
pub fn emit(model: &Model) -> CSource {
    let name = &model.name;
    let up = name.to_uppercase();
    let l = model.traced.layout;
    let (n, p, dim, rho) = (l.n, l.p, l.dim, l.rho);
    let psi_len = (p * n).max(1);
    let in_len = l.in_len();
    let law_input = |k: usize| {
        if k < in_len {
            format!("in[{k}]")
        } else {
            format!("arc_derived[{}]", k - in_len)
        }
    };
    let mut h = String::new();
    let _ = write!(
        h,
        "/* {name}.h: output-feedback adaptive robust controller generated by arc.\n \
         * {origin}\n \
         * n = {n}, p = {p}, dim theta = {dim}, rho = {rho}, sample time {ts:e} s.\n \
         * in  = [t, y, eta[{n}], lambda[{n}], psi[{p}][{n}], theta_hat[{dim}], yr[{r1}]]\n \
         * out = [u, z[{rho}], alpha[{rho}], tau[{dim}], theta_hat_dot[{dim}]] */\n\
         #ifndef {up}_H\n#define {up}_H\n\n\
         #define {up}_N {n}\n#define {up}_P {p}\n#define {up}_DIM_THETA {dim}\n#define {up}_RHO {rho}\n\
         #define {up}_IN_LEN {inl}\n#define {up}_OUT_LEN {outl}\n#define {up}_SAMPLE_TIME {ts:e}\n\n\
         /* NAME_step results. */\n\
         #define {up}_OK 0\n\
         #define {up}_NONFINITE_INPUT 1 /* t, y or yr is not finite */\n\
         #define {up}_NONFINITE_LAW 2   /* u or theta_hat_dot evaluated to a non-finite value */\n\
         #define {up}_NONFINITE_BASIS 3 /* q(y, t) is not finite */\n\
         #define {up}_TIME_NOT_INCREASING 4 /* t is not after the last accepted sample's t_last */\n\n\
         /* The filter states, the estimate (psi row by row) and the time of the last accepted\n \
         * sample (-HUGE_VAL before the first). */\n\
         typedef struct {{\n    double eta[{n}];\n    double lambda[{n}];\n    double psi[{psi_len}];\n    double theta_hat[{dim}];\n    double t_last;\n{ramp_field}{gov_fields}}} {name}_state;\n\n\
         /* The algebraic law at one instant (no state is advanced). */\n\
         void {name}_eval(const double *in, double *out);\n\
         /* Filters at zero, theta_hat at theta_init, t_last{ramp_init_note} = -HUGE_VAL. */\n\
         void {name}_init({name}_state *s);\n\
         /* One sample: yr holds y_r and its first {rho} derivatives at t. On {up}_OK, *u is the\n \
         * control to hold until the next sample; otherwise nothing changed (hold the previous\n \
         * control or apply a safe value). */\n\
         int {name}_step({name}_state *s, double t, double y, const double *yr, double *u);\n\n\
         #endif\n",
        origin = super::comment_text(&model.origin, true),
        ramp_init_note = if model.ramp_hold() { " and y_last" } else { "" },
        ramp_field = if model.ramp_hold() {
            "    double y_last; /* y of the last accepted sample (-HUGE_VAL before the first, or to restart): output_hold = \"ramp\" */\n"
        } else {
            ""
        },
        gov_fields = if model.governor.is_some() {
            format!("    double gov[{}]; /* the reference governor's deviation (e, ..., e^(rho)) */\n    int gov_started;\n", rho + 1)
        } else {
            String::new()
        },
        ts = model.sample_time,
        r1 = rho + 1,
        inl = l.in_len(),
        outl = l.out_len(),
    );

    let mut c = String::new();
    let _ = write!(
        c,
        "/* {name}.c: generated by arc; see {name}.h. */\n#include \"{name}.h\"\n#include <math.h>\n\n"
    );
    let flat_phi: Vec<f64> = model.phi.iter().flatten().copied().collect();
    c += &table("arc_phi", &flat_phi);
    c += &table("arc_gamma_en", &model.gamma_en);
    c += &table("arc_gamma_d", &model.gamma_d);
    if model.ramp_hold() {
        c += &table("arc_gamma_ramp", &model.gamma_ramp);
    }
    c += &table("arc_theta_min", &model.theta_min);
    c += &table("arc_theta_max", &model.theta_max);
    c += &table("arc_theta_start", &model.theta_init);
    let bounded = model.robust == RobustForm::Bounded;
    // A law traced with a run-time tuning reads the values derived from the
    // spec's tuning (C keeps its tuning baked in).
    if let Some(derived) = model.spec_derived().filter(|d| !d.is_empty()) {
        c += &table("arc_derived", &derived);
    }
    c += "/* Proj(Gamma tau) for one component (arc_core::theta::project). */\n\
          static double arc_project(double th, double lo, double hi, double r)\n{\n    \
          if ((th >= hi && r > 0.0) || (th <= lo && r < 0.0)) {\n        return 0.0;\n    }\n    \
          return r;\n}\n\n";
    if bounded {
        c += "/* The adaptation rate limit of the bounded robust terms (arc_core::theta::limit_rate). */\n\
              static double arc_limit_rate(double r, double max)\n{\n    \
              return r > max ? max : (r < -max ? -max : r);\n}\n\n";
    }
    let rate = |projected: String, j: usize| {
        if bounded {
            format!("arc_limit_rate({projected}, {})", number(model.rate_max[j]))
        } else {
            projected
        }
    };
    let q_out = l.q_out();
    let law_output = |j: usize| {
        if j < q_out {
            format!("out[{j}]")
        } else {
            format!("q[{}]", j - q_out)
        }
    };
    // θ̂' = Proj(Γτ), one line a parameter with the bounds and Γ as literals
    // (a known parameter's is 0, as arc_project gives it).
    let mut projection = String::new();
    for j in 0..dim {
        if model.known[j] {
            let _ = writeln!(projection, "    out[{}] = 0.0;", l.theta_dot() + j);
        } else {
            let projected = format!(
                "arc_project(in[{}], {}, {}, {} * out[{}])",
                l.theta() + j,
                number(model.theta_min[j]),
                number(model.theta_max[j]),
                number(model.gamma[j]),
                l.tau() + j,
            );
            let _ = writeln!(
                projection,
                "    out[{}] = {};",
                l.theta_dot() + j,
                rate(projected, j)
            );
        }
    }
    c += &law(
        &model.law,
        &model.plan(false),
        &spelling(&law_input, &law_output),
        &projection,
    );
    let _ = write!(
        c,
        "void {name}_eval(const double *in, double *out)\n{{\n    double q[{qlen}];\n    arc_law(in, out, q);\n}}\n\n",
        qlen = p.max(1),
    );
    let _ = write!(
        c,
        "void {name}_init({name}_state *s)\n{{\n    int i;\n    \
         for (i = 0; i < {n}; ++i) {{\n        s->eta[i] = 0.0;\n        s->lambda[i] = 0.0;\n    }}\n    \
         for (i = 0; i < {psi_len}; ++i) {{\n        s->psi[i] = 0.0;\n    }}\n    \
         for (i = 0; i < {dim}; ++i) {{\n        s->theta_hat[i] = arc_theta_start[i];\n    }}\n    \
         s->t_last = -HUGE_VAL;\n{ramp_init}{gov_init}}}\n\n",
        ramp_init = if model.ramp_hold() { "    s->y_last = -HUGE_VAL;\n" } else { "" },
        gov_init = if model.governor.is_some() {
            format!("    for (i = 0; i < {}; ++i) {{\n        s->gov[i] = 0.0;\n    }}\n    s->gov_started = 0;\n", rho + 1)
        } else {
            String::new()
        },
    );
    let sat = match model.u_max {
        Some(m) => format!(
            "    if (ua > {m}) {{\n        ua = {m};\n        saturated = 1;\n    }} else if (ua < -{m}) {{\n        ua = -{m};\n        saturated = 1;\n    }}\n",
            m = number(m)
        ),
        None => String::new(),
    };
    let gov = c_governor(model);
    let basis_call = if p > 0 {
        format!(
            "    for (j = 0; j < {p}; ++j) {{\n        if (!isfinite(q[j])) {{\n            return {up}_NONFINITE_BASIS;\n        }}\n    }}\n"
        )
    } else {
        "    q[0] = 0.0;\n".to_string()
    };
    let _ = write!(
        c,
        "/* x <- Phi x + g w, summed as arc_core::filter::Zoh::advance. */\n\
         static void arc_advance(double *x, double w, const double *g)\n{{\n    double next[{n}];\n    int i, j;\n    \
         for (i = 0; i < {n}; ++i) {{\n        double acc = g[i] * w;\n        \
         for (j = 0; j < {n}; ++j) {{\n            acc += arc_phi[i * {n} + j] * x[j];\n        }}\n        next[i] = acc;\n    }}\n    \
         for (i = 0; i < {n}; ++i) {{\n        x[i] = next[i];\n    }}\n}}\n\n\
         int {name}_step({name}_state *s, double t, double y, const double *yr, double *u)\n{{\n    \
         double in[{inl}];\n    double out[{outl}];\n    double q[{qlen}];\n    double ua;\n    int saturated = 0;\n    int i, j;\n{ramp_decl}{gov_decl}    \
         in[0] = t;\n    in[1] = y;\n    {ramp_dy}\
         for (i = 0; i < {n}; ++i) {{\n        in[{eta} + i] = s->eta[i]{ramp_input};\n        in[{lam} + i] = s->lambda[i];\n    }}\n    \
         for (i = 0; i < {pn}; ++i) {{\n        in[{psi} + i] = s->psi[i];\n    }}\n    \
         for (i = 0; i < {dim}; ++i) {{\n        in[{th} + i] = s->theta_hat[i];\n    }}\n    \
         for (i = 0; i <= {rho}; ++i) {{\n        in[{yr} + i] = yr[i];\n    }}\n{gov_pre}    \
         if (!isfinite(t) || !isfinite(y)) {{\n        return {up}_NONFINITE_INPUT;\n    }}\n    \
         for (i = 0; i <= {rho}; ++i) {{\n        if (!isfinite(yr[i])) {{\n            return {up}_NONFINITE_INPUT;\n        }}\n    }}\n    \
         if (!(t > s->t_last)) {{\n        return {up}_TIME_NOT_INCREASING;\n    }}\n    \
         arc_law(in, out, q);\n    \
         if (!isfinite(out[0])) {{\n        return {up}_NONFINITE_LAW;\n    }}\n    \
         for (j = 0; j < {dim}; ++j) {{\n        if (!isfinite(out[{td} + j])) {{\n            return {up}_NONFINITE_LAW;\n        }}\n    }}\n    \
         ua = out[0];\n{sat}{basis_call}    \
         for (j = 0; j < {dim}; ++j) {{\n        \
         double next = s->theta_hat[j] + {ts} * out[{td} + j];\n        \
         {hold}\
         s->theta_hat[j] = next > arc_theta_max[j] ? arc_theta_max[j] : (next < arc_theta_min[j] ? arc_theta_min[j] : next);\n    }}\n    {ramp_commit}\
         arc_advance(s->eta, y, arc_gamma_en);\n    arc_advance(s->lambda, ua, arc_gamma_en);\n    \
         for (j = 0; j < {p}; ++j) {{\n        arc_advance(s->psi + j * {n}, q[j], arc_gamma_d);\n    }}\n    \
         s->t_last = t;\n{gov_post}    (void)saturated;\n    *u = ua;\n    return {up}_OK;\n}}\n",
        inl = l.in_len(),
        outl = l.out_len(),
        qlen = p.max(1),
        ramp_decl = if model.ramp_hold() { "    double dy;\n" } else { "" },
        ramp_dy = if model.ramp_hold() { "dy = isfinite(s->y_last) ? y - s->y_last : 0.0;\n    " } else { "" },
        ramp_input = if model.ramp_hold() { " + arc_gamma_ramp[i] * dy" } else { "" },
        ramp_commit = if model.ramp_hold() {
            format!("for (i = 0; i < {n}; ++i) {{\n        s->eta[i] += arc_gamma_ramp[i] * dy;\n    }}\n    s->y_last = y;\n    ")
        } else {
            String::new()
        },
        eta = l.eta(),
        lam = l.lambda(),
        psi = l.psi(),
        pn = p * n,
        th = l.theta(),
        yr = l.yr(),
        td = l.theta_dot(),
        ts = number(model.sample_time),
        gov_decl = gov.decl,
        gov_pre = gov.pre,
        gov_post = gov.post,
        hold = if model.governor.is_some() {
            "if (saturated) {\n            continue; /* theta_hat is held on a saturated sample */\n        }\n        "
        } else {
            ""
        },
    );
    if let Some(g) = &model.governor {
        let flat: Vec<f64> = (0..=rho).flat_map(|i| g.phi_row(i).to_vec()).collect();
        let tables = table("arc_gov_phi", &flat) + &table("arc_gov_gamma", g.gamma());
        let anchor = "/* Proj(Gamma tau) for one component";
        c = c.replacen(anchor, &format!("{tables}{anchor}"), 1);
    }
    CSource {
        header: h,
        source: c,
    }
}

/// The reference governor's parts of the generated step (empty without one).
struct CGovernor {
    decl: String,
    pre: String,
    post: String,
}

fn c_governor(model: &Model) -> CGovernor {
    let l = model.traced.layout;
    let (rho, yr) = (l.rho, l.yr());
    if model.governor.is_none() {
        return CGovernor {
            decl: String::new(),
            pre: String::new(),
            post: String::new(),
        };
    }
    let r1 = rho + 1;
    CGovernor {
        decl: format!("    double gov[{r1}];\n    double gnext[{r1}];\n"),
        pre: format!(
            "    /* The governed reference (started at the plant, at rest, on the first sample). */\n    \
             for (i = 0; i < {r1}; ++i) {{\n        gov[i] = s->gov_started ? s->gov[i] : -yr[i];\n    }}\n    \
             if (!s->gov_started) {{\n        gov[0] = y - yr[0];\n    }}\n    \
             for (i = 0; i < {r1}; ++i) {{\n        in[{yr} + i] = yr[i] + gov[i];\n    }}\n"
        ),
        post: format!(
            "    /* The governor: x <- Phi_g x + Gamma_g sigma (y - y_r), sigma = 1 on a saturated sample. */\n    \
             for (i = 0; i < {r1}; ++i) {{\n        double acc = arc_gov_gamma[i] * (saturated ? y - yr[0] : 0.0);\n        \
             for (j = 0; j < {r1}; ++j) {{\n            acc += arc_gov_phi[i * {r1} + j] * gov[j];\n        }}\n        gnext[i] = acc;\n    }}\n    \
             for (i = 0; i < {r1}; ++i) {{\n        s->gov[i] = gnext[i];\n    }}\n    s->gov_started = 1;\n"
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_name_can_reach_an_internal_symbol() {
        // `NAME_suffix` equals an internal symbol only if the symbol ends in
        // `_suffix`; macros are upper case, the internal symbols lower case.
        for sym in INTERNAL_SYMBOLS {
            for suffix in PUBLIC_SUFFIXES {
                assert!(
                    !sym.ends_with(&format!("_{suffix}")),
                    "{sym} ends in _{suffix}"
                );
            }
            assert_eq!(sym.to_lowercase(), *sym);
        }
    }
}
