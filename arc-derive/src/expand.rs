//! The one expansion both macros share: trace the law with `arc-codegen` and
//! wrap the emitted items (`arc_codegen::emit::rust::items_in`, what `arc gen
//! --lang rust` writes, with `libm` reached through arc-core) in a module. An option added here applies to both.

use proc_macro2::TokenStream;
use quote::quote;
use syn::{Attribute, Ident, Visibility};

use arc_codegen::emit::{rust, GenError, Model};
use arc_codegen::trace::TuningInputs;
use arc_core::{Basis, Design, DesignError};

/// The module to generate.
pub(crate) struct Target<'a> {
    /// Outer attributes (doc comments) for the module.
    pub attrs: &'a [Attribute],
    /// Its visibility.
    pub vis: &'a Visibility,
    /// Its name (also the controller's name in the generated docs).
    pub name: &'a Ident,
    /// The module's doc line when `attrs` holds none.
    pub default_doc: String,
    /// The path of arc-core in the user's crate: the expansion calls the
    /// elementary functions of the `libm` it re-exports
    /// (`{arc_core}::__private::libm`), so the user needs no `libm`.
    pub arc_core: String,
}

/// Where arc-core is when the user depends on the facade `arc`.
pub(crate) const DEFAULT_ARC_CORE: &str = "::arc::core";

/// The specialised controller module for `design` and `basis` at sample time
/// `sample_time` (s) with the optional limit `u_max` and reference governor
/// bandwidth `governor` (rad/s, saturation recovery), its filters fed `y`
/// under `hold` (`output_hold`). `origin` says where the
/// plant came from; `extra` is appended inside the module; `design_error`
/// locates a rejected sample time or limit.
pub(crate) fn expand_model<B: Basis>(
    target: &Target<'_>,
    design: &Design,
    basis: &B,
    sample_time: f64,
    u_max: Option<f64>,
    governor: Option<f64>,
    hold: arc_core::OutputHold,
    bake: bool,
    origin: &str,
    extra: TokenStream,
    design_error: &dyn Fn(&DesignError) -> syn::Error,
) -> syn::Result<TokenStream> {
    let name = target.name;
    let tuning = if bake {
        TuningInputs::Baked
    } else {
        TuningInputs::Runtime
    };
    let model = Model::new_with(
        &name.to_string(),
        design,
        basis,
        sample_time,
        u_max,
        origin,
        tuning,
    )
    .map(|m| m.with_output_hold(hold))
    .and_then(|m| match governor {
        Some(bandwidth) => m.with_governor(bandwidth),
        None => Ok(m),
    })
    .map_err(|e| {
            match e {
                GenError::Design(d) => design_error(&d),
                GenError::Name(_) => syn::Error::new_spanned(
                    name,
                    format!("`{name}` cannot name a generated controller: it must match [A-Za-z_][A-Za-z0-9_]* and be neither a Rust nor a C keyword"),
                ),
                other => syn::Error::new_spanned(name, other.to_string()),
            }
        })?;
    let libm = format!("{}::__private::libm", target.arc_core);
    let items: TokenStream = rust::items_in(&model, &libm).parse().map_err(|e| {
        syn::Error::new_spanned(name, format!("internal: generated code does not lex: {e}"))
    })?;
    let attrs = target.attrs;
    let doc = if attrs.iter().any(|a| a.path().is_ident("doc")) {
        quote!()
    } else {
        let d = &target.default_doc;
        quote!(#[doc = #d])
    };
    let vis = target.vis;
    Ok(quote! {
        #(#attrs)*
        #doc
        #[allow(
            clippy::all,
            clippy::pedantic,
            unused_parens,
            unused_mut,
            unused_variables,
            non_snake_case,
            dead_code
        )]
        #vis mod #name {
            #items
            #extra
        }
    })
}
