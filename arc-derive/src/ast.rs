//! The syntax of `plant!`: a module of sections and constants, parsed into
//! borrowed-free views that keep every token (for spans). What the values
//! mean is decided in `valid.rs`.

use syn::parse::{Parse, ParseStream};
use syn::{braced, token, Attribute, Ident, Token, Type, Visibility};

/// `#[attrs] vis mod NAME { items }`.
pub(crate) struct PlantInput {
    /// Outer attributes of the module (doc comments), passed on.
    pub attrs: Vec<Attribute>,
    /// The module's visibility.
    pub vis: Visibility,
    /// The module's name.
    pub name: Ident,
    /// The body, in source order.
    pub items: Vec<Item>,
}

/// One item of the body.
pub(crate) enum Item {
    /// `const NAME: TYPE = EXPR;`
    Const(Box<ConstItem>),
    /// `NAME { key = value; … }`
    Section(Section),
    /// `key = value;` outside any section (reported with a hint).
    Stray(Entry),
}

/// `const NAME: TYPE = EXPR;`
pub(crate) struct ConstItem {
    /// The constant's name.
    pub name: Ident,
    /// Its declared type (must be `f64`).
    pub ty: Type,
    /// Its value.
    pub value: syn::Expr,
}

/// `NAME { key = value; … }`
pub(crate) struct Section {
    /// The section's name (`plant`, `observer`, …).
    pub name: Ident,
    /// The braces.
    pub brace: token::Brace,
    /// The entries, in source order.
    pub entries: Vec<Entry>,
}

/// `key = value;`
pub(crate) struct Entry {
    /// The key.
    pub key: Ident,
    /// The value, as a Rust expression.
    pub value: syn::Expr,
}

/// Outer attributes, of which only doc comments are allowed (and ignored).
fn doc_comments_only(input: ParseStream<'_>) -> syn::Result<()> {
    for attr in input.call(Attribute::parse_outer)? {
        if !attr.path().is_ident("doc") {
            return Err(syn::Error::new_spanned(
                attr,
                "only doc comments may annotate the items of a `plant!` block",
            ));
        }
    }
    Ok(())
}

impl Parse for Entry {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let key: Ident = input.parse()?;
        input.parse::<Token![=]>()?;
        let value: syn::Expr = input.parse()?;
        input.parse::<Token![;]>()?;
        Ok(Entry { key, value })
    }
}

impl Parse for PlantInput {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let attrs = input.call(Attribute::parse_outer)?;
        let vis: Visibility = input.parse()?;
        if !input.peek(Token![mod]) {
            return Err(input.error(
                "expected `mod NAME { … }`: `plant!` declares a plant as a module, e.g. `pub mod motor { plant { n = 2; … } … }`",
            ));
        }
        input.parse::<Token![mod]>()?;
        let name: Ident = input.parse()?;
        let content;
        braced!(content in input);
        let mut items = Vec::new();
        while !content.is_empty() {
            content.call(doc_comments_only)?;
            if content.peek(Token![const]) {
                content.parse::<Token![const]>()?;
                let name: Ident = content.parse()?;
                content.parse::<Token![:]>()?;
                let ty: Type = content.parse()?;
                content.parse::<Token![=]>()?;
                let value: syn::Expr = content.parse()?;
                content.parse::<Token![;]>()?;
                items.push(Item::Const(Box::new(ConstItem { name, ty, value })));
            } else if content.peek(Ident) && content.peek2(Token![=]) {
                items.push(Item::Stray(content.parse()?));
            } else if content.peek(Ident) && content.peek2(token::Brace) {
                let name: Ident = content.parse()?;
                let body;
                let brace = braced!(body in content);
                let mut entries = Vec::new();
                while !body.is_empty() {
                    body.call(doc_comments_only)?;
                    entries.push(body.parse()?);
                }
                items.push(Item::Section(Section {
                    name,
                    brace,
                    entries,
                }));
            } else {
                return Err(content.error(
                    "expected a section (`plant { … }`, `observer { … }`, `adaptation { … }`, `step { … }`, `controller { … }`) or `const NAME: f64 = …;`",
                ));
            }
        }
        if !input.is_empty() {
            return Err(input
                .error("unexpected tokens after the module: `plant!` takes one `mod NAME { … }`"));
        }
        Ok(PlantInput {
            attrs,
            vis,
            name,
            items,
        })
    }
}
