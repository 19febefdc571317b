//! `from_spec!("path.toml", name = IDENT [, sample_time = SECONDS] [, bake = true|false] [, arc_core = PATH])`.

use proc_macro2::TokenStream;
use quote::quote;
use syn::parse::{Parse, ParseStream};
use syn::{Ident, Lit, LitStr, Token, Visibility};

use arc_codegen::spec::Spec;

use crate::basis::literal;
use crate::expand::{expand_model, Target, DEFAULT_ARC_CORE};

/// The macro's arguments.
pub(crate) struct Args {
    path: LitStr,
    name: Ident,
    sample_time: Option<(Lit, f64)>,
    bake: Option<bool>,
    /// The path of arc-core in the user's crate (default `::arc::core`).
    arc_core: Option<syn::Path>,
}

impl Parse for Args {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let path: LitStr = input.parse().map_err(|e| {
            syn::Error::new(
                e.span(),
                "expected the spec file's path as a string literal: `from_spec!(\"path/spec.toml\", name = IDENT)`",
            )
        })?;
        let mut name: Option<Ident> = None;
        let mut sample_time = None;
        let mut bake = None;
        let mut arc_core: Option<syn::Path> = None;
        while !input.is_empty() {
            input.parse::<Token![,]>()?;
            if input.is_empty() {
                break;
            }
            let key: Ident = input.parse()?;
            let known = matches!(
                key.to_string().as_str(),
                "name" | "sample_time" | "bake" | "arc_core"
            );
            if !known {
                return Err(syn::Error::new(
                    key.span(),
                    format!("unknown argument `{key}`: expected `name = IDENT`, `sample_time = SECONDS`, `bake = true|false` or `arc_core = PATH`"),
                ));
            }
            input.parse::<Token![=]>()?;
            let twice = || syn::Error::new(key.span(), format!("`{key}` is given twice"));
            if key == "name" {
                if name.is_some() {
                    return Err(twice());
                }
                name = Some(input.parse()?);
            } else if key == "arc_core" {
                if arc_core.is_some() {
                    return Err(twice());
                }
                arc_core = Some(input.parse().map_err(|e| {
                    syn::Error::new(e.span(), "`arc_core` takes the path of the arc-core crate (`::arc_core`; the default is `::arc::core`)")
                })?);
            } else if key == "bake" {
                if bake.is_some() {
                    return Err(twice());
                }
                let b: syn::LitBool = input.parse().map_err(|e| {
                    syn::Error::new(e.span(), "`bake` takes `true` (the tuning folded into the code) or `false` (the default: a run-time `Tuning`)")
                })?;
                bake = Some(b.value);
            } else {
                if sample_time.is_some() {
                    return Err(twice());
                }
                let lit: Lit = input.parse()?;
                let v = literal(&lit, false)?;
                sample_time = Some((lit, v));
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
            arc_core,
        })
    }
}

/// Read, validate and expand.
pub(crate) fn expand(args: &Args) -> syn::Result<TokenStream> {
    let rel = args.path.value();
    let dir = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into());
    let path = std::path::Path::new(&dir).join(&rel);
    let src = std::fs::read_to_string(&path).map_err(|e| {
        syn::Error::new(
            args.path.span(),
            format!("cannot read the spec file `{rel}` (a path relative to the crate's root, CARGO_MANIFEST_DIR): {e}"),
        )
    })?;
    let spec = Spec::parse(&src).map_err(|mut e| {
        e.file = Some(rel.clone());
        syn::Error::new(args.path.span(), e.to_string())
    })?;
    let ts = match &args.sample_time {
        Some((_, v)) => *v,
        None => spec.sample_time.ok_or_else(|| {
            syn::Error::new(
                args.path.span(),
                "no sample time: add `sample_time = SECONDS` here or `[controller] sample_time` to the spec",
            )
        })?,
    };
    let name = &args.name;
    let target = Target {
        attrs: &[],
        vis: &Visibility::Public(Default::default()),
        name,
        default_doc: if spec.estimator.is_some() {
            format!(" `{name}`: the controller of `{rel}`, specialised at compile time. The spec's `[estimator]` is not part of it: it runs the direct adaptation only (the estimator runs with `arc::core::Controller::with_estimator`).")
        } else {
            format!(" `{name}`: the controller of `{rel}`, specialised at compile time.")
        },
        arc_core: args
            .arc_core
            .as_ref()
            .map_or_else(|| DEFAULT_ARC_CORE.to_string(), |p| quote!(#p).to_string()),
    };
    // Recompile when the spec changes.
    let abs = path.display().to_string();
    let track = quote!(
        const _: &str = ::core::include_str!(#abs);
    );
    let at = |e: &arc_core::DesignError| match (&args.sample_time, e.location().0) {
        (Some((lit, _)), arc_core::Field::SampleTime) => {
            syn::Error::new_spanned(lit, format!("sample_time: {e}"))
        }
        _ => syn::Error::new(args.path.span(), format!("{rel}: {e}")),
    };
    expand_model(
        &target,
        &spec.design,
        &spec.basis,
        ts,
        spec.u_max,
        spec.governor,
        spec.output_hold,
        args.bake.unwrap_or(false),
        &format!("From {rel} at sample time {ts:e} s."),
        track,
        &at,
    )
}
