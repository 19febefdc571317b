//! Excitation runs for identification: the spec's controller in closed loop
//! with an added excitation signal `e(t)` on the input, recorded as CSV.
//!
//! The motor is an integrator, so an open-loop run drifts away; the spec's
//! ARC controller keeps it on the reference while `e(t)` excites the
//! dynamics. The applied input is `u = sat(u_ARC + e(t))`, and the
//! controller's λ filter is driven by that *applied* `u` (it is advanced by the
//! controller with `u_ARC` and corrected by `Γ_en (u − u_ARC)`, exact because
//! the ZOH advance `λ⁺ = Φ λ + Γ_en w` is linear in `w`).
//!
//! Signals (amplitude `A` in input units):
//! - chirp: `A sin(2π (f0 t + (f1 − f0) t² / (2 T)))`, a linear sweep from `f0`
//!   to `f1` Hz over the run's duration `T`;
//! - PRBS: `±A`, a maximal-length 31-bit LFSR (x³¹ + x²⁸ + 1, fixed seed) clocked
//!   every `1/(2 f1)` s.
//!
//! The file has the header `t,u,y` and one row per sample: `t` (s), the applied
//! `u`, and the measured `y` (quantised when a quantum is set) at full f64
//! precision.

use std::io::Write;
use std::path::Path;

use arc_core::{Basis, Controller, StateError};
use arc_sim::{ControlSample, SampledController};

/// An excitation signal.
#[derive(Clone, Debug, PartialEq)]
pub enum Excitation {
    /// Linear chirp.
    Chirp {
        /// Amplitude (input units).
        amplitude: f64,
        /// Start frequency (Hz).
        f0: f64,
        /// End frequency (Hz).
        f1: f64,
        /// Sweep duration (s).
        duration: f64,
    },
    /// Pseudo-random binary sequence.
    Prbs {
        /// Amplitude (input units).
        amplitude: f64,
        /// Bit time (s).
        bit_time: f64,
    },
}

/// The PRBS register (x³¹ + x²⁸ + 1, seed [`PRBS_SEED`]), stepped forward to
/// the bit index asked for through [`Signal`].
/// A dense seed: from seed 1 a sparse trinomial LFSR puts out a long run of
/// one sign first (mean −0.65 over the first 640 bits), which starves a short
/// run of excitation.
pub const PRBS_SEED: u32 = 0x2545_F491;

struct Lfsr {
    state: u32,
    index: u64,
}

impl Lfsr {
    fn step(&mut self) {
        let bit = ((self.state >> 30) ^ (self.state >> 27)) & 1;
        self.state = ((self.state << 1) | bit) & 0x7fff_ffff;
        self.index += 1;
    }
}

/// An excitation being played (PRBS keeps its register).
pub struct Signal {
    kind: Excitation,
    lfsr: Lfsr,
}

impl Signal {
    /// Start playing `kind` at t = 0.
    pub fn new(kind: Excitation) -> Self {
        Self {
            kind,
            lfsr: Lfsr {
                state: PRBS_SEED,
                index: 0,
            },
        }
    }

    /// `e(t)` (for PRBS, `t` must not decrease between calls).
    pub fn at(&mut self, t: f64) -> f64 {
        match self.kind {
            Excitation::Chirp {
                amplitude,
                f0,
                f1,
                duration,
            } => {
                let phase = f0 * t + (f1 - f0) * t * t / (2.0 * duration.max(f64::MIN_POSITIVE));
                amplitude * (2.0 * std::f64::consts::PI * phase).sin()
            }
            Excitation::Prbs {
                amplitude,
                bit_time,
            } => {
                let k = (t / bit_time).floor().max(0.0) as u64;
                while self.lfsr.index < k {
                    self.lfsr.step();
                }
                if self.lfsr.state & 1 == 1 {
                    amplitude
                } else {
                    -amplitude
                }
            }
        }
    }
}

/// The spec's controller with `e(t)` added to its output, recording `(t, u, y)`.
pub struct Excited<B> {
    ctl: Controller<B>,
    signal: Signal,
    u_max: Option<f64>,
    /// Recorded rows `(t, applied u, measured y)`.
    pub rows: Vec<[f64; 3]>,
}

impl<B: Basis> Excited<B> {
    /// Wrap `ctl` (whose own limit should be off: the limit `u_max` is applied
    /// here, after the excitation is added).
    pub fn new(ctl: Controller<B>, signal: Signal, u_max: Option<f64>) -> Self {
        Self {
            ctl,
            signal,
            u_max,
            rows: Vec::new(),
        }
    }
}

impl<B: Basis + Send> SampledController for Excited<B> {
    fn sample(&mut self, t: f64, y: f64, yr: &[f64]) -> Result<ControlSample, StateError> {
        let s = self.ctl.step(t, y, yr)?;
        let raw = s.u + self.signal.at(t);
        let (u, saturated) = match self.u_max {
            Some(m) if raw.abs() > m => (m.copysign(raw), true),
            _ => (raw, false),
        };
        // λ was advanced with s.u; the plant gets u: add Γ_en (u − s.u).
        let mut lambda = self.ctl.lambda().to_vec();
        for (l, g) in lambda.iter_mut().zip(self.ctl.zoh().gamma_en()) {
            *l += g * (u - s.u);
        }
        let (eta, psi, th) = (
            self.ctl.eta().to_vec(),
            self.ctl.psi().to_vec(),
            self.ctl.theta_hat().to_vec(),
        );
        // set_state forgets the previous output: keep the ramp hold's.
        let previous = self.ctl.previous_output();
        self.ctl.set_state(&eta, &lambda, &psi, &th)?;
        self.ctl.set_previous_output(previous)?;
        self.rows.push([t, u, y]);
        Ok(ControlSample { u, saturated })
    }
    fn theta_hat(&self) -> &[f64] {
        self.ctl.theta_hat()
    }
}

/// Write `rows` as CSV `t,u,y`.
pub fn write_csv(path: &Path, rows: &[[f64; 3]]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "t,u,y")?;
    for [t, u, y] in rows {
        writeln!(w, "{t},{u},{y}")?;
    }
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prbs_is_balanced_and_chirp_sweeps() {
        // A maximal-length sequence has (2^31)/2 ones per period; over 10⁴ bits
        // the mean of ±1 is near 0 (independent of the code: a property of m-sequences).
        let mut s = Signal::new(Excitation::Prbs {
            amplitude: 1.0,
            bit_time: 1.0,
        });
        let mean: f64 = (0..10_000).map(|k| s.at(k as f64 + 0.5)).sum::<f64>() / 1e4;
        assert!(mean.abs() < 0.05, "{mean}");
        // …and so are short runs from this seed (the first 640 bits: 8 s at 80 bit/s).
        let mut s = Signal::new(Excitation::Prbs {
            amplitude: 1.0,
            bit_time: 1.0,
        });
        let mean: f64 = (0..640).map(|k| s.at(k as f64 + 0.5)).sum::<f64>() / 640.0;
        assert!(mean.abs() < 0.1, "{mean}");
        // The chirp: instantaneous frequency f0 + (f1 − f0) t/T.
        let mut c = Signal::new(Excitation::Chirp {
            amplitude: 2.0,
            f0: 1.0,
            f1: 11.0,
            duration: 1.0,
        });
        assert_eq!(c.at(0.0), 0.0);
        // At t = 0.1 the phase is f0 t + (f1 − f0) t²/(2T) = 0.1 + 10·0.01/2 = 0.15.
        let expected = 2.0 * (2.0 * std::f64::consts::PI * 0.15).sin();
        assert!((c.at(0.1) - expected).abs() < 1e-12);
    }
}
