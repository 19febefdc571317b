//! Collecting several span errors before giving up (serde's `Ctxt`).

use std::fmt::Display;

use proc_macro2::{Punct, Spacing, Span, TokenStream};
use quote::{ToTokens, TokenStreamExt};

/// Errors found so far; independent problems are all reported at once.
#[derive(Default)]
pub(crate) struct Errors(Option<syn::Error>);

impl Errors {
    /// Record `e`.
    pub(crate) fn push(&mut self, e: syn::Error) {
        match &mut self.0 {
            Some(first) => first.combine(e),
            None => self.0 = Some(e),
        }
    }

    /// Record `message` at the tokens `at` (from its first to its last token).
    pub(crate) fn at(&mut self, at: impl ToTokens, message: impl Display) {
        self.push(syn::Error::new_spanned(at, message));
    }

    /// Record the error of `r`, if any, and return its value.
    pub(crate) fn take<T>(&mut self, r: syn::Result<T>) -> Option<T> {
        r.map_err(|e| self.push(e)).ok()
    }

    /// `Ok` if nothing was recorded, else every error.
    pub(crate) fn finish(self) -> syn::Result<()> {
        self.0.map_or(Ok(()), Err)
    }
}

/// Tokens spanning from `start` to `end`: a stand-in for source tokens, so
/// that `syn::Error::new_spanned` covers that range (stable Rust cannot join
/// spans otherwise).
pub(crate) fn range(start: Span, end: Span) -> TokenStream {
    let mut ts = TokenStream::new();
    for span in [start, end] {
        let mut p = Punct::new('.', Spacing::Alone);
        p.set_span(span);
        ts.append(p);
    }
    ts
}

/// The first and last tokens of `from` and `to`, as one range.
pub(crate) fn between(from: &TokenStream, to: &TokenStream) -> TokenStream {
    let start = from.clone().into_iter().next().map(|t| t.span());
    let end = to.clone().into_iter().last().map(|t| t.span());
    match (start, end) {
        (Some(s), Some(e)) => range(s, e),
        _ => from.clone(),
    }
}
