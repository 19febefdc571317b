//! A validated controller design: plant structure, observer, θ bounds and rates,
//! and the gains of every backstepping step.
//!
//! [`Design::new`] is the only place the invariants are checked: afterwards the
//! stage recursion and the controller can rely on `n ≥ 2`, `0 ≤ m ≤ l ≤ n − 2`,
//! `d_l ≠ 0`, a Hurwitz `A0`, `θ_min ≤ θ_init ≤ θ_max`, `b_min > 0`, `Γ ≥ 0`,
//! `g_i, ε_i1, ε_i2 > 0`, `C_φ ≥ 0` and `C_θ > 0` on uncertain parameters.

use crate::error::{DesignError, Field};
use crate::limits::{MAX_N, MAX_P, MAX_RHO, MAX_THETA};
use crate::poly::{is_hurwitz, monic_from_roots, Complex};
use crate::stage::robust::{RobustForm, BOUNDED_KAPPA};
use crate::theta::ParamKind;
use crate::tuning::{Gains, Tuning};

/// How the observer polynomial `det(sI − A0)` is given.
#[derive(Clone, Copy, Debug)]
pub enum ObserverSpec<'a> {
    /// The `n` roots (rad/s); complex ones in conjugate pairs, all with `re < 0`.
    Poles(&'a [Complex]),
    /// `k = [k_1, …, k_n]` directly (checked Hurwitz).
    Gains(&'a [f64]),
}

/// The gains of one backstepping step `i` (docs/design/conventions.md, canonical stages).
#[derive(Clone, Copy, Debug)]
pub struct StepSpec<'a> {
    /// `g_i > 0`: the nominal feedback gain (1/s); Theorem 1's rate is `λρ = 2 min g_i`.
    pub g: f64,
    /// `ε_i1 > 0`: weight of the parametric robust term `h_i/(4 ε_i1)`.
    pub eps1: f64,
    /// `ε_i2 > 0`: weight of the disturbance robust term (`1/(4 ε_12)` at step 1,
    /// `(∂α_(i−1)/∂y)²/(4 ε_i2)` after).
    pub eps2: f64,
    /// Diagonal of `C_φi` (dim θ entries, ≥ 0).
    pub c_phi: &'a [f64],
    /// Diagonal of `C_θi` (dim θ entries, > 0 on uncertain parameters); empty for step 1.
    pub c_theta: &'a [f64],
}

/// The robust terms of a design (see [`Design::with_robust`] and [`RobustForm`]).
#[derive(Clone, Copy, Debug)]
pub struct RobustSpec<'a> {
    /// Canonical (the default) or bounded robust terms.
    pub form: RobustForm,
    /// `δ̄ ≥ 0`: the stated bound of the lumped disturbance `|Δ̄_1|` (units of
    /// ẏ; 0 when the plant is exactly in the class and starts at rest with the
    /// filters at zero). The bounded terms attenuate exactly that much; the
    /// canonical terms do not read it (it states the `δ̄_1` Theorem 1's bound
    /// is evaluated with).
    pub delta_bar: f64,
    /// `θ̇_M`: for the bounded terms, dim θ entries ≥ 0 (> 0 where Γ > 0;
    /// ignored on known parameters), the limit `|θ̂'_r| ≤ θ̇_M,r` the sampled
    /// loop puts on the adaptation; empty for the canonical terms.
    pub rate_max: &'a [f64],
}

impl RobustSpec<'static> {
    /// The canonical terms with `δ̄ = 0` (what [`Design::new`] builds).
    pub const CANONICAL: RobustSpec<'static> = RobustSpec {
        form: RobustForm::Canonical,
        delta_bar: 0.0,
        rate_max: &[],
    };
}

/// Everything that defines a controller, as borrowed slices (see [`Design::new`]).
#[derive(Clone, Copy, Debug)]
pub struct DesignSpec<'a> {
    /// Plant order `n = deg A`.
    pub n: usize,
    /// Numerator degree `m = deg B`.
    pub m: usize,
    /// `D(s)` coefficients, highest power first (`[d_l, …, d_0]`).
    pub d: &'a [f64],
    /// Number of disturbance basis functions `p`.
    pub p: usize,
    /// Observer.
    pub observer: ObserverSpec<'a>,
    /// Lower bounds of θ.
    pub theta_min: &'a [f64],
    /// Upper bounds of θ.
    pub theta_max: &'a [f64],
    /// Initial estimate θ̂(0).
    pub theta_init: &'a [f64],
    /// Diagonal of the adaptation rate Γ (≥ 0).
    pub gamma: &'a [f64],
    /// One entry per step, `i = 1..ρ`.
    pub steps: &'a [StepSpec<'a>],
}

/// Validated gains of one step (fixed capacity).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepGains {
    /// `g_i`.
    pub g: f64,
    /// `ε_i1`.
    pub eps1: f64,
    /// `ε_i2`.
    pub eps2: f64,
    /// `C_φi` diagonal; zero on known parameters.
    pub c_phi: [f64; MAX_THETA],
    /// `C_θi` diagonal; zero on known parameters and for step 1.
    pub c_theta: [f64; MAX_THETA],
}

/// A validated design. Cheap to copy, no allocation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Design {
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) l: usize,
    pub(crate) p: usize,
    /// `d ∈ Rⁿ`: `[0_(n−l−1); d_l, …, d_0]`.
    pub(crate) d: [f64; MAX_N],
    /// Observer gains `k_1..k_n`.
    pub(crate) k: [f64; MAX_N],
    pub(crate) theta_min: [f64; MAX_THETA],
    pub(crate) theta_max: [f64; MAX_THETA],
    pub(crate) theta_init: [f64; MAX_THETA],
    /// Γ, zero on known parameters.
    pub(crate) gamma: [f64; MAX_THETA],
    pub(crate) known: [bool; MAX_THETA],
    /// Indices of the uncertain parameters, in θ order.
    pub(crate) uncertain: [usize; MAX_THETA],
    pub(crate) n_uncertain: usize,
    /// `‖θ_M‖² = Σ_uncertain (θ_max − θ_min)²`.
    pub(crate) theta_m_sq: f64,
    pub(crate) steps: [StepGains; MAX_RHO],
    /// Which robust terms the stages use (structure).
    pub(crate) robust: RobustForm,
    /// `δ̄ ≥ 0`, the stated bound of `|Δ̄_1|` (read by the bounded terms).
    pub(crate) delta_bar: f64,
    /// `θ̇_M ≥ 0`, the adaptation rate limit of the bounded terms (zero on
    /// known parameters and for the canonical terms).
    pub(crate) rate_max: [f64; MAX_THETA],
    /// What the recursion multiplies by, derived from the above.
    pub(crate) tuning: Tuning<f64>,
}

fn check_len(
    field: Field,
    list: &[f64],
    expected: usize,
    why: &'static str,
) -> Result<(), DesignError> {
    if list.len() != expected {
        return Err(DesignError::ListLength {
            field,
            expected,
            found: list.len(),
            why,
        });
    }
    check_finite(field, list)
}

fn check_finite(field: Field, list: &[f64]) -> Result<(), DesignError> {
    match list.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(DesignError::NonFinite { field, index }),
        None => Ok(()),
    }
}

fn positive(field: Field, value: f64) -> Result<(), DesignError> {
    if !value.is_finite() {
        return Err(DesignError::NotFinite { field });
    }
    if value <= 0.0 {
        return Err(DesignError::NotPositive { field, value });
    }
    Ok(())
}

impl Design {
    /// Validate a design. The first rule that fails is returned; the order is
    /// plant → observer → θ lists → steps.
    pub fn new(spec: &DesignSpec<'_>) -> Result<Self, DesignError> {
        let (n, m, p) = (spec.n, spec.m, spec.p);
        if n < 2 {
            return Err(DesignError::PlantOrder { n });
        }
        if n > MAX_N {
            return Err(DesignError::Capacity {
                field: Field::N,
                what: "n",
                value: n,
                max: MAX_N,
            });
        }
        if m + 2 > n {
            return Err(DesignError::NumeratorDegree { n, m });
        }
        if n - m > MAX_RHO {
            return Err(DesignError::Capacity {
                field: Field::M,
                what: "the relative degree ρ = n − m",
                value: n - m,
                max: MAX_RHO,
            });
        }
        if spec.d.is_empty() {
            return Err(DesignError::ListLength {
                field: Field::D,
                expected: m + 1,
                found: 0,
                why: "D(s) needs at least deg B + 1 coefficients",
            });
        }
        check_finite(Field::D, spec.d)?;
        let l = spec.d.len() - 1;
        if l < m || l + 2 > n {
            return Err(DesignError::DisturbanceDegree { n, m, l });
        }
        if spec.d[0] == 0.0 {
            return Err(DesignError::LeadingDisturbanceCoefficient);
        }
        if p > MAX_P {
            return Err(DesignError::Capacity {
                field: Field::Basis,
                what: "p",
                value: p,
                max: MAX_P,
            });
        }
        if n + m + 1 + p > MAX_THETA {
            return Err(DesignError::Capacity {
                field: Field::Basis,
                what: "dim θ = n + m + 1 + p",
                value: n + m + 1 + p,
                max: MAX_THETA,
            });
        }
        let mut d = [0.0; MAX_N];
        d[n - l - 1..n].copy_from_slice(spec.d);

        let k = observer_gains(n, spec.observer)?;

        let dim = n + m + 1 + p;
        let why = "dim θ = n + m + 1 + p";
        check_len(Field::ThetaMin, spec.theta_min, dim, why)?;
        check_len(Field::ThetaMax, spec.theta_max, dim, why)?;
        check_len(Field::ThetaInit, spec.theta_init, dim, why)?;
        check_len(Field::Gamma, spec.gamma, dim, why)?;
        let mut design = Design {
            n,
            m,
            l,
            p,
            d,
            k,
            theta_min: [0.0; MAX_THETA],
            theta_max: [0.0; MAX_THETA],
            theta_init: [0.0; MAX_THETA],
            gamma: [0.0; MAX_THETA],
            known: [false; MAX_THETA],
            uncertain: [0; MAX_THETA],
            n_uncertain: 0,
            theta_m_sq: 0.0,
            steps: [StepGains {
                g: 0.0,
                eps1: 0.0,
                eps2: 0.0,
                c_phi: [0.0; MAX_THETA],
                c_theta: [0.0; MAX_THETA],
            }; MAX_RHO],
            robust: RobustForm::Canonical,
            delta_bar: 0.0,
            rate_max: [0.0; MAX_THETA],
            tuning: Tuning::zeros(),
        };
        for j in 0..dim {
            let (min, max, init, gamma) = (
                spec.theta_min[j],
                spec.theta_max[j],
                spec.theta_init[j],
                spec.gamma[j],
            );
            if min > max {
                return Err(DesignError::Bounds { index: j, min, max });
            }
            if init < min || init > max {
                return Err(DesignError::InitOutOfBounds {
                    index: j,
                    value: init,
                    min,
                    max,
                });
            }
            if gamma < 0.0 {
                return Err(DesignError::NegativeGamma {
                    index: j,
                    value: gamma,
                });
            }
            let known = min == max;
            design.theta_min[j] = min;
            design.theta_max[j] = max;
            design.theta_init[j] = init;
            design.known[j] = known;
            if !known {
                design.gamma[j] = gamma;
                design.uncertain[design.n_uncertain] = j;
                design.n_uncertain += 1;
                design.theta_m_sq += (max - min) * (max - min);
            }
        }
        if !design.theta_m_sq.is_finite() {
            return Err(DesignError::Overflow {
                field: Field::ThetaMax,
                value: design.theta_m_sq,
            });
        }
        if spec.theta_min[n] <= 0.0 {
            return Err(DesignError::HighFrequencyGainBound {
                index: n,
                b_min: spec.theta_min[n],
            });
        }

        let rho = n - m;
        if spec.steps.len() != rho {
            return Err(DesignError::StepCount {
                expected: rho,
                found: spec.steps.len(),
            });
        }
        for (i0, s) in spec.steps.iter().enumerate() {
            let i = i0 + 1;
            positive(Field::G(i), s.g)?;
            positive(Field::Eps1(i), s.eps1)?;
            positive(Field::Eps2(i), s.eps2)?;
            check_len(Field::CPhi(i), s.c_phi, dim, why)?;
            let gains = &mut design.steps[i0];
            gains.g = s.g;
            gains.eps1 = s.eps1;
            gains.eps2 = s.eps2;
            for j in 0..dim {
                if s.c_phi[j] < 0.0 {
                    return Err(DesignError::Negative {
                        field: Field::CPhi(i),
                        index: j,
                        value: s.c_phi[j],
                    });
                }
                if !design.known[j] {
                    gains.c_phi[j] = s.c_phi[j];
                }
            }
            if 1.0 / (4.0 * s.eps1) == f64::INFINITY || 1.0 / (4.0 * s.eps2) == f64::INFINITY {
                let (field, value) = if 1.0 / (4.0 * s.eps1) == f64::INFINITY {
                    (Field::Eps1(i), s.eps1)
                } else {
                    (Field::Eps2(i), s.eps2)
                };
                return Err(DesignError::Overflow { field, value });
            }
            if i == 1 {
                if !s.c_theta.is_empty() {
                    return Err(DesignError::StepOneCTheta);
                }
            } else {
                check_len(Field::CTheta(i), s.c_theta, dim, why)?;
                for j in 0..dim {
                    if design.known[j] {
                        continue;
                    }
                    if s.c_theta[j] <= 0.0 {
                        return Err(DesignError::CThetaNotPositive {
                            field: Field::CTheta(i),
                            index: j,
                            value: s.c_theta[j],
                        });
                    }
                    gains.c_theta[j] = s.c_theta[j];
                }
            }
        }
        design.tuning = Tuning::from_gains(&design, &design.gains());
        Ok(design)
    }

    /// The same design with other adaptation rates Γ (dim θ entries, ≥ 0;
    /// ignored on known parameters). `Γ = 0` on the cogging amplitudes gives the
    /// paper's ARC2; `Γ = 0` everywhere the deterministic robust controller.
    pub fn with_gamma(&self, gamma: &[f64]) -> Result<Self, DesignError> {
        check_len(
            Field::Gamma,
            gamma,
            self.dim_theta(),
            "dim θ = n + m + 1 + p",
        )?;
        let mut d = *self;
        for (j, &g) in gamma.iter().enumerate() {
            if g < 0.0 {
                return Err(DesignError::NegativeGamma { index: j, value: g });
            }
            d.gamma[j] = if d.known[j] { 0.0 } else { g };
        }
        d.tuning = Tuning::from_gains(&d, &d.gains());
        Ok(d)
    }

    /// The same design with the robust terms of `spec` (see [`RobustSpec`]).
    ///
    /// # Errors
    /// [`DesignError::DeltaBar`] for a negative or non-finite `δ̄`;
    /// [`DesignError::RateMaxUnused`] for a rate limit with the canonical
    /// terms; for the bounded terms, [`DesignError::ListLength`] /
    /// [`DesignError::NonFinite`] / [`DesignError::Negative`] for a
    /// `rate_max` list that is not dim θ finite entries ≥ 0,
    /// [`DesignError::RateMaxZero`] for an adapted parameter (Γ_r > 0) with
    /// `θ̇_M,r = 0`; [`DesignError::Overflow`] when `δ̄²`, `q θ̇_M,r²` or a
    /// bounded term's `(ε_ij/κ)²` overflows f64.
    pub fn with_robust(&self, spec: &RobustSpec<'_>) -> Result<Self, DesignError> {
        let delta_bar = spec.delta_bar;
        if !(delta_bar.is_finite() && delta_bar >= 0.0) {
            return Err(DesignError::DeltaBar { value: delta_bar });
        }
        if !(delta_bar * delta_bar).is_finite() {
            return Err(DesignError::Overflow {
                field: Field::DeltaBar,
                value: delta_bar,
            });
        }
        let mut d = *self;
        d.robust = spec.form;
        d.delta_bar = delta_bar;
        d.rate_max = [0.0; MAX_THETA];
        match spec.form {
            RobustForm::Canonical => {
                if !spec.rate_max.is_empty() {
                    return Err(DesignError::RateMaxUnused);
                }
                // From a bounded design (whose C_φ, C_θ are zero): the
                // canonical terms divide by C_θ.
                for i in 2..=self.rho() {
                    for &j in self.uncertain() {
                        let value = self.steps[i - 1].c_theta[j];
                        if value <= 0.0 {
                            return Err(DesignError::CThetaNotPositive {
                                field: Field::CTheta(i),
                                index: j,
                                value,
                            });
                        }
                    }
                }
            }
            RobustForm::Bounded => {
                check_len(
                    Field::RateMax,
                    spec.rate_max,
                    self.dim_theta(),
                    "dim θ = n + m + 1 + p",
                )?;
                let q = self.n_uncertain as f64;
                for (j, &rate) in spec.rate_max.iter().enumerate() {
                    if rate < 0.0 {
                        return Err(DesignError::Negative {
                            field: Field::RateMax,
                            index: j,
                            value: rate,
                        });
                    }
                    if self.known[j] {
                        continue;
                    }
                    if rate == 0.0 && self.gamma[j] > 0.0 {
                        return Err(DesignError::RateMaxZero {
                            index: j,
                            gamma: self.gamma[j],
                        });
                    }
                    if !(q * rate * rate).is_finite() {
                        return Err(DesignError::Overflow {
                            field: Field::RateMax,
                            value: rate,
                        });
                    }
                    d.rate_max[j] = rate;
                }
                for i in 1..=self.rho() {
                    // The bounded terms have no C_φ, C_θ nonlinear damping.
                    d.steps[i - 1].c_phi = [0.0; MAX_THETA];
                    d.steps[i - 1].c_theta = [0.0; MAX_THETA];
                    let st = &self.steps[i - 1];
                    for (field, eps) in [(Field::Eps1(i), st.eps1), (Field::Eps2(i), st.eps2)] {
                        let e = eps / BOUNDED_KAPPA;
                        if !(e * e).is_finite() {
                            return Err(DesignError::Overflow { field, value: eps });
                        }
                    }
                }
            }
        }
        d.tuning = Tuning::from_gains(&d, &d.gains());
        Ok(d)
    }

    /// Which robust terms the stages use.
    pub fn robust(&self) -> RobustForm {
        self.robust
    }
    /// `δ̄`, the stated bound of `|Δ̄_1|` (0 unless set by [`Design::with_robust`]).
    pub fn delta_bar(&self) -> f64 {
        self.delta_bar
    }
    /// `θ̇_M`, the adaptation rate limit `|θ̂'_r| ≤ θ̇_M,r` of the bounded
    /// terms (zero on known parameters; all zero for the canonical terms,
    /// which have none).
    pub fn rate_max(&self) -> &[f64] {
        &self.rate_max[..self.dim_theta()]
    }

    /// The same plant, observer, bounds, rates and gains with only the first
    /// `p` basis functions and their amplitudes `c_1 … c_p` (the other entries
    /// of θ and of every gain list dropped): for example the paper's cogging
    /// basis from a design that also adapts friction and a load. The basis
    /// handed to the controller must be cut alike. `p` above the design's p
    /// keeps it whole.
    pub fn first_disturbances(&self, p: usize) -> Result<Self, DesignError> {
        let dim = self.n + self.m + 1 + p.min(self.p);
        let cut = |v: &[f64]| {
            let mut a = [0.0; MAX_THETA];
            a[..dim].copy_from_slice(&v[..dim]);
            a
        };
        let lists: [[f64; MAX_THETA]; 2 * MAX_RHO] = core::array::from_fn(|k| {
            let s = &self.steps[(k / 2).min(MAX_RHO - 1)];
            if k % 2 == 0 {
                cut(&s.c_phi)
            } else {
                cut(&s.c_theta)
            }
        });
        let steps: [StepSpec<'_>; MAX_RHO] = core::array::from_fn(|i| StepSpec {
            g: self.steps[i].g,
            eps1: self.steps[i].eps1,
            eps2: self.steps[i].eps2,
            c_phi: &lists[2 * i][..dim],
            c_theta: if i == 0 {
                &[]
            } else {
                &lists[2 * i + 1][..dim]
            },
        });
        let (min, max, init, gamma) = (
            cut(self.theta_min()),
            cut(self.theta_max()),
            cut(self.theta_init()),
            cut(self.gamma()),
        );
        let cut_design = Design::new(&DesignSpec {
            n: self.n,
            m: self.m,
            d: &self.d_vector()[self.n - self.l - 1..],
            p: p.min(self.p),
            observer: ObserverSpec::Gains(self.k()),
            theta_min: &min[..dim],
            theta_max: &max[..dim],
            theta_init: &init[..dim],
            gamma: &gamma[..dim],
            steps: &steps[..self.rho()],
        })?;
        match self.robust {
            RobustForm::Canonical => Ok(cut_design),
            RobustForm::Bounded => cut_design.with_robust(&RobustSpec {
                form: self.robust,
                delta_bar: self.delta_bar,
                rate_max: &cut(self.rate_max())[..dim],
            }),
        }
    }

    /// Plant order `n`.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Numerator degree `m`.
    pub fn m(&self) -> usize {
        self.m
    }
    /// Disturbance-filter degree `l`.
    pub fn l(&self) -> usize {
        self.l
    }
    /// Number of basis functions `p`.
    pub fn p(&self) -> usize {
        self.p
    }
    /// Relative degree `ρ = n − m` (the number of backstepping steps).
    pub fn rho(&self) -> usize {
        self.n - self.m
    }
    /// `dim θ = n + m + 1 + p`.
    pub fn dim_theta(&self) -> usize {
        self.n + self.m + 1 + self.p
    }
    /// Observer gains `k_1..k_n`.
    pub fn k(&self) -> &[f64] {
        &self.k[..self.n]
    }
    /// The vector `d = [0_(n−l−1); d_l, …, d_0]` of the ψ filters.
    pub fn d_vector(&self) -> &[f64] {
        &self.d[..self.n]
    }
    /// Lower bounds θ_min.
    pub fn theta_min(&self) -> &[f64] {
        &self.theta_min[..self.dim_theta()]
    }
    /// Upper bounds θ_max.
    pub fn theta_max(&self) -> &[f64] {
        &self.theta_max[..self.dim_theta()]
    }
    /// Initial estimate θ̂(0).
    pub fn theta_init(&self) -> &[f64] {
        &self.theta_init[..self.dim_theta()]
    }
    /// Adaptation rates Γ (zero on known parameters).
    pub fn gamma(&self) -> &[f64] {
        &self.gamma[..self.dim_theta()]
    }
    /// How parameter `j` is treated.
    ///
    /// # Panics
    /// If `j ≥` [`MAX_THETA`] (indices up to `dim θ − 1` are meaningful).
    pub fn kind(&self, j: usize) -> ParamKind {
        if self.known[j] {
            ParamKind::Known
        } else if self.gamma[j] > 0.0 {
            ParamKind::Adapted
        } else {
            ParamKind::Uncertain
        }
    }
    /// Indices of the uncertain parameters.
    pub fn uncertain(&self) -> &[usize] {
        &self.uncertain[..self.n_uncertain]
    }
    /// `b_min = θ_min,n > 0`.
    pub fn b_min(&self) -> f64 {
        self.theta_min[self.n]
    }
    /// `‖θ_M‖²`, over uncertain parameters.
    pub fn theta_m_sq(&self) -> f64 {
        self.theta_m_sq
    }
    /// The tuning as written (gains, rates, bounds; see [`Gains`]).
    pub fn gains(&self) -> Gains<f64> {
        let mut g = Gains::filled(0.0);
        for i in 0..self.rho() {
            let s = &self.steps[i];
            (g.g[i], g.eps1[i], g.eps2[i]) = (s.g, s.eps1, s.eps2);
            g.c_phi[i] = s.c_phi;
            g.c_theta[i] = s.c_theta;
        }
        g.gamma = self.gamma;
        g.theta_min = self.theta_min;
        g.theta_max = self.theta_max;
        g.delta_bar = self.delta_bar;
        g.rate_max = self.rate_max;
        g
    }
    /// What the recursion multiplies by ([`Tuning::from_gains`] of [`Self::gains`]).
    pub fn tuning(&self) -> &Tuning<f64> {
        &self.tuning
    }
    /// Gains of step `i` (1-based).
    ///
    /// # Panics
    /// If `i` is 0 or above ρ.
    pub fn step(&self, i: usize) -> &StepGains {
        assert!(i >= 1 && i <= self.rho(), "step index {i} outside 1..=ρ");
        &self.steps[i - 1]
    }
}

fn observer_gains(n: usize, spec: ObserverSpec<'_>) -> Result<[f64; MAX_N], DesignError> {
    match spec {
        ObserverSpec::Gains(k) => {
            check_len(Field::K, k, n, "one gain per plant state, n")?;
            if !is_hurwitz(k) {
                return Err(DesignError::NotHurwitz);
            }
            let mut out = [0.0; MAX_N];
            out[..n].copy_from_slice(k);
            Ok(out)
        }
        ObserverSpec::Poles(poles) => {
            if poles.len() != n {
                return Err(DesignError::ListLength {
                    field: Field::Poles,
                    expected: n,
                    found: poles.len(),
                    why: "one pole per plant state, n",
                });
            }
            for (index, pole) in poles.iter().enumerate() {
                if !pole.re.is_finite() || !pole.im.is_finite() {
                    return Err(DesignError::NonFinite {
                        field: Field::Poles,
                        index,
                    });
                }
                if pole.re >= 0.0 {
                    return Err(DesignError::UnstablePole { index, re: pole.re });
                }
            }
            // Conjugate pairing: match each complex pole with an unused conjugate.
            let mut used = [false; MAX_N];
            for i in 0..n {
                if poles[i].im == 0.0 || used[i] {
                    continue;
                }
                used[i] = true;
                let partner = (0..n).find(|&j| {
                    !used[j] && poles[j].re == poles[i].re && poles[j].im == -poles[i].im
                });
                match partner {
                    Some(j) => used[j] = true,
                    None => {
                        return Err(DesignError::UnpairedPole {
                            index: i,
                            re: poles[i].re,
                            im: poles[i].im,
                        })
                    }
                }
            }
            let k = monic_from_roots(poles);
            // Extreme poles can underflow or overflow the coefficients.
            if !is_hurwitz(&k[..n]) {
                return Err(DesignError::PolesOutOfRange);
            }
            Ok(k)
        }
    }
}
