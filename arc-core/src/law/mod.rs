//! The algebraic control law at one instant: `u`, the `z_i`, `α_i`, `φ_i`,
//! `k_is`, the adaptation function `τ = Σ_j φ_j z_j` and `θ̂' = Proj(Γτ)`.
//! No filter is advanced (this is what `arc eval` prints).
//!
//! `u = α_ρ − v_m,ρ+1`, with `v_m,n+1 := 0` (for `m = 0`, `u = α_ρ`).

#[cfg(feature = "alloc")]
mod compiled;

#[cfg(feature = "std")]
pub use compiled::OPTIMISE_MAX;
#[cfg(feature = "alloc")]
pub use compiled::{evaluate, Law};

use crate::error::StateError;
use crate::limits::{MAX_RHO, MAX_THETA};
use crate::stage::{Regressor, StageInput, StageOut};
use crate::{Design, Scalar};

/// The branch-free part of the law on any scalar: everything but the
/// projection (which compares, so it is applied on `f64` only). Assembled
/// from the stages' outputs by [`assemble`]; recorded on the symbolic scalar
/// it is the whole law as an expression graph.
#[derive(Clone, Copy, Debug)]
pub struct Algebraic<S> {
    /// The control `u = α_ρ − v_m,ρ+1`.
    pub u: S,
    /// `z_1..z_ρ`.
    pub z: [S; MAX_RHO],
    /// `α_1..α_ρ`.
    pub alpha: [S; MAX_RHO],
    /// `φ_1..φ_ρ`, each dim θ entries.
    pub phi: [[S; MAX_THETA]; MAX_RHO],
    /// `k_1s..k_ρs`.
    pub k_s: [S; MAX_RHO],
    /// `τ = Σ φ_j z_j` (summed in stage order).
    pub tau: [S; MAX_THETA],
}

/// The law's branch-free outputs from the stages' outputs `stages` (`ρ`
/// entries, stage 1 first) at `x`: `τ = Σ φ_i z_i` summed in stage order,
/// `u = α_ρ − v_m,ρ+1`.
pub fn assemble<S: Scalar>(
    design: &Design,
    x: &StageInput<S>,
    stages: &[StageOut<S>],
) -> Algebraic<S> {
    let rho = design.rho();
    let dim = design.dim_theta();
    let zero = S::zero();
    let mut out = Algebraic {
        u: zero,
        z: [zero; MAX_RHO],
        alpha: [zero; MAX_RHO],
        phi: [[zero; MAX_THETA]; MAX_RHO],
        k_s: [zero; MAX_RHO],
        tau: [zero; MAX_THETA],
    };
    for i in 1..=rho {
        let s = &stages[i - 1];
        out.z[i - 1] = s.z;
        out.alpha[i - 1] = s.alpha;
        out.k_s[i - 1] = s.k_s;
        out.phi[i - 1] = s.phi;
        for j in 0..dim {
            out.tau[j] += s.phi[j] * s.z;
        }
    }
    out.u = if rho < design.n() {
        out.alpha[rho - 1] - Regressor::new(design, x).v_m[rho]
    } else {
        out.alpha[rho - 1]
    };
    out
}

/// The law's outputs at one state (fixed capacity; `ρ` and `dim θ` entries used).
#[derive(Clone, Copy, Debug)]
pub struct LawOutput {
    /// The control `u` (before any actuator limit).
    pub u: f64,
    /// `z_1..z_ρ`.
    pub z: [f64; MAX_RHO],
    /// `α_1..α_ρ`.
    pub alpha: [f64; MAX_RHO],
    /// `φ_1..φ_ρ`, each dim θ entries.
    pub phi: [[f64; MAX_THETA]; MAX_RHO],
    /// `k_1s..k_ρs`.
    pub k_s: [f64; MAX_RHO],
    /// `τ = Σ φ_j z_j`.
    pub tau: [f64; MAX_THETA],
    /// `θ̂' = Proj(Γτ)`; with the bounded robust terms limited to
    /// `|θ̂'_j| ≤ θ̇_M,j` ([`crate::theta::limit_rate`]).
    pub theta_hat_dot: [f64; MAX_THETA],
}

impl LawOutput {
    /// All zeros.
    pub fn zeros() -> Self {
        Self {
            u: 0.0,
            z: [0.0; MAX_RHO],
            alpha: [0.0; MAX_RHO],
            phi: [[0.0; MAX_THETA]; MAX_RHO],
            k_s: [0.0; MAX_RHO],
            tau: [0.0; MAX_THETA],
            theta_hat_dot: [0.0; MAX_THETA],
        }
    }
}

/// `Err(NonFinite)` at the first non-finite entry of `values`.
pub(crate) fn check_finite(field: &'static str, values: &[f64]) -> Result<(), StateError> {
    match values.iter().position(|a| !a.is_finite()) {
        Some(index) => Err(StateError::NonFinite { field, index }),
        None => Ok(()),
    }
}

/// `Err(ThetaOutOfBounds)` at the first θ̂ entry outside `[θ_min, θ_max]`.
pub(crate) fn check_theta_bounds(design: &Design, theta: &[f64]) -> Result<(), StateError> {
    for (j, &value) in theta.iter().enumerate() {
        let (min, max) = (design.theta_min[j], design.theta_max[j]);
        if value < min || value > max {
            return Err(StateError::ThetaOutOfBounds {
                index: j,
                value,
                min,
                max,
            });
        }
    }
    Ok(())
}

/// Check that a state is admissible for `design`: finite, θ̂ within bounds.
pub fn check_state(design: &Design, x: &StageInput<f64>) -> Result<(), StateError> {
    let n = design.n();
    check_finite("t", &[x.t])?;
    check_finite("y", &[x.y])?;
    check_finite("eta", &x.eta[..n])?;
    check_finite("lambda", &x.lambda[..n])?;
    check_finite("psi", &x.psi[..n * design.p()])?;
    check_finite("theta_hat", &x.theta[..design.dim_theta()])?;
    check_finite("yr", &x.yr[..=design.rho()])?;
    check_theta_bounds(design, &x.theta[..design.dim_theta()])
}

/// `θ̂' = Proj(Γτ)` into `out` (with the bounded robust terms limited to
/// `|θ̂'_j| ≤ θ̇_M,j`) from `out.tau` at `theta`, then `Err` if `u` or `θ̂'`
/// is not finite.
#[cfg(feature = "alloc")]
pub(crate) fn project_and_check(
    design: &Design,
    theta: &[f64],
    out: &mut LawOutput,
) -> Result<(), StateError> {
    project_rates(design, theta, out.u, &out.tau, &mut out.theta_hat_dot)
}

/// `θ̂'_j = Proj(Γτ)_j` for `j < D` (`D` = dim θ) into `theta_hat_dot`
/// (limited to `|θ̂'_j| ≤ θ̇_M,j` with the bounded robust terms); returns
/// whether every rate is finite.
#[inline]
fn project_fixed<const D: usize>(
    design: &Design,
    theta: &[f64],
    tau: &[f64],
    theta_hat_dot: &mut [f64],
) -> bool {
    use crate::theta::{limit_rate, project};
    use crate::RobustForm;
    fn chunk<const D: usize>(v: &[f64]) -> &[f64; D] {
        v.first_chunk().expect("dim θ entries")
    }
    let (th, tau) = (chunk::<D>(theta), chunk::<D>(tau));
    let (min, max, gamma) = (
        chunk::<D>(&design.theta_min),
        chunk::<D>(&design.theta_max),
        chunk::<D>(&design.gamma),
    );
    let known: &[bool; D] = design.known.first_chunk().expect("dim θ entries");
    let out: &mut [f64; D] = theta_hat_dot.first_chunk_mut().expect("dim θ entries");
    for j in 0..D {
        out[j] = project(th[j], min[j], max[j], known[j], gamma[j] * tau[j]);
    }
    // The bounded robust terms assume |θ̂'_j| ≤ θ̇_M,j.
    if design.robust() == RobustForm::Bounded {
        let rate_max = chunk::<D>(&design.rate_max);
        for j in 0..D {
            out[j] = limit_rate(out[j], rate_max[j]);
        }
    }
    out.iter().fold(true, |ok, v| ok & v.is_finite())
}

/// `θ̂' = Proj(Γτ)` (rate-limited for the bounded robust terms) into
/// `theta_hat_dot`, then the finiteness of `u` and `θ̂'`: the part of
/// [`project_and_check`] a sample's update needs.
#[cfg_attr(not(feature = "alloc"), allow(dead_code))] // the controller's (alloc)
pub(crate) fn project_rates(
    design: &Design,
    theta: &[f64],
    u: f64,
    tau: &[f64],
    theta_hat_dot: &mut [f64],
) -> Result<(), StateError> {
    let finite = crate::limits::with_dim!(
        design.dim_theta(),
        project_fixed(design, theta, tau, theta_hat_dot)
    );
    if !u.is_finite() {
        return Err(StateError::NonFiniteLaw { what: "u" });
    }
    if !finite {
        return Err(StateError::NonFiniteLaw {
            what: "theta_hat_dot",
        });
    }
    Ok(())
}
