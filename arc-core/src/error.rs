//! Errors of design validation and of the control step.
//!
//! Every variant names the field it is about (with [`Field`], whose `Display`
//! is the spec-file path, e.g. `adaptation.theta_min`) and says what would be
//! valid, so a front end can point at the offending TOML location.

use core::fmt;

/// A field of a design, named as in the spec file (docs/guide/spec.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Field {
    /// `plant.n`
    N,
    /// `plant.m`
    M,
    /// `plant.d` (D(s) coefficients, highest power first)
    D,
    /// `plant.basis`
    Basis,
    /// `observer.poles`
    Poles,
    /// `observer.k`
    K,
    /// `adaptation.theta_min`
    ThetaMin,
    /// `adaptation.theta_max`
    ThetaMax,
    /// `adaptation.theta_init`
    ThetaInit,
    /// `adaptation.gamma`
    Gamma,
    /// `step` (the list of step tables)
    Steps,
    /// `step[i].g` (1-based step)
    G(usize),
    /// `step[i].eps1`
    Eps1(usize),
    /// `step[i].eps2`
    Eps2(usize),
    /// `step[i].c_phi`
    CPhi(usize),
    /// `step[i].c_theta`
    CTheta(usize),
    /// `controller.sample_time`
    SampleTime,
    /// `controller.u_max`
    UMax,
    /// `controller.robust`
    Robust,
    /// `controller.delta_bar`
    DeltaBar,
    /// `adaptation.rate_max`
    RateMax,
    /// `controller.governor`
    Governor,
    /// `estimator.forgetting_time`
    ForgettingTime,
    /// `estimator.p0`
    P0,
    /// `estimator.p_max`
    PMax,
    /// `estimator.rate`
    EstimatorRate,
    /// `estimator.pull`
    Pull,
}

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Field::N => f.write_str("plant.n"),
            Field::M => f.write_str("plant.m"),
            Field::D => f.write_str("plant.d"),
            Field::Basis => f.write_str("plant.basis"),
            Field::Poles => f.write_str("observer.poles"),
            Field::K => f.write_str("observer.k"),
            Field::ThetaMin => f.write_str("adaptation.theta_min"),
            Field::ThetaMax => f.write_str("adaptation.theta_max"),
            Field::ThetaInit => f.write_str("adaptation.theta_init"),
            Field::Gamma => f.write_str("adaptation.gamma"),
            Field::Steps => f.write_str("step"),
            Field::G(i) => write!(f, "step[{i}].g"),
            Field::Eps1(i) => write!(f, "step[{i}].eps1"),
            Field::Eps2(i) => write!(f, "step[{i}].eps2"),
            Field::CPhi(i) => write!(f, "step[{i}].c_phi"),
            Field::CTheta(i) => write!(f, "step[{i}].c_theta"),
            Field::SampleTime => f.write_str("controller.sample_time"),
            Field::UMax => f.write_str("controller.u_max"),
            Field::Robust => f.write_str("controller.robust"),
            Field::DeltaBar => f.write_str("controller.delta_bar"),
            Field::RateMax => f.write_str("adaptation.rate_max"),
            Field::Governor => f.write_str("controller.governor"),
            Field::ForgettingTime => f.write_str("estimator.forgetting_time"),
            Field::P0 => f.write_str("estimator.p0"),
            Field::PMax => f.write_str("estimator.p_max"),
            Field::EstimatorRate => f.write_str("estimator.rate"),
            Field::Pull => f.write_str("estimator.pull"),
        }
    }
}

/// Why a design was rejected. Indices are 0-based positions in θ (or in a list).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DesignError {
    /// n < 2.
    #[error(
        "{}: the plant order n = {n} is too small: the class needs n ≥ 2",
        Field::N
    )]
    PlantOrder {
        /// The given order.
        n: usize,
    },
    /// m > n − 2 (relative degree below 2).
    #[error("{}: m = {m} with n = {n} gives relative degree ρ = n − m < 2; the class needs 0 ≤ m ≤ n − 2", Field::M)]
    NumeratorDegree {
        /// Plant order.
        n: usize,
        /// Numerator degree.
        m: usize,
    },
    /// l outside m ≤ l ≤ n − 2.
    #[error("{}: D(s) has degree l = {l} (len − 1), but the class needs m ≤ l ≤ n − 2, here {m} ≤ l ≤ {}", Field::D, n.saturating_sub(2))]
    DisturbanceDegree {
        /// Plant order.
        n: usize,
        /// Numerator degree.
        m: usize,
        /// Degree of D(s).
        l: usize,
    },
    /// d_l = 0.
    #[error(
        "{}: the leading coefficient d_l (first entry) must be non-zero",
        Field::D
    )]
    LeadingDisturbanceCoefficient,
    /// A dimension is beyond the fixed capacities every path shares ([`crate::limits`]).
    #[error(
        "{field}: {what} = {value} exceeds this build's capacity of {max} (capacities: {})",
        crate::limits::CAPACITIES
    )]
    Capacity {
        /// Which field.
        field: Field,
        /// What is counted.
        what: &'static str,
        /// The value given.
        value: usize,
        /// The largest accepted.
        max: usize,
    },
    /// A list has the wrong number of entries.
    #[error("{field}: expected {expected} entries ({why}), found {found}")]
    ListLength {
        /// Which list.
        field: Field,
        /// The length it must have.
        expected: usize,
        /// The length given.
        found: usize,
        /// Where the expected length comes from.
        why: &'static str,
    },
    /// A number is NaN or infinite.
    #[error("{field}[{index}]: must be a finite number")]
    NonFinite {
        /// Which field.
        field: Field,
        /// Position in the list (0 for a scalar field).
        index: usize,
    },
    /// A single number is NaN or infinite.
    #[error("{field}: must be a finite number")]
    NotFinite {
        /// Which field.
        field: Field,
    },
    /// An observer pole has a non-negative real part.
    #[error(
        "{}[{index}]: real part {re} must be negative (the observer A0 must be Hurwitz)",
        Field::Poles
    )]
    UnstablePole {
        /// Position of the pole.
        index: usize,
        /// Its real part.
        re: f64,
    },
    /// A complex pole lacks its conjugate.
    #[error("{}[{index}]: complex pole {re} {im:+}i has no conjugate {re} {:+}i in the list", Field::Poles, -im)]
    UnpairedPole {
        /// Position of the pole.
        index: usize,
        /// Real part.
        re: f64,
        /// Imaginary part.
        im: f64,
    },
    /// The given k is not the coefficient list of a Hurwitz polynomial.
    #[error("{}: s^n + k_1 s^(n−1) + … + k_n is not Hurwitz (Routh test fails), so A0 is not stable; all k_i > 0 is necessary", Field::K)]
    NotHurwitz,
    /// The poles are so small or large that k under- or overflows f64.
    #[error("{}: these poles give coefficients k_i that under- or overflow f64 (the product of the poles must stay within about 1e-300..1e300)", Field::Poles)]
    PolesOutOfRange,
    /// θ_min > θ_max.
    #[error("adaptation.theta_min[{index}] = {min} exceeds adaptation.theta_max[{index}] = {max}")]
    Bounds {
        /// Parameter index.
        index: usize,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// θ_init outside [θ_min, θ_max].
    #[error(
        "{}[{index}] = {value} lies outside [{min}, {max}] (theta_min, theta_max)",
        Field::ThetaInit
    )]
    InitOutOfBounds {
        /// Parameter index.
        index: usize,
        /// The initial value.
        value: f64,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// b_min = θ_min at index n is not positive.
    #[error("{}[{index}] = {b_min}: the lower bound of the high-frequency gain b_m must be > 0 (flip the sign of u if b_m < 0)", Field::ThetaMin)]
    HighFrequencyGainBound {
        /// Index n of b_m in θ.
        index: usize,
        /// The given lower bound.
        b_min: f64,
    },
    /// Γ_j < 0.
    #[error("{}[{index}] = {value}: adaptation rates must be ≥ 0", Field::Gamma)]
    NegativeGamma {
        /// Parameter index.
        index: usize,
        /// The given rate.
        value: f64,
    },
    /// Number of step tables ≠ ρ.
    #[error("{}: expected one [[step]] table per backstepping step, ρ = n − m = {expected}, found {found}", Field::Steps)]
    StepCount {
        /// ρ.
        expected: usize,
        /// Tables given.
        found: usize,
    },
    /// g_i, ε_i1 or ε_i2 not positive.
    #[error("{field} = {value}: must be > 0")]
    NotPositive {
        /// Which field.
        field: Field,
        /// The given value.
        value: f64,
    },
    /// C_φ entry negative.
    #[error("{field}[{index}] = {value}: must be ≥ 0")]
    Negative {
        /// Which field.
        field: Field,
        /// Parameter index.
        index: usize,
        /// The given value.
        value: f64,
    },
    /// C_θ entry of an uncertain parameter not positive.
    #[error("{field}[{index}] = {value}: must be > 0 for an uncertain parameter (Theorem 1 divides by it)")]
    CThetaNotPositive {
        /// Which field.
        field: Field,
        /// Parameter index.
        index: usize,
        /// The given value.
        value: f64,
    },
    /// The law's expression graph would exceed [`crate::limits::MAX_GRAPH_NODES`]
    /// (building a runtime law or generating code for this design).
    #[error("ρ = {rho} with {uncertain} uncertain parameters: the law needs more than {max_nodes} graph nodes, beyond this build's capacity; make some parameters known (θ_min = θ_max)")]
    LawTooLarge {
        /// Relative degree.
        rho: usize,
        /// Uncertain parameters.
        uncertain: usize,
        /// The node capacity.
        max_nodes: usize,
    },
    /// A value so extreme that a derived quantity (1/(4ε), ‖θ_M‖²) overflows.
    #[error("{field} = {value:e}: so extreme that the law's gains overflow f64")]
    Overflow {
        /// Which field.
        field: Field,
        /// The value (or the overflowing derived quantity).
        value: f64,
    },
    /// Theorem 1's gain condition fails (only with the strict option,
    /// [`crate::Design::require_theorem1`]; otherwise front ends warn).
    #[error("step[{step}].c_phi[{index}]: Theorem 1 needs c_φ{step},{index}² ≥ (ρ/4) Σ_(j=2..ρ) 1/c_θj,{index}² = {rhs:e} for this adapted parameter, but c_φ² = {lhs:e}; raise step[{step}].c_phi[{index}] or the step[j].c_theta[{index}] entries")]
    Theorem1 {
        /// Step k (1-based).
        step: usize,
        /// Parameter index r.
        index: usize,
        /// `c_φk,r²`.
        lhs: f64,
        /// `(ρ/4) Σ 1/c_θj,r²`.
        rhs: f64,
    },
    /// `c_theta` given on step 1, which has no C_θ term.
    #[error("step[1].c_theta: step 1 has no C_θ term (there is no α_0 to differentiate); remove the list")]
    StepOneCTheta,
    /// Sample time not positive / finite.
    #[error(
        "{} = {value}: must be a positive finite number of seconds",
        Field::SampleTime
    )]
    SampleTime {
        /// The given value.
        value: f64,
    },
    /// The exact ZOH of the K-filters is not finite in f64 for this sample
    /// time and observer (their product is astronomically large).
    #[error(
        "{} = {sample_time:e} s: the K-filters' exact ZOH e^(A0·T_s) is not finite in f64 with the observer's pole scale ω = k_n^(1/n) = {omega:e} rad/s (ω·T_s = {:e}): shorten the sample time or slow the observer (observer.poles / observer.k)",
        Field::SampleTime,
        omega * sample_time
    )]
    Discretisation {
        /// The sample time (s).
        sample_time: f64,
        /// The observer's pole scale `k_n^(1/n)` (rad/s).
        omega: f64,
    },
    /// `δ̄` negative or not finite.
    #[error(
        "{} = {value}: the bound of the lumped disturbance |Δ̄_1| must be a finite number ≥ 0 (0 when the plant is exactly in the class)",
        Field::DeltaBar
    )]
    DeltaBar {
        /// The given value.
        value: f64,
    },
    /// A rate limit given with the canonical robust terms, which do not read it.
    #[error("{}: only the bounded robust terms (controller.robust = \"bounded\") limit the adaptation rate; remove the list or choose the bounded terms", Field::RateMax)]
    RateMaxUnused,
    /// An adapted parameter with a zero rate limit.
    #[error("{}[{index}] = 0 but gamma[{index}] = {gamma}: the parameter could never move; give it a rate limit > 0 or set its Γ to 0", Field::RateMax)]
    RateMaxZero {
        /// Parameter index.
        index: usize,
        /// Its Γ.
        gamma: f64,
    },
    /// The governor's bandwidth is not a usable positive number.
    #[error(
        "{} = {value}: the reference governor's bandwidth must be a finite number of rad/s > 0 whose filter matrices fit in f64",
        Field::Governor
    )]
    Governor {
        /// The given value.
        value: f64,
    },
    /// An estimator with the bounded robust terms, whose rate limit the
    /// estimator's pull would exceed.
    #[error("estimator: the bounded robust terms (controller.robust = \"bounded\") assume |θ̂'| ≤ θ̇_M, which the estimator's pull does not keep; use the canonical terms with an estimator")]
    EstimatorWithBounded,
    /// A forgetting time that is not above the sample time.
    #[error("{} = {value}: must be a number of seconds above the sample time T_s = {sample_time} s (the forgetting factor λ = 1 − T_s/T_f must lie in (0, 1)), or omitted for no forgetting", Field::ForgettingTime)]
    ForgettingTime {
        /// The given `T_f` (s).
        value: f64,
        /// The sample time it was checked at (s).
        sample_time: f64,
    },
    /// A pull that would move θ̂ past the estimate within one sample.
    #[error("{}[{index}] = {value}: T_s·σ = {step} exceeds 1 at T_s = {sample_time} s, so the pull would overshoot the estimate within one sample; σ must be at most 1/T_s = {max} 1/s", Field::Pull)]
    PullTooFast {
        /// Parameter index.
        index: usize,
        /// The given σ (1/s).
        value: f64,
        /// `T_s·σ`.
        step: f64,
        /// The sample time (s).
        sample_time: f64,
        /// `1/T_s`.
        max: f64,
    },
    /// An estimator covariance scale whose `P` entries would overflow when
    /// the update multiplies two of them.
    #[error("{field} = {value:e}: with the widest parameter range θ_M the covariance P = {field}·θ_M² is so large that the update's products of P entries overflow f64; choose a value for which ({field}·θ_M²)² stays finite")]
    CovarianceOverflow {
        /// `estimator.p0` or `estimator.p_max`.
        field: Field,
        /// The given value.
        value: f64,
    },
    /// Actuator limit not positive.
    #[error(
        "{} = {value}: must be a finite number > 0 (or omitted for no limit)",
        Field::UMax
    )]
    UMax {
        /// The given value.
        value: f64,
    },
}

impl DesignError {
    /// The field the error is about, and the list index where one applies.
    pub fn location(&self) -> (Field, Option<usize>) {
        use DesignError::*;
        match *self {
            PlantOrder { .. } => (Field::N, None),
            NumeratorDegree { .. } => (Field::M, None),
            DisturbanceDegree { .. } | LeadingDisturbanceCoefficient => (Field::D, None),
            Capacity { field, .. }
            | ListLength { field, .. }
            | NotPositive { field, .. }
            | NotFinite { field } => (field, None),
            NonFinite { field, index } => (field, Some(index)),
            UnstablePole { index, .. } | UnpairedPole { index, .. } => (Field::Poles, Some(index)),
            NotHurwitz => (Field::K, None),
            PolesOutOfRange => (Field::Poles, None),
            Bounds { index, .. } => (Field::ThetaMin, Some(index)),
            InitOutOfBounds { index, .. } => (Field::ThetaInit, Some(index)),
            HighFrequencyGainBound { index, .. } => (Field::ThetaMin, Some(index)),
            NegativeGamma { index, .. } => (Field::Gamma, Some(index)),
            StepCount { .. } => (Field::Steps, None),
            LawTooLarge { .. } => (Field::ThetaMin, None),
            Overflow { field, .. } => (field, None),
            StepOneCTheta => (Field::CTheta(1), None),
            Theorem1 { step, index, .. } => (Field::CPhi(step), Some(index)),
            Negative { field, index, .. } | CThetaNotPositive { field, index, .. } => {
                (field, Some(index))
            }
            SampleTime { .. } | Discretisation { .. } => (Field::SampleTime, None),
            UMax { .. } => (Field::UMax, None),
            DeltaBar { .. } => (Field::DeltaBar, None),
            Governor { .. } => (Field::Governor, None),
            RateMaxUnused => (Field::RateMax, None),
            RateMaxZero { index, .. } => (Field::RateMax, Some(index)),
            EstimatorWithBounded => (Field::Robust, None),
            ForgettingTime { .. } => (Field::ForgettingTime, None),
            PullTooFast { index, .. } => (Field::Pull, Some(index)),
            CovarianceOverflow { field, .. } => (field, None),
        }
    }
}

/// Why one state given to the algebraic law or the control step was rejected.
/// The controller's state is left untouched.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StateError {
    /// A list in the state has the wrong length.
    #[error("{field}: expected {expected} entries, found {found}")]
    Length {
        /// Name of the state field (`eta`, `psi[1]`, `theta_hat`, `yr`, …).
        field: &'static str,
        /// Required length.
        expected: usize,
        /// Given length.
        found: usize,
    },
    /// A value is NaN or infinite.
    #[error("{field}[{index}]: must be a finite number")]
    NonFinite {
        /// Name of the state field.
        field: &'static str,
        /// Position in that field.
        index: usize,
    },
    /// θ̂ outside its bounds (the projection keeps it inside; b̂_m ≥ b_min > 0 relies on it).
    #[error("theta_hat[{index}] = {value} lies outside its bounds [{min}, {max}]")]
    ThetaOutOfBounds {
        /// Parameter index.
        index: usize,
        /// Given value.
        value: f64,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// A sample's time is not after the last accepted sample's.
    #[error(
        "t = {t}: sample times must increase, but the last accepted sample was at t = {previous}"
    )]
    TimeNotIncreasing {
        /// The given time.
        t: f64,
        /// The last accepted sample's time.
        previous: f64,
    },
    /// The law could not be built for this design (only from
    /// [`crate::law::evaluate`], which builds it on every call).
    #[error("building the law: {source}")]
    Law {
        /// Why.
        source: DesignError,
    },
    /// The law evaluated to a non-finite value (for example an overflowing basis function).
    #[error("the control law evaluated to a non-finite {what}")]
    NonFiniteLaw {
        /// Which output.
        what: &'static str,
    },
}
