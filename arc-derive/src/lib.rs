//! # arc-derive
//!
//! Compile-time specialisation of ARC plants.
//!
//! [`from_spec!`] reads a spec file at compile time, traces its law with
//! `arc-codegen`'s symbolic tracer and expands to a module of straight-line
//! code — the same items `arc gen --lang rust` writes (see
//! `arc_codegen::emit::rust`): consts `N`, `P`, `DIM_THETA`, `RHO`, `IN_LEN`,
//! `OUT_LEN`, `SAMPLE_TIME`, `fn eval`, `struct Controller` with `step`.
//! The expansion is `no_std` and needs the `libm` crate in the user's
//! dependencies.
//!
//! ```ignore
//! arc::derive::from_spec!("examples/specs/motor.toml", name = motor, sample_time = 4e-4);
//! let mut ctl = motor::Controller::new();
//! let u = ctl.step(t, y, &[yr, yr_dot, yr_ddot])?;
//! ```
//!
//! The path is relative to the invoking crate's `CARGO_MANIFEST_DIR`;
//! `sample_time` (s) defaults to the spec's `[controller] sample_time`.
//!
//! Gains and bounds are runtime values: the module has a `Tuning` type (the
//! spec's values as `Tuning::SPEC`, `Tuning::check`), `Controller::with_tuning`
//! and `set_tuning`, and `eval_with(gains, in, out)` next to `eval` (the
//! spec's tuning). A tuning change needs no recompilation; only the structure
//! (orders, D(s), observer, basis, which parameters are known, the sample
//! time) is compiled in. `bake = true` folds the spec's tuning into the code
//! instead (fewer loads and multiplies, no `Tuning` type). Errors in the spec
//! are reported at the path literal.

use proc_macro::TokenStream;
use syn::parse::{Parse, ParseStream};
use syn::{Ident, LitFloat, LitStr, Token};

use arc_codegen::emit::{rust, Model};
use arc_codegen::spec::Spec;
use arc_codegen::trace::TuningInputs;

struct Args {
    path: LitStr,
    name: Ident,
    sample_time: Option<LitFloat>,
    bake: bool,
}

impl Parse for Args {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let path: LitStr = input.parse()?;
        let mut name = None;
        let mut sample_time = None;
        let mut bake = false;
        while !input.is_empty() {
            input.parse::<Token![,]>()?;
            if input.is_empty() {
                break;
            }
            let key: Ident = input.parse()?;
            input.parse::<Token![=]>()?;
            match key.to_string().as_str() {
                "name" => name = Some(input.parse::<Ident>()?),
                "sample_time" => sample_time = Some(input.parse::<LitFloat>()?),
                "bake" => bake = input.parse::<syn::LitBool>()?.value,
                other => {
                    return Err(syn::Error::new(
                        key.span(),
                        format!("unknown argument `{other}`: expected `name = IDENT`, `sample_time = SECONDS` or `bake = true|false`"),
                    ))
                }
            }
        }
        let name = name.ok_or_else(|| {
            syn::Error::new(
                path.span(),
                "missing `name = IDENT` (the generated module's name)",
            )
        })?;
        Ok(Args {
            path,
            name,
            sample_time,
            bake,
        })
    }
}

/// Expand a spec file into a specialised controller module (see the crate docs).
#[proc_macro]
pub fn from_spec(input: TokenStream) -> TokenStream {
    let args = syn::parse_macro_input!(input as Args);
    match expand(&args) {
        Ok(ts) => ts,
        Err(e) => e.to_compile_error().into(),
    }
}

fn expand(args: &Args) -> syn::Result<TokenStream> {
    let dir = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into());
    let path = std::path::Path::new(&dir).join(args.path.value());
    let spec =
        Spec::from_path(&path).map_err(|e| syn::Error::new(args.path.span(), format!("{e}")))?;
    let ts = match &args.sample_time {
        Some(lit) => lit.base10_parse::<f64>()?,
        None => spec.sample_time.ok_or_else(|| {
            syn::Error::new(
                args.path.span(),
                "no sample time: add `sample_time = SECONDS` or [controller] sample_time to the spec",
            )
        })?,
    };
    let name = args.name.to_string();
    let origin = format!("From {} at sample time {ts:e} s.", args.path.value());
    let tuning = if args.bake {
        TuningInputs::Baked
    } else {
        TuningInputs::Runtime
    };
    let model = Model::new_with(
        &name,
        &spec.design,
        &spec.basis,
        ts,
        spec.u_max,
        &origin,
        tuning,
    )
    .map_err(|e| syn::Error::new(args.name.span(), e.to_string()))?;
    let items: proc_macro2::TokenStream = rust::items(&model).parse().map_err(|e| {
        syn::Error::new(
            args.path.span(),
            format!("generated code does not lex: {e}"),
        )
    })?;
    let src = format!(
        "#[doc = {doc:?}] #[allow(clippy::all, clippy::pedantic, unused_parens, unused_mut, unused_variables, non_snake_case, dead_code)] pub mod {name} {{ {items} }}",
        doc = format!(" `{name}`: the controller of `{}`, specialised at compile time.", args.path.value()),
    );
    src.parse::<TokenStream>().map_err(|e| {
        syn::Error::new(
            args.path.span(),
            format!("generated code does not lex: {e}"),
        )
    })
}
