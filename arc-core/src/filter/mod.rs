//! Kreisselmeier filters (K-filters) and their exact sampled form.
//!
//! With `A0` the observer matrix (first column `−k`, ones on the
//! super-diagonal), the filters are
//!
//! ```text
//! η' = A0 η + e_n y,    λ' = A0 λ + e_n u,    ψ_j' = A0 ψ_j + d q_j(y, t)  (j = 1..p)
//! ```
//!
//! with `d = [0_(n−l−1); d_l, …, d_0]`. The paper's other filters are algebraic
//! in these: `ξ_i = A0^i η` (`i = 0..n−1`), `ξ_n = −A0^n η`, `v_i = A0^i λ`
//! (`i = 0..m`). Because `A0` is a companion-like matrix, `A0 x` costs `O(n)`:
//! `(A0 x)_j = −k_j x_1 + x_(j+1)` (1-based, `x_(n+1) = 0`).
//!
//! [`Zoh`] advances the filters exactly over one sample with their inputs held.
//!
//! **How `y` is held** ([`OutputHold`]). `u` *is* held between samples (the
//! actuator's zero-order hold), so λ's advance is exact. `y` is not: the plant
//! moves on while the controller knows only its samples. Holding `y_(k−1)`
//! over `[t_(k−1), t_k]` (the paper's sampled form, [`OutputHold::Step`])
//! feeds η a staircase that lags `y` by half a sample, so that for `y` moving
//! at speed `ẏ` the filters see an output `ẏ T_s/2` behind.
//! [`OutputHold::Ramp`] draws `y` over that sample along the straight line
//! from `y_(k−1)` to `y_k` instead — both known at `t_k`, so nothing is
//! extrapolated — exact for a ramp and `O(T_s² ÿ)` off otherwise. The basis
//! inputs `q_j(y_k, t_k)` stay held either way.

mod discretize;
pub mod expm;

pub use discretize::Zoh;

/// How the K-filters see `y` between two samples (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OutputHold {
    /// `y_k` held over `[t_k, t_(k+1)]`: the zero-order hold of every filter
    /// input (the default, and the sampled form of the paper's filters).
    #[default]
    Step,
    /// `y` along the straight line from `y_(k−1)` to `y_k` over `[t_(k−1),
    /// t_k]` (an interpolating first-order hold): at sample `k`, before the
    /// law, η gains `Γ_r (y_k − y_(k−1))` ([`Zoh::gamma_ramp`]; nothing at the
    /// first sample), which turns its held-`y_(k−1)` advance into the exact
    /// one along the line; it then advances with `y_k` held as under `Step`.
    Ramp,
}

impl OutputHold {
    /// What a spec may write for `output_hold`, for error messages.
    pub const EXPECTED: &'static str = "expected \"step\" (y_k held between samples, the default) or \"ramp\" (y along the straight line between consecutive samples)";

    /// The hold spelled `name` in a spec (`"step"` or `"ramp"`).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "step" => Some(OutputHold::Step),
            "ramp" => Some(OutputHold::Ramp),
            _ => None,
        }
    }
}

use crate::Scalar;

/// `out = A0 x` for `A0 = [−k | I_(n−1); 0]` (first column `−k`, ones on the
/// super-diagonal), with `n = x.len()`.
///
/// # Panics
/// If `k` or `out` is shorter than `x`.
#[inline]
pub fn a0_mul<S: Scalar>(k: &[f64], x: &[S], out: &mut [S]) {
    let n = x.len();
    for j in 0..n {
        let mut v = x[0].scale(-k[j]);
        if j + 1 < n {
            v += x[j + 1];
        }
        out[j] = v;
    }
}
