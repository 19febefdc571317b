//! The values of a `plant!` declaration with their tokens, and how a value
//! is read from its Rust expression: numbers (literals or constant
//! expressions), lists, poles, basis functions, the declared constants.

use proc_macro2::TokenStream;
use quote::ToTokens;
use syn::{Expr as RustExpr, Ident, Lit, UnOp};

use arc_codegen::expr::{is_valid_constant_name, Expr};
use arc_core::{Complex, RobustForm};

use crate::ast::{Item, PlantInput};
use crate::basis::{self, Role, Scope};
use crate::errors::Errors;

/// A value and its tokens.
pub(crate) struct At<T> {
    pub value: T,
    pub loc: TokenStream,
}

/// A list, its tokens and each element's tokens.
pub(crate) struct List<T> {
    pub values: Vec<T>,
    pub items: Vec<TokenStream>,
    pub loc: TokenStream,
}

/// One `step { … }`.
pub(crate) struct Step {
    /// The `step` keyword (for errors about the whole step).
    pub head: TokenStream,
    /// The whole `step { … }`.
    pub whole: TokenStream,
    pub g: At<f64>,
    pub eps1: At<f64>,
    pub eps2: At<f64>,
    /// Required by the canonical robust terms, refused by the bounded ones.
    pub c_phi: Option<List<f64>>,
    pub c_theta: Option<List<f64>>,
}

/// `observer { poles = …; }` or `observer { k = …; }`.
pub(crate) enum Observer {
    Poles(List<Complex>),
    K(List<f64>),
}

/// Every field's value and tokens.
pub(crate) struct Fields {
    pub name: Ident,
    pub n: At<usize>,
    pub m: At<usize>,
    pub d: List<f64>,
    pub basis_list: Option<List<Expr>>,
    pub observer: Observer,
    pub theta_min: List<f64>,
    pub theta_max: List<f64>,
    pub theta_init: List<f64>,
    pub gamma: List<f64>,
    /// `adaptation { rate_max = […]; }` (the bounded robust terms).
    pub rate_max: Option<List<f64>>,
    pub steps: Vec<Step>,
    pub sample_time: At<f64>,
    pub u_max: Option<At<f64>>,
    /// `controller { bake = true; }`: the tuning folded into the code.
    pub bake: bool,
    /// `controller { robust = "bounded"; }` (canonical when absent).
    pub robust: Option<At<RobustForm>>,
    /// `controller { delta_bar = …; }`.
    pub delta_bar: Option<At<f64>>,
    /// `controller { governor = …; }`: the reference governor's bandwidth (rad/s).
    pub governor: Option<At<f64>>,
    /// `controller { output_hold = "ramp"; }` (`"step"` when absent).
    pub output_hold: arc_core::OutputHold,
}

/// Evaluation of numbers and lists, with the declared constants.
pub(crate) struct Values<'a> {
    pub constants: &'a [(String, f64)],
}

impl Values<'_> {
    /// A number: a literal or a constant expression (literals, `PI`, constants).
    pub(crate) fn number(&self, e: &RustExpr) -> syn::Result<At<f64>> {
        let scope = Scope {
            role: Role::Number,
            constants: self.constants,
            later: &[],
        };
        let tree = basis::convert(e, &scope)?;
        let v = tree.constant_value().expect("no y or t in a number");
        if !v.is_finite() {
            return Err(syn::Error::new_spanned(
                e,
                format!("evaluates to {v}: must be a finite number"),
            ));
        }
        Ok(At {
            value: v,
            loc: e.to_token_stream(),
        })
    }

    /// A list `[…]`, each element read by `item`; every bad element is reported.
    pub(crate) fn list<T>(
        &self,
        e: &RustExpr,
        what: &str,
        item: impl Fn(&RustExpr) -> syn::Result<T>,
    ) -> syn::Result<List<T>> {
        let RustExpr::Array(a) = e else {
            return Err(syn::Error::new_spanned(
                e,
                format!("expected a list `[…]` of {what}"),
            ));
        };
        let mut errors = Errors::default();
        let mut values = Vec::new();
        for x in &a.elems {
            if let Some(v) = errors.take(item(x)) {
                values.push(v);
            }
        }
        errors.finish()?;
        Ok(List {
            values,
            items: a.elems.iter().map(ToTokens::to_token_stream).collect(),
            loc: e.to_token_stream(),
        })
    }

    /// A list of numbers.
    pub(crate) fn numbers(&self, e: &RustExpr) -> syn::Result<List<f64>> {
        self.list(e, "numbers", |x| self.number(x).map(|n| n.value))
    }

    /// A list of poles: numbers or `(re, im)` pairs.
    pub(crate) fn poles(&self, e: &RustExpr) -> syn::Result<List<Complex>> {
        self.list(e, "poles (numbers or `(re, im)` pairs)", |x| match x {
            RustExpr::Tuple(t) if t.elems.len() == 2 => {
                let (re, im) = (self.number(&t.elems[0]), self.number(&t.elems[1]));
                match (re, im) {
                    (Ok(re), Ok(im)) => Ok(Complex {
                        re: re.value,
                        im: im.value,
                    }),
                    (Err(mut a), Err(b)) => {
                        a.combine(b);
                        Err(a)
                    }
                    (Err(a), _) | (_, Err(a)) => Err(a),
                }
            }
            RustExpr::Tuple(t) => Err(syn::Error::new_spanned(
                t,
                "a complex pole is a pair `(re, im)`; its conjugate `(re, -im)` must be listed too",
            )),
            _ => self.number(x).map(|n| Complex::real(n.value)),
        })
    }

    /// A list of basis functions.
    pub(crate) fn basis(&self, e: &RustExpr) -> syn::Result<List<Expr>> {
        let scope = Scope {
            role: Role::Basis,
            constants: self.constants,
            later: &[],
        };
        self.list(e, "basis functions in y, t and the reference", |x| {
            basis::convert(x, &scope)
        })
    }
}

/// A non-negative integer literal.
pub(crate) fn integer(e: &RustExpr, what: &str) -> syn::Result<At<usize>> {
    let bad = || {
        syn::Error::new_spanned(
            e,
            format!("expected a non-negative integer literal ({what})"),
        )
    };
    match e {
        RustExpr::Lit(l) => match &l.lit {
            Lit::Int(i) if i.suffix().is_empty() || i.suffix() == "usize" => Ok(At {
                value: i.base10_parse().map_err(|_| bad())?,
                loc: e.to_token_stream(),
            }),
            _ => Err(bad()),
        },
        RustExpr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => Err(bad()),
        _ => Err(bad()),
    }
}

/// The declared constants, each evaluated with the ones before it.
pub(crate) fn constants(input: &PlantInput, errors: &mut Errors) -> Vec<(String, f64)> {
    let names: Vec<String> = input
        .items
        .iter()
        .filter_map(|i| match i {
            Item::Const(c) => Some(c.name.to_string()),
            _ => None,
        })
        .collect();
    let mut values: Vec<(String, f64)> = Vec::new();
    let mut seen = 0;
    for item in &input.items {
        let Item::Const(c) = item else { continue };
        seen += 1;
        let name = c.name.to_string();
        let f64_type =
            matches!(&c.ty, syn::Type::Path(p) if p.qself.is_none() && p.path.is_ident("f64"));
        if !f64_type {
            errors.at(&c.ty, "a constant of a plant is an `f64`");
        }
        if !is_valid_constant_name(&name) || name == "PI" {
            errors.at(
                &c.name,
                format!("`{name}` cannot name a constant: y, t, PI, pi, yr followed by nothing or digits (yr, yr1, yr2, …) and the function names (sin, cos, tan, exp, ln, sqrt, tanh, atan) are reserved"),
            );
            continue;
        }
        if values.iter().any(|(n, _)| *n == name) || names[..seen - 1].contains(&name) {
            errors.at(&c.name, format!("constant `{name}` is declared twice"));
            continue;
        }
        let scope = Scope {
            role: Role::Constant,
            constants: &values,
            later: &names[seen..],
        };
        let Some(tree) = errors.take(basis::convert(&c.value, &scope)) else {
            continue;
        };
        let v = tree.constant_value().expect("no y or t in a constant");
        if v.is_finite() {
            values.push((name, v));
        } else {
            errors.at(
                &c.value,
                format!("`{name}` evaluates to {v}: a constant must be finite"),
            );
        }
    }
    values
}
