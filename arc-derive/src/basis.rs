//! Rust expressions (`syn::Expr`) to basis-expression trees
//! ([`arc_codegen::expr::Expr`]), directly — not through source text — so that
//! every error carries the span of the offending tokens.
//!
//! The accepted subset (see the crate docs): number literals, `y`, `t`, the
//! reference `yr`, `yr1`, `yr2` (y_r, ẏ_r, ÿ_r), `PI`
//! (also `core::f64::consts::PI`, `std::f64::consts::PI`), declared
//! constants, `+ - * /`, unary `-`, parentheses, the methods `.sin() .cos()
//! .tan() .exp() .ln() .sqrt() .tanh() .atan()`, `.powi(k)`, `.powf(x)`, and
//! the call form `f64::sin(x)`, `f64::powi(x, k)`, …. A minus directly before
//! a literal folds into a negative number, as in the spec-file language.

use proc_macro2::TokenStream;
use quote::ToTokens;
use syn::punctuated::Punctuated;
use syn::spanned::Spanned;
use syn::{BinOp as RustOp, Expr as RustExpr, Lit, Token, UnOp};

use arc_codegen::expr::{
    small_integer_exponent, BinOp, Expr, Func, MAX_DEPTH, MAX_REFERENCE_ORDER,
};

use crate::errors::range;

/// What an expression is for: decides which names it may use and how errors
/// describe the rules.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Role {
    /// A basis function `q_j(y, t)` (may read the reference `yr`, `yr1`, `yr2`).
    Basis,
    /// The value of a `const` item (earlier constants only).
    Constant,
    /// A number in a field (`theta_min = [...]`, `g = ...`).
    Number,
}

/// The names an expression may use.
pub(crate) struct Scope<'a> {
    /// The role of the expression.
    pub role: Role,
    /// The visible constants, in declaration order.
    pub constants: &'a [(String, f64)],
    /// Constants declared after this one (for a `const` item's hint).
    pub later: &'a [String],
}

const METHODS: &str = ".sin() .cos() .tan() .exp() .ln() .sqrt() .tanh() .atan() .powi(k) .powf(x)";

impl Scope<'_> {
    fn subject(&self) -> &'static str {
        match self.role {
            Role::Basis => "a basis function",
            Role::Constant => "a constant",
            Role::Number => "a number here",
        }
    }

    fn names(&self) -> String {
        let list: Vec<&str> = self.constants.iter().map(|(n, _)| n.as_str()).collect();
        let (vars, which) = match self.role {
            Role::Basis => ("y, t, yr, yr1, yr2, PI", "the constants declared here"),
            Role::Constant => ("PI", "the constants declared before it"),
            Role::Number => ("PI", "the constants declared here"),
        };
        if list.is_empty() {
            format!("{vars} and {which} (there are none: declare one with `const NAME: f64 = …;`)")
        } else {
            format!("{vars} and {which} ({})", list.join(", "))
        }
    }

    /// What the expression may contain, for "unsupported" messages.
    fn grammar(&self) -> String {
        let vars = if self.role == Role::Basis {
            "y, t, yr, yr1, yr2, "
        } else {
            ""
        };
        format!(
            "{} is built from number literals, {vars}PI, constants, `+ - * /`, unary `-`, parentheses and the methods {METHODS} (or `f64::sin(x)` …)",
            self.subject()
        )
    }
}

/// Convert `e`; every independent mistake is reported, each at its tokens.
pub(crate) fn convert(e: &RustExpr, scope: &Scope<'_>) -> syn::Result<Expr> {
    let tree = Converter { scope }.expr(e)?;
    if height(&tree) > MAX_DEPTH {
        return Err(syn::Error::new_spanned(
            e,
            format!("expression nested more than {MAX_DEPTH} deep: split it or simplify it"),
        ));
    }
    Ok(tree)
}

fn height(e: &Expr) -> usize {
    match e {
        Expr::Num(_) | Expr::Y | Expr::T | Expr::Yr(_) | Expr::Pi | Expr::Const { .. } => 1,
        Expr::Neg(a) | Expr::Call { arg: a, .. } => 1 + height(a),
        Expr::Binary { lhs, rhs, .. } => 1 + height(lhs).max(height(rhs)),
    }
}

struct Converter<'a, 'b> {
    scope: &'a Scope<'b>,
}

/// Both results, or every error of the two.
fn both<A, B>(a: syn::Result<A>, b: syn::Result<B>) -> syn::Result<(A, B)> {
    match (a, b) {
        (Ok(a), Ok(b)) => Ok((a, b)),
        (Err(mut e), Err(f)) => {
            e.combine(f);
            Err(e)
        }
        (Err(e), _) | (_, Err(e)) => Err(e),
    }
}

fn err<T>(at: impl ToTokens, msg: impl std::fmt::Display) -> syn::Result<T> {
    Err(syn::Error::new_spanned(at, msg))
}

/// The value of a number literal (`negate`: written after a unary minus).
pub(crate) fn literal(lit: &Lit, negate: bool) -> syn::Result<f64> {
    let (digits, suffix) = match lit {
        Lit::Float(f) => (f.base10_digits().to_string(), f.suffix()),
        Lit::Int(i) => (i.base10_digits().to_string(), i.suffix()),
        _ => {
            return err(
                lit,
                "expected a number literal such as `2`, `0.5` or `1e-3`",
            )
        }
    };
    if !(suffix.is_empty() || suffix == "f64") {
        return err(
            lit,
            format!("number literal with suffix `{suffix}`: write it without one, or as `f64`"),
        );
    }
    let v: f64 = digits
        .parse()
        .map_err(|_| syn::Error::new_spanned(lit, "not a number literal"))?;
    if !v.is_finite() {
        return err(
            lit,
            "number literal is not a finite f64 (the largest is about 1.8e308)",
        );
    }
    Ok(if negate { -v } else { v })
}

/// Whether `path` names π: `PI`, `core::f64::consts::PI`, `std::f64::consts::PI`
/// (with or without a leading `::`).
fn is_pi(path: &syn::Path) -> bool {
    let segs: Vec<String> = path.segments.iter().map(|s| s.ident.to_string()).collect();
    let segs: Vec<&str> = segs.iter().map(String::as_str).collect();
    match segs.as_slice() {
        ["PI"] => path.leading_colon.is_none(),
        [root, "f64", "consts", "PI"] => matches!(*root, "core" | "std"),
        _ => false,
    }
}

fn path_text(path: &syn::Path) -> String {
    let mut s = String::new();
    if path.leading_colon.is_some() {
        s.push_str("::");
    }
    let segs: Vec<String> = path.segments.iter().map(|s| s.ident.to_string()).collect();
    s.push_str(&segs.join("::"));
    s
}

/// `yr`, `yr1`, `yr2` → `Ok(k)`; `yr` and other digits without a leading zero →
/// `Err(order)` (too high); anything else `None` (an ordinary name).
fn reference_order(name: &str) -> Option<Result<u8, &str>> {
    let digits = name.strip_prefix("yr")?;
    match digits {
        "" => Some(Ok(0)),
        "1" => Some(Ok(1)),
        "2" => Some(Ok(2)),
        _ if !digits.is_empty()
            && !digits.starts_with('0')
            && digits.bytes().all(|b| b.is_ascii_digit()) =>
        {
            Some(Err(digits))
        }
        _ => None,
    }
}

/// The one-argument functions and the two powers, by Rust method name.
enum Method {
    Func(Func),
    Powi,
    Powf,
}

fn method(name: &str) -> Option<Method> {
    match name {
        "powi" => Some(Method::Powi),
        "powf" => Some(Method::Powf),
        _ => Func::from_name(name).map(Method::Func),
    }
}

impl Converter<'_, '_> {
    fn expr(&self, e: &RustExpr) -> syn::Result<Expr> {
        match e {
            RustExpr::Lit(l) => Ok(Expr::Num(literal(&l.lit, false)?)),
            RustExpr::Paren(p) => self.expr(&p.expr),
            RustExpr::Group(g) => self.expr(&g.expr),
            RustExpr::Path(p) if p.qself.is_none() => self.path(p),
            RustExpr::Unary(u) => match (&u.op, &*u.expr) {
                (UnOp::Neg(_), RustExpr::Lit(l)) => Ok(Expr::Num(literal(&l.lit, true)?)),
                (UnOp::Neg(_), inner) => Ok(Expr::negate(self.expr(inner)?)),
                (op, _) => err(
                    op,
                    format!(
                        "unsupported operator `{}`: {}",
                        op.to_token_stream(),
                        self.scope.grammar()
                    ),
                ),
            },
            RustExpr::Binary(b) => {
                let op = match b.op {
                    RustOp::Add(_) => BinOp::Add,
                    RustOp::Sub(_) => BinOp::Sub,
                    RustOp::Mul(_) => BinOp::Mul,
                    RustOp::Div(_) => BinOp::Div,
                    RustOp::BitXor(_) => {
                        return err(
                            b.op,
                            "`^` is exclusive or in Rust, not a power: write `x.powi(k)` (integer k) or `x.powf(e)`",
                        )
                    }
                    op => {
                        return err(
                            op,
                            format!(
                                "unsupported operator `{}`: {}",
                                op.to_token_stream(),
                                self.scope.grammar()
                            ),
                        )
                    }
                };
                let (l, r) = both(self.expr(&b.left), self.expr(&b.right))?;
                Ok(Expr::binary(op, l, r))
            }
            RustExpr::MethodCall(m) => {
                let name = m.method.to_string();
                let at_method = range(m.method.span(), m.paren_token.span.close());
                let Some(kind) = method(&name) else {
                    let receiver = self.expr(&m.receiver);
                    let e = syn::Error::new_spanned(
                        &at_method,
                        format!(
                            "unsupported method `.{name}()`: {} may call {METHODS}",
                            self.scope.subject()
                        ),
                    );
                    return Err(both(receiver, Err::<(), _>(e)).unwrap_err());
                };
                if let Some(tf) = &m.turbofish {
                    return err(tf, "these methods take no generic arguments");
                }
                self.apply(&name, kind, &m.receiver, &m.args, &at_method, true)
            }
            RustExpr::Call(c) => {
                let RustExpr::Path(p) = &*c.func else {
                    return err(
                        &c.func,
                        format!("unsupported call: {}", self.scope.grammar()),
                    );
                };
                let path = &p.path;
                let segs: Vec<String> = path.segments.iter().map(|s| s.ident.to_string()).collect();
                let at_call = range(c.func.span(), c.paren_token.span.close());
                let generic = path
                    .segments
                    .iter()
                    .any(|s| !matches!(s.arguments, syn::PathArguments::None));
                match segs.iter().map(String::as_str).collect::<Vec<_>>().as_slice() {
                    ["f64", name] if p.qself.is_none() && path.leading_colon.is_none() && !generic => {
                        match method(name) {
                            Some(kind) => {
                                // `f64::f(x, rest…)` is `x.f(rest…)`.
                                let mut args = c.args.iter();
                                let Some(first) = args.next() else {
                                    return err(
                                        &at_call,
                                        format!("`f64::{name}` takes {} argument{}", arity(&kind) + 1, if arity(&kind) == 0 { "" } else { "s" }),
                                    );
                                };
                                let rest: Punctuated<RustExpr, Token![,]> = args.cloned().collect();
                                self.apply(name, kind, first, &rest, &at_call, false)
                            }
                            None => err(
                                &c.func,
                                format!(
                                    "unsupported function `f64::{name}`: {} may call {METHODS}",
                                    self.scope.subject()
                                ),
                            ),
                        }
                    }
                    [name] if method(name).is_some() => err(
                        &c.func,
                        format!(
                            "unknown function `{name}`: call it as a method, `x.{name}({})`, or as `f64::{name}(x{})`",
                            if *name == "powi" { "k" } else if *name == "powf" { "e" } else { "" },
                            if *name == "powi" { ", k" } else if *name == "powf" { ", e" } else { "" },
                        ),
                    ),
                    _ => err(
                        &c.func,
                        format!(
                            "unsupported function `{}`: {} may call {METHODS}, or `f64::sin(x)` …",
                            path_text(path),
                            self.scope.subject()
                        ),
                    ),
                }
            }
            other => err(
                other,
                format!("unsupported syntax: {}", self.scope.grammar()),
            ),
        }
    }

    /// `receiver.name(args)` (`method`: written as a method call, for messages).
    fn apply(
        &self,
        name: &str,
        kind: Method,
        receiver: &RustExpr,
        args: &Punctuated<RustExpr, Token![,]>,
        at: &TokenStream,
        method: bool,
    ) -> syn::Result<Expr> {
        let want = arity(&kind);
        if args.len() != want {
            let shown = if method {
                format!("`.{name}()`")
            } else {
                format!("`f64::{name}`")
            };
            let count = want + usize::from(!method);
            let msg = match (count, args.len() + usize::from(!method)) {
                (0, _) => format!("{shown} takes no arguments"),
                (1, found) => format!("{shown} takes 1 argument, found {found}"),
                (k, found) => format!("{shown} takes {k} arguments, found {found}"),
            };
            return if args.is_empty() {
                err(at, msg)
            } else {
                err(args, msg)
            };
        }
        let x = self.expr(receiver);
        match kind {
            Method::Func(f) => Ok(Expr::call(f, x?)),
            Method::Powf => {
                let (x, e) = both(x, self.expr(&args[0]))?;
                Ok(Expr::binary(BinOp::Pow, x, e))
            }
            Method::Powi => {
                let (x, k) = both(x, powi_exponent(&args[0]))?;
                Ok(Expr::binary(BinOp::Pow, x, Expr::Num(k)))
            }
        }
    }

    fn path(&self, p: &syn::ExprPath) -> syn::Result<Expr> {
        let path = &p.path;
        if is_pi(path) {
            return Ok(Expr::Pi);
        }
        let Some(ident) = path.get_ident() else {
            return err(
                p,
                format!(
                    "unknown name `{}`: {} may use {}",
                    path_text(path),
                    self.scope.subject(),
                    self.scope.names()
                ),
            );
        };
        let name = ident.to_string();
        let reference = reference_order(&name);
        match (name.as_str(), self.scope.role, reference) {
            ("y", Role::Basis, _) => return Ok(Expr::Y),
            ("t", Role::Basis, _) => return Ok(Expr::T),
            (_, Role::Basis, Some(Ok(k))) => return Ok(Expr::Yr(k)),
            (_, Role::Basis, Some(Err(order))) => {
                return err(
                    p,
                    format!(
                        "`{name}` is the reference's derivative of order {order}, which a basis \
                         function cannot use: the controller receives y_r … y_r^(ρ), and a basis \
                         term in y_r^(j) needs y_r^(j+ρ−2), so j ≤ {MAX_REFERENCE_ORDER} (yr, yr1, yr2)"
                    ),
                )
            }
            ("y" | "t", _, _) | (_, _, Some(Ok(_))) => {
                return err(
                    p,
                    format!(
                        "`{name}` cannot appear in {}: only basis functions depend on y, t and the reference",
                        self.scope.subject()
                    ),
                )
            }
            _ => {}
        }
        if let Some((_, value)) = self.scope.constants.iter().find(|(n, _)| *n == name) {
            return Ok(Expr::Const {
                name,
                value: *value,
            });
        }
        if self.scope.later.contains(&name) {
            return err(
                p,
                format!("`{name}` is declared after this constant: a constant may use only those declared before it; move `{name}` up"),
            );
        }
        let hint = match name.as_str() {
            "pi" => " (π is `PI`)",
            "x" | "u" => " (the output is `y`)",
            _ => "",
        };
        err(
            p,
            format!(
                "unknown name `{name}`{hint}: {} may use {}",
                self.scope.subject(),
                self.scope.names()
            ),
        )
    }
}

/// The arguments after the receiver.
fn arity(kind: &Method) -> usize {
    match kind {
        Method::Func(_) => 0,
        Method::Powi | Method::Powf => 1,
    }
}

/// `k` of `.powi(k)`: an integer literal with |k| ≤ 64, which the expression
/// language evaluates as `powi` (larger ones would become `exp(k ln x)`).
fn powi_exponent(arg: &RustExpr) -> syn::Result<f64> {
    let (lit, neg) = match arg {
        RustExpr::Lit(l) => (&l.lit, false),
        RustExpr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => match &*u.expr {
            RustExpr::Lit(l) => (&l.lit, true),
            _ => return bad_powi(arg),
        },
        _ => return bad_powi(arg),
    };
    let Lit::Int(i) = lit else {
        return bad_powi(arg);
    };
    if !(i.suffix().is_empty() || i.suffix() == "i32") {
        return bad_powi(arg);
    }
    let k: f64 = match i.base10_digits().parse::<f64>() {
        Ok(v) if neg => -v,
        Ok(v) => v,
        Err(_) => return bad_powi(arg),
    };
    match small_integer_exponent(k) {
        Some(_) => Ok(k),
        None => bad_powi(arg),
    }
}

fn bad_powi<T>(arg: &RustExpr) -> syn::Result<T> {
    err(
        arg,
        "`.powi` takes an integer literal exponent in -64..=64; write `.powf(e)` for any other",
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    const P: [(&str, f64); 1] = [("P", 0.06)];

    fn scope(constants: &[(String, f64)]) -> Scope<'_> {
        Scope {
            role: Role::Basis,
            constants,
            later: &[],
        }
    }

    fn rust(src: &str) -> syn::Result<Expr> {
        let constants: Vec<(String, f64)> = P.iter().map(|(n, v)| (n.to_string(), *v)).collect();
        convert(
            &syn::parse_str(src).expect("parses as Rust"),
            &scope(&constants),
        )
    }

    fn spec(src: &str) -> Expr {
        let constants: BTreeMap<String, f64> = P.iter().map(|(n, v)| (n.to_string(), *v)).collect();
        arc_codegen::expr::parse(src, &constants).expect("parses as a spec expression")
    }

    #[test]
    fn same_trees_as_the_spec_language() {
        for (r, s) in [
            ("(2.0 * PI * y / P).cos()", "cos(2*pi*y/P)"),
            ("-2.0 * y + t", "-2*y + t"),
            ("-(y * t)", "-(y*t)"),
            ("y.powi(2) - f64::powi(t, -3)", "y^2 - t^-3"),
            ("y.powf(0.5)", "y^0.5"),
            (
                "f64::tanh(y / 2.0) + (core::f64::consts::PI * t).sin()",
                "tanh(y/2) + sin(pi*t)",
            ),
            (
                "std::f64::consts::PI.sqrt().ln().exp().atan().tan()",
                "tan(atan(exp(ln(sqrt(pi)))))",
            ),
            ("((2.0 * t).sin() * y)", "sin(2*t)*y"),
            ("-(2.0)", "-(2)"),
            ("1_000.0f64 * y", "1000*y"),
            ("(yr1 / 0.01).tanh() + yr * yr2", "tanh(yr1/0.01) + yr*yr2"),
        ] {
            assert_eq!(rust(r).expect(r), spec(s), "{r}");
        }
    }

    #[test]
    fn errors_name_the_rule() {
        let msg = |src: &str| rust(src).unwrap_err().to_string();
        assert_eq!(
            msg("z * y"),
            "unknown name `z`: a basis function may use y, t, yr, yr1, yr2, PI and the constants declared here (P)"
        );
        assert!(msg("y % 2.0").starts_with("unsupported operator `%`"));
        assert!(msg("y ^ 2.0").contains("exclusive or"));
        assert!(msg("y.foo()").starts_with("unsupported method `.foo()`"));
        assert!(msg("y.sin(2.0)").starts_with("`.sin()` takes no arguments"));
        assert!(msg("y.powi(2.5)").starts_with("`.powi` takes an integer literal"));
        assert!(msg("y.powi(65)").starts_with("`.powi` takes an integer literal"));
        assert!(msg("f64::powf(y)").starts_with("`f64::powf` takes 2 arguments, found 1"));
        assert!(msg("sin(y)").starts_with("unknown function `sin`"));
        assert!(msg("1e400 * y").contains("not a finite f64"));
        assert!(msg("2.0f32 * y").contains("suffix `f32`"));
        assert!(msg("if y { 1.0 } else { 2.0 }").starts_with("unsupported syntax"));
        assert!(msg("(yr3 / P).tanh()").starts_with(
            "`yr3` is the reference's derivative of order 3, which a basis function cannot use"
        ));
        assert!(msg("yr3 * y").ends_with("so j ≤ 2 (yr, yr1, yr2)"));
        assert!(msg("yr0 * y").starts_with("unknown name `yr0`"));
        // Both operands are checked.
        let e = rust("z + w").unwrap_err();
        assert_eq!(e.into_iter().count(), 2);
    }

    #[test]
    fn constants_see_only_earlier_constants_and_no_variables() {
        let constants = vec![("A".to_string(), 1.0)];
        let later = vec!["B".to_string()];
        let s = Scope {
            role: Role::Constant,
            constants: &constants,
            later: &later,
        };
        let conv = |src: &str| convert(&syn::parse_str(src).unwrap(), &s);
        assert_eq!(
            conv("2.0 * A * PI").unwrap().constant_value(),
            Some(2.0 * std::f64::consts::PI)
        );
        assert!(conv("B")
            .unwrap_err()
            .to_string()
            .contains("declared after"));
        assert!(conv("y")
            .unwrap_err()
            .to_string()
            .contains("only basis functions"));
        assert!(conv("yr1")
            .unwrap_err()
            .to_string()
            .contains("only basis functions depend on y, t and the reference"));
    }

    #[test]
    fn too_tall_trees_are_refused() {
        let src = vec!["y"; MAX_DEPTH + 2].join(" + ");
        assert!(rust(&src)
            .unwrap_err()
            .to_string()
            .contains("nested more than"));
    }
}
