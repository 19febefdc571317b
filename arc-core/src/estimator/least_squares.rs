//! The recursive least-squares state and its one-sample update (the
//! formulas of the [module docs](super)).

use super::EstimatorSpec;
use crate::error::{DesignError, Field, StateError};
use crate::filter::OutputHold;
use crate::limits::MAX_THETA;
use crate::stage::{output_regressor, StageInput};
use crate::{Design, RobustForm};

/// The estimator: its settings for one design and sample time, and its state
/// (the estimate `θ_ls`, the covariance `P`, the previous output). Fixed
/// capacity; nothing is allocated.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimator {
    /// `λ = 1 − T_s/T_f` (1 without forgetting).
    lambda: f64,
    /// `P(0)` diagonal, `p0 θ_M,r²` (0 on known parameters).
    p_init: [f64; MAX_THETA],
    /// The cap `p_max θ_M,r²` (0 on known parameters).
    p_cap: [f64; MAX_THETA],
    /// `T_s·rate_r`: the largest change of `θ_ls,r` per sample.
    step_max: [f64; MAX_THETA],
    /// `T_s·σ_r`: the fraction of `θ_ls,r − θ̂_r` the pull closes per sample.
    pull_step: [f64; MAX_THETA],
    /// `θ_ls`.
    theta: [f64; MAX_THETA],
    /// `P` (dim θ × dim θ used; zero rows and columns on known parameters).
    p: [[f64; MAX_THETA]; MAX_THETA],
    /// `y_(k−1)`, `None` before the first sample.
    y_prev: Option<f64>,
    /// How the controller's η sees `y`: the half-sample output `ȳ` is
    /// fitted under [`OutputHold::Step`], `y_k` itself under
    /// [`OutputHold::Ramp`] (module docs).
    hold: OutputHold,
}

impl Estimator {
    /// The estimator of `design` at sample time `sample_time` with `spec`,
    /// starting at `θ_ls = θ_init`, `P = p0·diag(θ_M,r²)`.
    ///
    /// # Errors
    /// [`DesignError::ForgettingTime`] for a forgetting time that is not
    /// above `sample_time`; [`DesignError::NotPositive`] for a `p0`, `p_max`
    /// that is not a finite number > 0; [`DesignError::PullTooFast`] for a
    /// `T_s σ_r > 1` on an uncertain parameter;
    /// [`DesignError::CovarianceOverflow`] when the square of `p0 θ_M,r²` or
    /// `p_max θ_M,r²` overflows (the update multiplies covariance entries); [`DesignError::ListLength`],
    /// [`DesignError::NonFinite`] and [`DesignError::Negative`] for `rate`
    /// and `pull` lists that are not dim θ finite entries ≥ 0;
    /// [`DesignError::EstimatorWithBounded`] for a design with the bounded
    /// robust terms. `sample_time` must be finite and > 0
    /// ([`DesignError::SampleTime`]).
    pub fn new(
        design: &Design,
        sample_time: f64,
        spec: &EstimatorSpec<'_>,
    ) -> Result<Self, DesignError> {
        if design.robust() == RobustForm::Bounded {
            return Err(DesignError::EstimatorWithBounded);
        }
        if !(sample_time.is_finite() && sample_time > 0.0) {
            return Err(DesignError::SampleTime { value: sample_time });
        }
        let t_f = spec.forgetting_time;
        if t_f.is_nan() || t_f <= sample_time {
            return Err(DesignError::ForgettingTime {
                value: t_f,
                sample_time,
            });
        }
        for (field, value) in [(Field::P0, spec.p0), (Field::PMax, spec.p_max)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(DesignError::NotPositive { field, value });
            }
        }
        let dim = design.dim_theta();
        let list = |field: Field, v: &[f64]| -> Result<(), DesignError> {
            if v.len() != dim {
                return Err(DesignError::ListLength {
                    field,
                    expected: dim,
                    found: v.len(),
                    why: "dim θ = n + m + 1 + p",
                });
            }
            for (index, &value) in v.iter().enumerate() {
                if !value.is_finite() {
                    return Err(DesignError::NonFinite { field, index });
                }
                if value < 0.0 {
                    return Err(DesignError::Negative {
                        field,
                        index,
                        value,
                    });
                }
            }
            Ok(())
        };
        list(Field::EstimatorRate, spec.rate)?;
        list(Field::Pull, spec.pull)?;
        for &r in design.uncertain() {
            let step = sample_time * spec.pull[r];
            if step > 1.0 {
                return Err(DesignError::PullTooFast {
                    index: r,
                    value: spec.pull[r],
                    step,
                    sample_time,
                    max: 1.0 / sample_time,
                });
            }
        }
        let mut e = Estimator {
            lambda: if t_f.is_infinite() {
                1.0
            } else {
                1.0 - sample_time / t_f
            },
            p_init: [0.0; MAX_THETA],
            p_cap: [0.0; MAX_THETA],
            step_max: [0.0; MAX_THETA],
            pull_step: [0.0; MAX_THETA],
            theta: [0.0; MAX_THETA],
            p: [[0.0; MAX_THETA]; MAX_THETA],
            y_prev: None,
            hold: OutputHold::Step,
        };
        e.theta[..dim].copy_from_slice(design.theta_init());
        for &r in design.uncertain().iter().filter(|&&r| spec.rate[r] > 0.0) {
            let width = design.theta_max()[r] - design.theta_min()[r];
            let (init, cap) = (spec.p0 * width * width, spec.p_max * width * width);
            // The update forms products of two covariance entries.
            let fits = |v: f64| (v * v).is_finite();
            if !(fits(init) && fits(cap)) {
                return Err(DesignError::CovarianceOverflow {
                    field: if fits(init) { Field::PMax } else { Field::P0 },
                    value: if fits(init) { spec.p_max } else { spec.p0 },
                });
            }
            e.p_init[r] = init;
            e.p_cap[r] = cap;
            e.step_max[r] = sample_time * spec.rate[r];
            e.pull_step[r] = sample_time * spec.pull[r];
            e.p[r][r] = init;
        }
        Ok(e)
    }

    /// The estimate `θ_ls` (dim θ entries; known parameters at their value).
    pub fn estimate(&self, design: &Design) -> &[f64] {
        &self.theta[..design.dim_theta()]
    }

    /// The covariance entry `P_rs`.
    ///
    /// # Panics
    /// If `r` or `s` is not below [`MAX_THETA`].
    pub fn covariance(&self, r: usize, s: usize) -> f64 {
        self.p[r][s]
    }

    /// One sample: the regression at the stage input `x` *before* the
    /// filters advance, with the sample's output `y` (see the module docs).
    /// The new estimate and covariance are formed aside and written only
    /// when they are finite, so on error `self` is unchanged.
    ///
    /// # Errors
    /// [`StateError::NonFiniteLaw`] (`"estimator"`) when the prediction error,
    /// the new estimate or a new covariance diagonal entry is not finite.
    pub fn advance(
        &mut self,
        design: &Design,
        x: &StageInput<f64>,
        y: f64,
    ) -> Result<(), StateError> {
        let dim = design.dim_theta();
        let mut w = [0.0; MAX_THETA];
        let xi = output_regressor(design, x, &mut w);
        let y_mid = match (self.hold, self.y_prev) {
            (OutputHold::Step, Some(prev)) => 0.5 * (y + prev),
            _ => y,
        };
        let mut e = y_mid - xi;
        for (theta, w) in self.theta[..dim].iter().zip(&w[..dim]) {
            e -= theta * w;
        }
        let mut pw = [0.0; MAX_THETA];
        let mut wpw = 0.0;
        for r in 0..dim {
            let mut acc = 0.0;
            for s in 0..dim {
                acc += self.p[r][s] * w[s];
            }
            pw[r] = acc;
            wpw += w[r] * acc;
        }
        if !(e.is_finite() && wpw.is_finite()) {
            return Err(StateError::NonFiniteLaw { what: "estimator" });
        }
        if wpw < 0.0 {
            // P has lost its positive (semi)definiteness to rounding: restart
            // it from P(0) and learn nothing from this sample.
            self.reset_covariance(dim);
            self.y_prev = Some(y);
            return Ok(());
        }
        let lambda = self.lambda;
        let den = lambda + wpw;
        let mut theta = self.theta;
        for &r in design.uncertain().iter().filter(|&&r| self.p_init[r] > 0.0) {
            let step = (pw[r] * e / den).clamp(-self.step_max[r], self.step_max[r]);
            theta[r] = (self.theta[r] + step).clamp(design.theta_min()[r], design.theta_max()[r]);
        }
        let mut p = [[0.0; MAX_THETA]; MAX_THETA];
        for r in 0..dim {
            for s in 0..dim {
                p[r][s] = (self.p[r][s] - pw[r] * pw[s] / den) / lambda;
            }
        }
        let mut scale = [1.0; MAX_THETA];
        for &r in design.uncertain().iter().filter(|&&r| self.p_init[r] > 0.0) {
            let limit = self.p_cap[r].max(p[r][r] * lambda);
            if p[r][r] > limit {
                scale[r] = libm::sqrt(limit / p[r][r]);
            }
        }
        for r in 0..dim {
            for s in 0..dim {
                p[r][s] *= scale[r] * scale[s];
            }
        }
        if theta[..dim].iter().any(|v| !v.is_finite()) || (0..dim).any(|r| !p[r][r].is_finite()) {
            return Err(StateError::NonFiniteLaw { what: "estimator" });
        }
        self.theta = theta;
        for (row, new) in self.p[..dim].iter_mut().zip(&p[..dim]) {
            row[..dim].copy_from_slice(&new[..dim]);
        }
        self.y_prev = Some(y);
        Ok(())
    }

    /// Pull `theta_hat` toward the estimate: `θ̂_r ← clamp(θ̂_r + T_s σ_r
    /// (θ_ls,r − θ̂_r))` on the uncertain parameters.
    pub fn pull(&self, design: &Design, theta_hat: &mut [f64]) {
        for &r in design.uncertain() {
            let moved = theta_hat[r] + self.pull_step[r] * (self.theta[r] - theta_hat[r]);
            theta_hat[r] = moved.clamp(design.theta_min()[r], design.theta_max()[r]);
        }
    }

    /// Fit the output the filters see under `hold` (set by the controller,
    /// [`crate::Controller::with_output_hold`]).
    #[cfg(feature = "alloc")]
    pub(crate) fn set_output_hold(&mut self, hold: OutputHold) {
        self.hold = hold;
    }

    /// Forget `y_(k−1)`: the next sample's half-sample output is its own
    /// `y` (after the filters were set to a state the outputs do not
    /// continue from, say).
    pub fn forget_previous_output(&mut self) {
        self.y_prev = None;
    }

    /// `P ← P(0)`.
    fn reset_covariance(&mut self, dim: usize) {
        for r in 0..dim {
            self.p[r][..dim].fill(0.0);
            self.p[r][r] = self.p_init[r];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::poly::Complex;
    use crate::{DesignSpec, ObserverSpec, RobustSpec, StepSpec};
    use alloc::{vec, vec::Vec};

    /// n = 2, m = 0, p = 1, θ = [−a1, −a0, b0, c1] with a0 known (= 0).
    fn design() -> Design {
        let c = [1.0, 0.0, 1.0, 1.0];
        let steps = [
            StepSpec {
                g: 1.0,
                eps1: 1.0,
                eps2: 1.0,
                c_phi: &c,
                c_theta: &[],
            },
            StepSpec {
                g: 1.0,
                eps1: 1.0,
                eps2: 1.0,
                c_phi: &c,
                c_theta: &c,
            },
        ];
        Design::new(&DesignSpec {
            n: 2,
            m: 0,
            d: &[1.0],
            p: 1,
            observer: ObserverSpec::Poles(&[Complex::real(-3.0), Complex::real(-5.0)]),
            theta_min: &[-1e3, 0.0, 0.1, -1e3],
            theta_max: &[1e3, 0.0, 1e3, 1e3],
            theta_init: &[0.5, 0.0, 2.0, -0.25],
            gamma: &[1.0, 0.0, 1.0, 1.0],
            steps: &steps,
        })
        .expect("valid design")
    }

    const RATE: [f64; 4] = [1e300, 0.0, 1e300, 1e300];
    const PULL: [f64; 4] = [0.0; 4];

    fn spec<'a>(t_f: f64, p0: f64, p_max: f64) -> EstimatorSpec<'a> {
        EstimatorSpec {
            forgetting_time: t_f,
            p0,
            p_max,
            rate: &RATE,
            pull: &PULL,
        }
    }

    /// A stage input with every filter entry from `next` (a deterministic
    /// sequence in [−1, 1]).
    fn input(next: &mut impl FnMut() -> f64) -> StageInput<f64> {
        let mut x = StageInput::zeros();
        for i in 0..2 {
            x.eta[i] = next();
            x.lambda[i] = next();
            x.psi[i] = next();
        }
        x
    }

    fn sequence() -> impl FnMut() -> f64 {
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    #[test]
    fn without_forgetting_the_estimate_is_the_regularised_batch_least_squares_solution() {
        // Independent of the recursion: the normal equations of
        //   min Σ_k (ȳ_k − ξ_n,1 − θᵀw_k)² + (θ − θ0)ᵀ P0⁻¹ (θ − θ0)
        // over the estimated parameters (a0 is known and stays at 0). RLS
        // without forgetting solves them exactly; the test checks that the
        // recursion's θ satisfies them (residual relative to the right-hand
        // side).
        let d = design();
        let est0 = Estimator::new(&d, 0.01, &spec(f64::INFINITY, 1.0, 1e100)).unwrap();
        let mut est = est0.clone();
        let mut rnd = sequence();
        let est_idx = [0usize, 2, 3];
        let theta0 = d.theta_init().to_vec();
        let mut ata = vec![vec![0.0; 3]; 3];
        let mut atb = [0.0; 3];
        for (a, &r) in est_idx.iter().enumerate() {
            let w = d.theta_max()[r] - d.theta_min()[r];
            ata[a][a] = 1.0 / (w * w); // P0⁻¹ = diag(1/(p0 θ_M²)), p0 = 1
        }
        // The output is chosen so that the half-sample output ȳ_k is a
        // regression on θ_true = [−1.5, 0, 3, 0.75] plus noise: the estimates
        // stay inside their bounds, so no clamp acts.
        let theta_true = [-1.5, 0.0, 3.0, 0.75];
        let mut y_prev: Option<f64> = None;
        for _ in 0..40 {
            let x = input(&mut rnd);
            let mut w = [0.0; MAX_THETA];
            let xi = output_regressor(&d, &x, &mut w);
            let mut y_mid = xi + 0.1 * rnd();
            for j in 0..4 {
                y_mid += theta_true[j] * w[j];
            }
            let y = y_prev.map_or(y_mid, |p| 2.0 * y_mid - p);
            est.advance(&d, &x, y).unwrap();
            y_prev = Some(y);
            // Residual target after the fixed part (θ0 on every entry).
            let mut target = y_mid - xi;
            for j in 0..4 {
                target -= theta0[j] * w[j];
            }
            for (a, &r) in est_idx.iter().enumerate() {
                atb[a] += w[r] * target;
                for (b, &s) in est_idx.iter().enumerate() {
                    ata[a][b] += w[r] * w[s];
                }
            }
        }
        let got = est.estimate(&d);
        let delta: Vec<f64> = est_idx.iter().map(|&r| got[r] - theta0[r]).collect();
        let scale = atb.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        for a in 0..3 {
            let lhs: f64 = (0..3).map(|b| ata[a][b] * delta[b]).sum();
            assert!(
                (lhs - atb[a]).abs() <= 1e-9 * scale,
                "normal equation {a}: {lhs} vs {}",
                atb[a]
            );
        }
        // And the fit is near θ_true (the noise is 0.1).
        for &r in &est_idx {
            assert!((got[r] - theta_true[r]).abs() < 0.2, "θ[{r}] = {}", got[r]);
        }
        assert_eq!(est.estimate(&d)[1], 0.0, "the known a0 stays");
    }

    #[test]
    fn forgetting_without_excitation_grows_the_covariance_only_up_to_the_cap() {
        // w = 0 (all filters at zero): P ← P/λ each sample, capped at
        // p_max θ_M²; closed form P_rr(k) = min(p0 θ_M² λ^(−k), p_max θ_M²).
        let d = design();
        let (ts, t_f, p0, p_max) = (0.01, 0.5, 1e-3, 2e-3);
        let lambda = 1.0 - ts / t_f;
        let mut est = Estimator::new(&d, ts, &spec(t_f, p0, p_max)).unwrap();
        let x = StageInput::zeros();
        for k in 1..=60 {
            est.advance(&d, &x, 0.0).unwrap();
            for r in [0usize, 2, 3] {
                let w2 = (d.theta_max()[r] - d.theta_min()[r]).powi(2);
                let want = (p0 * w2 / lambda.powi(k)).min(p_max * w2);
                let got = est.covariance(r, r);
                assert!(
                    (got - want).abs() <= 1e-12 * want,
                    "k {k}, P[{r}][{r}] {got} vs {want}"
                );
            }
        }
        // An entry that starts above the cap is not enlarged.
        let mut next = Estimator::new(&d, ts, &spec(t_f, 10.0 * p_max, p_max)).unwrap();
        let start = next.covariance(0, 0);
        next.advance(&d, &x, 0.0).unwrap();
        // (P/λ)·(√(λP/(P/λ)))² is P up to rounding.
        let got = next.covariance(0, 0);
        assert!(
            (got - start).abs() <= 4.0 * f64::EPSILON * start,
            "{got} vs {start}"
        );
    }

    #[test]
    fn a_covariance_that_lost_its_definiteness_restarts_from_p0() {
        // wᵀPw < 0 can only come from rounding; forced here with P = −P(0):
        // the sample restarts P at P(0) and leaves θ_ls where it was.
        let d = design();
        let mut est = Estimator::new(&d, 0.01, &spec(f64::INFINITY, 1.0, 1.0)).unwrap();
        let fresh = est.clone();
        for r in [0usize, 2, 3] {
            est.p[r][r] = -est.p[r][r];
        }
        let mut rnd = sequence();
        let x = input(&mut rnd);
        est.advance(&d, &x, 0.3).unwrap();
        assert_eq!(est.estimate(&d), fresh.estimate(&d));
        for r in 0..4 {
            for s in 0..4 {
                assert_eq!(est.covariance(r, s), fresh.covariance(r, s), "P[{r}][{s}]");
            }
        }
    }

    #[test]
    fn a_non_finite_sample_leaves_the_estimator_unchanged() {
        let d = design();
        let mut est = Estimator::new(&d, 0.01, &spec(1.0, 1.0, 1.0)).unwrap();
        let mut rnd = sequence();
        est.advance(&d, &input(&mut rnd), 0.1).unwrap();
        let before = est.clone();
        let mut x = input(&mut rnd);
        x.lambda[0] = 1e300; // w·(P w) overflows
        assert!(est.advance(&d, &x, 0.2).is_err());
        assert_eq!(est, before);
    }

    #[test]
    fn the_pull_closes_its_fraction_of_the_gap_and_respects_the_bounds() {
        let d = design();
        let pull = [2.0, 0.0, 5.0, 0.0];
        let s = EstimatorSpec {
            pull: &pull,
            ..spec(f64::INFINITY, 1.0, 1.0)
        };
        let est = Estimator::new(&d, 0.01, &s).unwrap();
        // θ_ls = θ_init = [0.5, 0, 2, −0.25].
        let mut theta = [10.0, 0.0, 1e3, 7.0];
        est.pull(&d, &mut theta);
        // By hand: θ + T_s σ (θ_ls − θ).
        assert_eq!(theta[0], 10.0 + 0.02 * (0.5 - 10.0));
        assert_eq!(theta[2], 1e3 + 0.05 * (2.0 - 1e3));
        assert_eq!(theta[3], 7.0, "σ = 0: untouched");
        assert_eq!(theta[1], 0.0, "known");
    }

    #[test]
    fn bad_settings_are_refused_with_the_field() {
        let d = design();
        let e = |s: EstimatorSpec<'_>| Estimator::new(&d, 0.01, &s).unwrap_err();
        let f = |s: EstimatorSpec<'_>| e(s).location();
        assert_eq!(
            e(spec(0.01, 1.0, 1.0)),
            DesignError::ForgettingTime {
                value: 0.01,
                sample_time: 0.01
            }
        );
        let fast = [1.0, 0.0, 101.0, 1.0];
        assert_eq!(
            f(EstimatorSpec {
                pull: &fast,
                ..spec(1.0, 1.0, 1.0)
            }),
            (Field::Pull, Some(2))
        );
        assert_eq!(f(spec(f64::NAN, 1.0, 1.0)).0, Field::ForgettingTime);
        assert_eq!(f(spec(1.0, 0.0, 1.0)).0, Field::P0);
        assert_eq!(f(spec(1.0, 1.0, f64::INFINITY)).0, Field::PMax);
        assert_eq!(
            f(spec(1.0, 1e300, 1.0)).0,
            Field::P0,
            "(p0 θ_M²)² overflows"
        );
        let short = [1.0; 3];
        let negative = [1.0, 0.0, -1.0, 1.0];
        let nan = [1.0, 0.0, f64::NAN, 1.0];
        assert_eq!(
            f(EstimatorSpec {
                rate: &short,
                ..spec(1.0, 1.0, 1.0)
            }),
            (Field::EstimatorRate, None)
        );
        assert_eq!(
            f(EstimatorSpec {
                pull: &negative,
                ..spec(1.0, 1.0, 1.0)
            }),
            (Field::Pull, Some(2))
        );
        assert_eq!(
            f(EstimatorSpec {
                rate: &nan,
                ..spec(1.0, 1.0, 1.0)
            }),
            (Field::EstimatorRate, Some(2))
        );
        let bounded = d
            .with_robust(&RobustSpec {
                form: RobustForm::Bounded,
                delta_bar: 0.0,
                rate_max: &[1.0, 0.0, 1.0, 1.0],
            })
            .unwrap();
        assert_eq!(
            Estimator::new(&bounded, 0.01, &spec(1.0, 1.0, 1.0)).unwrap_err(),
            DesignError::EstimatorWithBounded
        );
    }
}
