//! The spec's choice of robust terms: `[controller] robust`, `delta_bar`,
//! `[adaptation] rate_max`, and which step fields each form reads.
//!
//! ```toml
//! [controller]
//! robust = "bounded"      # or "canonical" (the default)
//! delta_bar = 0.0         # δ̄ ≥ |Δ̄_1|, units of ẏ (required by "bounded")
//! [adaptation]
//! rate_max = [...]        # |θ̂'_j| ≤ θ̇_M,j (required by "bounded", dim θ entries)
//! ```
//!
//! The canonical terms need `c_phi` in every step and `c_theta` from step 2;
//! the bounded terms have no C_φ/C_θ nonlinear damping (the rate limit
//! replaces it), so they refuse those lists instead of ignoring them.

use arc_core::{Design, DesignError, RobustForm, RobustSpec};

use super::error::{at, SpecError};
use super::file::SpecFile;

/// The form named by `[controller] robust` (canonical when absent); an
/// unknown name is an error at its value.
pub(super) fn form(src: &str, file: &SpecFile, errors: &mut Vec<SpecError>) -> RobustForm {
    let Some(name) = file
        .controller
        .as_ref()
        .and_then(|c| c.get_ref().robust.as_ref())
    else {
        return RobustForm::Canonical;
    };
    RobustForm::from_name(name.get_ref()).unwrap_or_else(|| {
        errors.push(at(
            src,
            name.span(),
            "controller.robust",
            format!(
                "controller.robust = {:?}: expected \"canonical\" (the paper's terms, the default) or \"bounded\" (magnitude-bounded terms with a known δ̄ and an adaptation rate limit)",
                name.get_ref()
            ),
        ));
        RobustForm::Canonical
    })
}

/// The C_φ and C_θ lists the steps give to [`arc_core::Design::new`]: the
/// spec's own for the canonical terms (each missing one an error), zero and
/// one placeholders of `dim` entries for the bounded terms (each given one an
/// error: they are not read). `None` where an error was pushed.
pub(super) fn step_lists(
    src: &str,
    file: &SpecFile,
    form: RobustForm,
    dim: usize,
    errors: &mut Vec<SpecError>,
) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut out = Vec::new();
    for (i0, step) in file.step.get_ref().iter().enumerate() {
        let (i, s) = (i0 + 1, step.get_ref());
        match form {
            RobustForm::Canonical => {
                let c_phi = match &s.c_phi {
                    Some(c) => c.get_ref().clone(),
                    None => {
                        errors.push(at(
                            src,
                            step.span(),
                            format!("step[{i}].c_phi"),
                            format!("step[{i}].c_phi: missing: the canonical robust terms need the C_φ diagonal (dim θ entries ≥ 0) in every step"),
                        ));
                        Vec::new()
                    }
                };
                let c_theta = s
                    .c_theta
                    .as_ref()
                    .map_or(Vec::new(), |c| c.get_ref().clone());
                out.push((c_phi, c_theta));
            }
            RobustForm::Bounded => {
                for (name, given) in [
                    ("c_phi", s.c_phi.as_ref().map(|c| c.span())),
                    ("c_theta", s.c_theta.as_ref().map(|c| c.span())),
                ] {
                    if let Some(span) = given {
                        errors.push(at(
                            src,
                            span,
                            format!("step[{i}].{name}"),
                            format!("step[{i}].{name}: not read by the bounded robust terms (controller.robust = \"bounded\"): their k_is is g_i, the adaptation rate limit adaptation.rate_max takes the place of the C_φ/C_θ damping; remove the list"),
                        ));
                    }
                }
                let c_theta = if i == 1 { Vec::new() } else { vec![1.0; dim] };
                out.push((vec![0.0; dim], c_theta));
            }
        }
    }
    out
}

/// `design` with the spec's robust terms (an error names `delta_bar`,
/// `rate_max` or `robust` when a rule of [`Design::with_robust`] fails, via
/// `locate`).
pub(super) fn apply(
    src: &str,
    file: &SpecFile,
    design: Design,
    form: RobustForm,
    locate: &dyn Fn(&DesignError) -> SpecError,
) -> Result<Design, SpecError> {
    let controller = file.controller.as_ref().map(|c| c.get_ref());
    let delta_bar = controller.and_then(|c| c.delta_bar.as_ref());
    let rate_max = file.adaptation.get_ref().rate_max.as_ref();
    if form == RobustForm::Bounded {
        let robust_span = controller
            .and_then(|c| c.robust.as_ref())
            .map_or(0..0, |r| r.span());
        if delta_bar.is_none() {
            return Err(at(
                src,
                robust_span,
                "controller.delta_bar",
                "controller.delta_bar: missing: the bounded robust terms attenuate a known bound δ̄ ≥ |Δ̄_1| of the lumped disturbance (units of ẏ: output disturbance, its derivative, the unmodelled Δ̃ through the observer); give it, 0 if the plant is exactly in the class and starts at rest",
            ));
        }
        if rate_max.is_none() {
            return Err(at(
                src,
                file.adaptation.span(),
                "adaptation.rate_max",
                "adaptation.rate_max: missing: the bounded robust terms limit the adaptation to |θ̂'_j| ≤ rate_max[j] (dim θ entries, > 0 where gamma > 0) and attenuate the estimate's motion within that limit",
            ));
        }
    }
    let spec = RobustSpec {
        form,
        delta_bar: delta_bar.map_or(0.0, |d| *d.get_ref()),
        rate_max: rate_max.map_or(&[][..], |r| r.get_ref()),
    };
    design.with_robust(&spec).map_err(|e| locate(&e))
}

#[cfg(test)]
mod tests {
    use crate::spec::Spec;
    use arc_core::theorem::theorem1_condition;
    use arc_core::RobustForm;

    /// A ρ = 2 bounded spec; `edit` rewrites it.
    fn src(edit: impl Fn(String) -> String) -> String {
        edit(
            r#"
[plant]
n = 2
m = 0
d = [1.0]
[observer]
poles = [-5.0, -6.0]
[adaptation]
theta_min  = [-2.0, 0.0, 0.5]
theta_max  = [0.0, 0.0, 2.0]
theta_init = [-1.0, 0.0, 1.0]
gamma      = [1.0, 0.0, 1.0]
rate_max   = [0.5, 0.0, 0.25]
[[step]]
g = 2.0
eps1 = 0.1
eps2 = 0.2
[[step]]
g = 3.0
eps1 = 1.0
eps2 = 2.0
[controller]
robust = "bounded"
delta_bar = 0.05
"#
            .to_string(),
        )
    }

    /// The single error of `text`: (field, line, message).
    fn error(text: &str) -> (String, usize, String) {
        let e = Spec::parse(text).expect_err("an error");
        assert_eq!(e.errors.len(), 1, "{e}");
        let e = &e.errors[0];
        (e.field.clone(), e.line, e.message.clone())
    }

    fn line_of(text: &str, needle: &str) -> usize {
        text.lines()
            .position(|l| l.contains(needle))
            .expect("needle")
            + 1
    }

    #[test]
    fn a_bounded_spec_is_read_with_its_values() {
        let spec = Spec::parse(&src(|s| s)).expect("valid");
        let d = &spec.design;
        assert_eq!(d.robust(), RobustForm::Bounded);
        assert_eq!(d.delta_bar(), 0.05);
        assert_eq!(d.rate_max(), &[0.5, 0.0, 0.25]);
        // No C_φ/C_θ damping and no Theorem 1 condition on them.
        assert!((1..=2).all(|i| d.step(i).c_phi.iter().all(|&c| c == 0.0)));
        assert_eq!(theorem1_condition(d).count(), 0);
        // The canonical default: no robust key.
        let canonical = src(|s| {
            s.replace("robust = \"bounded\"\n", "")
                .replace("rate_max   = [0.5, 0.0, 0.25]\n", "")
                .replace("eps2 = 0.2\n", "eps2 = 0.2\nc_phi = [0.9, 0.0, 0.9]\n")
                .replace(
                    "eps2 = 2.0\n",
                    "eps2 = 2.0\nc_phi = [0.9, 0.0, 0.9]\nc_theta = [1.0, 0.0, 1.0]\n",
                )
        });
        let spec = Spec::parse(&canonical).expect("canonical");
        assert_eq!(spec.design.robust(), RobustForm::Canonical);
        assert_eq!(spec.design.delta_bar(), 0.05);
    }

    #[test]
    fn each_rule_of_the_robust_terms_names_its_field() {
        let cases: Vec<(String, &str, &str, &str)> = vec![
            (
                src(|s| s.replace("\"bounded\"", "\"tanh\"")),
                "controller.robust",
                "robust = \"tanh\"",
                "expected \"canonical\"",
            ),
            (
                src(|s| s.replace("delta_bar = 0.05\n", "")),
                "controller.delta_bar",
                "robust = ",
                "missing",
            ),
            (
                src(|s| s.replace("delta_bar = 0.05", "delta_bar = -1.0")),
                "controller.delta_bar",
                "delta_bar = -1.0",
                "≥ 0",
            ),
            (
                src(|s| s.replace("rate_max   = [0.5, 0.0, 0.25]\n", "")),
                "adaptation.rate_max",
                "[adaptation]",
                "missing",
            ),
            (
                src(|s| s.replace("[0.5, 0.0, 0.25]", "[0.0, 0.0, 0.25]")),
                "adaptation.rate_max[0]",
                "rate_max   =",
                "could never move",
            ),
            (
                src(|s| s.replace("[0.5, 0.0, 0.25]", "[0.5, 0.25]")),
                "adaptation.rate_max",
                "rate_max   =",
                "expected 3 entries",
            ),
            (
                src(|s| s.replace("eps2 = 2.0\n", "eps2 = 2.0\nc_theta = [1.0, 0.0, 1.0]\n")),
                "step[2].c_theta",
                "c_theta = ",
                "not read by the bounded robust terms",
            ),
            (
                src(|s| {
                    s.replace("robust = \"bounded\"\n", "").replace(
                        "eps2 = 2.0\n",
                        "eps2 = 2.0\nc_phi = [0.9, 0.0, 0.9]\nc_theta = [1.0, 0.0, 1.0]\n",
                    )
                }),
                "step[1].c_phi",
                "[[step]]",
                "missing",
            ),
            (
                src(|s| {
                    s.replace("robust = \"bounded\"\n", "")
                        .replace("eps2 = 0.2\n", "eps2 = 0.2\nc_phi = [0.9, 0.0, 0.9]\n")
                        .replace(
                            "eps2 = 2.0\n",
                            "eps2 = 2.0\nc_phi = [0.9, 0.0, 0.9]\nc_theta = [1.0, 0.0, 1.0]\n",
                        )
                }),
                "adaptation.rate_max",
                "rate_max   =",
                "only the bounded robust terms",
            ),
            (
                src(|s| s + "governor = 0.0\n"),
                "controller.governor",
                "governor = 0.0",
                "bandwidth",
            ),
        ];
        for (text, field, line_needle, message) in cases {
            let (f, line, m) = error(&text);
            assert_eq!(f, field, "{m}");
            assert_eq!(line, line_of(&text, line_needle), "{field}: {m}");
            assert!(m.contains(message), "{field}: {m:?} lacks {message:?}");
        }
    }
}
