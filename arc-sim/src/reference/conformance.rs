//! Test-only checks shared by the references' tests: finite differences,
//! continuity across switching instants, and the back-and-forth contract of
//! the point-to-point references. Each caller says where its expected values
//! and tolerances come from.

use super::Reference;
use proptest::prelude::*;

/// Central differences of derivatives `0..k` at `t` (step `h`, s) equal
/// derivatives `1..=k` within `tol(order)`.
pub(super) fn finite_differences(
    r: &dyn Reference,
    (t, h, k): (f64, f64, usize),
    tol: impl Fn(usize) -> f64,
) -> Result<(), TestCaseError> {
    let (mut y, mut lo, mut hi) = ([0.0; 20], [0.0; 20], [0.0; 20]);
    r.eval(t, &mut y[..=k]);
    r.eval(t - h, &mut lo[..=k]);
    r.eval(t + h, &mut hi[..=k]);
    for j in 0..k {
        let (fd, want) = ((hi[j] - lo[j]) / (2.0 * h), y[j + 1]);
        prop_assert!(
            (fd - want).abs() <= tol(j + 1),
            "order {} at {}: fd {} vs {}",
            j + 1,
            t,
            fd,
            want
        );
    }
    Ok(())
}

/// Derivatives `0..=k` at `w − δ` and `w + δ` agree within `tol(order)`.
pub(super) fn continuous(
    r: &dyn Reference,
    instants: impl IntoIterator<Item = f64>,
    (delta, k): (f64, usize),
    tol: impl Fn(usize) -> f64,
) -> Result<(), TestCaseError> {
    let (mut a, mut b) = ([0.0; 20], [0.0; 20]);
    for w in instants {
        r.eval(w - delta, &mut a[..=k]);
        r.eval(w + delta, &mut b[..=k]);
        for i in 0..=k {
            prop_assert!(
                (a[i] - b[i]).abs() <= tol(i),
                "order {} at {}: {} vs {}",
                i,
                w,
                a[i],
                b[i]
            );
        }
    }
    Ok(())
}

/// The back-and-forth contract of the module docs: the ends are exactly
/// `start + distance` and `start` at rest, the pattern has period `P`, and
/// never overshoots. Returns the peaks of `|ẏ_r|, |ÿ_r|, |y_r⁽³⁾|` over a
/// scan of two periods (20 001 points, plus the `extra` instants).
pub(super) fn back_and_forth(
    r: &dyn Reference,
    (start, distance): (f64, f64),
    (tm, dwell): (f64, f64),
    extra: impl IntoIterator<Item = f64>,
) -> Result<[f64; 3], TestCaseError> {
    let mut y = [0.0; 4];
    r.eval(tm, &mut y);
    prop_assert_eq!(y, [start + distance, 0.0, 0.0, 0.0]);
    r.eval(2.0 * tm + dwell, &mut y);
    prop_assert_eq!(y, [start, 0.0, 0.0, 0.0]);
    let p = 2.0 * (tm + dwell);
    let (lo, hi) = (start.min(start + distance), start.max(start + distance));
    let (mut z, mut peaks) = ([0.0; 1], [0.0f64; 3]);
    for t in (0..=20_000)
        .map(|i| 2.0 * p * f64::from(i) / 20_000.0)
        .chain(extra)
    {
        r.eval(t, &mut y);
        prop_assert!(
            y[0] >= lo - 1e-15 && y[0] <= hi + 1e-15,
            "overshoot at {}: {}",
            t,
            y[0]
        );
        for i in 0..3 {
            peaks[i] = peaks[i].max(y[i + 1].abs());
        }
        r.eval(t + p, &mut z);
        prop_assert!(
            (z[0] - y[0]).abs() <= 1e-12 * (1.0 + start.abs()),
            "period at {}",
            t
        );
    }
    Ok(peaks)
}
