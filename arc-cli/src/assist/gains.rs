//! A design's gains as owned values, to change and rebuild, and as TOML.

use std::fmt::Write;

use arc_core::theta::param_name;
use arc_core::{Design, ObserverSpec, StepSpec};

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
