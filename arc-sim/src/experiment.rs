//! The paper's four motor experiments (§5), defined once for the flagship
//! example, its tests and anyone comparing controllers on the same footing:
//! which plant, which reference, how long, from when the error counts, and
//! when the motor is meant to stand still.
//!
//! | experiment | plant | reference | run | window |
//! |---|---|---|---|---|
//! | `sine` | [`MotorParams::default`] | `0.05 sin 2πt`, faded in over 0.5 s ([`FadedSine`], order 4) | 10 s | 2–10 s |
//! | `sine_load` | [`MotorParams::with_load`] (9 kg) | the same | 10 s | 2–10 s |
//! | `p2p_fast` | default | [`SCurve::paper_fast`]: 0.4 m at 1 m/s, 12 m/s² | 8 s | 2–8 s |
//! | `p2p_slow` | default | [`SCurve::paper_slow`]: 0.4 m at 0.1 m/s, 2 m/s² | 20 s | 2–20 s |
//!
//! The *window* starts after the transient (adaptation from θ̂(0) and the
//! fade-in); max and RMS tracking errors are taken over it. The point-to-point
//! references dwell 0.5 s at each end; [`MotorExperiment::dwells`] lists those
//! rest intervals after the first move, where a positioning stage is judged by
//! its largest error ([`rest_max_error`]).

use super::reference::{FadedSine, Reference, SCurve, SmoothWindow};
use super::{MotorParams, Trace};

/// One of the paper's four experiments on the linear motor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MotorExperiment {
    /// `y_r = 0.05 sin 2πt`, no load.
    Sine,
    /// The same sine with the 9 kg load (a1 = 4.2, b0 = 16.7).
    SineLoad,
    /// Fast point-to-point: ±1 m/s, ±12 m/s², 600 m/s³.
    P2pFast,
    /// Slow point-to-point: ±0.1 m/s, ±2 m/s², 100 m/s³.
    P2pSlow,
}

impl MotorExperiment {
    /// The four, in the paper's order.
    pub const ALL: [MotorExperiment; 4] = [
        MotorExperiment::Sine,
        MotorExperiment::SineLoad,
        MotorExperiment::P2pFast,
        MotorExperiment::P2pSlow,
    ];

    /// Short name: `sine`, `sine_load`, `p2p_fast`, `p2p_slow`.
    pub fn name(self) -> &'static str {
        match self {
            MotorExperiment::Sine => "sine",
            MotorExperiment::SineLoad => "sine_load",
            MotorExperiment::P2pFast => "p2p_fast",
            MotorExperiment::P2pSlow => "p2p_slow",
        }
    }

    /// The motor's parameters (the load changes a1 and b0).
    pub fn plant(self) -> MotorParams {
        match self {
            MotorExperiment::SineLoad => MotorParams::default().with_load(),
            _ => MotorParams::default(),
        }
    }

    /// The reference (C⁴ sine, or jerk-limited moves whose ÿ_r is continuous:
    /// enough for ρ = 2).
    pub fn reference(self) -> Box<dyn Reference> {
        match self {
            MotorExperiment::Sine | MotorExperiment::SineLoad => Box::new(FadedSine {
                fade: SmoothWindow {
                    duration: 0.5,
                    order: 4,
                },
                ..FadedSine::paper()
            }),
            MotorExperiment::P2pFast => Box::new(SCurve::paper_fast()),
            MotorExperiment::P2pSlow => Box::new(SCurve::paper_slow()),
        }
    }

    /// The point-to-point plan, if this is a point-to-point experiment.
    pub fn moves(self) -> Option<SCurve> {
        match self {
            MotorExperiment::P2pFast => Some(SCurve::paper_fast()),
            MotorExperiment::P2pSlow => Some(SCurve::paper_slow()),
            _ => None,
        }
    }

    /// Simulated time (s).
    pub fn duration(self) -> f64 {
        match self {
            MotorExperiment::Sine | MotorExperiment::SineLoad => 10.0,
            MotorExperiment::P2pFast => 8.0,
            MotorExperiment::P2pSlow => 20.0,
        }
    }

    /// Start of the evaluation window (s): the end of the transient.
    pub fn eval_from(self) -> f64 {
        2.0
    }

    /// The rest intervals `[start, end)` (s) of the point-to-point reference
    /// that begin after the first move and start before `until` (the last one
    /// cut at `until`); empty for the sines.
    pub fn dwells(self, until: f64) -> Vec<(f64, f64)> {
        let Some(m) = self.moves() else {
            return Vec::new();
        };
        let (tm, dwell) = (m.move_time(), m.spec().dwell);
        let mut out = Vec::new();
        let mut start = tm;
        while start < until {
            out.push((start, (start + dwell).min(until)));
            start += tm + dwell;
        }
        out
    }
}

/// The largest `|e|` (m) of `trace` over the samples with `t` in one of the
/// intervals `[start, end)` (0 when no sample falls in one).
pub fn rest_max_error(trace: &Trace, intervals: &[(f64, f64)]) -> f64 {
    trace
        .t
        .iter()
        .zip(&trace.e)
        .filter(|(t, _)| intervals.iter().any(|&(a, b)| **t >= a && **t < b))
        .fold(0.0, |m, (_, e)| m.max(e.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dwells_follow_the_moves() {
        // By hand: T_m = 0.4/1 + 1/12 + 12/600 = 0.50333… s, dwell 0.5 s, so the
        // rests start at T_m + k (T_m + 0.5).
        let tm = 0.4 + 1.0 / 12.0 + 0.02;
        let d = MotorExperiment::P2pFast.dwells(3.0);
        assert_eq!(d.len(), 3);
        for (k, &(a, b)) in d.iter().enumerate() {
            let start = tm + k as f64 * (tm + 0.5);
            assert!((a - start).abs() < 1e-12 && (b - (start + 0.5).min(3.0)).abs() < 1e-12);
        }
        // The reference is at rest there.
        let r = MotorExperiment::P2pFast.reference();
        let mut y = [0.0; 3];
        for &(a, b) in &d {
            for s in [a + 1e-9, 0.5 * (a + b), b - 1e-9] {
                r.eval(s, &mut y);
                assert!(y[1].abs() < 1e-9 && y[2].abs() < 1e-6, "t = {s}: {y:?}");
            }
        }
        assert!(MotorExperiment::Sine.dwells(10.0).is_empty());
    }

    #[test]
    fn rest_error_looks_inside_the_intervals_only() {
        let trace = Trace {
            t: vec![0.0, 1.0, 2.0, 3.0],
            e: vec![5.0, -2.0, 7.0, 1.0],
            ..Trace::default()
        };
        assert_eq!(rest_max_error(&trace, &[(0.5, 2.0), (3.0, 4.0)]), 2.0);
        assert_eq!(rest_max_error(&trace, &[]), 0.0);
    }
}
