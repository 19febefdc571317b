//! Saturation recovery: a reference governor around the sampled loop.
//!
//! When the actuator limit is hit, the law's errors `z_i` grow with the
//! reference running away from the plant; the nonlinear gains grow with them,
//! and the loop can lock into a `±u_max` limit cycle instead of returning to
//! tracking. The governor keeps the reference the law sees — the *governed*
//! reference `y_g = y_r + e` — near the plant while the limit is active, and
//! returns it to the user's reference `y_r` once it is not. The law itself is
//! unchanged: with the limit never active and a reference starting at rest,
//! `e ≡ 0` and the controller sees exactly `y_r`.
//!
//! **The deviation filter.** `e` is the output of the unit-gain low-pass
//! `ω_g^(ρ+1)/(s + ω_g)^(ρ+1)` (bandwidth `ω_g`, rad/s) driven by
//! `σ_k (y_k − y_r(t_k))`, with `σ_k = 1` on samples whose control was
//! saturated and `0` otherwise, held over the sample like the K-filters'
//! inputs and advanced by its exact ZOH. Its state is `x = (e, ė, …, e^(ρ))`,
//! so `y_g^(k) = y_r^(k) + e^(k)` for `k = 0..ρ`: the governed reference has
//! the `ρ` continuous derivatives the law consumes whenever `y_r` does (only
//! `e^(ρ+1)` jumps, at sample instants). While saturated, `e` tends to
//! `y − y_r` (the governed reference waits for the plant); afterwards it decays
//! with the governor's `ρ + 1` poles at `−ω_g`, so `y_g` rejoins `y_r`.
//!
//! **Start.** At the first sample the state is set so that the governed
//! reference starts where the plant is, at rest: `e = y_0 − y_r(t_0)`,
//! `e^(k) = −y_r^(k)(t_0)` (`k ≥ 1`), i.e. `y_g = (y_0, 0, …, 0)` at `t_0`
//! (the filters start at zero, which assumes the plant at rest). A reference
//! with `ẏ_r(0) ≠ 0`, or one that starts away from the output, is then blended
//! in over a few `1/ω_g` instead of appearing as a jump in `z`.
//!
//! **Adaptation.** On a saturated sample the estimate is held
//! (`θ̂_(k+1) = θ̂_k`): the `z_i` then carry the input the actuator did not
//! deliver, which is no parametric error, and adapting on it would drive
//! `θ̂` to its bounds.
//!
//! What the governor promises (checked in `tests/it/saturation.rs`): `y_g`
//! equals `y_r` to the bit while no sample saturates and the reference starts
//! at rest; `(e, …, e^(ρ))` is continuous (its increments over one sample are
//! those of the exact filter); `e → 0` at the filter's rate once the limit is
//! released; θ̂ does not move on saturated samples.

use crate::error::{DesignError, StateError};
use crate::filter::expm::{expm, MAX_AUG};
use crate::limits::{MAX_RHO, MAX_THETA};
use crate::{Basis, Controller, Sample};

/// Capacity of the governor state `(e, …, e^(ρ))`.
const DIM: usize = MAX_RHO + 1;

/// The reference governor of a sampled loop (module docs).
#[derive(Clone, Copy, Debug)]
pub struct Governor {
    rho: usize,
    bandwidth: f64,
    /// `e^(A_g T_s)` (state dimension `ρ + 1`).
    phi: [[f64; DIM]; DIM],
    /// `∫_0^T_s e^(A_g s) ds b_g`.
    gamma: [f64; DIM],
    /// `(e, ė, …, e^(ρ))`.
    state: [f64; DIM],
    started: bool,
}

impl Governor {
    /// The governor for relative degree `rho` with bandwidth `bandwidth`
    /// (rad/s, finite and > 0) at sample time `sample_time` (s).
    ///
    /// # Errors
    /// [`DesignError::Governor`] for a bandwidth that is not finite and
    /// positive or whose filter matrices overflow; [`DesignError::SampleTime`]
    /// for a bad sample time.
    ///
    /// # Panics
    /// If `rho` is 0 or above [`MAX_RHO`].
    pub fn new(rho: usize, bandwidth: f64, sample_time: f64) -> Result<Self, DesignError> {
        assert!(
            (1..=MAX_RHO).contains(&rho),
            "ρ = {rho} outside 1..={MAX_RHO}"
        );
        if !(sample_time.is_finite() && sample_time > 0.0) {
            return Err(DesignError::SampleTime { value: sample_time });
        }
        if !(bandwidth.is_finite() && bandwidth > 0.0) {
            return Err(DesignError::Governor { value: bandwidth });
        }
        // x = (e, …, e^(ρ)), x' = A x + b w, A the companion matrix of
        // (s + ω)^(ρ+1), b = ω^(ρ+1) e_ρ. Balanced with D = diag(ω^k):
        // D⁻¹AD = ω·(companion of (s + 1)^(ρ+1)), D⁻¹b = ω e_ρ, so every entry
        // is of order ω; then Φ = D Φ' D⁻¹ and Γ = D Γ'.
        let dim = rho + 1;
        let mut m = [[0.0; MAX_AUG]; MAX_AUG];
        let mut binom = 1.0; // C(ρ+1, k)
        for k in 0..dim {
            if k + 1 < dim {
                m[k][k + 1] = bandwidth;
            }
            m[rho][k] = -binom * bandwidth;
            binom = binom * (dim - k) as f64 / (k + 1) as f64;
        }
        m[rho][dim] = bandwidth;
        let e = expm(&m, sample_time, dim + 1);
        let pow = |k: i32| libm::pow(bandwidth, f64::from(k));
        let mut g = Governor {
            rho,
            bandwidth,
            phi: [[0.0; DIM]; DIM],
            gamma: [0.0; DIM],
            state: [0.0; DIM],
            started: false,
        };
        for i in 0..dim {
            for j in 0..dim {
                g.phi[i][j] = e[i][j] * pow(i as i32 - j as i32);
            }
            g.gamma[i] = e[i][dim] * pow(i as i32);
        }
        let finite = g.phi[..dim]
            .iter()
            .all(|r| r[..dim].iter().all(|v| v.is_finite()))
            && g.gamma[..dim].iter().all(|v| v.is_finite());
        if !finite {
            return Err(DesignError::Governor { value: bandwidth });
        }
        Ok(g)
    }

    /// The bandwidth `ω_g` (rad/s).
    pub fn bandwidth(&self) -> f64 {
        self.bandwidth
    }
    /// `Φ_g = e^(A_g T_s)`, row `i` (`ρ + 1` entries).
    pub fn phi_row(&self, i: usize) -> &[f64] {
        &self.phi[i][..=self.rho]
    }
    /// `Γ_g` (`ρ + 1` entries).
    pub fn gamma(&self) -> &[f64] {
        &self.gamma[..=self.rho]
    }
    /// The deviation `(e, ė, …, e^(ρ))` (zero before the first sample).
    pub fn deviation(&self) -> &[f64] {
        &self.state[..=self.rho]
    }
    /// Whether the first sample has set the state.
    pub fn started(&self) -> bool {
        self.started
    }
    /// Forget the state: the next sample starts the governed reference at the
    /// plant again.
    pub fn reset(&mut self) {
        self.state = [0.0; DIM];
        self.started = false;
    }

    /// The governed reference `y_g^(k) = y_r^(k) + e^(k)` (`k = 0..ρ`) for a
    /// sample with output `y` and reference `yr` (`ρ + 1` entries), written
    /// into `out`; at the first sample this sets the state (module docs,
    /// *Start*) — call [`Governor::advance`] after the sample either way.
    ///
    /// # Panics
    /// If `yr` or `out` has fewer than `ρ + 1` entries.
    pub fn governed(&mut self, y: f64, yr: &[f64], out: &mut [f64]) {
        let dim = self.rho + 1;
        if !self.started {
            self.state[0] = y - yr[0];
            for k in 1..dim {
                self.state[k] = -yr[k];
            }
            self.started = true;
        }
        for k in 0..dim {
            out[k] = yr[k] + self.state[k];
        }
    }

    /// Advance the deviation over one sample, with input `y − y_r` if the
    /// sample's control was saturated and 0 otherwise:
    /// `x ← Φ_g x + Γ_g σ (y − y_r)`, summed as the K-filters' advance.
    pub fn advance(&mut self, saturated: bool, y: f64, yr0: f64) {
        let dim = self.rho + 1;
        let w = if saturated { y - yr0 } else { 0.0 };
        let mut next = [0.0; DIM];
        for i in 0..dim {
            let mut acc = self.gamma[i] * w;
            for j in 0..dim {
                acc += self.phi[i][j] * self.state[j];
            }
            next[i] = acc;
        }
        self.state = next;
    }
}

/// One governed sample.
#[derive(Clone, Copy, Debug)]
pub struct GovernedSample {
    /// The controller's sample (computed with the governed reference).
    pub sample: Sample,
    /// The governed reference `y_g, ẏ_g, …` the law was given (`ρ + 1` entries used).
    pub governed: [f64; MAX_RHO + 1],
}

/// A [`Controller`] with a reference [`Governor`]: the sampled loop with
/// saturation recovery (module docs). Build it from a controller with an
/// actuator limit; without one nothing ever saturates and only the start
/// blend acts.
#[derive(Clone, Debug)]
pub struct GovernedController<B> {
    controller: Controller<B>,
    governor: Governor,
}

impl<B: Basis> GovernedController<B> {
    /// `controller` with a governor of bandwidth `bandwidth` (rad/s) at the
    /// controller's sample time.
    ///
    /// # Errors
    /// As [`Governor::new`].
    pub fn new(controller: Controller<B>, bandwidth: f64) -> Result<Self, DesignError> {
        let governor = Governor::new(
            controller.design().rho(),
            bandwidth,
            controller.zoh().sample_time(),
        )?;
        Ok(Self {
            controller,
            governor,
        })
    }

    /// The controller.
    pub fn controller(&self) -> &Controller<B> {
        &self.controller
    }
    /// The governor.
    pub fn governor(&self) -> &Governor {
        &self.governor
    }

    /// One sample at `t` with output `y` and the user's reference `yr`
    /// (`y_r … y_r^(ρ)`): the law runs on the governed reference; on a
    /// saturated sample θ̂ is held; then the governor advances. On error
    /// nothing changes (as [`Controller::step`]).
    pub fn step(&mut self, t: f64, y: f64, yr: &[f64]) -> Result<GovernedSample, StateError> {
        let rho = self.controller.design().rho();
        if yr.len() != rho + 1 {
            return Err(StateError::Length {
                field: "yr",
                expected: rho + 1,
                found: yr.len(),
            });
        }
        crate::law::check_finite("t", &[t])?;
        crate::law::check_finite("y", &[y])?;
        crate::law::check_finite("yr", yr)?;
        let mut governor = self.governor;
        let mut governed = [0.0; MAX_RHO + 1];
        governor.governed(y, yr, &mut governed);
        let mut theta = [0.0; MAX_THETA];
        let dim = self.controller.design().dim_theta();
        theta[..dim].copy_from_slice(self.controller.theta_hat());
        let sample = self.controller.step(t, y, &governed[..=rho])?;
        if sample.saturated {
            // Hold θ̂: restore the estimate the sample started from (the
            // filters keep their advance, the ramp hold its previous output
            // and an estimator its own, as in the generated steps; the
            // restored θ̂ lay in its bounds).
            self.controller.restore_theta_hat(&theta[..dim]);
        }
        governor.advance(sample.saturated, y, yr[0]);
        self.governor = governor;
        Ok(GovernedSample { sample, governed })
    }
}
