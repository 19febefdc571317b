//! # arc-derive
//!
//! Compile-time specialisation of ARC plants: the plant's law traced with
//! `arc-codegen`'s symbolic tracer and expanded to a module of straight-line
//! code — the same items `arc gen --lang rust` writes (see
//! `arc_codegen::emit::rust`): consts `N`, `P`, `DIM_THETA`, `RHO`, `IN_LEN`,
//! `OUT_LEN`, `SAMPLE_TIME`, `fn eval`, `struct Controller` with `step`. The
//! expansion is `no_std`; it calls the elementary functions of the `libm`
//! arc-core re-exports, at `::arc::core` — a crate that depends on the facade
//! `arc` needs nothing else. A crate that depends on `arc-core` and
//! `arc-derive` without `arc` passes `arc_core = ::arc_core` to
//! [`from_spec!`] (`plant!` expects `arc`).
//!
//! Only the plant's *structure* is compiled in — orders, D(s), observer,
//! basis, which parameters are known (θ_min = θ_max), the sample time. The
//! gains and bounds are a run-time value: the module has a `Tuning` type
//! (`Tuning::SPEC` holds the declared values, `Tuning::check` the rules),
//! `Controller::with_tuning` / `set_tuning`, and `eval_with(gains, in, out)`
//! next to `eval` (the declared tuning), so a tuning change needs no
//! recompilation. `bake = true` (`controller { bake = true; }` in `plant!`, an
//! argument of `from_spec!`) folds the declared tuning into the code instead:
//! fewer loads and multiplications, no `Tuning` type.
//!
//! Two front ends, one expansion:
//!
//! - [`plant!`]: a plant declared in Rust source, basis functions written as
//!   Rust expressions in `y` and `t`;
//! - [`from_spec!`]: a spec file (docs/guide/spec.md), read at compile time.
//!
//! # `plant!`
//!
//! A module whose body mirrors the spec file: one section per TOML table
//! (`plant`, `observer`, `adaptation`, one `step` per `[[step]]`,
//! `controller`), the same keys written `key = value;`, and the
//! `[constants]` as `const` items. The linear motor of
//! `examples/specs/motor.toml`:
//!
//! ```
//! arc_derive::plant! {
//!     /// The iron-core linear motor of Xu & Yao (2006) §5.
//!     pub mod motor {
//!         /// Magnet pitch (m).
//!         const P: f64 = 0.06;
//!         plant {
//!             n = 2;
//!             m = 0;
//!             d = [1.0];
//!             basis = [
//!                 (2.0 * PI * y / P).cos(),
//!                 (2.0 * PI * y / P).sin(),
//!                 (6.0 * PI * y / P).cos(),
//!                 (6.0 * PI * y / P).sin(),
//!             ];
//!         }
//!         observer {
//!             poles = [-200.0, -200.0]; // or k = [400.0, 4e4]; complex poles as (re, im)
//!         }
//!         adaptation {
//!             //            −a1   −a0   b0    c1     c2     c3     c4
//!             theta_min  = [-30.0, 0.0, 10.0, -10.0, -10.0, -10.0, -10.0];
//!             theta_max  = [-1.5,  0.0, 80.0,  10.0,  10.0,  10.0,  10.0];
//!             theta_init = [-6.25, 0.0, 25.0,   0.0,   0.0,   0.0,   0.0];
//!             gamma      = [1e6,   0.0, 1e6,    1e6,   1e6,   1e6,   1e6];
//!         }
//!         step {
//!             g = 200.0;
//!             eps1 = 5e-3;
//!             eps2 = 5e-3;
//!             c_phi = [1e-5, 0.0, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5];
//!         }
//!         step {
//!             g = 210.0;
//!             eps1 = 1.0;
//!             eps2 = 1.0;
//!             c_phi = [1e-5, 0.0, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5];
//!             c_theta = [7.072e4, 0.0, 7.072e4, 7.072e4, 7.072e4, 7.072e4, 7.072e4];
//!         }
//!         controller {
//!             sample_time = 4e-4; // s
//!             u_max = 10.0;       // optional
//!         }
//!     }
//! }
//!
//! let mut ctl = motor::Controller::new();
//! let u = ctl.step(0.0, 0.0, &[0.0; motor::RHO + 1]).unwrap();
//! assert_eq!((motor::N, motor::P, motor::DIM_THETA), (2, 4, 7));
//! assert!(u.is_finite());
//! ```
//!
//! | section | keys | spec file |
//! |---|---|---|
//! | `const NAME: f64 = …;` | | `[constants] NAME = …` |
//! | `plant { … }` | `n`, `m` (integers), `d`, `basis` (optional; `p = 0` without) | `[plant]` |
//! | `observer { … }` | `poles` (numbers or `(re, im)` pairs) or `k` | `[observer]` |
//! | `adaptation { … }` | `theta_min`, `theta_max`, `theta_init`, `gamma`, `rate_max` (bounded robust terms) | `[adaptation]` |
//! | `step { … }`, once per step i = 1..ρ | `g`, `eps1`, `eps2`, `c_phi`, `c_theta` (steps ≥ 2; canonical robust terms only) | `[[step]]` |
//! | `controller { … }` | `sample_time` (required here), `u_max` (optional), `robust = "canonical"` / `"bounded"` and `delta_bar` (optional), `governor` (optional, rad/s), `output_hold = "step"` / `"ramp"` (optional), `bake` (optional, `true` or `false`) | `[controller]` (`bake` has no TOML twin) |
//!
//! Sections may come in any order (the steps in step order); doc comments
//! may annotate any item; outer attributes and the visibility of the module
//! are passed on. Numbers are literals or constant expressions of literals,
//! `PI` and the declared constants (`theta_max = [2.0 * P, …]`). A constant
//! may use the constants declared before it.
//!
//! ## Basis functions
//!
//! Rust expressions in `y` (the output) and `t` (the time) from
//!
//! - number literals (`2`, `0.5`, `1e-3`, `-1.0`, suffix `f64` allowed; a
//!   minus directly before a literal makes a negative number, as in the spec
//!   language), `y`, `t`, `PI` (or `core::f64::consts::PI`,
//!   `std::f64::consts::PI`) and the declared constants;
//! - `+ - * /`, unary `-`, parentheses;
//! - the methods `.sin() .cos() .tan() .exp() .ln() .sqrt() .tanh() .atan()`,
//!   `.powi(k)` (an integer literal `|k| ≤ 64`) and `.powf(e)`, or the call
//!   forms `f64::sin(x)`, `f64::powi(x, k)`, ….
//!
//! They become the spec language's trees directly (`(2.0 * PI * y / P).cos()`
//! is `cos(2*pi*y/P)`, `y.powi(2)` is `y^2`, `x.powf(e)` is `x^e`), so they
//! evaluate exactly as the same basis in a spec file; `x.powf(e)` with an
//! integer-valued constant `e` is computed as `powi` (see
//! `arc_codegen::expr`).
//!
//! ## Errors
//!
//! Every error points at the user's tokens: an unknown name, operator, method
//! or syntax in a basis function at that sub-expression; unknown, repeated or
//! misplaced keys and sections at their name; a missing key at its section.
//! Independent mistakes are reported together. The design itself (orders,
//! list lengths against dim θ, bounds, gains, observer, the number of steps)
//! is checked by `arc_core::Design::new`, and its error is shown at the field
//! it names — at the list element when it names one:
//!
//! ```text
//! error: adaptation.theta_init[2] = 90 lies outside [10, 80] (theta_min, theta_max)
//!   --> src/main.rs:12:40
//!    |
//! 12 |         theta_init = [-6.25, 0.0, 90.0, 0.0, 0.0, 0.0, 0.0];
//!    |                                   ^^^^
//! ```
//!
//! # `from_spec!`
//!
//! ```ignore
//! arc::derive::from_spec!("examples/specs/motor.toml", name = motor, sample_time = 4e-4);
//! // or, tuning folded in: from_spec!("…", name = motor, bake = true)
//! let mut ctl = motor::Controller::new();
//! let u = ctl.step(t, y, &[yr, yr_dot, yr_ddot])?;
//! ```
//!
//! The path is relative to the invoking crate's `CARGO_MANIFEST_DIR`, and a
//! change to the file recompiles; `sample_time` (s) defaults to the spec's
//! `[controller] sample_time`. Errors in the spec are reported at the path
//! literal, with the file's line and column. `arc_core = PATH` (default
//! `::arc::core`) says where arc-core is when the crate does not depend on
//! `arc`: `from_spec!("…", name = motor, arc_core = ::arc_core)`.
#![warn(missing_docs)]

mod ast;
mod basis;
mod errors;
mod expand;
mod fields;
mod read;
mod spec_file;
mod valid;

use proc_macro::TokenStream;

/// Specialise a plant declared in Rust source (see the crate docs).
#[proc_macro]
pub fn plant(input: TokenStream) -> TokenStream {
    let input = syn::parse_macro_input!(input as ast::PlantInput);
    plant_expand(&input)
        .unwrap_or_else(syn::Error::into_compile_error)
        .into()
}

fn plant_expand(input: &ast::PlantInput) -> syn::Result<proc_macro2::TokenStream> {
    let declared = valid::Declared::new(input)?;
    let name = declared.name();
    let target = expand::Target {
        attrs: &input.attrs,
        vis: &input.vis,
        name,
        default_doc: format!(
            " `{name}`: the controller of the plant declared here, specialised at compile time."
        ),
        arc_core: expand::DEFAULT_ARC_CORE.to_string(),
    };
    expand::expand_model(
        &target,
        &declared.design,
        &declared.basis,
        declared.sample_time,
        declared.u_max,
        declared.governor,
        declared.output_hold,
        declared.bake,
        &format!(
            "Declared with plant! at sample time {:e} s.",
            declared.sample_time
        ),
        proc_macro2::TokenStream::new(),
        &|e| declared.locate(e),
    )
}

/// Expand a spec file into a specialised controller module (see the crate docs).
#[proc_macro]
pub fn from_spec(input: TokenStream) -> TokenStream {
    let args = syn::parse_macro_input!(input as spec_file::Args);
    spec_file::expand(&args)
        .unwrap_or_else(syn::Error::into_compile_error)
        .into()
}
