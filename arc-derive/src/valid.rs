//! From a `plant!` declaration to a validated [`Design`] and basis.
//!
//! `read.rs` checks the local rules (sections, keys, the kind of each value,
//! every basis expression). Everything else — orders, list lengths against
//! dim θ, bounds, gains, observer, the number of steps — is checked once, by
//! [`Design::new`], whose error names a field (and an index);
//! [`Declared::locate`] puts it at that field's tokens, or at the list element
//! when an index is named.

use proc_macro2::TokenStream;
use quote::ToTokens;
use syn::Ident;

use arc_codegen::spec::BasisExprs;
use arc_core::{
    Design, DesignError, DesignSpec, Field, ObserverSpec, RobustForm, RobustSpec, StepSpec,
};

use crate::ast::PlantInput;
use crate::errors::between;
use crate::fields::{Fields, List, Observer, Step};
use crate::read::read;

/// A plant declared with `plant!`, validated.
pub(crate) struct Declared {
    /// The design.
    pub design: Design,
    /// The basis.
    pub basis: BasisExprs,
    /// `controller { sample_time }` (s).
    pub sample_time: f64,
    /// `controller { u_max }`, if given.
    pub u_max: Option<f64>,
    /// `controller { governor }` (rad/s), if given.
    pub governor: Option<f64>,
    /// `controller { output_hold }` (`Step` when absent).
    pub output_hold: arc_core::OutputHold,
    /// `controller { bake }`: the tuning folded into the code.
    pub bake: bool,
    fields: Fields,
}

impl Declared {
    /// Validate a parsed `plant!` (all local errors at once, then the design).
    pub(crate) fn new(input: &PlantInput) -> syn::Result<Declared> {
        let fields = read(input)?;
        Ok(Declared {
            design: fields.validate()?,
            basis: BasisExprs {
                exprs: fields
                    .basis_list
                    .as_ref()
                    .map_or(Vec::new(), |b| b.values.clone()),
            },
            sample_time: fields.sample_time.value,
            u_max: fields.u_max.as_ref().map(|u| u.value),
            governor: fields.governor.as_ref().map(|g| g.value),
            output_hold: fields.output_hold,
            bake: fields.bake,
            fields,
        })
    }
    /// `e` at the tokens of the field it names (the element, given an index).
    pub(crate) fn locate(&self, e: &DesignError) -> syn::Error {
        self.fields.locate(e)
    }

    /// The module's name.
    pub(crate) fn name(&self) -> &Ident {
        &self.fields.name
    }
}

impl Fields {
    /// The robust terms declared (`controller { robust = …; }`, canonical
    /// when absent).
    fn form(&self) -> RobustForm {
        self.robust
            .as_ref()
            .map_or(RobustForm::Canonical, |r| r.value)
    }

    /// The C_φ and C_θ lists given to [`Design::new`]: the declared ones for
    /// the canonical terms (a missing `c_phi` an error at its step), zero and
    /// one placeholders for the bounded terms, which refuse declared ones
    /// (they are not read).
    fn step_lists(&self, dim: usize) -> syn::Result<Vec<(Vec<f64>, Vec<f64>)>> {
        let mut errors = crate::errors::Errors::default();
        let mut out = Vec::new();
        for (i0, s) in self.steps.iter().enumerate() {
            match self.form() {
                RobustForm::Canonical => {
                    if s.c_phi.is_none() {
                        errors.at(&s.head, "`step { … }` is missing `c_phi = [...];` (dim θ entries, ≥ 0): the canonical robust terms need C_φ in every step");
                    }
                    out.push((
                        s.c_phi.as_ref().map_or(Vec::new(), |c| c.values.clone()),
                        s.c_theta.as_ref().map_or(Vec::new(), |c| c.values.clone()),
                    ));
                }
                RobustForm::Bounded => {
                    for (name, list) in [("c_phi", &s.c_phi), ("c_theta", &s.c_theta)] {
                        if let Some(l) = list {
                            errors.at(&l.loc, format!("`{name}` is not read by the bounded robust terms (`robust = \"bounded\"`): their k_is is g_i, the rate limit `adaptation {{ rate_max }}` takes the place of the C_φ/C_θ damping; remove it"));
                        }
                    }
                    let c_theta = if i0 == 0 { Vec::new() } else { vec![1.0; dim] };
                    out.push((vec![0.0; dim], c_theta));
                }
            }
        }
        errors.finish()?;
        Ok(out)
    }

    fn validate(&self) -> syn::Result<Design> {
        let p = self.basis_list.as_ref().map_or(0, |b| b.values.len());
        let dim = self
            .n
            .value
            .saturating_add(self.m.value)
            .saturating_add(1 + p);
        let lists = self.step_lists(dim)?;
        let steps: Vec<StepSpec<'_>> = self
            .steps
            .iter()
            .zip(&lists)
            .map(|(s, (c_phi, c_theta))| StepSpec {
                g: s.g.value,
                eps1: s.eps1.value,
                eps2: s.eps2.value,
                c_phi,
                c_theta,
            })
            .collect();
        let observer = match &self.observer {
            Observer::Poles(p) => ObserverSpec::Poles(&p.values),
            Observer::K(k) => ObserverSpec::Gains(&k.values),
        };
        let spec = DesignSpec {
            n: self.n.value,
            m: self.m.value,
            d: &self.d.values,
            p: self.basis_list.as_ref().map_or(0, |b| b.values.len()),
            observer,
            theta_min: &self.theta_min.values,
            theta_max: &self.theta_max.values,
            theta_init: &self.theta_init.values,
            gamma: &self.gamma.values,
            steps: &steps,
        };
        let design = Design::new(&spec).map_err(|e| self.locate(&e))?;
        let form = self.form();
        if form == RobustForm::Bounded {
            let at = self
                .robust
                .as_ref()
                .map_or(self.name.to_token_stream(), |r| r.loc.clone());
            if self.delta_bar.is_none() {
                return Err(syn::Error::new_spanned(at, "`robust = \"bounded\"` needs `controller { delta_bar = NUMBER; }`: the known bound δ̄ ≥ |Δ̄_1| of the lumped disturbance (units of ẏ), 0 if the plant is exactly in the class and starts at rest"));
            }
            if self.rate_max.is_none() {
                return Err(syn::Error::new_spanned(at, "`robust = \"bounded\"` needs `adaptation { rate_max = [...]; }`: the adaptation rate limit |θ̂'_j| ≤ rate_max[j] (dim θ entries, > 0 where gamma > 0)"));
            }
        }
        let robust = RobustSpec {
            form,
            delta_bar: self.delta_bar.as_ref().map_or(0.0, |d| d.value),
            rate_max: self.rate_max.as_ref().map_or(&[][..], |r| &r.values),
        };
        design.with_robust(&robust).map_err(|e| self.locate(&e))
    }

    fn locate(&self, e: &DesignError) -> syn::Error {
        let (field, index) = e.location();
        let mut message = e.to_string();
        let step = |i: usize| self.steps.get(i.wrapping_sub(1));
        let list_or_item = |list: &dyn ListLoc| -> TokenStream {
            match index.and_then(|i| list.items().get(i)) {
                Some(item) => item.clone(),
                None => list.loc().clone(),
            }
        };
        let mut at = match field {
            Field::N => self.n.loc.clone(),
            Field::M => self.m.loc.clone(),
            Field::D => list_or_item(&self.d),
            Field::Basis => match &self.basis_list {
                Some(b) => list_or_item(b),
                None => self.name.to_token_stream(),
            },
            Field::Poles | Field::K => match &self.observer {
                Observer::Poles(p) => list_or_item(p),
                Observer::K(k) => list_or_item(k),
            },
            Field::ThetaMin => list_or_item(&self.theta_min),
            Field::ThetaMax => list_or_item(&self.theta_max),
            Field::ThetaInit => list_or_item(&self.theta_init),
            Field::Gamma => list_or_item(&self.gamma),
            Field::G(i) => step(i).map_or(self.name.to_token_stream(), |s| s.g.loc.clone()),
            Field::Eps1(i) => step(i).map_or(self.name.to_token_stream(), |s| s.eps1.loc.clone()),
            Field::Eps2(i) => step(i).map_or(self.name.to_token_stream(), |s| s.eps2.loc.clone()),
            Field::CPhi(i) => match step(i) {
                Some(Step { c_phi: Some(c), .. }) => list_or_item(c),
                Some(s) => s.head.clone(),
                None => self.name.to_token_stream(),
            },
            Field::CTheta(i) => match step(i) {
                Some(Step {
                    c_theta: Some(c), ..
                }) => list_or_item(c),
                Some(s) => {
                    if let DesignError::ListLength { expected, .. } = e {
                        message = format!(
                            "{field}: missing: step {i} needs `c_theta = […];` with {expected} entries (dim θ)"
                        );
                    }
                    s.head.clone()
                }
                None => self.name.to_token_stream(),
            },
            Field::SampleTime => self.sample_time.loc.clone(),
            Field::UMax => self
                .u_max
                .as_ref()
                .map_or(self.name.to_token_stream(), |u| u.loc.clone()),
            Field::Robust => self
                .robust
                .as_ref()
                .map_or(self.name.to_token_stream(), |r| r.loc.clone()),
            Field::DeltaBar => self
                .delta_bar
                .as_ref()
                .map_or(self.name.to_token_stream(), |d| d.loc.clone()),
            Field::Governor => self
                .governor
                .as_ref()
                .map_or(self.name.to_token_stream(), |g| g.loc.clone()),
            Field::RateMax => match &self.rate_max {
                Some(r) => list_or_item(r),
                None => self.name.to_token_stream(),
            },
            _ => self.name.to_token_stream(),
        };
        match *e {
            // Too many entries: point at the extra ones.
            DesignError::ListLength {
                expected, found, ..
            } if found > expected => {
                if let Some(items) = self.items_of(field) {
                    at = between(&items[expected], &items[found - 1]);
                }
            }
            DesignError::StepCount { expected, found } => {
                message = format!(
                    "step: expected one `step {{ … }}` per backstepping step, ρ = n − m = {expected}, found {found}"
                );
                at = if found > expected {
                    between(&self.steps[expected].whole, &self.steps[found - 1].whole)
                } else {
                    self.steps
                        .last()
                        .map_or(self.name.to_token_stream(), |s| s.head.clone())
                };
                if found < expected {
                    message.push_str(&format!(": add {} more", expected - found));
                } else {
                    message.push_str(&format!(": remove {}", found - expected));
                }
            }
            DesignError::Bounds { index, .. } => {
                message.push_str(&format!(
                    ": need theta_min[{index}] ≤ theta_max[{index}] (equal for a known parameter)"
                ));
            }
            _ => {}
        }
        syn::Error::new_spanned(at, message)
    }

    /// The element tokens of a list field, if it is one and was given.
    fn items_of(&self, field: Field) -> Option<&[TokenStream]> {
        let step = |i: usize| self.steps.get(i.wrapping_sub(1));
        Some(match field {
            Field::D => &self.d.items,
            Field::Basis => &self.basis_list.as_ref()?.items,
            Field::Poles | Field::K => match &self.observer {
                Observer::Poles(p) => &p.items,
                Observer::K(k) => &k.items,
            },
            Field::ThetaMin => &self.theta_min.items,
            Field::ThetaMax => &self.theta_max.items,
            Field::ThetaInit => &self.theta_init.items,
            Field::Gamma => &self.gamma.items,
            Field::CPhi(i) => &step(i)?.c_phi.as_ref()?.items,
            Field::RateMax => &self.rate_max.as_ref()?.items,
            Field::CTheta(i) => &step(i)?.c_theta.as_ref()?.items,
            _ => return None,
        })
    }
}

/// A list's tokens, whatever its element type.
trait ListLoc {
    fn items(&self) -> &[TokenStream];
    fn loc(&self) -> &TokenStream;
}

impl<T> ListLoc for List<T> {
    fn items(&self) -> &[TokenStream] {
        &self.items
    }
    fn loc(&self) -> &TokenStream {
        &self.loc
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A valid ρ = 2 plant with p = 1, with `edit` applied to its source.
    fn plant(edit: impl Fn(String) -> String) -> String {
        edit(
            "pub mod demo {
                const W: f64 = 2.0;
                plant { n = 2; m = 0; d = [1.0]; basis = [(W * t).sin() * y]; }
                observer { poles = [(-20.0, 5.0), (-20.0, -5.0)]; }
                adaptation {
                    theta_min = [-3.0, -1.0, 1.0, -1.0];
                    theta_max = [0.0, 1.0, 5.0, 1.0];
                    theta_init = [-1.0, 0.0, 2.0, 0.0];
                    gamma = [1.0, 1.0, 1.0, 1.0];
                }
                step { g = 2.0; eps1 = 1.0; eps2 = 1.0; c_phi = [0.1, 0.1, 0.1, 0.1]; }
                step { g = 2.0; eps1 = 1.0; eps2 = 1.0; c_phi = [0.1, 0.1, 0.1, 0.1];
                       c_theta = [1.0, 1.0, 1.0, 1.0]; }
                controller { sample_time = 1e-3; u_max = 5.0; }
            }"
            .to_string(),
        )
    }

    fn declare(src: &str) -> syn::Result<Declared> {
        Declared::new(&syn::parse_str::<PlantInput>(src)?)
    }

    /// Every message, in order.
    fn messages(src: &str) -> Vec<String> {
        match declare(src) {
            Ok(_) => Vec::new(),
            Err(e) => e.into_iter().map(|e| e.to_string()).collect(),
        }
    }

    fn replace(from: &'static str, to: &'static str) -> impl Fn(String) -> String {
        move |s| {
            assert!(s.contains(from), "{from}");
            s.replacen(from, to, 1)
        }
    }

    #[test]
    fn a_valid_plant_gives_its_design() {
        let d = declare(&plant(|s| s)).expect("valid");
        assert_eq!(
            (
                d.design.n(),
                d.design.p(),
                d.design.dim_theta(),
                d.design.rho()
            ),
            (2, 1, 4, 2)
        );
        assert_eq!((d.sample_time, d.u_max), (1e-3, Some(5.0)));
        assert_eq!(d.name(), "demo");
        let spec = arc_codegen::expr::parse("sin(W*t)*y", &[("W".to_string(), 2.0)].into())
            .expect("parses");
        assert_eq!(d.basis.exprs, vec![spec]);
        // k from the complex pair: s² + 40 s + 425.
        assert_eq!(&d.design.k()[..2], &[40.0, 425.0]);
    }

    #[test]
    fn independent_mistakes_are_reported_together() {
        let m = messages(&plant(|s| {
            replace("eps2 = 1.0;", "eps3 = 1.0;")(s)
                .replacen("(W * t).sin() * y", "(W * t).sine() * x", 1)
                .replacen("controller { sample_time = 1e-3; u_max = 5.0; }", "", 1)
        }));
        assert_eq!(m.len(), 5, "{m:#?}");
        for start in [
            "unsupported method `.sine()`",
            "unknown name `x` (the output is `y`)",
            "missing section `controller",
            "unknown key `eps3` in `step { … }`",
            "`step { … }` is missing `eps2 = NUMBER;`",
        ] {
            assert!(m.iter().any(|m| m.starts_with(start)), "{start}: {m:#?}");
        }
    }

    #[test]
    fn sections_and_constants_have_rules() {
        let m = messages(&plant(replace("plant {", "n = 2; plant {")));
        assert_eq!(m, ["`n = …;` belongs in a section: `plant { n = …; }`"]);
        let m = messages(&plant(replace("controller {", "control {")));
        assert!(m[0].starts_with("unknown section `control`"), "{m:?}");
        let m = messages(&plant(replace(
            "observer {",
            "observer { k = [1.0, 2.0]; }\nobserver {",
        )));
        assert_eq!(m, ["`observer { … }` is given twice: merge them"]);
        let m = messages(&plant(replace("poles = [", "k = [1.0, 2.0]; poles = [")));
        assert_eq!(m, ["give either `poles = […];` or `k = […];`, not both"]);
        let m = messages(&plant(replace(
            "const W: f64 = 2.0;",
            "const W: f32 = 2.0; const sin: f64 = 1.0;",
        )));
        assert_eq!(m[0], "a constant of a plant is an `f64`");
        assert!(m[1].starts_with("`sin` cannot name a constant"), "{m:?}");
        let m = messages(&plant(replace(
            "const W: f64 = 2.0;",
            "const W: f64 = V; const V: f64 = 1.0;",
        )));
        assert!(
            m[0].starts_with("`V` is declared after this constant"),
            "{m:?}"
        );
        let m = messages(&plant(replace("n = 2;", "n = 2.0;")));
        assert!(
            m[0].starts_with("expected a non-negative integer literal"),
            "{m:?}"
        );
        let m = messages(&plant(replace("d = [1.0];", "d = 1.0;")));
        assert_eq!(m, ["expected a list `[…]` of numbers"]);
        let m = messages(&plant(replace("(-20.0, 5.0)", "(-20.0, 5.0, 1.0)")));
        assert!(m[0].starts_with("a complex pole is a pair"), "{m:?}");
    }

    #[test]
    fn design_errors_say_what_would_be_valid() {
        let m = messages(&plant(replace("theta_min = [-3.0", "theta_min = [0.5")));
        assert_eq!(
            m,
            ["adaptation.theta_min[0] = 0.5 exceeds adaptation.theta_max[0] = 0: need theta_min[0] ≤ theta_max[0] (equal for a known parameter)"]
        );
        let m = messages(&plant(replace("c_theta = [1.0, 1.0, 1.0, 1.0];", "")));
        assert_eq!(
            m,
            ["step[2].c_theta: missing: step 2 needs `c_theta = […];` with 4 entries (dim θ)"]
        );
        let m = messages(&plant(replace("(-20.0, -5.0)", "(-20.0, -6.0)")));
        assert!(m[0].starts_with("observer.poles[0]: complex pole"), "{m:?}");
        let m = messages(&plant(replace("g = 2.0;", "g = -2.0;")));
        assert_eq!(m, ["step[1].g = -2: must be > 0"]);
        let m = messages(&plant(replace(
            "gamma = [1.0, 1.0, 1.0, 1.0]",
            "gamma = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]",
        )));
        assert_eq!(
            m,
            ["adaptation.gamma: expected 4 entries (dim θ = n + m + 1 + p), found 6"]
        );
    }

    #[test]
    fn sample_time_and_limit_are_checked_at_their_tokens() {
        let expand = |src: &str| {
            crate::plant_expand(&syn::parse_str(src).expect("parses"))
                .map(|_| ())
                .map_err(|e| e.to_string())
        };
        assert_eq!(
            expand(&plant(replace("sample_time = 1e-3", "sample_time = 0.0"))),
            Err("controller.sample_time = 0: must be a positive finite number of seconds".into())
        );
        assert_eq!(
            expand(&plant(replace("u_max = 5.0", "u_max = -5.0"))),
            Err(
                "controller.u_max = -5: must be a finite number > 0 (or omitted for no limit)"
                    .into()
            )
        );
        assert_eq!(expand(&plant(|s| s)), Ok(()));
    }

    /// The plant with the bounded robust terms and a governor.
    fn bounded(s: String) -> String {
        s.replace("c_phi = [0.1, 0.1, 0.1, 0.1];", "")
            .replace("c_theta = [1.0, 1.0, 1.0, 1.0];", "")
            .replace(
                "gamma = [1.0, 1.0, 1.0, 1.0];",
                "gamma = [1.0, 1.0, 1.0, 1.0]; rate_max = [1.0, 0.5, 2.0, 0.5];",
            )
            .replace(
                "u_max = 5.0; }",
                "u_max = 5.0; robust = \"bounded\"; delta_bar = 0.1; governor = 30.0; }",
            )
    }

    #[test]
    fn a_bounded_plant_with_a_governor_gives_its_design() {
        let d = declare(&plant(bounded)).expect("valid");
        assert_eq!(d.design.robust(), RobustForm::Bounded);
        assert_eq!(d.design.delta_bar(), 0.1);
        assert_eq!(d.design.rate_max(), &[1.0, 0.5, 2.0, 0.5]);
        assert_eq!(d.governor, Some(30.0));
        assert_eq!(declare(&plant(|s| s)).expect("valid").governor, None);
    }

    #[test]
    fn the_robust_terms_and_the_governor_have_rules() {
        let one = |edit: &dyn Fn(String) -> String| {
            let m = messages(&plant(|s| edit(bounded(s))));
            assert_eq!(m.len(), 1, "{m:#?}");
            m[0].clone()
        };
        let m = one(&|s| s.replace("\"bounded\"", "\"smooth\""));
        assert!(
            m.starts_with("robust = \"smooth\": expected \"canonical\""),
            "{m}"
        );
        let m = one(&|s| s.replace("robust = \"bounded\"", "robust = bounded"));
        assert!(m.starts_with("`robust` takes a string"), "{m}");
        let m = one(&|s| s.replace(" delta_bar = 0.1;", ""));
        assert!(
            m.contains("needs `controller { delta_bar = NUMBER; }`"),
            "{m}"
        );
        let m = one(&|s| s.replace(" rate_max = [1.0, 0.5, 2.0, 0.5];", ""));
        assert!(
            m.contains("needs `adaptation { rate_max = [...]; }`"),
            "{m}"
        );
        let m = one(&|s| {
            s.replacen(
                "eps1 = 1.0; eps2 = 1.0;",
                "eps1 = 1.0; eps2 = 1.0; c_phi = [0.1, 0.1, 0.1, 0.1];",
                1,
            )
        });
        assert!(
            m.starts_with("`c_phi` is not read by the bounded robust terms"),
            "{m}"
        );
        let m = one(&|s| s.replace("delta_bar = 0.1", "delta_bar = -0.1"));
        assert!(m.starts_with("controller.delta_bar = -0.1"), "{m}");
        let m = one(&|s| s.replace("[1.0, 0.5, 2.0, 0.5]", "[1.0, 0.0, 2.0, 0.5]"));
        assert!(
            m.starts_with("adaptation.rate_max[1] = 0 but gamma[1] = 1"),
            "{m}"
        );
        let m = one(&|s| s.replace("governor = 30.0", "governor = -3.0"));
        assert!(m.starts_with("controller.governor = -3"), "{m}");
        // Canonical: a rate limit is refused, a missing c_phi named.
        let m = messages(&plant(replace(
            "gamma = [1.0, 1.0, 1.0, 1.0];",
            "gamma = [1.0, 1.0, 1.0, 1.0]; rate_max = [1.0, 1.0, 1.0, 1.0];",
        )));
        assert!(
            m.len() == 1 && m[0].starts_with("adaptation.rate_max: only the bounded"),
            "{m:?}"
        );
        let m = messages(&plant(replace("c_phi = [0.1, 0.1, 0.1, 0.1]; }", "}")));
        assert!(
            m.len() == 1 && m[0].contains("is missing `c_phi = [...];`"),
            "{m:?}"
        );
    }
}
