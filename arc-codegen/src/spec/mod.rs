//! Spec files (docs/guide/spec.md): read, validate, and turn into a [`Design`] and a
//! basis.
//!
//! Every rule is checked once, by [`arc_core::Design::new`] (plant class,
//! observer, θ lists, steps) and by the expression parser (basis); this module
//! adds the TOML location of the field each error names. Where several
//! independent problems exist (bad basis expressions, bad constant names) they
//! are reported together.

mod error;
mod estimator;
mod file;
pub mod nominal;
mod robust;

pub use error::{SpecError, SpecErrors};
pub use estimator::EstimatorSettings;

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use arc_core::{
    Basis, Complex, Design, DesignError, DesignSpec, Field, ObserverSpec, Scalar, StepSpec,
    BASIS_REFERENCE_LEN,
};

use crate::expr::{self, Expr};
use error::at;
use file::{PoleEntry, SpecFile};

/// The basis functions of a spec: parsed expressions in `y`, `t`, the
/// reference `yr`, `yr1`, `yr2` and constants.
#[derive(Clone, Debug, PartialEq)]
pub struct BasisExprs {
    /// The expressions, in spec order (`q_1` first).
    pub exprs: Vec<Expr>,
}

impl BasisExprs {
    /// The first function that reads the reference, with the highest
    /// derivative it uses (`(j, k)`: `q_(j+1)` uses `y_r^(k)`), if any.
    pub fn first_reference_use(&self) -> Option<(usize, u8)> {
        self.exprs
            .iter()
            .enumerate()
            .find_map(|(j, e)| e.reference_order().map(|k| (j, k)))
    }
}

impl Basis for BasisExprs {
    fn len(&self) -> usize {
        self.exprs.len()
    }
    fn eval<S: Scalar>(&self, y: S, t: S, yr: &[S; BASIS_REFERENCE_LEN], out: &mut [S]) {
        for (o, e) in out.iter_mut().zip(&self.exprs) {
            *o = e.eval(y, t, yr);
        }
    }
}

/// How the observer was given.
#[derive(Clone, Debug, PartialEq)]
pub enum ObserverGiven {
    /// As poles.
    Poles(Vec<Complex>),
    /// As `k`.
    Gains(Vec<f64>),
}

/// A validated spec.
#[derive(Clone, Debug)]
pub struct Spec {
    /// The validated design.
    pub design: Design,
    /// The basis `q(y, t)`.
    pub basis: BasisExprs,
    /// The basis source strings, as written.
    pub basis_src: Vec<String>,
    /// Named constants.
    pub constants: BTreeMap<String, f64>,
    /// The observer as written.
    pub observer: ObserverGiven,
    /// `[controller] sample_time`, if given (s).
    pub sample_time: Option<f64>,
    /// `[controller] u_max`, if given.
    pub u_max: Option<f64>,
    /// `[controller] output_hold`: how the K-filters see `y` between samples
    /// (`"step"`, the default: `y_k` held; `"ramp"`: along the straight line
    /// between consecutive samples; `arc_core::OutputHold`).
    pub output_hold: arc_core::OutputHold,
    /// `[controller] governor`: the reference governor's bandwidth (rad/s),
    /// if given (saturation recovery, `arc_core::governor`).
    pub governor: Option<f64>,
    /// `[controller] input_scale`, if given: the spec's input `u` is `k`
    /// times the actuator's (`u' = k u`, every `b` entry divided by `k`), as
    /// `arc check --suggest` writes it when it changes the input unit. Nothing
    /// in the law reads it: the controller's output is in the spec's unit,
    /// and the actuator gets `u / k`; the reports say so. Checked: finite and
    /// positive.
    pub input_scale: Option<f64>,
    /// `[simulation] theta_true`, if given (checked: dim θ finite entries).
    pub theta_true: Option<Vec<f64>>,
    /// `[plant] output_unit`, if given: the unit of `y` (and of `y_r`, `e`)
    /// the reports name; checked: 1 to [`MAX_UNIT_CHARS`] printable characters.
    pub output_unit: Option<String>,
    /// `[estimator]`, if given: the indirect least-squares estimate the
    /// runtime controller runs beside the direct adaptation (validated
    /// against the design and, when given, the sample time).
    pub estimator: Option<EstimatorSettings>,
}

/// The TOML reader's type names in the spec's words (`usize` is "a whole
/// number ≥ 0", `f64` "a number").
fn plain_words(msg: &str) -> String {
    // A dotted key (`name.sub = …`) makes `name` a table where a value
    // belongs; serde says so in its own terms.
    if msg.contains("expected a borrowed string") {
        return "a dotted key makes this a table where a value belongs: write `name = value`"
            .into();
    }
    msg.replace(
        "expected usize",
        "expected a whole number ≥ 0 (no decimal point)",
    )
    .replace("expected f64", "expected a number")
    .replace("expected a sequence", "expected a list [a, b, …]")
}

/// The table whose header line starts at or before byte `at` of `src`
/// (`adaptation` for `[adaptation]`, `step` for `[[step]]`), or "".
fn table_at(src: &str, at: usize) -> String {
    let at = at.min(src.len());
    let start = src[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = src[start..].lines().next().unwrap_or("").trim();
    line.trim_start_matches('[')
        .split(']')
        .next()
        .filter(|_| line.starts_with('['))
        .map_or(String::new(), |t| crate::excerpt::excerpt(t.trim()))
}

/// The longest `[plant] output_unit` accepted (characters).
pub const MAX_UNIT_CHARS: usize = 16;

impl Spec {
    /// The output's unit for reports: `[plant] output_unit`, else `"output units"`.
    pub fn output_unit(&self) -> &str {
        self.output_unit.as_deref().unwrap_or("output units")
    }
}

/// The largest spec file [`Spec::from_path`] reads (bytes); specs are a few kB.
pub const MAX_SPEC_BYTES: usize = 1 << 20;

/// How strictly a spec is read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ParseOptions {
    /// Make a failing Theorem 1 gain condition an error (at the `c_phi` entry
    /// of the first failing step and parameter) instead of leaving it to the
    /// front end's warning. `arc check/gen/sim --strict` set it.
    pub strict_theorem1: bool,
    /// Accept gains whose law overflows f64 even at the design's nominal
    /// states (the rule of [`nominal`], otherwise an error naming the
    /// field): `arc check --suggest` replaces every gain, so it may start
    /// from such a spec; every other use refuses it.
    pub allow_overflowing_gains: bool,
}

impl Spec {
    /// Read and validate a spec file.
    pub fn from_path(path: &Path) -> Result<Spec, SpecErrors> {
        Spec::from_path_with(path, ParseOptions::default())
    }

    /// Read and validate a spec file with `options`.
    pub fn from_path_with(path: &Path, options: ParseOptions) -> Result<Spec, SpecErrors> {
        let file = Some(path.display().to_string());
        let fail_at = |line: usize, column: usize, message: String| SpecErrors {
            file: file.clone(),
            errors: vec![SpecError {
                field: String::new(),
                line,
                column,
                message,
            }],
        };
        let fail = |message: String| fail_at(0, 0, message);
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|f| {
                use std::io::Read;
                f.take(MAX_SPEC_BYTES as u64 + 1).read_to_end(&mut bytes)
            })
            .map_err(|e| fail(format!("cannot read: {e}")))?;
        if bytes.len() > MAX_SPEC_BYTES {
            return Err(fail(format!(
                "larger than {MAX_SPEC_BYTES} bytes: not a spec file"
            )));
        }
        let src = String::from_utf8(bytes).map_err(|e| {
            let (line, column) = error::line_col_bytes(e.as_bytes(), e.utf8_error().valid_up_to());
            fail_at(line, column, "not UTF-8 text".into())
        })?;
        Spec::parse_with(&src, options).map_err(|mut e| {
            e.file = file;
            e
        })
    }

    /// Parse and validate spec text.
    pub fn parse(src: &str) -> Result<Spec, SpecErrors> {
        Spec::parse_with(src, ParseOptions::default())
    }

    /// Parse and validate spec text with `options` (a leading UTF-8
    /// byte-order mark is skipped).
    pub fn parse_with(src: &str, options: ParseOptions) -> Result<Spec, SpecErrors> {
        let src = src.strip_prefix('\u{feff}').unwrap_or(src);
        let errs = |errors| SpecErrors { file: None, errors };
        let file: SpecFile = toml::from_str(src).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            let mut key = crate::excerpt::excerpt(&key_at(src, span.start));
            if key.is_empty() {
                // An error about a whole table (a missing field) points at
                // its header: name the table.
                key = table_at(src, span.start);
            }
            let msg = plain_words(&crate::excerpt::shorten_quoted(e.message().trim_end()));
            let msg = msg.as_str();
            let msg = if key.is_empty() {
                msg.to_string()
            } else {
                format!("{key}: {msg}")
            };
            errs(vec![at(src, span, key, msg)])
        })?;
        let mut errors = Vec::new();

        // Constants: identifiers, not reserved, finite.
        let mut constants = BTreeMap::new();
        for (name, value) in &file.constants {
            let n = name.get_ref();
            if !is_identifier(n) || expr::is_reserved_name(n) {
                errors.push(at(
                    src,
                    name.span(),
                    format!("constants.{}", crate::excerpt::excerpt(n)),
                    format!("constants.{n}: `{n}` cannot name a constant: use a letter followed by letters, digits or `_`, other than y, t, pi, yr with or without digits (yr, yr1, yr2, …) and the function names", n = crate::excerpt::excerpt(n)),
                ));
            } else if !value.get_ref().is_finite() {
                errors.push(at(
                    src,
                    value.span(),
                    format!("constants.{n}"),
                    format!("constants.{n}: must be finite"),
                ));
                // Known to the expressions all the same, so that their errors
                // are their own and not a cascade of "unknown name" (the spec
                // is refused anyway).
                constants.insert(n.clone(), 1.0);
            } else {
                constants.insert(n.clone(), *value.get_ref());
            }
        }

        // Basis expressions, each error at its exact column in the file.
        let plant = file.plant.get_ref();
        let output_unit = match &plant.output_unit {
            None => None,
            Some(u) => {
                let text = u.get_ref();
                let chars = text.chars().count();
                if chars == 0 || chars > MAX_UNIT_CHARS || text.chars().any(|c| c.is_control()) {
                    return Err(errs(vec![at(
                        src,
                        u.span(),
                        "plant.output_unit",
                        format!(
                            "plant.output_unit: {chars} characters; a unit name is 1 to {MAX_UNIT_CHARS} printable characters (e.g. \"m\", \"rad\", \"mm\")"
                        ),
                    )]));
                }
                Some(text.clone())
            }
        };
        let mut exprs = Vec::new();
        let mut basis_src = Vec::new();
        if let Some(list) = &plant.basis {
            for (j, s) in list.get_ref().iter().enumerate() {
                basis_src.push(s.get_ref().clone());
                match expr::parse(s.get_ref(), &constants) {
                    Ok(e) => exprs.push(e),
                    Err(e) => {
                        let field = format!("plant.basis[{j}]");
                        let offset = string_offset(src, s.span(), s.get_ref(), e.offset());
                        let msg = format!(
                            "{field}: {e}\n    {}",
                            e.render(s.get_ref()).replace('\n', "\n    ")
                        );
                        errors.push(at(src, offset..offset, field, msg));
                    }
                }
            }
        }

        let observer = file.observer.get_ref();
        let (observer_given, poles) = match (&observer.poles, &observer.k) {
            (Some(_), Some(k)) => {
                errors.push(at(
                    src,
                    k.span(),
                    "observer",
                    "observer: give either `poles` or `k`, not both",
                ));
                (ObserverGiven::Gains(k.get_ref().clone()), Vec::new())
            }
            (None, Some(k)) => (ObserverGiven::Gains(k.get_ref().clone()), Vec::new()),
            (Some(p), None) => {
                let poles: Vec<Complex> = p
                    .get_ref()
                    .iter()
                    .map(|e| match *e {
                        PoleEntry::Real(re) => Complex::real(re),
                        PoleEntry::Complex([re, im]) => Complex { re, im },
                    })
                    .collect();
                (ObserverGiven::Poles(poles.clone()), poles)
            }
            (None, None) => {
                errors.push(at(
                    src,
                    file.observer.span(),
                    "observer",
                    "observer: give `poles = [...]` (real numbers or [re, im] pairs) or `k = [k1, …, kn]`",
                ));
                (ObserverGiven::Gains(Vec::new()), Vec::new())
            }
        };
        // The robust terms decide which step lists are read.
        let before = errors.len();
        let form = robust::form(src, &file, &mut errors);
        if errors.len() > before {
            // An unknown form: which step lists belong is unknown too.
            return Err(errs(errors));
        }
        let dim = (*plant.n.get_ref())
            .saturating_add(*plant.m.get_ref())
            .saturating_add(1 + exprs.len());
        let step_lists = robust::step_lists(src, &file, form, dim, &mut errors);
        if !errors.is_empty() {
            return Err(errs(errors));
        }

        let steps: Vec<StepSpec<'_>> = file
            .step
            .get_ref()
            .iter()
            .zip(&step_lists)
            .map(|(s, (c_phi, c_theta))| {
                let s = s.get_ref();
                StepSpec {
                    g: *s.g.get_ref(),
                    eps1: *s.eps1.get_ref(),
                    eps2: *s.eps2.get_ref(),
                    c_phi,
                    c_theta,
                }
            })
            .collect();
        let ad = file.adaptation.get_ref();
        let observer_spec = match &observer_given {
            ObserverGiven::Poles(_) => ObserverSpec::Poles(&poles),
            ObserverGiven::Gains(k) => ObserverSpec::Gains(k),
        };
        let spec = DesignSpec {
            n: *plant.n.get_ref(),
            m: *plant.m.get_ref(),
            d: plant.d.get_ref(),
            p: exprs.len(),
            observer: observer_spec,
            theta_min: ad.theta_min.get_ref(),
            theta_max: ad.theta_max.get_ref(),
            theta_init: ad.theta_init.get_ref(),
            gamma: ad.gamma.get_ref(),
            steps: &steps,
        };
        let independent = independent_errors(&spec);
        if independent.len() > 1 {
            return Err(errs(
                independent
                    .iter()
                    .map(|e| design_error(src, &file, e))
                    .collect(),
            ));
        }
        let locate = |e: &DesignError| design_error(src, &file, e);
        let design = Design::new(&spec).map_err(|e| errs(vec![locate(&e)]))?;
        let design = robust::apply(src, &file, design, form, &locate).map_err(|e| errs(vec![e]))?;
        let design = if options.strict_theorem1 {
            design
                .require_theorem1()
                .map_err(|e| errs(vec![locate(&e)]))?
        } else {
            design
        };

        let basis = BasisExprs { exprs };
        if options.allow_overflowing_gains {
            // The caller replaces the gains (see `ParseOptions`).
        } else if let Err(e) = nominal::law_at_nominal(&design, &basis) {
            let owned = nominal::OwnedDesign::from_spec(&spec);
            let found = nominal::culprits(&owned, &constants, &basis, &basis_src);
            return Err(errs(vec![overflow_error(
                src, &file, &owned, &basis, &basis_src, &constants, &found, e,
            )]));
        }

        let controller = file.controller.as_ref().map(|c| c.get_ref());
        let sample_time = controller.and_then(|c| c.sample_time.as_ref());
        let u_max = controller.and_then(|c| c.u_max.as_ref());
        let governor = controller.and_then(|c| c.governor.as_ref());
        let input_scale = controller.and_then(|c| c.input_scale.as_ref());
        let output_hold = match controller.and_then(|c| c.output_hold.as_ref()) {
            None => arc_core::OutputHold::Step,
            Some(h) => match arc_core::OutputHold::from_name(h.get_ref()) {
                Some(hold) => hold,
                None => {
                    return Err(errs(vec![at(
                        src,
                        h.span(),
                        "controller.output_hold",
                        format!(
                            "controller.output_hold = {:?}: {}",
                            h.get_ref(),
                            arc_core::OutputHold::EXPECTED
                        ),
                    )]));
                }
            },
        };
        if let Some(k) = input_scale {
            let v = *k.get_ref();
            if !(v.is_finite() && v > 0.0) {
                return Err(errs(vec![at(
                    src,
                    k.span(),
                    "controller.input_scale",
                    format!("controller.input_scale = {v}: must be a finite number > 0, the factor k of the spec's input unit (u' = k u; the actuator gets u/k), or omitted for 1"),
                )]));
            }
        }
        if let Some(g) = governor {
            let v = *g.get_ref();
            if !(v.is_finite() && v > 0.0) {
                return Err(errs(vec![at(
                    src,
                    g.span(),
                    "controller.governor",
                    DesignError::Governor { value: v }.to_string(),
                )]));
            }
        }
        if let Some(ts) = sample_time {
            let v = *ts.get_ref();
            // Finite and positive, and the filters discretise at it.
            if let Err(e) = arc_core::filter::Zoh::new(&design, v) {
                return Err(errs(vec![at(
                    src,
                    ts.span(),
                    "controller.sample_time",
                    e.to_string(),
                )]));
            }
        }
        if let Some(um) = u_max {
            let v = *um.get_ref();
            if !(v.is_finite() && v > 0.0) {
                return Err(errs(vec![at(
                    src,
                    um.span(),
                    "controller.u_max",
                    DesignError::UMax { value: v }.to_string(),
                )]));
            }
        }
        let theta_true = match file
            .simulation
            .as_ref()
            .and_then(|s| s.get_ref().theta_true.as_ref())
        {
            None => None,
            Some(list) => {
                let v = list.get_ref();
                let field = "simulation.theta_true";
                if v.len() != design.dim_theta() {
                    let msg = format!(
                        "{field}: expected {} entries (dim θ), found {}",
                        design.dim_theta(),
                        v.len()
                    );
                    return Err(errs(vec![at(src, list.span(), field, msg)]));
                }
                if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                    return Err(errs(vec![at(
                        src,
                        list.span(),
                        field,
                        format!("{field}[{i}]: must be finite"),
                    )]));
                }
                // Theorem 1 assumes the true θ inside Ω_θ: outside, the
                // projection can never reach it and no guarantee holds. (A
                // robustness study outside the bounds is `arc sim
                // --theta-true`, which warns instead.)
                let (lo, hi) = (design.theta_min(), design.theta_max());
                if let Some(i) = (0..v.len()).find(|&i| !(lo[i] <= v[i] && v[i] <= hi[i])) {
                    return Err(errs(vec![at(
                        src,
                        list.span(),
                        field,
                        format!(
                            "{field}[{i}] = {} is outside adaptation.theta_min[{i}] … theta_max[{i}] = [{}, {}]: Theorem 1 assumes the true θ inside its bounds (widen the bounds, or use `arc sim --theta-true` to study a plant outside them)",
                            v[i], lo[i], hi[i]
                        ),
                    )]));
                }
                Some(v.clone())
            }
        };
        let estimator = estimator::parse(src, &file, &design, sample_time.map(|s| *s.get_ref()))
            .map_err(|e| errs(vec![e]))?;
        Ok(Spec {
            estimator,
            theta_true,
            output_unit,
            design,
            basis,
            basis_src,
            constants,
            observer: observer_given,
            sample_time: sample_time.map(|s| *s.get_ref()),
            u_max: u_max.map(|s| *s.get_ref()),
            output_hold,
            governor: governor.map(|s| *s.get_ref()),
            input_scale: input_scale.map(|s| *s.get_ref()),
        })
    }
}

/// The rules of [`Design::new`] that do not depend on each other — the length
/// (dim θ) and finiteness of every θ list and step list, and `g, ε_1, ε_2`
/// finite and positive — checked all at once, so that a spec with several such
/// mistakes hears of all of them (in file order). Only when the structure is
/// valid — orders, `d`'s degree, the capacities and the number of steps —
/// otherwise dim θ or ρ means nothing and `Design::new` reports the structural
/// error alone. The messages are `Design::new`'s own.
fn independent_errors(spec: &DesignSpec<'_>) -> Vec<DesignError> {
    use arc_core::limits::{MAX_N, MAX_P, MAX_PSI, MAX_RHO, MAX_THETA};
    let (n, m, p) = (spec.n, spec.m, spec.p);
    if !(2..=MAX_N).contains(&n) || m + 2 > n || n - m > MAX_RHO {
        return Vec::new();
    }
    let l_ok = !spec.d.is_empty() && spec.d.len() > m && spec.d.len() < n;
    let capacities = p <= MAX_P && p * n <= MAX_PSI && n + m + 1 + p <= MAX_THETA;
    if !l_ok || !capacities || spec.steps.len() != n - m {
        return Vec::new();
    }
    let dim = n + m + 1 + spec.p;
    let why = "dim θ = n + m + 1 + p";
    let mut out = Vec::new();
    let list = |field: Field, v: &[f64], out: &mut Vec<DesignError>| {
        if v.len() != dim {
            out.push(DesignError::ListLength {
                field,
                expected: dim,
                found: v.len(),
                why,
            });
        } else if let Some(index) = v.iter().position(|x| !x.is_finite()) {
            out.push(DesignError::NonFinite { field, index });
        }
    };
    list(Field::ThetaMin, spec.theta_min, &mut out);
    list(Field::ThetaMax, spec.theta_max, &mut out);
    list(Field::ThetaInit, spec.theta_init, &mut out);
    list(Field::Gamma, spec.gamma, &mut out);
    for (i0, st) in spec.steps.iter().enumerate() {
        let i = i0 + 1;
        for (field, value) in [
            (Field::G(i), st.g),
            (Field::Eps1(i), st.eps1),
            (Field::Eps2(i), st.eps2),
        ] {
            if !value.is_finite() {
                out.push(DesignError::NotFinite { field });
            } else if value <= 0.0 {
                out.push(DesignError::NotPositive { field, value });
            }
        }
        list(Field::CPhi(i), st.c_phi, &mut out);
        if i > 1 {
            list(Field::CTheta(i), st.c_theta, &mut out);
        }
    }
    out
}

/// The dotted key (`plant.n`) of the `key = value` line holding byte `offset`,
/// from the line's key and the nearest table header above it; empty if none.
fn key_at(src: &str, offset: usize) -> String {
    let offset = offset.min(src.len());
    let Some(before) = src.get(..offset) else {
        return String::new();
    };
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line = src[line_start..].lines().next().unwrap_or("");
    let Some((key, _)) = line.split_once('=') else {
        return String::new();
    };
    let key = key.trim();
    // A bare key, or one a user wrote dashed, dotted or quoted
    // (`output-hold`, `output_hold.x`, `"output hold"`): named as written.
    let keyish = |c: char| c.is_ascii_alphanumeric() || "_-.\"' ".contains(c);
    if key.is_empty() || key.starts_with('[') || !key.chars().all(keyish) {
        return String::new();
    }
    // A header without its comment: `[name]` or `[[name]]` (then numbered,
    // 1-based, like the `step[i]` fields of the other messages).
    let header = |l: &str| l.split('#').next().unwrap_or("").trim().to_string();
    let headers: Vec<String> = before[..line_start]
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with('['))
        .map(header)
        .collect();
    let table = headers.last().map(|h| {
        let name = h.trim_matches(|c| c == '[' || c == ']').trim();
        if h.starts_with("[[") {
            let index = headers.iter().filter(|o| *o == h).count();
            format!("{name}[{index}]")
        } else {
            name.to_string()
        }
    });
    match table {
        Some(t) if !t.is_empty() => format!("{t}.{key}"),
        _ => key.to_string(),
    }
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Byte offset in the file of byte `offset` inside the TOML string at `span`
/// whose value is `value`: exact when the literal has no escapes, else the
/// string's start.
fn string_offset(src: &str, span: Range<usize>, value: &str, offset: usize) -> usize {
    let lit = src.get(span.clone()).unwrap_or("");
    if lit.len() == value.len() + 2 && &lit[1..lit.len() - 1] == value {
        span.start + 1 + offset
    } else {
        span.start
    }
}

/// Attach the TOML location to a design error.
fn design_error(src: &str, file: &SpecFile, e: &DesignError) -> SpecError {
    let (field, index) = e.location();
    let plant = file.plant.get_ref();
    let ad = file.adaptation.get_ref();
    let steps = file.step.get_ref();
    let observer = file.observer.get_ref();
    let step_span = |i: usize, f: &dyn Fn(&file::StepTable) -> Range<usize>| {
        steps
            .get(i.wrapping_sub(1))
            .map_or(file.step.span(), |s| f(s.get_ref()))
    };
    let span = match field {
        Field::N => plant.n.span(),
        Field::M => plant.m.span(),
        Field::D => plant.d.span(),
        Field::Basis => plant.basis.as_ref().map_or(file.plant.span(), |b| b.span()),
        Field::Poles => observer
            .poles
            .as_ref()
            .map_or(file.observer.span(), |p| p.span()),
        Field::K => observer
            .k
            .as_ref()
            .map_or(file.observer.span(), |k| k.span()),
        Field::ThetaMin => ad.theta_min.span(),
        Field::ThetaMax => ad.theta_max.span(),
        Field::ThetaInit => ad.theta_init.span(),
        Field::Gamma => ad.gamma.span(),
        Field::G(i) => step_span(i, &|s| s.g.span()),
        Field::Eps1(i) => step_span(i, &|s| s.eps1.span()),
        Field::Eps2(i) => step_span(i, &|s| s.eps2.span()),
        Field::CPhi(i) => step_span(i, &|s| s.c_phi.as_ref().map_or(s.g.span(), |c| c.span())),
        Field::CTheta(i) => step_span(i, &|s| {
            // A missing c_theta points at the step table itself.
            s.c_theta.as_ref().map_or(s.g.span(), |c| c.span())
        }),
        Field::Robust | Field::DeltaBar => {
            let c = file.controller.as_ref();
            let key = |f: &dyn Fn(&file::ControllerTable) -> Option<Range<usize>>| {
                c.and_then(|c| f(c.get_ref()))
                    .or(c.map(|c| c.span()))
                    .unwrap_or(0..0)
            };
            if field == Field::Robust {
                key(&|c| c.robust.as_ref().map(|r| r.span()))
            } else {
                key(&|c| c.delta_bar.as_ref().map(|r| r.span()))
            }
        }
        Field::RateMax => ad
            .rate_max
            .as_ref()
            .map_or(file.adaptation.span(), |r| r.span()),
        _ => file.step.span(),
    };
    let name = match index {
        Some(i) => format!("{field}[{i}]"),
        None => field.to_string(),
    };
    at(src, span, name, e.to_string())
}

/// The overflow rule's error (see [`nominal`]): the first field that makes the
/// law non-finite at the nominal states, at its TOML location, naming the
/// others that are needed too.
#[allow(clippy::too_many_arguments)]
fn overflow_error(
    src: &str,
    file: &SpecFile,
    owned: &nominal::OwnedDesign,
    basis: &BasisExprs,
    basis_src: &[String],
    constants: &BTreeMap<String, f64>,
    found: &[nominal::Culprit],
    err: arc_core::StateError,
) -> SpecError {
    use nominal::{extremeness, Culprit};
    let what = match err {
        arc_core::StateError::NonFiniteLaw { what } => what,
        _ => "u",
    };
    let plant = file.plant.get_ref();
    let ad = file.adaptation.get_ref();
    let observer = file.observer.get_ref();
    let steps = file.step.get_ref();
    let step_span = |i: usize, f: &dyn Fn(&file::StepTable) -> Range<usize>| {
        steps.get(i).map_or(file.step.span(), |s| f(s.get_ref()))
    };
    // (field, its TOML span, the value as text) of a culprit.
    let describe = |c: &Culprit| -> (String, Range<usize>, String) {
        let num = |v: f64| format!("{v:e}");
        match c {
            Culprit::Constant(name) => {
                let span = file
                    .constants
                    .iter()
                    .find(|(k, _)| k.get_ref() == name)
                    .map_or(0..0, |(_, v)| v.span());
                (format!("constants.{name}"), span, num(constants[name]))
            }
            Culprit::D => ("plant.d".into(), plant.d.span(), format!("{:?}", owned.d)),
            Culprit::Basis(j) => {
                let span = plant
                    .basis
                    .as_ref()
                    .and_then(|b| b.get_ref().get(*j).map(|s| s.span()))
                    .unwrap_or(file.plant.span());
                (
                    format!("plant.basis[{j}]"),
                    span,
                    format!("`{}`", basis_src[*j]),
                )
            }
            Culprit::Observer => match (&observer.poles, &observer.k) {
                (Some(p), _) => ("observer.poles".into(), p.span(), poles_text(p.get_ref())),
                (None, Some(k)) => (
                    "observer.k".into(),
                    k.span(),
                    format!("{:?}", owned_k(owned)),
                ),
                (None, None) => ("observer".into(), file.observer.span(), String::new()),
            },
            Culprit::Param(j) => {
                let j = *j;
                let cands = [
                    ("theta_min", owned.theta_min[j], ad.theta_min.span()),
                    ("theta_max", owned.theta_max[j], ad.theta_max.span()),
                    ("theta_init", owned.theta_init[j], ad.theta_init.span()),
                ];
                let (name, v, span) = cands
                    .into_iter()
                    .reduce(|a, b| {
                        if extremeness(b.1) > extremeness(a.1) {
                            b
                        } else {
                            a
                        }
                    })
                    .expect("three candidates");
                (format!("adaptation.{name}[{j}]"), span, num(v))
            }
            Culprit::Gamma(j) => (
                format!("adaptation.gamma[{j}]"),
                ad.gamma.span(),
                num(owned.gamma[*j]),
            ),
            Culprit::G(i) => (
                format!("step[{}].g", i + 1),
                step_span(*i, &|s| s.g.span()),
                num(owned.steps[*i].g),
            ),
            Culprit::Eps1(i) => (
                format!("step[{}].eps1", i + 1),
                step_span(*i, &|s| s.eps1.span()),
                num(owned.steps[*i].eps1),
            ),
            Culprit::Eps2(i) => (
                format!("step[{}].eps2", i + 1),
                step_span(*i, &|s| s.eps2.span()),
                num(owned.steps[*i].eps2),
            ),
            Culprit::CPhi(i, j) => (
                format!("step[{}].c_phi[{j}]", i + 1),
                step_span(*i, &|s| s.c_phi.as_ref().map_or(s.g.span(), |c| c.span())),
                num(owned.steps[*i].c_phi[*j]),
            ),
            Culprit::CTheta(i, j) => (
                format!("step[{}].c_theta[{j}]", i + 1),
                step_span(*i, &|s| s.c_theta.as_ref().map_or(s.g.span(), |c| c.span())),
                num(owned.steps[*i].c_theta[*j]),
            ),
        }
    };
    let state = "the design's nominal states (y = ±1e-3, small non-zero filters or the filters at rest, θ̂ = θ_init)";
    let Some(first) = found.first() else {
        return at(
            src,
            file.step.span(),
            "step",
            format!("the control law ({what}) is not finite at {state}, and no single field explains it"),
        );
    };
    let (field, span, value) = describe(first);
    let mut message = match first {
        Culprit::Basis(j) => {
            let q = nominal::nominal_basis_values(&basis.exprs[*j]);
            format!(
                "{field} = {value}: evaluates to {q} at {state}, and so does the control law ({what})"
            )
        }
        Culprit::Constant(_) => format!(
            "{field} = {value}: with it the basis, and so the control law ({what}), is not finite even at {state}"
        ),
        _ => format!(
            "{field} = {value}: so extreme that the control law ({what}) overflows f64 even at {state}"
        ),
    };
    if found.len() > 1 {
        let others: Vec<String> = found[1..].iter().map(|c| describe(c).0).collect();
        message.push_str(&format!(" (together with {})", others.join(", ")));
    }
    if !matches!(
        found.first(),
        Some(Culprit::Basis(_) | Culprit::Constant(_))
    ) {
        message.push_str(
            "; `arc check SPEC --sample-time TS --suggest OUT.toml` synthesises gains from this spec",
        );
    }
    at(src, span, field, message)
}

fn poles_text(poles: &[PoleEntry]) -> String {
    let items: Vec<String> = poles
        .iter()
        .map(|p| match *p {
            PoleEntry::Real(re) => format!("{re:e}"),
            PoleEntry::Complex([re, im]) => format!("[{re:e}, {im:e}]"),
        })
        .collect();
    format!("[{}]", items.join(", "))
}

fn owned_k(owned: &nominal::OwnedDesign) -> Vec<f64> {
    match &owned.observer {
        nominal::OwnedObserver::Gains(k) => k.clone(),
        nominal::OwnedObserver::Poles(_) => Vec::new(),
    }
}
