//! The flat layouts of a traced law: its state inputs and outputs
//! ([`Layout`]) and its runtime gains ([`GainLayout`]).

use alloc::vec;
use alloc::vec::Vec;

use super::Sym;
use crate::limits::{MAX_RHO, MAX_THETA};
use crate::{Design, Gains};

/// Dimensions and the flat layouts of the generated `eval`:
///
/// `in  = [t, y, η (n), λ (n), ψ (p rows of n), θ̂ (dim θ), y_r … y_r^(ρ)]`,
/// `out = [u, z (ρ), α (ρ), τ (dim θ), θ̂' (dim θ)]` — the `arc eval` fields in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// deg A.
    pub n: usize,
    /// Number of basis functions.
    pub p: usize,
    /// dim θ.
    pub dim: usize,
    /// Relative degree.
    pub rho: usize,
}

impl Layout {
    /// The layout of `design`.
    pub fn of(design: &Design) -> Self {
        Self {
            n: design.n(),
            p: design.p(),
            dim: design.dim_theta(),
            rho: design.rho(),
        }
    }
    /// Offset of η in `in`.
    pub fn eta(&self) -> usize {
        2
    }
    /// Offset of λ in `in`.
    pub fn lambda(&self) -> usize {
        2 + self.n
    }
    /// Offset of ψ in `in`.
    pub fn psi(&self) -> usize {
        2 + 2 * self.n
    }
    /// Offset of θ̂ in `in`.
    pub fn theta(&self) -> usize {
        2 + 2 * self.n + self.p * self.n
    }
    /// Offset of `y_r` in `in`.
    pub fn yr(&self) -> usize {
        self.theta() + self.dim
    }
    /// Length of `in`.
    pub fn in_len(&self) -> usize {
        self.yr() + self.rho + 1
    }
    /// Offset of τ in `out` (`u` at 0, z at 1, α at `1 + ρ`).
    pub fn tau(&self) -> usize {
        1 + 2 * self.rho
    }
    /// Offset of θ̂' in `out`.
    pub fn theta_dot(&self) -> usize {
        self.tau() + self.dim
    }
    /// Length of `out`.
    pub fn out_len(&self) -> usize {
        self.theta_dot() + self.dim
    }
    /// Index of `q_1` among the traced program's outputs (which stop after τ
    /// and continue with `q`, not θ̂': see [`super::trace::TracedLaw::law`]).
    pub fn q_out(&self) -> usize {
        self.theta_dot()
    }
}

/// Whether the traced law has its tuning baked in or reads it at run time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TuningInputs {
    /// The design's gains and bounds are constants of the program (folded).
    Baked,
    /// They are inputs after the state: `program.inputs = in_len + gains_len`,
    /// laid out by [`GainLayout`].
    Runtime,
}

/// The flat layout of runtime gains (after the state inputs):
/// `[g (ρ), ε1 (ρ), ε2 (ρ), C_φ (ρ rows of dim θ), C_θ (ρ rows of dim θ),
/// Γ (dim θ), θ_min (dim θ), θ_max (dim θ), δ̄, θ̇_M (dim θ)]` — the spec's
/// fields, step by step (δ̄ and θ̇_M are read by the bounded robust terms only,
/// C_φ and C_θ by the canonical ones).
/// Entries the structure never reads (known parameters, step 1's C_θ) are
/// slots all the same, so the layout depends on ρ and dim θ only.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GainLayout {
    /// Relative degree.
    pub rho: usize,
    /// dim θ.
    pub dim: usize,
}

impl GainLayout {
    /// Offset of `g_i` (`i` 1-based).
    pub fn g(&self, i: usize) -> usize {
        i - 1
    }
    /// Offset of `ε_i1`.
    pub fn eps1(&self, i: usize) -> usize {
        self.rho + i - 1
    }
    /// Offset of `ε_i2`.
    pub fn eps2(&self, i: usize) -> usize {
        2 * self.rho + i - 1
    }
    /// Offset of `C_φi,j`.
    pub fn c_phi(&self, i: usize, j: usize) -> usize {
        3 * self.rho + (i - 1) * self.dim + j
    }
    /// Offset of `C_θi,j`.
    pub fn c_theta(&self, i: usize, j: usize) -> usize {
        3 * self.rho + (self.rho + i - 1) * self.dim + j
    }
    /// Offset of `Γ_j`.
    pub fn gamma(&self, j: usize) -> usize {
        3 * self.rho + 2 * self.rho * self.dim + j
    }
    /// Offset of `θ_min,j`.
    pub fn theta_min(&self, j: usize) -> usize {
        self.gamma(self.dim) + j
    }
    /// Offset of `θ_max,j`.
    pub fn theta_max(&self, j: usize) -> usize {
        self.gamma(2 * self.dim) + j
    }
    /// Offset of `δ̄`.
    pub fn delta_bar(&self) -> usize {
        self.gamma(3 * self.dim)
    }
    /// Offset of `θ̇_M,j`.
    pub fn rate_max(&self, j: usize) -> usize {
        self.delta_bar() + 1 + j
    }
    /// Number of gain slots.
    pub fn len(&self) -> usize {
        self.rate_max(self.dim)
    }
    /// Whether there is none (never: ρ ≥ 1).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// `gains` flattened in this layout (the design's own: [`Design::gains`]).
    pub fn flatten(&self, gains: &Gains<f64>) -> Vec<f64> {
        let mut v = vec![0.0; self.len()];
        self.for_each(|k, get| v[k] = get(gains));
        v
    }
    /// Visit every slot with its offset and its accessor.
    fn for_each(&self, mut f: impl FnMut(usize, &dyn Fn(&Gains<f64>) -> f64)) {
        for i in 1..=self.rho {
            f(self.g(i), &|g| g.g[i - 1]);
            f(self.eps1(i), &|g| g.eps1[i - 1]);
            f(self.eps2(i), &|g| g.eps2[i - 1]);
            for j in 0..self.dim {
                f(self.c_phi(i, j), &|g| g.c_phi[i - 1][j]);
                f(self.c_theta(i, j), &|g| g.c_theta[i - 1][j]);
            }
        }
        for j in 0..self.dim {
            f(self.gamma(j), &|g| g.gamma[j]);
            f(self.theta_min(j), &|g| g.theta_min[j]);
            f(self.theta_max(j), &|g| g.theta_max[j]);
            f(self.rate_max(j), &|g| g.rate_max[j]);
        }
        f(self.delta_bar(), &|g| g.delta_bar);
    }
    /// Gains whose every used slot is `slot(offset)`.
    pub(crate) fn symbolic<'g>(&self, slot: impl Fn(usize) -> Sym<'g>) -> Gains<Sym<'g>> {
        let mut g = Gains::filled(Sym::Const(0.0));
        debug_assert!(self.rho <= MAX_RHO && self.dim <= MAX_THETA);
        for i in 1..=self.rho {
            g.g[i - 1] = slot(self.g(i));
            g.eps1[i - 1] = slot(self.eps1(i));
            g.eps2[i - 1] = slot(self.eps2(i));
            for j in 0..self.dim {
                g.c_phi[i - 1][j] = slot(self.c_phi(i, j));
                g.c_theta[i - 1][j] = slot(self.c_theta(i, j));
            }
        }
        for j in 0..self.dim {
            g.gamma[j] = slot(self.gamma(j));
            g.theta_min[j] = slot(self.theta_min(j));
            g.theta_max[j] = slot(self.theta_max(j));
            g.rate_max[j] = slot(self.rate_max(j));
        }
        g.delta_bar = slot(self.delta_bar());
        g
    }
}
