//! The spec's `[estimator]` table: the indirect least-squares estimate the
//! runtime controller runs beside the direct adaptation
//! (`arc_core::estimator`, whose docs carry the maths).
//!
//! ```toml
//! [estimator]
//! forgetting_time = 2.0   # T_f (s); omit for no forgetting
//! p0 = 1e12               # P(0) = p0·diag(θ_M²)
//! p_max = 1e5             # the forgetting keeps P_rr ≤ p_max·θ_M,r²
//! rate = [...]            # |θ_ls,r'| limit, units of θ_r per second (0: not estimated)
//! pull = [...]            # σ_r (1/s): θ̂_r pulled toward θ_ls,r
//! ```
//!
//! `arc sim` and [`arc_core::Controller::with_estimator`] run it; the
//! generated Rust and C and the `from_spec!` controller run the direct law
//! only (`arc gen` says so when the table is present).

use arc_core::estimator::{Estimator, EstimatorSpec};
use arc_core::{Design, DesignError, Field};

use super::error::{at, SpecError};
use super::file::SpecFile;

/// The `[estimator]` settings of a spec (validated against its design).
#[derive(Clone, Debug, PartialEq)]
pub struct EstimatorSettings {
    /// `T_f` (s); `f64::INFINITY` when the spec gives none.
    pub forgetting_time: f64,
    /// `p0`.
    pub p0: f64,
    /// `p_max`.
    pub p_max: f64,
    /// `rate_r` (dim θ entries).
    pub rate: Vec<f64>,
    /// `σ_r` (dim θ entries).
    pub pull: Vec<f64>,
}

impl EstimatorSettings {
    /// The settings for a sub-design whose θ is this one's first `dim`
    /// entries (`arc_core::Design::first_disturbances`), pulling θ̂_j only
    /// where `pulled(j)`: the lists cut to `dim`, σ_j = 0 elsewhere.
    pub fn restricted(&self, dim: usize, pulled: impl Fn(usize) -> bool) -> Self {
        let mut s = self.clone();
        s.rate.truncate(dim);
        s.pull.truncate(dim);
        for (j, sigma) in s.pull.iter_mut().enumerate() {
            if !pulled(j) {
                *sigma = 0.0;
            }
        }
        s
    }

    /// The library's borrowed form.
    pub fn spec(&self) -> EstimatorSpec<'_> {
        EstimatorSpec {
            forgetting_time: self.forgetting_time,
            p0: self.p0,
            p_max: self.p_max,
            rate: &self.rate,
            pull: &self.pull,
        }
    }
}

/// The table's settings, checked by [`Estimator::new`] at the spec's sample
/// time (or, without one, at the smallest positive time, so that `T_f > T_s`
/// and `T_s σ ≤ 1` are left to whoever picks the sample time: `arc check
/// --sample-time`, `arc sim`, the controller); an error points at its key.
pub(super) fn parse(
    src: &str,
    file: &SpecFile,
    design: &Design,
    sample_time: Option<f64>,
) -> Result<Option<EstimatorSettings>, SpecError> {
    let Some(table) = file.estimator.as_ref() else {
        return Ok(None);
    };
    let t = table.get_ref();
    let settings = EstimatorSettings {
        forgetting_time: t
            .forgetting_time
            .as_ref()
            .map_or(f64::INFINITY, |v| *v.get_ref()),
        p0: *t.p0.get_ref(),
        p_max: *t.p_max.get_ref(),
        rate: t.rate.get_ref().clone(),
        pull: t.pull.get_ref().clone(),
    };
    let ts = sample_time.unwrap_or(f64::MIN_POSITIVE);
    match Estimator::new(design, ts, &settings.spec()) {
        Ok(_) => Ok(Some(settings)),
        Err(e) => {
            let span = match e.location().0 {
                Field::ForgettingTime => t
                    .forgetting_time
                    .as_ref()
                    .map_or(table.span(), |v| v.span()),
                Field::P0 => t.p0.span(),
                Field::PMax => t.p_max.span(),
                Field::EstimatorRate => t.rate.span(),
                Field::Pull => t.pull.span(),
                _ => table.span(),
            };
            let field = match e {
                DesignError::EstimatorWithBounded => "estimator".to_string(),
                _ => e.location().0.to_string(),
            };
            let message = match (e, sample_time) {
                // Checked at the smallest positive time: T_f itself is not
                // a positive number of seconds.
                (DesignError::ForgettingTime { value, .. }, None) => format!(
                    "estimator.forgetting_time = {value}: must be a number of seconds > 0 (and above the sample time the controller runs at), or omitted for no forgetting"
                ),
                _ => e.to_string(),
            };
            Err(at(src, span, field, message))
        }
    }
}
