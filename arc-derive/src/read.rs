//! Reading a `plant!` body: which sections and keys exist (each known, given
//! once, the required ones present) and the value of each key. Every
//! independent mistake is recorded before giving up.

use proc_macro2::TokenStream;
use quote::ToTokens;

use crate::ast::{Entry, Item, PlantInput, Section};
use crate::errors::{range, Errors};
use arc_core::RobustForm;

use crate::fields::{constants, integer, At, Fields, Observer, Step, Values};

/// Sections, their keys, and how each key's value is written (for messages).
const SECTIONS: &[(&str, &[(&str, &str)])] = &[
    (
        "plant",
        &[
            ("n", "`n = INTEGER;` (deg A, ≥ 2)"),
            ("m", "`m = INTEGER;` (deg B, ≤ n − 2)"),
            ("d", "`d = [d_l, …, d_0];` (D(s), highest power first)"),
            ("basis", "`basis = [q_1, …, q_p];` (expressions in y, t and the reference yr, yr1, yr2)"),
        ],
    ),
    (
        "observer",
        &[
            (
                "poles",
                "`poles = [p_1, …, p_n];` (real, or (re, im) pairs)",
            ),
            ("k", "`k = [k_1, …, k_n];`"),
        ],
    ),
    (
        "adaptation",
        &[
            ("theta_min", "`theta_min = [...];` (dim θ entries)"),
            ("theta_max", "`theta_max = [...];` (dim θ entries)"),
            ("theta_init", "`theta_init = [...];` (dim θ entries)"),
            ("gamma", "`gamma = [...];` (dim θ entries, ≥ 0)"),
            (
                "rate_max",
                "`rate_max = [...];` (dim θ entries; bounded robust terms only)",
            ),
        ],
    ),
    (
        "step",
        &[
            ("g", "`g = NUMBER;` (> 0)"),
            ("eps1", "`eps1 = NUMBER;` (> 0)"),
            ("eps2", "`eps2 = NUMBER;` (> 0)"),
            (
                "c_phi",
                "`c_phi = [...];` (dim θ entries, ≥ 0; canonical robust terms only)",
            ),
            ("c_theta", "`c_theta = [...];` (dim θ entries; steps 2..ρ)"),
        ],
    ),
    (
        "controller",
        &[
            ("sample_time", "`sample_time = SECONDS;`"),
            ("u_max", "`u_max = NUMBER;` (optional actuator limit)"),
            (
                "bake",
                "`bake = true;` (optional: fold the tuning into the code)",
            ),
            (
                "robust",
                "`robust = \"canonical\";` or `\"bounded\"` (optional: the robust terms)",
            ),
            (
                "delta_bar",
                "`delta_bar = NUMBER;` (≥ 0, the bound of |Δ̄_1|; bounded robust terms)",
            ),
            (
                "governor",
                "`governor = RAD_PER_S;` (optional: the reference governor's bandwidth, saturation recovery)",
            ),
            (
                "output_hold",
                "`output_hold = \"step\";` or `\"ramp\"` (optional: how the filters see y between samples)",
            ),
        ],
    ),
];

fn section_names() -> String {
    let names: Vec<String> = SECTIONS
        .iter()
        .map(|(s, _)| format!("`{s} {{ … }}`"))
        .collect();
    names.join(", ")
}

/// The section a key belongs to.
fn home_of(key: &str) -> Option<&'static str> {
    SECTIONS
        .iter()
        .find(|(_, keys)| keys.iter().any(|(k, _)| *k == key))
        .map(|(s, _)| *s)
}

/// One section's entries by key, with unknown and repeated keys reported.
struct Keys<'a> {
    section: &'static str,
    head: TokenStream,
    entries: Vec<(&'static str, &'a Entry)>,
}

impl<'a> Keys<'a> {
    fn new(section: &'a Section, name: &'static str, errors: &mut Errors) -> Self {
        let keys = SECTIONS.iter().find(|(s, _)| *s == name).expect("known").1;
        let mut entries: Vec<(&'static str, &Entry)> = Vec::new();
        for e in &section.entries {
            let key = e.key.to_string();
            match keys.iter().find(|(k, _)| *k == key) {
                Some((k, _)) if entries.iter().any(|(seen, _)| seen == k) => errors.at(
                    &e.key,
                    format!("`{key}` is given twice in `{name} {{ … }}`: keep one"),
                ),
                Some((k, _)) => entries.push((k, e)),
                None => match home_of(&key) {
                    Some(home) => errors.at(
                        &e.key,
                        format!("`{key}` belongs in `{home} {{ … }}`, not in `{name} {{ … }}`"),
                    ),
                    None => {
                        let valid: Vec<&str> = keys.iter().map(|(k, _)| *k).collect();
                        errors.at(
                            &e.key,
                            format!(
                                "unknown key `{key}` in `{name} {{ … }}`: expected {}",
                                valid.join(", ")
                            ),
                        )
                    }
                },
            }
        }
        Keys {
            section: name,
            head: section.name.to_token_stream(),
            entries,
        }
    }

    fn get(&self, key: &str) -> Option<&'a Entry> {
        self.entries
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, e)| *e)
    }

    fn required(&self, key: &str, errors: &mut Errors) -> Option<&'a Entry> {
        let e = self.get(key);
        if e.is_none() {
            let form = SECTIONS
                .iter()
                .find(|(s, _)| *s == self.section)
                .and_then(|(_, keys)| keys.iter().find(|(k, _)| *k == key))
                .map_or("", |(_, f)| f);
            errors.at(
                &self.head,
                format!("`{} {{ … }}` is missing {form}", self.section),
            );
        }
        e
    }
}

/// The fields of `input`, or every local mistake in it.
pub(crate) fn read(input: &PlantInput) -> syn::Result<Fields> {
    let mut errors = Errors::default();
    let constants = constants(input, &mut errors);
    let vals = Values {
        constants: &constants,
    };

    // Sections: each known one once (step: any number), in any order.
    let mut found: Vec<(&'static str, &Section)> = Vec::new();
    for item in &input.items {
        match item {
            Item::Const(_) => {}
            Item::Stray(e) => {
                let key = e.key.to_string();
                let msg = match home_of(&key) {
                    Some(home) => {
                        format!("`{key} = …;` belongs in a section: `{home} {{ {key} = …; }}`")
                    }
                    None => format!(
                        "`{key} = …;` outside a section: expected {} or `const NAME: f64 = …;`",
                        section_names()
                    ),
                };
                errors.at(&e.key, msg);
            }
            Item::Section(s) => {
                let name = s.name.to_string();
                match SECTIONS.iter().find(|(n, _)| *n == name) {
                    None => errors.at(
                        &s.name,
                        format!(
                            "unknown section `{name}`: expected {} or `const NAME: f64 = …;`",
                            section_names()
                        ),
                    ),
                    Some((n, _)) if *n != "step" && found.iter().any(|(f, _)| f == n) => {
                        errors.at(&s.name, format!("`{n} {{ … }}` is given twice: merge them"))
                    }
                    Some((n, _)) => found.push((n, s)),
                }
            }
        }
    }
    let section = |name: &str, errors: &mut Errors, form: &str| {
        let s = found.iter().find(|(n, _)| *n == name).map(|(_, s)| *s);
        if s.is_none() {
            errors.at(
                &input.name,
                format!("missing section `{name} {{ {form} }}`"),
            );
        }
        s
    };
    let plant = section("plant", &mut errors, "n = …; m = …; d = […]; basis = […];");
    let observer = section("observer", &mut errors, "poles = […]; /* or k = […]; */");
    let adaptation = section(
        "adaptation",
        &mut errors,
        "theta_min = […]; theta_max = […]; theta_init = […]; gamma = […];",
    );
    let controller = found
        .iter()
        .find(|(n, _)| *n == "controller")
        .map(|(_, s)| *s);
    if controller.is_none() {
        errors.at(
            &input.name,
            "missing section `controller { sample_time = SECONDS; }`: the specialised loop is discretised for its sample time at compile time",
        );
    }

    // Fields: every value that is there is checked, so that independent
    // mistakes are reported together.
    let plant_keys = plant.map(|s| Keys::new(s, "plant", &mut errors));
    let n = plant_keys
        .as_ref()
        .and_then(|k| k.required("n", &mut errors))
        .and_then(|e| errors.take(integer(&e.value, "the plant order n = deg A ≥ 2")));
    let m = plant_keys
        .as_ref()
        .and_then(|k| k.required("m", &mut errors))
        .and_then(|e| errors.take(integer(&e.value, "the numerator degree m = deg B ≤ n − 2")));
    let d = plant_keys
        .as_ref()
        .and_then(|k| k.required("d", &mut errors))
        .and_then(|e| errors.take(vals.numbers(&e.value)));
    let basis_list = plant_keys
        .as_ref()
        .and_then(|k| k.get("basis"))
        .map(|e| errors.take(vals.basis(&e.value)));

    let observer_keys = observer.map(|s| Keys::new(s, "observer", &mut errors));
    let observer_value = observer_keys.as_ref().and_then(|k| {
        match (k.get("poles"), k.get("k")) {
            (Some(_), Some(g)) => {
                errors.at(&g.key, "give either `poles = […];` or `k = […];`, not both");
                None
            }
            (Some(p), None) => errors.take(vals.poles(&p.value)).map(Observer::Poles),
            (None, Some(g)) => errors.take(vals.numbers(&g.value)).map(Observer::K),
            (None, None) => {
                errors.at(
                    &k.head,
                    "`observer { … }` needs `poles = […];` (real numbers or `(re, im)` pairs) or `k = [k_1, …, k_n];`",
                );
                None
            }
        }
    });

    let ad_keys = adaptation.map(|s| Keys::new(s, "adaptation", &mut errors));
    let mut ad_list = |key: &str| {
        ad_keys
            .as_ref()
            .and_then(|k| k.required(key, &mut errors))
            .and_then(|e| errors.take(vals.numbers(&e.value)))
    };
    let theta_min = ad_list("theta_min");
    let theta_max = ad_list("theta_max");
    let theta_init = ad_list("theta_init");
    let gamma = ad_list("gamma");
    let rate_max = ad_keys
        .as_ref()
        .and_then(|k| k.get("rate_max"))
        .map(|e| errors.take(vals.numbers(&e.value)));

    let mut steps = Vec::new();
    for s in found.iter().filter(|(n, _)| *n == "step").map(|(_, s)| *s) {
        let keys = Keys::new(s, "step", &mut errors);
        let mut num = |key: &str| {
            keys.required(key, &mut errors)
                .and_then(|e| errors.take(vals.number(&e.value)))
        };
        let (g, eps1, eps2) = (num("g"), num("eps1"), num("eps2"));
        // Whether c_phi is needed depends on the robust terms (checked with
        // the design).
        let c_phi = keys
            .get("c_phi")
            .map(|e| errors.take(vals.numbers(&e.value)));
        let c_theta = keys
            .get("c_theta")
            .map(|e| errors.take(vals.numbers(&e.value)));
        let whole = range(s.name.span(), s.brace.span.close());
        // A `None` has recorded its error.
        if let (Some(g), Some(eps1), Some(eps2), Some(c_phi), Some(c_theta)) = (
            g,
            eps1,
            eps2,
            c_phi.map_or(Some(None), |c| c.map(Some)),
            c_theta.map_or(Some(None), |c| c.map(Some)),
        ) {
            steps.push(Step {
                head: s.name.to_token_stream(),
                whole,
                g,
                eps1,
                eps2,
                c_phi,
                c_theta,
            });
        }
    }

    let controller_keys = controller.map(|s| Keys::new(s, "controller", &mut errors));
    let sample_time = controller_keys
        .as_ref()
        .and_then(|k| k.required("sample_time", &mut errors))
        .and_then(|e| errors.take(vals.number(&e.value)));
    let u_max = controller_keys
        .as_ref()
        .and_then(|k| k.get("u_max"))
        .map(|e| errors.take(vals.number(&e.value)));

    let bake = match controller_keys.as_ref().and_then(|k| k.get("bake")) {
        None => false,
        Some(e) => match &e.value {
            syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Bool(b),
                ..
            }) => b.value,
            other => {
                errors.at(
                    other,
                    "`bake` takes `true` (the tuning folded into the code) or `false` (the default: a run-time `Tuning`)",
                );
                false
            }
        },
    };

    let robust = controller_keys
        .as_ref()
        .and_then(|k| k.get("robust"))
        .map(|e| match &e.value {
            syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Str(name),
                ..
            }) => match RobustForm::from_name(&name.value()) {
                Some(form) => Some(At {
                    value: form,
                    loc: e.value.to_token_stream(),
                }),
                None => {
                    errors.at(name, format!("robust = {:?}: expected \"canonical\" (the paper's terms, the default) or \"bounded\" (magnitude-bounded terms with a known δ̄ and an adaptation rate limit)", name.value()));
                    None
                }
            },
            other => {
                errors.at(
                    other,
                    "`robust` takes a string: \"canonical\" (the default) or \"bounded\"",
                );
                None
            }
        });
    let output_hold = controller_keys
        .as_ref()
        .and_then(|k| k.get("output_hold"))
        .map(|e| match &e.value {
            syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Str(name),
                ..
            }) => {
                let hold = arc_core::OutputHold::from_name(&name.value());
                if hold.is_none() {
                    errors.at(
                        name,
                        format!(
                            "output_hold = {:?}: {}",
                            name.value(),
                            arc_core::OutputHold::EXPECTED
                        ),
                    );
                }
                hold
            }
            other => {
                errors.at(
                    other,
                    "`output_hold` takes a string: \"step\" (the default) or \"ramp\"",
                );
                None
            }
        });
    let delta_bar = controller_keys
        .as_ref()
        .and_then(|k| k.get("delta_bar"))
        .map(|e| errors.take(vals.number(&e.value)));
    let governor = controller_keys
        .as_ref()
        .and_then(|k| k.get("governor"))
        .map(|e| {
            errors.take(vals.number(&e.value)).and_then(|g| {
                if g.value > 0.0 {
                    Some(g)
                } else {
                    errors.at(
                        &e.value,
                        arc_core::DesignError::Governor { value: g.value }.to_string(),
                    );
                    None
                }
            })
        });

    errors.finish()?;
    // Every `None` above recorded an error, so all are present here.
    let missing = || syn::Error::new_spanned(&input.name, "internal: a field is missing");
    let basis_list = basis_list.map(|b| b.ok_or_else(missing)).transpose()?;
    let u_max = u_max.map(|u| u.ok_or_else(missing)).transpose()?;
    let rate_max = rate_max.map(|u| u.ok_or_else(missing)).transpose()?;
    let robust = robust.map(|u| u.ok_or_else(missing)).transpose()?;
    let delta_bar = delta_bar.map(|u| u.ok_or_else(missing)).transpose()?;
    let governor = governor.map(|u| u.ok_or_else(missing)).transpose()?;
    let output_hold = output_hold.map(|u| u.ok_or_else(missing)).transpose()?;
    let (n, m, d) = (
        n.ok_or_else(missing)?,
        m.ok_or_else(missing)?,
        d.ok_or_else(missing)?,
    );
    let observer_value = observer_value.ok_or_else(missing)?;
    let sample_time = sample_time.ok_or_else(missing)?;
    Ok(Fields {
        name: input.name.clone(),
        n,
        m,
        d,
        basis_list,
        observer: observer_value,
        theta_min: theta_min.ok_or_else(missing)?,
        theta_max: theta_max.ok_or_else(missing)?,
        theta_init: theta_init.ok_or_else(missing)?,
        gamma: gamma.ok_or_else(missing)?,
        rate_max,
        steps,
        sample_time,
        u_max,
        bake,
        robust,
        delta_bar,
        governor,
        output_hold: output_hold.unwrap_or_default(),
    })
}
