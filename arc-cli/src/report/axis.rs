//! Axis ranges, data-to-pixel scales and "nice" tick marks for the SVG plots
//! written by [`super::svg`].
//!
//! Ticks are multiples of 1, 2 or 5 × 10ᵏ. Each tick value is parsed from its
//! decimal spelling (`{n}e{k}`), so it is the double closest to the intended
//! number and prints as `0.3`, never as `0.30000000000000004`. Labels use the
//! shortest plain decimal when every tick lies in 10⁻³ ≤ |v| < 10⁵ and Rust's
//! exponent notation otherwise (`1e-5`, `2.5e-5`, `1.5e6`), one notation per
//! axis.

/// Values beyond this magnitude are clamped so that spans stay finite.
const HUGE: f64 = 1e300;

/// A finite interval `lo < hi` of data values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Range {
    /// The smallest range covering every finite value of `values`, widened if
    /// needed so that its span is non-zero; `None` when no value is finite.
    pub fn covering(values: impl IntoIterator<Item = f64>) -> Option<Range> {
        let mut acc: Option<(f64, f64)> = None;
        for v in values.into_iter().filter(|v| v.is_finite()) {
            let v = v.clamp(-HUGE, HUGE);
            acc = Some(match acc {
                None => (v, v),
                Some((lo, hi)) => (lo.min(v), hi.max(v)),
            });
        }
        acc.map(|(lo, hi)| Range { lo, hi }.non_degenerate())
    }

    /// Returns `self` if its span is usable, otherwise a range centred on it:
    /// ±5 % of its magnitude, or [−1, 1] around zero. Non-finite ends give
    /// [0, 1].
    pub fn non_degenerate(self) -> Range {
        let (lo, hi) = (self.lo.min(self.hi), self.lo.max(self.hi));
        if !lo.is_finite() || !hi.is_finite() {
            return Range { lo: 0.0, hi: 1.0 };
        }
        let (lo, hi) = (lo.clamp(-HUGE, HUGE), hi.clamp(-HUGE, HUGE));
        let scale = lo.abs().max(hi.abs());
        if hi - lo > scale * 1e-9 && hi - lo > 1e-200 {
            return Range { lo, hi };
        }
        let mid = 0.5 * (lo + hi);
        let half = if scale == 0.0 {
            1.0
        } else {
            (0.05 * scale).max(1e-200)
        };
        Range {
            lo: mid - half,
            hi: mid + half,
        }
    }

    /// The span `hi − lo` (positive).
    pub fn span(self) -> f64 {
        self.hi - self.lo
    }

    /// Widened by `frac × span` at each end.
    pub fn padded(self, frac: f64) -> Range {
        let pad = frac * self.span();
        Range {
            lo: self.lo - pad,
            hi: self.hi + pad,
        }
        .non_degenerate()
    }
}

/// An affine map from a data [`Range`] onto pixels `p0` (at `lo`) to `p1`
/// (at `hi`); `p1 < p0` for a y axis, whose pixels grow downwards.
#[derive(Clone, Copy, Debug)]
pub struct Scale {
    /// The data interval.
    pub range: Range,
    /// Pixel coordinate of `range.lo`.
    pub p0: f64,
    /// Pixel coordinate of `range.hi`.
    pub p1: f64,
}

impl Scale {
    /// A scale mapping `range` onto the pixels `p0..p1`.
    pub fn new(range: Range, p0: f64, p1: f64) -> Self {
        Scale { range, p0, p1 }
    }

    /// Pixel coordinate of the data value `v`.
    pub fn map(&self, v: f64) -> f64 {
        self.p0 + (v - self.range.lo) / self.range.span() * (self.p1 - self.p0)
    }
}

/// Tick positions of one axis with their labels.
#[derive(Clone, Debug, PartialEq)]
pub struct Ticks {
    /// Tick values in increasing order, all inside the range.
    pub values: Vec<f64>,
    /// One label per value.
    pub labels: Vec<String>,
    /// Distance between neighbouring ticks.
    pub step: f64,
}

/// At most `max_intervals + 1` ticks (`max_intervals` clamped to 1..=100) at
/// multiples of the smallest 1-2-5 step that allows it.
pub fn nice_ticks(range: Range, max_intervals: usize) -> Ticks {
    let range = range.non_degenerate();
    let target = max_intervals.clamp(1, 100) as f64;
    let raw = range.span() / target;
    let e = raw.log10().floor() as i32;
    let candidates = [
        (2, e - 1),
        (5, e - 1),
        (1, e),
        (2, e),
        (5, e),
        (1, e + 1),
        (2, e + 1),
    ];
    let mut chosen = (candidates[candidates.len() - 1], 0.0, 0.0);
    for &(m, k) in &candidates {
        let step = exact(m, k);
        let first = (range.lo / step - 1e-9).ceil();
        let last = (range.hi / step + 1e-9).floor();
        chosen = ((m, k), first, last);
        if last - first < target + 0.5 {
            break;
        }
    }
    let ((m, k), first, last) = chosen;
    let mut values = Vec::new();
    let mut i = first;
    while i <= last && values.len() <= 101 {
        // `i · m` is an integer well inside f64's exact range (≤ ~1e10 · 10).
        values.push(exact(i as i64 * m, k));
        i += 1.0;
    }
    let labels = label_all(&values);
    let step = exact(m, k);
    Ticks {
        values,
        labels,
        step,
    }
}

/// `range` with each end moved out to the next tick of
/// `nice_ticks(range, max_intervals)` when that lies within 2 % of the span,
/// so that an axis over `[0, 4.9999]` ends at 5.
pub fn snap_to_ticks(range: Range, max_intervals: usize) -> Range {
    let range = range.non_degenerate();
    let t = nice_ticks(range, max_intervals);
    let (Some(&first), Some(&last)) = (t.values.first(), t.values.last()) else {
        return range;
    };
    let tol = 0.02 * range.span();
    let below = first - t.step;
    let above = last + t.step;
    Range {
        lo: if range.lo - below < tol {
            below
        } else {
            range.lo
        },
        hi: if above - range.hi < tol {
            above
        } else {
            range.hi
        },
    }
    .non_degenerate()
}

/// A snapped range and its ticks for a horizontal axis `pixels` wide: as
/// many ticks as fit (at most one per 75 px) with 12 px between neighbouring
/// labels whose widths `label_width` estimates.
pub fn fit_x_ticks(range: Range, pixels: f64, label_width: impl Fn(&str) -> f64) -> (Range, Ticks) {
    let mut n = (pixels / 75.0).clamp(1.0, 100.0) as usize;
    loop {
        let r = snap_to_ticks(range, n);
        let t = nice_ticks(r, n);
        let widest = t.labels.iter().map(|l| label_width(l)).fold(0.0, f64::max);
        if n == 1 || t.step / r.span() * pixels >= widest + 12.0 {
            return (r, t);
        }
        n -= 1;
    }
}

/// The double nearest to `n × 10^k`.
fn exact(n: i64, k: i32) -> f64 {
    format!("{n}e{k}").parse().unwrap_or(0.0)
}

/// Labels for tick values, in one notation for the whole axis.
fn label_all(values: &[f64]) -> Vec<String> {
    let max_abs = values.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let plain = max_abs == 0.0 || (1e-3..1e5).contains(&max_abs);
    let min_abs = values
        .iter()
        .filter(|v| **v != 0.0)
        .fold(f64::INFINITY, |a, v| a.min(v.abs()));
    let plain = plain && (min_abs >= 1e-3 || min_abs.is_infinite());
    values
        .iter()
        .map(|&v| match v {
            0.0 => "0".to_owned(),
            _ if plain => format!("{v}"),
            _ => format!("{v:e}"),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ticks(lo: f64, hi: f64, n: usize) -> Vec<String> {
        nice_ticks(Range { lo, hi }, n).labels
    }

    /// Expected ticks picked by hand: the smallest 1-2-5 step giving at most
    /// `n + 1` ticks inside the range.
    #[test]
    fn hand_picked_ranges() {
        assert_eq!(ticks(0.0, 1.0, 5), ["0", "0.2", "0.4", "0.6", "0.8", "1"]);
        assert_eq!(ticks(0.0, 10.0, 5), ["0", "2", "4", "6", "8", "10"]);
        assert_eq!(ticks(-0.35, 0.72, 5), ["-0.2", "0", "0.2", "0.4", "0.6"]);
        assert_eq!(ticks(0.1, 0.7, 3), ["0.2", "0.4", "0.6"]);
        assert_eq!(
            ticks(0.0, 1e-5, 5),
            ["0", "2e-6", "4e-6", "6e-6", "8e-6", "1e-5"]
        );
        assert_eq!(ticks(-3e5, 1.2e6, 5), ["0", "5e5", "1e6"]);
        assert_eq!(
            ticks(999.5, 1000.5, 4),
            ["999.6", "999.8", "1000", "1000.2", "1000.4"]
        );
        assert_eq!(
            ticks(-1.0, -0.5, 5),
            ["-1", "-0.9", "-0.8", "-0.7", "-0.6", "-0.5"]
        );
    }

    #[test]
    fn no_binary_noise_in_labels() {
        let t = ticks(0.0, 1.0, 10);
        assert_eq!(t[3], "0.3");
        assert_eq!(t[7], "0.7");
        assert_eq!(t.len(), 11);
        assert_eq!(nice_ticks(Range { lo: 0.0, hi: 1.0 }, 10).values[3], 0.3);
    }

    #[test]
    fn degenerate_ranges_get_a_span() {
        let r = Range::covering([5.0, 5.0]).unwrap();
        assert!(r.lo < 5.0 && r.hi > 5.0);
        let r = Range::covering([0.0]).unwrap();
        assert_eq!((r.lo, r.hi), (-1.0, 1.0));
        assert!(Range::covering([f64::NAN, f64::INFINITY]).is_none());
        let r = Range::covering([f64::MAX, -f64::MAX]).unwrap();
        assert!(r.span().is_finite() && r.span() > 0.0);
        for (lo, hi) in [
            (1e-250, 1e-250),
            (1e300, 1e300),
            (3.0, 3.0 + 1e-15),
            (f64::NAN, 1.0),
        ] {
            let t = nice_ticks(Range { lo, hi }, 5);
            assert!(
                !t.values.is_empty() && t.values.len() <= 6,
                "{lo} {hi}: {t:?}"
            );
            assert!(t.values.iter().all(|v| v.is_finite()));
        }
    }

    #[test]
    fn x_axis_snaps_to_a_close_tick_and_labels_do_not_collide() {
        let r = snap_to_ticks(
            Range {
                lo: 0.0,
                hi: 4.9999,
            },
            10,
        );
        assert_eq!((r.lo, r.hi), (0.0, 5.0));
        let r = snap_to_ticks(Range { lo: 0.3, hi: 4.6 }, 10);
        assert_eq!((r.lo, r.hi), (0.3, 4.6));
        let (r, t) = fit_x_ticks(
            Range {
                lo: 0.0,
                hi: 4.9999,
            },
            800.0,
            |l| 7.0 * l.len() as f64,
        );
        assert_eq!((r.hi, t.labels.len(), t.step), (5.0, 11, 0.5));
        // Labels 100 px wide leave room for at most 7 ticks on 800 px.
        let (_, t) = fit_x_ticks(Range { lo: 0.0, hi: 1.0 }, 800.0, |_| 100.0);
        assert!(t.values.len() <= 7, "{t:?}");
    }
}
